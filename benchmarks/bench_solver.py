"""Benchmark of the solver: the paper's validation case, cost per step against track length,
a whole train, and (optionally) a ``solve_ivp`` baseline.

Validation case: ALn 688 at 90 km/h on the Alcamo-Marsala track (64.35 m, 100 sleepers,
200 modes: 410 DOF), FRA class 6 irregularity, dt = 1e-4 s, the whole pass, set-up included.

Cost per step: one ALn 688 on the same build-up lengthened to 64, 128, 257 and 515 m (modes
2 l / l_s), 2000 steps from the static start; the structured solve is O(K + N) per step plus
O(n_wheels K) for the mode shapes under the wheels.

Train: 6 x ALn 688 at 90 km/h on FRA class 6, on the section fitted so that every wheel passes
mid-track inside the measuring window; with the share of a step taken by the sine recurrence
under the 24 wheels and by the sines' products with the modes, each timed alone.

Dashboard (``--skip-dashboard`` to leave out): the dashboard's default run (ALn 688 on
Alcamo-Marsala, FRA 6, as its controls build it) at 90, then 95, then 100 km/h, against the
same run repeated: a change of speed reuses the assembled problem, the static start and the
static references the solver keeps (:func:`railviz.solver.clear_caches` forgets them).

The validation case is timed both from scratch (the solver's caches cleared before each run:
a new case in a warm process; this is the figure held against the target) and repeated.

Baseline (``--baseline``): the same equations (eq. 22 with Hertz contact) in first-order form,
integrated by ``scipy.integrate.solve_ivp`` over a short span, with its tolerance tightened until
it is as accurate as railviz's Newmark at dt = 1e-4 s; its cost extrapolated to the whole pass.

The machine may be shared: figures are printed with the load average, and CPU time (which
counts only this process) beside wall time.

Run:  python benchmarks/bench_solver.py  [--baseline] [--skip-train] [--skip-dashboard]

Run with ``PYTHONPATH`` pointing at another checkout to time that code in the same minute.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numba
import numpy as np
from threadpoolctl import threadpool_limits

import railviz
import railviz.simulation
from railviz import assembly, presets, solver
from railviz.irregularity import RandomProfile
from railviz.simulation import run_layout
from railviz.solver import kernel


#: Forgets the solver's kept problems and start states (absent in older checkouts).
clear_caches = getattr(solver, "clear_caches", lambda: None)


def load() -> str:
    """The load average, to print beside every figure."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def cold_start_seconds() -> float:
    """Wall time of a fresh interpreter importing railviz and running the case once."""
    code = (
        "import time; t=time.perf_counter(); import railviz; from railviz import presets;"
        "from railviz.irregularity import RandomProfile;"
        "railviz.simulate(presets.vehicle('ALn688'), presets.track('alcamo-marsala'), 25.0,"
        " RandomProfile('fra6', seed=1)); print(time.perf_counter()-t)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def timed(fn):
    """(result, wall seconds, CPU seconds) of ``fn()``."""
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def best_of(fn, runs=5, fresh=False):
    """(first result, best wall, best CPU) of ``runs`` calls; ``fresh``: caches cleared first."""
    out = []
    for _ in range(runs):
        if fresh:
            clear_caches()
        out.append(timed(fn))
    return out[0][0], min(r[1] for r in out), min(r[2] for r in out)


def paper_case():
    vehicle, track = presets.vehicle("ALn688"), presets.track("alcamo-marsala")
    irr = RandomProfile("fra6", seed=1)
    railviz.simulate(vehicle, track, 25.0, irr)  # warm (JIT cache, first allocations)
    case = lambda: railviz.simulate(vehicle, track, 25.0, irr)  # noqa: E731
    res, wall, cpu = best_of(case, fresh=True)
    _, wall_rep, cpu_rep = best_of(case)
    rep = res.report
    print(f"validation case: {res.n_dof} DOF, {rep.steps} steps; {load()}")
    print(f"  whole run, set-up included, from scratch, best of 5: wall {wall:.3f} s, "
          f"CPU {cpu:.3f} s (target <= 0.25 s)")
    print(f"  the same run repeated (problem and start kept): wall {wall_rep:.3f} s, "
          f"CPU {cpu_rep:.3f} s")
    print(f"  time-stepping loop: {rep.integration_time:.3f} s wall = "
          f"{rep.time_per_step * 1e6:.1f} us per step; "
          f"{rep.contact_iterations / rep.steps:.2f} contact iterations per step")
    phases(vehicle, track, irr)
    return res


def dashboard_case():
    """The dashboard's default run at 90, 95, 100 km/h against the same run repeated (CPU)."""
    from railviz.app.state import SimulationControls, build_inputs

    settings = SimulationControls().settings()

    def run_at(kmh):
        inputs = build_inputs(dict(settings, speed_kmh=kmh))
        return railviz.simulate(inputs.train, inputs.track, inputs.speed, inputs.irregularity,
                                **inputs.options)

    run_at(90.0)
    _, _, same = best_of(lambda: run_at(90.0))
    changes, setups = [], []
    for _ in range(3):
        clear_caches()
        run_at(90.0)
        for kmh in (95.0, 100.0):
            res, _, cpu = timed(lambda k=kmh: run_at(k))
            changes.append(cpu)
            setups.append(res.report.wall_time - res.report.integration_time)
    change, setup = min(changes), min(setups)
    _, _, scratch = best_of(lambda: run_at(95.0), runs=3, fresh=True)
    print(f"dashboard default run (ALn 688, alcamo-marsala, FRA 6, {res.report.steps} steps at "
          f"100 km/h), CPU per run, best of 3-6; {load()}")
    print(f"  the same run repeated {same:.3f} s; speed 90 -> 95 -> 100 km/h {change:.3f} s "
          f"per change; from scratch {scratch:.3f} s; set-up and result of a change "
          f"{setup * 1e3:.1f} ms wall (best)")


def phases(vehicle, track, irr):
    """The set-up phases separately, from scratch (CPU time)."""
    clear_caches()
    train = railviz.Train(vehicles=(vehicle,))
    x0, n, _ = run_layout(train, track, 25.0, 1e-4)
    _, _, c_irr = timed(lambda: irr.deviation_along(x0, 25.0 * 1e-4, n + 1))
    problem, _, c_asm = timed(lambda: solver.assemble(train, track))
    integ = solver.Integrator(1e-4)
    _, _, c_op = timed(lambda: problem.operator(integ.coefficients()))
    _, _, c_start = timed(lambda: railviz.simulation.initial_state(
        train, track, 25.0, irr, problem=problem))
    for name, sec in (("irregularity under the wheels", c_irr), ("assembly", c_asm),
                      ("track operator (grid solve, tables)", c_op),
                      ("static start (structured solves)", c_start)):
        print(f"    {name:<40s} {sec * 1e3:7.1f} ms CPU")


def per_step_cost(lengths=(64.35, 128.7, 257.4, 515.45), steps=2000):
    """Integration time per step against track length (one ALn 688, smooth rail)."""
    vehicle, base = presets.vehicle("ALn688"), presets.track("alcamo-marsala")
    train = railviz.Train(vehicles=(vehicle,))
    print(f"cost per step against track length ({steps} steps, one ALn 688); {load()}")
    first = None
    for length in lengths:
        track = base.replace(length=length, mode_count=None)
        problem = solver.assemble(train, track)
        integ = solver.Integrator(1e-4)
        x0, _, _ = run_layout(train, track, 25.0, 1e-4)
        u0, v0, _ = railviz.simulation.initial_state(train, track, 25.0, problem=problem)
        points = solver.ObservationPoints.on(track, [0.5 * track.length])
        run = solver.Run(problem, x0, 25.0, np.zeros((steps + 1, 4)), u0, v0)
        integ.integrate(run, points)  # warm
        _, wall, cpu = timed(lambda: integ.integrate(run, points))
        us = cpu / steps * 1e6
        first = first or us
        print(f"  {length:7.2f} m: N = {track.n_sleepers:4d} sleepers, K = {track.n_modes:4d} "
              f"modes: {us:7.1f} us per step CPU ({wall / steps * 1e6:7.1f} wall), "
              f"{us / first:5.2f} x the 64 m cost for {track.n_sleepers / 100:4.2f} x the "
              f"sleepers")


def train_case():
    vehicle, track = presets.vehicle("ALn688"), presets.track("alcamo-marsala")
    train = railviz.Train.of(vehicle, 6)
    section = railviz.fit_track(track, train)
    irr = RandomProfile("fra6", seed=1)
    res, wall, cpu = timed(lambda: railviz.simulate(train, section, 25.0, irr))
    # a second train in the same process: the first pays one-time costs of the process
    _, wall_next, cpu_next = timed(lambda: railviz.simulate(train, section, 25.0, RandomProfile("fra6", seed=2)))
    rep = res.report
    print(f"train: 6 x ALn 688, 90 km/h, FRA 6, fitted section {section.length:g} m "
          f"({section.n_sleepers} sleepers, {section.n_modes} modes, {res.n_dof} DOF), "
          f"{rep.steps} steps; {load()}")
    print(f"  whole run, set-up included: wall {wall:.2f} s, CPU {cpu:.2f} s (target <= 5 s); "
          f"loop {rep.time_per_step * 1e6:.1f} us per step wall")
    print(f"  the next train in the same process (another seed): wall {wall_next:.2f} s, CPU {cpu_next:.2f} s")
    train_step_parts(train, section, 25.0, rep.dt, cpu_next / rep.steps * 1e6)


@numba.njit(cache=True)
def _sines_loop(rail, x0, travel, n, sk, c2):
    """The step loop's sine table under the wheels, alone, for ``n`` steps."""
    xw = np.empty(x0.shape[0])
    for s in range(n):
        for j in range(x0.shape[0]):
            xw[j] = x0[j] + travel * s
        kernel._wheel_sines(rail, xw, sk, c2)
    return sk[1, 0]


@numba.njit(cache=True)
def _wheel_modes_loop(rail, uq, p, n, sk, by_k, zr, rq):
    """The rail under the wheels and the wheel forces on the modes, alone, for ``n`` steps."""
    for _ in range(n):
        kernel._rail_at_wheels(rail, uq, sk, by_k, zr)
        kernel._add_wheel_forces(rail, p, sk, by_k, rq)
    return zr[0] + rq[0]


def train_step_parts(train, section, speed, dt, run_us, steps=20000):
    """Per step of the train's run: the sine recurrence under the wheels and the products of
    the sines with the modes, each timed alone on the run's own sizes (CPU), and their share
    of ``run_us``, the whole run's CPU per step [us]."""
    problem = solver.assemble(train, section)
    modes = problem.modes
    rail = kernel.Rail(modes.modal_stiffness, problem.rail_load, modes.shape_amplitude,
                       modes.wavenumber_index.astype(np.int64),
                       int(modes.wavenumber_index.max()), float(modes.length))
    x0, _, _ = run_layout(train, section, speed, dt)
    nw = len(x0)
    sk, c2 = np.empty((rail.kmax + 1, nw)), np.empty(nw)
    _sines_loop(rail, x0, speed * dt, 2, sk, c2)
    _, _, c_sines = timed(lambda: _sines_loop(rail, x0, speed * dt, steps, sk, c2))
    uq = np.random.default_rng(1).normal(size=modes.n_modes)
    args = (rail, uq, np.ones(nw), steps, sk, np.zeros(rail.kmax + 1), np.empty(nw),
            np.zeros(modes.n_modes))
    _wheel_modes_loop(*args[:3], 2, *args[4:])
    _, _, c_modes = timed(lambda: _wheel_modes_loop(*args))
    for name, sec in (("sine recurrence under the wheels (serial in k)", c_sines),
                      ("rail at the wheels, wheel forces on the modes", c_modes)):
        us = sec / steps * 1e6
        print(f"    {name:<48s} {us:6.2f} us per step CPU ({us / run_us:5.1%} of the run's)")


def baseline(vehicle, track, speed, irr, span, reference, newmark_error):
    """solve_ivp on the dense first-order system; returns (method, rtol, seconds, error)."""
    from scipy.integrate import solve_ivp

    train = railviz.Train(vehicles=(vehicle,))
    system = assembly.system_matrices(train, track)
    x0, _, _ = run_layout(train, track, speed, 1e-4)
    hertz = track.contact_constant(vehicle.wheel_radius)
    m_inv = 1.0 / np.diag(system.mass)
    k, c, f = system.stiffness, system.damping, system.gravity_load
    nv, nk = system.n_vehicle_dofs, track.n_modes
    wd = system.wheel_dofs
    n = system.n_dof
    # the same initial state as railviz (static equilibrium, moving, dampers balanced)
    u0, v0, _ = railviz.simulation.initial_state(vehicle, track, speed, irr)

    def rhs(t, y):
        u, v = y[:n], y[n:]
        xw = x0 + speed * t
        yw = assembly.mode_shapes(track, xw, nk)
        z0 = np.array([irr.deviation(np.array([x]), np.array([speed * t]), j)[0]
                       for j, x in enumerate(xw)])
        comp = u[wd] - yw @ u[nv:nv + nk] - z0
        p = assembly.contact_force(comp, hertz)
        force = f.copy()
        force[wd] -= p
        force[nv:nv + nk] += yw.T @ p
        return np.concatenate([v, m_inv * (force - k @ u - c @ v)])

    y0 = np.concatenate([u0, v0])
    t_eval = reference[0]
    best = None
    for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        t = time.perf_counter()
        sol = solve_ivp(rhs, (0, span), y0, method="RK45", rtol=rtol, atol=1e-12,
                        t_eval=t_eval)
        elapsed = time.perf_counter() - t
        forces = []
        for i, tt in enumerate(sol.t):
            u = sol.y[:n, i]
            xw = x0 + speed * tt
            yw_all = assembly.mode_shapes(track, xw, nk)
            z0 = np.array([irr.deviation(np.array([x]), np.array([speed * tt]), j)[0]
                           for j, x in enumerate(xw)])
            forces.append(assembly.contact_force(u[wd] - yw_all @ u[nv:nv + nk] - z0, hertz))
        err = np.max(np.abs(np.array(forces) - reference[1]))
        best = ("RK45", rtol, elapsed, err, sol.nfev)
        if err <= newmark_error:
            break
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", action="store_true", help="run the solve_ivp baseline")
    ap.add_argument("--skip-train", action="store_true", help="skip the 6-car train")
    ap.add_argument("--skip-dashboard", action="store_true",
                    help="skip the dashboard's change of speed")
    ap.add_argument("--span", type=float, default=0.02, help="baseline span [s]")
    args = ap.parse_args(argv)
    print("railviz", railviz.__version__, time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()))
    cold = cold_start_seconds()
    print(f"cold start (fresh interpreter: import, JIT cache load, set-up, run): {cold:.3f} s")
    with threadpool_limits(1):
        res = paper_case()
        per_step_cost()
        if not args.skip_dashboard:
            dashboard_case()
        if not args.skip_train:
            train_case()
        if not args.baseline:
            return
        vehicle, track = presets.vehicle("ALn688"), presets.track("alcamo-marsala")
        irr = RandomProfile("fra6", seed=1)
        speed, dt, span = 25.0, 1e-4, args.span
        n_span = int(round(span / dt))
        fine = railviz.simulate(vehicle, track, speed, irr, dt=1e-5, filter_cutoff=None)
        t_ref = fine.time[: int(round(span / 1e-5)) + 1 : 10][: n_span + 1]
        p_ref = fine.contact_force[: int(round(span / 1e-5)) + 1 : 10][: n_span + 1]
        nm_err = float(np.max(np.abs(res.contact_force[: n_span + 1] - p_ref)))
        print(f"\nbaseline over {span} s: Newmark dt=1e-4 error vs dt=1e-5: {nm_err:.3g} N")
        method, rtol, sec, err, nfev = baseline(vehicle, track, speed, irr, span,
                                                (t_ref, p_ref), nm_err)
        full = sec * res.time[-1] / span
        print(f"solve_ivp {method} rtol={rtol:g}: {sec:.2f} s for {span} s ({nfev} RHS calls), "
              f"error {err:.3g} N; extrapolated to the whole pass: {full:.1f} s, "
              f"{full / res.report.wall_time:.0f} x railviz's time")


if __name__ == "__main__":
    main()
