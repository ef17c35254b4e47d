"""A study folder as a whole: one writer at a time, the study it holds, its status and table.

- :class:`FolderLock`: ``DIR/.lock``, held with ``flock`` by the process running the study.
  A second run into the same folder is refused with a message naming the holder; the lock
  goes with its process, so a run killed with ``kill -9`` never leaves the folder locked.
- :func:`check_folder`: a folder holding a *different* study (one whose tasks are not all
  in the new one) is refused unless ``force``; more samples or more cases are the same study
  extended, and reuse what is done.
- :func:`study_status` and :func:`load_results` only read: they work on a folder another run
  is writing, or one the user may not write to.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from railviz._files import atomic_write_text, railviz_version
from railviz.studies.design import Study, StudyDefinitionError
from railviz.studies.store import CaseStore, build_table, convergence, read_table, summarize, \
    write_table
from railviz.studies.studyfile import load_study

try:  # POSIX; on other systems the lock is advisory through O_EXCL below
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

__all__ = ["FolderLock", "FolderBusyError", "StudyStatus", "study_status", "load_results",
           "check_folder", "write_outputs", "write_meta", "read_meta"]


class FolderBusyError(RuntimeError):
    """Another process is running a study into this folder."""


class FolderLock:
    """Exclusive lock on a study folder (``DIR/.lock``), for the process writing to it.

    Parameters
    ----------
    folder : path
        The study folder (must exist).
    """

    def __init__(self, folder: str | os.PathLike):
        self.path = Path(folder) / ".lock"
        self._fd: int | None = None

    def acquire(self) -> "FolderLock":
        """Take the lock or raise :class:`FolderBusyError` naming the process holding it."""
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            if fcntl is not None:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = self.holder()
            os.close(fd)
            raise FolderBusyError(
                f"{self.path.parent} is in use by another run ({holder or 'unknown process'}); "
                "wait for it to finish or use another --out folder") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {platform.node()}\n".encode())
        self._fd = fd
        return self

    def holder(self) -> str:
        """Who holds (or last held) the lock, as written in the lock file."""
        try:
            return self.path.read_text(encoding="utf-8").strip()[:200]
        except (OSError, UnicodeDecodeError):
            return ""

    def held_elsewhere(self) -> bool:
        """True when another process holds the lock now (read-only check)."""
        if fcntl is None or not self.path.exists():
            return False
        try:
            fd = os.open(self.path, os.O_RDONLY)
        except OSError:
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return True
        finally:
            os.close(fd)
        return False

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing drops the flock
            self._fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def check_folder(folder: str | os.PathLike, study: Study, *, force: bool = False) -> None:
    """Check that ``folder`` may take ``study`` (reads only).

    Raises
    ------
    StudyDefinitionError
        When the folder holds a different study (some of its tasks are not in ``study``) and
        ``force`` is not set, or when it is not a study folder but holds other files.
    """
    folder = Path(folder)
    path = folder / "study.toml"
    if path.is_file() and not force:
        try:
            old = load_study(path)
        except (ValueError, OSError):
            raise StudyDefinitionError(
                f"{folder} holds a study.toml that cannot be read; use --force to replace it"
            ) from None
        missing = {t.key for t in old.tasks()} - {t.key for t in study.tasks()}
        if missing:
            raise StudyDefinitionError(
                f"{folder} holds a different study ({len(missing)} of its "
                f"{len(old.tasks())} tasks are not in this one); use another --out folder, "
                "or --force to replace its definition (its records are kept)")
    elif not path.is_file() and not force and folder.is_dir():
        others = [p.name for p in folder.iterdir() if p.name not in (".lock", "cases")]
        if others:
            raise StudyDefinitionError(
                f"{folder} is not empty and not a study folder (it holds {others[0]!r}); "
                "use an empty or new --out folder, or --force")


def write_outputs(folder, study: Study, table: pd.DataFrame) -> None:
    """Write ``results.csv`` and, for Monte Carlo studies, ``summary.csv``, ``convergence.csv``."""
    folder = Path(folder)
    write_table(table, folder / "results.csv")
    if study.n_samples > 1:
        write_table(summarize(table, study.percentiles), folder / "summary.csv")
        write_table(convergence(table), folder / "convergence.csv")


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {value!r}")


def write_meta(folder, extra: dict | None = None) -> dict:
    """Write ``meta.json`` (versions, date, host) merged with ``extra``; returns it."""
    meta = {
        "railviz_version": railviz_version(),
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "pandas": pd.__version__,
        "platform": platform.platform(),
        "host": platform.node(),
        "pid": os.getpid(),
        "cpu_count": os.cpu_count(),
    }
    if extra:
        meta.update(extra)
    atomic_write_text(Path(folder) / "meta.json",
                      json.dumps(meta, indent=1, default=_json_default) + "\n")
    return meta


def read_meta(folder) -> dict:
    """``meta.json`` of a study folder, or ``{}`` when missing or unreadable."""
    try:
        with open(Path(folder) / "meta.json", encoding="utf-8") as fh:
            meta = json.load(fh)
    except (OSError, ValueError):
        return {}
    return meta if isinstance(meta, dict) else {}


@dataclass(frozen=True)
class StudyStatus:
    """Progress of a study folder: tasks are (case, sample) pairs.

    ``bad`` records were found corrupt or with non-finite outputs, ``outdated`` ones were
    written by an older railviz before some of today's outputs existed (both count as left
    and are computed again); ``state`` is the last run's (``running``, ``finished``,
    ``interrupted``, ``error``, or ``killed`` for a run that stopped without saying so).
    """

    total: int
    done: int
    failed: int
    bad: int = 0
    state: str = ""
    outdated: int = 0

    @property
    def left(self) -> int:
        return self.total - self.done - self.failed

    def __str__(self) -> str:
        text = f"{self.done} done, {self.failed} failed, {self.left} left (of {self.total})"
        if self.bad:
            text += (f"; {self.bad} bad record{'s' if self.bad > 1 else ''} (computed again on "
                     "resume)")
        if self.outdated:
            text += (f"; {self.outdated} record{'s' if self.outdated > 1 else ''} of an older "
                     "railviz, without today's outputs (computed again on resume)")
        return text + (f"; last run {self.state}" if self.state else "")


def _folder_study(folder: Path) -> Study:
    if not (folder / "study.toml").is_file():
        raise FileNotFoundError(f"{folder} is not a study folder (no study.toml)")
    return load_study(folder / "study.toml")


def _state(folder: Path) -> str:
    state = read_meta(folder).get("state", "")
    if state == "running" and not FolderLock(folder).held_elsewhere():
        return "killed"  # said "running" but nobody holds the lock: killed without clean-up
    return state if isinstance(state, str) else ""


def study_status(folder: str | os.PathLike, *, write: bool = False) -> StudyStatus:
    """Count done, failed and left tasks of a study folder (reads only, unless ``write``).

    With ``write`` the table files are reassembled from the records (taking the folder's
    lock), so a study killed mid-run gets an up-to-date ``results.csv``.
    """
    folder = Path(folder)
    study = _folder_study(folder)
    store = CaseStore(folder)
    records = store.read_all()
    rows = study.rows()
    done = failed = 0
    for row in rows:
        rec = records.get(row["key"])
        if rec is not None:
            done += rec["status"] == "ok"
            failed += rec["status"] == "failed"
    keys = {row["key"] for row in rows}
    bad = sum(1 for k in store.problems if k in keys)
    outdated = sum(1 for k in store.outdated if k in keys)
    if write:
        with FolderLock(folder):
            write_outputs(folder, study, build_table(rows, records))
    return StudyStatus(total=len(rows), done=done, failed=failed, bad=bad, outdated=outdated,
                       state=_state(folder))


def load_results(folder: str | os.PathLike) -> pd.DataFrame:
    """The study table of a study folder as a pandas DataFrame (reads only).

    Reads ``results.csv``; when it is missing (a study still running or killed before the
    end) the table is assembled from ``study.toml`` and the finished records.
    See ``docs/studies.md`` for the columns.
    """
    folder = Path(folder)
    csv = folder / "results.csv"
    if csv.is_file():
        return read_table(csv)
    if not (folder / "study.toml").is_file():
        raise FileNotFoundError(f"{folder} is not a study folder (no results.csv or study.toml)")
    study = _folder_study(folder)
    return build_table(study.rows(), CaseStore(folder).read_all())
