"""Reliability of studies under bad input, shared folders, kills and signals.

Refused inputs exit with status 2, one line on stderr, and leave nothing computed; a folder
has one writer; a corrupt or NaN record is computed again; SIGTERM/SIGINT stop a
study process without waiting for its running cases, mark it interrupted and leave no worker process behind; a study
killed with SIGKILL resumes to a bit-identical table.
"""

import copy
import io
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import cloudpickle
import numpy as np
import pandas as pd
import psutil  # a dependency of dask.distributed
import pytest
import tomli_w

from railviz import presets
from railviz.irregularity import RandomProfile
from railviz.studies import (
    OUTPUT_COLUMNS,
    Case,
    FolderBusyError,
    Study,
    StudyDefinitionError,
    check_case,
    load_results,
    paper_factorial,
    run_study,
    runner,
    study_from_toml,
    study_status,
)
from railviz.cli import main as cli_main
from railviz.studies.folder import FolderLock
from railviz.studies.runner import _announce, _unique
from railviz.studies.store import CaseStore, check_key
from railviz.studies.validate import without_file_content
from railviz.vehicle import Train

ROOT = Path(__file__).resolve().parents[1]
cloudpickle.register_pickle_by_value(sys.modules[__name__])


def fake_evaluate(case):
    """A stand-in for the simulator: outputs from the speed and the seed."""
    rng = np.random.default_rng(case.seed + 7)
    base = case.speed * (1.0 + 0.1 * rng.standard_normal())
    return {name: base * (i + 1) for i, name in enumerate(OUTPUT_COLUMNS)} | {
        "dynamic_factor": 1.0 + base / 100}


def fake_study(n=6, **kw):
    return Study(tuple(Case("ETR500", "uic60-rigid-sand", 5.0 * (i + 1),
                            RandomProfile("sncf", seed=1)) for i in range(n)), **kw)


def env():
    return dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


# --------------------------------------------------------------------------------------------
# refused inputs: exit 2, one line, nothing computed
# --------------------------------------------------------------------------------------------
CASE = '[[case]]\nvehicle = "ETR500"\ntrack = "uic60-rigid-sand"\n'
REFUSED_STUDIES = {
    "speed 1e6 km/h": (CASE + "speed_kmh = 1e6\n", r"speed must be in \(0, 200\]"),
    "dt = 1 s": (CASE + "speed_kmh = 100\ndt = 1.0\n", r"dt must be in \(0, "),
    "initial = foo": (CASE + 'speed_kmh = 100\ninitial = "foo"\n', "initial must be"),
    "5 m track": ('[[case]]\nvehicle = "ETR500"\ntrack = { preset = "uic60-rigid-sand", '
                  "length = 5.0 }\nspeed_kmh = 100\n", "track length must be > 15.2 m"),
    "1e9 m track": ('[[case]]\nvehicle = "ETR500"\ntrack = { preset = "uic60-rigid-sand", '
                    "length = 1e9 }\nspeed_kmh = 100\n", r"length must be in \(0, 1500\] \[m\]"),
    "flat on wheel 99": (CASE + "speed_kmh = 100\nirregularity = { kind = \"wheel_flat\", "
                         "depth = 0.0002, length = 0.05, wheel = 99 }\n",
                         r"wheel of the wheel flat must be in \[0, 3\]"),
    "profile shorter than the run": (CASE + 'speed_kmh = 100\nirregularity = { kind = '
                                     '"profile", path = "short.csv" }\n',
                                     "leaves the measured profile"),
    "label changes a column's type": (CASE + 'speed_kmh = 100\nlabels = { speed_kmh = "fast" }\n',
                                      "label 'speed_kmh' must be a finite number"),
    "filter 1e-9 Hz": (CASE + "speed_kmh = 100\nfilter_cutoff = 1e-9\n",
                       r"filter_cutoff must be in \[1, "),
    "1000 x 1000 grid": ('[defaults]\nvehicle = "ETR500"\ntrack = "uic60-rigid-sand"\n[grid]\n'
                         f"speed_kmh = {list(range(1, 1001))}\n"
                         f"dt = {[1e-4 - i * 1e-8 for i in range(1000)]}\n",
                         "1000 x 1000 = 1000000 points"),
    "1e9 samples": (CASE + "speed_kmh = 100\n[study]\nsamples = 1000000000\n",
                    r"n_samples must be an integer in \[1, 100000\]"),
    "100000 modes": (CASE + "speed_kmh = 100\nn_modes = 100000\n",
                          r"n_modes must be an integer in \[1, 5000\]"),
}


def _refused(capsys, argv, pattern, out):
    try:
        code = cli_main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    lines = err.splitlines()
    assert lines[-1].startswith(("railviz: error:", "railviz study")), err
    assert len([ln for ln in lines if "error" in ln]) == 1, err
    assert "Traceback" not in err
    assert __import__("re").search(pattern, lines[-1]), lines[-1]
    assert not out.exists(), "a refused study must leave no folder behind"


@pytest.mark.parametrize("name", list(REFUSED_STUDIES))
def test_refused_study_files(tmp_path, capsys, monkeypatch, name):
    text, pattern = REFUSED_STUDIES[name]
    (tmp_path / "short.csv").write_text("chainage_m,deviation_m\n0,0\n5,0.001\n")
    (tmp_path / "s.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    _refused(capsys, ["study", "run", "s.toml", "--out", "o", "--jobs", "1"], pattern,
             tmp_path / "o")


@pytest.mark.parametrize("argv, pattern", [
    (["study", "paper", "--dt", "1"], r"dt must be in \(0, "),
    (["study", "paper", "--samples", "1000000000"], r"must be an integer in \[1, 100000\]"),
    (["study", "paper", "--modes", "100000"], r"must be an integer in \[1, 5000\]"),
    (["study", "paper", "--n-modes", "0"], r"must be an integer in \[1, 5000\]"),
    (["study", "paper", "--scheduler", "tls://127.0.0.1:8786"], "needs TLS settings"),
    (["study", "paper", "--scheduler", "tcp://127.0.0.1:8786", "--scheduler-security",
      "missing.yaml"], "scheduler security file 'missing.yaml' cannot be read"),
])
def test_refused_command_lines(tmp_path, capsys, monkeypatch, argv, pattern):
    monkeypatch.chdir(tmp_path)
    _refused(capsys, argv + ["--out", "o"], pattern, tmp_path / "o")


def test_empty_out_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(CASE + "speed_kmh = 100\n")
    with pytest.raises(SystemExit) as exc:
        cli_main(["study", "run", "s.toml", "--out", ""])
    assert exc.value.code == 2
    assert "must name a file or folder, got an empty path" in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == ["s.toml"]
    with pytest.raises(StudyDefinitionError, match="empty path"):
        run_study(fake_study(2), "", evaluate=fake_evaluate)


def test_bad_profile_file_is_not_echoed(tmp_path, capsys, monkeypatch):
    secret = "root:x:0:0:SECRET-LINE"
    (tmp_path / "passwd").write_text(f"{secret}\nmore secret text here\n")
    (tmp_path / "s.toml").write_text(
        CASE + 'speed_kmh = 100\nirregularity = { kind = "profile", path = "passwd" }\n')
    monkeypatch.chdir(tmp_path)
    assert cli_main(["study", "run", "s.toml", "--out", "o"]) == 2
    err = capsys.readouterr().err
    assert "passwd, line 1" in err and "content not shown" in err
    assert "SECRET" not in err and "root:x" not in err
    assert without_file_content("p.csv, line 3: values must be finite, got 'nan 1'") == \
        "p.csv, line 3: values must be finite (content not shown)"


def test_record_keys_are_checked_before_they_become_file_names(tmp_path):
    store = CaseStore(tmp_path)
    store.create()
    for key in ("../../etc/x", "a/b", "", "ABCDEF012345", "0123456789abc", None, 5):
        with pytest.raises(ValueError, match="record key must be a case id"):
            store.path(key)
    with pytest.raises(ValueError):
        store.write({"key": "../escape", "status": "ok"})
    assert not (tmp_path.parent / "escape.json").exists()
    assert check_key("0123456789ab") == "0123456789ab"


def test_worker_cannot_write_an_unasked_record(tmp_path):
    def rogue(case):
        raise AssertionError("never called")

    study = fake_study(2)
    real = runner.run_task

    def answer_other(task, evaluate=None):
        rec = real(task, fake_evaluate)
        rec["key"] = "0" * 12
        return rec

    runner_run_task = runner.run_task
    try:
        runner.run_task = answer_other
        with pytest.raises(RuntimeError, match="unknown task"):
            run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=rogue)
    finally:
        runner.run_task = runner_run_task
    assert not (tmp_path / "cases" / ("0" * 12 + ".json")).exists()
    assert json.loads((tmp_path / "meta.json").read_text())["state"] == "error"


# --------------------------------------------------------------------------------------------
# shared folders
# --------------------------------------------------------------------------------------------
def test_second_writer_is_refused_with_a_clear_message(tmp_path, capsys):
    study = fake_study(3)
    folder = tmp_path / "s"
    folder.mkdir()
    with FolderLock(folder):
        with pytest.raises(FolderBusyError, match="is in use by another run"):
            run_study(study, folder, n_jobs=1, progress=False, evaluate=fake_evaluate)
        assert not list(folder.glob("cases/*.json"))
        # status reads while the writer holds the lock
        (folder / "study.toml").write_text(study.to_toml())
        assert study_status(folder).left == 3
    run = run_study(study, folder, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert run.computed == 3


def test_lock_of_a_killed_process_is_free(tmp_path):
    code = textwrap.dedent(f"""
        import sys, time
        from railviz.studies.folder import FolderLock
        FolderLock({str(tmp_path)!r}).acquire()
        print("locked", flush=True)
        time.sleep(60)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], env=env(), stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        assert FolderLock(tmp_path).held_elsewhere()
        with pytest.raises(FolderBusyError, match=rf"pid {proc.pid}"):
            FolderLock(tmp_path).acquire()
    finally:
        proc.kill()
        proc.wait()
    assert not FolderLock(tmp_path).held_elsewhere()
    FolderLock(tmp_path).acquire().release()


def test_cleanup_keeps_a_live_runs_temporary_file(tmp_path):
    store = CaseStore(tmp_path)
    store.create()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        mine = store.cases / f".tmp-{live.pid}-abc.part"
        mine.write_text("half")
        dead = store.cases / ".tmp-999999999-abc.part"
        dead.write_text("half")
        old_style = store.cases / ".tmp-abc.part"
        old_style.write_text("half")
        assert store.clean_temporary() == 2
        assert mine.exists() and not dead.exists() and not old_style.exists()
    finally:
        live.kill()
        live.wait()


def test_different_study_is_refused_unless_forced(tmp_path, capsys):
    run_study(fake_study(3), tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    before = (tmp_path / "study.toml").read_text()
    other = fake_study(3, n_samples=2, seed=3)
    with pytest.raises(StudyDefinitionError, match="holds a different study"):
        run_study(other, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert (tmp_path / "study.toml").read_text() == before
    # extending the same study (more cases) is allowed and reuses what is done
    more = run_study(fake_study(5), tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert (more.computed, more.reused) == (2, 3)
    forced = run_study(other, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate,
                       force=True)
    assert forced.computed == 6
    # a non-empty folder that is not a study folder is not taken over
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "notes.txt").write_text("mine")
    with pytest.raises(StudyDefinitionError, match="not empty and not a study folder"):
        run_study(fake_study(1), tmp_path / "x", evaluate=fake_evaluate)


def test_corrupt_and_nan_records_are_reported_and_recomputed(tmp_path, capsys):
    study = fake_study(5)
    first = run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate).table
    keys = [c.case_id for c in study.cases]
    (tmp_path / "cases" / f"{keys[0]}.json").write_text('{"key": "' + keys[0] + '", "sta')
    rec = json.loads((tmp_path / "cases" / f"{keys[1]}.json").read_text())
    rec["outputs"]["contact_force_N"] = math.nan
    (tmp_path / "cases" / f"{keys[1]}.json").write_text(json.dumps(rec))
    rec = json.loads((tmp_path / "cases" / f"{keys[2]}.json").read_text())
    rec["key"] = keys[3]  # a record copied under another name
    (tmp_path / "cases" / f"{keys[2]}.json").write_text(json.dumps(rec))
    listing = sorted(os.listdir(tmp_path / "cases"))
    status = study_status(tmp_path)  # reads only: no traceback, nothing changed
    assert (status.done, status.left, status.bad) == (2, 3, 3)
    assert sorted(os.listdir(tmp_path / "cases")) == listing
    assert cli_main(["study", "status", str(tmp_path)]) == 0
    assert "3 bad records" in capsys.readouterr().out
    again = run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert (again.computed, again.reused) == (3, 2)
    err = capsys.readouterr().err
    assert "not finite" in err and "unreadable" in err and "does not match" in err
    pd.testing.assert_frame_equal(again.table, first)


def test_records_of_an_older_railviz_are_recomputed_with_one_line_saying_why(tmp_path, capsys):
    # records written before two of today's outputs existed: sound, but short of columns
    study = fake_study(4)
    first = run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate).table
    added = [OUTPUT_COLUMNS[-1], OUTPUT_COLUMNS[-2]]
    for case in study.cases[:3]:
        path = tmp_path / "cases" / f"{case.case_id}.json"
        rec = json.loads(path.read_text())
        for name in added:
            del rec["outputs"][name]
        path.write_text(json.dumps(rec))
    status = study_status(tmp_path)
    assert (status.done, status.left, status.bad, status.outdated) == (1, 3, 0, 3)
    assert cli_main(["study", "status", str(tmp_path)]) == 0
    assert "3 records of an older railviz" in capsys.readouterr().out
    again = run_study(study, tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    assert (again.computed, again.reused) == (3, 1)
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [f"railviz: 3 records in cases/ written by an older railviz lack the "
                     f"outputs {', '.join(sorted(added, key=OUTPUT_COLUMNS.index))}; computing "
                     "them again"]
    pd.testing.assert_frame_equal(again.table, first)
    assert study_status(tmp_path).outdated == 0


def test_status_writes_nothing(tmp_path):
    run_study(fake_study(3), tmp_path, n_jobs=1, progress=False, evaluate=fake_evaluate)
    (tmp_path / "results.csv").unlink()
    stamp = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    assert study_status(tmp_path).done == 3
    assert len(load_results(tmp_path)) == 3
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == stamp
    assert study_status(tmp_path, write=True).done == 3
    assert (tmp_path / "results.csv").is_file()


def test_limits_refuse_before_allocating():
    with pytest.raises(StudyDefinitionError, match=r"at most 100000 tasks"):
        fake_study(3, n_samples=50_000)
    with pytest.raises(ValueError, match=r"length must be in \(0, 1500\] \[m\]"):
        presets.track("uic60-rigid-sand").replace(length=1e9)
    with pytest.raises(ValueError, match=r"n_vehicles must be an integer in \[1, 50\]"):
        Train.of(presets.vehicle("ETR500"), 51)
    with pytest.raises(ValueError, match=r"at most 50 vehicles"):
        Train(vehicles=(presets.vehicle("ETR500"),) * 51, spacing=(30.0,) * 50)
    # the mode cap now holds for the default 2 l / l_s as well
    dense = presets.track("uic60-rigid-sand").replace(length=1000.0, sleeper_spacing=0.3)
    with pytest.raises(StudyDefinitionError, match=r"n_modes must be <= 5000: .* gives 6667"):
        Study((Case("ETR500", dense, 40.0),))
    # within every count limit, but the dense matrices would take more than 2 GiB
    long = presets.track("uic60-rigid-sand").replace(length=1499.0)
    with pytest.raises(StudyDefinitionError, match=r"would need about 2.\d GiB"):
        Study((Case("ETR500", long, 40.0),))


def test_memory_error_in_a_case_is_a_failed_record(tmp_path):
    def hungry(case):
        raise MemoryError("no room")

    run = run_study(fake_study(2), tmp_path, n_jobs=1, progress=False, evaluate=hungry)
    assert run.failed == 2
    assert run.table["error"].str.startswith("MemoryError").all()


# --------------------------------------------------------------------------------------------
# signals and kills on a real study process
# --------------------------------------------------------------------------------------------
def _long_study(path: Path, n_speeds: int, kmh: float, length: float = 30.0) -> Path:
    speeds = ", ".join(f"{kmh + i:g}" for i in range(n_speeds))
    path.write_text(textwrap.dedent(f"""
        [study]
        name = "signal test"
        [defaults]
        vehicle = "C62A"
        track = {{ preset = "uic60-elastic-clay", length = {length} }}
        irregularity = {{ spectrum = "fra5", seed = 2 }}
        [grid]
        speed_kmh = [{speeds}]
    """))
    return path


def _start(toml, out, *extra):
    return subprocess.Popen(
        [sys.executable, "-m", "railviz.cli", "study", "run", str(toml), "--out",
         str(out), *extra], cwd=ROOT, env=env(), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)


def _wait_running(proc, out, timeout=120.0, records=0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        meta = out / "meta.json"
        if meta.is_file() and json.loads(meta.read_text()).get("state") == "running":
            if len(list((out / "cases").glob("*.json"))) >= records:
                return
        time.sleep(0.02)
    raise AssertionError("the study did not start")


def _descendants(pid):
    return psutil.Process(pid).children(recursive=True)


def _gone(procs, timeout=10.0):
    _, alive = psutil.wait_procs(procs, timeout=timeout)
    return alive


# The study's cases never end by themselves: they write a mark that they started, then wait
# for ever. The study can only end by cancelling them, so the test needs no clock to tell a
# prompt stop from one that waits for the running cases (which would hang, caught below).
_BLOCKING_CLI = """
import functools, os, sys, time
from pathlib import Path
from railviz import cli
from railviz.studies import _cli, runner

def wait_for_ever(case):
    Path(os.environ["STARTED"], f"{os.getpid()}-{case.speed}").touch()
    while True:
        time.sleep(1.0)

_cli.run_study = functools.partial(runner.run_study, evaluate=wait_for_ever)
sys.exit(cli.main(sys.argv[1:]))
"""


@pytest.mark.parametrize("sig, jobs", [(signal.SIGTERM, "2"), (signal.SIGINT, "1")])
def test_signal_stops_a_study_without_waiting_for_its_cases_and_marks_it(tmp_path, sig, jobs):
    toml = _long_study(tmp_path / "s.toml", 4, 8.0)
    out, started = tmp_path / "o", tmp_path / "started"
    started.mkdir()
    script = tmp_path / "blocking_cli.py"
    script.write_text(_BLOCKING_CLI)
    proc = subprocess.Popen(
        [sys.executable, str(script), "study", "run", str(toml), "--out", str(out), "--jobs",
         jobs, "--no-progress"], cwd=ROOT, env=dict(env(), STARTED=str(started)),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120.0  # a guard against a hang, not a speed requirement
    while len(list(started.iterdir())) < int(jobs):  # every worker inside a case
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the cases did not start"
        time.sleep(0.02)
    workers = _descendants(proc.pid)
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        for process in [*workers, proc]:  # the cases never end: leave none of them running
            process.kill()
        pytest.fail("the study did not stop: it waits for cases that never end")
    assert proc.returncode == 130, err
    assert f"interrupted by {signal.Signals(sig).name}" in err and "Traceback" not in err
    meta = json.loads((out / "meta.json").read_text())
    assert meta["state"] == "interrupted" and meta["signal"] == signal.Signals(sig).name
    assert (out / "results.csv").is_file()
    status = study_status(out)
    assert status.state == "interrupted" and status.done == 0 and status.left == 4
    assert not _gone(workers), "worker processes left behind"
    assert not FolderLock(out).held_elsewhere()


def _kill_and_resume(tmp_path, kills: int, rng) -> tuple[int, int, bytes]:
    """Kill a study ``kills`` times at random moments of its run, then let it finish.

    Returns the kills after which the folder was readable and held part of the study, the
    kills that landed mid-study (some tasks done, some left), and the final ``results.csv``.
    """
    toml = _long_study(tmp_path / "s.toml", 4, 40.0)
    out = tmp_path / "killed"
    survived = mid_study = 0
    for _ in range(kills):
        proc = _start(toml, out, "--jobs", "1", "--no-progress")
        try:
            _wait_running(proc, out, records=1)  # the first case done: kills land mid-study
            time.sleep(float(rng.uniform(0.0, 1.0)))
        finally:
            proc.send_signal(signal.SIGKILL)  # no chance to clean up: like a lost machine
            proc.wait()
        status = study_status(out)  # readable after every kill, and never a bad record
        survived += status.bad == 0 and status.total == 4
        mid_study += 0 < status.left < 4
    proc = _start(toml, out, "--jobs", "1", "--no-progress")
    proc.communicate(timeout=600)
    assert proc.returncode == 0
    return survived, mid_study, (out / "results.csv").read_bytes()


def _check_kills_then_resume(tmp_path, kills: int, seed: int) -> None:
    """A study killed ``kills`` times with SIGKILL and resumed gives the uninterrupted table."""
    toml = _long_study(tmp_path / "s.toml", 4, 40.0)
    ref = tmp_path / "ref"
    proc = _start(toml, ref, "--jobs", "1", "--no-progress")
    proc.communicate(timeout=600)
    survived, mid_study, resumed = _kill_and_resume(tmp_path, kills, np.random.default_rng(seed))
    assert survived == kills and mid_study >= 1
    assert resumed == (ref / "results.csv").read_bytes()


def test_kill_9_then_resume_gives_a_bit_identical_table(tmp_path):
    _check_kills_then_resume(tmp_path, 2, seed=1)


@pytest.mark.slow
def test_many_kills_then_resume_gives_a_bit_identical_table(tmp_path):
    _check_kills_then_resume(tmp_path, 15, seed=2)


@pytest.mark.slow
def test_sigterm_stops_a_dask_local_cluster_study(tmp_path):
    toml = _long_study(tmp_path / "s.toml", 4, 8.0, length=60.0)
    out = tmp_path / "o"
    proc = _start(toml, out, "--jobs", "2", "--local-cluster", "--no-progress")
    _wait_running(proc, out)
    time.sleep(2.0)
    workers = _descendants(proc.pid)
    assert workers
    proc.send_signal(signal.SIGTERM)
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert json.loads((out / "meta.json").read_text())["state"] == "interrupted"
    assert not _gone(workers, timeout=20), "Dask worker processes left behind"


# --------------------------------------------------------------------------------------------
# fuzz: study files mutated at random are either valid studies or refused with one message
# --------------------------------------------------------------------------------------------
BAD_VALUES = [-1, 0, 1, -1e300, 1e300, 1e-300, math.nan, math.inf, -math.inf, 2**63, 10**30,
              "", "foo", "none", "fast", True, [], [1, 2], {}, {"a": 1}, 0.5, 1e6, 1e-9, 5.0]
BASE = {
    "study": {"name": "fuzz", "samples": 2, "seed": 1},
    "defaults": {"vehicle": "ETR500", "track": "uic60-rigid-sand",
                 "irregularity": {"spectrum": "sncf", "seed": 2}},
    "grid": {"speed_kmh": [100.0, 120.0]},
    "case": [{"vehicle": "C62A", "track": {"preset": "uic60-elastic-clay", "length": 40.0},
              "speed": 20.0, "dt": 1e-4, "n_modes": 100, "initial": "rest",
              "labels": {"fastener": "elastic"},
              "irregularity": [{"kind": "dipped_joint", "depth": 0.002, "length": 0.4,
                                "position": 20.0},
                               {"kind": "wheel_flat", "depth": 0.0002, "length": 0.05}]}],
}


def _places(doc, path=()):
    """Every (container, key) of a nested study document."""
    items = doc.items() if isinstance(doc, dict) else enumerate(doc)
    for key, value in items:
        yield doc, key
        if isinstance(value, (dict, list)):
            yield from _places(value, path + (key,))


def _mutate(rng) -> dict:
    doc = copy.deepcopy(BASE)
    for _ in range(int(rng.integers(1, 4))):
        places = list(_places(doc))
        container, key = places[int(rng.integers(len(places)))]
        action = rng.integers(3)
        if action == 0 and isinstance(container, dict):
            del container[key]
        elif action == 1 and isinstance(container, dict):
            value = BAD_VALUES[int(rng.integers(len(BAD_VALUES)))]
            container[f"extra_{int(rng.integers(9))}"] = value
        else:
            container[key] = BAD_VALUES[int(rng.integers(len(BAD_VALUES)))]
    return doc


def fuzz_study_files(n: int, seed: int) -> tuple[int, int]:
    """Try ``n`` mutated study files; returns (tried, refused). Any other outcome raises."""
    rng = np.random.default_rng(seed)
    refused = 0
    for _ in range(n):
        doc = _mutate(rng)
        try:
            text = tomli_w.dumps(doc)
        except (TypeError, ValueError):  # not expressible in TOML: not an input
            text = "not = [toml"
        try:
            study = study_from_toml(text, source="fuzz.toml")
        except StudyDefinitionError as exc:
            message = str(exc)
            assert message.startswith("fuzz.toml"), message
            refused += 1
            continue
        for case in study.cases:  # accepted: every case would start
            check_case(case)
    return n, refused


def test_fuzzed_study_files_are_refused_cleanly():
    tried, refused = fuzz_study_files(150, seed=0)
    assert tried == 150 and 0 < refused < tried


@pytest.mark.slow
def test_fuzzed_study_files_are_refused_cleanly_many():
    tried, refused = fuzz_study_files(3000, seed=1)
    assert 0 < refused < tried


def test_large_request_prints_an_estimate_small_one_does_not():
    big, small = io.StringIO(), io.StringIO()
    study = Study(tuple(paper_factorial()), n_samples=100)
    _announce(_unique(study.tasks()), 2, big)
    _announce(_unique(Study(tuple(paper_factorial())).tasks()), 2, small)
    assert big.getvalue().startswith("railviz: 6400 runs") and "core-hours" in big.getvalue()
    assert "MiB per worker" in big.getvalue() and small.getvalue() == ""
