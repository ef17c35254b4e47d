"""The structured solver: track solves, flexibility, kernel vs dense reference, observation
points, measuring window, refusals, divergence."""

from __future__ import annotations

import numpy as np
import pytest

import railviz
from railviz import presets, solver
from railviz.newmark import NewmarkSettings
from railviz.simulation import initial_state, run_layout
from railviz.solver import kernel
from railviz.solver.operators import (build_track_operator, dense_effective_matrix,
                                      on_sleeper_grid, solve)
from railviz.solver.problem import assemble, support_arrays, track_rail_modes

from reference import CosineDip, SineProfile, dense_newmark

DYNAMIC = (1.0, 0.5e-4, 0.25e-8)


@pytest.fixture(scope="module")
def c62a():
    return presets.vehicle("C62A")
STATIC = (0.0, 0.0, 1.0)


def _non_uniform(sup, rng):
    """A few sleepers with other pads, masses, ballast and subgrade; one other shear spring."""
    sup = sup._replace(**{k: getattr(sup, k).copy() for k in
                          ("kp", "cp", "ms", "kb", "cb", "mb", "kf", "cf", "kw", "cw")})
    for i in rng.choice(np.arange(2, len(sup.x) - 2), 4, replace=False):
        sup.kp[i] *= 0.2
        sup.cp[i] *= 3.0
        sup.ms[i] *= 1.5
        sup.kb[i] *= 0.5
        if not sup.two_layer:
            sup.mb[i] *= 0.7
            sup.kf[i] *= 2.0
    if not sup.two_layer:
        sup.kw[5] *= 0.1
    return sup


TRACKS = {
    "three-layer": lambda t: t.replace(length=13.0, mode_count=45),
    "two-layer": lambda t: t.replace(length=13.0, mode_count=50, ballast_mass=None,
                                     ballast_shear_stiffness=0.0, ballast_shear_damping=0.0,
                                     subgrade_stiffness=0.0, subgrade_damping=0.0),
}


@pytest.mark.parametrize("layer", sorted(TRACKS))
@pytest.mark.parametrize("uniform", [True, False])
@pytest.mark.parametrize("coeffs", [DYNAMIC, STATIC])
def test_grid_solve_matches_dense(alcamo, layer, uniform, coeffs):
    track = TRACKS[layer](alcamo)
    sup = support_arrays(track)
    if not uniform:
        sup = _non_uniform(sup, np.random.default_rng(3))
    modes = track_rail_modes(track)
    op = build_track_operator(sup, modes, coeffs)
    assert op.grid and on_sleeper_grid(sup.x, track.length)
    # low-rank columns: 2 per chain end; per changed sleeper pad, mass, ballast (+ subgrade)
    ends, per_sleeper = (0, 3) if layer == "two-layer" else (4, 4)
    shear = 0 if layer == "two-layer" else 1
    assert op.end_e.shape[0] == ends
    assert op.w_rows.shape[0] == (0 if uniform else 4 * per_sleeper + shear)
    s = dense_effective_matrix(sup, modes, coeffs)
    x = np.random.default_rng(1).standard_normal((s.shape[0], 3))
    ref = np.linalg.solve(s, x)
    got = np.column_stack([solve(op, x[:, i]) for i in range(3)])
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_off_grid_track_uses_the_dense_solve(alcamo):
    track = alcamo.replace(length=13.3, mode_count=40)  # not a whole number of bays
    sup = support_arrays(track)
    modes = track_rail_modes(track)
    op = build_track_operator(sup, modes, DYNAMIC)
    assert not op.grid
    s = dense_effective_matrix(sup, modes, DYNAMIC)
    x = np.random.default_rng(2).standard_normal(s.shape[0])
    np.testing.assert_allclose(solve(op, x), np.linalg.solve(s, x), rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("uniform", [True, False])
def test_track_flexibility_at_the_wheels_matches_dense(alcamo, uniform):
    track = alcamo.replace(length=26.0, mode_count=90)
    sup = support_arrays(track)
    if not uniform:
        sup = _non_uniform(sup, np.random.default_rng(5))
    modes = track_rail_modes(track)
    op = build_track_operator(sup, modes, DYNAMIC)
    nk = modes.n_modes
    s_inv = np.linalg.inv(dense_effective_matrix(sup, modes, DYNAMIC))
    xw = np.array([0.3, 5.17, 7.67, 12.99, 13.0, 25.7])
    yw = np.ascontiguousarray(modes.shapes(xw))
    ref = yw @ s_inv[:nk, :nk] @ yw.T
    flex = np.zeros((6, 6))
    kmax = int(modes.wavenumber_index.max())
    sk = np.ascontiguousarray(np.sin(np.arange(kmax + 1)[:, None] * np.pi * xw / track.length))
    rail = kernel.Rail(modes.modal_stiffness, np.zeros(nk), modes.shape_amplitude,
                       modes.wavenumber_index.astype(np.int64), kmax, float(track.length))
    work = np.zeros(kernel.flexibility_work_size(op, len(xw)))
    pairs = np.zeros((3, len(xw), len(xw)))
    kernel._track_flexibility(op, rail, xw, sk, flex, work, False, pairs)
    np.testing.assert_allclose(flex, ref, rtol=0, atol=1e-7 * np.abs(ref).max())
    # the terms in the wheels' distances computed once, as for a train
    kernel._flex_pairs(op, xw, pairs)
    kernel._track_flexibility(op, rail, xw, sk, flex, work, True, pairs)
    np.testing.assert_allclose(flex, ref, rtol=0, atol=1e-7 * np.abs(ref).max())


def _dense_system(problem):
    """Dense system matrices of a problem (for the dense reference), in its DOF order."""
    from railviz.assembly import SystemMatrices

    sup, modes = problem.supports, problem.modes
    mats = [dense_effective_matrix(sup, modes, c) for c in ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
    nv = problem.n_vehicle_dofs
    n = problem.n_dof
    out = [np.zeros((n, n)) for _ in range(3)]
    for i, vm in enumerate(problem.vehicles):
        sl = slice(10 * i, 10 * i + 10)
        out[0][sl, sl], out[1][sl, sl], out[2][sl, sl] = np.diag(vm.mass), vm.damping, vm.stiffness
    for o, m in zip(out, mats):
        o[nv:, nv:] = m
    load = np.concatenate([vm.gravity_load for vm in problem.vehicles] + [problem.track_gravity()])
    wheels = np.array([10 * i + j for i in range(len(problem.vehicles)) for j in (6, 7, 8, 9)])
    return SystemMatrices(out[0], out[1], out[2], load, wheels,
                          slice(nv, nv + modes.n_modes), nv)


@pytest.mark.parametrize("uniform", [True, False])
def test_kernel_matches_dense_newmark_for_a_train(aln688, alcamo, uniform):
    """A train of two on a section with non-uniform sleepers: kernel == dense Newmark."""
    train = railviz.Train.of(aln688, 2, spacing=22.0)
    track = alcamo.replace(length=45.5, mode_count=150)
    problem = assemble(train, track)
    if not uniform:
        problem = solver.Problem(train, track, problem.modes,
                                 _non_uniform(problem.supports, np.random.default_rng(7)),
                                 problem.vehicles, problem.hertz, problem.loads,
                                 problem.gravity, problem.rail_load)
    speed, dt, n = 30.0, 1e-4, 300
    x0, _, _ = run_layout(train, track, speed, dt)
    irr = SineProfile(5e-4, 2.3)
    t = dt * np.arange(n + 1)
    z0 = irr.deviation(x0[None, :] + speed * t[:, None], None, 0)
    u0, v0, _ = initial_state(train, track, speed, irr, problem=problem)
    integ = solver.Integrator(dt)
    rec = integ.integrate(solver.Run(problem, x0, speed, z0, u0.copy(), v0.copy()),
                          solver.ObservationPoints.on(track, [17.0]))
    p0 = rec.contact_force[0].copy()
    a0 = problem.accelerations(u0, v0, p0, x0)
    ref, states = dense_newmark(_dense_system(problem), track, problem.hertz, x0, speed, z0, dt,
                                n, u0, v0, a0, p0)
    np.testing.assert_allclose(rec.contact_force, ref, rtol=1e-7, atol=1e-7 * ref.max())
    rail = states[:, problem.n_vehicle_dofs:problem.n_vehicle_dofs + problem.modes.n_modes] @ (
        problem.shapes([17.0])[0])
    np.testing.assert_allclose(rec.rail_displacement[:, 0], rail, rtol=1e-7,
                               atol=1e-9 * np.abs(rail).max())


@pytest.mark.slow
def test_paper_case_matches_dense_newmark(aln688, alcamo):
    """The validation case (410 DOF, FRA class 6): the first 0.15 s against dense Newmark."""
    from railviz.irregularity import RandomProfile

    train = railviz.Train.of(aln688, 1)
    speed, dt, n = 25.0, 1e-4, 1500
    irr = RandomProfile("fra6", seed=1)
    res = railviz.simulate(aln688, alcamo, speed, irr, dt=dt, filter_cutoff=None)
    problem = assemble(train, alcamo)
    u0 = np.concatenate([res.vehicle_displacement[0, 0], np.zeros(problem.n_track_dofs)])
    u0s, v0s, x0 = initial_state(aln688, alcamo, speed, irr)
    np.testing.assert_allclose(u0s[:10], u0[:10], rtol=1e-12)
    a0 = problem.accelerations(u0s, v0s, res.contact_force[0], x0)
    ref, _ = dense_newmark(_dense_system(problem), alcamo, problem.hertz, x0, speed,
                           res.irregularity, dt, n, u0s, v0s, a0, res.contact_force[0].copy())
    np.testing.assert_allclose(res.contact_force[:n + 1], ref, rtol=1e-7, atol=1e-7 * ref.max())


# --- Observation points, layout, window --------------------------------------------------

def test_observation_points_agree_with_mid_track(c62a, short_track):
    mid = short_track.length / 2
    plain = railviz.simulate(c62a, short_track, 20.0, CosineDip(1e-3, 1.0, 11.0), n_modes=40,
                             observe=[mid])
    both = railviz.simulate(c62a, short_track, 20.0, CosineDip(1e-3, 1.0, 11.0), n_modes=40,
                            observe=[mid, 11.5])
    np.testing.assert_allclose(both.at(mid).rail_displacement, plain.rail_displacement,
                               rtol=1e-12)
    np.testing.assert_allclose(both.rail_sleeper_force, plain.rail_sleeper_force, rtol=1e-9,
                               atol=1e-9 * np.abs(plain.rail_sleeper_force).max())
    np.testing.assert_allclose(both.contact_force, plain.contact_force, rtol=1e-12)
    other = both.at(11.5)
    assert other.sleeper == int(np.argmin(np.abs(short_track.sleeper_positions - 11.5)))
    assert not np.allclose(other.rail_displacement, plain.rail_displacement)
    df = both.to_dataframe()
    assert "rail_acceleration_at_11.5m_m_s2" in df and "rail_sleeper_force_at_12.025m_N" in df
    np.testing.assert_array_equal(df["rail_displacement_at_11.5m_m"], other.rail_displacement)
    with pytest.raises(ValueError, match=r"position must be one of the observation points"):
        both.at(5.0)
    assert "observed at 12.025, 11.5 m" in repr(both) and len(repr(both)) < 200


def test_points_at_a_sleeper_read_the_sleeper(c62a, short_track):
    """At a sleeper position the rail's pad force is K_p (Z_r - Z_s) + C_p d/dt(...)."""
    x = short_track.sleeper_positions[18]
    r = railviz.simulate(c62a, short_track, 20.0, n_modes=40, observe=[x], filter_cutoff=None)
    p = r.at(x)
    assert p.sleeper == 18 and p.sleeper_position == pytest.approx(x)
    zr, zs = p.rail_displacement, p.sleeper_displacement
    vr, vs = np.gradient(zr, r.time), np.gradient(zs, r.time)
    pad = short_track.rail_pad_stiffness * (zr - zs) + short_track.rail_pad_damping * (vr - vs)
    np.testing.assert_allclose(p.rail_sleeper_force[5:-5], pad[5:-5], rtol=2e-3,
                               atol=2e-3 * np.abs(pad).max())


def test_unreached_observation_point_is_refused(aln688, alcamo):
    with pytest.raises(ValueError, match=r"observe position 10 m is never reached by wheel 0"):
        railviz.simulate(aln688, alcamo, 25.0, observe=[10.0])
    with pytest.raises(ValueError, match=r"observe must hold positions in \(0, 64.35\) m"):
        railviz.simulate(aln688, alcamo, 25.0, observe=[70.0])
    with pytest.raises(ValueError, match=r"stop must be > start"):
        railviz.simulate(aln688, alcamo, 25.0, start=40.0, stop=30.0)
    with pytest.raises(ValueError, match=r"start must be in \[18.4, 64.35\]"):
        railviz.simulate(aln688, alcamo, 25.0, start=10.0)
    with pytest.raises(ValueError, match=r"observe positions must be >= "):
        railviz.fit_track(alcamo, railviz.Train.of(aln688, 3), observe=[20.0])


def test_start_and_stop_set_the_run(aln688, alcamo):
    r = railviz.simulate(aln688, alcamo, 25.0, start=20.0, stop=60.0, n_modes=100)
    assert r.wheel_position[0, 0] == pytest.approx(20.0)
    assert r.wheel_position[-1, 0] == pytest.approx(60.0, abs=25.0 * 1e-4)


def test_fitted_section_takes_every_wheel_over_mid_track_in_the_window(aln688, alcamo):
    train = railviz.Train.of(aln688, 3)
    track = railviz.fit_track(alcamo, train)
    clearance = solver.end_distance(alcamo)
    x0, n, _ = run_layout(train, track, 25.0, 1e-3)
    travel = np.linspace(0.0, 25.0 * n * 1e-3, n + 1)
    pos = x0[None, :] + travel[:, None]
    inside = np.all((pos >= clearance) & (pos <= track.length - clearance), axis=1)
    mid = track.length / 2
    for j in range(train.n_wheels):
        seen = pos[inside, j]
        assert seen.min() <= mid - clearance and seen.max() >= mid + clearance


def test_short_section_is_lengthened_for_the_whole_vehicle(aln688):
    track = presets.track("uic60-rigid-sand")  # 30 m: the front bogie never reached mid-track
    r = railviz.simulate(aln688, track, 25.0, n_modes=None)
    assert "lengthened from 30 to" in r.description["track"]
    mid = r.points[0].position
    assert np.all(r.wheel_position[0] <= mid) and np.all(r.wheel_position[-1] >= mid)


def test_windowed_maxima_free_of_end_effects(c62a):
    """Smooth rail: the pinned ends raise the whole-run dynamic factor, not the window's.

    What is left in the window is the sleeper-passing excitation at 144 km/h (under 2 %).
    """
    track = presets.track("uic60-elastic-clay")
    section = railviz.fit_track(track, c62a)
    r = railviz.simulate(c62a, section, 40.0)
    assert r.dynamic_factor_whole_run > r.dynamic_factor + 0.01
    assert abs(r.dynamic_factor - 1.0) < 0.02
    i0, i1 = r.window
    pos = r.wheel_position
    assert np.all(pos[i0:i1 + 1] >= r.end_distance - 1e-9)
    assert np.all(pos[i0:i1 + 1] <= section.length - r.end_distance + 1e-9)
    assert np.any(pos[i0 - 1] < r.end_distance)
    whole = r.maxima(whole_run=True)
    assert whole["contact_force_N"] == pytest.approx(r.contact_force.max())
    assert r.maxima()["contact_force_N"] == pytest.approx(r.contact_force[i0:i1 + 1].max())


def test_characteristic_length_is_hetenyis(alcamo):
    k = 1.0 / (1 / alcamo.rail_pad_stiffness + 1 / alcamo.ballast_stiffness
               + 1 / alcamo.subgrade_stiffness) / alcamo.sleeper_spacing
    beta = (k / (4 * alcamo.rail_bending_stiffness)) ** 0.25
    assert solver.characteristic_length(alcamo) == pytest.approx(1 / beta)
    assert solver.end_distance(alcamo) == pytest.approx(2 * np.pi / beta)


# --- Bad input, divergence, interrupts ---------------------------------------------------

def test_singular_vehicle_is_refused_before_the_run(aln688, alcamo):
    stiff = aln688.replace(primary_stiffness=1e200)
    with pytest.raises(ValueError, match=r"numerically singular"):
        railviz.simulate(stiff, alcamo, 25.0)


def test_diverging_run_raises_with_a_cause(c62a, short_section):
    with pytest.raises(railviz.SimulationDivergedError,
                       match=r"non-finite values at t = .*likely cause: beta = 0 < 1/4"):
        railviz.simulate(c62a, short_section, 20.0, settings=NewmarkSettings(beta=0.0))


def test_kernel_releases_the_interpreter_and_is_cached():
    for fn in (kernel.advance, kernel.solve_stored):
        assert fn.targetoptions.get("nogil") is True
        assert fn._cache is not None and type(fn._cache).__name__ == "FunctionCache"


def test_run_is_chunked_for_interrupts_without_progress_bar(c62a, short_section, monkeypatch):
    from railviz.solver import integrator

    monkeypatch.setattr(integrator, "CHUNK_STEPS", 500)
    calls = []

    def stop_early(fraction):
        calls.append(fraction)
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        railviz.simulate(c62a, short_section, 20.0, n_modes=40, callback=stop_early)
    assert len(calls) == 2 and calls[0] < calls[1] < 1.0


# --- CLI -----------------------------------------------------------------------------------

def test_cli_observation_points_and_window(tmp_path, capsys):
    from railviz.cli import main

    out = tmp_path / "obs.csv"
    code = main(["simulate", "--vehicle", "C62A", "--track", "alcamo-marsala", "--modes", "100",
                 "--observe", "20,32.175", "--out", str(out), "--quiet"])
    assert code == 0
    text = capsys.readouterr().out
    assert "measuring window" in text and "dynamic factor, whole run" in text
    assert "at 20 m (sleeper 31 at 20.15 m)" in text and "at 32.175 m" in text
    import pandas as pd

    df = pd.read_csv(out)
    assert {"rail_acceleration_at_20m_m_s2", "rail_sleeper_force_at_32.175m_N"} <= set(df)


@pytest.mark.parametrize("argv, message", [
    (["--observe", "ten"], "--observe must be positions in metres separated by commas"),
    (["--observe", "3"], "observe position 3 m is never reached by wheel 0"),
    (["--start", "40", "--stop", "30"], "stop must be > start"),
    (["--end-distance", "40"], r"--end-distance must be in \[0, 32.175\]"),
])
def test_cli_refuses_bad_observation_arguments(argv, message, capsys):
    import re

    from railviz.cli import main

    code = main(["simulate", "--vehicle", "C62A", "--modes", "60", "--quiet", *argv])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("railviz: error: ") and re.search(message, err), err


def test_study_case_observes_its_points(c62a, short_track):
    from railviz.studies import Case, simulate_case

    case = Case(c62a, short_track, 20.0, n_modes=40, observe=[11.5])
    assert Case(c62a, short_track, 20.0, n_modes=40).case_id != case.case_id
    got = simulate_case(case)
    want = railviz.simulate(c62a, short_track, 20.0, n_modes=40, observe=[11.5]).maxima()
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-12, abs=1e-15)
    with pytest.raises(ValueError, match=r"observe must be positive positions"):
        Case(c62a, short_track, 20.0, observe=[-1.0])


def test_static_solve_is_exact_to_rounding(aln688, alcamo):
    # the structured solve alone leaves ~1e-9; refined, it agrees with a dense LU solve
    problem = assemble(railviz.Train(vehicles=(aln688,)), alcamo)
    x0, _, _ = run_layout(problem.train, alcamo, 25.0, 1e-4)
    f = problem.track_gravity()
    f[:problem.modes.n_modes] += problem.shapes(x0).T @ problem.loads
    exact = np.linalg.solve(dense_effective_matrix(problem.supports, problem.modes, STATIC), f)
    u = problem.static_solve(f)
    assert np.max(np.abs(u - exact)) <= 1e-13 * np.max(np.abs(exact))
    assert np.max(np.abs(f - problem.track_forces(u))) <= 1e-13 * np.max(np.abs(f))


def test_a_change_of_speed_reuses_the_kept_problem_and_start_without_changing_results(
        c62a, short_section):
    irr = railviz.irregularity.RandomProfile("fra6", seed=3)
    solver.clear_caches()
    railviz.simulate(c62a, short_section, 20.0, irr)  # keeps the problem and its start state
    train = railviz.Train(vehicles=(c62a,))
    kept = assemble(train, short_section)
    assert assemble(train, short_section) is kept
    assert assemble(train, short_section.replace(rail_pad_stiffness=2e8)) is not kept
    states = len(kept._states)
    reused = railviz.simulate(c62a, short_section, 22.0, irr)
    assert len(kept._states) == states  # the start state and reference were kept
    solver.clear_caches()
    fresh = railviz.simulate(c62a, short_section, 22.0, irr)
    assert assemble(train, short_section) is not kept
    for name in ("contact_force", "wheel_acceleration_raw", "rail_acceleration_raw",
                 "rail_sleeper_force", "rail_sleeper_force_quasi_static"):
        np.testing.assert_array_equal(getattr(reused, name), getattr(fresh, name))


def test_a_change_of_speed_finds_the_kept_start_state_of_a_random_profile(aln688, alcamo):
    """The dashboard's default run at three speeds builds one start state: the profile under
    the wheels at the start does not depend on the speed (its rows along the run are
    evaluated with a spacing that does, in the last bits)."""
    irr = railviz.irregularity.RandomProfile("fra6", seed=1)
    solver.clear_caches()
    problem = assemble(railviz.Train(vehicles=(aln688,)), alcamo)
    for speed in (25.0, 26.389, 27.778):
        railviz.simulate(aln688, alcamo, speed, irr)
    assert assemble(railviz.Train(vehicles=(aln688,)), alcamo) is problem
    starts = [k for k in problem._states._items if isinstance(k, tuple) and k[0] == "start"]
    assert len(starts) == 1


def test_kept_start_states_cannot_be_changed_by_a_caller(c62a, short_track):
    problem = assemble(railviz.Train(vehicles=(c62a,)), short_track)
    x = np.array([10.0, 12.4, 27.6, 30.0])
    u, slope, balance = problem.moving_static_state(x, np.zeros(4), np.zeros(4), 1e-3)
    with pytest.raises(ValueError, match="read-only"):
        u[0] = 1.0  # a later run at another speed would start from it
    again = problem.moving_static_state(x, np.zeros(4), np.zeros(4), 1e-3)
    assert again[0] is u and not slope.flags.writeable and not balance.flags.writeable


def test_bounded_cache_keeps_the_most_recently_used():
    cache = solver.BoundedCache(2)
    built = []

    def build(key):
        built.append(key)
        return key * 10

    for key in (1, 2, 1, 3, 1, 2):
        assert cache.get_or_build(key, lambda k=key: build(k)) == key * 10
    assert built == [1, 2, 3, 2]  # 2 was dropped when 3 came (1 had been used since)
    assert len(cache) == 2


# --- The contact Newton iteration: its small solve and its failures ------------------------

@pytest.mark.parametrize("matrix", [
    [[1e-20, 1.0], [1.0, 1.0]],             # tiny first pivot: unpivoted gives y0 = 0
    [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]],  # zero first pivot
    [[1.0, 1.0, 0.0], [1.0, 1.0, 2.0], [0.0, 3.0, 1.0]],  # zero pivot after one column
    [[-1.0, 2.0], [2.0, 1.0]],               # symmetric, indefinite: negative pivot
])
def test_contact_solve_pivots_when_it_must(matrix):
    m = np.array(matrix)
    x = np.arange(1.0, len(m) + 1.0)
    y = x.copy()
    status = kernel.small_solve(m.copy(), y)
    assert status == -2  # the guard saw the bad pivot and pivoted
    assert np.allclose(m @ y, x, rtol=0.0, atol=1e-13)


@pytest.mark.parametrize("matrix", [
    [[1.0, 1e10], [1e10, 1.0]],              # guard trips at column 1, multiplier 1e10 before
    [[1.0, 3e9, 0.0], [2e9, 1.0, 1.0], [0.0, 1.0, 2.0]],
])
def test_contact_solve_that_pivots_is_as_accurate_as_a_dense_solve(matrix):
    """Pivoting only from the column where the guard trips keeps the huge multipliers of the
    columns before it (relative error ~1e-7 for the first matrix); solving afresh with
    pivoting from the first column is accurate to rounding."""
    m = np.array(matrix)
    x = np.arange(1.0, len(m) + 1.0)
    y = x.copy()
    assert kernel.small_solve(m.copy(), y) == -2
    exact = np.linalg.solve(m, x)
    assert np.allclose(y, exact, rtol=1e-14, atol=0.0)


def test_newton_step_that_pivots_is_as_accurate_as_a_dense_solve():
    """One Newton step whose Jacobian I + D F is [[1, 1.5e10], [1.5e10, 1]] (a flexibility
    with zero diagonal: not definite) equals the step of a dense solve to rounding."""
    hertz = np.full(2, 1e11)                                   # [N/m^1.5]
    zfree = np.array([1e-4, 1e-4])                             # [m]
    flex = np.array([[0.0, 10.0], [10.0, 0.0]])                # [m/N]
    p = np.zeros(2)
    out = kernel.newton_contact(zfree, flex, hertz, np.zeros(2), p, 0.0, 1)
    assert out[1:] == (kernel.NEWTON_NOT_CONVERGED, -1, 1)     # one step, pivoted
    jac = np.eye(2) + np.diag(1.5 * hertz * np.sqrt(zfree)) @ flex
    resid = -hertz * zfree ** 1.5                              # at P = 0
    assert np.allclose(p, -np.linalg.solve(jac, resid), rtol=1e-14, atol=0.0)


def test_contact_solve_of_a_positive_definite_jacobian_does_not_pivot():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(6, 6))
    flex = a @ a.T + 6 * np.eye(6)               # symmetric positive definite
    d = np.diag(rng.uniform(0.0, 2.0, 6))        # Hertz springs, >= 0
    jac = np.eye(6) + d @ flex
    x = rng.normal(size=6)
    y = x.copy()
    assert kernel.small_solve(jac.copy(), y) == -1
    assert np.allclose(y, np.linalg.solve(jac, x), rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("bad", [[[1.0, 2.0], [2.0, 4.0]], [[np.nan, 1.0], [1.0, 1.0]],
                                 [[1.0, 1.0], [1.0, np.inf]]])
def test_contact_solve_reports_a_singular_or_non_finite_system(bad):
    assert kernel.small_solve(np.array(bad), np.ones(2)) >= 0


def test_newton_contact_solves_hertz_with_an_indefinite_flexibility():
    """A flexibility the unpivoted elimination cannot take (a pivot of I + D F near 0.3):
    the iteration still converges to forces that satisfy Hertz's law with it."""
    hertz = np.array([1e11, 1e11])
    target = np.array([3e4, 4e4])                              # [N]
    d = (target / hertz) ** (2.0 / 3.0)                        # their compressions [m]
    k = 1.5 * hertz * np.sqrt(d)                               # Hertz springs there [N/m]
    flex = np.array([[-0.7 / k[0], 2e-10], [2e-10, 1e-9]])     # f00 < 0: not definite
    zfree = d + flex @ target
    p = 0.98 * target                                          # the previous step's forces
    iters, outcome, wheel, pivoted = kernel.newton_contact(zfree, flex, hertz, np.zeros(2),
                                                           p, 1e-6, 50)
    assert (outcome, wheel) == (kernel.NEWTON_CONVERGED, -1) and pivoted >= 1
    comp = zfree - flex @ p
    assert np.allclose(p, hertz * comp ** 1.5, rtol=1e-9)
    assert np.allclose(p, target, rtol=1e-9)


@pytest.mark.parametrize("z0_bad", [np.nan, np.inf, -np.inf])
def test_newton_contact_names_the_wheel_of_a_non_finite_compression(z0_bad):
    """NaN and either infinity (z0 = +inf: compression -inf, not a wheel off the rail; z0 =
    -inf: compression +inf, not a singular system) are a bad compression at that wheel."""
    hertz = np.full(4, 1e11)
    flex = 1e-9 * np.eye(4)
    z0 = np.array([0.0, 0.0, z0_bad, 0.0])
    out = kernel.newton_contact(np.full(4, 1e-4), flex, hertz, z0, np.zeros(4), 1e-6, 50)
    assert out[1:3] == (kernel.NEWTON_BAD_COMPRESSION, 2)


@pytest.mark.parametrize("z0_bad", [np.nan, np.inf, -np.inf])
def test_failed_contact_iteration_stops_the_run_naming_time_and_wheel(c62a, short_track,
                                                                      z0_bad):
    """A non-finite irregularity under one wheel at one step (what a corrupted profile fed
    straight to the integrator would give) stops the run there with an error, not NaN."""
    train = railviz.Train(vehicles=(c62a,))
    problem = assemble(train, short_track)
    integ = solver.Integrator(1e-4)
    x0, _, _ = run_layout(train, short_track, 20.0, 1e-4)
    u0, v0, _ = initial_state(train, short_track, 20.0, problem=problem)
    z0 = np.zeros((301, 4))
    z0[250, 3] = z0_bad
    run = solver.Run(problem, x0, 20.0, z0, u0, v0)
    points = solver.ObservationPoints.on(short_track, [0.5 * short_track.length])
    with pytest.raises(solver.ContactSolveError,
                       match=r"Newton iteration failed at t = 0\.025 s \(step 250\), wheel 3 "
                             r"\(vehicle 0, its wheel 3\): the wheel-rail compression") as info:
        integ.integrate(run, points)
    assert (info.value.step, info.value.wheel) == (250, 3)
    assert isinstance(info.value, railviz.SimulationDivergedError)
