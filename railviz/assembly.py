"""Matrices and forces of the coupled vehicle–track system (paper, eqs. 3–5, 8–23).

Everything here is a pure function of the frozen model objects. The dense matrices are what the
paper writes down (eq. 22); the time integrator in :mod:`railviz.newmark` never forms them but
uses their structure (diagonal modal stiffness, mode shapes at the sleepers, diagonal sleeper and
tridiagonal ballast coupling). The dense forms serve the static start, the tests and the
``solve_ivp`` baseline.

Global degree-of-freedom order: the vehicles' DOFs (10 per vehicle, front vehicle first; see
:mod:`railviz.vehicle`), then the rail's modal coordinates ``q_1..q_K``, the sleepers
``Z_s1..Z_sN`` and the ballast masses ``Z_b1..Z_bN`` (eq. 12). Downward positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railviz.track import Track
from railviz.vehicle import STANDARD_GRAVITY, Train, Vehicle

__all__ = [
    "VehicleMatrices",
    "TrackProperties",
    "SystemMatrices",
    "vehicle_matrices",
    "mode_shapes",
    "modal_stiffness",
    "rail_weight_modal_force",
    "track_properties",
    "track_matrices",
    "system_matrices",
    "contact_force",
]


# Export list then a frozen result class, as in railviz.sensitivity.sobol: alike in shape only.
@dataclass(frozen=True)
class VehicleMatrices:
    """Mass (diagonal), stiffness, damping and gravity load of one vehicle on the modelled rail.

    Attributes
    ----------
    mass : ndarray, shape (10,)
        Diagonal of ``M_v`` [kg, kg m^2] (eq. 3).
    stiffness : ndarray, shape (10, 10)
        ``K_v`` [N/m, N m/rad] (eq. 4, with the sign of the body–rear-bogie term corrected).
    damping : ndarray, shape (10, 10)
        ``C_v`` [N s/m, N m s/rad].
    gravity_load : ndarray, shape (10,)
        ``[M_c g, 0, M_t g, 0, M_t g, 0, M_w g, ...]`` [N] (eq. 5, downward positive).
    wheel_dofs : tuple of int
        Indices of the four wheelset DOFs, front first.
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    gravity_load: np.ndarray
    wheel_dofs: tuple = (6, 7, 8, 9)


def _suspension_matrix(primary: float, secondary: float, lc: float, lt: float) -> np.ndarray:
    """Stiffness-pattern matrix of the 10-DOF vehicle for given spring (or damper) rates.

    Built from the springs themselves, so it is symmetric, positive semi-definite and gives no
    force for a rigid vertical translation of the whole vehicle.
    """
    k = np.zeros((10, 10))

    def spring(rate, dofs, coeffs):
        # A spring whose elongation is sum(coeffs * Z[dofs]) adds rate * c c^T.
        c = np.zeros(10)
        c[list(dofs)] = coeffs
        k[:] += rate * np.outer(c, c)

    # Secondary: body point above bogie i minus bogie centre. Pitch nose-down positive, so a
    # point a distance +a ahead of a centre moves by Z + a * phi.
    spring(secondary, (0, 1, 2), (1.0, lc, -1.0))
    spring(secondary, (0, 1, 4), (1.0, -lc, -1.0))
    # Primary: bogie point above wheelset minus wheelset.
    spring(primary, (2, 3, 6), (1.0, lt, -1.0))
    spring(primary, (2, 3, 7), (1.0, -lt, -1.0))
    spring(primary, (4, 5, 8), (1.0, lt, -1.0))
    spring(primary, (4, 5, 9), (1.0, -lt, -1.0))
    return k


def vehicle_matrices(vehicle: Vehicle, gravity: float = STANDARD_GRAVITY) -> VehicleMatrices:
    """Matrices of one vehicle, scaled by its ``rail_share`` (paper, eqs. 3–5).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (whole-vehicle parameters).
    gravity : float, optional
        Acceleration of gravity [m/s^2].

    Returns
    -------
    VehicleMatrices
    """
    s = vehicle.rail_share
    lc, lt = vehicle.half_bogie_spacing, vehicle.half_wheelbase
    mass = s * np.array(
        [
            vehicle.car_body_mass,
            vehicle.car_body_pitch_inertia,
            vehicle.bogie_mass,
            vehicle.bogie_pitch_inertia,
            vehicle.bogie_mass,
            vehicle.bogie_pitch_inertia,
            *([vehicle.wheelset_mass] * 4),
        ]
    )
    stiffness = s * _suspension_matrix(vehicle.primary_stiffness, vehicle.secondary_stiffness, lc, lt)
    damping = s * _suspension_matrix(vehicle.primary_damping, vehicle.secondary_damping, lc, lt)
    translational = np.array([1, 0, 1, 0, 1, 0, 1, 1, 1, 1], dtype=float)
    return VehicleMatrices(mass, stiffness, damping, gravity * mass * translational)


def mode_shapes(track: Track, x, n_modes: int | None = None) -> np.ndarray:
    """Mass-normalised rail mode shapes ``Y_k(x) = sqrt(2/(m_r l)) sin(k pi x / l)`` (eq. 8).

    Parameters
    ----------
    track : Track
    x : array_like
        Positions along the rail [m].
    n_modes : int, optional
        Number of modes ``K``; default ``track.n_modes``.

    Returns
    -------
    ndarray, shape (len(x), K)
        ``Y_k`` at each position [1/sqrt(kg)], normalised to unit modal mass.
    """
    k = np.arange(1, (n_modes or track.n_modes) + 1)
    x = np.atleast_1d(np.asarray(x, dtype=float))
    amp = np.sqrt(2.0 / (track.rail_mass * track.length))
    return amp * np.sin(np.outer(x, k) * np.pi / track.length)


def modal_stiffness(track: Track, n_modes: int | None = None) -> np.ndarray:
    """Modal stiffness of the free rail, ``EI/m_r (k pi / l)^4`` [1/s^2] (eq. 17)."""
    k = np.arange(1, (n_modes or track.n_modes) + 1)
    return track.rail_bending_stiffness / track.rail_mass * (k * np.pi / track.length) ** 4


def rail_weight_modal_force(track: Track, n_modes: int | None = None,
                            gravity: float = STANDARD_GRAVITY) -> np.ndarray:
    """Modal force of the rail's own weight, ``m_r g int_0^l Y_k dx`` [sqrt(kg) m/s^2].

    The paper's eq. 13 omits it; railviz includes it (it adds ``m_r g l_s`` to each static
    rail–sleeper force, about 350 N for a UIC60 rail).
    """
    k = np.arange(1, (n_modes or track.n_modes) + 1)
    amp = np.sqrt(2.0 / (track.rail_mass * track.length))
    integral = track.length / (k * np.pi) * (1.0 - np.cos(k * np.pi))
    return track.rail_mass * gravity * amp * integral


@dataclass(frozen=True)
class TrackProperties:
    """Per-sleeper arrays of the track's discrete supports (SI units), for the integrator.

    Attributes are arrays of shape (N,) except ``shear_stiffness`` and ``shear_damping``
    (N - 1,: springs between neighbouring ballast masses) and ``mode_shapes_at_sleepers``
    (N, K).
    """

    sleeper_positions: np.ndarray
    rail_length: float
    rail_mass: float
    mode_shapes_at_sleepers: np.ndarray
    modal_stiffness: np.ndarray
    rail_weight: np.ndarray
    pad_stiffness: np.ndarray
    pad_damping: np.ndarray
    sleeper_mass: np.ndarray
    ballast_stiffness: np.ndarray
    ballast_damping: np.ndarray
    ballast_mass: np.ndarray
    subgrade_stiffness: np.ndarray
    subgrade_damping: np.ndarray
    shear_stiffness: np.ndarray
    shear_damping: np.ndarray
    two_layer: bool


def track_properties(track: Track, n_modes: int | None = None,
                     gravity: float = STANDARD_GRAVITY) -> TrackProperties:
    """Arrays describing the track's rail modes and supports."""
    n = track.n_sleepers
    xs = track.sleeper_positions
    full = lambda v: np.full(n, float(v))  # noqa: E731
    two = track.two_layer
    return TrackProperties(
        sleeper_positions=xs,
        rail_length=track.length,
        rail_mass=track.rail_mass,
        mode_shapes_at_sleepers=mode_shapes(track, xs, n_modes),
        modal_stiffness=modal_stiffness(track, n_modes),
        rail_weight=rail_weight_modal_force(track, n_modes, gravity),
        pad_stiffness=full(track.rail_pad_stiffness),
        pad_damping=full(track.rail_pad_damping),
        sleeper_mass=full(track.sleeper_mass),
        ballast_stiffness=full(track.ballast_stiffness),
        ballast_damping=full(track.ballast_damping),
        ballast_mass=np.zeros(n) if two else full(track.ballast_mass),
        subgrade_stiffness=np.zeros(n) if two else full(track.subgrade_stiffness),
        subgrade_damping=np.zeros(n) if two else full(track.subgrade_damping),
        shear_stiffness=np.zeros(n - 1) if two else np.full(n - 1, track.ballast_shear_stiffness),
        shear_damping=np.zeros(n - 1) if two else np.full(n - 1, track.ballast_shear_damping),
        two_layer=two,
    )


def _chain(values: np.ndarray) -> np.ndarray:
    """Matrix of springs between neighbours: ``2 k`` inside, ``k`` at the ends.

    The paper's eq. 21 prints one ``K_w`` on every diagonal, which is the stiffness of no spring
    chain (docs/paper-corrections.md).
    """
    n = len(values) + 1
    m = np.zeros((n, n))
    for i, v in enumerate(values):
        m[i, i] += v
        m[i + 1, i + 1] += v
        m[i, i + 1] -= v
        m[i + 1, i] -= v
    return m


def track_matrices(track: Track, n_modes: int | None = None, gravity: float = STANDARD_GRAVITY):
    """Dense track matrices ``M_s, C_s, K_s`` and gravity load ``F_s`` (paper, eqs. 11–21).

    Returns
    -------
    mass, damping, stiffness : ndarray, shape (n, n)
        With ``n = K + 2N`` (``K + N`` for a two-layer track).
    load : ndarray, shape (n,)
        Gravity: rail weight on the modes, ``M_s g`` and ``M_b g`` [N].
    """
    p = track_properties(track, n_modes, gravity)
    nk = len(p.modal_stiffness)
    ns = track.n_sleepers
    layers = 1 if p.two_layer else 2
    n = nk + layers * ns
    phi = p.mode_shapes_at_sleepers
    q, s = slice(0, nk), slice(nk, nk + ns)
    b = slice(nk + ns, nk + 2 * ns)

    def assemble(pad, ballast, ground, shear, modal):
        m = np.zeros((n, n))
        m[q, q] = np.diag(modal) + phi.T @ (pad[:, None] * phi)
        m[q, s] = -phi.T * pad
        m[s, q] = m[q, s].T
        m[s, s] = np.diag(pad + ballast)
        if not p.two_layer:
            m[s, b] = -np.diag(ballast)
            m[b, s] = -np.diag(ballast)
            m[b, b] = np.diag(ballast + ground) + _chain(shear)
        return m

    stiffness = assemble(p.pad_stiffness, p.ballast_stiffness, p.subgrade_stiffness,
                         p.shear_stiffness, p.modal_stiffness)
    damping = assemble(p.pad_damping, p.ballast_damping, p.subgrade_damping,
                       p.shear_damping, np.zeros(nk))
    mass = np.diag(np.concatenate([np.ones(nk), p.sleeper_mass] +
                                  ([] if p.two_layer else [p.ballast_mass])))
    load = np.concatenate([p.rail_weight, gravity * p.sleeper_mass] +
                          ([] if p.two_layer else [gravity * p.ballast_mass]))
    return mass, damping, stiffness, load


@dataclass(frozen=True)
class SystemMatrices:
    """Dense matrices of the coupled system (eq. 22) without the contact forces.

    Attributes
    ----------
    mass, damping, stiffness : ndarray, shape (n, n)
    gravity_load : ndarray, shape (n,)
    wheel_dofs : ndarray of int, shape (n_wheels,)
        Global index of each wheelset DOF, front first.
    modal_slice : slice
        Global indices of the rail modal coordinates.
    n_vehicle_dofs : int
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    gravity_load: np.ndarray
    wheel_dofs: np.ndarray
    modal_slice: slice
    n_vehicle_dofs: int

    @property
    def n_dof(self) -> int:
        """Total degrees of freedom ``10 V + K + 2 N``."""
        return len(self.gravity_load)


def system_matrices(train: Train, track: Track, n_modes: int | None = None,
                    gravity: float = STANDARD_GRAVITY) -> SystemMatrices:
    """Assemble the block-diagonal system of eq. 23 for a train on a track."""
    blocks = [vehicle_matrices(v, gravity) for v in train.vehicles]
    mt, ct, kt, ft = track_matrices(track, n_modes, gravity)
    nv = 10 * len(blocks)
    n = nv + len(ft)
    mass, damping, stiffness = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    load = np.zeros(n)
    for i, vm in enumerate(blocks):
        sl = slice(10 * i, 10 * i + 10)
        mass[sl, sl] = np.diag(vm.mass)
        damping[sl, sl] = vm.damping
        stiffness[sl, sl] = vm.stiffness
        load[sl] = vm.gravity_load
    tr = slice(nv, n)
    mass[tr, tr], damping[tr, tr], stiffness[tr, tr], load[tr] = mt, ct, kt, ft
    wheel_dofs = np.array([10 * i + j for i in range(len(blocks)) for j in (6, 7, 8, 9)])
    nk = n_modes or track.n_modes
    return SystemMatrices(mass, damping, stiffness, load, wheel_dofs,
                          slice(nv, nv + nk), nv)


def contact_force(compression, hertz_constant):
    """Hertz wheel–rail force ``P = C_H max(0, dZ)^(3/2)`` [N] (eq. 24 and detachment rule).

    Parameters
    ----------
    compression : array_like
        Contact compression ``Z_w - Z_r - Z_0`` [m]; negative means the wheel is off the rail.
    hertz_constant : float or array_like
        ``C_H`` [N/m^1.5].
    """
    d = np.maximum(np.asarray(compression, dtype=float), 0.0)
    return np.asarray(hertz_constant) * d * np.sqrt(d)
