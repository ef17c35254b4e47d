"""Small helpers shared by the test modules (not part of railviz)."""

from __future__ import annotations

import pytest


def refused_file(tmp_path, name: str, text: str, read, error: type, match: str) -> str:
    """Write ``text`` to ``tmp_path / name``, check ``read(path)`` refuses it; the message.

    The message must match ``match`` and name the file, so a user knows which file is wrong.
    """
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(error, match=match) as info:
        read(path)
    message = str(info.value)
    assert name in message
    return message
