"""The assembled problem: a train on a track, built once and shared by the start and the run.

Degree-of-freedom order (as :func:`railviz.assembly.system_matrices`): the vehicles' DOFs (10 per
vehicle, front vehicle first), the rail's modal coordinates, the sleepers, the ballast masses.
"""

from __future__ import annotations

import hashlib
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import scipy.fft as sfft

from railviz import assembly, rail
from railviz.irregularity.base import sum_of_sines_along
from railviz.rail import RailModes
from railviz.solver.operators import SupportArrays, TrackOperator, build_track_operator, solve
from railviz.static_states import (_INFLUENCE_HALF_WIDTH_BAYS, _INFLUENCE_POINTS_PER_BAY,
                                   TrackReference)
from railviz.track import Track
from railviz.vehicle import STANDARD_GRAVITY, Train

__all__ = ["Problem", "assemble", "track_rail_modes", "support_arrays", "track_reference",
           "characteristic_length", "end_distance", "clear_caches", "BoundedCache"]


class BoundedCache:
    """A least-recently-used mapping of at most ``size`` entries, safe to share between threads.

    A value is built outside the lock (two threads asking for the same missing key may both
    build it; the values are equal, the last one is kept).

    Parameters
    ----------
    size : int
        Most entries kept [-]; the least recently used goes first.
    """

    def __init__(self, size: int):
        self.size = int(size)
        self._items: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def get_or_build(self, key, build):
        """The value kept for ``key``, or a new one from ``build`` (then kept).

        Parameters
        ----------
        key : hashable
            What the value is kept under; a hit makes it the most recently used.
        build : callable
            Called without arguments, outside the lock, when ``key`` is missing; its value is
            kept, and the least recently used entries beyond :attr:`size` are dropped.

        Returns
        -------
        object
            The kept or newly built value.

        Raises
        ------
        Exception
            Whatever ``build`` raises; nothing is kept then.
        """
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        value = build()
        with self._lock:
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        """Forget every entry."""
        with self._lock:
            self._items.clear()

    def __len__(self) -> int:
        return len(self._items)


#: Track operators kept between runs (a study runs many cases on the same track): the most
#: recently used, keyed by a digest of everything they are built from.
OPERATOR_CACHE_SIZE = 8
_OPERATORS = BoundedCache(OPERATOR_CACHE_SIZE)
#: Assembled problems kept between runs (the dashboard reruns the same train and track at
#: another speed): the most recently used, keyed by train, track, mode count and gravity.
PROBLEM_CACHE_SIZE = 4
_PROBLEMS = BoundedCache(PROBLEM_CACHE_SIZE)
#: Per problem: most operator digests (one per time-step setting, and the static one; the
#: operators are in the cache above) and most start states and static references kept.
_PROBLEM_OPERATORS = 4
_PROBLEM_STATES = 16


def clear_caches() -> None:
    """Forget every kept problem, operator, start state and static reference.

    For timing a run from scratch: results do not depend on the caches. A problem still held
    by a caller keeps its own start states and static references.
    """
    _OPERATORS.clear()
    _PROBLEMS.clear()


def _operator_key(sup: SupportArrays, modes: RailModes, coeffs, gravity_load, fold) -> bytes:
    h = hashlib.blake2b(digest_size=20)
    for a in (*sup[:-1], modes.wavenumber_index, modes.shape_amplitude, modes.modal_stiffness,
              gravity_load):
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    h.update(repr((bool(sup.two_layer), float(modes.length), tuple(coeffs), fold)).encode())
    return h.digest()


def cached_track_operator(sup: SupportArrays, modes: RailModes, coeffs, gravity_load,
                          fold_chain_ends: bool = True) -> TrackOperator:
    """The factorised track operator, kept for the next run on the same track.

    :func:`~railviz.solver.operators.build_track_operator`, looked up by a digest of all it is
    built from (:data:`OPERATOR_CACHE_SIZE` operators kept; thread safe).

    Parameters
    ----------
    sup : SupportArrays
        Per-sleeper supports [SI].
    modes : RailModes
        The rail's modes.
    coeffs : tuple of float
        ``(a_m, a_c, a_k)`` of ``a_m M + a_c C + a_k K`` [-, s, s^2].
    gravity_load : numpy.ndarray
        Gravity load on the track DOFs (physical order) [N].
    fold_chain_ends : bool, optional
        Solve the shear springs to the end ballast masses inside the block solve.

    Returns
    -------
    TrackOperator
        Shared with later runs: not to be changed.
    """
    key = _operator_key(sup, modes, coeffs, gravity_load, fold_chain_ends)
    return _operator_by_key(key, sup, modes, coeffs, gravity_load, fold_chain_ends)


def _operator_by_key(key: bytes, sup, modes, coeffs, gravity_load, fold_chain_ends) -> TrackOperator:
    return _OPERATORS.get_or_build(key, lambda: build_track_operator(
        sup, modes, coeffs, gravity_load, fold_chain_ends=fold_chain_ends))


def track_rail_modes(track: Track, n_modes: int | None = None) -> RailModes:
    """The rail modes the track asks for (``rail.rail_modes`` where available, else Euler).

    Parameters
    ----------
    track : Track
        The track; its rail model and rail fields give the modes.
    n_modes : int, optional
        Number of modes ``K`` [-]; default (None or 0) ``track.n_modes``.

    Returns
    -------
    RailModes
        ``K`` mass-normalised modes of the pinned-pinned rail.
    """
    k = n_modes or track.n_modes
    chooser = getattr(rail, "rail_modes", None)
    if chooser is not None:
        return chooser(track, k)
    return rail.euler_modes(track.rail_bending_stiffness, track.rail_mass, track.length, k)


def support_arrays(track: Track, gravity: float = STANDARD_GRAVITY) -> SupportArrays:
    """Per-sleeper support arrays of a track (SI units).

    Parameters
    ----------
    track : Track
        The track.
    gravity : float, optional
        Gravitational acceleration ``g`` [m/s^2].

    Returns
    -------
    SupportArrays
        Sleeper positions [m]; pad, ballast, subgrade and shear stiffnesses [N/m] and dampings
        [N s/m]; sleeper and ballast masses [kg]; whether the track has two layers.
    """
    p = assembly.track_properties(track, 1, gravity)
    return SupportArrays(p.sleeper_positions, p.pad_stiffness, p.pad_damping, p.sleeper_mass,
                         p.ballast_stiffness, p.ballast_damping, p.ballast_mass,
                         p.subgrade_stiffness, p.subgrade_damping, p.shear_stiffness,
                         p.shear_damping, bool(p.two_layer))


def _rail_weight(modes: RailModes, mass_per_length: float, gravity: float) -> np.ndarray:
    """Modal force of the rail's weight, ``m_r g int_0^l Y_n dx`` [sqrt(kg) m/s^2]."""
    k = modes.wavenumber_index
    integral = modes.length / (k * np.pi) * (1.0 - np.cos(k * np.pi))
    return mass_per_length * gravity * modes.shape_amplitude * integral


@dataclass(frozen=True)
class Problem:
    """A train on a track: vehicle matrices, rail modes, supports and the static operator.

    Build it with :func:`assemble`.

    Attributes
    ----------
    train : Train
    track : Track
    modes : RailModes
        The rail's modes (unit modal mass).
    supports : SupportArrays
        Per-sleeper pads, sleepers, ballast and subgrade [SI].
    vehicles : list of VehicleMatrices
        Per vehicle, scaled to the modelled rail.
    hertz : ndarray, shape (n_wheels,)
        Hertz constants ``C_H`` [N/m^1.5].
    loads : ndarray, shape (n_wheels,)
        Static wheel loads [N].
    gravity : float
        [m/s^2].
    rail_load : ndarray, shape (K,)
        Modal force of the rail's weight.
    """

    train: Train
    track: Track
    modes: RailModes
    supports: SupportArrays
    vehicles: list
    hertz: np.ndarray
    loads: np.ndarray
    gravity: float
    rail_load: np.ndarray
    _operators: BoundedCache = field(default_factory=lambda: BoundedCache(_PROBLEM_OPERATORS),
                                     repr=False, compare=False)
    _states: BoundedCache = field(default_factory=lambda: BoundedCache(_PROBLEM_STATES),
                                  repr=False, compare=False)

    @property
    def n_vehicle_dofs(self) -> int:
        """``10 V``."""
        return 10 * len(self.vehicles)

    @property
    def n_track_dofs(self) -> int:
        """``K + 2 N`` (``K + N`` for a two-layer track)."""
        ns = len(self.supports.x)
        return self.modes.n_modes + ns * (1 if self.supports.two_layer else 2)

    @property
    def n_dof(self) -> int:
        """All degrees of freedom."""
        return self.n_vehicle_dofs + self.n_track_dofs

    def operator(self, coeffs) -> TrackOperator:
        """The factorised ``a_m M + a_c C + a_k K`` of the track (cached per coefficients).

        Parameters
        ----------
        coeffs : tuple of float
            ``(a_m, a_c, a_k)`` [-, s, s^2]; ``(0, 0, 1)`` is the static stiffness.

        Returns
        -------
        TrackOperator
            Shared with later runs: not to be changed.
        """
        coeffs = tuple(float(c) for c in coeffs)
        # Static solves (a_m = 0) keep the chain ends among the low-rank columns, as the
        # validated start did (they are refined to rounding anyway, see static_solve).
        fold, gravity = coeffs[0] > 0.0, self.track_gravity()
        # The problem keeps only the digest of each operator (hashing the track's arrays is the
        # costly part of a lookup); the operators themselves live in the one bounded cache.
        digest = self._operators.get_or_build(coeffs, lambda: _operator_key(
            self.supports, self.modes, coeffs, gravity, fold))
        return _operator_by_key(digest, self.supports, self.modes, coeffs, gravity, fold)

    def shapes(self, x) -> np.ndarray:
        """Mode shapes at positions ``x`` [m], shape (len(x), K).

        Parameters
        ----------
        x : array_like, shape (n,)
            Positions along the rail [m].

        Returns
        -------
        numpy.ndarray, shape (n, K)
            ``Y_k(x)`` of each mode [1/sqrt(kg)].
        """
        return self.modes.shapes(x)

    def _phi(self) -> np.ndarray:
        return self._states.get_or_build("phi", lambda: self.modes.shapes(self.supports.x))

    def track_gravity(self) -> np.ndarray:
        """Gravity load on the track DOFs [N, modal]."""
        sup, g = self.supports, self.gravity
        parts = [self.rail_load, g * sup.ms] + ([] if sup.two_layer else [g * sup.mb])
        return np.concatenate(parts)

    def track_mass(self) -> np.ndarray:
        """Diagonal of the track's mass matrix."""
        sup = self.supports
        parts = [np.ones(self.modes.n_modes), sup.ms] + ([] if sup.two_layer else [sup.mb])
        return np.concatenate(parts)

    def track_forces(self, u: np.ndarray, stiffness: bool = True) -> np.ndarray:
        """``K u`` (or ``C u`` with ``stiffness=False``) of the track's internal forces.

        Parameters
        ----------
        u : numpy.ndarray, shape (n_track_dofs,)
            Track displacements (or velocities) in DOF order: modal coordinates
            [sqrt(kg) m], then sleepers and ballast masses [m] (per second for velocities).
        stiffness : bool, optional
            ``K u``; False gives the damping forces ``C u``.

        Returns
        -------
        numpy.ndarray, shape (n_track_dofs,)
            Modal forces [sqrt(kg) m/s^2], then forces on the sleepers and ballast masses [N].
        """
        sup = self.supports
        nk, ns = self.modes.n_modes, len(sup.x)
        q, s = u[:nk], u[nk:nk + ns]
        kp, kb = (sup.kp, sup.kb) if stiffness else (sup.cp, sup.cb)
        pad = kp * (self._phi() @ q - s)
        out = np.zeros_like(u)
        out[:nk] = (self.modes.modal_stiffness * q if stiffness else 0.0) + self._phi().T @ pad
        if sup.two_layer:
            out[nk:] = -pad + kb * s
            return out
        b = u[nk + ns:]
        kf, kw = (sup.kf, sup.kw) if stiffness else (sup.cf, sup.cw)
        fb = kb * (s - b)
        out[nk:nk + ns] = -pad + fb
        ob = -fb + kf * b
        shear = kw * (b[:-1] - b[1:])
        ob[:-1] += shear
        ob[1:] -= shear
        out[nk + ns:] = ob
        return out

    def static_solve(self, f: np.ndarray) -> np.ndarray:
        """``K_t^-1 f``: track displacements under track loads ``f``, to rounding.

        The structured solve alone leaves a relative residual of about 1e-9 (its low-rank
        corrections); one step of iterative refinement on the exact ``K_t`` takes it to
        rounding. The start state's accelerations are the residual's, so this keeps the start
        free of a spurious transient in the high rail modes.

        Parameters
        ----------
        f : numpy.ndarray, shape (n_track_dofs,)
            Loads on the track DOFs in their order: modal forces on the rail modes
            [sqrt(kg) m/s^2], then forces on the sleepers and the ballast masses [N].

        Returns
        -------
        numpy.ndarray, shape (n_track_dofs,)
            Displacements in the same order: modal coordinates [sqrt(kg) m], then sleeper and
            ballast displacements [m] (down positive).
        """
        op = self.operator((0.0, 0.0, 1.0))
        u = solve(op, f)
        return u + solve(op, f - self.track_forces(u))

    def static_track(self, x_wheels, loads) -> np.ndarray:
        """Track displacements under gravity and static wheel loads at ``x_wheels`` [m].

        Parameters
        ----------
        x_wheels : array_like, shape (n_wheels,)
            Wheel positions [m].
        loads : array_like, shape (n_wheels,)
            Wheel loads [N], down positive.

        Returns
        -------
        numpy.ndarray, shape (n_track_dofs,)
            Modal coordinates [sqrt(kg) m], then sleeper and ballast displacements [m].
        """
        f = self.track_gravity()
        nk = self.modes.n_modes
        if len(x_wheels):
            f[:nk] += self.shapes(x_wheels).T @ np.asarray(loads, dtype=float)
        return self.static_solve(f)

    def static_state(self, x_wheels, z0_row) -> np.ndarray:
        """Static equilibrium with the wheels at ``x_wheels``: displacements of all DOFs.

        Parameters
        ----------
        x_wheels : array_like, shape (n_wheels,)
            Wheel positions [m].
        z0_row : array_like, shape (n_wheels,)
            Irregularity under each wheel [m], down positive.

        Returns
        -------
        numpy.ndarray, shape (n_dof,)
            Displacements of the vehicles' DOFs [m, rad], then of the track's (modal
            coordinates [sqrt(kg) m], sleepers and ballast masses [m]).
        """
        nv = self.n_vehicle_dofs
        ut = self.static_track(x_wheels, self.loads)
        zr = self.shapes(x_wheels) @ ut[:self.modes.n_modes]
        zw = zr + z0_row + (self.loads / self.hertz) ** (2.0 / 3.0)
        u = np.zeros(self.n_dof)
        u[nv:] = ut
        rest, wheels = np.arange(6), np.arange(6, 10)
        for i, vm in enumerate(self.vehicles):
            k = vm.stiffness
            uw = zw[4 * i: 4 * i + 4]
            ur = np.linalg.solve(k[np.ix_(rest, rest)],
                                 vm.gravity_load[rest] - k[np.ix_(rest, wheels)] @ uw)
            u[10 * i: 10 * i + 6] = ur
            u[10 * i + 6: 10 * i + 10] = uw
        return u

    def moving_static_state(self, x_wheels, z0_row, z0_ahead, travel: float):
        """The static state at ``x_wheels`` and what a run at any speed adds to it.

        Parameters
        ----------
        x_wheels : ndarray, shape (n_wheels,)
            Wheel positions [m].
        z0_row, z0_ahead : ndarray, shape (n_wheels,)
            Irregularity under the wheels there and ``travel`` further on [m].
        travel : float
            Travel of the forward difference [m].

        Returns
        -------
        u_static : ndarray
            :meth:`static_state` at ``x_wheels`` [m, rad].
        slope : ndarray
            Its forward difference along the track, ``du/dx`` [-, rad/m]: at speed ``V`` the
            state moves with velocity ``V du/dx``.
        balance : ndarray
            :meth:`damper_balance` of ``du/dx`` [m s, rad s]: the shift per unit speed that lets
            the springs balance the dampers (linear in the velocity).

        Kept per problem for the next run (thread safe): a change of speed reuses them, so
        they are read-only.
        """
        x = np.asarray(x_wheels, dtype=float)
        z0, ahead = np.asarray(z0_row, dtype=float), np.asarray(z0_ahead, dtype=float)
        key = ("start", x.tobytes(), z0.tobytes(), ahead.tobytes(), float(travel))

        def build():
            u = self.static_state(x, z0)
            slope = (self.static_state(x + travel, ahead) - u) / travel
            return _read_only(u, slope, self.damper_balance(x, slope))

        return self._states.get_or_build(key, build)

    def damper_balance(self, x_wheels, v0) -> np.ndarray:
        """``du`` with ``K_lin du = -C v0`` (contact springs linearised at the static loads).

        The vehicles are eliminated first; the wheels then add a rank-``n_wheels`` term to the
        track's stiffness, handled by the Woodbury identity on the structured static solve.

        Parameters
        ----------
        x_wheels : array_like, shape (n_wheels,)
            Wheel positions [m].
        v0 : numpy.ndarray, shape (n_dof,)
            Velocities of all DOFs [m/s, rad/s; modal], or any vector in their place (the
            result is linear in it).

        Returns
        -------
        numpy.ndarray, shape (n_dof,)
            ``du`` [m, rad; modal] for velocities ``v0`` in [m/s, rad/s].
        """
        nv, nk = self.n_vehicle_dofs, self.modes.n_modes
        kh = 1.5 * self.hertz ** (2.0 / 3.0) * self.loads ** (1.0 / 3.0)
        nw = len(kh)
        rhs_t = -self.track_forces(v0[nv:], stiffness=False)
        a_inv_rhs = np.zeros(nv)
        a_ww = np.zeros((nw, nw))
        a_inv_w = np.zeros((nv, nw))
        for i, vm in enumerate(self.vehicles):
            sl = slice(10 * i, 10 * i + 10)
            a = vm.stiffness.copy()
            a[6:, 6:] += np.diag(kh[4 * i:4 * i + 4])
            a_inv = np.linalg.inv(a)
            a_inv_rhs[sl] = a_inv @ (-(vm.damping @ v0[sl]))
            a_inv_w[sl, 4 * i:4 * i + 4] = a_inv[:, 6:]
            a_ww[4 * i:4 * i + 4, 4 * i:4 * i + 4] = a_inv[6:, 6:]
        wheel_rows = np.array([10 * i + 6 + j for i in range(len(self.vehicles))
                               for j in range(4)])
        xi = np.diag(kh) - kh[:, None] * a_ww * kh[None, :]
        y = np.zeros((self.n_track_dofs, nw))
        y[:nk] = self.shapes(x_wheels).T
        b = rhs_t + y @ (kh * a_inv_rhs[wheel_rows])
        k_inv_b = self.static_solve(b)
        k_inv_y = np.column_stack([self.static_solve(y[:, j]) for j in range(nw)])
        cap = np.eye(nw) + xi @ (y.T @ k_inv_y)
        du_t = k_inv_b - k_inv_y @ np.linalg.solve(cap, xi @ (y.T @ k_inv_b))
        du_v = a_inv_rhs + a_inv_w @ (kh * (y.T @ du_t))
        return np.concatenate([du_v, du_t])

    def accelerations(self, u, v, p, x_wheels) -> np.ndarray:
        """Accelerations of all DOFs from the equations of motion with contact forces ``p``.

        Parameters
        ----------
        u, v : numpy.ndarray, shape (n_dof,)
            Displacements [m, rad; modal] and velocities [m/s, rad/s; modal] of all DOFs.
        p : numpy.ndarray, shape (n_wheels,)
            Contact forces [N], compression positive.
        x_wheels : array_like, shape (n_wheels,)
            Wheel positions [m].

        Returns
        -------
        numpy.ndarray, shape (n_dof,)
            Accelerations [m/s^2, rad/s^2; modal].
        """
        nv, nk = self.n_vehicle_dofs, self.modes.n_modes
        a = np.zeros(self.n_dof)
        for i, vm in enumerate(self.vehicles):
            sl = slice(10 * i, 10 * i + 10)
            f = vm.gravity_load - vm.stiffness @ u[sl] - vm.damping @ v[sl]
            f[6:] -= p[4 * i:4 * i + 4]
            a[sl] = f / vm.mass
        ft = (self.track_gravity() - self.track_forces(u[nv:])
              - self.track_forces(v[nv:], stiffness=False))
        ft[:nk] += self.shapes(x_wheels).T @ p
        a[nv:] = ft / self.track_mass()
        return a


def assemble(train: Train, track: Track, n_modes: int | None = None,
             gravity: float = STANDARD_GRAVITY) -> Problem:
    """Assemble the problem of a train on a track (kept for the next run on the same inputs).

    The :data:`PROBLEM_CACHE_SIZE` most recently assembled problems are kept, keyed on the
    train, the track, the mode count and gravity (thread safe; :func:`clear_caches` forgets
    them); a problem is never modified after assembly, so runs share it.

    Parameters
    ----------
    train : Train
    track : Track
    n_modes : int, optional
        Rail modes ``K``; default the track's.
    gravity : float, optional
        [m/s^2].

    Returns
    -------
    Problem
    """
    key = (train, track, None if n_modes is None else int(n_modes), float(gravity))
    return _PROBLEMS.get_or_build(key, lambda: _assemble(train, track, n_modes, gravity))


def _assemble(train: Train, track: Track, n_modes, gravity: float) -> Problem:
    modes = track_rail_modes(track, n_modes)
    vmats = [assembly.vehicle_matrices(v, gravity) for v in train.vehicles]
    hertz = np.concatenate([np.full(4, track.contact_constant(v.wheel_radius))
                            for v in train.vehicles])
    return Problem(train, track, modes, support_arrays(track, gravity), vmats, hertz,
                   train.static_wheel_loads(gravity), float(gravity),
                   _rail_weight(modes, track.rail_mass, gravity))


def characteristic_length(track: Track) -> float:
    """Characteristic length of the rail on its supports, ``(4 EI / k)^(1/4)`` [m].

    ``k`` is the support stiffness per metre of rail: pad, ballast and (three-layer track)
    subgrade in series, per sleeper spacing. A static point load's deflection line decays as
    ``exp(-x / L)``.

    Parameters
    ----------
    track : Track
        The track: rail bending stiffness ``EI`` [N m^2], pad, ballast and subgrade stiffnesses
        [N/m] and sleeper spacing [m].

    Returns
    -------
    float
        ``L`` [m].
    """
    springs = [track.rail_pad_stiffness, track.ballast_stiffness]
    if not track.two_layer:
        springs.append(track.subgrade_stiffness)
    k = 1.0 / sum(1.0 / s for s in springs) / track.sleeper_spacing
    return (4.0 * track.rail_bending_stiffness / k) ** 0.25


def end_distance(track: Track) -> float:
    """Default distance every wheel keeps from the rail ends in the measuring window [m].

    ``2 pi L`` (``L``: :func:`characteristic_length`): a static deflection line has decayed to
    ``exp(-2 pi)``, 0.2 %, there, so the pinned ends do not show in the maxima.

    Parameters
    ----------
    track : Track
        The track.

    Returns
    -------
    float
        ``2 pi L`` [m].
    """
    return 2.0 * math.pi * characteristic_length(track)


def track_reference(problem: Problem, position: float, sleeper: int):
    """Self-weight state and pad-force influence line of the track at one observation point.

    Kept per problem for the next run (thread safe; its arrays are read-only).

    The structured static solve of :meth:`Problem.operator` replaces a dense factorisation:
    one solve for the self-weight state, one (by Maxwell's reciprocity) for the influence line
    of the sleeper's pad force for any load position.

    Parameters
    ----------
    problem : Problem
        The assembled train and track.
    position : float
        Observation point along the rail [m], from the track section's start.
    sleeper : int
        Index of the observed sleeper [-] (0-based), whose pad force the influence line gives.

    Returns
    -------
    railviz.static_states.TrackReference
        Shared with later runs: its arrays are read-only.
    """
    key = ("reference", float(position), int(sleeper))

    def build():
        ref = _track_reference(problem, position, sleeper)
        _read_only(ref.influence_position, ref.influence_value)  # shared by later runs
        return ref

    return problem._states.get_or_build(key, build)


def _read_only(*arrays: np.ndarray) -> tuple:
    """``arrays``, made read-only: values kept for later runs must not change under them."""
    for a in arrays:
        a.setflags(write=False)
    return arrays


def _track_reference(problem: Problem, position: float, sleeper: int):
    sup, nk = problem.supports, problem.modes.n_modes
    xs = sup.x
    u_sw = problem.static_solve(problem.track_gravity())
    functional = np.zeros(problem.n_track_dofs)
    functional[:nk] = sup.kp[sleeper] * problem.shapes([xs[sleeper]])[0]
    functional[nk + sleeper] = -sup.kp[sleeper]
    w = problem.static_solve(functional)
    spacing = problem.track.sleeper_spacing
    half = _INFLUENCE_HALF_WIDTH_BAYS * spacing
    lo, hi = max(0.0, xs[sleeper] - half), min(problem.track.length, xs[sleeper] + half)
    n_grid = int(np.ceil((hi - lo) / spacing * _INFLUENCE_POINTS_PER_BAY)) + 1
    grid = np.linspace(lo, hi, n_grid)
    return TrackReference(
        position=float(position), sleeper=int(sleeper),
        rail_displacement=float(problem.shapes([position])[0] @ u_sw[:nk]),
        sleeper_displacement=float(u_sw[nk + sleeper]),
        rail_sleeper_force=float(functional @ u_sw),
        influence_position=grid,
        influence_value=_modal_sum_on_grid(problem.modes, w[:nk], lo, grid[1] - grid[0],
                                           n_grid))


def _modal_sum_on_grid(modes: RailModes, q: np.ndarray, start: float, spacing: float,
                       count: int) -> np.ndarray:
    """``sum_n q_n Y_n(x)`` at ``x = start + i spacing``, ``i < count``: a sine series in the
    wavenumber, at equally spaced points. On a grid ``x = p l / m`` (the sleepers' grid refined)
    it is a DST-I of length ``m - 1``; elsewhere a chirp-z transform (``O((count + K) log)``)."""
    by_k = np.zeros(int(modes.wavenumber_index.max()) + 1)
    np.add.at(by_k, modes.wavenumber_index, q * modes.shape_amplitude)
    m = int(round(modes.length / spacing))
    first = int(round(start / spacing))
    on_grid = (abs(modes.length / spacing - m) <= 1e-9 * m
               and abs(start / spacing - first) <= 1e-9 * max(first, 1)
               and len(by_k) <= m and first + count <= m + 1)
    if on_grid:
        coef = np.zeros(m - 1)
        coef[:len(by_k) - 1] = by_k[1:]
        full = np.zeros(m + 1)
        full[1:m] = 0.5 * sfft.dst(coef, type=1)  # sum_k b_k sin(k pi p / m), p = 1..m-1
        return full[first:first + count]
    step = math.pi / modes.length
    return sum_of_sines_along([start], spacing, count, step, step,
                              by_k[1:].astype(complex))[:, 0]
