"""The dashboard's state without a browser: controls, messages, budget, figures, exports.

The session view runs here on :class:`railviz.app.view.LocalPool` (every job at once, in this
thread), so each change is computed before the next line of the test.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import math
import subprocess
import sys

import numpy as np
import param
import pytest

import railviz
from railviz import irregularity as rv_irregularity
from railviz import presets, studies
from railviz.app import export, plots, state
from railviz.app.scenarios import SCENARIOS
from railviz.rail import rail_modes
from railviz.app.state import DEFAULT_BUDGET, BudgetExceeded, RunBudget, SimulationControls, build_inputs, \
    describe_settings, run_settings, summarize


@pytest.fixture(scope="module")
def default_outcome():
    outcome = run_settings(SimulationControls().settings())
    assert outcome.ok, outcome.error
    return outcome


@pytest.fixture
def view():
    from railviz.app.view import LocalPool, SimulationView

    v = SimulationView(pool=LocalPool())
    yield v
    v.close()


def test_importing_railviz_and_its_cli_loads_no_gui_library():
    code = ("import sys, railviz, railviz.cli, railviz.app, railviz.app._cli; "
            "print(any(m in sys.modules for m in ('panel', 'holoviews', 'bokeh')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# --- controls, presets, typed values ------------------------------------------------------------
def test_defaults_are_the_validation_case():
    c = SimulationControls()
    track = presets.track("alcamo-marsala")
    assert (c.vehicle, c.track, c.n_vehicles, c.speed_kmh) == ("ALn688", "alcamo-marsala", 1, 90.0)
    assert (c.spectrum, c.spectrum_class) == ("fra", "6")
    assert c.rail_pad_stiffness_MN_m == pytest.approx(track.rail_pad_stiffness / 1e6)
    assert c.n_modes == track.n_modes
    inputs = c.build()
    # the preset's exact SI values and time step go to the solver (no unit round-off)
    assert inputs.track == track and inputs.options["dt"] == 1e-4 and inputs.speed == 25.0
    assert inputs.irregularity == rv_irregularity.RandomProfile(spectrum="fra6", seed=1)


def test_every_control_has_a_plain_tooltip_and_units_in_its_label():
    for name in state.SIMULATION_PARAMETERS:
        p = SimulationControls.param[name]
        assert p.doc and "railviz." not in p.doc and "()" not in p.doc, name
        if isinstance(p, type(SimulationControls.param.speed_kmh)) and not isinstance(
                p, type(SimulationControls.param.seed)):
            assert state.unit_of(p), name  # every real-valued control states its unit


def test_a_controls_unit_is_declared_once_and_shown_in_its_label():
    from railviz.app.receptance import ReceptanceView

    quantities = 0
    for cls in (SimulationControls, ReceptanceView):
        for name, p in cls.param.objects("existing").items():
            unit = state.unit_of(p)
            if unit:
                quantities += 1
                assert p.label == f"{state.title_of(p)} [{unit}]", name
                assert "[" not in state.title_of(p), name
            else:  # a label states no unit that its declaration lacks
                assert "[" not in (p.label or ""), name
    assert quantities >= 16
    assert state.unit_of(SimulationControls.param.corrugation_depth_um) == "µm"
    assert state.title_of(SimulationControls.param.corrugation_depth_um) == "Corrugation depth"
    # a plain parameter (no declared unit) has none, whatever its label says
    assert state.unit_of(param.Number(1.0, label="Odd [kg]")) == ""
    with pytest.raises(ValueError, match="needs a label"):
        state.Quantity(1.0, unit="kg")


def test_controls_made_with_another_spectrum_family_start_on_its_own_class():
    # the default class (FRA 6) does not exist in these families: their own default is taken
    assert SimulationControls(spectrum="none").spectrum_class == ""
    german = SimulationControls(spectrum="german")
    assert german.spectrum_class in rv_irregularity.spectrum_families()["german"]
    assert SimulationControls(spectrum="german", spectrum_class="high").spectrum_class == "high"
    smooth = SimulationControls(spectrum="none").build()
    assert smooth.irregularity is None


@pytest.mark.parametrize("family, cls, valid", [("german", "6", "'low', 'high'"), ("none", "low", "''"),
                                                ("fra", "high", "'1', '2', '3', '4', '5', '6'")])
def test_a_class_the_family_lacks_is_refused_not_replaced(family, cls, valid):
    # only a class the caller did not give is the family's default; a given one is kept or refused
    with pytest.raises(ValueError, match=rf"spectrum_class='{cls}' .*'{family}' \(valid: {valid}\)"):
        SimulationControls(spectrum=family, spectrum_class=cls)


def test_the_train_slider_spans_the_budgets_vehicles():
    assert SimulationControls.param.n_vehicles.softbounds == (1, state.RunBudget().max_vehicles)


def test_a_typed_value_out_of_range_is_refused_in_the_controls_units():
    c = SimulationControls()
    message = c.try_set("speed_kmh", -5)
    assert message == "Speed: -5 km/h refused; allowed from 1 to 720 km/h."
    assert c.speed_kmh == 90.0
    assert "not a number" in c.try_set("speed_kmh", "abc") and c.speed_kmh == 90.0
    assert "whole number" in c.try_set("n_vehicles", 2.5) and c.n_vehicles == 1
    assert "MN/m" in c.try_set("rail_pad_stiffness_MN_m", 0) and c.rail_pad_stiffness_MN_m > 0
    assert "µs" in c.try_set("dt_us", float("nan"))
    assert c.try_set("speed_kmh", "120") == "" and c.speed_kmh == 120.0
    assert "not one of the choices" in c.try_set("vehicle", "__import__('os')") and c.vehicle == "ALn688"


def test_track_preset_fills_the_controls_and_says_what_it_reset():
    c = SimulationControls()
    c.rail_pad_stiffness_MN_m = 999.0
    c.track = "uic60-elastic-clay"
    track = presets.track("uic60-elastic-clay")
    assert c.rail_pad_stiffness_MN_m == pytest.approx(track.rail_pad_stiffness / 1e6)
    assert c.subgrade_stiffness_MN_m == pytest.approx(track.subgrade_stiffness / 1e6)
    assert c.n_modes == track.n_modes
    assert "Fastener stiffness [MN/m] 999 → 100.42" in c.notice
    c.subgrade_damping_kNs_m = 1.0
    assert c.edited() == ["subgrade_damping_kNs_m"]
    c.reset()
    assert c.subgrade_damping_kNs_m == pytest.approx(track.subgrade_damping / 1e3) and c.edited() == []


def test_explicit_values_are_not_overwritten_by_the_preset():
    c = SimulationControls(track="uic60-rigid-sand", rail_pad_stiffness_MN_m=123.0)
    assert c.rail_pad_stiffness_MN_m == 123.0
    assert c.build().track.rail_pad_stiffness == 123e6


def test_a_changed_spectrum_family_keeps_the_class_the_user_had():
    c = SimulationControls()
    c.spectrum_class = "3"
    c.spectrum = "german"
    assert c.spectrum_class in ("low", "high") and c.param.spectrum_class.objects == ["low", "high"]
    c.spectrum_class = "high"
    c.spectrum = "fra"
    assert c.spectrum_class == "3"  # not silently the roughest (1) nor the default (6)
    c.spectrum = "german"
    assert c.spectrum_class == "high"
    assert c.build().irregularity.spectrum == "german-high"


def test_spectrum_families_cover_every_spectrum():
    families = state.spectrum_families()
    names = {name for classes in families.values() for name in classes.values()}
    assert names == set(rv_irregularity.spectrum_names())
    assert families["fra"]["6"] == "fra6" and families["german"]["low"] == "german-low"


def test_sessions_do_not_share_state():
    a, b = SimulationControls(), SimulationControls()
    a.track = "uic60-rigid-clay"
    assert b.track == "alcamo-marsala"
    assert b.param.joint_position_m.softbounds[1] == pytest.approx(presets.track("alcamo-marsala").length)


# --- messages of bad combinations, in the controls' units --------------------------------------
def test_time_step_message_in_microseconds():
    limit_us = railviz.max_time_step(presets.vehicle("ALn688"), presets.track("alcamo-marsala")) * 1e6
    outcome = run_settings(SimulationControls(dt_us=900.0).settings())
    assert not outcome.ok
    assert outcome.error == (f"Invalid input: Time step: 900 µs is too large for this train and track; "
                             f"allowed up to {math.floor(limit_us):g} µs")


def test_wheel_flat_messages_in_millimetres_with_the_hand_worked_limit():
    radius = presets.vehicle("ALn688").wheel_radius
    limit_mm = 50.0 ** 2 / (16 * radius * 1e3)  # (L^2 / 16 r) for a 50 mm flat, in mm
    outcome = run_settings(SimulationControls(defect="wheel flat", flat_depth_mm=3.0, flat_length_mm=50.0).settings())
    assert f"allowed up to {limit_mm:.3g} mm" in outcome.error and "3 mm" in outcome.error
    outcome = run_settings(SimulationControls(defect="wheel flat", flat_wheel=9).settings())
    assert "from 1 to 4" in outcome.error and "4 wheels" in outcome.error
    outcome = run_settings(SimulationControls(defect="dipped joint", joint_position_m=500.0).settings())
    assert "from 0 to 64.35 m" in outcome.error


def test_roughness_and_corrugation_controls_go_to_the_model_in_si_units():
    c = SimulationControls(roughness="iso3095", roughness_level_dB=6.0, roughness_shortest_mm=12.5,
                           corrugation="isolated", corrugation_wavelength_mm=50.0, corrugation_depth_um=40.0,
                           corrugation_length_m=3.0, corrugation_position_m=20.0)
    parts = c.build().irregularity.components
    assert [type(p) for p in parts] == [rv_irregularity.RandomProfile, rv_irregularity.RoughnessProfile,
                                        rv_irregularity.Corrugation]
    assert parts[1] == rv_irregularity.RoughnessProfile(rail="iso3095", seed=1, level_offset=6.0,
                                                        wavelength_min=0.0125)
    assert parts[2] == rv_irregularity.Corrugation(wavelength=0.05, depth=40e-6, length=3.0, position=20.0)
    assert parts[2].n_waves == 60  # 3 m of 50 mm waves
    # off by default, and their values then run nothing new
    assert SimulationControls().build().irregularity == rv_irregularity.RandomProfile(spectrum="fra6", seed=1)
    unused = state.unused_parameters(SimulationControls().settings())
    assert {"roughness_level_dB", "corrugation_depth_um", "corrugation_position_m"} <= unused
    periodic = state.unused_parameters(SimulationControls(corrugation="periodic").settings())
    assert "corrugation_depth_um" not in periodic and "corrugation_length_m" in periodic


def test_corrugation_and_filter_messages_in_the_controls_units():
    # the largest slope pi d / lambda is 0.2: for 50 mm waves at most 0.2 * 50 mm / pi = 3183 um deep
    outcome = run_settings(SimulationControls(corrugation="periodic", corrugation_depth_um=4000.0).settings())
    assert outcome.error == ("Invalid input: Corrugation depth: 4000 µm is too deep for a 50 mm wavelength; "
                             "allowed up to 3183 µm")
    outcome = run_settings(SimulationControls(filter_Hz=6000.0).settings())
    assert "6000 Hz is too high for a 100 µs time step; allowed below 5000 Hz" in outcome.error
    assert SimulationControls().try_set("roughness_level_dB", "99") == (
        "Roughness above the limit: 99 dB refused; allowed from -40 to 40 dB.")


def test_resolution_notes_speak_the_controls_units_and_agree_with_the_run():
    rough = SimulationControls(speed_kmh=100.0, roughness="iso3095", roughness_shortest_mm=3.0)
    for c in (rough, SimulationControls(), SimulationControls(corrugation="periodic", filter_Hz=2000.0)):
        outcome = run_settings(c.settings())
        # one note of the app for each problem simulate itself found (it says them in SI units)
        assert len(outcome.notes) == len(outcome.result.description["resolution"])
    outcome = run_settings(rough.settings())
    assert len(outcome.notes) == 3  # time step, rail modes and filter all too coarse for 3 mm waves
    dt_note = outcome.notes[0]
    # by hand: the 3.15 mm band starts at 2.82 mm; 100 km/h over it is 27.78 / 0.00282 = 9856 Hz,
    # and 10 steps a period need 1 / 98 560 s = 10.1 µs
    assert rough.build().irregularity.shortest_wavelength == pytest.approx(2.82e-3, abs=0.005e-3)
    assert "2.82 mm, excites 9856 Hz at 100 km/h: a time step of 100 µs gives 1 steps per period" in dt_note
    assert "at most 10 µs" in dt_note and " s " not in dt_note and "(Advanced)" in outcome.notes[2]


def test_wheel_numbering_is_one_based_in_the_app_and_zero_based_in_python():
    c = SimulationControls(defect="wheel flat", flat_wheel=2)
    flat = c.build().irregularity.components[1]
    assert isinstance(flat, rv_irregularity.WheelFlat) and flat.wheel == 1
    assert "wheel=1" in export.python_script(c.settings()) and "Python counts from 0" in export.python_script(
        c.settings())


# --- the run budget -----------------------------------------------------------------------------
def test_budget_refuses_runs_too_large_and_says_the_limit():
    with pytest.raises(BudgetExceeded, match="at most 6 vehicles, got 7"):
        build_inputs(SimulationControls(n_vehicles=7).settings(), DEFAULT_BUDGET)
    # 1 km/h over the 64 m section: (64.35 - 2 * 0.65 - wheel span) m at 1/3.6 m/s in 100 µs steps
    inputs = build_inputs(SimulationControls(speed_kmh=1.0).settings())
    train = inputs.train
    expected = (64.35 - 2 * 0.65 - train.wheel_span) / (1 / 3.6) / 1e-4
    assert inputs.steps == pytest.approx(expected, abs=2)
    with pytest.raises(BudgetExceeded, match="raise the speed or the time step"):
        build_inputs(SimulationControls(speed_kmh=1.0).settings(), DEFAULT_BUDGET)
    small = RunBudget(max_track_length_m=100.0)
    with pytest.raises(BudgetExceeded, match="at most 100 m"):
        build_inputs(SimulationControls(n_vehicles=6).settings(), small)
    outcome = run_settings(SimulationControls(n_vehicles=7).settings(), budget=DEFAULT_BUDGET)
    assert outcome.error.startswith("Too large for this server:")
    assert "6 vehicles" in DEFAULT_BUDGET.describe()


def test_work_estimate_separates_light_and_heavy_runs():
    light = build_inputs(SimulationControls().settings())
    heavy = build_inputs(SimulationControls(n_vehicles=6, speed_kmh=20.0, dt_us=50.0).settings())
    assert DEFAULT_BUDGET.work(light) < DEFAULT_BUDGET.heavy_work < DEFAULT_BUDGET.work(heavy)
    # steps x (modes + 2 sleepers + 10 per vehicle): 17,860 x (200 + 200 + 10) for the paper's case
    assert DEFAULT_BUDGET.work(light) == pytest.approx(17860 * 410, rel=1e-3)


# --- key numbers and figures --------------------------------------------------------------------
def test_key_numbers_match_the_result(default_outcome):
    r = default_outcome.result
    numbers = summarize(default_outcome)
    load = presets.vehicle("ALn688").static_wheel_loads().mean() / 1e3
    assert numbers["Static wheel load"] == (pytest.approx(load), "kN")
    assert numbers["Peak contact force"][0] == pytest.approx(r.contact_force.max() / 1e3)
    assert numbers["Degrees of freedom"] == (410, "-")
    assert default_outcome.label.startswith("ALn688 on alcamo-marsala at 90 km/h, FRA 6, seed 1")


def test_decimate_keeps_peaks():
    x = np.linspace(0, 1, 100_001)
    y = np.sin(40 * x) + (np.abs(x - 0.3217) < 1e-5) * 5.0
    xs, ys = plots.decimate(x, y, 500)
    assert xs.size <= 2 * 500 + 200
    assert ys.max() == y.max() and ys.min() == y.min() and np.all(np.diff(xs) >= 0)


@pytest.mark.parametrize("n", [17_800, 999_999, 1_003])
@pytest.mark.parametrize("where", ["bucket", "tail"])
def test_decimation_is_bounded_and_keeps_peaks_in_the_last_short_bucket(n, where):
    # 17 800 and 999 999 samples leave 16 and 1999 samples after the last whole bucket of 500
    y = np.sin(np.linspace(0.0, 60.0, n))
    peak = n - 2 if where == "tail" else n // 3
    y[peak], y[peak + 1] = 7.0, -7.0
    idx = plots.decimation_indices(y, 500)
    assert idx.size <= 2 * 500
    assert np.all(np.diff(idx) > 0) and idx[0] >= 0 and idx[-1] < n
    assert y[idx].max() == y.max() == 7.0 and y[idx].min() == y.min() == -7.0


def test_figure_data_names_every_wheel_and_pins_by_what_differs(default_outcome):
    faster = run_settings(dict(default_outcome.settings, speed_kmh=120.0))
    data = plots.figure_data(default_outcome)
    assert [s.name for s in data["contact_force"].series] == ["wheel 1", "wheel 2", "wheel 3", "wheel 4"]
    loads = presets.vehicle("ALn688").static_wheel_loads() / 1e3
    assert sorted(v for v, _ in data["contact_force"].hlines) == pytest.approx(sorted(set(np.round(loads, 2))))
    data = plots.figure_data(faster, [default_outcome])
    names = [s.name for s in data["rail_acceleration"].series]
    assert names == ["now: 120 km/h", "pin 1: 90 km/h"]
    # by position: the first wheel's chainage, so that runs at different speeds line up
    data = plots.figure_data(faster, [default_outcome], x_axis="position")
    for run, series in zip((faster, default_outcome), data["rail_displacement"].series):
        x0 = run.result.wheel_position[:, 0]
        assert series.x[0] == pytest.approx(x0[0]) and series.x[-1] == pytest.approx(x0[-1])
    assert data["rail_displacement"].series[0].x[-1] == pytest.approx(
        data["rail_displacement"].series[1].x[-1], abs=0.01)


def test_figures_update_in_place_when_only_the_data_changes(default_outcome):
    figures = plots.FigureSet(lambda name: type("Pane", (), {"object": None})())
    style = plots.Style()
    assert figures.show(plots.figure_data(default_outcome), style) is False
    profile = figures._sources["irregularity"][0].data  # noqa: SLF001
    faster = run_settings(dict(default_outcome.settings, speed_kmh=120.0))
    assert figures.show(plots.figure_data(faster), style) is True  # same curves: data only
    # the profile along the track does not depend on the speed: that figure is left alone
    assert figures._sources["irregularity"][0].data is profile  # noqa: SLF001
    source = figures._sources["rail_acceleration"][0]  # noqa: SLF001 - the test looks inside
    assert source.data["time"][-1] == pytest.approx(faster.result.time[-1])
    assert np.max(source.data["y"]) == pytest.approx(np.max(faster.result.rail_acceleration))
    assert figures.rebuilds == len(plots.PLOT_NAMES)  # each figure built once
    # two cars: only the contact forces gain curves (8 wheels); the other figures keep theirs
    train = run_settings(dict(faster.settings, n_vehicles=2))
    assert figures.show(plots.figure_data(train), style) is False
    assert figures.rebuilds == len(plots.PLOT_NAMES) + 1
    assert len(figures._sources["contact_force"]) == 8  # noqa: SLF001
    assert figures._sources["rail_acceleration"][0] is source  # noqa: SLF001 - kept, new data
    assert source.data["time"][-1] == pytest.approx(train.result.time[-1])
    assert figures.show(plots.figure_data(faster, [default_outcome]), style) is False  # a pin: new curves
    assert figures.show(plots.figure_data(faster, [default_outcome]), plots.Style(presentation=True)) is False
    fig = figures.panes["contact_force"].object
    assert fig.title.text_font_size == "17pt" and fig.legend[0].click_policy == "mute"
    assert fig.select_one({"type": __import__("bokeh.models", fromlist=["HoverTool"]).HoverTool}).mode == "vline"


def test_png_export_has_the_figures(default_outcome):
    png = plots.png_of(plots.figure_data(default_outcome), "caption")
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000


def test_the_rail_model_control_reaches_the_track():
    c = SimulationControls()
    assert c.rail_model == "euler" and c.build().track.rail_model == "euler"  # the paper's rail
    assert "not one of the choices" in c.try_set("rail_model", "rigid")
    assert c.try_set("rail_model", "timoshenko") == "" and "Timoshenko rail" in describe_settings(c.settings())
    track = c.build().track
    assert track.rail_model == "timoshenko" and track.n_modes == c.n_modes
    # Shear and rotary inertia soften only the short bending waves: the longest mode keeps its
    # frequency, the shortest (the 0.64 m waves near the pinned-pinned resonance) drops.
    euler = rail_modes(track.replace(rail_model="euler")).angular_frequency
    timoshenko = rail_modes(track).angular_frequency
    assert timoshenko[0] == pytest.approx(euler[0], rel=1e-3)
    assert np.all(timoshenko <= euler * (1 + 1e-12)) and timoshenko[-1] < 0.95 * euler[-1]


# --- export -------------------------------------------------------------------------------------
def test_python_script_reproduces_the_run(tmp_path):
    c = SimulationControls(speed_kmh=110.0, rail_pad_stiffness_MN_m=150.0, defect="wheel flat", flat_wheel=3,
                           roughness="iso3095", roughness_level_dB=-5.0, corrugation="isolated",
                           corrugation_wavelength_mm=60.0, filter_Hz=800.0, rail_model="timoshenko")
    outcome = run_settings(c.settings())
    script = tmp_path / "case.py"
    script.write_text(export.python_script(c.settings()))
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, check=True)
    printed = dict(line.split() for line in out.stdout.splitlines())
    for key, value in outcome.result.maxima().items():
        assert float(printed[key]) == pytest.approx(value, rel=1e-5), key


def test_study_toml_defines_the_same_case():
    c = SimulationControls(n_vehicles=2, subgrade_stiffness_MN_m=40.0, defect="dipped joint",
                           corrugation="periodic", filter_Hz=1000.0, rail_model="timoshenko")
    inputs = c.build()
    study = studies.study_from_toml(export.study_toml(c.settings()))
    case = study.cases[0]
    assert case.resolved_track() == inputs.track
    assert case.n_vehicles == 2 and case.dt == inputs.options["dt"] and case.speed == inputs.speed
    assert case.filter_cutoff == 1000.0
    built = case.build_irregularity()
    assert [type(p) for p in built.components] == [type(p) for p in inputs.irregularity.components]
    assert built.components[1:] == inputs.irregularity.components[1:]


# --- the session view ---------------------------------------------------------------------------
def test_view_runs_pins_and_compares(view):
    view.request()
    assert view.shown.ok and not view.error and not view.busy and view.runs == 1
    view.pin()
    view.controls.speed_kmh = 120.0
    assert [p.settings["speed_kmh"] for p in view.pins] == [90.0]
    assert view._table.object is None  # noqa: SLF001 - not filled before its tab is built
    view.compare_panel()
    table = view._table.object  # noqa: SLF001
    assert list(table["run"]) == ["now", "pin 1"] and "120 km/h" in table["settings"][0]
    for speed in (100.0, 110.0, 130.0, 140.0):
        view.controls.speed_kmh = speed
        view.pin()
    assert len(view.pins) == 5 and len({p.settings["speed_kmh"] for p in view.pins}) == 5
    assert "pin 5" in view.caption()


def test_the_csv_has_every_step_of_the_run_on_display(view):
    view.request()
    assert view.shown.result is None  # the page holds the compact run, as from a worker
    # what the download button serves; a coroutine, run on its own loop (the browser tests
    # may leave one running in this thread)
    with concurrent.futures.ThreadPoolExecutor(1) as thread:
        csv = thread.submit(asyncio.run, view._csv()).result().getvalue()  # noqa: SLF001
    full = run_settings(view.controls.settings()).result.to_dataframe()
    lines = csv.splitlines()
    assert len(lines) == len(full) + 1 and lines[0] == ",".join(full.columns)
    assert lines[-1] == full.tail(1).to_csv(index=False, header=False).strip()


def test_once_the_page_has_loaded_a_change_sends_no_style_sheets():
    # New style sheets for a pane make the browser load them and lay out the whole page again
    # (a few tenths of a second): that belongs to the page's load, not to a visitor's change.
    from bokeh.document import Document
    from bokeh.document.events import ModelChangedEvent

    from railviz.app.server import create_app
    from railviz.app.view import LocalPool

    template = create_app(pool=LocalPool())
    view = template.view
    view.request()  # the first plots, sent with the page (as the server's cached default case)
    doc = Document()
    template.server_doc(doc)
    view.load_pane_styles()  # what the page's load does
    changed = []
    doc.on_change(lambda e: changed.append(e.attr) if isinstance(e, ModelChangedEvent) else None)
    view.controls.speed_kmh += 5
    assert view.runs == 2 and view.error == ""
    assert "text" in changed and "stylesheets" not in changed
    view.close()


def test_a_refused_value_changes_nothing_else(view):
    view.request()
    field = view._fields["speed_kmh"]  # noqa: SLF001
    runs = view.runs
    field.widget.value = -5.0  # what typing -5 into the box does
    assert field.message.visible and "allowed from 1 to 720 km/h" in field.message.object
    assert field.widget.value == 90.0 and view.controls.speed_kmh == 90.0 and view.runs == runs
    field.widget.value = 95.0
    assert not field.message.visible and view.controls.speed_kmh == 95.0 and view.runs == runs + 1


def test_changes_of_unused_controls_do_not_rerun(view):
    view.request()
    view.controls.joint_depth_mm = 4.0  # no defect selected: nothing changes
    assert view.runs == 1
    view.controls.defect = "dipped joint"
    assert view.runs == 2 and "dipped joint" in view.shown.label


def test_view_shows_errors_and_recovers(view):
    view.request()
    good = view.shown
    view.controls.dt_us = 900.0
    assert view.error.startswith("Invalid input: Time step") and view._error.visible  # noqa: SLF001
    assert view.shown is good
    view.controls.dt_us = 100.0
    assert view.error == "" and view.shown is not good


def test_every_scenario_is_a_valid_run_within_the_budget():
    for scenario in SCENARIOS.values():
        c = SimulationControls(track=scenario.settings.get("track", "alcamo-marsala"))
        c.param.update(**scenario.settings)
        build_inputs(c.settings(), DEFAULT_BUDGET)
        assert len(scenario.explanation) > 80


def test_a_comparison_scenario_sets_the_controls_and_pins_its_partner(view):
    view.controls.speed_kmh = 150.0
    view.apply_scenario("Rigid against elastic fastener")
    assert view.controls.track == "uic60-elastic-sand" and view.controls.speed_kmh == 108.0
    assert view.controls.rail_pad_stiffness_MN_m == pytest.approx(
        presets.track("uic60-elastic-sand").rail_pad_stiffness / 1e6)
    assert [p.settings["track"] for p in view.pins] == ["uic60-rigid-sand"]
    assert view.pins[0].settings["rail_pad_stiffness_MN_m"] == pytest.approx(
        presets.track("uic60-rigid-sand").rail_pad_stiffness / 1e6)
    assert view.controls.notice.startswith("The same case with an elastic rail pad")
    # what the explanation says: the elastic pad lowers the rail-sleeper force and deflects more
    now, rigid = summarize(view.shown), summarize(view.pins[0])
    assert now["Peak rail–sleeper force"][0] < rigid["Peak rail–sleeper force"][0]
    assert now["Peak rail displacement"][0] > rigid["Peak rail displacement"][0]


def test_the_corrugation_scenario_shows_the_pinned_pinned_peak():
    scenario = SCENARIOS["Corrugation at 100 km/h: the pinned–pinned peak"]
    c = SimulationControls()
    c.param.update(**scenario.settings)
    outcome = run_settings(c.settings())
    r = outcome.result
    f, psd = plots.acceleration_psd(r.time, r.rail_acceleration, r.filter_cutoff)
    pinned_pinned = railviz.resonances(presets.track("alcamo-marsala"))["pinned_pinned"]
    # excited at speed / wavelength, about the pinned-pinned frequency, and resolved (no note)
    assert 27.0e-3 * pinned_pinned * 3.6 == pytest.approx(100.0, rel=0.02)
    assert f[np.argmax(psd)] == pytest.approx(pinned_pinned, rel=0.05)
    assert outcome.notes == () and r.description["resolution"] == ()
    smooth = run_settings(SimulationControls(speed_kmh=100.0).settings()).result
    assert np.max(np.abs(r.rail_acceleration)) > 100 * np.max(np.abs(smooth.rail_acceleration))


def test_url_values_are_restored_track_first():
    from railviz.app.server import restore_from_url
    from railviz.app.view import LocalPool, SimulationView

    v = SimulationView(pool=LocalPool())
    problems = restore_from_url(v, {"rail_pad_stiffness_MN_m": "500", "track": '"uic60-rigid-sand"',
                                    "speed_kmh": "120", "seed": "-3"})
    assert v.controls.track == "uic60-rigid-sand" and v.controls.rail_pad_stiffness_MN_m == 500.0
    assert v.controls.speed_kmh == 120.0 and v.controls.seed == 1
    assert problems == ["Seed: -3 refused; allowed from 0 to 4.29497e+09."]


def test_sweep_gives_the_peak_of_each_single_run(view):
    sweep = view.sweep
    sweep.param.update(variable="speed_kmh", start=60.0, stop=120.0, points=3)
    sweep.run()
    assert not sweep.running and len(sweep.results) == 3 and sweep._progress.value == 100  # noqa: SLF001
    single = run_settings(dict(view.controls.settings(), speed_kmh=90.0))
    assert sweep.results[1]["contact_force"] == pytest.approx(single.result.contact_force.max() / 1e3)
    xs, ys = sweep._plot_data()  # noqa: SLF001
    assert list(xs) == [60.0, 90.0, 120.0] and np.all(np.isfinite(ys))
    sweep.param.update(start=-10.0)
    sweep.run()
    assert "outside the control's range" in sweep.message


def test_receptance_tab_follows_the_track_controls(view):
    from railviz import receptance, resonances

    tab = view.receptance
    tab.param.update(points=30, fmin_Hz=50.0, fmax_Hz=1500.0)
    assert tab.data is None  # nothing is computed while the tab is closed
    tab.active = True
    data = tab.data
    track = presets.track("alcamo-marsala")
    direct = receptance(track, np.geomspace(50.0, 1500.0, 30), "midspan")
    assert data["curves"]["euler"][0] == pytest.approx(direct.magnitude)
    assert data["resonances"]["euler"] == resonances(track)
    assert data["resonances"]["timoshenko"]["pinned_pinned"] < data["resonances"]["euler"]["pinned_pinned"]
    assert "pinned-pinned" in tab.message and set(tab._panes) == {"magnitude", "phase", "decay"}  # noqa: SLF001
    view.controls.rail_pad_stiffness_MN_m = 2 * view.controls.rail_pad_stiffness_MN_m  # stiffer pads
    softer_peak = data["resonances"]["euler"]["rail_on_pads"]
    assert tab.data["resonances"]["euler"]["rail_on_pads"] > softer_peak


class _HeldPool:
    """Keeps each submitted job, to deliver its value later in any order."""

    def __init__(self):
        self.jobs = []

    def submit(self, session, kind, settings, on_done, function=None, cancel_running=True):
        self.jobs.append((settings, on_done, function))
        return "queued"

    def cancel(self, *args, **kwargs):
        pass


def test_an_older_receptance_ending_after_a_newer_one_is_not_shown():
    from railviz.app import worker
    from railviz.app.receptance import ReceptanceView

    controls = SimulationControls()
    pool = _HeldPool()
    tab = ReceptanceView(controls, pool, "s", lambda fn, *args: fn(*args), points=20)
    tab.active = True
    controls.rail_pad_stiffness_MN_m = 2 * controls.rail_pad_stiffness_MN_m
    (old, old_done, job), (new, new_done, _) = pool.jobs
    new_done(job(None, new))
    stiff = tab.data["resonances"]["euler"]["rail_on_pads"]
    old_done(job(None, old))  # the softer track's, late
    assert tab.data["resonances"]["euler"]["rail_on_pads"] == stiff
    assert stiff > worker.receptance_job(None, old)["resonances"]["euler"]["rail_on_pads"]


def test_a_superseded_receptance_stops_between_its_parts(monkeypatch):
    from railviz.app import worker

    settings = dict(SimulationControls().settings(), position="midspan", fmin_Hz=50.0, fmax_Hz=1500.0, points=20)
    flags = [0]
    computed = []
    receptance = railviz.receptance

    def superseded_after_the_first(*args, **kwargs):
        computed.append(kwargs.get("rail_model"))
        flags[0] = 1  # a newer request sets slot 0's flag while this part runs
        return receptance(*args, **kwargs)

    monkeypatch.setattr(worker, "_CANCEL", flags)
    monkeypatch.setattr(railviz, "receptance", superseded_after_the_first)
    assert worker.receptance_job(0, settings) is None
    assert computed == ["euler"]  # the Timoshenko rail was not computed
    flags[0] = 0
    assert isinstance(worker.receptance_job(None, settings), dict)  # a job without a slot runs on


def test_app_command_defaults_to_this_machine_and_refuses_bad_options(capsys):
    from railviz.cli import build_parser, main

    args = build_parser().parse_args(["app"])
    assert (args.address, args.port, args.show) == ("127.0.0.1", 5006, False)
    with pytest.raises(SystemExit) as exit_info:
        main(["app", "--port", "70000"])
    assert exit_info.value.code == 2 and "--port" in capsys.readouterr().err
    assert main(["app", "--study-root", "/nonexistent/folder"]) == 2
    assert "railviz: error: --study-root must be an existing folder" in capsys.readouterr().err
