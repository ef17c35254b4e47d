"""Modes of the simply supported rail, the track's continuous member.

Every rail model railviz offers is described to the solver the same way: a list of modes, each
a scaled sine ``A_n sin(k_n pi x / l)`` of the pinned-pinned rail of length ``l``, normalised
to unit modal mass, with its undamped natural circular frequency. The Euler–Bernoulli rail of
the paper has one mode per wavenumber index ``k`` (eq. 8, 17). The Timoshenko rail (shear
deformation and rotary inertia) has sine displacement shapes too, with two frequency branches
per wavenumber; :func:`rail_modes` gives the modes of a :class:`~railviz.track.Track`'s rail
model, and :class:`RailSection` describes a standard rail profile.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "RailModes",
    "RailSection",
    "euler_modes",
    "timoshenko_modes",
    "timoshenko_frequencies",
    "rail_modes",
    "RAIL_MODELS",
    "STEEL_YOUNG_MODULUS",
    "STEEL_DENSITY",
]

#: Rail models a track can use.
RAIL_MODELS = ("euler", "timoshenko")
#: Young's modulus of rail steel ``E`` [Pa].
STEEL_YOUNG_MODULUS = 210e9
#: Density of rail steel ``rho`` [kg/m^3] (the EN 13674-1 profile masses use 7850).
STEEL_DENSITY = 7850.0


@dataclass(frozen=True)
class RailModes:
    """Mass-normalised modes of a pinned-pinned rail.

    Mode ``n`` has the vertical displacement shape
    ``Y_n(x) = shape_amplitude[n] * sin(wavenumber_index[n] * pi * x / length)``, modal
    mass 1 and modal stiffness ``angular_frequency[n] ** 2``.

    Attributes
    ----------
    wavenumber_index : ndarray of int, shape (n_modes,)
        Half-wave count ``k >= 1`` of each mode's sine [-].
    shape_amplitude : ndarray, shape (n_modes,)
        Amplitude of the displacement shape [1/sqrt(kg)].
    angular_frequency : ndarray, shape (n_modes,)
        Undamped natural circular frequency ``omega_n`` [rad/s].
    length : float
        Rail length ``l`` between the pinned ends [m].
    """

    wavenumber_index: np.ndarray
    shape_amplitude: np.ndarray
    angular_frequency: np.ndarray
    length: float

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return len(self.wavenumber_index)

    @property
    def modal_stiffness(self) -> np.ndarray:
        """``omega_n^2`` [1/s^2]."""
        return self.angular_frequency ** 2

    def shapes(self, x) -> np.ndarray:
        """Mode shapes at positions ``x`` [m]: array of shape (len(x), n_modes) [1/sqrt(kg)]."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        return self.shape_amplitude * np.sin(
            np.outer(x, self.wavenumber_index) * np.pi / self.length)


def euler_modes(bending_stiffness: float, mass_per_length: float, length: float,
                n_modes: int) -> RailModes:
    """The first ``n_modes`` modes of a pinned-pinned Euler–Bernoulli rail.

    Parameters
    ----------
    bending_stiffness : float
        ``EI`` [N m^2].
    mass_per_length : float
        ``m_r`` [kg/m].
    length : float
        ``l`` [m].
    n_modes : int
        ``K`` [-].

    Returns
    -------
    RailModes
        ``Y_k = sqrt(2 / (m_r l)) sin(k pi x / l)``, ``omega_k^2 = EI/m_r (k pi / l)^4``
        (eq. 8 and 17 of the paper; eq. 10 prints the square by mistake).
    """
    k = np.arange(1, n_modes + 1)
    amp = np.full(n_modes, np.sqrt(2.0 / (mass_per_length * length)))
    omega = np.sqrt(bending_stiffness / mass_per_length) * (k * np.pi / length) ** 2
    return RailModes(k, amp, omega, float(length))


def timoshenko_frequencies(bending_stiffness, mass_per_length, wavenumber, *, shear_stiffness,
                           rotary_inertia):
    """Both natural circular frequencies of a Timoshenko beam for a sine of given wavenumber.

    For ``w = W sin(kappa x)``, ``psi = Psi cos(kappa x)`` the beam equations
    ``m_r w'' .. = kGA (w'' - psi')`` and ``rho I psi'' .. = EI psi'' + kGA (w' - psi)`` give the
    frequency equation (a quadratic in ``omega^2``)

    ``rho I m_r / (kGA) omega^4 - (m_r + rho I kappa^2 + m_r EI kappa^2 / (kGA)) omega^2
    + EI kappa^4 = 0``.

    Parameters
    ----------
    bending_stiffness : float
        ``EI`` [N m^2].
    mass_per_length : float
        ``m_r = rho A`` [kg/m].
    wavenumber : array_like
        ``kappa = k pi / l`` [rad/m].
    shear_stiffness : float
        ``kGA``: shear coefficient times shear modulus times cross-section area [N].
    rotary_inertia : float
        ``rho I``: rotary inertia per unit length [kg m].

    Returns
    -------
    omega_bending, omega_shear : ndarray
        The lower (bending) and upper (shear) branch [rad/s]; the upper branch starts at
        ``sqrt(kGA / (rho I))`` for ``kappa -> 0``.

    References
    ----------
    Han S.M., Benaroya H., Wei T. (1999), Dynamics of transversely vibrating beams using four
    engineering theories, J. Sound Vib. 225(5), 935–988.
    """
    kap = np.asarray(wavenumber, dtype=float)
    ei, m, ks, ri = (float(bending_stiffness), float(mass_per_length), float(shear_stiffness),
                     float(rotary_inertia))
    a = ri * m / ks
    b = m + ri * kap**2 + m * ei * kap**2 / ks
    c = ei * kap**4
    disc = np.sqrt(b * b - 4.0 * a * c)
    # Lower root in the cancellation-free form 2c / (b + disc); upper root (b + disc) / 2a.
    low = 2.0 * c / (b + disc)
    high = (b + disc) / (2.0 * a)
    return np.sqrt(low), np.sqrt(high)


def timoshenko_modes(bending_stiffness: float, mass_per_length: float, length: float,
                     n_modes: int, *, shear_stiffness: float, rotary_inertia: float,
                     branches: int = 1) -> RailModes:
    """Modes of a pinned-pinned Timoshenko rail (shear deformation and rotary inertia).

    The simply supported Timoshenko beam has the same sine displacement shapes as the Euler
    beam, ``w = W sin(k pi x / l)`` with the cross-section rotation ``psi = Psi cos(k pi x / l)``,
    and two natural frequencies per wavenumber (:func:`timoshenko_frequencies`). Each mode is
    normalised to unit modal mass, ``(l/2) (m_r W^2 + rho I Psi^2) = 1``; ``shape_amplitude`` is
    its displacement amplitude ``W``, which is what a vertical point force works on, so the
    modes plug into the same modal equations as the Euler rail's.

    With ``branches=1`` (the default, what :func:`rail_modes` uses) only the bending branch is
    returned, one mode per wavenumber as for the Euler rail, so a track has the same number of
    degrees of freedom with either rail. The shear branch starts at the cut-off
    ``sqrt(kGA / (rho I)) / (2 pi)`` (about 5 kHz for a 60E1 rail), above what the time domain
    resolves (its Nyquist frequency at ``dt = 1e-4 s`` is 5 kHz), and its modes are mostly
    cross-section rotation: for the 60E1 rail they add well under 1 % to the static flexibility
    at the pinned-pinned wavenumber.

    Parameters
    ----------
    bending_stiffness, mass_per_length, length : float
        ``EI`` [N m^2], ``m_r`` [kg/m] and ``l`` [m], as for :func:`euler_modes`.
    n_modes : int
        Number of wavenumbers ``K`` (``k = 1..K``) [-].
    shear_stiffness : float
        ``kGA`` [N].
    rotary_inertia : float
        ``rho I = m_r I / A`` [kg m].
    branches : {1, 2}, optional
        1: the bending branch only; 2: both branches, ordered by wavenumber, bending first.

    Returns
    -------
    RailModes
    """
    if branches not in (1, 2):
        raise ValueError(f"branches must be 1 or 2, got {branches!r}")
    k = np.arange(1, n_modes + 1)
    kap = k * np.pi / length
    ks, ri, m = float(shear_stiffness), float(rotary_inertia), float(mass_per_length)
    omegas = timoshenko_frequencies(bending_stiffness, m, kap, shear_stiffness=ks,
                                    rotary_inertia=ri)
    idx, amp, om = [], [], []
    for omega in omegas[:branches]:
        # Rotation per unit displacement from the first beam equation:
        # (kGA kappa^2 - m_r omega^2) W = kGA kappa Psi.
        ratio = (ks * kap**2 - m * omega**2) / (ks * kap)
        idx.append(k)
        amp.append(np.sqrt(2.0 / (length * (m + ri * ratio**2))))
        om.append(omega)
    order = np.argsort(np.concatenate(idx) * 2 + np.repeat(np.arange(branches), n_modes),
                       kind="stable")
    return RailModes(np.concatenate(idx)[order], np.concatenate(amp)[order],
                     np.concatenate(om)[order], float(length))


def rail_modes(track, n_modes: int | None = None) -> RailModes:
    """The modes of a track's rail, for its ``rail_model`` (``"euler"`` or ``"timoshenko"``).

    Parameters
    ----------
    track : Track
        The track; its rail fields give ``EI``, ``m_r``, ``l`` and, for the Timoshenko rail,
        ``kGA`` (:attr:`~railviz.track.Track.rail_shear_stiffness`) and ``rho I``
        (:attr:`~railviz.track.Track.rail_rotary_inertia`).
    n_modes : int, optional
        Number of modes ``K``; default ``track.n_modes``.

    Returns
    -------
    RailModes
        ``K`` modes, one per wavenumber ``k = 1..K`` (the bending branch for a Timoshenko rail;
        see :func:`timoshenko_modes`).
    """
    n = track.n_modes if n_modes is None else int(n_modes)
    if n < 1:
        raise ValueError(f"n_modes must be an integer >= 1, got {n_modes!r}")
    if track.rail_model == "euler":
        return euler_modes(track.rail_bending_stiffness, track.rail_mass, track.length, n)
    if track.rail_model == "timoshenko":
        return timoshenko_modes(track.rail_bending_stiffness, track.rail_mass, track.length, n,
                                shear_stiffness=track.rail_shear_stiffness,
                                rotary_inertia=track.rail_rotary_inertia)
    raise ValueError(f"rail_model must be one of {RAIL_MODELS}, got {track.rail_model!r}")


@dataclass(frozen=True)
class RailSection:
    """A standard rail profile: what a track needs to know of its rail.

    Parameters
    ----------
    name : str
        Profile designation, e.g. ``"60E1"``.
    mass_per_length : float
        ``m_r`` [kg/m].
    area : float
        Cross-section area ``A`` [m^2].
    second_moment : float
        Second moment of area about the horizontal axis ``I`` [m^4] (vertical bending).
    young_modulus : float, optional
        ``E`` [Pa].
    shear_modulus : float, optional
        ``G`` [Pa].
    shear_coefficient : float, optional
        Timoshenko shear coefficient ``k`` of the section in vertical bending [-].
    head_radius : float, optional
        Transverse radius of the rail head ``R_t`` [m].
    source : str, optional
        Where the values come from.
    """

    name: str
    mass_per_length: float
    area: float
    second_moment: float
    young_modulus: float = STEEL_YOUNG_MODULUS
    shear_modulus: float = STEEL_YOUNG_MODULUS / 2.6
    shear_coefficient: float = 0.4
    head_radius: float = 0.3
    source: str = field(default="", compare=False)

    @property
    def bending_stiffness(self) -> float:
        """``EI`` [N m^2]."""
        return self.young_modulus * self.second_moment

    def track_fields(self) -> dict:
        """The :class:`~railviz.track.Track` fields this rail sets, for ``track.replace(**...)``."""
        return {
            "rail_bending_stiffness": self.bending_stiffness,
            "rail_mass": self.mass_per_length,
            "rail_area": self.area,
            "rail_second_moment": self.second_moment,
            "rail_shear_modulus": self.shear_modulus,
            "rail_shear_coefficient": self.shear_coefficient,
            "rail_head_radius": self.head_radius,
        }
