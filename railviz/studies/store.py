"""The records and tables of a study folder: atomic per-case records, the tidy table, and
Monte Carlo statistics. (The folder as a whole, its lock and status: :mod:`.folder`.)

Layout of a study folder ``DIR``::

    DIR/study.toml        the definition (every case written out; ``load_study`` reads it back)
    DIR/.lock             held (``flock``) by the one process writing to the folder
    DIR/meta.json         railviz, Python and numpy versions, date, host, counts of the last run
    DIR/cases/KEY.json    one record per finished (case, sample): status "ok" with the outputs,
                          or "failed" with the error message
    DIR/results.csv       the tidy table, one row per case and sample
    DIR/summary.csv       per case and output: mean, std and percentiles of the maxima
    DIR/convergence.csv   per case and output: running mean and its standard error over N

Every file is written to a temporary file in the same folder, flushed to disk and moved into
place with :func:`os.replace`, which is atomic on POSIX and Windows: a reader (or a resumed
study) sees either the old file or the complete new one, never half of it. Temporary files
start with ``.tmp-<pid>-`` and are ignored when reading; a run cleans up its own and those of
dead processes, never those of a live one. Records are checked when read (see
:class:`CaseStore`); a bad one is reported and its task computed again.

``KEY`` is the case id of the case *as run* (with the sample's seed in place), so a record
is valid for any study that contains the same case and seed: that is what makes resuming and
"recompute nothing" safe, and why changing a preset's values or the study seed recomputes.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

from railviz._files import TMP_PREFIX, atomic_write_text, temporary_owner
from railviz.studies.schema import (
    EXTRA_OUTPUT_COLUMNS,
    FACTOR_COLUMNS,
    FLOAT_COLUMNS,
    INTEGER_COLUMNS,
    OUTPUT_COLUMNS,
    TEXT_COLUMNS,
    table_columns,
)

__all__ = [
    "CaseStore",
    "check_key",
    "build_table",
    "read_table",
    "write_table",
    "summarize",
    "convergence",
]

RECORD_SCHEMA = 1
#: What a record key may be: a case id (12 hex digits); keys become file names.
_KEY = re.compile(r"[0-9a-f]{12}")


def check_key(key) -> str:
    """Return ``key`` after checking it is a case id, safe to use as a file name.

    Parameters
    ----------
    key : str
        A record key: a case id of 12 lower-case hex digits.

    Returns
    -------
    str
        ``key`` itself.

    Raises
    ------
    ValueError
        If ``key`` is not a string of 12 lower-case hex digits.
    """
    if not isinstance(key, str) or not _KEY.fullmatch(key):
        raise ValueError(f"record key must be a case id of 12 hex digits, got {key!r:.40}")
    return key


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {value!r}")


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _record_problem(rec, key: str) -> str:
    """Why a record read from ``cases/KEY.json`` cannot be used ("" when it can)."""
    if not isinstance(rec, dict):
        return "not a JSON object"
    if rec.get("key") != key:
        return f"its key {rec.get('key')!r:.40} does not match the file name"
    status = rec.get("status")
    if status == "failed":
        return "" if isinstance(rec.get("error", ""), str) else "error is not text"
    if status != "ok":
        return f"status must be 'ok' or 'failed', got {status!r:.40}"
    outputs = rec.get("outputs")
    if not isinstance(outputs, dict):
        return "no outputs"
    for name in OUTPUT_COLUMNS:
        if name not in outputs:
            continue  # a record of an older railviz: see missing_outputs
        value = outputs[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"output {name} is not a number"
        if not math.isfinite(value):
            return f"output {name} is not finite ({value!r})"
    return ""


def missing_outputs(rec: dict) -> tuple[str, ...]:
    """The table's outputs a sound ``ok`` record lacks: it was written before they existed.

    Parameters
    ----------
    rec : dict
        A record read from ``cases/KEY.json`` that passed the store's checks.

    Returns
    -------
    tuple of str
        Names of the output columns the record has no value for, in the table's order;
        empty for a complete or a ``failed`` record.

    Raises
    ------
    KeyError
        If an ``ok`` record has no ``outputs`` (one the store's checks would refuse).
    """
    if rec.get("status") != "ok":
        return ()
    return tuple(name for name in OUTPUT_COLUMNS if name not in rec["outputs"])


def outdated_text(outdated: dict[str, tuple[str, ...]]) -> str:
    """One line on the records of an older railviz (:attr:`CaseStore.outdated`).

    Parameters
    ----------
    outdated : dict of str to tuple of str
        Record key -> the outputs it lacks (:func:`missing_outputs`); not empty.

    Returns
    -------
    str
        E.g. ``"2 records in cases/ written by an older railviz lack the output x"``.

    Raises
    ------
    ValueError
        If an output name is not one of the table's output columns.
    """
    missing = sorted({name for names in outdated.values() for name in names},
                     key=OUTPUT_COLUMNS.index)
    n = len(outdated)
    return (f"{n} record{'s' if n > 1 else ''} in cases/ written by an older railviz lack "
            f"the output{'s' if len(missing) > 1 else ''} {', '.join(missing)}")


class CaseStore:
    """The ``cases/`` folder of a study: one JSON record per finished (case, sample).

    Records are checked on read: a record that cannot be parsed, whose key does not match its
    file name, or whose outputs are missing or not finite is reported in :attr:`problems`
    (``{key: reason}``) and treated as absent, so the task is computed again. A sound record
    written by an older railviz, before some of today's outputs existed, is treated as absent
    too and listed in :attr:`outdated` (``{key: (missing outputs)}``): the table never mixes
    outputs of two versions in one row, nor leaves a new column empty.

    Parameters
    ----------
    folder : path
        The study folder; the records live in its ``cases/``.
    """

    def __init__(self, folder: str | os.PathLike):
        self.folder = Path(folder)
        self.cases = self.folder / "cases"
        self.problems: dict[str, str] = {}
        self.outdated: dict[str, tuple[str, ...]] = {}

    def create(self) -> None:
        self.cases.mkdir(parents=True, exist_ok=True)

    def path(self, key: str) -> Path:
        """File of a record; the key is checked first (it must be a case id).

        Parameters
        ----------
        key : str
            The record key (a case id, 12 hex digits).

        Returns
        -------
        pathlib.Path
            ``cases/KEY.json`` in the study folder.

        Raises
        ------
        ValueError
            If ``key`` is not a case id (:func:`check_key`).
        """
        return self.cases / f"{check_key(key)}.json"

    def write(self, record: dict) -> None:
        """Write one record atomically (``record["key"]`` names the file).

        Parameters
        ----------
        record : dict
            The record: ``key``, ``status`` and the outputs or the error; the schema version
            and the time it finished are added if missing.

        Raises
        ------
        ValueError
            If its key is not a case id.
        """
        record = dict(record)
        record.setdefault("schema", RECORD_SCHEMA)
        record.setdefault("finished", _now())
        text = json.dumps(record, indent=1, sort_keys=True, default=_json_default, allow_nan=True)
        atomic_write_text(self.path(record["key"]), text + "\n")
        self.problems.pop(record["key"], None)
        self.outdated.pop(record["key"], None)

    def read(self, key: str) -> dict | None:
        """The record for ``key``; ``None`` when missing or unusable (see :attr:`problems`).

        Parameters
        ----------
        key : str
            The record key (a case id).

        Returns
        -------
        dict or None
            The record; None if there is none, if it is unusable (:attr:`problems`) or written
            by an older railviz (:attr:`outdated`).

        Raises
        ------
        ValueError
            If ``key`` is not a case id.
        """
        path = self.path(key)
        try:
            with open(path, encoding="utf-8") as fh:
                rec = json.load(fh)
        except FileNotFoundError:
            return None
        except (OSError, ValueError) as exc:
            self.problems[key] = f"unreadable ({type(exc).__name__})"
            return None
        problem = _record_problem(rec, key)
        if problem:
            self.problems[key] = problem
            return None
        missing = missing_outputs(rec)
        if missing:
            self.outdated[key] = missing
            return None
        return rec

    def read_all(self) -> dict[str, dict]:
        """All usable records by key; temporary files and other names are ignored."""
        out = {}
        self.problems, self.outdated = {}, {}
        if not self.cases.is_dir():
            return out
        for entry in os.scandir(self.cases):
            name = entry.name
            key = name[: -len(".json")]
            if name.startswith(TMP_PREFIX) or not name.endswith(".json") or not _KEY.fullmatch(key):
                continue
            rec = self.read(key)
            if rec is not None:
                out[key] = rec
        return out

    def clean_temporary(self) -> int:
        """Delete temporary files of this process and of dead ones; returns how many.

        A temporary file whose name carries the id of another live process on this host is
        kept: it belongs to a run still writing (the folder's lock makes that a reader-side
        rarity, but a clean-up must never destroy another run's work).
        """
        n = 0
        if not self.cases.is_dir():
            return 0
        for entry in os.scandir(self.cases):
            if not entry.name.startswith(TMP_PREFIX):
                continue
            pid = temporary_owner(entry.name)
            if pid is not None and pid != os.getpid() and _alive(pid):
                continue
            try:
                os.unlink(entry.path)
                n += 1
            except OSError:
                pass
        return n


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, another user's
        return True
    return True


# --------------------------------------------------------------------------------------------
# the tidy table
# --------------------------------------------------------------------------------------------
def build_table(rows: list[dict], records: dict[str, dict]) -> pd.DataFrame:
    """The tidy table from the study's task rows and the records found so far.

    ``rows`` carry identity, factors, inputs and settings of each (case, sample) and the record
    ``key``; tasks without a record are left out (they are "left", not failed). Rows keep the
    study's order (case by case, samples in order), whatever order the tasks finished in.

    Parameters
    ----------
    rows : list of dict
        One per task: identity, factors, inputs and settings (SI units), and the record ``key``.
    records : dict of str to dict
        Record key -> the record read from ``cases/`` (:class:`CaseStore`).

    Returns
    -------
    pandas.DataFrame
        The tidy table, one row per finished task: the columns of
        :func:`~railviz.studies.schema.table_columns` (units in their names), ``status`` and
        ``error``; an output a record lacks is NaN.
    """
    known = set(table_columns()) | {"key"}
    out = []
    extra = []
    for row in rows:
        rec = records.get(row["key"])
        if rec is None:
            continue
        r = {k: v for k, v in row.items() if k != "key"}
        extra.extend(k for k in r if k not in known and k not in extra)
        r["status"] = rec["status"]
        r["error"] = rec.get("error") or ""
        outputs = rec.get("outputs") or {}
        for name in (*OUTPUT_COLUMNS, *EXTRA_OUTPUT_COLUMNS):
            value = outputs.get(name)
            r[name] = float("nan") if value is None else float(value)
        out.append(r)
    columns = table_columns(extra)
    df = pd.DataFrame(out, columns=columns)
    return _fix_dtypes(df)


def _fix_dtypes(df: pd.DataFrame) -> pd.DataFrame:
    for name in INTEGER_COLUMNS:
        if name in df:
            df[name] = df[name].astype("int64")
    for name in TEXT_COLUMNS:
        if name in df:
            df[name] = df[name].fillna("").astype(str)
    for name in FLOAT_COLUMNS:
        if name in df:
            df[name] = df[name].astype("float64")
    return df


def write_table(df: pd.DataFrame, path: str | os.PathLike) -> None:
    """Write a table as CSV atomically (floats with 17 significant digits: exact round trip).

    Parameters
    ----------
    df : pandas.DataFrame
        The table.
    path : path
        The CSV file; replaced whole or not at all.
    """
    atomic_write_text(path, df.to_csv(index=False, float_format="%.17g", lineterminator="\n"))


def read_table(path: str | os.PathLike) -> pd.DataFrame:
    """Read a table written by :func:`write_table` with the study table's dtypes.

    Parameters
    ----------
    path : path
        The CSV file.

    Returns
    -------
    pandas.DataFrame
        Integer, text and float columns as the study table has them.
    """
    df = pd.read_csv(path, dtype={name: str for name in TEXT_COLUMNS})
    return _fix_dtypes(df)


# --------------------------------------------------------------------------------------------
# Monte Carlo statistics
# --------------------------------------------------------------------------------------------
_CASE_KEYS = ("case_id", *FACTOR_COLUMNS)


def _groups(table: pd.DataFrame, outputs):
    """(identity dict, values in sample order) per case and output, case by case."""
    ok = table[table["status"] == "ok"]
    keys = [c for c in _CASE_KEYS if c in ok]
    for _, sub in ok.groupby("case_id", sort=False):
        sub = sub.sort_values("sample", kind="stable")
        ident = {k: sub[k].iloc[0] for k in keys}
        for name in outputs:
            yield {**ident, "output": name}, sub[name].to_numpy(dtype=float)


def summarize(table: pd.DataFrame, percentiles=(5.0, 50.0, 95.0), outputs=OUTPUT_COLUMNS
              ) -> pd.DataFrame:
    """Per case and output: statistics of the maxima over the Monte Carlo samples.

    Rows follow the table's order (case by case, outputs in column order).
    Columns: the case identity and factors, ``output``, ``n`` (successful samples), ``mean``,
    ``std`` (sample standard deviation, ``ddof=1``; NaN for one sample), ``sem`` (standard
    error of the mean, ``std / sqrt(n)``), ``min``, ``max`` and ``p<q>`` for each percentile
    ``q`` (linear interpolation). Values carry the output's unit (see the ``output`` name).
    Failed samples are left out.

    Parameters
    ----------
    table : pandas.DataFrame
        The tidy table (:func:`build_table`).
    percentiles : sequence of float, optional
        The percentiles to give [%], 0 to 100.
    outputs : sequence of str, optional
        The output columns to summarise.

    Returns
    -------
    pandas.DataFrame
        One row per case and output, the columns above.
    """
    keys = [c for c in _CASE_KEYS if c in table]
    pct = [float(q) for q in percentiles]
    rows = []
    for ident, v in _groups(table, outputs):
        n = v.size
        std = float(np.std(v, ddof=1)) if n > 1 else math.nan
        row = dict(ident)
        row.update(n=n, mean=float(np.mean(v)), std=std,
                   sem=std / math.sqrt(n) if n > 1 else math.nan,
                   min=float(np.min(v)), max=float(np.max(v)))
        for q, value in zip(pct, np.percentile(v, pct) if n else [math.nan] * len(pct)):
            row[f"p{q:g}"] = float(value)
        rows.append(row)
    columns = keys + ["output", "n", "mean", "std", "sem", "min", "max"] + [f"p{q:g}" for q in pct]
    return pd.DataFrame(rows, columns=columns)


def convergence(table: pd.DataFrame, outputs=OUTPUT_COLUMNS) -> pd.DataFrame:
    """How the estimate of the mean converges with the number of samples ``N``.

    For each case and output, and ``N = 1 .. n`` (samples in index order): the running
    ``mean`` of the first ``N`` maxima, its standard error ``sem = std_N / sqrt(N)``, and
    ``relative_sem = sem / |mean|`` (the half-width of a ~68 % confidence interval relative to
    the estimate). Read it to choose ``N``: e.g. ``relative_sem < 0.01`` for 1 % precision.

    Parameters
    ----------
    table : pandas.DataFrame
        The tidy table (:func:`build_table`); failed samples are left out.
    outputs : sequence of str, optional
        The output columns to follow.

    Returns
    -------
    pandas.DataFrame
        Columns: the case identity and factors, ``output``, ``n_samples``, ``mean`` and
        ``sem`` (in the output's unit) and ``relative_sem`` [-].
    """
    keys = [c for c in _CASE_KEYS if c in table]
    parts = []
    for ident, v in _groups(table, outputs):
        n = np.arange(1, v.size + 1)
        d = v - v[0] if v.size else v  # shifted sums: no cancellation for small spreads
        dmean = np.cumsum(d) / n
        mean = v[0] + dmean if v.size else dmean
        csq = np.cumsum(d * d)
        with np.errstate(invalid="ignore", divide="ignore"):
            var = np.where(n > 1, (csq - n * dmean**2) / np.maximum(n - 1, 1), np.nan)
            var = np.maximum(var, 0.0)
            sem = np.sqrt(var / n)
            rel = sem / np.abs(mean)
        frame = pd.DataFrame({"n_samples": n, "mean": mean, "sem": sem, "relative_sem": rel})
        for k, value in ident.items():
            frame[k] = value
        parts.append(frame)
    columns = keys + ["output", "n_samples", "mean", "sem", "relative_sem"]
    if not parts:
        return pd.DataFrame(columns=columns)
    return pd.concat(parts, ignore_index=True)[columns]
