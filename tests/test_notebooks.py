"""Run the notebooks in notebooks/ and check the numbers they compute.

Each notebook is executed with nbclient in its own kernel, working directory notebooks/, with
``FAST = True`` forced right after its parameters cell. Any cell that raises fails the test.
A cell appended here prints the notebook's ``summary`` dict as JSON, and the tests check that
those numbers are physically sensible. One notebook is executed once per test module (a
module-scoped fixture), about 15-20 s each on a 2-core machine.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import nbclient
import nbformat
import numpy as np
import pytest

from railviz import presets

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
NAMES = ["01_validation_case.ipynb", "02_speed_and_stiffness.ipynb", "03_defects_and_trains.ipynb",
         "04_sensitivity.ipynb", "05_receptance_and_roughness.ipynb"]
MARKER = "@@railviz-notebook-summary@@"


def _parameters_index(nb) -> int:
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code" and "parameters" in cell.metadata.get("tags", []):
            return i
    raise AssertionError("notebook has no cell tagged 'parameters'")


def execute(name: str):
    """Execute a notebook (FAST = True) and return it with its ``summary`` dict."""
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    nb.cells.insert(_parameters_index(nb) + 1, nbformat.v4.new_code_cell("FAST = True"))
    nb.cells.append(nbformat.v4.new_code_cell(
        f"import json as _json\nprint({MARKER!r} + _json.dumps(summary))"))
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOKS)}},
    )
    client.execute()  # raises CellExecutionError naming the cell if any cell fails
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors, errors
    stderr = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                     for o in c.outputs if o.output_type == "stream" and o.name == "stderr")
    assert "RailvizWarning" not in stderr, stderr
    # Offline: BokehJS and Panel's JS are inlined, never fetched from a CDN. (Optional extras
    # such as Panel's stylesheets or MathJax for LaTeX labels may still be named by URL;
    # without them the plots render all the same.)
    outputs = json.dumps([o for c in nb.cells if c.cell_type == "code" for o in c.outputs])
    scripts = re.findall(r"https?://(?:cdn\.bokeh\.org|cdn\.holoviz\.org)[^\"'\s\\]*\.js\b",
                         outputs)
    assert not scripts, f"{name} loads scripts from a CDN: {sorted(set(scripts))[:3]}"
    text = "".join(o.get("text", "") for o in nb.cells[-1].outputs if o.output_type == "stream")
    line = next(line for line in text.splitlines() if line.startswith(MARKER))
    return nb, json.loads(line[len(MARKER):])


def _summary_fixture(name: str):
    """A module-scoped fixture: the summary of notebook ``name``, executed once."""
    @pytest.fixture(scope="module")
    def summary():
        return execute(name)[1]
    return summary


# --- Stored form (no execution) -------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_notebook_is_stored_clean(name):
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{name}: cell {cell.id} has stored outputs"
            assert cell.execution_count is None, f"{name}: cell {cell.id} has an execution count"
    params = nb.cells[_parameters_index(nb)]
    assert "FAST = True" in params.source
    assert _parameters_index(nb) <= 2, "the parameters cell should be at the top"


# --- 01: the validation case ----------------------------------------------------------------

validation = _summary_fixture("01_validation_case.ipynb")


def test_validation_case_model_size_and_loads(validation):
    s = validation
    assert s["n_dof"] == 410
    q = float(presets.vehicle("ALn688").static_wheel_loads()[0])
    np.testing.assert_allclose(s["static_wheel_load_N"], q, rtol=1e-12)
    # FRA class 6 is good track: a small dynamic increment, no loss of contact.
    assert s["peak_contact_force_N"] > q
    assert 1.0 < s["dynamic_factor"] < 1.2
    assert s["steps_loss_of_contact"] == 0
    assert 1e-4 < s["peak_rail_displacement_m"] < 2e-3
    assert 0.0 < s["peak_sleeper_acceleration_m_s2"] < s["peak_rail_acceleration_m_s2"] < 10.0


def test_validation_case_start_from_rest(validation):
    s = validation
    # From rest the wheels just touch the profile (zero force at t = 0), then the falling
    # vehicle lands and bounces: loss of contact only early in the run, within the paper's 0.2 s.
    assert s["rest_contact_force_at_t0_N"] == 0.0
    assert s["rest_steps_loss_of_contact"] > 0
    assert s["rest_loss_of_contact_ends_s"] < 0.2


def test_validation_case_spectra_and_filter(validation):
    s = validation
    # The profile (wavelengths >= 1 m at 25 m/s) excites below ~25 Hz.
    assert s["dominant_rail_frequency_Hz"] < 40.0
    # ... so filtering at 500 Hz changes little; a wheel flat's impacts are another matter.
    assert s["raw_vs_filtered_rms_validation"] < 0.05
    assert abs(s["raw_vs_filtered_peak_validation"]) < 0.01
    assert s["flat_rail_acc_raw_m_s2"] > 1.5 * s["flat_rail_acc_filtered_m_s2"]
    assert s["flat_filtered_change_half_dt"] < s["flat_raw_change_half_dt"]
    assert s["flat_filtered_change_half_dt"] < 0.05


# --- 02: speed and stiffness ----------------------------------------------------------------

speed_stiffness = _summary_fixture("02_speed_and_stiffness.ipynb")


def test_dipped_joint_force_grows_with_speed(speed_stiffness):
    s = speed_stiffness
    speeds = np.array(s["speeds_kmh"])
    peak = np.array(s["dip_peak_force_N"])
    factor = np.array(s["dip_dynamic_factor"])
    assert len(speeds) >= 3 and np.all(np.diff(speeds) > 0)
    assert np.all(np.diff(peak) > 0), peak
    assert np.all(factor > 1.0)
    assert factor[-1] > 2.0
    # Faster than linear growth of the increment over the static load.
    increment = peak - s["static_wheel_load_N"]
    assert increment[-1] / increment[0] > speeds[-1] / speeds[0]
    assert np.all(np.diff(s["dip_rail_sleeper_force_N"]) > 0)
    # Good track without the dip: close to static at every speed.
    assert np.all((np.array(s["random_dynamic_factor"]) > 1.0)
                  & (np.array(s["random_dynamic_factor"]) < 1.2))
    assert 30.0 < s["ring_frequency_Hz"] < 300.0


def test_track_stiffness_spreads_the_load(speed_stiffness):
    s = speed_stiffness
    disp, seat = s["uic60_rail_displacement_m"], s["uic60_rail_sleeper_force_N"]
    for ground in ("sand", "clay"):
        assert disp[f"uic60-elastic-{ground}"] > disp[f"uic60-rigid-{ground}"]
        assert seat[f"uic60-elastic-{ground}"] < seat[f"uic60-rigid-{ground}"]
        dip_seat = s["dip_uic60_rail_sleeper_force_N"]
        assert dip_seat[f"uic60-elastic-{ground}"] < dip_seat[f"uic60-rigid-{ground}"]
    for fastener in ("rigid", "elastic"):
        assert disp[f"uic60-{fastener}-clay"] > disp[f"uic60-{fastener}-sand"]
    kp = np.array(s["pad_stiffness_N_m"])
    assert np.all(np.diff(kp) > 0)
    assert np.all(np.diff(s["pad_rail_displacement_m"]) < 0)
    assert np.all(np.diff(s["pad_rail_sleeper_force_N"]) > 0)


# --- 03: defects and trains -----------------------------------------------------------------

defects = _summary_fixture("03_defects_and_trains.ipynb")


def test_isolated_and_combined_defects(defects):
    s = defects
    assert s["flat_limit_enforced"] and s["measured_outside_error"]
    assert 1.0 < s["dip_dynamic_factor"] < s["flat_dynamic_factor"]
    # A flat hits once per revolution.
    assert s["flat_impacts"] >= 10
    np.testing.assert_allclose(s["flat_impact_spacing_m"], s["flat_circumference_m"], rtol=0.01)
    # The wheels ran over exactly the profile in the CSV file.
    assert s["measured_max_error_m"] < 1e-12
    assert s["measured_dynamic_factor"] > 1.0
    assert s["combined_dynamic_factor"] > max(s["dip_dynamic_factor"], s["measured_dynamic_factor"])


def test_train_of_three(defects):
    s = defects
    q = float(presets.vehicle("ALn688").static_wheel_loads()[0])
    assert s["train_n_wheels"] == 12
    assert s["train_n_dof"] == 30 + s["train_track_n_dof"]
    np.testing.assert_allclose(s["train_static_loads_N"], q, rtol=1e-12)
    np.testing.assert_allclose(s["train_mean_force_N"], q, rtol=0.02)
    peaks = np.array(s["train_peak_force_N"])
    assert len(peaks) == 12 and np.all(peaks > q)
    assert int(np.argmax(peaks)) == s["train_flat_wheel"]


def test_seeded_runs_are_reproducible(defects):
    s = defects
    assert s["same_seed_identical"]
    assert s["different_seeds_differ"]
    peaks = np.array(s["seed_peak_force_N"])
    assert len(peaks) >= 3
    assert np.all((peaks > s["static_wheel_load_N"]) & (peaks < 1.2 * s["static_wheel_load_N"]))


# --- 04: sensitivity --------------------------------------------------------------------------

sensitivity_nb = _summary_fixture("04_sensitivity.ipynb")


def test_sensitivity_study_ties_inputs_in_pairs(sensitivity_nb):
    s = sensitivity_nb
    assert s["n_cases"] == 64
    # the factorial ties Mv-Ks2, Kp-Cp, Kf-Cf; speed is independent of every other input
    np.testing.assert_allclose(s["tied_pair_correlation"], 1.0, atol=1e-12)
    assert s["untied_max_correlation"] < 1e-12


def test_sensitivity_live_cases_dynamic_outputs(sensitivity_nb):
    s = sensitivity_nb
    assert s["live_ok"]
    force = np.array(s["live_contact_force_N"])
    increment = np.array(s["live_contact_force_increment_N"])
    # the increment takes out the static wheel load, a share of the vehicle's weight
    static = force - increment
    for q, name in zip(static, s["live_vehicle"]):
        v = presets.vehicle(name)
        assert 0.0 < increment.min()
        np.testing.assert_allclose(q, v.static_wheel_loads().max(), rtol=1e-3)


def test_sensitivity_networks_calibration_and_sobol(sensitivity_nb):
    s = sensitivity_nb
    assert s["paper_outputs_compared"] == 6  # every analysed output beside the paper's
    # one true driver found first, by the shipped calibration and by the small live ensemble;
    # the floor on shuffled outputs lies between an equal share and a real driver's share
    assert s["calibration_one_driver_first"]
    assert s["live_first"][0] == "V"
    assert 1 / 8 <= s["null_floor_input"] < 0.5
    # exact factorial indices: the one driver takes all the variance (1 % noise aside)
    assert s["exact_speed_ST"] == pytest.approx(1.0, abs=0.01)
    assert s["exact_other_ST_max"] < 0.01
    assert s["ishigami_covered"]
    # a response of the vehicle mass alone: the vehicle group takes it all
    assert s["group_vehicle_ST"] == pytest.approx(1.0, abs=0.01)
    assert s["group_other_ST_max"] < 0.01
    # the shipped simulator indices: N >= 1024 and intervals in [0, 1]; the two leading inputs
    # of every output known to better than +-0.1 (a mid-range index scatters by about 2 / sqrt(N))
    assert s["simulator_n_base"] >= 1024
    assert s["simulator_intervals_in_unit"]
    assert s["simulator_top_two_half_width_max"] < 0.1


# --- 05: receptance, decay rate and short-wave roughness --------------------------------------

receptance_nb = _summary_fixture("05_receptance_and_roughness.ipynb")


def test_receptance_resonances_and_pinned_pinned(receptance_nb):
    s = receptance_nb
    soft, stiff = s["resonances_soft_Hz"], s["resonances_stiff_Hz"]
    # The pad sets the rail-on-pad resonance; the whole track on the ballast hardly moves.
    assert soft["rail_on_pads"] < 0.5 * stiff["rail_on_pads"]
    np.testing.assert_allclose(soft["track_on_ballast"], stiff["track_on_ballast"], rtol=0.1)
    # The soft pad is the more flexible track.
    assert s["static_soft_m_N"] > s["static_stiff_m_N"]
    # The mid-span receptance peaks at the pinned-pinned frequency; Timoshenko's is lower.
    for model in ("euler", "timoshenko"):
        np.testing.assert_allclose(s[f"peak_midspan_{model}_Hz"], s[f"pinned_pinned_{model}_Hz"],
                                   rtol=2e-3)
    assert 0.7 < s["pinned_pinned_timoshenko_Hz"] / s["pinned_pinned_euler_Hz"] < 0.8
    # One model: the Newmark impulse response's transform is the receptance.
    assert s["impulse_max_relative_error"] < 1e-8


def test_decay_rate_of_soft_and_stiff_pads(receptance_nb):
    s = receptance_nb
    bands = np.array(s["decay_bands_Hz"])
    soft, stiff = np.array(s["decay_soft_dB_m"]), np.array(s["decay_stiff_dB_m"])
    assert np.all(soft >= 0.99 * s["decay_lower_limit_dB_m"])
    # Above the soft pad's resonance its rail decouples: slow decay, far below the stiff pad's.
    mid = (bands >= 400) & (bands <= 1000)
    assert np.all(soft[mid] < 2.0) and np.all(stiff[mid] > 3 * soft[mid])


def test_short_wave_roughness_shows_the_pinned_pinned_peak(receptance_nb):
    s = receptance_nb
    assert s["rough_peak_rail_acceleration_m_s2"] > 20 * s["smooth_peak_rail_acceleration_m_s2"]
    np.testing.assert_allclose(s["rough_spectrum_peak_Hz"], s["pinned_pinned_track_Hz"], rtol=0.15)
