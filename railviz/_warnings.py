"""Leaf helper through which railviz issues its warnings, so that a study can keep each case's.

railviz warns with :func:`warn`, never with :func:`warnings.warn` directly. Outside a study
:func:`warn` is :func:`warnings.warn` with :class:`~railviz._validation.RailvizWarning`. Inside
:func:`collecting` (what a study's runner wraps around each case) the message goes into that
case's list instead, so that it travels in the case's record and the run shows it once.

Why not :func:`warnings.catch_warnings`: it swaps the warning filters and
``warnings.showwarning`` of the whole process, so two cases running at once in two threads
(a threaded Dask worker, a ``processes=False`` cluster, a thread pool) would catch each other's
warnings or lose them. The collector here lives in a :class:`contextvars.ContextVar`, which
each thread (and each asyncio task) holds on its own.

Nothing here imports the rest of railviz beyond :mod:`railviz._validation`.
"""

from __future__ import annotations

import contextlib
import contextvars
import warnings

from railviz._validation import RailvizWarning

__all__ = ["warn", "collecting", "one_line"]

# The open collector of the case running in this thread (or asyncio task), None outside one.
_COLLECTOR: contextvars.ContextVar[list | None] = contextvars.ContextVar(
    "railviz_case_warnings", default=None)


def one_line(message) -> str:
    """``message`` as one line, its runs of white space (newlines too) made single spaces."""
    return " ".join(str(message).split())


def warn(message: str, *, stacklevel: int = 1) -> None:
    """Issue a :class:`~railviz._validation.RailvizWarning`, or keep it for the running case.

    Parameters
    ----------
    message : str
        What the user should know, in one sentence.
    stacklevel : int, optional
        As for :func:`warnings.warn`, counted from the caller of this function: 1 names the
        line that calls :func:`warn`, 2 its caller.
    """
    collector = _COLLECTOR.get()
    if collector is None:
        warnings.warn(message, RailvizWarning, stacklevel=stacklevel + 1)
        return
    text = one_line(message)
    if text not in collector:  # a case repeating a warning says it once
        collector.append(text)


@contextlib.contextmanager
def collecting():
    """Keep what :func:`warn` says in this thread (and context) within the ``with`` block.

    Yields
    ------
    list of str
        The distinct messages, one line each, in the order they were first issued. Blocks may
        nest; the inner one keeps its own.
    """
    messages: list[str] = []
    token = _COLLECTOR.set(messages)
    try:
        yield messages
    finally:
        _COLLECTOR.reset(token)
