"""Leaf helpers for files every layer writes: atomic writes with readable modes, the version.

Nothing here imports the rest of railviz, so any module (models, studies, sensitivity, the
command line) may use it without creating an import circle.

Atomic writes
-------------
:func:`atomic_write_text` writes to a temporary file in the target's folder, flushes it to
disk and moves it into place with :func:`os.replace`, which is atomic on POSIX and Windows: a
reader sees either the old file or the complete new one, never half of it. The temporary file
is made with :func:`tempfile.mkstemp`, which creates it with mode 0600; it is given the mode a
plain ``open()`` would have given (0666 less the process's umask, so 0644 under the usual
umask 022) *before* the rename, so a colleague on a shared server can read a study's tables.

Temporary names are ``.tmp-<pid>-<random>.part``: the process id lets a clean-up tell its own
leftovers and those of dead processes from the files of a run still writing
(:func:`temporary_owner`).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

__all__ = [
    "TMP_PREFIX",
    "atomic_path",
    "atomic_write_text",
    "atomic_write_bytes",
    "atomic_write_csv",
    "default_file_mode",
    "temporary_owner",
    "railviz_version",
]

#: Prefix of every temporary file written by :func:`atomic_write_text`.
TMP_PREFIX = ".tmp-"


def default_file_mode() -> int:
    """Mode a new file gets from ``open()``: ``0o666`` less the process's umask."""
    mask = os.umask(0)  # the only portable way to read the umask is to set it and put it back
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, suffix: str = ".part"):
    """A temporary path beside ``path`` for a writer that wants a file name of its own.

    When the ``with`` block ends without an error the temporary file is given the usual mode
    and moved onto ``path``; otherwise it is removed, so no half-written file is left behind.

    Parameters
    ----------
    path : path
        Target file; its folder must exist.
    suffix : str, optional
        Ending of the temporary name (a writer that picks its format by the suffix wants
        ``path``'s own).

    Yields
    ------
    Path
        The temporary file (it exists, empty).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{os.getpid()}-", suffix=suffix,
                               dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, default_file_mode())  # mkstemp made it 0600
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically, the file readable as ``open()`` would make it.

    Parameters
    ----------
    path : path
        Target file; its folder must exist.
    data : bytes
        The whole new content.
    """
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` atomically; see the module doc."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_csv(path: str | os.PathLike, frame) -> None:
    """Write a table as CSV (no index, 9 significant digits) atomically, making its folder.

    Parameters
    ----------
    path : path
        Target file.
    frame : pandas.DataFrame
        The table.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, frame.to_csv(index=False, float_format="%.9g"))


def temporary_owner(name: str) -> int | None:
    """Process id encoded in a temporary file's name, or ``None`` if it carries none."""
    if not name.startswith(TMP_PREFIX):
        return None
    head = name[len(TMP_PREFIX):].split("-", 1)[0]
    return int(head) if head.isdigit() else None


def railviz_version() -> str:
    """Installed railviz version, read from the package metadata (``"unknown"`` if absent)."""
    try:
        return version("railviz")
    except PackageNotFoundError:
        return "unknown"
