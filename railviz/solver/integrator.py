"""The Newmark integrator as an object, and the observation points it records.

The contract, in the spirit of scipy's ``OdeSolver``: a :class:`~railviz.solver.problem.Problem`
is assembled once; an :class:`Integrator` holds its settings (``dt``, Newmark's ``beta, gamma``,
the contact iteration) and advances a :class:`Run` (the problem, the wheels' path and
irregularity, the start state) chunk by chunk; what is recorded is described by
:class:`ObservationPoints`. The compiled loop only ever sees named tuples.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from railviz.newmark import NewmarkSettings
from railviz.solver import kernel
from railviz.solver.operators import transform
from railviz.solver.problem import Problem

__all__ = ["ObservationPoints", "Run", "Integrator", "Recording", "SimulationDivergedError",
           "ContactSolveError"]

#: Steps per call of the compiled loop: between calls the run reports progress, calls the
#: callback and lets Python see an interrupt (Ctrl-C, SIGTERM), so a chunk stays well under a
#: second even for long trains.
CHUNK_STEPS = 2000


class SimulationDivergedError(RuntimeError):
    """The time integration produced non-finite or absurd values."""


class ContactSolveError(SimulationDivergedError):
    """The contact forces' Newton iteration failed at a step; the run stops there.

    Attributes
    ----------
    time : float
        Time of the failed step [s].
    step : int
        Its index.
    wheel : int
        The wheel (0-based, front first along the train) where it failed.
    what : str
        What failed, in words.
    """

    def __init__(self, message, time, step, wheel, what):
        super().__init__(message)
        self.time, self.step, self.wheel, self.what = time, step, wheel, what


#: What a failed contact iteration means (``kernel.NEWTON_*``), in words.
_NEWTON_FAILURES = {
    kernel.NEWTON_BAD_COMPRESSION: "the wheel-rail compression there is not finite (the "
                                   "state or the irregularity under the wheel overflowed)",
    kernel.NEWTON_BAD_STEP: "its Newton step is not finite",
    kernel.NEWTON_SINGULAR: "its linear system (the contact Jacobian) is singular even with "
                            "pivoting",
}


def _failure(stats, dt: float) -> SimulationDivergedError:
    """The error of a run the compiled loop stopped (``stats[4]`` set)."""
    step, t = int(stats[5]), stats[5] * dt
    if stats[6] == 0:
        return SimulationDivergedError(
            f"the integration produced non-finite values at t = {t:.4g} s (step {step})")
    wheel = int(stats[7])
    what = _NEWTON_FAILURES[int(stats[6])]
    return ContactSolveError(
        f"the contact forces' Newton iteration failed at t = {t:.4g} s (step {step}), wheel "
        f"{wheel} (vehicle {wheel // 4}, its wheel {wheel % 4}): {what}", t, step, wheel, what)


@dataclass(frozen=True)
class ObservationPoints:
    """Points along the rail where the run records the track's response.

    At each point: the rail's displacement and acceleration, and the displacement,
    acceleration and rail–sleeper (pad) force of the sleeper nearest to it (the first of two
    equally near).

    Attributes
    ----------
    positions : tuple of float
        Positions along the rail [m].
    sleepers : tuple of int
        Index of the nearest sleeper to each.
    """

    positions: tuple
    sleepers: tuple

    @classmethod
    def on(cls, track, positions) -> "ObservationPoints":
        """Observation points on a track.

        Parameters
        ----------
        track : Track
        positions : sequence of float
            Positions along the rail [m], inside it: in ``(0, l)``.

        Returns
        -------
        ObservationPoints
        """
        xs = track.sleeper_positions
        pts, sleepers = [], []
        for x in positions:
            x = float(x)
            if not (0.0 < x < track.length):
                raise ValueError(
                    f"observe must hold positions in (0, {track.length:g}) m, inside the rail, "
                    f"got {x!r}")
            pts.append(x)
            sleepers.append(int(np.argmin(np.abs(xs - x) + 1e-12 * np.arange(len(xs)))))
        if not pts:
            raise ValueError("observe must hold at least one position [m], got none")
        return cls(tuple(pts), tuple(sleepers))

    def probes(self, problem: Problem, op) -> kernel.Probes:
        """The arrays the compiled loop records from.

        Parameters
        ----------
        problem : Problem
        op : TrackOperator
            The track operator (its layout of stored vectors).

        Returns
        -------
        kernel.Probes
        """
        ns = len(problem.supports.x)
        idx = np.asarray(self.sleepers, dtype=np.int64)
        return kernel.Probes(np.ascontiguousarray(problem.shapes(self.positions)),
                             np.ascontiguousarray(_sleeper_rows(op, ns, idx)),
                             np.ascontiguousarray(problem.shapes(problem.supports.x[idx])),
                             problem.supports.kp[idx].copy(), problem.supports.cp[idx].copy())


def _symmetric(a: np.ndarray) -> np.ndarray:
    """``(a + a^T) / 2``: an inverse of a symmetric matrix made exactly symmetric (the contact
    flexibility it enters is read by rows as columns)."""
    return 0.5 * (a + a.T)


def _sleeper_rows(op, ns: int, idx) -> np.ndarray:
    """Rows that read physical sleeper values from stored (transformed) sleeper vectors."""
    rows = np.eye(ns)[idx]
    if not op.grid:
        return rows
    mb = op.m_bays
    out = rows.copy()
    # the DST-I (orthonormal) is symmetric: row i of it reads sleeper i from the coefficients
    out[:, 1:mb] = sfft.dst(rows[:, 1:mb], type=1, norm="ortho", axis=1)
    return out


@dataclass(frozen=True)
class Run:
    """One pass: the problem, the wheels' start positions and speed, Z0 under the wheels.

    Attributes
    ----------
    problem : Problem
    x0 : ndarray, shape (n_wheels,)
        Wheel positions at t = 0 [m].
    speed : float
        [m/s].
    z0 : ndarray, shape (n_steps + 1, n_wheels)
        Irregularity under each wheel at every step [m].
    u0, v0 : ndarray, shape (n_dof,)
        Start state (DOF order of the problem).
    """

    problem: Problem
    x0: np.ndarray
    speed: float
    z0: np.ndarray
    u0: np.ndarray
    v0: np.ndarray

    @property
    def n_steps(self) -> int:
        """Time steps of the run."""
        return self.z0.shape[0] - 1


@dataclass
class Recording:
    """What a run recorded: time histories (row = step), the contact statistics, timing.

    Attributes
    ----------
    contact_force, contact_compression : ndarray, shape (n, n_wheels)
        Wheel-rail force [N] and compression [m].
    vehicle_displacement, vehicle_acceleration : ndarray, shape (n, n_vehicles, 10)
        Vehicle DOFs [m, rad] and their accelerations [m/s^2, rad/s^2].
    rail_displacement, rail_acceleration : ndarray, shape (n, P)
        Rail at each observation point [m], [m/s^2] (raw).
    sleeper_displacement, sleeper_acceleration : ndarray, shape (n, P)
        Nearest sleeper [m], [m/s^2] (raw).
    rail_sleeper_force : ndarray, shape (n, P)
        Pad force at the nearest sleeper [N].
    stats : ndarray of int, shape (kernel.N_STATS,)
        The compiled loop's counts (:func:`railviz.solver.kernel.advance`).
    integration_time : float
        Wall time of the time-stepping loop [s].
    """

    contact_force: np.ndarray
    contact_compression: np.ndarray
    vehicle_displacement: np.ndarray
    vehicle_acceleration: np.ndarray
    rail_displacement: np.ndarray      # (n, P)
    rail_acceleration: np.ndarray      # (n, P), raw
    sleeper_displacement: np.ndarray   # (n, P)
    sleeper_acceleration: np.ndarray   # (n, P), raw
    rail_sleeper_force: np.ndarray     # (n, P)
    stats: np.ndarray
    integration_time: float


class Integrator:
    """Newmark-beta with implicit Hertz contact, on the structured track solve.

    Parameters
    ----------
    dt : float
        Time step [s].
    settings : NewmarkSettings, optional
        ``beta``, ``gamma`` and the contact iteration's tolerance and limit.
    """

    def __init__(self, dt: float, settings: NewmarkSettings | None = None):
        self.dt = float(dt)
        self.settings = settings or NewmarkSettings()

    def coefficients(self) -> tuple:
        """``(1, gamma dt, beta dt^2)``: the effective matrix ``M + gamma dt C + beta dt^2 K``."""
        s = self.settings
        return (1.0, s.gamma * self.dt, s.beta * self.dt**2)

    def _start(self, run: Run, op):
        pr = run.problem
        nv, nk = pr.n_vehicle_dofs, pr.modes.n_modes
        ns = len(pr.supports.x)
        u0, v0 = run.u0, run.v0
        wheel = np.array([10 * i + 6 + j for i in range(len(pr.vehicles)) for j in range(4)])
        compression = u0[wheel] - pr.shapes(run.x0) @ u0[nv:nv + nk] - run.z0[0]
        d = np.maximum(compression, 0.0)
        p0 = pr.hertz * d * np.sqrt(d)
        a0 = pr.accelerations(u0, v0, p0, run.x0)

        def split(vec):
            veh = vec[:nv].reshape(len(pr.vehicles), 10).copy()
            t = transform(op, vec[nv:])
            q, s = t[:nk].copy(), t[nk:nk + ns].copy()
            b = t[nk + ns:].copy() if not pr.supports.two_layer else np.zeros(ns)
            return veh, q, s, b

        (uv, q, s, b), (vv, vq, vs, vb), (av, aq, a_s, a_b) = split(u0), split(v0), split(a0)
        state = kernel.State(uv, vv, av, q, vq, aq, s, vs, a_s, b, vb, a_b, p0.copy())
        return state, compression

    def _records(self, run: Run, points: ObservationPoints, state, compression, op):
        n_out, nw, nveh = run.n_steps + 1, len(run.x0), len(run.problem.vehicles)
        npt = len(points.positions)
        rec = kernel.Records(np.empty((n_out, nw)), np.empty((n_out, nw)),
                             np.empty((n_out, nveh, 10)), np.empty((n_out, nveh, 10)),
                             *[np.empty((n_out, npt)) for _ in range(5)])
        probes = points.probes(run.problem, op)
        rec.p[0], rec.delta[0] = state.p, compression
        rec.uv[0], rec.av[0] = state.uv, state.av
        rec.rail_d[0], rec.rail_a[0] = probes.shapes @ state.q, probes.shapes @ state.aq
        rec.sleeper_d[0] = probes.sleeper_rows @ state.s
        rec.sleeper_a[0] = probes.sleeper_rows @ state.a_s
        rec.pad_force[0] = probes.kp * (probes.sleeper_shapes @ state.q - rec.sleeper_d[0]) + (
            probes.cp * (probes.sleeper_shapes @ state.vq - probes.sleeper_rows @ state.vs))
        return rec, probes

    def _tuples(self, run: Run):
        pr, s = run.problem, self.settings
        b2, g1 = s.beta * self.dt**2, s.gamma * self.dt
        vm = pr.vehicles
        veh = kernel.Vehicles(
            np.ascontiguousarray(np.stack([m.stiffness for m in vm])),
            np.ascontiguousarray(np.stack([m.damping for m in vm])),
            np.ascontiguousarray(np.stack([m.gravity_load for m in vm])),
            np.ascontiguousarray(np.stack(
                [_symmetric(np.linalg.inv(np.diag(m.mass) + g1 * m.damping + b2 * m.stiffness))
                 for m in vm])))
        modes = pr.modes
        rail = kernel.Rail(modes.modal_stiffness, pr.rail_load, modes.shape_amplitude,
                           modes.wavenumber_index.astype(np.int64),
                           int(modes.wavenumber_index.max()), float(modes.length))
        x0 = np.asarray(run.x0, float)
        nw = len(x0)
        # a train: the flexibility's terms in the wheels' constant distances once (one vehicle:
        # as cheap to evaluate every step)
        pairs = np.zeros((3, nw, nw)) if nw > 4 else np.zeros((3, 0, 0))
        if nw > 4:
            kernel._flex_pairs(pr.operator(self.coefficients()), x0, pairs)
        contact = kernel.Contact(pr.hertz, x0, float(run.speed), np.ascontiguousarray(run.z0),
                                 float(pr.loads.max()), pairs)
        scheme = kernel.Scheme(self.dt, s.beta, s.gamma, s.contact_tolerance,
                               s.max_contact_iterations)
        return scheme, rail, veh, contact

    def integrate(self, run: Run, points: ObservationPoints, callback=None,
                  progress=None) -> Recording:
        """Integrate the whole run, recording at ``points``.

        Parameters
        ----------
        run : Run
        points : ObservationPoints
        callback : callable, optional
            ``callback(fraction_done)`` between chunks; an exception raised in it abandons the
            run.
        progress : object, optional
            A tqdm-like bar (``update(n)``).

        Raises
        ------
        SimulationDivergedError
            If a step gives non-finite values; the message names the step and time.
        ContactSolveError
            (a ``SimulationDivergedError``) If the contact forces' Newton iteration fails at a
            step (a compression or a step not finite, or a singular system even with
            pivoting); the message names the time, the wheel and what failed. A step whose
            iteration only reaches the iteration limit is counted, not an error.
        """
        op = run.problem.operator(self.coefficients())
        state, compression = self._start(run, op)
        rec, probes = self._records(run, points, state, compression, op)
        scheme, rail, veh, contact = self._tuples(run)
        stats = np.zeros(kernel.N_STATS, dtype=np.int64)
        n = run.n_steps
        t0 = _time.perf_counter()
        done = 0
        while done < n:
            count = min(CHUNK_STEPS, n - done)
            kernel.advance(done, count, scheme, rail, op, veh, contact, probes, state, rec,
                           stats)
            if stats[4]:
                raise _failure(stats, self.dt)
            done += count
            if progress is not None:
                progress.update(count)
            if callback is not None:
                callback(done / n)
        return Recording(rec.p, rec.delta, rec.uv, rec.av, rec.rail_d, rec.rail_a,
                         rec.sleeper_d, rec.sleeper_a, rec.pad_force, stats,
                         _time.perf_counter() - t0)
