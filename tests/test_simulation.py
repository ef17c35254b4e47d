"""Physics checks of the coupled solver against results that do not come from railviz."""

import math

import numpy as np
import pytest

import railviz
import railviz.simulation
from railviz import assembly, newmark, presets
from railviz.irregularity import DippedJoint, RandomProfile
from railviz.simulation import run_layout

from reference import SineProfile, dense_newmark, sdof_exact, winkler_deflection


@pytest.fixture(scope="module")
def c62a():
    return presets.vehicle("C62A")


# --- Newmark on a single oscillator ----------------------------------------------------------

def test_newmark_sdof_second_order_and_no_numerical_damping():
    omega, zeta = 2 * np.pi * 5.0, 0.02
    m, k = 1.0, omega**2
    c = 2 * zeta * omega * m
    t_end = 2.0
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        n = int(round(t_end / dt))
        t, u, _, _ = newmark.integrate_linear([[m]], [[c]], [[k]], [0.0], [1e-3], [0.0], dt, n)
        errors.append(np.max(np.abs(u[:, 0] - sdof_exact(omega, zeta, 1e-3, 0.0, t))))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.6) & (ratios < 4.4)), ratios

    # Undamped: the average-acceleration rule keeps the energy exactly (to round-off).
    dt, n = 1e-2, 20000  # 1000 periods, coarse on purpose
    _, u, v, _ = newmark.integrate_linear([[m]], [[0.0]], [[k]], [0.0], [1.0], [0.0], dt, n)
    energy = 0.5 * k * u[:, 0] ** 2 + 0.5 * m * v[:, 0] ** 2
    np.testing.assert_allclose(energy, energy[0], rtol=1e-9)


# --- The structured kernel against the plain dense formulation --------------------------------

@pytest.mark.parametrize("layout", ["three-layer, one vehicle", "two-layer, train of two"])
def test_kernel_matches_dense_newmark_with_contact(aln688, alcamo, layout):
    track = alcamo.replace(mode_count=60)
    train = railviz.Train(vehicles=(aln688,))
    if layout.startswith("two-layer"):
        track = alcamo.replace(length=104.65, mode_count=90, ballast_mass=None,
                               ballast_shear_stiffness=0.0, ballast_shear_damping=0.0,
                               subgrade_stiffness=0.0, subgrade_damping=0.0,
                               ballast_stiffness=60e6)
        train = railviz.Train.of(aln688, 2, spacing=30.0)
    irr = SineProfile(1e-3, 3.0)
    speed, dt, n_check = 30.0, 1e-4, 400
    res = railviz.simulate(train, track, speed, irr, dt=dt, initial="rest", filter_cutoff=None,
                           observe=[track.length / 2])
    system = assembly.system_matrices(train, track)
    x0, _, _ = run_layout(train, track, speed, dt)
    hertz = np.full(train.n_wheels, track.contact_constant(aln688.wheel_radius))
    t = dt * np.arange(n_check + 1)
    z0 = irr.deviation(x0[None, :] + speed * t[:, None], None, 0)
    u0 = np.zeros(system.n_dof)
    # wheels resting on the profile, springs unstretched (the rest start, built by hand)
    for i, veh in enumerate(train.vehicles):
        zw = z0[0, 4 * i: 4 * i + 4]
        zt = np.array([zw[0] + zw[1], zw[2] + zw[3]]) / 2
        u0[10 * i: 10 * i + 10] = [zt.mean(), (zt[0] - zt[1]) / (2 * veh.half_bogie_spacing),
                                   zt[0], (zw[0] - zw[1]) / (2 * veh.half_wheelbase),
                                   zt[1], (zw[2] - zw[3]) / (2 * veh.half_wheelbase), *zw]
    p0 = assembly.contact_force(u0[system.wheel_dofs] - z0[0], hertz)
    yw = assembly.mode_shapes(track, x0)
    f0 = system.gravity_load.copy()
    f0[system.wheel_dofs] -= p0
    f0[system.modal_slice] += yw.T @ p0
    a0 = (f0 - system.stiffness @ u0) / np.diag(system.mass)
    ref, states = dense_newmark(system, track, hertz, x0, speed, z0, dt, n_check, u0, 0 * u0,
                                a0, p0)
    np.testing.assert_allclose(res.contact_force[: n_check + 1], ref, rtol=1e-7, atol=1e-6 * ref.max())
    # the mid-track outputs, which the kernel reads from separately integrated arrays
    y_mid = assembly.mode_shapes(track, [track.length / 2])[0]
    rail_mid = states[:, system.modal_slice] @ y_mid
    np.testing.assert_allclose(res.rail_displacement[: n_check + 1], rail_mid, rtol=1e-7,
                               atol=1e-9 * np.abs(rail_mid).max())
    i_sl = system.modal_slice.stop + track.central_sleeper
    np.testing.assert_allclose(res.sleeper_displacement[: n_check + 1], states[:, i_sl],
                               rtol=1e-7, atol=1e-9 * np.abs(states[:, i_sl]).max())
    assert res.report.steps_with_loss_of_contact > 0  # the first steps fall onto the rail


def test_kernel_second_order_in_time(c62a, short_section):
    """Errors fall four-fold per halving of dt (modes resolved by every dt tried)."""
    irr = SineProfile(2e-3, 3.0)
    coarse_dt, n_compare = 1.6e-4, 600  # compare on the coarsest grid, first 0.096 s
    runs = []
    for dt in (1.6e-4, 8e-5, 4e-5, 2e-5):
        r = railviz.simulate(c62a, short_section, 20.0, irr, dt=dt, n_modes=20,
                             filter_cutoff=None)
        runs.append(r.contact_force[:: int(round(coarse_dt / dt)), 0][:n_compare])
    errors = [np.max(np.abs(run - runs[-1])) for run in runs[:-1]]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.0) & (ratios < 5.5)), (errors, ratios)


# --- Statics and the start -------------------------------------------------------------------

def test_static_start_has_no_transient(aln688, alcamo):
    res = railviz.simulate(aln688, alcamo, 25.0)
    p = res.contact_force
    # total force on the rail equals the weight share at every step (no dynamic excitation
    # but the small sleeper-passing oscillation)
    np.testing.assert_allclose(p.mean(axis=0), res.static_wheel_loads, rtol=2e-3)
    assert np.max(np.abs(p / res.static_wheel_loads - 1)) < 0.02
    rest = railviz.simulate(aln688, alcamo, 25.0, initial="rest")
    assert np.max(np.abs(rest.contact_force / rest.static_wheel_loads - 1)) > 0.2


def test_rest_start_sits_wheels_on_the_profile(aln688, alcamo):
    """From rest on an irregular rail the wheels touch it: no absurd first impact."""
    res = railviz.simulate(aln688, alcamo, 25.0, SineProfile(2e-3, 7.0), initial="rest")
    assert res.contact_force[0].max() == 0.0  # just touching
    assert res.contact_force.max() < 3 * res.static_wheel_load
    # every spring unstretched at t = 0: the vehicle's static deflection builds up later
    np.testing.assert_allclose(res.vehicle_displacement[0, 0, 6:], res.irregularity[0], atol=1e-15)


def test_fit_track_holds_a_train(aln688, alcamo):
    train = railviz.Train.of(aln688, 3)
    longer = railviz.fit_track(alcamo, train, clearance=10.0)
    assert longer.length >= train.wheel_span + 20.0
    assert longer.rail_pad_stiffness == alcamo.rail_pad_stiffness
    assert abs(longer.length / longer.sleeper_spacing - round(longer.length / longer.sleeper_spacing)) < 1e-9
    assert railviz.fit_track(alcamo, aln688, clearance=5.0) is alcamo
    # the modal density of a preset that sets its mode count is kept
    assert longer.n_modes / longer.length == pytest.approx(alcamo.n_modes / alcamo.length, rel=0.01)


def test_a_given_length_too_short_for_mid_track_is_refused_with_the_shortest(aln688):
    """A length you set is run as given; too short, it is refused with the shortest length
    that works: 2 (wheel span + lead + end distance), both 2 pi characteristic lengths."""
    preset = presets.track("uic60-rigid-sand")
    e = railviz.solver.end_distance(preset)
    need = 2.0 * (aln688.wheel_span + 2.0 * e)
    assert railviz.simulation.shortest_section(preset, aln688) == pytest.approx(need)
    bays = math.ceil(need / preset.sleeper_spacing)          # 87 bays of 0.6 m: 52.2 m
    for length in (40.2, (bays - 1) * preset.sleeper_spacing):
        with pytest.raises(ValueError, match=rf"length must be >= {need:.4g} m for every wheel "
                                             rf"of ALn688 .* got {length!r}; fit_length=True"):
            railviz.simulation.check_run(aln688, preset.replace(length=length), 25.0)
    enough = preset.replace(length=bays * preset.sleeper_spacing)
    plan = railviz.simulation.check_run(aln688, enough, 25.0)
    assert plan.lengthened is None and plan.track is enough
    # asked for, any section is lengthened to that whole number of bays
    plan = railviz.simulation.check_run(aln688, preset.replace(length=40.2), 25.0,
                                        fit_length=True)
    assert plan.lengthened == 40.2 and plan.track.length == pytest.approx(enough.length)
    # start/stop run a short section as it is
    plan = railviz.simulation.check_run(aln688, preset.replace(length=40.2), 25.0, start=20.0)
    assert plan.track.length == 40.2


def test_a_preset_at_its_own_length_is_lengthened_unless_told_not_to(aln688):
    preset = presets.track("uic60-rigid-sand")                # 30 m, the paper's section
    softer = preset.replace(rail_pad_stiffness=0.5 * preset.rail_pad_stiffness)  # dashboard
    assert presets.is_preset_length(preset) and presets.is_preset_length(softer)
    assert not presets.is_preset_length(preset.replace(length=40.2))
    assert not presets.is_preset_length(preset.replace(name="my section"))
    for track in (preset, softer):
        plan = railviz.simulation.check_run(aln688, track, 25.0)
        assert plan.lengthened == 30.0 and plan.track == railviz.fit_track(track, aln688)
    with pytest.raises(ValueError, match=r"length must be >= .* got 30.0"):
        railviz.simulation.check_run(aln688, preset, 25.0, fit_length=False)
    for bad in ("yes", 1):
        with pytest.raises(ValueError, match=r"fit_length must be None, True or False"):
            railviz.simulation.check_run(aln688, preset, 25.0, fit_length=bad)
    # a train that does not fit on the section at all is refused; asked for, it is fitted
    train = railviz.Train.of(aln688, 3)
    with pytest.raises(ValueError, match=r"track length must be > .* to hold the train"):
        railviz.simulation.check_run(train, preset, 25.0)
    plan = railviz.simulation.check_run(train, preset, 25.0, fit_length=True)
    assert plan.track == railviz.fit_track(preset, train) and plan.lengthened == 30.0


def test_slow_vehicle_matches_winkler_beam(c62a):
    """Rail deflection at mid-track under a slowly moving vehicle vs Hetenyi's closed form."""
    kp, kb, kf, ls = 60e6, 60e6, 30e6, 0.6
    track = railviz.Track(
        name="winkler", rail_bending_stiffness=6.4e6, rail_mass=60.0, length=36.0,
        sleeper_spacing=ls, rail_pad_stiffness=kp, rail_pad_damping=20e3, sleeper_mass=150.0,
        ballast_stiffness=kb, ballast_damping=20e3, ballast_mass=300.0,
        ballast_shear_stiffness=0.0, ballast_shear_damping=0.0,
        subgrade_stiffness=kf, subgrade_damping=20e3, mode_count=120,
    )
    res = railviz.simulate(c62a, track, 4.0, dt=1e-4, observe=[track.length / 2])
    g = 9.81
    # uniform settlement from the track's own weight (rail, sleepers, ballast)
    rail_w = track.rail_mass * ls * g
    self_weight = (rail_w / kp + (rail_w + track.sleeper_mass * g) / kb
                   + (rail_w + (track.sleeper_mass + track.ballast_mass) * g) / kf)
    k_support = 1 / (1 / kp + 1 / kb + 1 / kf)
    x_mid = track.length / 2
    positions = res.wheel_position
    winkler = np.array([
        winkler_deflection(x_mid, res.static_wheel_loads, positions[i], k_support / ls,
                           track.rail_bending_stiffness)
        for i in range(0, len(positions), 50)
    ])
    simulated = res.rail_displacement[::50] - self_weight
    assert simulated.max() == pytest.approx(winkler.max(), rel=0.03)
    # and the whole influence line, not just its peak
    assert np.max(np.abs(simulated - winkler)) < 0.05 * winkler.max()


# --- Convergence -----------------------------------------------------------------------------

def test_halving_dt_changes_peak_force_by_under_one_percent(c62a, short_section):
    irr = RandomProfile("fra6", seed=3)
    peaks = [railviz.simulate(c62a, short_section, 30.0, irr, dt=dt).contact_force.max()
             for dt in (1e-4, 5e-5)]
    assert abs(peaks[0] / peaks[1] - 1) < 0.01


def test_more_modes_converge(c62a, short_section):
    dip = DippedJoint(depth=1.5e-3, length=0.6, position=12.0)
    peaks = []
    ns = short_section.length / short_section.sleeper_spacing
    for k in (int(ns), int(2 * ns), int(3 * ns)):
        r = railviz.simulate(c62a, short_section, 30.0, dip, n_modes=k)
        peaks.append(r.contact_force.max())
    d1, d2 = abs(peaks[1] - peaks[0]), abs(peaks[2] - peaks[1])
    assert d2 < d1
    assert d2 / peaks[2] < 0.01


def test_filtered_rail_acceleration_converges_in_modes(c62a, short_track):
    dip = DippedJoint(depth=1e-3, length=0.6, position=11.5)
    ns = short_track.length / short_track.sleeper_spacing
    peaks = [np.abs(railviz.simulate(c62a, short_track, 25.0, dip, n_modes=k,
                                     filter_cutoff=300.0, observe=[short_track.length / 2]
                                     ).rail_acceleration).max()
             for k in (int(2 * ns), int(3 * ns))]
    assert abs(peaks[0] / peaks[1] - 1) < 0.03


# --- Contact ---------------------------------------------------------------------------------

def test_zero_force_while_off_the_rail(c62a, short_section):
    dip = DippedJoint(depth=4e-3, length=0.5, position=12.0)
    r = railviz.simulate(c62a, short_section, 40.0, dip)
    assert r.report.steps_with_loss_of_contact > 0
    assert r.report.converged
    # Hertz's law with the detachment rule holds at every step, as solved
    hertz = short_section.contact_constant(c62a.wheel_radius)
    d = r.contact_compression
    np.testing.assert_allclose(r.contact_force, hertz * np.maximum(d, 0) ** 1.5,
                               rtol=1e-8, atol=1e-7 * r.static_wheel_load)
    separated = d < 0
    assert separated.any() and np.all(r.contact_force[separated] == 0.0)
    assert np.all(r.contact_force[d > 1e-7] > 0.0)


class VJoint:
    """A dipped joint as Jenkins et al. idealise it: two rail ends dipping at angle alpha."""

    def __init__(self, alpha, half_length, position):
        self.alpha, self.a, self.x = alpha, half_length, position

    def deviation(self, position, travelled, wheel_index):
        r = np.abs(np.asarray(position) - self.x)
        return np.where(r < self.a, self.alpha * (self.a - r), 0.0)


def _jenkins_p2_increment(vehicle, track, speed, two_alpha):
    """P2 - P0 of Jenkins et al. (1974) with equivalent track values derived from the track."""
    mu = vehicle.rail_share * vehicle.wheelset_mass
    _, _, k, _ = assembly.track_matrices(track)
    y = assembly.mode_shapes(track, [track.length / 2])[0]
    flex = np.linalg.solve(k, np.concatenate([y, np.zeros(k.shape[0] - len(y))]))[: len(y)] @ y
    kt = 1.0 / flex
    ks = 1 / (1 / track.rail_pad_stiffness + 1 / track.ballast_stiffness + 1 / track.subgrade_stiffness)
    cs = 1 / (1 / track.rail_pad_damping + 1 / track.ballast_damping + 1 / track.subgrade_damping)
    ct = kt * cs / ks
    beta = (ks / track.sleeper_spacing / (4 * track.rail_bending_stiffness)) ** 0.25
    mt = (2 / beta) * (track.rail_mass + track.sleeper_mass / track.sleeper_spacing)
    return (two_alpha * speed * math.sqrt(mu / (mu + mt))
            * (1 - ct * math.pi / (4 * math.sqrt(kt * (mu + mt)))) * math.sqrt(kt * mu))


def test_dipped_joint_force_grows_with_speed_like_jenkins_p2(c62a, alcamo):
    track = alcamo.replace(mode_count=200)
    alpha = 2.5e-3
    increments, predicted = [], []
    for speed in (10.0, 20.0, 30.0):
        r = railviz.simulate(c62a, track, speed, VJoint(alpha, 2.0, 32.0))
        from scipy.signal import butter, sosfiltfilt
        sos = butter(4, 150.0, fs=1 / r.report.dt, output="sos")
        p_low = sosfiltfilt(sos, r.contact_force[:, 0])
        increments.append(p_low.max() - r.static_wheel_loads[0])
        predicted.append(_jenkins_p2_increment(c62a, track, speed, 2 * alpha))
    increments, predicted = np.array(increments), np.array(predicted)
    assert np.all(np.diff(increments) > 0)
    ratio = increments / predicted
    assert np.all((ratio > 0.75) & (ratio < 1.25)), ratio


# --- Trains ----------------------------------------------------------------------------------

def test_train_of_two_vehicles_carries_both(aln688, alcamo):
    train = railviz.Train.of(aln688, 2)
    section = railviz.fit_track(alcamo, train)
    r = railviz.simulate(train, section, 20.0)
    assert r.contact_force.shape[1] == 8
    assert r.n_dof == 20 + r.report.n_modes + 2 * section.n_sleepers
    np.testing.assert_allclose(r.contact_force.mean(axis=0), r.static_wheel_loads, rtol=3e-3)


# --- Result ----------------------------------------------------------------------------------

def test_result_maxima_and_dataframe(aln688, alcamo):
    r = railviz.simulate(aln688, alcamo, 25.0, RandomProfile("fra6", seed=1))
    m = r.maxima()
    assert set(m) == set(railviz.MAXIMA_KEYS)
    df = r.to_dataframe()
    for col in ("time_s", "contact_force_1_N", "contact_force_4_N", "rail_displacement_m",
                "rail_acceleration_m_s2", "sleeper_acceleration_m_s2", "rail_sleeper_force_N",
                "wheel_displacement_1_m", "wheel_acceleration_1_m_s2"):
        assert col in df.columns
    assert len(df) == r.report.steps + 1
    assert r.n_dof == 410
    # the static rail-sleeper force at mid-track carries a share of the wheel load
    assert 0.1 * r.static_wheel_load < m["rail_sleeper_force_N"] < r.static_wheel_load


def test_same_seed_same_result(c62a, short_section):
    a = railviz.simulate(c62a, short_section, 30.0, RandomProfile("fra5", seed=7))
    b = railviz.simulate(c62a, short_section, 30.0, RandomProfile("fra5", seed=7))
    c = railviz.simulate(c62a, short_section, 30.0, RandomProfile("fra5", seed=8))
    np.testing.assert_array_equal(a.contact_force, b.contact_force)
    assert not np.array_equal(a.contact_force, c.contact_force)


def test_static_start_has_no_spurious_rail_acceleration():
    """The moving start balances the dampers: no acceleration spike at t = 0.

    With the front wheel near mid-track at the start (ETR500 on the 30 m UIC60 section), a
    start whose damper forces are not balanced gives the rail a large spurious acceleration
    proportional to the speed.
    """
    r = railviz.simulate(presets.vehicle("ETR500"), presets.track("uic60-elastic-sand"), 40.0)
    early = np.abs(r.rail_acceleration[r.time < 5e-4]).max()  # the first five steps
    assert early < 0.2 * np.abs(r.rail_acceleration).max()
    np.testing.assert_allclose(r.contact_force[0], r.static_wheel_loads, rtol=2e-3)


def test_initial_state_is_what_simulate_starts_from(aln688, alcamo):
    irr = SineProfile(1e-3, 5.0)
    u0, v0, x0 = railviz.simulation.initial_state(aln688, alcamo, 25.0, irr)
    r = railviz.simulate(aln688, alcamo, 25.0, irr)
    np.testing.assert_allclose(r.vehicle_displacement[0, 0], u0[:10], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r.wheel_position[0], x0)
    # the static start carries the rail's basin along: velocities are not zero
    assert np.abs(v0).max() > 0
