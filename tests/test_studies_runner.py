"""Runner and storage with a cheap stand-in for the simulation (fast, no numerical model).

The stand-in ``fake_evaluate`` is a deterministic function of the case and its seed; it fails
for speeds above 60 m/s and can be told (through an environment variable) to interrupt.
"""

import json
import os
import subprocess
import sys
import warnings

import cloudpickle
import dask
import numpy as np
import pandas as pd
import pytest

from railviz.irregularity import RandomProfile
from railviz.studies import (
    StudyDefinitionError,
    OUTPUT_COLUMNS,
    Case,
    Study,
    convergence,
    load_results,
    run_cases,
    run_study,
    study_status,
    summarize,
)
from railviz._files import atomic_write_text
from railviz._validation import RailvizWarning
from railviz._warnings import warn
from railviz.studies.store import CaseStore

# worker processes (loky, Dask) get this module's functions by value, not by import
cloudpickle.register_pickle_by_value(sys.modules[__name__])

STOP_AFTER = "RAILVIZ_TEST_STOP_AFTER"


def fake_evaluate(case):
    if case.speed > 60.0:
        raise ValueError(f"speed must be <= 60 [m/s] in this stand-in, got {case.speed!r}")
    rng = np.random.default_rng(case.seed + 12345)
    base = case.speed * (1.0 + 0.1 * rng.standard_normal())
    return {name: base * (i + 1) for i, name in enumerate(OUTPUT_COLUMNS)} | {
        "dynamic_factor": 1.0 + base / 100, "report": {"steps": 1}}


class Interrupter:
    """Evaluate that raises KeyboardInterrupt (as Ctrl-C would) after ``n`` cases."""

    def __init__(self, n):
        self.n = n
        self.calls = 0

    def __call__(self, case):
        if self.calls >= self.n:
            raise KeyboardInterrupt
        self.calls += 1
        return fake_evaluate(case)


def make_study(n=8, **kw):
    cases = [Case("ETR500", "uic60-rigid-sand", 5.0 * (i + 1), RandomProfile("sncf", seed=1))
             for i in range(n)]
    return Study(tuple(cases), **kw)


def without_timing(df):
    return df.reset_index(drop=True)


def test_run_study_writes_folder_and_table(tmp_path):
    study = make_study(6, name="fake")
    run = run_study(study, tmp_path / "s", n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert (run.computed, run.reused, run.failed) == (6, 0, 0)
    folder = tmp_path / "s"
    assert sorted(p.name for p in folder.iterdir()) == [".lock", "cases", "meta.json",
                                                        "results.csv", "study.toml"]
    # readable by others, as open() would make them under the process's umask
    mask = os.umask(0)
    os.umask(mask)
    for path in [*folder.glob("*.*"), *folder.glob("cases/*.json")]:
        assert path.stat().st_mode & 0o777 == 0o666 & ~mask, path
    assert len(list((folder / "cases").glob("*.json"))) == 6
    meta = json.loads((folder / "meta.json").read_text())
    assert {"railviz_version", "date", "python", "numpy"} <= set(meta)
    assert meta["state"] == "finished" and meta["computed"] == 6
    table = load_results(folder)
    pd.testing.assert_frame_equal(table, run.table)
    assert list(table["case_id"]) == [c.case_id for c in study.cases]  # study order
    assert table["speed_m_s"].tolist() == [5.0 * (i + 1) for i in range(6)]
    assert table["status"].eq("ok").all() and table["error"].eq("").all()
    assert table["sample"].dtype == np.int64 and table["seed"].dtype == np.int64
    # a rerun recomputes nothing
    again = run_study(study, folder, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert (again.computed, again.reused) == (0, 6)
    pd.testing.assert_frame_equal(again.table, table)


def test_failing_case_recorded_and_others_finish(tmp_path):
    study = make_study(14)  # speeds 65 and 70 m/s fail in the stand-in
    run = run_study(study, tmp_path, n_jobs=2, progress=False, evaluate=fake_evaluate)
    assert run.failed == 2 and run.computed == 14
    failed = run.table[run.table["status"] == "failed"]
    assert failed["speed_m_s"].tolist() == [65.0, 70.0]
    assert failed["error"].str.startswith("ValueError: speed must be <= 60").all()
    assert failed["contact_force_N"].isna().all()
    assert run.table[run.table["status"] == "ok"]["contact_force_N"].notna().all()
    rec = CaseStore(tmp_path).read(failed["case_id"].iloc[0])
    assert rec["status"] == "failed" and "Traceback" in rec["traceback"]
    status = study_status(tmp_path)
    assert (status.done, status.failed, status.left) == (12, 2, 0)
    # failures are results: not recomputed unless asked
    assert run_study(study, tmp_path, n_jobs=1, progress=False,
                     evaluate=fake_evaluate).computed == 0
    assert run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate,
                     retry_failed=True).computed == 2


def test_interrupt_and_resume_gives_the_same_table(tmp_path):
    study = make_study(10)
    full = run_study(study, tmp_path / "full", n_jobs=1, progress=False,
                     evaluate=fake_evaluate).table

    with pytest.raises(KeyboardInterrupt):
        run_study(study, tmp_path / "cut", n_jobs=1, progress=False, evaluate=Interrupter(4))
    status = study_status(tmp_path / "cut")
    assert (status.done, status.failed, status.left) == (4, 0, 6)
    partial = load_results(tmp_path / "cut")
    assert len(partial) == 4
    assert json.loads((tmp_path / "cut" / "meta.json").read_text())["state"] == "interrupted"

    resumed = run_study(study, tmp_path / "cut", n_jobs=2, progress=False,
                        evaluate=fake_evaluate)
    assert (resumed.computed, resumed.reused) == (6, 4)
    pd.testing.assert_frame_equal(resumed.table, full)
    pd.testing.assert_frame_equal(load_results(tmp_path / "cut"), full)


def test_subset_then_whole_study_recomputes_only_missing(tmp_path):
    study = make_study(9)
    sub = study.replace(cases=study.cases[::2])
    assert run_study(sub, tmp_path, n_jobs=1, progress=False,
                     evaluate=fake_evaluate).computed == 5
    run = run_study(study, tmp_path, n_jobs=2, progress=False, evaluate=fake_evaluate)
    assert (run.computed, run.reused) == (4, 5)


def test_half_written_files_never_count(tmp_path):
    study = make_study(3)
    store = CaseStore(tmp_path)
    store.create()
    key = study.cases[0].case_id
    # a killed writer leaves a temporary file; a corrupt result file is not a result either
    (store.cases / f".tmp-{key}.part").write_text('{"key": "')
    (store.cases / f"{study.cases[1].case_id}.json").write_text('{"key": "x", "stat')
    assert store.read_all() == {}
    run = run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert run.computed == 3
    assert not list(store.cases.glob(".tmp-*"))


def test_atomic_write_replaces_whole_file(tmp_path):
    path = tmp_path / "f.txt"
    atomic_write_text(path, "old")
    atomic_write_text(path, "new content")
    assert path.read_text() == "new content"
    assert os.listdir(tmp_path) == ["f.txt"]


def test_backends_give_identical_tables(tmp_path):
    study = make_study(14, n_samples=3, seed=4)
    serial = run_cases(study, n_jobs=1, evaluate=fake_evaluate)
    loky = run_cases(study, n_jobs=2, evaluate=fake_evaluate)
    pd.testing.assert_frame_equal(serial, loky)
    assert len(serial) == 42 and serial["status"].eq("failed").sum() == 6


def test_run_cases_in_memory_keeps_order_and_seeds():
    study = make_study(4)
    table = run_cases(list(reversed(study.cases)), n_jobs=1, evaluate=fake_evaluate)
    assert table["speed_m_s"].tolist() == [20.0, 15.0, 10.0, 5.0]
    mc = run_cases(study.cases, n_samples=5, seed=9, n_jobs=1, evaluate=fake_evaluate)
    assert len(mc) == 20 and mc["sample"].tolist()[:5] == [0, 1, 2, 3, 4]
    assert mc.groupby("sample")["seed"].nunique().eq(1).all()   # common random numbers
    again = run_cases(study.cases, n_samples=5, seed=9, n_jobs=2, evaluate=fake_evaluate)
    pd.testing.assert_frame_equal(mc, again)
    other = run_cases(study.cases, n_samples=5, seed=10, n_jobs=1, evaluate=fake_evaluate)
    assert not np.allclose(other["contact_force_N"], mc["contact_force_N"])


def test_monte_carlo_summary_and_convergence(tmp_path):
    study = make_study(2, n_samples=20, seed=1, percentiles=(5, 50, 95))
    run = run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert len(run.table) == 40
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert len(summary) == 2 * len(OUTPUT_COLUMNS)
    assert summary["case_id"].unique().tolist() == [c.case_id for c in study.cases]
    assert summary["output"].tolist()[:len(OUTPUT_COLUMNS)] == list(OUTPUT_COLUMNS)
    assert {"case_id", "output", "n", "mean", "std", "sem", "p5", "p50", "p95"} <= set(summary)
    one = run.table[run.table["case_id"] == study.cases[0].case_id]["contact_force_N"]
    row = summary[(summary["case_id"] == study.cases[0].case_id)
                  & (summary["output"] == "contact_force_N")].iloc[0]
    assert row["n"] == 20
    assert row["mean"] == pytest.approx(one.mean())
    assert row["std"] == pytest.approx(one.std(ddof=1))
    assert row["p95"] == pytest.approx(np.percentile(one, 95))
    conv = convergence(run.table)
    c = conv[(conv["case_id"] == study.cases[0].case_id) & (conv["output"] == "contact_force_N")]
    assert c["n_samples"].tolist() == list(range(1, 21))
    assert c["mean"].iloc[-1] == pytest.approx(one.mean())
    assert c["mean"].iloc[4] == pytest.approx(one.iloc[:5].mean())
    assert c["sem"].iloc[-1] == pytest.approx(one.std(ddof=1) / np.sqrt(20))
    assert np.isnan(c["sem"].iloc[0])
    assert (tmp_path / "convergence.csv").is_file()
    pd.testing.assert_frame_equal(summarize(run.table), summary, check_dtype=False)


def test_adding_samples_reuses_the_first(tmp_path):
    small = make_study(3, n_samples=2, seed=8)
    run_study(small, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    run = run_study(small.replace(n_samples=5), tmp_path, n_jobs=1, progress=False,
                    evaluate=fake_evaluate)
    assert (run.computed, run.reused) == (9, 6)
    # another seed is another study: refused, unless forced (the old records stay valid)
    with pytest.raises(StudyDefinitionError, match="holds a different study"):
        run_study(small.replace(seed=9), tmp_path, n_jobs=1, progress=False,
                  evaluate=fake_evaluate)
    changed_seed = run_study(small.replace(seed=9), tmp_path, n_jobs=1, progress=False,
                             evaluate=fake_evaluate, force=True)
    assert changed_seed.computed == 6
    assert len(list((tmp_path / "cases").glob("*.json"))) == 21


def test_bad_runner_arguments(tmp_path):
    with pytest.raises(ValueError, match="n_jobs must be"):
        run_cases(make_study(2), n_jobs=0, evaluate=fake_evaluate)
    with pytest.raises(ValueError, match="either scheduler or local_cluster"):
        run_cases(make_study(2), scheduler="tcp://127.0.0.1:1", local_cluster=True)
    with pytest.raises(ValueError, match="study must be a Study"):
        run_study([1, 2], tmp_path)


class KillWorker:
    """Evaluate that kills the worker process running the case at ``speed``."""

    def __init__(self, speed):
        self.speed = speed
        self.parent = os.getpid()

    def __call__(self, case):
        if case.speed == self.speed and os.getpid() != self.parent:
            os._exit(1)  # the worker dies, as on a lost machine or an out-of-memory kill
        return fake_evaluate(case)


def test_lost_loky_worker_keeps_results_and_resumes(tmp_path):
    study = make_study(8)
    run = run_study(study, tmp_path, n_jobs=2, progress=False, evaluate=KillWorker(15.0))
    assert run.lost >= 1 and run.failed == 0
    assert run.computed + run.lost == 8
    assert "Terminated" in run.backend_error or "Error" in run.backend_error
    assert study_status(tmp_path).left == run.lost
    again = run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert (again.computed, again.reused) == (run.lost, run.computed)
    full = run_cases(study, n_jobs=1, evaluate=fake_evaluate)
    pd.testing.assert_frame_equal(again.table, full)


def test_run_cases_refuses_to_drop_lost_tasks():
    # an in-memory run (the Sobol bridge uses it) must not return a shorter table
    with pytest.raises(RuntimeError, match="tasks were lost"):
        run_cases(make_study(8), n_jobs=2, evaluate=KillWorker(15.0))


def test_lost_dask_worker_keeps_the_others(tmp_path):
    study = make_study(6)
    # distributed's defaults first: leaving a config.set that made the "distributed" key
    # removes the whole key, and with it the defaults of every later cluster in this process
    import dask.distributed  # noqa: F401
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        run = run_study(study, tmp_path, n_jobs=2, local_cluster=True, progress=False,
                        evaluate=KillWorker(15.0))
    # the task that killed its worker is lost, and so may be one that ran beside it
    assert run.lost >= 1 and run.computed + run.lost == 6 and run.failed == 0
    assert "KilledWorker" in run.backend_error
    assert study_status(tmp_path).left == run.lost
    again = run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert (again.computed, again.reused) == (run.lost, run.computed)


def warning_evaluate(case):
    """The stand-in, warning twice per case the same way (as a simulation may)."""
    for _ in range(2):  # railviz warns through its own function
        warn(f"a warning of every case\n  on two lines (speed > {4.0} m/s)", stacklevel=2)
    warnings.warn("another library's warning", DeprecationWarning, stacklevel=2)
    return fake_evaluate(case)


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_cases_warnings_travel_in_its_record_and_show_once(tmp_path, jobs):
    study = make_study(4)
    with warnings.catch_warnings(record=True) as shown:
        warnings.simplefilter("always")
        run = run_study(study, tmp_path, n_jobs=jobs, progress=False, evaluate=warning_evaluate)
    assert run.computed == 4 and run.failed == 0
    message = "a warning of every case on two lines (speed > 4.0 m/s)"
    records = CaseStore(tmp_path).read_all()
    assert [rec["warnings"] for rec in records.values()] == [[message]] * 4
    ours = [str(w.message) for w in shown if issubclass(w.category, RailvizWarning)]
    assert ours == [message]  # once for the run, not per case
    if jobs == 1:  # in this process another library's warning is raised as it was
        assert any(w.category is DeprecationWarning for w in shown)


def test_each_run_shows_its_warnings_again_under_the_default_filter(tmp_path):
    with warnings.catch_warnings(record=True) as shown:
        warnings.simplefilter("default")  # Python's own: once per place, unless the place is new
        for folder in ("a", "b"):
            run_study(make_study(2), tmp_path / folder, n_jobs=1, progress=False, evaluate=warning_evaluate)
    ours = [w for w in shown if issubclass(w.category, RailvizWarning)]
    assert len(ours) == 2  # once per run
    assert ours[0].filename == "railviz study"  # no railviz source line to print beside it


def test_study_command_prints_a_cases_warning_once_on_one_line(tmp_path):
    # a real simulation in loky workers: a wheel flat whose radius is not the wheel's warns
    toml = tmp_path / "w.toml"
    toml.write_text(
        '[defaults]\nvehicle = "C62A"\ntrack = { preset = "uic60-rigid-sand", length = 36.6 }\n'
        'irregularity = { kind = "wheel_flat", depth = 0.0002, length = 0.05, '
        "wheel_radius = 0.3 }\nn_modes = 40\n[grid]\nspeed_kmh = [40, 50]\n")
    proc = subprocess.run(
        [sys.executable, "-m", "railviz.cli", "study", "run", str(toml), "--out",
         str(tmp_path / "o"), "--jobs", "2", "--no-progress"],
        capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("railviz: warning: the wheel flat's "
                                                   "wheel_radius (0.3 m) differs"), lines
