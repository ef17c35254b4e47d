"""A case's warnings stay with that case: cases in threads side by side, and error filters.

The stand-in simulation warns for some cases only, each with a message naming its speed, so
a record holding another case's message, or missing its own, is seen at once.
"""

import ast
import logging
import sys
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cloudpickle
import pytest

import railviz
from railviz._validation import RailvizWarning
from railviz._warnings import collecting, warn
from railviz.irregularity import RandomProfile
from railviz.studies import Case, Study, run_cases, run_study
from railviz.studies.runner import run_task
from railviz.studies.store import CaseStore

from test_studies_runner import fake_evaluate

# worker processes (loky) get this module's functions by value, not by import
cloudpickle.register_pickle_by_value(sys.modules[__name__])

SPEEDS = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
WARNING_SPEEDS = (10.0, 25.0, 30.0)  # the cases that warn


def message_of(speed):
    return f"the case at {speed:g} m/s warns"


def warns(case) -> bool:
    return case.speed in WARNING_SPEEDS


def make_study():
    return Study(tuple(Case("ETR500", "uic60-rigid-sand", v, RandomProfile("sncf", seed=1))
                       for v in SPEEDS))


def own_warnings(records) -> dict:
    """speed -> the warnings its record holds ([] for none)."""
    return {rec["speed"]: rec.get("warnings", []) for rec in records}


def expected() -> dict:
    return {v: [message_of(v)] if v in WARNING_SPEEDS else [] for v in SPEEDS}


class Lockstep:
    """Evaluate whose cases all run at once: each waits until every case has started, warns
    (or not), then waits until every case has warned before it returns."""

    def __init__(self, n):
        self.barrier = threading.Barrier(n, timeout=60)

    def __call__(self, case):
        self.barrier.wait()
        if warns(case):
            warn(message_of(case.speed))
        self.barrier.wait()
        return fake_evaluate(case)


def test_cases_running_at_once_in_threads_keep_their_own_warnings():
    tasks = make_study().tasks()
    evaluate = Lockstep(len(tasks))
    with ThreadPoolExecutor(len(tasks)) as pool:
        records = list(pool.map(lambda t: run_task(t, evaluate), tasks))
    assert [r["status"] for r in records] == ["ok"] * len(tasks)
    got = own_warnings({**r, "speed": t.case.speed} for t, r in zip(tasks, records))
    assert got == expected()


def staggered_evaluate(case):
    """Warns a little after starting, so that cases on two threads overlap."""
    time.sleep(0.02)
    if warns(case):
        warn(message_of(case.speed))
    time.sleep(0.02)
    return fake_evaluate(case)


def test_a_threaded_dask_worker_keeps_each_cases_warnings(tmp_path):
    from dask.distributed import LocalCluster  # seconds to import: only for this test

    study = make_study()
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        with warnings.catch_warnings(record=True) as shown:
            warnings.simplefilter("always")
            run = run_study(study, tmp_path, scheduler=cluster.scheduler_address,
                            progress=False, evaluate=staggered_evaluate)
    assert run.computed == len(SPEEDS) and run.failed == 0
    speeds = {c.case_id: c.speed for c in study.cases}
    records = CaseStore(tmp_path).read_all().values()
    assert own_warnings({**r, "speed": speeds[r["case_id"]]} for r in records) == expected()
    ours = sorted(str(w.message) for w in shown if issubclass(w.category, RailvizWarning))
    assert ours == sorted(message_of(v) for v in WARNING_SPEEDS)  # each once


def test_collectors_nest_and_warn_outside_one_is_a_python_warning():
    with collecting() as outer:
        warn("outer")
        with collecting() as inner:
            warn("inner\n   on two lines")
            warn("inner   on two lines")  # the same, said again
        warn("outer")
    assert (outer, inner) == (["outer"], ["inner on two lines"])
    with pytest.warns(RailvizWarning, match="outside") as caught:
        warn("outside", stacklevel=1)
    assert caught[0].filename == __file__  # the line that called warn


def simple_warning_evaluate(case):
    if warns(case):
        warn(message_of(case.speed))
    return fake_evaluate(case)


@pytest.mark.parametrize("jobs", [1, 2])
def test_an_error_filter_fails_only_the_warning_cases(tmp_path, jobs):
    study = make_study()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RailvizWarning)
        run = run_study(study, tmp_path, n_jobs=jobs, progress=False,
                        evaluate=simple_warning_evaluate)
    assert run.computed == len(SPEEDS) and run.failed == len(WARNING_SPEEDS)
    table = run.table.set_index("speed_m_s")
    for v in SPEEDS:
        if v in WARNING_SPEEDS:
            assert table.loc[v, "status"] == "failed"
            assert table.loc[v, "error"] == f"RailvizWarning: {message_of(v)}"
            assert table.loc[v, "contact_force_N"] != table.loc[v, "contact_force_N"]  # NaN
        else:
            assert table.loc[v, "status"] == "ok" and table.loc[v, "error"] == ""
    # the failures are recorded as any failing case's: a rerun keeps them unless asked
    records = CaseStore(tmp_path).read_all()
    failed = [r for r in records.values() if r["status"] == "failed"]
    assert len(failed) == len(WARNING_SPEEDS) and all(r["outputs"] == {} for r in failed)
    assert run_study(study, tmp_path, n_jobs=1, progress=False,
                     evaluate=simple_warning_evaluate).computed == 0


def test_an_error_filter_for_one_message_fails_only_its_case():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RailvizWarning)  # the others are not shown
        warnings.filterwarnings("error", message=message_of(25.0), category=RailvizWarning)
        table = run_cases(make_study().cases, n_jobs=1, evaluate=simple_warning_evaluate)
    failed = table[table["status"] == "failed"]
    assert failed["speed_m_s"].tolist() == [25.0]
    assert failed["error"].tolist() == [f"RailvizWarning: {message_of(25.0)}"]


def test_railviz_warns_only_through_its_own_function():
    # a warnings.warn of railviz's own would bypass the case's collector
    package = Path(railviz.__file__).parent
    direct = []
    for path in sorted(package.rglob("*.py")):
        if path.name == "_warnings.py" and path.parent == package:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and node.attr in ("warn", "warn_explicit")
                    and isinstance(node.value, ast.Name) and node.value.id == "warnings"):
                direct.append((path.relative_to(package).as_posix(), node.attr))
    # only the runner, which shows the warnings that records bring back
    assert direct == [("studies/runner.py", "warn_explicit")]
