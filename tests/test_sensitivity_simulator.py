"""Sobol indices of the simulator as a resumable study; the in-memory simulator bridge."""

import json
import pickle

import numpy as np
import pandas as pd
import pytest

from railviz import cli
from railviz.sensitivity import (
    INPUTS,
    SobolModel,
    estimate_run_time,
    load_simulator_precomputed,
    load_simulator_sobol,
    paper_input_bounds,
    saltelli_design,
    simulator_sobol,
    simulator_sobol_study,
    sobol_model,
)
from railviz.sensitivity.simulator import SECONDS_PER_STEP_MODE, SIMULATOR_OUTPUTS
from railviz.simulation import run_layout
from railviz.studies import OUTPUT_COLUMNS, StudyDefinitionError, load_results
from railviz.testing import synthetic_study_table

# A fast, coarse simulator setting for the tests: the physics is checked elsewhere.
FAST = dict(n_modes=40)


def fake_evaluate(case):
    """Stands in for the simulator: known drivers (speed, then subgrade stiffness)."""
    x = case.inputs()
    y = 3.0 * x["speed_m_s"] / 40.0 + (x["subgrade_stiffness_N_m"] / 230e6) ** 2
    return {name: y * (k + 1) for k, name in enumerate(SIMULATOR_OUTPUTS)}


class InterruptAfter:
    """An evaluate that presses Ctrl-C after ``n`` runs (serial backend)."""

    def __init__(self, n):
        self.n = n
        self.calls = 0

    def __call__(self, case):
        self.calls += 1
        if self.calls > self.n:
            raise KeyboardInterrupt
        return fake_evaluate(case)


def test_study_has_one_case_per_distinct_row_and_maps_rows_back():
    design, study, ids = simulator_sobol_study(8, seed=3, **FAST)
    assert design.n_runs == 8 * 10 == len(ids)
    assert len(study.cases) == len(set(ids))
    # the irregularity switch repeats A in its AB row when both draws round alike
    irr = INPUTS.index("irregularity_code")
    X = design.inputs.reshape(8, 10, 8)
    repeats = int(np.sum(X[:, 0, irr] == X[:, 1 + irr, irr]))
    assert len(set(ids)) == 80 - repeats
    # every case carries the inputs of its rows
    by_id = {c.case_id: c for c in study.cases}
    for row, cid in zip(design.inputs, ids):
        got = by_id[cid].inputs()
        np.testing.assert_allclose([got[k] for k in INPUTS[:-1]], row[:-1], rtol=1e-12)
        assert got["irregularity_code"] == row[irr]


def test_resumes_after_interruption_and_recomputes_nothing(tmp_path):
    folder = tmp_path / "sobol"
    with pytest.raises(KeyboardInterrupt):
        simulator_sobol(folder, 4, seed=1, n_jobs=1, progress=False,
                        evaluate=InterruptAfter(13), num_resamples=50)
    assert len(load_results(folder)) == 13  # what finished is on disk
    res = simulator_sobol(folder, 4, seed=1, n_jobs=1, progress=False, evaluate=fake_evaluate,
                          num_resamples=50)
    run = res.settings["run"]
    assert run.reused == 13 and run.computed == run.total - 13
    table = pd.read_csv(folder / "results.csv")
    again = simulator_sobol(folder, 4, seed=1, n_jobs=1, progress=False,
                            evaluate=InterruptAfter(0), num_resamples=50)  # any run would raise
    assert again.settings["run"].computed == 0
    pd.testing.assert_frame_equal(pd.read_csv(folder / "results.csv"), table)
    pd.testing.assert_frame_equal(again.indices, res.indices)
    # one uninterrupted run gives the same table and indices
    fresh = simulator_sobol(tmp_path / "fresh", 4, seed=1, n_jobs=1, progress=False,
                            evaluate=fake_evaluate, num_resamples=50)
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "fresh" / "results.csv"), table)
    pd.testing.assert_frame_equal(fresh.indices, res.indices)
    pd.testing.assert_frame_equal(load_simulator_sobol(folder, num_resamples=50).indices,
                                  res.indices)


def test_growing_n_base_reuses_the_runs(tmp_path):
    small = simulator_sobol(tmp_path, 4, seed=2, n_jobs=1, progress=False,
                            evaluate=fake_evaluate, num_resamples=20)
    big = simulator_sobol(tmp_path, 8, seed=2, n_jobs=1, progress=False,
                          evaluate=fake_evaluate, num_resamples=20)
    assert big.settings["run"].reused == small.settings["run"].total
    np.testing.assert_array_equal(big.samples[list(INPUTS)].to_numpy()[:40],
                                  small.samples[list(INPUTS)].to_numpy())


def test_known_drivers_found_through_the_runner(tmp_path):
    res = simulator_sobol(tmp_path, 32, seed=0, n_jobs=1, progress=False,
                          evaluate=fake_evaluate, num_resamples=100,
                          outputs=("contact_force_N",))
    assert res.settings["estimator"] == "ratio"
    assert res.ranking("contact_force_N")[:2] == ["speed_m_s", "subgrade_stiffness_N_m"]
    st = res.indices[res.indices["index"] == "ST"].set_index("input")
    others = st.drop(["speed_m_s", "subgrade_stiffness_N_m"])
    assert (others["value"] < 1e-12).all() and (others["high"] < 1e-12).all()
    # the same records analysed again with each estimator, nothing run
    for estimator in ("ratio", "janon", "martinez", "saltelli"):
        again = load_simulator_sobol(tmp_path, outputs=("contact_force_N",), estimator=estimator,
                                     num_resamples=100)
        assert again.settings["estimator"] == estimator
        assert again.ranking("contact_force_N")[:2] == ["speed_m_s", "subgrade_stiffness_N_m"]
    pd.testing.assert_frame_equal(
        load_simulator_sobol(tmp_path, outputs=("contact_force_N",), num_resamples=100).indices,
        res.indices)
    with pytest.raises(ValueError, match="estimator must be one of"):
        load_simulator_sobol(tmp_path, estimator="jansen")
    with pytest.raises(ValueError, match="estimator must be one of"):
        simulator_sobol(tmp_path / "new", 4, estimator="jansen", evaluate=fake_evaluate)
    assert not (tmp_path / "new").exists()  # refused before anything is written


def test_folder_with_other_settings_or_another_study_is_refused(tmp_path):
    simulator_sobol(tmp_path / "a", 2, seed=0, n_jobs=1, progress=False,
                    evaluate=fake_evaluate, num_resamples=10)
    with pytest.raises(ValueError, match="other settings.*seed"):
        simulator_sobol(tmp_path / "a", 2, seed=1, n_jobs=1, progress=False,
                        evaluate=fake_evaluate, num_resamples=10)
    with pytest.raises(ValueError, match="other settings.*case_options"):
        simulator_sobol(tmp_path / "a", 2, seed=0, n_jobs=1, progress=False,
                        evaluate=fake_evaluate, num_resamples=10, dt=5e-5)
    (tmp_path / "b" / "cases").mkdir(parents=True)
    with pytest.raises(ValueError, match="not a simulator-Sobol design"):
        simulator_sobol(tmp_path / "b", 2, n_jobs=1, progress=False, evaluate=fake_evaluate)
    with pytest.raises(ValueError, match="not a simulator-Sobol folder"):
        load_simulator_sobol(tmp_path / "b")


@pytest.mark.parametrize("kwargs, message", [
    (dict(n_base=3), r"n_base must be a power of two in \[2, 262144\].*got 3"),
    (dict(n_base=2**30), r"n_base must be an integer in \[2, 262144\], got 1073741824"),
    (dict(n_base=1024, num_resamples=10**6), r"num_resamples must be an integer in \[1, 100000\]"),
    (dict(n_base=2**16, num_resamples=1000), r"num_resamples must be in \[1, 256\] with n_base = 65536"),
    (dict(n_base=8, outputs=("speed",)), r"unknown output\(s\) \['speed'\]"),
    (dict(n_base=8, colour=1), "unknown option 'colour'"),
])
def test_bad_sizes_refused_before_anything_is_written(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        simulator_sobol(tmp_path / "x", progress=False, evaluate=fake_evaluate, **kwargs)
    assert not (tmp_path / "x").exists()


def test_a_run_that_cannot_start_leaves_no_folder(tmp_path):
    # the backend is refused by the runner after the design's settings were written
    with pytest.raises(StudyDefinitionError, match="n_jobs must be"):
        simulator_sobol(tmp_path / "x", 2, n_jobs=0, progress=False, evaluate=fake_evaluate)
    assert not (tmp_path / "x").exists()
    # a folder that held records before keeps them (and its settings)
    simulator_sobol(tmp_path / "y", 2, n_jobs=1, progress=False, evaluate=fake_evaluate,
                    num_resamples=10)
    before = sorted(p.name for p in (tmp_path / "y").rglob("*"))
    with pytest.raises(StudyDefinitionError):
        simulator_sobol(tmp_path / "y", 2, n_jobs=0, progress=False, evaluate=fake_evaluate)
    assert sorted(p.name for p in (tmp_path / "y").rglob("*")) == before


def test_time_estimate_printed_for_a_long_request(tmp_path, capsys):
    design, study, _ = simulator_sobol_study(256)
    case = study.cases[0]
    _, steps, _ = run_layout(case.train(), case.resolved_track(), case.speed, case.dt)
    expected = steps * case.n_modes * SECONDS_PER_STEP_MODE
    assert estimate_run_time([case]) == pytest.approx(expected, rel=1e-3)
    seconds = estimate_run_time(study.cases)
    assert 300 < seconds < 5000  # about 2 500 runs of a few tenths of a second
    with pytest.raises(KeyboardInterrupt):
        simulator_sobol(tmp_path, 256, n_jobs=1, progress=True, evaluate=InterruptAfter(0))
    err = capsys.readouterr().err
    line = next(s for s in err.splitlines() if s.startswith("simulator Sobol:"))
    assert f"{len(study.cases)} of {len(study.cases)} runs to do" in line and "min" in line
    assert "rerun to resume" in line


def test_time_estimate_calibrates_on_finished_records(tmp_path):
    # the fake runs take no time and report no steps: the default cost per step stays
    simulator_sobol(tmp_path, 2, n_jobs=1, progress=False, evaluate=fake_evaluate,
                    num_resamples=10)
    _, study, _ = simulator_sobol_study(2)
    assert estimate_run_time(study.cases, folder=tmp_path) == estimate_run_time(study.cases)


def test_real_simulator_tiny_study_through_the_runner(tmp_path):
    # N = 2 on the simulator itself (coarse settings): 20 rows, parallel backend
    res = simulator_sobol(tmp_path, 2, seed=0, n_jobs=2, progress=False, num_resamples=20, **FAST)
    table = load_results(tmp_path)
    assert table["status"].eq("ok").all()
    assert set(SIMULATOR_OUTPUTS) <= set(table.columns)
    assert len(res.samples) == 20 and res.samples["contact_force_N"].notna().all()
    # the contact force is at least the static wheel load of the lightest vehicle
    assert (res.samples["contact_force_N"] > 48_000 * 9.81 / 8 * 0.9).all()
    d = res.indices
    assert ((d["low"] >= 0) & (d["high"] <= 1) & (d["low"] <= d["value"])
            & (d["value"] <= d["high"])).all()
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["state"] == "finished" and meta["computed"] == table["case_id"].nunique()


def test_sobol_model_bridge():
    model = sobol_model(n_jobs=2, **FAST)
    x = np.array([[40.0, 120e3, 100.42e6, 48490.0, 722200.0, 76.85e6, 64.6e3, 2],
                  [40.0, 120e3, 100.42e6, 48490.0, 722200.0, 76.85e6, 64.6e3, 2],
                  [250.0, 120e3, 100.42e6, 48490.0, 722200.0, 76.85e6, 64.6e3, 1]])
    out = model(x)
    assert set(out) == set(SIMULATOR_OUTPUTS) and set(OUTPUT_COLUMNS) <= set(out)
    assert all(v.shape == (3,) for v in out.values())
    assert out["contact_force_N"][0] == out["contact_force_N"][1]   # repeated row, same run
    assert np.isfinite(out["contact_force_N"][:2]).all()
    assert np.isnan(out["contact_force_N"][2])   # 250 m/s is outside simulate's range: NaN
    assert isinstance(pickle.loads(pickle.dumps(model)), SobolModel)
    with pytest.raises(ValueError, match="unknown option 'colour'"):
        sobol_model(colour=1)
    with pytest.raises(ValueError, match=r"\(n, 8\) array"):
        model(np.ones((2, 3)))


def test_design_prefix_property():
    a = saltelli_design(paper_input_bounds(), 16, seed=5)
    b = saltelli_design(paper_input_bounds(), 32, seed=5)
    np.testing.assert_array_equal(b.inputs[: a.n_runs], a.inputs)


def test_cli_simulator_sobol_is_a_resumable_study(tmp_path, capsys):
    study = tmp_path / "study"
    study.mkdir()
    synthetic_study_table(lambda x: x["speed_m_s"]).to_csv(study / "results.csv", index=False)
    args = ["sensitivity", str(study), "--out", str(tmp_path / "out"), "--no-ann",
            "--no-factorial", "--simulator-sobol", "2", "--jobs", "1", "--no-plots",
            "--no-progress", "--outputs", "contact_force_increment_N"]
    assert cli.main(args) == 0
    indices = pd.read_csv(tmp_path / "out" / "sobol_simulator.csv")
    assert set(indices["output"]) == {"contact_force_increment_N"}
    assert ((indices["low"] >= 0) & (indices["high"] <= 1)).all()
    meta = tmp_path / "out" / "simulator_sobol_study" / "meta.json"
    first = json.loads(meta.read_text())
    assert first["state"] == "finished" and first["computed"] > 0
    assert cli.main(args) == 0  # the rerun finds every run done
    again = json.loads(meta.read_text())
    assert again["computed"] == 0 and again["reused"] == first["computed"]
    capsys.readouterr()


def test_shipped_indices_have_the_precision_asked_of_them():
    # the shipped table: both output sets, no failed run, N >= 1024, displayed intervals in
    # [0, 1], and every index of at least 0.1 (the dominant inputs) known to +-0.05
    t = load_simulator_precomputed()
    assert set(t["output"]) == set(SIMULATOR_OUTPUTS)
    assert (t["n_base"] >= 1024).all() and (t["n_base_used"] == t["n_base"]).all()
    assert ((t["low"] >= 0) & (t["high"] <= 1)).all()
    big = t[t["value"] >= 0.1]
    widest = big.loc[big["half_width"].idxmax()]
    assert widest["half_width"] <= 0.05, widest.to_dict()
