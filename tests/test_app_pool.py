"""The dashboard's worker pool: bounded, fair, newest request wins, budget checked before a run."""

from __future__ import annotations

import multiprocessing
import threading
import time
import warnings

import pytest

from railviz.app import worker
from railviz.app.pool import RunPool
from railviz.app.state import RunBudget, SimulationControls, summarize

LIGHT = SimulationControls().settings()
# A run several times the default case: 5x the steps (dt 20 µs instead of 100 µs).
HEAVY = dict(LIGHT, dt_us=20.0)


class Inbox:
    """Collects what the pool delivers, with the time it arrived."""

    def __init__(self):
        self.items = {}
        self.events = {}
        self.start = time.monotonic()

    def callback(self, key):
        self.events[key] = threading.Event()

        def deliver(value):
            self.items[key] = (value, time.monotonic() - self.start)
            self.events[key].set()
        return deliver

    def wait(self, key, timeout=300):
        assert self.events[key].wait(timeout), f"{key} never arrived"
        return self.items[key]

    def now(self, key):
        """What was delivered for ``key`` before the call that caused it returned."""
        assert key in self.items, f"{key} was not delivered at once"
        return self.items[key]


@pytest.fixture(scope="module")
def pool():
    # Any run above the default case's work counts as heavy, so HEAVY is heavy and LIGHT light.
    p = RunPool(workers=2, budget=RunBudget(heavy_work=1.0e7), cache_size=4).start(wait=True, timeout=300)
    yield p
    p.shutdown()


def test_the_warm_up_computes_and_keeps_the_default_case(pool):
    outcome = pool.cached(LIGHT)
    # handed over compact: the key numbers and the plotted curves, not the 8 MB Result
    assert outcome is not None and outcome.ok and outcome.result is None
    assert summarize(outcome)["Degrees of freedom"][0] == 410 and outcome.series.n_wheels == 4
    inbox = Inbox()
    assert pool.submit("s", "run", LIGHT, inbox.callback("a")) == "cached"
    assert inbox.now("a")[0] is outcome


def test_every_worker_process_runs_the_warm_up(pool):
    # A worker that missed it makes the first visitor it serves wait for the kernels to load and
    # the default track to be assembled (seen as a first slider change twice as slow as the next).
    assert pool.ready.is_set() and pool.warm_workers == pool.workers == 2


def test_a_failed_warm_up_is_counted_and_leaves_a_working_process(monkeypatch):
    def fails():
        raise MemoryError("no room")

    monkeypatch.setattr(worker, "warm_up", fails)
    monkeypatch.setattr(worker, "_CANCEL", None)
    monkeypatch.setattr(worker, "_DEFAULT", None)
    counts = multiprocessing.Array("i", 2)
    with warnings.catch_warnings():  # the initializer sets a filter for its own process
        worker.init(None, counts)  # logs one line, does not raise: the process still takes jobs
    assert counts[:] == [1, 1] and worker.default_outcome() is None
    assert worker.run_job(None, LIGHT).ok  # what the pool would hand it next


def test_a_pool_shut_down_while_it_starts_is_ready_at_once():
    pool = RunPool(workers=2)
    pool.start(wait=False)
    pool.shutdown()
    assert pool.ready.wait(60)  # not the start's 900 s


def test_a_light_run_is_answered_while_heavy_ones_hold_the_other_worker(pool):
    inbox = Inbox()
    pool.submit("heavy-1", "run", HEAVY, inbox.callback("h1"))
    pool.submit("heavy-2", "run", dict(HEAVY, seed=2), inbox.callback("h2"))
    # one heavy run at a time: the second waits although a worker is free, kept for light runs
    assert pool.busy_workers() == 1 and pool.queue_position("heavy-2") == 0
    pool.submit("light", "run", dict(LIGHT, speed_kmh=95.0), inbox.callback("l"))
    light, t_light = inbox.wait("l")
    assert light.ok and light.settings["speed_kmh"] == 95.0
    assert "h1" not in inbox.items  # the light run overtook the heavy one that was running
    (h1, t1), (h2, t2) = inbox.wait("h1"), inbox.wait("h2")
    assert h1.ok and h2.ok and t_light < t1 < t2


def test_a_newer_request_cancels_the_running_one_and_replaces_the_waiting_one(pool):
    inbox = Inbox()
    pool.submit("s", "run", dict(HEAVY, seed=3), inbox.callback("old"))
    time.sleep(0.5)  # most likely running by now; cancelled before it starts, it ends the same way
    pool.submit("s", "run", dict(HEAVY, seed=4), inbox.callback("replaced"))
    pool.submit("s", "run", dict(LIGHT, seed=5), inbox.callback("new"))
    # superseded before it started, or (if the old run's end let the pool start it first)
    # stopped at once by the next request: None either way
    assert inbox.wait("replaced", 60)[0] is None
    assert inbox.wait("old")[0] is None  # stopped at its next progress callback
    new, _ = inbox.wait("new")
    assert new.ok and new.settings["seed"] == 5


def test_runs_above_the_budget_are_refused_before_they_use_a_worker(pool):
    inbox = Inbox()
    assert pool.submit("s", "run", dict(LIGHT, n_vehicles=7), inbox.callback("big")) == "refused"
    outcome, _ = inbox.now("big")
    assert outcome.error == "Too large for this server: Vehicles in the train: this server runs at most 6 " \
                            "vehicles, got 7"
    assert pool.busy_workers() == 0


def test_a_run_over_its_time_budget_is_stopped():
    pool = RunPool(workers=1, budget=RunBudget(max_seconds=0.05)).start(wait=True)
    try:
        inbox = Inbox()
        pool.submit("s", "run", dict(HEAVY, seed=6), inbox.callback("slow"))
        outcome, _ = inbox.wait("slow")
        assert not outcome.ok and "Stopped after 0.05 s" in outcome.error
    finally:
        pool.shutdown()


def test_closing_a_session_stops_its_jobs(pool):
    inbox = Inbox()
    pool.submit("gone", "run", dict(HEAVY, seed=7), inbox.callback("run"))
    pool.submit("gone", "sweep", dict(HEAVY, seed=8), inbox.callback("sweep"), cancel_running=False)
    pool.cancel("gone")  # the run dispatched, the sweep waiting (one heavy job at a time)
    assert inbox.wait("run", 60)[0] is None and inbox.wait("sweep", 60)[0] is None
