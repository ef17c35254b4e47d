"""Study definitions: cases, the paper's factorial, TOML files, seeds (no simulation here)."""

import textwrap
from pathlib import Path

import pytest

from railviz import presets
from railviz.irregularity import DippedJoint, RandomProfile, WheelFlat
from railviz.result import MAXIMA_KEYS
from railviz.studies import (
    Case,
    Study,
    StudyDefinitionError,
    case_from_inputs,
    design,
    design_names,
    factorial,
    load_study,
    paper_factorial,
    sample_seeds,
    schema,
    study_from_toml,
)
from railviz.studies.case import INPUT_COLUMNS, irregularity_code
from railviz.units import kmh_to_m_s

from helpers import refused_file


# --------------------------------------------------------------------------------------------
# the paper's factorial
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def paper():
    return paper_factorial()


def test_paper_factorial_has_64_distinct_cases(paper):
    assert len(paper) == 64
    assert len({c.case_id for c in paper}) == 64
    levels = {(c.factor_labels()["vehicle"], c.factor_labels()["fastener"],
               c.factor_labels()["ground"], c.factor_labels()["irregularity"],
               c.factor_labels()["speed_kmh"]) for c in paper}
    assert len(levels) == 64
    study = Study(tuple(paper), name="paper")  # no duplicates
    assert repr(study) == "Study('paper', 64 cases, 1 sample each)"  # a line, not 64 cases


def test_paper_factorial_levels(paper):
    labels = [c.factor_labels() for c in paper]
    assert {lab["vehicle"] for lab in labels} == {"C62A", "ETR500"}
    assert {lab["fastener"] for lab in labels} == {"rigid", "elastic"}
    assert {lab["ground"] for lab in labels} == {"sand", "clay"}
    assert {lab["irregularity"] for lab in labels} == {"sncf", "fra5"}
    assert sorted({lab["speed_kmh"] for lab in labels}) == [54.0, 72.0, 108.0, 144.0]
    # each level appears in exactly half / a quarter of the runs
    for key, count in (("vehicle", 32), ("fastener", 32), ("ground", 32), ("irregularity", 32),
                       ("speed_kmh", 16)):
        values = [lab[key] for lab in labels]
        assert all(values.count(v) == count for v in set(values))


def test_paper_factorial_values_from_tables_3_and_4(paper):
    rows = {(c.factor_labels()["vehicle"], c.factor_labels()["fastener"],
             c.factor_labels()["ground"], c.factor_labels()["irregularity"],
             c.factor_labels()["speed_kmh"]): c for c in paper}
    c = rows[("C62A", "rigid", "sand", "sncf", 54.0)]
    inputs = c.inputs()
    assert list(inputs) == list(INPUT_COLUMNS)
    assert inputs["speed_m_s"] == pytest.approx(15.0)
    assert inputs["rail_pad_stiffness_N_m"] == 1000e6          # Table 4, rigid fastener
    assert inputs["rail_pad_damping_N_s_m"] == 100e3
    assert inputs["subgrade_stiffness_N_m"] == 230e6           # sand
    assert inputs["subgrade_damping_N_s_m"] == pytest.approx(48.52e3)
    assert inputs["vehicle_mass_kg"] == 77000 + 2 * 1100 + 4 * 1200   # Table 3, C62A
    assert inputs["secondary_stiffness_N_m"] == 5.32e6
    assert inputs["irregularity_code"] == 1

    e = rows[("ETR500", "elastic", "clay", "fra5", 144.0)]
    inputs = e.inputs()
    assert inputs["speed_m_s"] == pytest.approx(40.0)
    assert inputs["rail_pad_stiffness_N_m"] == pytest.approx(100.42e6)
    assert inputs["subgrade_stiffness_N_m"] == pytest.approx(76.85e6)   # clay
    assert inputs["subgrade_damping_N_s_m"] == pytest.approx(64.60e3)
    assert inputs["vehicle_mass_kg"] == pytest.approx(29670 + 2 * 6250 + 4 * 1580)
    assert inputs["secondary_stiffness_N_m"] == pytest.approx(722200.0)
    assert inputs["irregularity_code"] == 2

    for case in paper:  # the UIC60 track of Table 4, one vehicle, paper settings
        track = case.resolved_track()
        assert track.length == 30.0 and track.sleeper_spacing == 0.6
        assert track.rail_bending_stiffness == 6145500.0 and track.rail_mass == 60.0
        assert track.ballast_stiffness == 240e6 and track.ballast_mass == 700.0
        assert case.n_vehicles == 1 and case.dt == 1e-4 and case.initial == "static"
        assert case.irregularity[0].seed == 1


def test_paper_factorial_options():
    cases = paper_factorial(fra_class=4, dt=5e-5, n_modes=60, seed=7,
                            track_changes={"length": 20.0})
    assert {c.factor_labels()["irregularity"] for c in cases} == {"sncf", "fra4"}
    assert all(c.resolved_track().length == 20.0 for c in cases)
    assert cases[0].factor_labels()["track"] == "uic60-rigid-sand"
    assert all(c.n_modes == 60 and c.dt == 5e-5 and c.seed == 7 for c in cases)
    small = paper_factorial(vehicles=["ETR500"], speeds_kmh=[108])
    assert len(small) == 8
    assert design_names() == ["paper", "validation"]
    assert len(design("paper")) == 64
    assert design("validation")[0].factor_labels()["irregularity"] == "fra6"
    with pytest.raises(StudyDefinitionError, match="unknown option 'colour'"):
        design("paper", colour="red")
    with pytest.raises(StudyDefinitionError, match="design must be one of"):
        design("nope")


# --------------------------------------------------------------------------------------------
# Case
# --------------------------------------------------------------------------------------------
def test_case_id_is_stable_and_content_based():
    a = Case.from_kmh("ETR500", "uic60-rigid-sand", 108, "sncf")
    b = Case("ETR500", presets.track("uic60-rigid-sand"), kmh_to_m_s(108), RandomProfile("sncf", seed=1))
    assert a.case_id == b.case_id  # preset name or the same Track object: same physics
    assert len(a.case_id) == 12
    assert a.with_seed(2).case_id != a.case_id
    assert a.replace(dt=5e-5).case_id != a.case_id
    assert a.replace(labels={"group": "x"}).case_id == a.case_id  # labels do not count
    changed = presets.track("uic60-rigid-sand").replace(rail_pad_stiffness=5e8)
    assert a.replace(track=changed).case_id != a.case_id
    # documentation strings do not enter the hash
    doc = presets.vehicle("ETR500").replace(source="other text")
    assert a.replace(vehicle=doc).case_id == a.case_id


def test_case_validation_messages():
    with pytest.raises(ValueError, match=r"speed must be > 0 \[m/s\]"):
        Case("ETR500", "uic60-rigid-sand", -1.0)
    with pytest.raises(ValueError, match="n_vehicles must be an integer"):
        Case("ETR500", "uic60-rigid-sand", 30.0, n_vehicles=0)
    with pytest.raises(ValueError, match="spectrum must be one of"):
        Case("ETR500", "uic60-rigid-sand", 30.0, "bumpy")
    with pytest.raises(ValueError, match="vehicle must be one of"):
        Case("TGV", "uic60-rigid-sand", 30.0).check()
    with pytest.raises(ValueError, match="vehicle must be a preset name or a Vehicle"):
        Case(3, "uic60-rigid-sand", 30.0)


def test_case_irregularity_forms_and_labels():
    c = Case("C62A", "uic60-elastic-clay", 20.0,
             [RandomProfile("fra5", seed=3), DippedJoint(0.002, 0.5, 15.0)])
    lab = c.factor_labels()
    assert lab == {"vehicle": "C62A", "track": "uic60-elastic-clay", "fastener": "elastic",
                   "ground": "clay", "irregularity": "fra5+dipped_joint", "speed_kmh": 72.0}
    assert c.is_random and c.seed == 3 and irregularity_code(c) == 2
    irr = c.check().build_irregularity()
    assert type(irr).__name__ == "CombinedIrregularity"
    smooth = Case("C62A", "alcamo-marsala", 20.0)
    assert not smooth.is_random and smooth.seed == -1 and irregularity_code(smooth) == 0
    assert smooth.factor_labels()["fastener"] == "" and smooth.build_irregularity() is None
    flat = Case("ETR500", "uic60-rigid-sand", 20.0, WheelFlat(0.0005, 0.08)).check()
    assert flat.build_irregularity().wheel_radius == presets.vehicle("ETR500").wheel_radius
    assert irregularity_code(Case("C62A", "uic60-rigid-sand", 9.0, "german-low")) == 3


# --------------------------------------------------------------------------------------------
# seeds and tasks
# --------------------------------------------------------------------------------------------
def test_sample_seeds_deterministic_and_prefix_stable():
    a = sample_seeds(42, 10)
    assert a == sample_seeds(42, 10)
    assert sample_seeds(42, 3) == a[:3]          # adding samples keeps the first ones
    assert len(set(a)) == 10
    assert sample_seeds(43, 3) != a[:3]
    assert all(0 <= s < 2**63 for s in a)


def test_study_tasks_monte_carlo():
    base = Case.from_kmh("ETR500", "uic60-rigid-sand", 108, RandomProfile("sncf", seed=9))
    smooth = Case.from_kmh("ETR500", "uic60-rigid-sand", 72, None)
    single = Study((base, smooth))
    assert [(t.sample, t.seed) for t in single.tasks()] == [(0, 9), (0, -1)]
    assert single.tasks()[0].key == base.case_id

    mc = Study((base, base.replace(speed=20.0), smooth), n_samples=4, seed=5)
    tasks = mc.tasks()
    assert len(tasks) == 4 + 4 + 1                 # the deterministic case runs once
    seeds = sample_seeds(5, 4)
    assert [t.seed for t in tasks[:4]] == seeds
    assert [t.seed for t in tasks[4:8]] == seeds   # common random numbers across cases
    assert len({t.key for t in tasks}) == 9
    assert all(t.case_id == base.case_id for t in tasks[:4])
    assert tasks[0].case.irregularity[0].seed == seeds[0]


def test_study_rejects_duplicates_and_bad_settings():
    c = Case.from_kmh("ETR500", "uic60-rigid-sand", 108, "sncf")
    with pytest.raises(StudyDefinitionError, match="same case"):
        Study((c, c.replace(labels={"x": 1})))
    with pytest.raises(ValueError, match="n_samples"):
        Study((c,), n_samples=0)
    with pytest.raises(ValueError, match="percentiles"):
        Study((c,), percentiles=(5, 150))


def test_factorial_helper():
    base = Case.from_kmh("ETR500", "uic60-rigid-sand", 108, "sncf")
    cases = factorial(base, speed_kmh=[54, 144], track=["uic60-rigid-sand", "uic60-rigid-clay"])
    assert len(cases) == 4
    assert [c.factor_labels()["speed_kmh"] for c in cases] == [54.0, 54.0, 144.0, 144.0]
    assert [c.factor_labels()["ground"] for c in cases] == ["sand", "clay", "sand", "clay"]
    with pytest.raises(StudyDefinitionError, match="unknown factor 'sped'"):
        factorial(base, sped=[1])


# --------------------------------------------------------------------------------------------
# TOML
# --------------------------------------------------------------------------------------------
def test_toml_round_trip(paper):
    study = Study(tuple(paper), n_samples=3, seed=11, percentiles=(10, 90), name="paper")
    back = study_from_toml(study.to_toml())
    assert [c.case_id for c in back.cases] == [c.case_id for c in study.cases]
    assert [c.factor_labels() for c in back.cases] == [c.factor_labels() for c in study.cases]
    assert (back.n_samples, back.seed, back.percentiles, back.name) == (3, 11, (10.0, 90.0),
                                                                        "paper")
    # objects (not presets) are written out in full and come back equal
    custom = Case(presets.vehicle("C62A").replace(secondary_stiffness=1e6),
                  presets.track("uic60-rigid-sand").replace(length=36.6), 12.5,
                  [RandomProfile("fra4", seed=2, n_frequencies=300),
                   DippedJoint(0.001, 0.3, 12.0)], n_modes=80, spacing=None,
                  initial="rest", filter_cutoff=300.0)
    again = study_from_toml(Study((custom,)).to_toml()).cases[0]
    assert again == custom and again.case_id == custom.case_id
    raw = custom.replace(filter_cutoff=None)
    assert study_from_toml(Study((raw,)).to_toml()).cases[0] == raw
    # observation points are part of the case: a folder's study.toml must give them back
    watched = custom.replace(observe=[12.0, 12.5])
    back = study_from_toml(Study((watched,)).to_toml()).cases[0]
    assert back.observe == (12.0, 12.5) and back.case_id == watched.case_id != custom.case_id


def test_example_speed_sweep_file_loads():
    path = Path(__file__).resolve().parents[1] / "examples" / "speed_sweep.toml"
    study = load_study(path)
    assert len(study) >= 4
    assert all(isinstance(c, Case) for c in study.cases)


def test_toml_grid_defaults_and_cases(tmp_path):
    text = textwrap.dedent("""
        [study]
        name = "sweep"
        samples = 2
        seed = 3

        [defaults]
        vehicle = "ETR500"
        track = "uic60-elastic-sand"
        irregularity = { spectrum = "sncf", seed = 1 }
        dt = 1e-4

        [grid]
        speed_kmh = [54, 108]
        track.rail_pad_stiffness = [5e7, 1e8, 2e8]

        [[case]]
        vehicle = { preset = "C62A", secondary_stiffness = 4e6 }
        speed = 25.0
        irregularity = [{ kind = "dipped_joint", depth = 0.002, length = 0.4, position = 15.0 }]
        labels = { group = "defect" }
    """)
    path = tmp_path / "s.toml"
    path.write_text(text)
    study = load_study(path)
    assert (study.name, study.n_samples, study.seed) == ("sweep", 2, 3)
    assert len(study) == 2 * 3 + 1
    kp = [c.resolved_track().rail_pad_stiffness for c in study.cases[:6]]
    assert kp == [5e7, 1e8, 2e8, 5e7, 1e8, 2e8]
    assert study.cases[0].factor_labels()["track_rail_pad_stiffness"] == 5e7
    assert study.cases[0].factor_labels()["track"] == "uic60-elastic-sand"
    last = study.cases[-1]
    assert last.resolved_vehicle().secondary_stiffness == 4e6
    assert last.factor_labels()["group"] == "defect"
    assert not last.is_random
    assert len(study.tasks()) == 6 * 2 + 1


@pytest.mark.parametrize(
    "body, message",
    [
        ("[defaults]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\nsped = 3\n",
         r"\[defaults\]: unknown key 'sped'"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\n",
         r"\[\[case\]\] 1: missing key 'speed'"),
        ("[[case]]\nvehicle = 'TGV'\ntrack = 'uic60-rigid-sand'\nspeed = 3\n",
         r"\[\[case\]\] 1 vehicle: vehicle must be one of"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\nspeed_kmh = 'fast'\n",
         r"speed_kmh: must be a number \[km/h\], got 'fast'"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\nspeed = -3\n",
         r"speed must be > 0 \[m/s\]"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = { preset = 'uic60-rigid-sand', "
         "rail_pad_stiffness = -1 }\nspeed = 3\n",
         r"track: rail_pad_stiffness must be > 0 \[N/m\], got -1"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = { preset = 'uic60-rigid-sand', colour = 1 }\n"
         "speed = 3\n", r"track: unknown parameter 'colour'"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\nspeed = 3\n"
         "irregularity = { spectrum = 'fra9' }\n", r"irregularity: spectrum must be one of"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\nspeed = 3\n"
         "irregularity = { kind = 'dipped_joint', depth = 0.002 }\n",
         r"irregularity: dipped_joint irregularity is missing key 'length'"),
        ("[grid]\nspeed_kmh = 54\n", r"\[grid\] speed_kmh: must be a non-empty list"),
        ("[study]\nsamples = 0\n[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\n"
         "speed = 3\n", r"\[study\]: n_samples must be an integer"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\nspeed = 3\n"
         "observe = 'mid'\n", r"observe: must be a position \[m\] or a list of positions"),
        ("[[case]]\nvehicle = 'ETR500'\ntrack = 'uic60-rigid-sand'\nspeed = 3\n"
         "observe = [1000.0]\n", r"observe must hold positions in \(0, 30\) m"),
        ("[studdy]\n", r"top level: unknown key 'studdy'"),
        ("", r"no cases"),
        ("[[case]\n", r"not valid TOML"),
    ],
)
def test_toml_errors_name_the_key(tmp_path, body, message):
    text = refused_file(tmp_path, "bad.toml", body, load_study, StudyDefinitionError, message)
    assert str(tmp_path / "bad.toml") in text
    assert "\n" not in text.strip() or "TOML" in text


def test_toml_design_table():
    study = study_from_toml('[design]\nname = "paper"\nfra_class = 6\ndt = 5e-5\n')
    assert len(study) == 64
    assert {c.factor_labels()["irregularity"] for c in study.cases} == {"sncf", "fra6"}
    with pytest.raises(StudyDefinitionError, match=r"\[design\]: unknown option 'speed'"):
        study_from_toml('[design]\nname = "paper"\nspeed = 3\n')


def test_case_from_inputs_reproduces_a_paper_case_and_varies_inputs_independently():
    paper = paper_factorial()[0]  # C62A, rigid, sand, SNCF, 54 km/h
    x = [15.0, 100e3, 1000e6, 84000.0, 5.32e6, 230e6, 48.52e3, 1]
    assert case_from_inputs(x).case_id == paper.case_id
    named = dict(zip(INPUT_COLUMNS, x))
    assert case_from_inputs(named).case_id == paper.case_id

    light = case_from_inputs([20.0, 50e3, 2e8, 48490.0, 1e6, 1e8, 5e4, 2])
    inputs = light.inputs()
    assert inputs["vehicle_mass_kg"] == pytest.approx(48490.0)
    assert inputs["secondary_stiffness_N_m"] == 1e6
    assert (inputs["rail_pad_damping_N_s_m"], inputs["rail_pad_stiffness_N_m"]) == (50e3, 2e8)
    assert (inputs["subgrade_stiffness_N_m"], inputs["subgrade_damping_N_s_m"]) == (1e8, 5e4)
    assert inputs["irregularity_code"] == 2 and inputs["speed_m_s"] == 20.0
    v, c62a = light.resolved_vehicle(), presets.vehicle("C62A")
    assert v.bogie_mass == c62a.bogie_mass and v.wheelset_mass == c62a.wheelset_mass
    assert v.car_body_pitch_inertia / v.car_body_mass == pytest.approx(
        c62a.car_body_pitch_inertia / c62a.car_body_mass)
    with pytest.raises(ValueError, match="vehicle_mass_kg must be >"):
        case_from_inputs([20.0, 50e3, 2e8, 5000.0, 1e6, 1e8, 5e4, 2])
    with pytest.raises(ValueError, match="inputs must have 8 values"):
        case_from_inputs([1, 2, 3])


def test_factorial_over_tracks_relabels_fastener_and_ground():
    base = paper_factorial()[0]  # rigid, sand
    (case,) = factorial(base, track=["uic60-elastic-clay"])
    labels = case.factor_labels()
    assert (labels["track"], labels["fastener"], labels["ground"]) == (
        "uic60-elastic-clay", "elastic", "clay")


def test_labels_cannot_overwrite_table_columns():
    base = paper_factorial()[0]
    for name in ("seed", "case_id", "sample", "contact_force_N", "speed_m_s"):
        with pytest.raises(ValueError, match=f"label '{name}' would overwrite a column"):
            base.replace(labels={name: 1})


def test_table_schema_declares_every_output_of_a_result():
    assert set(MAXIMA_KEYS) <= set(schema.COLUMNS)
    assert schema.table_columns()[-len(schema.OUTPUT_COLUMNS) - 1:-1] == list(MAXIMA_KEYS)
    for name in MAXIMA_KEYS:  # units in the names agree with the declared units
        unit = schema.unit(name)
        assert name.endswith({"m": "_m", "N": "_N", "m/s^2": "_m_s2"}[unit]), (name, unit)
    assert schema.symbol("rail_pad_stiffness_N_m") == "Kp" and schema.symbol("x") == "x"


def test_fastener_and_ground_labels_come_from_table_4():
    changed = presets.track("uic60-elastic-clay").replace(length=24.0)  # keeps the name
    labels = Case("C62A", changed, 20.0).factor_labels()
    assert (labels["fastener"], labels["ground"]) == ("elastic", "clay")
    other = Case("ALn688", "alcamo-marsala", 20.0).factor_labels()
    assert (other["fastener"], other["ground"]) == ("", "")
    # each Table 4 level is the preset's values, not only its name
    for name in ("uic60-rigid-sand", "uic60-elastic-clay"):
        levels, track = presets.table_4_levels(name), presets.track(name)
        stiffer = presets.track(f"uic60-rigid-{levels['ground']}")
        assert (track.rail_pad_stiffness == stiffer.rail_pad_stiffness) == (
            levels["fastener"] == "rigid")
