"""A bounded pool of worker processes shared by every dashboard session.

Why processes: the compiled time-step loop holds Python's interpreter lock while it runs, so a
run in a thread of the server would stop the server from answering anyone. In a worker
process it cannot. The pool is bounded (``workers`` processes, 2 by default) and fair:

- each session has a queue of its own per kind of job (``"run"``, ``"pin"``, ``"sweep"``),
  holding at most one waiting job: a newer request replaces the waiting one and cancels the
  running one (the run stops at its next progress callback), so the newest settings win;
- waiting jobs are started oldest first, one per free worker;
- a *heavy* job (more step-DOFs than :attr:`RunBudget.heavy_work`) may occupy at most
  ``workers - 1`` workers, so a light run from another session always finds a worker;
- each job is checked against the :class:`~railviz.app.state.RunBudget` before it is queued.

Finished default-case results are kept in a small cache, so the first visitor's page (and a
shared link of a case already run) shows its plots without waiting for the solver.
"""

from __future__ import annotations

import collections
import itertools
import logging
import multiprocessing
import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, Callable

from railviz.app import worker
from railviz.app.state import DEFAULT_BUDGET, RunBudget, RunOutcome, build_inputs

__all__ = ["RunPool", "get_pool", "set_pool"]

log = logging.getLogger("railviz.app")


def _key(settings: dict) -> tuple:
    return tuple(sorted(settings.items()))


@dataclass
class _Job:
    session: str
    kind: str
    function: Callable
    settings: dict
    on_done: Callable[[Any], None]
    heavy: bool = False
    order: int = 0
    slot: int | None = None
    started: float = field(default=0.0)


class RunPool:
    """Worker processes, per-session queues and the run budget of one dashboard server.

    Parameters
    ----------
    workers : int
        Number of worker processes, at least 1 [-].
    budget : RunBudget
        Largest run a visitor may start.
    cache_size : int
        Finished runs kept for reuse [-].

    Attributes
    ----------
    ready : threading.Event
        Set once every worker's warm-up has ended (see :meth:`start`).
    """

    def __init__(self, workers: int = 2, budget: RunBudget = DEFAULT_BUDGET, cache_size: int = 8):
        if int(workers) < 1:
            raise ValueError(f"workers must be at least 1, got {workers!r}")
        self.workers = int(workers)
        self.budget = budget
        self._ctx = multiprocessing.get_context("forkserver")
        # Workers start from a fork server that imported only railviz (not the web server).
        self._ctx.set_forkserver_preload(["railviz.app.worker"])
        self._cancel = self._ctx.RawArray("b", self.workers)
        self._warm_counts = self._ctx.Array("i", 2)  # replaced with each set of processes
        self._free = list(range(self.workers))
        self._lock = threading.RLock()
        self._waiting: dict[tuple, _Job] = {}
        self._running: dict[tuple, list[_Job]] = collections.defaultdict(list)
        self._counter = itertools.count()
        self._cache: collections.OrderedDict = collections.OrderedDict()
        self._cache_size = int(cache_size)
        self._executor = None
        self.ready = threading.Event()

    # -- life cycle ------------------------------------------------------------------------------
    @property
    def started(self) -> bool:
        """True once :meth:`start` (or a first job) has started the workers."""
        return self._executor is not None

    def _new_executor(self):
        # Fresh counts for each set of processes: [warm-ups ended, of which failed].
        self._warm_counts = self._ctx.Array("i", 2)
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx,
                                   initializer=worker.init, initargs=(self._cancel, self._warm_counts))

    @property
    def warm_workers(self) -> int:
        """Worker processes of the present set that have warmed up (replacements of dead ones
        included; a failed warm-up does not count) [-]."""
        ended, failed = self._warm_counts[:]
        return ended - failed

    def start(self, wait: bool = True, timeout: float = 900.0) -> "RunPool":
        """Start the workers and load the compiled kernels in each (runs the default case).

        Every worker process warms up once, when it starts and before it takes a job
        (:func:`worker.init`). One process starts first: on a machine without numba's cache it
        compiles the kernels and writes the cache, which the others then load (a few seconds)
        instead of compiling the same code at the same time. Its default case goes into the
        cache of finished runs. :attr:`ready` is set when every worker's warm-up has ended
        (one that failed logs a line; its first run then loads what it needs), or a worker
        died, or after ``timeout``.

        Parameters
        ----------
        wait : bool
            Return only when every worker is ready, or after ``timeout``.
        timeout : float
            Longest wait for the workers [s].
        """
        self.ready.clear()
        with self._lock:
            if self._executor is None:
                self._executor = self._new_executor()
            executor, counts = self._executor, self._warm_counts
        deadline = time.monotonic() + timeout

        def all_warm(others) -> None:
            while counts[0] < self.workers and time.monotonic() < deadline:
                if any(f.done() and f.exception() is not None for f in others):
                    log.error("a dashboard worker died while it warmed up; "
                              "the pool starts new ones when needed")
                    break
                time.sleep(0.05)
            self.ready.set()

        def first_done(future) -> None:
            try:
                outcome = future.result()
            except Exception as exc:  # noqa: BLE001 - the pool is broken: nothing to wait for
                log.error("the dashboard's workers did not start (%s: %s)", type(exc).__name__, exc)
                self.ready.set()
                return
            if outcome is not None and outcome.ok:
                self._remember(outcome)
            try:
                # As many at once as there are workers: whether or not the first is idle yet,
                # the executor then starts every other process now, not at a visitor's run.
                others = [executor.submit(worker.default_outcome)
                          for _ in range(self.workers if self.workers > 1 else 0)]
            except RuntimeError:  # shut down meanwhile
                self.ready.set()
                return
            threading.Thread(target=all_warm, args=(others,), daemon=True, name="railviz-warm-up").start()

        executor.submit(worker.default_outcome).add_done_callback(first_done)
        if wait:
            self.ready.wait(timeout)
        return self

    def shutdown(self) -> None:
        """Stop every job and the worker processes."""
        with self._lock:
            for i in range(self.workers):
                self._cancel[i] = 1
            self._waiting.clear()
            executor, self._executor = self._executor, None
        if executor is not None:
            executor.shutdown(wait=True, cancel_futures=True)

    # -- cache -----------------------------------------------------------------------------------
    def _remember(self, outcome: RunOutcome) -> None:
        with self._lock:
            key = _key(outcome.settings)
            self._cache[key] = outcome
            self._cache.move_to_end(key)
            while len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)

    def cached(self, settings: dict) -> RunOutcome | None:
        """A finished run of exactly these settings, if the pool still has it.

        Parameters
        ----------
        settings : dict
            The controls of a run, in display units.

        Returns
        -------
        RunOutcome or None
            The kept outcome, or None.
        """
        with self._lock:
            outcome = self._cache.get(_key(settings))
            if outcome is not None:
                self._cache.move_to_end(_key(settings))
            return outcome

    # -- jobs ------------------------------------------------------------------------------------
    def submit(self, session: str, kind: str, settings: dict, on_done: Callable[[Any], None],
               function: Callable = worker.run_job, cancel_running: bool = True) -> str:
        """Queue a job; ``on_done(value)`` is called from a pool thread when it ends.

        Parameters
        ----------
        session : str
            The dashboard session's id.
        kind : str
            The queue of that session: ``"run"``, ``"pin"``, ``"sweep"``, ``"receptance"`` or
            ``"csv"``.
        settings : dict
            The controls of the job, in display units; checked against the budget first.
        on_done : callable
            Called once with the job's value: a :class:`RunOutcome` for runs (None if
            cancelled or superseded), the result of ``function`` otherwise.
        function : callable, optional
            The worker function (:mod:`railviz.app.worker`), called as
            ``function(slot, settings, budget)``.
        cancel_running : bool, optional
            Stop this queue's running job too, not only replace its waiting one.

        Returns
        -------
        str
            ``"cached"`` (``on_done`` was called with the kept outcome), ``"refused"``
            (``on_done`` was called with a RunOutcome saying why) or ``"queued"``.
        """
        if function is worker.run_job:
            outcome = self.cached(settings)
            if outcome is not None:
                on_done(outcome)
                return "cached"
        try:
            inputs = build_inputs(settings, self.budget)
        except ValueError as exc:
            prefix = "Too large for this server" if type(exc).__name__ == "BudgetExceeded" else "Invalid input"
            on_done(RunOutcome(settings=dict(settings), error=f"{prefix}: {exc}"))
            return "refused"
        job = _Job(session, kind, function, dict(settings), on_done,
                   heavy=self.budget.work(inputs) > self.budget.heavy_work, order=next(self._counter))
        with self._lock:
            key = (session, kind)
            replaced = self._waiting.pop(key, None)
            self._waiting[key] = job
            if cancel_running:
                for running in self._running.get(key, []):
                    self._cancel[running.slot] = 1
        if replaced is not None:
            replaced.on_done(None)  # superseded before it started
        self._dispatch()
        return "queued"

    def cancel(self, session: str, kind: str | None = None) -> None:
        """Drop the waiting jobs and stop the running ones of a session (of one kind, or all).

        Parameters
        ----------
        session : str
            The dashboard session's id.
        kind : str, optional
            The queue of that session: ``"run"``, ``"pin"``, ``"sweep"``, ``"receptance"`` or
            ``"csv"``; None: every queue.
        """
        with self._lock:
            keys = [k for k in set(self._waiting) | set(self._running)
                    if k[0] == session and (kind is None or k[1] == kind)]
            dropped = [self._waiting.pop(k) for k in keys if k in self._waiting]
            for k in keys:
                for running in self._running.get(k, []):
                    self._cancel[running.slot] = 1
        for job in dropped:
            job.on_done(None)

    def queue_position(self, session: str, kind: str = "run") -> int:
        """How many jobs start before this session's waiting one.

        Parameters
        ----------
        session : str
            The dashboard session's id.
        kind : str, optional
            The queue of that session: ``"run"``, ``"pin"``, ``"sweep"``, ``"receptance"`` or
            ``"csv"``.

        Returns
        -------
        int
            Jobs ahead of it [-]; 0 if it is running or next (or there is none).
        """
        with self._lock:
            job = self._waiting.get((session, kind))
            if job is None:
                return 0
            return sum(1 for other in self._waiting.values() if other.order < job.order)

    def busy_workers(self) -> int:
        """Workers running a job now [-]."""
        with self._lock:
            return self.workers - len(self._free)

    def _next_job(self) -> _Job | None:
        heavy_running = sum(1 for jobs in self._running.values() for j in jobs if j.heavy)
        heavy_limit = max(1, self.workers - 1)
        for job in sorted(self._waiting.values(), key=lambda j: j.order):
            if job.heavy and heavy_running >= heavy_limit:
                continue
            return job
        return None

    def _dispatch(self) -> None:
        while True:
            with self._lock:
                if self._executor is None:
                    self._executor = self._new_executor()
                if not self._free:
                    return
                job = self._next_job()
                if job is None:
                    return
                del self._waiting[(job.session, job.kind)]
                job.slot = self._free.pop()
                self._cancel[job.slot] = 0
                job.started = time.monotonic()
                self._running[(job.session, job.kind)].append(job)
                try:
                    future = self._executor.submit(job.function, job.slot, job.settings, self.budget)
                except (BrokenProcessPool, RuntimeError):
                    self._executor = self._new_executor()
                    future = self._executor.submit(job.function, job.slot, job.settings, self.budget)
            future.add_done_callback(lambda f, job=job: self._finished(job, f))

    def _finished(self, job: _Job, future) -> None:
        try:
            value = future.result()
        except BrokenProcessPool:
            log.error("a dashboard worker process died; starting new ones")
            with self._lock:
                self._executor = None
            value = RunOutcome(settings=job.settings, error="The worker running this case stopped "
                                                            "unexpectedly (out of memory?).")
        except Exception as exc:  # noqa: BLE001
            log.exception("dashboard job failed")
            value = RunOutcome(settings=job.settings, error=f"Internal error ({type(exc).__name__}).")
        with self._lock:
            self._running[(job.session, job.kind)].remove(job)
            if not self._running[(job.session, job.kind)]:
                del self._running[(job.session, job.kind)]
            self._cancel[job.slot] = 0
            self._free.append(job.slot)
        if isinstance(value, RunOutcome) and value.ok:
            self._remember(value)
        try:
            job.on_done(value)
        finally:
            self._dispatch()


_POOL: RunPool | None = None
_POOL_LOCK = threading.Lock()


def get_pool() -> RunPool:
    """The server's pool, created on first use (``RAILVIZ_APP_WORKERS`` workers, default 2)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            workers = int(os.environ.get("RAILVIZ_APP_WORKERS", "0") or 0) or min(2, os.cpu_count() or 1)
            _POOL = RunPool(workers=max(1, workers))
        return _POOL


def set_pool(pool: RunPool | None) -> None:
    """Use ``pool`` as the server's pool (the command line does so with its options).

    Parameters
    ----------
    pool : RunPool or None
        The pool every session of this server shares; None: :func:`get_pool` makes one.
    """
    global _POOL
    with _POOL_LOCK:
        _POOL = pool
