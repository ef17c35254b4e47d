"""The time step and the output filter follow the shortest wavelength at the run's speed."""

import math

import pytest

import railviz
from railviz import presets
from railviz.cli import main
from railviz.irregularity import Corrugation, RandomProfile
from railviz.simulation import (
    DEFAULT_TIME_STEP,
    STEPS_PER_WAVELENGTH,
    band_time_step,
    check_run,
    default_filter_cutoff,
    default_time_step,
    max_time_step,
)
from railviz.studies import Case, paper_factorial

C62A = presets.vehicle("C62A")
PAPER_TRACK = presets.track("uic60-rigid-sand")


def test_corrugation_of_5_cm_at_30_m_s_is_resolved_by_default():
    corrugation = Corrugation(wavelength=0.05, depth=20e-6)  # excites 30 / 0.05 = 600 Hz
    plan = check_run(C62A, PAPER_TRACK, 30.0, corrugation)
    assert 1.0 / (plan.dt * 600.0) >= STEPS_PER_WAVELENGTH
    assert plan.dt <= DEFAULT_TIME_STEP
    # the 500 Hz default filter would cut the band: it moves to 1.5 x 600 Hz
    assert plan.filter_cutoff == pytest.approx(900.0)


def test_short_corrugation_shortens_the_default_step_by_hand():
    # 10 mm at 40 m/s: 4 kHz; 10 steps a period -> 1 / 40 000 s = 2.5e-5 s, below 1e-4 s
    corrugation = Corrugation(wavelength=0.01, depth=5e-6)
    assert band_time_step(corrugation, 40.0) == pytest.approx(2.5e-5, rel=1e-12)
    plan = check_run(C62A, PAPER_TRACK, 40.0, corrugation)
    assert plan.dt == pytest.approx(2.5e-5, rel=1e-12)
    assert plan.filter_cutoff == pytest.approx(6000.0)
    assert plan.filter_cutoff < 0.5 / plan.dt
    # the modes' limit alone is unchanged; with the band it is the band's
    modes_only = max_time_step(C62A, PAPER_TRACK)
    assert modes_only > DEFAULT_TIME_STEP
    assert max_time_step(C62A, PAPER_TRACK, irregularity=corrugation, speed=40.0) == \
        pytest.approx(2.5e-5, rel=1e-12)
    # an awkward limit is rounded down to two significant digits: at 70 m/s, 7 kHz and
    # 1 / 70 000 s = 1.43e-5 s -> 1.4e-5 s
    dt = default_time_step(corrugation, 70.0)
    assert dt <= band_time_step(corrugation, 70.0) and dt == pytest.approx(1.4e-5, rel=1e-12)


@pytest.mark.parametrize("spectrum", ["sncf", "fra5", "german-high"])
def test_paper_cases_keep_dt_1e_4_exactly(spectrum):
    profile = RandomProfile(spectrum, seed=1)
    for speed in (54 / 3.6, 144 / 3.6):
        plan = check_run(C62A, PAPER_TRACK, speed, profile)
        assert plan.dt == 1e-4 and plan.filter_cutoff == 500.0
        case = Case("C62A", "uic60-rigid-sand", speed, profile)
        assert case.dt == 1e-4 and case.filter_cutoff == 500.0
        # stored as before: the ids of existing studies do not change
        assert case.case_id == Case("C62A", "uic60-rigid-sand", speed, profile, dt=1e-4,
                                    filter_cutoff=500.0).case_id
    assert {c.dt for c in paper_factorial()} == {1e-4}


def test_study_case_stores_the_step_its_band_needs():
    case = Case("C62A", "uic60-rigid-sand", 40.0, Corrugation(wavelength=0.01, depth=5e-6))
    assert case.dt == pytest.approx(2.5e-5) and case.filter_cutoff == pytest.approx(6000.0)
    explicit = Case("C62A", "uic60-rigid-sand", 40.0, Corrugation(0.01, 5e-6), dt=1e-4,
                    filter_cutoff=None)
    assert explicit.dt == 1e-4 and explicit.filter_cutoff is None


def test_smooth_rail_and_long_waves_keep_the_defaults():
    assert band_time_step(None, 30.0) == math.inf
    assert default_time_step(None, 30.0) == DEFAULT_TIME_STEP
    assert default_filter_cutoff(None, 30.0, 1e-4) == 500.0
    assert default_filter_cutoff(Corrugation(0.5, 1e-6), 30.0, 1e-4) == 500.0  # 60 Hz


def test_explicit_step_beyond_the_band_runs_with_a_note(short_section):
    # stable (below the modes' limit) but 5 steps a period of 2 kHz: a one-line note says so
    res = railviz.simulate(C62A, short_section, 20.0, Corrugation(0.01, 2e-6), dt=1e-4,
                           filter_cutoff=500.0)
    notes = [n for n in res.description["resolution"] if "dt = 0.0001 s" in n]
    assert len(notes) == 1 and "\n" not in notes[0]
    for words in ("10 mm", "72 km/h", "2000 Hz", "needs 10", "use dt <= 5e-05 s"):
        assert words in notes[0], notes[0]
    # by default the step and the filter follow the band: nothing to note about them
    auto = railviz.simulate(C62A, short_section, 20.0, Corrugation(0.01, 2e-6))
    assert auto.report.dt == pytest.approx(5e-5)
    assert auto.filter_cutoff == pytest.approx(3000.0)
    assert not [n for n in auto.description["resolution"] if "dt =" in n or "filter" in n]


def test_unstable_step_and_bad_filter_are_refused():
    limit = max_time_step(C62A, PAPER_TRACK)
    with pytest.raises(ValueError, match=r"dt must be in \(0, .*pinned-pinned"):
        check_run(C62A, PAPER_TRACK, 30.0, dt=2 * limit)
    with pytest.raises(ValueError, match="filter_cutoff must be a frequency"):
        check_run(C62A, PAPER_TRACK, 30.0, filter_cutoff="high")


def test_cli_default_step_follows_the_corrugation(capsys):
    code = main(["simulate", "--vehicle", "C62A", "--track", "alcamo-marsala", "--track-length",
                 "38.35", "--modes", "118", "--speed-kmh", "72", "--corrugation",
                 "wavelength=0.01,depth=2e-6", "--quiet"])
    assert code == 0
    out = capsys.readouterr().out
    assert "dt = 5e-05 s" in out and "note: " not in out.replace("rail mode", "")
    code = main(["simulate", "--vehicle", "C62A", "--track", "alcamo-marsala", "--track-length",
                 "38.35", "--modes", "118", "--speed-kmh", "72", "--corrugation",
                 "wavelength=0.01,depth=2e-6", "--dt", "1e-4", "--quiet"])
    assert code == 0
    notes = [line for line in capsys.readouterr().out.splitlines() if "note:" in line]
    assert any("dt = 0.0001 s" in n and "use dt <= 5e-05 s" in n for n in notes), notes
    with pytest.raises(SystemExit) as err:
        main(["simulate", "--dt", "-1"])
    assert err.value.code == 2


def test_study_tells_which_cases_cannot_resolve_their_band(tmp_path, capsys, monkeypatch):
    # two cases of a study file: the step left to the default (it follows the 10 mm
    # corrugation: nothing to say), and dt = 1e-4 s given (one note line after the run)
    track = '{ preset = "alcamo-marsala", length = 38.35, mode_count = 118 }'
    corrugation = '{ kind = "corrugation", wavelength = 0.01, depth = 2e-6 }'
    case = f'[[case]]\nvehicle = "C62A"\ntrack = {track}\nspeed = 20.0\nirregularity = {corrugation}\n'
    monkeypatch.chdir(tmp_path)
    (tmp_path / "auto.toml").write_text(case)
    (tmp_path / "given.toml").write_text(case + "dt = 1e-4\nfilter_cutoff = 500.0\n")
    assert main(["study", "run", "auto.toml", "--out", "auto", "--jobs", "1", "--no-progress"]) == 0
    assert "note:" not in capsys.readouterr().out
    assert main(["study", "run", "given.toml", "--out", "given", "--jobs", "1",
                 "--no-progress"]) == 0
    notes = [line for line in capsys.readouterr().out.splitlines() if "note:" in line]
    assert len(notes) == 1 and "1 case(s) do not resolve" in notes[0]
    assert "dt = 0.0001 s" in notes[0] and "use dt <= 5e-05 s" in notes[0]
