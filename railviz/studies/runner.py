"""Run the tasks of a study: serially, on local cores (joblib/loky) or on a Dask cluster.

Each task's record is produced by :func:`run_task` in a worker and handed back to the parent,
which writes it to the study folder at once (atomically, see :mod:`railviz.studies.store`).
So the folder needs to be reachable only from the parent process, a worker that dies loses
only the task it was running, and the record files never see two writers.

Backends
--------
- ``n_jobs=1``: in this process (no start-up cost; what the benchmark compares against).
- ``n_jobs=N`` or ``-1`` (all cores, the default): joblib's loky process pool. Its per-task
  overhead is far smaller than Dask's, and its workers are reused between calls in one session.
- ``scheduler="tcp://HOST:PORT"`` or ``"tls://HOST:PORT"``: a running Dask distributed
  cluster (``dask.distributed.Client(address, security=...)``, see :func:`dask_security`);
  the workers need railviz installed. A scheduler can run code in this process: connect only
  to one you trust.
- ``local_cluster=True``: a ``dask.distributed.LocalCluster`` started for the run (one
  single-threaded worker process per core unless ``n_jobs`` says otherwise) and shut down after.

Every backend runs the same pure function on the same (case, seed), so results are identical
(tests compare the tables). A failing case (bad parameters, divergence, any exception raised
by the simulation) becomes a ``"failed"`` record with its error message and the others go on.
A lost worker or a broken pool is not a case failure: those tasks are left unrecorded, the run
reports them as "lost", and a rerun computes them.

What railviz warns about in a case is kept in its record, collected per thread (cases side by
side in threads of one process keep theirs apart, see :mod:`railviz._warnings`), and shown
once per run in this process; a warning the user's filters make an error fails that case only.

Ctrl-C (SIGINT) and SIGTERM stop the run cleanly within about a second: running tasks are
cancelled, loky workers killed or the LocalCluster closed, everything finished is already on
disk, ``results.csv`` is written for the finished part, ``meta.json`` says ``interrupted``,
and :class:`StudyInterrupted` (a :class:`KeyboardInterrupt`) is raised. A simulation in this
process checks for the stop between chunks of time steps. Rerunning the same study resumes
where it stopped.
"""

from __future__ import annotations

import abc
import logging
import inspect
import math
import os
import platform
import signal
import sys
import threading
import time
import warnings
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator, Sequence

import pandas as pd

import railviz
from railviz._validation import RailvizWarning
from railviz._files import railviz_version
from railviz._warnings import collecting
from railviz.studies.case import Case
from railviz.studies.design import Study, StudyDefinitionError, Task
from railviz.studies.folder import (
    FolderLock,
    StudyStatus,
    check_folder,
    write_meta,
    write_outputs,
)
from railviz.studies.schema import OUTPUT_COLUMNS
from railviz.studies.store import CaseStore, build_table, check_key, outdated_text
from railviz.studies.validate import check_case

__all__ = ["run_study", "run_cases", "run_task", "simulate_case", "StudyRun", "StudyInterrupted",
           "dask_security"]

Evaluate = Callable[[Case], dict]


def simulate_case(case: Case) -> dict:
    """Simulate one case with :func:`railviz.simulate`; the six maxima and the dynamic factor.

    Returns a dict with the keys of :meth:`railviz.Result.maxima`, ``"dynamic_factor"`` and a
    ``"report"`` dict (solver statistics, kept in the record but not in the table).
    """
    result = railviz.simulate(
        case.train(), case.resolved_track(), case.speed, case.build_irregularity(),
        dt=case.dt, n_modes=case.n_modes, initial=case.initial,
        filter_cutoff=case.filter_cutoff, observe=case.observe, callback=_between_chunks)
    out = {k: float(v) for k, v in result.maxima().items()}
    out["dynamic_factor"] = float(result.dynamic_factor)
    rep = result.report
    out["report"] = {
        name: _plain(getattr(rep, name))
        for name in ("steps", "contact_iterations", "max_iterations_per_step",
                     "steps_with_loss_of_contact", "converged", "wall_time", "dt", "n_modes")
        if hasattr(rep, name)
    }
    # what dt, the modes or the filter cannot resolve of the irregularity's band (one sentence each)
    out["report"]["resolution"] = list(result.description.get("resolution", ()))
    return out


class StudyInterrupted(KeyboardInterrupt):
    """A study stopped by SIGINT (Ctrl-C) or SIGTERM (``kill``, Slurm, systemd)."""


# Set by the signal handler of a running study; simulations in this process check it between
# chunks of time steps, so a run in this process stops within one chunk.
_STOP = threading.Event()


def _between_chunks(fraction_done: float) -> None:
    if _STOP.is_set():
        raise StudyInterrupted("interrupted")


def _plain(value):
    if hasattr(value, "item"):
        return value.item()
    return value


def _evaluate_keeping_warnings(evaluate, case, record) -> dict:
    """``evaluate(case)``; railviz's warnings go into ``record["warnings"]``.

    A case's warnings travel in its record so that every backend reports them alike (a worker
    process would print them with their source lines, once per case); the run shows each
    distinct one once. They are collected by :func:`railviz._warnings.collecting`, which holds
    each thread's own, so cases running side by side in threads keep theirs apart. Other
    libraries' warnings are not touched: they are raised as they would have been.
    """
    with collecting() as messages:
        try:
            return dict(evaluate(case))
        finally:  # a failing case keeps what it said before failing
            if messages:
                record["warnings"] = list(messages)


def run_task(task: Task, evaluate: Evaluate | None = None) -> dict:
    """Compute one task and return its record (never raises for a failing case).

    The record holds ``key``, ``case_id``, ``sample``, ``seed``, ``status`` (``"ok"`` or
    ``"failed"``), ``error`` (``"ExceptionType: message"``), ``outputs``, ``report``,
    ``wall_time_s``, ``traceback`` (failures), the worker's ``railviz_version`` and, if the
    run warned, ``warnings`` (the distinct messages).
    """
    evaluate = simulate_case if evaluate is None else evaluate
    t0 = time.perf_counter()
    record = {"key": task.key, "case_id": task.case_id, "sample": task.sample, "seed": task.seed,
              "railviz_version": railviz_version(), "host": _host()}
    try:
        raw = _evaluate_keeping_warnings(evaluate, task.case, record)
        report = raw.pop("report", None)
        outputs = {}
        for name in OUTPUT_COLUMNS:
            if name not in raw:
                raise KeyError(f"evaluate returned no {name!r}")
        for name, value in raw.items():
            value = float(value)
            if not math.isfinite(value):
                raise FloatingPointError(f"{name} is not finite ({value!r})")
            outputs[name] = value
        record.update(status="ok", error="", outputs=outputs)
        if report is not None:
            record["report"] = report
    except Exception as exc:  # a failing case is a result, not a crash
        record.update(status="failed", error=f"{type(exc).__name__}: {exc}", outputs={},
                      traceback=traceback.format_exc(limit=8))
    record["wall_time_s"] = time.perf_counter() - t0
    return record


def _refused(task: Task, exc: Exception) -> dict:
    """The failed record of a task whose case did not pass :func:`check_case`."""
    return {"key": task.key, "case_id": task.case_id, "sample": task.sample, "seed": task.seed,
            "status": "failed", "error": f"ValueError: {exc}", "outputs": {},
            "railviz_version": railviz_version(), "host": _host(), "wall_time_s": 0.0}


def _run_chunk(tasks: Sequence[Task], evaluate) -> list[dict]:
    return [run_task(t, evaluate) for t in tasks]


def _host() -> str:
    return platform.node()


# --------------------------------------------------------------------------------------------
# backends: each yields records as they complete
# --------------------------------------------------------------------------------------------
class _Backend(abc.ABC):
    name = "?"
    lost = 0
    error = ""

    @abc.abstractmethod
    def run(self, tasks, evaluate) -> Iterator[dict]:
        """Yield one record per task as they complete."""

    def open(self) -> None:
        """Connect or start what the backend needs (before the study folder is touched)."""

    def cancel(self) -> None:
        pass

    def close(self, interrupted: bool = False) -> None:
        pass


class _Serial(_Backend):
    name = "serial"

    def run(self, tasks, evaluate):
        for task in tasks:
            yield run_task(task, evaluate)


class _Joblib(_Backend):
    def __init__(self, n_jobs):
        self.n_jobs = n_jobs
        self.name = f"joblib-loky(n_jobs={n_jobs})"
        self._gen = None

    def run(self, tasks, evaluate):
        from joblib import Parallel, delayed  # each backend loads only when it is used

        parallel = Parallel(n_jobs=self.n_jobs, backend="loky",
                            return_as="generator_unordered", batch_size="auto")
        self._gen = parallel(delayed(run_task)(t, evaluate) for t in tasks)
        n = 0
        try:
            for record in self._gen:
                n += 1
                yield record
        except Exception as exc:  # a worker died (TerminatedWorkerError...): not a case failure
            self.lost = len(tasks) - n
            self.error = f"{type(exc).__name__}: {exc}"

    def cancel(self):
        if self._gen is not None:
            self._gen.close()  # joblib aborts the remaining batches

    def close(self, interrupted=False):
        if interrupted:
            # loky keeps its workers for reuse (5 minutes idle); a stopped study must not
            # leave them behind, nor wait for the cases they are running.
            from joblib.externals.loky import reusable_executor  # joblib: see run()

            executor = reusable_executor._executor
            if executor is not None:
                executor.shutdown(wait=True, kill_workers=True)


def dask_security(security):
    """A ``distributed.security.Security`` from a path, a mapping or an object.

    Parameters
    ----------
    security : None, str, path, mapping or Security
        ``None``: the Dask configuration's (``distributed.comm.tls.*``, e.g. from
        ``~/.config/dask/*.yaml`` or ``DASK_DISTRIBUTED__COMM__TLS__...`` variables); a path of
        a YAML or JSON file holding the ``Security`` keyword arguments (``tls_ca_file``,
        ``tls_client_cert``, ``tls_client_key``, ``require_encryption``); a mapping of them.
    """
    from distributed.security import Security  # Dask loads only for a Dask run (seconds)

    if security is None or isinstance(security, Security):
        return security if security is not None else Security()
    if isinstance(security, (str, os.PathLike)):
        import yaml  # comes with Dask, loaded with it

        path = Path(security)
        try:
            text = path.read_text(encoding="utf-8")
            options = yaml.safe_load(text)
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            raise StudyDefinitionError(
                f"scheduler security file {str(path)!r} cannot be read as YAML/JSON "
                f"({type(exc).__name__})") from None
        if not isinstance(options, dict):
            raise StudyDefinitionError(
                f"scheduler security file {str(path)!r} must hold a mapping of Security options")
        security = options
    if not isinstance(security, dict):
        raise StudyDefinitionError(
            f"scheduler security must be a path, a mapping or a Security, got "
            f"{type(security).__name__}")
    valid = [p for p in inspect.signature(Security).parameters if p not in ("kwargs",)]
    for key in security:
        if key not in valid:
            raise StudyDefinitionError(
                f"unknown scheduler security option {key!r} (valid: {', '.join(valid)})")
    try:
        return Security(**security)
    except (TypeError, ValueError, OSError) as exc:
        raise StudyDefinitionError(f"scheduler security: {type(exc).__name__}: {exc}") from None


def _check_scheduler(address: str, security) -> None:
    if not isinstance(address, str) or "://" not in address and ":" not in address:
        raise StudyDefinitionError(
            f"scheduler must be an address such as tcp://HOST:PORT or tls://HOST:PORT, "
            f"got {address!r}")
    scheme = address.split("://", 1)[0] if "://" in address else "tcp"
    if scheme not in ("tcp", "tls", "inproc", "ucx", "ws", "wss"):
        raise StudyDefinitionError(f"scheduler address scheme must be tcp or tls, got {scheme!r}")
    if scheme in ("tls", "wss") and not security.get_connection_args("client").get("ssl_context"):
        raise StudyDefinitionError(
            f"scheduler {address} needs TLS settings: give --scheduler-security FILE (YAML with "
            "tls_ca_file, tls_client_cert, tls_client_key) or set distributed.comm.tls.* in "
            "the Dask configuration")


class _Dask(_Backend):
    def __init__(self, scheduler=None, local_cluster=False, n_workers=None, security=None):
        self.scheduler = scheduler
        self.local_cluster = local_cluster
        self.n_workers = n_workers
        self.security = dask_security(security) if scheduler else None
        if scheduler:
            _check_scheduler(scheduler, self.security)
        self._client = self._cluster = None
        self._futures = []
        self.name = (f"dask({scheduler})" if scheduler else
                     f"dask-local-cluster(n_workers={n_workers})")

    def open(self):
        if self._client is None:
            self._connect()

    def _connect(self):
        from dask.distributed import Client, LocalCluster  # only for a Dask run (seconds)

        if self.scheduler:
            try:
                self._client = Client(self.scheduler, timeout="10s", security=self.security)
            except (OSError, TimeoutError, ValueError, TypeError) as exc:
                raise ConnectionError(
                    f"cannot reach the Dask scheduler at {self.scheduler}: "
                    f"{type(exc).__name__}: {exc}") from None
        else:
            self._cluster = LocalCluster(
                n_workers=self.n_workers, threads_per_worker=1, processes=True,
                dashboard_address=None, silence_logs=logging.ERROR)
            self._client = Client(self._cluster)
        return self._client

    def run(self, tasks, evaluate):
        from dask.distributed import as_completed  # only for a Dask run (seconds)

        self.open()
        client = self._client
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
        # a few chunks per worker keep the per-task overhead negligible for many small tasks
        size = max(1, len(tasks) // (20 * n_workers))
        chunks = [tasks[i:i + size] for i in range(0, len(tasks), size)]
        self._futures = client.map(_run_chunk, chunks, evaluate=evaluate, pure=False)
        sizes = {f.key: len(c) for f, c in zip(self._futures, chunks)}
        for future in as_completed(self._futures):
            try:
                records = future.result()
            except Exception as exc:  # lost worker, KilledWorker, cancelled: not a case failure
                self.lost += sizes[future.key]
                self.error = f"{type(exc).__name__}: {exc}"
                continue
            yield from records

    def cancel(self):
        if self._client is not None and self._futures:
            try:
                self._client.cancel(self._futures, asynchronous=False)
            except Exception:  # the cluster may already be gone; closing follows
                pass

    def close(self, interrupted=False):
        if self._client is not None:
            try:
                self._client.close(timeout=2 if interrupted else 10)
            except Exception:  # best effort: the cluster below is shut down regardless
                pass
        if self._cluster is not None:
            try:
                self._cluster.close(timeout=2 if interrupted else 10)
            except Exception:  # a cluster that is already down is closed enough
                pass
        self._client = self._cluster = None


def _backend(n_jobs, scheduler, local_cluster, n_todo, security=None) -> _Backend:
    if scheduler and local_cluster:
        raise StudyDefinitionError("give either scheduler or local_cluster, not both")
    if security is not None and not scheduler:
        raise StudyDefinitionError("scheduler security is only used with a scheduler address")
    if scheduler:
        return _Dask(scheduler=scheduler, security=security)
    if local_cluster:
        return _Dask(local_cluster=True, n_workers=_n_jobs(n_jobs))
    n = _n_jobs(n_jobs)
    if n == 1 or n_todo <= 1:
        return _Serial()
    return _Joblib(min(n, n_todo))


def _n_jobs(n_jobs) -> int:
    cores = os.cpu_count() or 1
    if n_jobs is None:
        return cores
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs == 0 or n_jobs < -cores:
        raise StudyDefinitionError(
            f"n_jobs must be a positive integer or -1 (all {cores} cores), got {n_jobs!r}")
    return n_jobs if n_jobs > 0 else max(1, cores + 1 + n_jobs)


# --------------------------------------------------------------------------------------------
# signals
# --------------------------------------------------------------------------------------------
class _Signals:
    """SIGINT and SIGTERM raise :class:`StudyInterrupted` once, for the main thread's run.

    The first signal sets the stop flag and raises; later ones while the run saves its work
    are noted only, so the clean-up (records, table, ``meta.json``, workers) always completes.
    Outside the main thread (e.g. a dashboard callback) signals are left alone.
    """

    def __init__(self):
        self.received: str = ""
        self.saving = False
        self._old = {}

    def _handle(self, signum, frame):
        first = not self.received
        self.received = signal.Signals(signum).name
        _STOP.set()
        if first and not self.saving:
            raise StudyInterrupted(f"interrupted by {self.received}")

    def __enter__(self):
        _STOP.clear()
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}
        _STOP.clear()


# --------------------------------------------------------------------------------------------
# progress
# --------------------------------------------------------------------------------------------
class _Progress:
    def __init__(self, enabled, total, reused_ok, reused_failed, desc):
        self.done, self.failed, self.total = reused_ok, reused_failed, total
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm  # only with a progress bar (tqdm.auto probes for Jupyter)

            self.bar = tqdm(total=total, initial=reused_ok + reused_failed, desc=desc,
                            unit="case", file=sys.stderr, dynamic_ncols=True, smoothing=0.1)
            self._postfix()

    def _postfix(self):
        left = self.total - self.done - self.failed
        self.bar.set_postfix_str(f"done={self.done} failed={self.failed} left={left}",
                                 refresh=False)

    def update(self, record):
        if record["status"] == "ok":
            self.done += 1
        else:
            self.failed += 1
        if self.bar is not None:
            self._postfix()
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


# --------------------------------------------------------------------------------------------
# public entry points
# --------------------------------------------------------------------------------------------
@dataclass
class StudyRun:
    """What a call of :func:`run_study` did.

    ``computed`` tasks ran now, ``reused`` were found in the folder, ``lost`` were not
    finished because a worker or the pool was lost (a rerun computes them).
    """

    folder: Path | None
    table: pd.DataFrame
    total: int
    computed: int
    reused: int
    failed: int
    lost: int
    wall_time: float
    backend: str
    interrupted: bool = False
    backend_error: str = ""

    @property
    def status(self) -> StudyStatus:
        ok = int((self.table["status"] == "ok").sum()) if len(self.table) else 0
        return StudyStatus(total=self.total, done=ok, failed=self.failed)

    def __str__(self) -> str:
        return (f"{self.status}; computed {self.computed}, reused {self.reused}"
                + (f", lost {self.lost} ({self.backend_error})" if self.lost else "")
                + f" in {self.wall_time:.1f} s ({self.backend})")


def _unique(tasks: Iterable[Task]) -> list[Task]:
    seen, out = set(), []
    for t in tasks:
        if t.key not in seen:
            seen.add(t.key)
            out.append(t)
    return out


class _CaseWarnings:
    """The warnings that records bring back: each distinct one is shown once per run.

    They are raised in this process, under the user's warning filters, as a
    :class:`RailvizWarning` without a source line (the registry is this run's own: a later run
    shows them again). A warning those filters make an error (``simplefilter("error",
    RailvizWarning)``) fails the case that raised it, as any error of a case does, and the
    run goes on; this is decided here, where the user's filters are, for every backend alike.
    """

    def __init__(self):
        self.shown: set[str] = set()
        self.errors: dict[str, str] = {}  # message -> the error text of the cases it fails
        self._registry: dict = {}

    def check(self, record):
        """Show ``record``'s new warnings; the record, made a failed one by an error warning."""
        if not isinstance(record, dict):  # on_record refuses it
            return record
        for message in record.get("warnings", ()):
            if message not in self.shown and message not in self.errors:
                try:
                    # no source file: Python shows one line, not a line of railviz's code
                    warnings.warn_explicit(message, RailvizWarning, "railviz study", 0,
                                           module="railviz.studies", registry=self._registry)
                    self.shown.add(message)
                except Warning as exc:  # the filters made it (or another class) an error
                    self.errors[message] = f"{type(exc).__name__}: {exc}"
            if message in self.errors and record.get("status") == "ok":
                record = {k: v for k, v in record.items() if k != "report"}
                record.update(status="failed", error=self.errors[message], outputs={})
        return record


def _execute(todo, evaluate, backend, on_record, progress):
    """Run ``todo`` on ``backend``; ``on_record`` gets each record. Returns interrupted flag."""
    gen = backend.run(todo, evaluate)
    case_warnings = _CaseWarnings()
    try:
        for record in gen:
            record = case_warnings.check(record)
            on_record(record)
            progress.update(record)
    except KeyboardInterrupt:
        backend.cancel()
        return True
    finally:
        gen.close()
    return False


def _estimate(todo: Sequence[Task]) -> tuple[int, float, int]:
    """(time steps in all, estimated single-core time [s], largest run's memory [bytes])."""
    steps, seconds, memory, seen = 0, 0.0, 0, {}
    for task in todo:
        plan = seen.get(task.case_id)
        if plan is None:
            with collecting():  # what the checks warn about, the case's run reports
                plan = seen[task.case_id] = check_case(task.case)
        nk, ns, nw = plan.track.n_modes, plan.track.n_sleepers, plan.train.n_wheels
        steps += plan.n_steps
        # about 3 ns per mode and support per step, measured on the paper's case (24 us/step)
        seconds += plan.n_steps * (3e-9 * nk * (ns + 4 * nw) + 2e-6)
        memory = max(memory, plan.memory)
    return steps, seconds, memory


def _announce(todo, n_workers: int, stream) -> None:
    """Print an estimate of time and memory for a large request (more than a few minutes)."""
    if len(todo) < 50:
        return
    steps, seconds, memory = _estimate(todo)
    if seconds < 300:
        return
    print(f"railviz: {len(todo)} runs, {steps:.3g} time steps: about {seconds / 3600:.2g} "
          f"core-hours ({seconds / 3600 / max(n_workers, 1):.2g} h on {n_workers} workers), "
          f"up to {memory / 2**20:.0f} MiB per worker", file=stream)


@dataclass
class _RunState:
    """What the run has done so far (filled as records arrive)."""

    records: dict
    computed: int = 0
    interrupted: bool = False
    state: str = "error"  # unless the run ends normally or is interrupted


def run_study(
    study: Study,
    out: str | os.PathLike,
    *,
    n_jobs: int | None = -1,
    scheduler: str | None = None,
    scheduler_security=None,
    local_cluster: bool = False,
    progress: bool = True,
    retry_failed: bool = False,
    force: bool = False,
    evaluate: Evaluate | None = None,
) -> StudyRun:
    """Run a study into the folder ``out``, resuming whatever is already there.

    Takes the folder's lock (one writer per folder), writes ``study.toml`` and ``meta.json``
    first, then one record per finished task in ``out/cases/`` as soon as it arrives, and at
    the end ``results.csv`` (plus ``summary.csv`` and ``convergence.csv`` for Monte Carlo
    studies). Tasks already recorded are not computed again, failed ones included unless
    ``retry_failed``; records found corrupt or with non-finite outputs are computed again.

    Parameters
    ----------
    study : Study
        What to run.
    out : path
        Study folder (created if needed).
    n_jobs : int, optional
        Local worker processes; -1 (default) uses all cores, 1 runs in this process.
        With ``local_cluster`` the number of Dask workers.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://HOST:PORT`` or ``tls://HOST:PORT``). A scheduler
        can run code in this process: give only one you trust (see ``docs/studies.md``).
    scheduler_security : path, mapping or distributed.Security, optional
        TLS settings for the scheduler (see :func:`dask_security`); default the Dask
        configuration's.
    local_cluster : bool, optional
        Start a ``dask.distributed.LocalCluster`` for the run.
    progress : bool, optional
        Show a progress bar (cases done, failed, left, time left) on stderr.
    retry_failed : bool, optional
        Compute again the tasks recorded as failed.
    force : bool, optional
        Replace the definition of a folder that holds a different study (records are kept).
    evaluate : callable, optional
        ``evaluate(case) -> dict`` of the six outputs; default :func:`simulate_case`. Must be
        picklable for parallel runs.

    Returns
    -------
    StudyRun
        The table and the counts (computed, reused, failed, lost).

    Raises
    ------
    StudyInterrupted
        After saving, when stopped by SIGINT (Ctrl-C) or SIGTERM; ``meta.json`` then says
        ``"state": "interrupted"``.
    FolderBusyError
        When another process is running a study into ``out``.
    StudyDefinitionError
        When ``out`` holds a different study and ``force`` is not set.
    """
    if not isinstance(study, Study):
        raise StudyDefinitionError(f"study must be a Study, got {type(study).__name__}")
    if not str(out).strip():
        raise StudyDefinitionError("out must name a study folder, got an empty path")
    t0 = time.perf_counter()
    folder = Path(out)
    check_folder(folder, study, force=force)  # before anything is written or started
    store = CaseStore(folder)
    n_todo = len(_todo(study, store.read_all(), retry_failed)[1])
    backend = _backend(n_jobs, scheduler, local_cluster, n_todo, scheduler_security)
    try:
        with _Signals() as signals:
            backend.open()  # a scheduler that cannot be reached leaves no folder behind
            store.create()
            with FolderLock(folder):
                return _run_locked(study, folder, store, backend, t0, signals,
                                   progress=progress, retry_failed=retry_failed,
                                   evaluate=evaluate)
    finally:
        backend.close()


def _todo(study: Study, records: dict, retry_failed: bool):
    """(tasks, tasks to compute, records to keep) of a study given the folder's records."""
    if retry_failed:
        records = {k: r for k, r in records.items() if r["status"] == "ok"}
    tasks = _unique(study.tasks())
    return tasks, [t for t in tasks if t.key not in records], records


def _run_locked(study, folder, store, backend, t0, signals, *, progress, retry_failed,
                evaluate) -> StudyRun:
    study.save(folder / "study.toml")
    store.clean_temporary()
    rows = study.rows()
    tasks, todo, records = _todo(study, store.read_all(), retry_failed)
    for key, problem in sorted(store.problems.items()):
        print(f"railviz: cases/{key}.json: bad record ({problem}); computing it again",
              file=sys.stderr)
    if store.outdated:
        again = "them" if len(store.outdated) > 1 else "it"
        print(f"railviz: {outdated_text(store.outdated)}; computing {again} again",
              file=sys.stderr)
    done = {t.key for t in tasks if t.key in records}
    wanted = {t.key for t in todo}
    reused_ok = sum(1 for k in done if records[k]["status"] == "ok")
    if progress:
        workers = getattr(backend, "n_jobs", None) or getattr(backend, "n_workers", None) or 1
        _announce(todo, workers, sys.stderr)
    meta = {"study": study.name, "n_cases": len(study.cases), "n_samples": study.n_samples,
            "seed": study.seed, "n_tasks": len(tasks), "backend": backend.name}
    meta = write_meta(folder, {**meta, "state": "running"})
    meta["started"] = meta.pop("date")
    bar = _Progress(progress, len(tasks), reused_ok, len(done) - reused_ok, study.name or "study")
    run = _RunState(records)

    def on_record(record):
        key = record.get("key") if isinstance(record, dict) else None
        if key not in wanted:  # a worker may only answer what it was asked
            raise RuntimeError(f"a worker returned a record for an unknown task {key!r:.40}")
        store.write(record)
        run.records[key] = record
        run.computed += 1

    try:
        if todo:
            run.interrupted = _execute(todo, evaluate, backend, on_record, bar)
        run.state = "interrupted" if run.interrupted else "finished"
    except KeyboardInterrupt:
        run.interrupted, run.state = True, "interrupted"
    finally:
        signals.saving = True  # a signal now waits: what is done gets written first
        bar.close()
        backend.close(interrupted=run.interrupted or run.state == "error")
        table = build_table(rows, run.records)
        write_outputs(folder, study, table)
        wall = time.perf_counter() - t0
        failed = int((table["status"] == "failed").sum())
        write_meta(folder, {**meta, "state": run.state, "signal": signals.received,
                            "computed": run.computed, "reused": len(done), "failed": failed,
                            "lost": backend.lost, "backend_error": backend.error,
                            "wall_time_s": wall})
    result = StudyRun(folder=folder, table=table, total=len(rows), computed=run.computed,
                      reused=len(done), failed=failed, lost=backend.lost, wall_time=wall,
                      backend=backend.name, interrupted=run.interrupted,
                      backend_error=backend.error)
    if run.interrupted:
        how = f" by {signals.received}" if signals.received else ""
        raise StudyInterrupted(f"study interrupted{how}: {result}; rerun to resume")
    return result


# Its keyword options are run_study's, spelled alike on purpose (and so in
# railviz.sensitivity.simulator, which passes them on): one spelling for each option.
def run_cases(
    cases: Sequence[Case] | Study,
    *,
    n_samples: int = 1,
    seed: int | None = None,
    n_jobs: int | None = -1,
    scheduler: str | None = None,
    scheduler_security=None,
    local_cluster: bool = False,
    progress: bool = False,
    evaluate: Evaluate | None = None,
) -> pd.DataFrame:
    """Run cases in memory (no folder) and return the study table.

    The same runner as :func:`run_study` (same backends, seeds and table), for callers that
    make their own designs, e.g. Sobol sampling in :mod:`railviz.sensitivity`. Failing cases
    are rows with ``status == "failed"``; rows keep the order of ``cases``. Repeated cases are
    computed once and repeated in the table.
    """
    if isinstance(cases, Study):
        study, order = cases, None
    else:
        cases = list(cases)
        unique = list({c.case_id: c for c in reversed(cases)}.values())[::-1]
        study = Study(tuple(unique), n_samples=n_samples, seed=seed, check=False)
        order = [c.case_id for c in cases] if len(unique) != len(cases) else None
    records: dict[str, dict] = {}
    tasks, problems = [], {}
    for task in _unique(study.tasks()):  # a case that cannot start is failed, not computed
        if task.case_id not in problems:  # the seed of a sample does not change the checks
            try:
                with collecting():  # what the checks warn about, the case's run reports
                    check_case(task.case)
                problems[task.case_id] = None
            except ValueError as exc:
                problems[task.case_id] = exc
        if problems[task.case_id] is None:
            tasks.append(task)
        else:
            records[task.key] = _refused(task, problems[task.case_id])
    backend = _backend(n_jobs, scheduler, local_cluster, len(tasks), scheduler_security)
    bar = _Progress(progress, len(tasks), 0, 0, study.name or "cases")
    interrupted = True
    try:
        with _Signals() as signals:
            interrupted = _execute(tasks, evaluate, backend, lambda r: records.__setitem__(
                check_key(r["key"]), r), bar)
            signals.saving = True
    finally:
        bar.close()
        backend.close(interrupted=interrupted)
    if interrupted:
        raise StudyInterrupted("run_cases interrupted")
    if backend.lost:
        raise RuntimeError(
            f"{backend.lost} of {len(tasks)} tasks were lost (a worker or the pool died: "
            f"{backend.error or 'no message'}); nothing was dropped silently, run again"
        )
    table = build_table(study.rows(), records)
    if order is not None:
        groups = {cid: sub for cid, sub in table.groupby("case_id", sort=False)}
        table = pd.concat([groups[cid] for cid in order if cid in groups], ignore_index=True)
    return table
