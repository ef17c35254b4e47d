"""Studies with the real solver: Dask equality, seeds, refused cases, CLI (kills and signals:
test_reliability.py).

Kept quick with few cases of the ETR 500 (the fastest paper vehicle) at the higher speeds;
the whole 64-case study at the paper's settings is marked slow.
"""

import argparse
import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from dask import distributed

import railviz
from railviz import presets
from railviz.result import ABSOLUTE_OUTPUTS
from railviz.studies import (
    OUTPUT_COLUMNS,
    Case,
    Study,
    StudyDefinitionError,
    load_results,
    paper_factorial,
    run_cases,
    run_study,
)
from railviz.cli import main as cli_main
from railviz.studies._cli import register



@pytest.fixture(scope="module")
def small_cases():
    # 8 paper cases: ETR500, both fasteners and grounds, both spectra, 144 km/h
    return paper_factorial(vehicles=["ETR500"], speeds_kmh=[144.0])


def test_small_paper_study_plausible(tmp_path, small_cases):
    run = run_study(Study(tuple(small_cases)), tmp_path, n_jobs=2, progress=False)
    table = run.table
    assert run.computed == 8 and run.failed == 0
    assert table["status"].eq("ok").all()
    for name in OUTPUT_COLUMNS:
        assert np.isfinite(table[name]).all()
    # absolute maxima are positive; an increment over the quasi-static value may be negative
    # when the wheels pass the measuring point unloaded by a long wave
    for name in ABSOLUTE_OUTPUTS:
        assert (table[name] > 0).all()
    # the static wheel load of the ETR500 on one rail is ~58 kN; peaks a little above
    static = 9.81 * (29670 / 8 + 6250 / 4 + 1580 / 2)
    assert (table["contact_force_N"] > static).all()
    assert (table["contact_force_N"] < 2 * static).all()
    assert (table["dynamic_factor"] > 1.0).all()
    # the stiff (rigid) fastener gives a smaller rail deflection than the elastic one
    g = table.groupby("fastener")["rail_displacement_m"].mean()
    assert g["rigid"] < g["elastic"]


def test_same_seeds_same_numbers_and_other_seeds_differ(small_cases):
    cases = small_cases[:2]
    a = run_cases(cases, n_samples=2, seed=3, n_jobs=1)
    b = run_cases(cases, n_samples=2, seed=3, n_jobs=2)
    pd.testing.assert_frame_equal(a, b)
    c = run_cases(cases, n_samples=2, seed=4, n_jobs=1)
    assert not np.allclose(a["wheel_displacement_m"], c["wheel_displacement_m"])
    # sample k of a Monte Carlo study equals a plain run with that seed
    one = run_cases([cases[0].with_seed(int(a["seed"].iloc[1]))], n_jobs=1)
    assert one["contact_force_N"].iloc[0] == a["contact_force_N"].iloc[1]


def test_case_that_cannot_start_refuses_the_study_before_anything_runs(tmp_path, small_cases):
    # each fails one of simulate's own checks; a study holding it is refused as a whole
    bad_train = Case("ETR500", "uic60-rigid-sand", 30.0, "sncf", n_vehicles=3)
    bad_dt = Case("ETR500", "uic60-rigid-sand", 30.0, "sncf", dt=1e-2, filter_cutoff=None)
    for bad, message in ((bad_train, "track length must be > 55.7 m"),
                         (bad_dt, r"dt must be in \(0, ")):
        with pytest.raises(StudyDefinitionError, match=rf"cases\[1\] \(case {bad.case_id}\): "
                           + message):
            Study((small_cases[0], bad, small_cases[1]))


def test_case_with_a_set_length_too_short_says_what_a_study_can_do(small_cases):
    """A length a case sets is run as given; too short for every wheel to pass mid-track in
    the measuring window, the study is refused naming the shortest length and the length in
    whole sleeper bays, not simulate's fit_length, which a case cannot pass."""
    preset = presets.track("uic60-rigid-sand")
    short = Case("ETR500", preset.replace(length=25.2), 30.0, "sncf")
    train = short.train()
    need = railviz.simulation.shortest_section(short.resolved_track(), train)
    bays = math.ceil(need / preset.sleeper_spacing - 1e-9) * preset.sleeper_spacing
    assert need > 25.2
    with pytest.raises(StudyDefinitionError) as info:
        Study((small_cases[0], short))
    message = str(info.value)
    assert f"cases[1] (case {short.case_id}): length must be >= {need:.4g} m" in message
    assert f"raise the track's length to at least {bays:g} m" in message
    assert "railviz.fit_track(" in message and "fit_length" not in message
    # the case with the length raised so is accepted; simulate's own message is unchanged
    Study((short.replace(track=preset.replace(length=bays)),))
    with pytest.raises(ValueError, match="fit_length=True lengthens"):
        railviz.simulation.check_run(train, short.resolved_track(), 30.0)


def test_local_cluster_gives_the_same_table(tmp_path, small_cases):
    study = Study(tuple(small_cases[:4]), n_samples=2, seed=1)
    local = run_study(study, tmp_path / "local", n_jobs=2, progress=False).table
    dask = run_study(study, tmp_path / "dask", n_jobs=2, local_cluster=True, progress=False)
    assert dask.backend.startswith("dask-local-cluster")
    pd.testing.assert_frame_equal(dask.table, local)


def test_scheduler_address_gives_the_same_table(tmp_path, small_cases):
    cases = small_cases[4:6]
    local = run_cases(cases, n_jobs=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None,
                                  processes=True) as cluster:
        remote = run_cases(cases, scheduler=cluster.scheduler_address)
    pd.testing.assert_frame_equal(remote, local)


def _write_toml(path, n_speeds=6, vehicle="ETR500", first_kmh=90):
    speeds = ", ".join(str(first_kmh + 10 * i) for i in range(n_speeds))
    path.write_text(textwrap.dedent(f"""
        [study]
        name = "kill test"
        [defaults]
        vehicle = "{vehicle}"
        track = "uic60-elastic-clay"
        irregularity = {{ spectrum = "fra5", seed = 2 }}
        [grid]
        speed_kmh = [{speeds}]
    """))
    return path


def test_cli_run_status_and_errors(tmp_path, capsys):
    toml = _write_toml(tmp_path / "s.toml", n_speeds=2)
    assert cli_main(["study", "run", str(toml), "--out", str(tmp_path / "o"), "--jobs", "1",
                     "--no-progress", "--samples", "2", "--seed", "5"]) == 0
    out = capsys.readouterr().out
    assert "4 done, 0 failed, 0 left (of 4)" in out
    table = load_results(tmp_path / "o")
    assert len(table) == 4 and table["sample"].tolist() == [0, 1, 0, 1]
    assert (tmp_path / "o" / "summary.csv").is_file()

    assert cli_main(["study", "status", str(tmp_path / "o")]) == 0
    assert "4 done, 0 failed, 0 left" in capsys.readouterr().out
    # rerun: nothing computed
    assert cli_main(["study", "resume", str(tmp_path / "o"), "--jobs", "1",
                     "--no-progress"]) == 0
    assert "computed 0, reused 4" in capsys.readouterr().out

    bad = tmp_path / "bad.toml"
    bad.write_text("[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\nspeed = -1\n")
    assert cli_main(["study", "run", str(bad), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "speed must be > 0 [m/s]" in err
    assert cli_main(["study", "status", str(tmp_path / "nothing")]) == 2
    assert "not a study folder" in capsys.readouterr().err
    assert cli_main(["study", "run", str(tmp_path / "missing.toml"), "--out", "x"]) == 2


def test_cli_register_into_a_parser():
    parser = argparse.ArgumentParser(prog="railviz")
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["study", "paper", "--out", "x", "--jobs", "2", "--local-cluster",
                              "--samples", "3", "--seed", "1"])
    assert callable(args.func) and args.jobs == 2 and args.local_cluster and args.samples == 3
    with pytest.raises(SystemExit) as info:
        parser.parse_args(["study", "paper", "--out", "x", "--jobs", "0"])
    assert info.value.code == 2


@pytest.mark.slow
def test_paper_study_64_cases_at_paper_settings(tmp_path):
    study = Study(tuple(paper_factorial()), name="paper")
    run = run_study(study, tmp_path, progress=False)
    table = load_results(tmp_path)
    assert run.computed == 64 and len(table) == 64 and table["status"].eq("ok").all()
    assert table["case_id"].nunique() == 64
    assert set(table["irregularity_code"]) == {1, 2}
    assert (table["dynamic_factor"] > 1.0).all()
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["n_tasks"] == 64 and meta["state"] == "finished"


def test_cli_help_shows_defaults_and_one_spelling(capsys):
    with pytest.raises(SystemExit):
        cli_main(["study", "paper", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: 0.0001)" in text and "(default: -1)" in text and "(default: 5)" in text
    assert "--modes K" in text and "--n-modes" not in text  # the old spelling: hidden alias
    assert "(default: None)" not in text and "(default: False)" not in text
