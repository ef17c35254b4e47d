"""Isolated and periodic defects: dipped joint, wheel flat, rail corrugation."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from railviz._validation import (
    check_finite,
    check_in_range,
    check_integer,
    check_nonnegative,
    check_positive,
)

from .base import TWO_PI, Irregularity, evaluation_points, fmt_length

__all__ = ["DIP_MAX_SLOPE", "DippedJoint", "WheelFlat", "Corrugation"]

#: Largest slope pi * depth / length allowed for a dipped joint [rad]: the vertical contact
#: model assumes small slopes, and the bound catches millimetres given as metres.
DIP_MAX_SLOPE = 0.2


def _check_slope(depth: float, wavelength: float, name: str, what: str) -> None:
    """Refuse a cosine shape steeper than :data:`DIP_MAX_SLOPE`: ``pi depth / wavelength``.

    ``name`` is the parameter that plays the wavelength, ``what`` the defect in words.
    """
    if math.pi * depth / wavelength > DIP_MAX_SLOPE:
        raise ValueError(
            f"depth must be <= {DIP_MAX_SLOPE * wavelength / math.pi:.4g} [m] for {what} "
            f"(largest slope pi*depth/{name} <= {DIP_MAX_SLOPE}), got {depth!r}"
        )


@dataclass(frozen=True)
class DippedJoint(Irregularity):
    r"""Isolated cosine dip of the rail (dipped joint, weld or local settlement).

    .. math::

        z_0(x) = \frac{d}{2}\left(1 - \cos\frac{2\pi (x - x_0)}{L}\right)
        \quad \text{for } |x - x_p| < L/2, \qquad x_0 = x_p - L/2,

    and zero elsewhere; the deepest point (``z0 = d``, downward) is at ``x_p``. Seen by every
    wheel at its own position.

    Parameters
    ----------
    depth : float
        Depth ``d`` [m], > 0 (positive downward).
    length : float
        Length ``L`` of the dip [m], > 0.
    position : float
        Centre ``x_p`` of the dip along the track [m].

    Notes
    -----
    The largest slope is :math:`\pi d / L`; it must not exceed :data:`DIP_MAX_SLOPE`
    (0.2 rad): the contact model assumes small slopes, and the bound catches millimetres
    given as metres.

    References
    ----------
    .. [1] Zhai, W. (2009), Vehicle-track coupled dynamics (cosine-shaped local defects).
    .. [2] Jenkins, H.H. et al. (1974), "The effect of track and vehicle parameters on
       wheel/rail vertical dynamic forces", Railway Engineering Journal 3(1), 2-16.
    """

    depth: float
    length: float
    position: float

    kind: ClassVar[str] = "dipped_joint"

    def __post_init__(self):
        depth = check_positive("depth", self.depth, "m")
        length = check_positive("length", self.length, "m")
        position = check_finite("position", self.position, "m")
        _check_slope(depth, length, "length", f"a dip {length!r} m long")
        object.__setattr__(self, "depth", depth)
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "position", position)

    def deviation(self, position, travelled, wheel_index) -> np.ndarray:
        """``Z0`` [m] at ``position``: the cosine dip, zero outside it."""
        pos, _, _ = evaluation_points(position, travelled, wheel_index)
        start = self.position - 0.5 * self.length
        inside = np.abs(pos - self.position) < 0.5 * self.length
        shape = 0.5 * self.depth * (1.0 - np.cos(TWO_PI * (pos - start) / self.length))
        return np.where(inside, shape, 0.0)

    @property
    def shortest_wavelength(self) -> float:
        """The dip's length ``L`` [m]: one cosine wave of that wavelength."""
        return self.length

    def describe(self) -> str:
        return (
            f"dipped joint {fmt_length(self.depth)} deep, {fmt_length(self.length)} long "
            f"at {self.position:g} m"
        )


@dataclass(frozen=True)
class WheelFlat(Irregularity):
    r"""Rounded flat on one wheel, hitting the rail once per wheel revolution.

    With :math:`s = (\text{travelled} - \text{phase}) \bmod 2\pi r`,

    .. math::

        z_0 = \frac{d}{2}\left(1 - \cos\frac{2\pi s}{L}\right) \quad (0 \le s < L),
        \qquad z_0 = 0 \text{ otherwise.}

    Only the wheel with global index ``wheel`` sees it; it depends on the distance that wheel
    has rolled (``travelled``), not on where it is on the track.

    Parameters
    ----------
    depth : float
        Depth ``d`` of the flat [m], > 0 (positive downward: the wheel drops).
    length : float
        Length ``L`` of the rounded flat along the running surface [m], > 0, shorter than
        the wheel circumference.
    wheel : int
        Global wheel index (0-based, vehicle by vehicle, front wheel first).
    wheel_radius : float or None
        Rolling radius ``r`` [m], 0.1 to 1.5. ``None`` (default) takes the radius of the wheel
        it sits on when the flat is used in :func:`railviz.simulate`; the depth limit below is
        then checked there.
    phase : float
        Distance travelled before the flat first hits the rail [m], in [0, 2 pi r).

    Notes
    -----
    Depth and length must be consistent, ``d <= L^2 / (16 r)``:

    - a fresh (sharp-edged) flat is a chord of the wheel; its depth is the sagitta,
      exactly ``d = L0^2 / (8 r)`` to leading order, for a chord of length ``L0``;
    - wear rounds the edges and lengthens the flat at about the same depth. railviz accepts a
      rounded flat as deep as the fresh flat of length ``L / sqrt(2)``, i.e.
      ``L^2 / (16 r)``, the rounded-flat relation quoted in the wheel-flat literature (e.g.
      [1]; not re-checked against the source here); a much deeper haversine would be sharper
      than any flat of that length can be.
    - Strict convexity of the worn wheel surface would require ``d <= L^2 / (2 pi^2 r)``
      (19.7 in place of 16); between the two the centre of the haversine is slightly sharper
      than the wheel's own curvature. The point-contact model follows it; a real contact
      patch (~10 mm long) bridges such a small concavity. Accepted, not flagged.

    Example: a 1 mm deep rounded flat on a 0.46 m wheel must be at least
    ``sqrt(16 * 0.46 * 0.001)`` = 86 mm long.

    References
    ----------
    .. [1] Wu, T.X., Thompson, D.J. (2002), "A hybrid model for the noise generation due to
       railway wheel flats", J. Sound Vib. 251(1), 115-139.
    .. [2] Baeza, L., Roda, A., Nielsen, J.C.O. (2006), "Railway vehicle/track interaction
       analysis using a modal substructuring approach", J. Sound Vib. 293, 112-124.
    """

    depth: float
    length: float
    wheel: int = 0
    wheel_radius: float | None = None
    phase: float = 0.0

    kind: ClassVar[str] = "wheel_flat"
    # Studies store a flat without its radius (it is the vehicle's); keep that form unchanged.
    _omit_if_default: ClassVar[tuple] = ("wheel_radius",)

    def __post_init__(self):
        if self.wheel_radius is None:
            # Checked again, with the radius, once simulate() fills it in.
            for attr, value in (
                ("length", check_positive("length", self.length, "m")),
                ("depth", check_positive("depth", self.depth, "m")),
                ("wheel", check_integer("wheel", self.wheel, low=0)),
                ("phase", check_nonnegative("phase", self.phase, "m")),
            ):
                object.__setattr__(self, attr, value)
            return
        radius = check_in_range("wheel_radius", self.wheel_radius, 0.1, 1.5, "m")
        circumference = TWO_PI * radius
        length = check_in_range(
            "length", self.length, 0.0, circumference, "m",
            low_inclusive=False, high_inclusive=False,
        )
        depth = check_positive("depth", self.depth, "m")
        limit = length**2 / (16.0 * radius)
        if depth > limit * (1.0 + 1e-12):
            raise ValueError(
                f"depth must be <= length^2/(16 wheel_radius) = {limit:.4g} [m] for a flat "
                f"{length!r} m long on a wheel of radius {radius!r} m, got {self.depth!r} "
                f"(a flat this deep must be at least {math.sqrt(16.0 * radius * depth):.4g} m "
                "long)"
            )
        wheel = check_integer("wheel", self.wheel, low=0)
        phase = check_in_range(
            "phase", self.phase, 0.0, circumference, "m", high_inclusive=False
        )
        for attr, value in (
            ("depth", depth),
            ("length", length),
            ("wheel", wheel),
            ("wheel_radius", radius),
            ("phase", phase),
        ):
            object.__setattr__(self, attr, value)

    @property
    def circumference(self) -> float:
        """Rolling circumference :math:`2\\pi r` [m]: the distance between two impacts."""
        return TWO_PI * self._radius()

    def _radius(self) -> float:
        if self.wheel_radius is None:
            raise ValueError(
                "wheel_radius of the wheel flat is not set: give it, or use the flat in "
                "railviz.simulate(), which takes it from the vehicle"
            )
        return self.wheel_radius

    def with_wheel_radius(self, wheel_radius: float) -> "WheelFlat":
        """The same flat on a wheel of the given rolling radius [m] (validated again)."""
        return dataclasses.replace(self, wheel_radius=wheel_radius)

    @property
    def shortest_wavelength(self) -> float:
        """The flat's length ``L`` [m]: one cosine wave of that wavelength per impact."""
        return self.length

    @staticmethod
    def max_depth(length: float, wheel_radius: float = 0.46) -> float:
        """Deepest rounded flat railviz accepts for a length [m]: ``length^2 / (16 r)`` [m]."""
        length = check_positive("length", length, "m")
        radius = check_positive("wheel_radius", wheel_radius, "m")
        return length**2 / (16.0 * radius)

    def deviation(self, position, travelled, wheel_index) -> np.ndarray:
        """``Z0`` [m] for ``wheel_index == wheel`` (from ``travelled``); zeros otherwise."""
        pos, trav, wheel = evaluation_points(position, travelled, wheel_index)
        if wheel != self.wheel:
            return np.zeros(pos.shape)
        self._radius()
        s = np.mod(trav - self.phase, self.circumference)
        shape = 0.5 * self.depth * (1.0 - np.cos(TWO_PI * s / self.length))
        return np.where(s < self.length, shape, 0.0)

    def describe(self) -> str:
        return (
            f"wheel flat {fmt_length(self.depth)} deep, {fmt_length(self.length)} long on "
            f"wheel {self.wheel} (radius "
            + ("of the vehicle's wheel" if self.wheel_radius is None
               else f"{self.wheel_radius:g} m") + ")"
        )




@dataclass(frozen=True)
class Corrugation(Irregularity):
    r"""Rail corrugation: a periodic wear pattern of one wavelength, along the whole rail or
    over a stretch of it.

    .. math::

        z_0(x) = \frac{d}{2}\left(1 - \cos\frac{2\pi (x - x_0)}{\lambda}\right)

    The crests are at the nominal rail level and the troughs ``d`` deep (positive downward:
    worn material), so ``d`` is the peak-to-trough depth. Periodic (``length=None``): along the
    whole track, with a crest at ``x_0 = position`` (default 0). Isolated: over the stretch of
    ``n = round(length / wavelength)`` whole wavelengths centred on ``position``, zero
    elsewhere; value and slope are continuous at both ends. Seen by every wheel at its own
    position.

    Parameters
    ----------
    wavelength : float
        Corrugation wavelength :math:`\lambda` [m], > 0 (typically 0.02-0.3 m).
    depth : float
        Peak-to-trough depth ``d`` [m], > 0 (typically 0.01-0.2 mm).
    length : float or None
        Length of the corrugated stretch [m], at least ``wavelength / 2``; rounded to whole
        wavelengths (:attr:`extent`). ``None`` (default): periodic along the whole track.
    position : float or None
        Centre of the corrugated stretch [m] (required with ``length``); for periodic
        corrugation the position of a crest (default 0).

    Notes
    -----
    The largest slope :math:`\pi d / \lambda` must not exceed :data:`DIP_MAX_SLOPE`
    (0.2 rad), which also catches millimetres given as metres.

    References
    ----------
    .. [1] Grassie, S.L., Kalousek, J. (1993), "Rail corrugation: characteristics, causes and
       treatments", Proc. IMechE Part F 207, 57-68.
    """

    wavelength: float
    depth: float
    length: float | None = None
    position: float | None = None

    kind: ClassVar[str] = "corrugation"
    _omit_if_default: ClassVar[tuple] = ("length", "position")

    def __post_init__(self):
        wavelength = check_positive("wavelength", self.wavelength, "m")
        depth = check_positive("depth", self.depth, "m")
        _check_slope(depth, wavelength, "wavelength",
                     f"corrugation of wavelength {wavelength!r} m")
        length, position = self.length, self.position
        if length is not None:
            length = check_positive("length", length, "m")
            if length < 0.5 * wavelength:
                raise ValueError(f"length must be >= wavelength / 2 = {0.5 * wavelength:g} [m] "
                                 f"(at least one whole wave), got {self.length!r}")
            if position is None:
                raise ValueError("position of the corrugated stretch must be given [m] with "
                                 "its length (or leave length out for periodic corrugation)")
        if position is not None:
            position = check_finite("position", position, "m")
        for attr, value in (("wavelength", wavelength), ("depth", depth), ("length", length),
                            ("position", position)):
            object.__setattr__(self, attr, value)

    @property
    def periodic(self) -> bool:
        """True for corrugation along the whole track."""
        return self.length is None

    @property
    def n_waves(self) -> int | None:
        """Whole wavelengths of an isolated stretch; ``None`` when periodic."""
        if self.length is None:
            return None
        return max(1, round(self.length / self.wavelength))

    @property
    def extent(self) -> float:
        """Length of the corrugated stretch [m]: ``n_waves * wavelength`` (inf when periodic)."""
        if self.length is None:
            return math.inf
        return self.n_waves * self.wavelength

    @property
    def shortest_wavelength(self) -> float:
        """The corrugation wavelength [m]."""
        return self.wavelength

    def deviation(self, position, travelled, wheel_index) -> np.ndarray:
        """``Z0`` [m] at ``position``: the corrugation (zero outside an isolated stretch)."""
        pos, _, _ = evaluation_points(position, travelled, wheel_index)
        if self.length is None:
            x0 = 0.0 if self.position is None else self.position
            return 0.5 * self.depth * (1.0 - np.cos(TWO_PI * (pos - x0) / self.wavelength))
        half = 0.5 * self.extent
        start = self.position - half
        shape = 0.5 * self.depth * (1.0 - np.cos(TWO_PI * (pos - start) / self.wavelength))
        return np.where(np.abs(pos - self.position) < half, shape, 0.0)

    def describe(self) -> str:
        where = ("along the whole track" if self.length is None else
                 f"over {self.extent:.4g} m ({self.n_waves} waves) at {self.position:g} m")
        return (f"corrugation {fmt_length(self.wavelength)} wavelength, "
                f"{fmt_length(self.depth)} deep, {where}")
