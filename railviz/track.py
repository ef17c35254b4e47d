"""Track model: a discretely supported rail on three elastic layers (paper, section 2.2).

The rail is an Euler–Bernoulli beam (``rail_model="euler"``, the paper's) or a Timoshenko beam
(``rail_model="timoshenko"``: shear deformation and rotary inertia) of length ``l``, simply
supported at its ends and expanded in ``K`` mass-normalised sine modes (eq. 8; see
:mod:`railviz.rail`). Under
each of the ``N`` sleepers: a rail pad (``K_p, C_p``), the sleeper mass ``M_s``, the ballast
(``K_b, C_b``) and ballast mass ``M_b`` with shear springs and dampers to its neighbours
(``K_w, C_w``), and the subgrade (``K_f, C_f``) on a rigid base. The track has ``K + 2N``
degrees of freedom (``K + N`` for a two-layer track without ballast masses).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from railviz._validation import (
    MAX_MODES,
    MAX_TRACK_LENGTH,
    check_in_range,
    check_integer,
    check_positive,
)
from railviz.parameters import check_fields, quantity
from railviz.rail import RAIL_MODELS, STEEL_DENSITY, STEEL_YOUNG_MODULUS

__all__ = ["Track", "hertz_constant", "STEEL_SHEAR_MODULUS", "STEEL_POISSON_RATIO"]

#: Shear modulus of rail and wheel steel, ``E / (2 (1 + nu))`` with E = 210 GPa [Pa].
STEEL_SHEAR_MODULUS = 210e9 / (2.0 * 1.3)
#: Poisson's ratio of rail and wheel steel [-].
STEEL_POISSON_RATIO = 0.3


def hertz_constant(
    wheel_radius: float,
    rail_head_radius: float,
    *,
    shear_modulus: float = STEEL_SHEAR_MODULUS,
    poisson_ratio: float = STEEL_POISSON_RATIO,
    wheel_profile_radius: float = math.inf,
) -> float:
    """Hertz contact constant ``C_H`` of the wheel–rail contact [N/m^1.5] (eqs. 25–26).

    ``C_H = 4 G sqrt(R_e) / (3 (1 - nu))`` with the equivalent radius
    ``R_e = sqrt(r rho_w R_t / (rho_w - r))``, which for a cylindrical wheel profile
    (``rho_w`` infinite) is ``sqrt(r R_t)``.

    Parameters
    ----------
    wheel_radius : float
        Wheel rolling radius ``r`` [m].
    rail_head_radius : float
        Transverse radius of the rail head ``R_t`` [m] (0.3 m for UIC60 and 50 E5 rails).
    shear_modulus : float, optional
        Shear modulus of the steel ``G`` [Pa].
    poisson_ratio : float, optional
        Poisson's ratio ``nu`` [-].
    wheel_profile_radius : float, optional
        Transverse radius of the wheel profile ``rho_w`` [m]; infinite for a cylindrical profile.

    Returns
    -------
    float
        ``C_H`` [N/m^1.5]; about 1e11 for typical wheels and rails.

    References
    ----------
    Sun Y.Q., Dhanasekar M. (2002), A dynamic model for the vertical interaction of the rail
    track and wagon system, Int. J. Solids Struct. 39, 1337–1359.
    """
    r = check_positive("wheel_radius", wheel_radius, "m")
    rt = check_positive("rail_head_radius", rail_head_radius, "m")
    g = check_positive("shear_modulus", shear_modulus, "Pa")
    nu = check_in_range("poisson_ratio", poisson_ratio, 0.0, 0.5, "-", high_inclusive=False)
    if isinstance(wheel_profile_radius, (int, float)) and math.isinf(wheel_profile_radius) \
            and wheel_profile_radius > 0:
        rho = math.inf
    else:
        rho = check_positive("wheel_profile_radius", wheel_profile_radius, "m")
    if math.isinf(rho):
        re = math.sqrt(r * rt)
    else:
        if rho <= r:
            raise ValueError(
                f"wheel_profile_radius must be > wheel_radius ({r!r} m) [m], got {rho!r}"
            )
        re = math.sqrt(r * rho * rt / (rho - r))
    return 4.0 * g * math.sqrt(re) / (3.0 * (1.0 - nu))


@dataclass(frozen=True)
class Track:
    """A ballasted track section: modal rail on discrete supports with three elastic layers.

    Per-sleeper values are for the modelled rail's share of one sleeper support.

    Parameters
    ----------
    name : str
        Label used in summaries and tables.
    rail_bending_stiffness : float
        Rail bending stiffness ``EI`` [N m^2].
    rail_mass : float
        Rail mass per unit length ``m_r`` [kg/m].
    length : float
        Length of the modelled rail ``l`` [m], simply supported at both ends.
    sleeper_spacing : float
        Sleeper spacing ``l_s`` [m].
    rail_pad_stiffness : float
        Rail pad (fastener) stiffness ``K_p`` [N/m].
    rail_pad_damping : float
        Rail pad damping ``C_p`` [N s/m].
    sleeper_mass : float
        Sleeper mass ``M_s`` [kg].
    ballast_stiffness : float
        Ballast stiffness under one sleeper ``K_b`` [N/m]. In a two-layer track
        (``ballast_mass=None``) this is the single support layer under the sleeper.
    ballast_damping : float
        Ballast damping ``C_b`` [N s/m].
    ballast_mass : float or None
        Vibrating ballast mass under one sleeper ``M_b`` [kg]; ``None`` for a two-layer track
        (pad, sleeper, one support layer ``K_b, C_b`` on a rigid base): the shear and subgrade
        parameters are then unused and must be zero.
    ballast_shear_stiffness : float
        Shear stiffness between neighbouring ballast masses ``K_w`` [N/m] (may be zero).
    ballast_shear_damping : float
        Shear damping between neighbouring ballast masses ``C_w`` [N s/m] (may be zero).
    subgrade_stiffness : float
        Subgrade stiffness under one ballast mass ``K_f`` [N/m].
    subgrade_damping : float
        Subgrade damping ``C_f`` [N s/m].
    sleeper_count : int, optional
        Number of sleepers ``N``. The default, all that fit from ``first_sleeper`` on
        (``floor((l - first_sleeper) / l_s) + 1``), puts sleepers at
        ``x = 0, l_s, ..., l`` as in the paper's validation case (100 sleepers on 64.35 m).
    first_sleeper : float, optional
        Position of the first sleeper [m]; default 0 (at the rail's end).
    mode_count : int, optional
        Number of rail modes ``K``; default ``round(2 l / l_s)`` (200 for the validation
        case), the paper's rule of a shortest modal half-wavelength near the sleeper spacing.
    rail_head_radius : float, optional
        Transverse radius of the rail head ``R_t`` [m], for the Hertz constant (eq. 26).
    hertz_constant : float or None, optional
        Hertz contact constant ``C_H`` [N/m^1.5]; ``None`` computes it from the wheel radius and
        ``rail_head_radius`` with eq. 25–26 (:func:`hertz_constant`).
    rail_model : {"euler", "timoshenko"}, optional
        Beam theory of the rail: Euler–Bernoulli (the paper's, default) or Timoshenko (shear
        deformation and rotary inertia, which lower the rail's frequencies above ~500 Hz).
    rail_shear_modulus : float, optional
        Shear modulus of the rail steel ``G`` [Pa] (Timoshenko rail).
    rail_shear_coefficient : float, optional
        Timoshenko shear coefficient of the rail section ``k`` [-], in (0, 1]; about 0.4 for
        flat-bottom rails in vertical bending.
    rail_area : float or None, optional
        Cross-section area of the rail ``A`` [m^2]; ``None``: ``m_r / 7850 kg/m^3``.
    rail_second_moment : float or None, optional
        Second moment of area of the rail ``I`` [m^4] (vertical bending); ``None``:
        ``EI / 210 GPa``. ``I`` enters only through the rotary inertia ``rho I = m_r I / A``;
        the bending stiffness is always ``rail_bending_stiffness``.
    source : str, optional
        Where the values come from.
    """

    name: str
    rail_bending_stiffness: float = quantity("N m^2", "EI", "rail bending stiffness", low=0.0,
                                             low_inclusive=False)
    rail_mass: float = quantity("kg/m", "m_r", "rail mass per metre", low=0.0, low_inclusive=False)
    # The modal rail's dense matrices grow as l^2: the limit keeps a request within memory.
    length: float = quantity("m", "l", "track length", low=0.0, high=MAX_TRACK_LENGTH,
                             low_inclusive=False)
    sleeper_spacing: float = quantity("m", "l_s", "sleeper spacing", low=0.0, low_inclusive=False)
    rail_pad_stiffness: float = quantity("N/m", "K_p", "rail pad stiffness", low=0.0,
                                         low_inclusive=False)
    rail_pad_damping: float = quantity("N s/m", "C_p", "rail pad damping", low=0.0)
    sleeper_mass: float = quantity("kg", "M_s", "sleeper mass", low=0.0, low_inclusive=False)
    ballast_stiffness: float = quantity("N/m", "K_b", "ballast stiffness", low=0.0,
                                        low_inclusive=False)
    ballast_damping: float = quantity("N s/m", "C_b", "ballast damping", low=0.0)
    ballast_mass: float | None = quantity("kg", "M_b", "ballast mass", low=0.0,
                                          low_inclusive=False, optional=True)
    ballast_shear_stiffness: float = quantity("N/m", "K_w", "ballast shear stiffness", low=0.0)
    ballast_shear_damping: float = quantity("N s/m", "C_w", "ballast shear damping", low=0.0)
    subgrade_stiffness: float = quantity("N/m", "K_f", "subgrade stiffness", low=0.0)
    subgrade_damping: float = quantity("N s/m", "C_f", "subgrade damping", low=0.0)
    # The upper limits of these two depend on length and spacing: checked in __post_init__.
    sleeper_count: int | None = quantity("-", "N", "sleepers", low=3, integer=True,
                                         optional=True, default=None)
    first_sleeper: float = quantity("m", "", "first sleeper position", low=0.0, default=0.0)
    mode_count: int | None = quantity("-", "K", "rail modes", low=1, high=MAX_MODES,
                                      integer=True, optional=True, default=None)
    rail_head_radius: float = quantity("m", "R_t", "rail head radius", low=0.0,
                                       low_inclusive=False, default=0.3)
    # Outside this range a given C_H is a unit mistake (N/mm^1.5, kN/m^1.5), not a contact.
    hertz_constant: float | None = quantity("N/m^1.5", "C_H", "Hertz constant", low=1e8,
                                            high=1e13, optional=True, default=None)
    rail_model: str = "euler"
    rail_shear_modulus: float = quantity("Pa", "G", "rail shear modulus", low=0.0,
                                         low_inclusive=False, default=STEEL_SHEAR_MODULUS)
    rail_shear_coefficient: float = quantity("-", "k", "rail shear coefficient", low=0.0,
                                             high=1.0, low_inclusive=False, default=0.4)
    rail_area: float | None = quantity("m^2", "A", "rail cross-section area", low=0.0,
                                       low_inclusive=False, optional=True, default=None)
    rail_second_moment: float | None = quantity("m^4", "I", "rail second moment of area",
                                                low=0.0, low_inclusive=False, optional=True,
                                                default=None)
    source: str = field(default="", compare=False)

    def __post_init__(self):
        check_fields(self)
        if self.ballast_mass is None:
            for name in ("ballast_shear_stiffness", "ballast_shear_damping",
                         "subgrade_stiffness", "subgrade_damping"):
                if getattr(self, name) != 0.0:
                    raise ValueError(
                        f"{name} must be 0 for a two-layer track (ballast_mass=None), "
                        f"got {getattr(self, name)!r}"
                    )
        else:
            check_positive("subgrade_stiffness", self.subgrade_stiffness, "N/m")
        if self.sleeper_spacing > self.length / 2:
            raise ValueError(
                f"sleeper_spacing must be <= length / 2 = {self.length / 2:g} m [m], "
                f"got {self.sleeper_spacing!r}"
            )
        check_in_range("first_sleeper", self.first_sleeper, 0.0, self.sleeper_spacing, "m")
        if self.sleeper_count is not None:
            check_integer("sleeper_count", self.sleeper_count, 3, self._max_sleepers)
        self._check_rail_section()

    def _check_rail_section(self):
        if self.rail_model not in RAIL_MODELS:
            raise ValueError(
                f"rail_model must be one of {', '.join(repr(m) for m in RAIL_MODELS)}, "
                f"got {self.rail_model!r}"
            )
        area, second = self.rail_section
        # A section is steel: its implied density and Young's modulus must be those of a solid.
        density = self.rail_mass / area
        if not 1000.0 <= density <= 30000.0:
            raise ValueError(
                f"rail_area must give a density rail_mass / rail_area in [1000, 30000] kg/m^3 "
                f"[m^2], got {area!r} (density {density:.4g} kg/m^3)"
            )
        young = self.rail_bending_stiffness / second
        if not 1e9 <= young <= 1e13:
            raise ValueError(
                f"rail_second_moment must give a Young's modulus rail_bending_stiffness / "
                f"rail_second_moment in [1e9, 1e13] Pa [m^4], got {second!r} "
                f"(E = {young:.4g} Pa)"
            )

    @property
    def rail_section(self) -> tuple[float, float]:
        """Cross-section area ``A`` [m^2] and second moment of area ``I`` [m^4] of the rail.

        ``rail_area`` and ``rail_second_moment`` when given; otherwise ``m_r / 7850 kg/m^3``
        and ``EI / 210 GPa``.
        """
        area = self.rail_area if self.rail_area is not None else self.rail_mass / STEEL_DENSITY
        second = (self.rail_second_moment if self.rail_second_moment is not None
                  else self.rail_bending_stiffness / STEEL_YOUNG_MODULUS)
        return area, second

    @property
    def rail_shear_stiffness(self) -> float:
        """Shear stiffness of the rail section ``k G A`` [N] (Timoshenko rail)."""
        return self.rail_shear_coefficient * self.rail_shear_modulus * self.rail_section[0]

    @property
    def rail_rotary_inertia(self) -> float:
        """Rotary inertia of the rail per unit length ``rho I = m_r I / A`` [kg m]."""
        area, second = self.rail_section
        return self.rail_mass * second / area

    @property
    def _max_sleepers(self) -> int:
        return int(math.floor((self.length - self.first_sleeper) / self.sleeper_spacing + 1e-9)) + 1

    @property
    def n_sleepers(self) -> int:
        """Number of sleepers ``N``: ``sleeper_count``, or all that fit from ``first_sleeper`` on."""
        return self.sleeper_count if self.sleeper_count is not None else self._max_sleepers

    @property
    def n_modes(self) -> int:
        """Number of rail modes ``K``: ``mode_count``, or ``round(2 l / l_s)``."""
        if self.mode_count is not None:
            return self.mode_count
        return max(1, int(round(2.0 * self.length / self.sleeper_spacing)))

    @property
    def two_layer(self) -> bool:
        """True for a track without ballast masses (pad and one support layer)."""
        return self.ballast_mass is None

    @property
    def sleeper_positions(self) -> np.ndarray:
        """Sleeper positions along the rail [m], shape (N,)."""
        return self.first_sleeper + self.sleeper_spacing * np.arange(self.n_sleepers)

    @property
    def n_dof(self) -> int:
        """Track degrees of freedom: ``K + 2N`` (``K + N`` for a two-layer track)."""
        layers = 1 if self.two_layer else 2
        return self.n_modes + layers * self.n_sleepers

    @property
    def central_sleeper(self) -> int:
        """Index of the sleeper nearest mid-length (the first of two equally near)."""
        return int(np.argmin(np.abs(self.sleeper_positions - 0.5 * self.length) + 1e-12 *
                             np.arange(self.n_sleepers)))

    def contact_constant(self, wheel_radius: float) -> float:
        """Hertz constant ``C_H`` for a wheel of the given radius [N/m^1.5]."""
        if self.hertz_constant is not None:
            return self.hertz_constant
        return hertz_constant(wheel_radius, self.rail_head_radius)

    def replace(self, **changes) -> "Track":
        """Return a copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)
