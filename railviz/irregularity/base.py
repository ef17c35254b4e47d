"""The irregularity contract, superposition, and the plain-data form of every irregularity.

Every irregularity object answers one question: what is the vertical deviation ``Z0`` [m]
under a wheel? ::

    obj.deviation(position, travelled, wheel_index) -> ndarray

and can be written to and read back from plain data (``to_dict`` / :func:`from_dict`), the form
studies store in ``study.toml`` and hash into case ids.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from typing import Any, ClassVar, Mapping

import numpy as np
import scipy.fft as _fft

from railviz._validation import check_array_finite, check_integer

__all__ = ["Irregularity", "CombinedIrregularity", "from_dict", "irregularity_kinds",
           "with_seeds"]

TWO_PI = 2.0 * math.pi

#: kind name -> class, filled by :meth:`Irregularity.__init_subclass__`.
_KINDS: dict[str, type] = {}


def with_seeds(parts, seed: int) -> tuple:
    """The irregularities ``parts`` with the i-th random one reseeded to ``seed + i``.

    Parameters
    ----------
    parts : sequence of Irregularity
        Components; those that are not random are kept as they are.
    seed : int
        Seed of the first random component [-]; later ones take the next seeds (modulo
        ``2**63``), so the components of one sample stay independent.

    Returns
    -------
    tuple of Irregularity
    """
    out, i = [], 0
    for part in parts:
        if part.is_random:
            part = part.with_seed((seed + i) % 2**63)
            i += 1
        out.append(part)
    return tuple(out)


def evaluation_points(position, travelled, wheel_index):
    """Validated ``(position, travelled, wheel)`` for a ``deviation`` call."""
    pos = check_array_finite("position", position, "m")
    trav = check_array_finite("travelled", travelled, "m")
    if pos.shape != trav.shape:
        try:
            pos, trav = np.broadcast_arrays(pos, trav)
        except ValueError:
            raise ValueError(
                f"position and travelled must have the same shape, got {pos.shape} "
                f"and {trav.shape}"
            ) from None
    wheel = check_integer("wheel_index", wheel_index, low=0)
    return pos, trav, wheel


def fmt_length(value: float) -> str:
    """Short human length: mm below 0.1 m, m above."""
    if abs(value) < 0.1:
        return f"{value * 1e3:.3g} mm"
    return f"{value:.4g} m"


def plain(value):
    """JSON-plain form of a field value (numpy scalars and arrays become Python numbers)."""
    if value is None or isinstance(value, (bool, str, int)):
        return value
    if isinstance(value, float):
        return value
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if hasattr(value, "to_dict"):
        return value.to_dict()
    raise ValueError(f"cannot write {value!r} as plain data")


class Irregularity(abc.ABC):
    """Base of all irregularity objects: evaluation contract, ``+``, plain-data form.

    Subclasses set the class attribute ``kind`` (the name in the plain-data form), implement
    :meth:`deviation` and :meth:`describe`, and are frozen dataclasses whose init fields are
    the plain-data keys (override :meth:`to_dict` / :meth:`_from_fields` otherwise).

    Attributes
    ----------
    shortest_wavelength : float
        Shortest wavelength [m] the irregularity contains; ``math.inf`` for none. At speed
        ``v`` it excites frequencies up to ``v / shortest_wavelength`` [Hz], which the time
        step and the rail modes of a run must resolve (see
        :func:`railviz.irregularity.resolution_check`).
    """

    __slots__ = ()

    #: Name of the kind in the plain-data form (``{"kind": ..., ...}``).
    kind: ClassVar[str] = ""
    #: True for irregularities drawn from a seed (a Monte Carlo study varies the seed).
    is_random: ClassVar[bool] = False
    #: Plain-data keys left out while they hold their default (so that adding an optional
    #: parameter does not change the plain data, and the case ids, of existing studies).
    _omit_if_default: ClassVar[tuple] = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("kind"):
            _KINDS[cls.kind] = cls

    @staticmethod
    def register_kind(name: str, cls: type) -> None:
        """Register one more plain-data kind name for a class (read by :func:`from_dict`)."""
        _KINDS[name] = cls

    @abc.abstractmethod
    def deviation(self, position, travelled, wheel_index) -> np.ndarray:
        """Vertical deviation ``Z0`` [m] (positive downward) under a wheel.

        Parameters
        ----------
        position : array_like
            Wheel positions along the track [m], any shape.
        travelled : array_like
            Distance the wheel has rolled since the start [m], same shape as ``position``.
        wheel_index : int
            Global wheel number (0-based, vehicle by vehicle, front wheel first).

        Returns
        -------
        ndarray
            ``Z0`` [m], shape of ``position``.
        """

    @abc.abstractmethod
    def describe(self) -> str:
        """Short human label, e.g. for command-line summaries."""

    def deviation_along(self, start, spacing: float, count: int) -> np.ndarray:
        """``Z0`` [m] under wheels rolling in equal steps: a run at constant speed.

        Wheel ``j`` (global wheel number ``j``) is at ``start[j] + n spacing`` after step ``n``,
        having travelled ``n spacing``, ``n = 0 .. count - 1``. The same as :meth:`deviation`
        at those points; profiles that are sums of sines evaluate it faster (see
        :func:`sum_of_sines_along`).

        Parameters
        ----------
        start : array_like, shape (n_wheels,)
            Wheel positions at the first step [m].
        spacing : float
            Distance rolled per step [m].
        count : int
            Number of steps, >= 1.

        Returns
        -------
        ndarray, shape (count, n_wheels)
        """
        x0, rolled = _along_points(start, spacing, count)
        out = np.empty((count, len(x0)))
        for j, x in enumerate(x0):
            out[:, j] = self.deviation(x + rolled, rolled, j)
        return out

    @property
    def shortest_wavelength(self) -> float:
        """Shortest wavelength in the irregularity [m]; ``math.inf`` when it has none."""
        return math.inf

    @property
    def label(self) -> str:
        """Short name for tables (the study table's ``irregularity`` column)."""
        return self.kind

    @property
    def seed(self) -> int | None:
        """Seed of a random irregularity, ``None`` for a deterministic one (random kinds
        define it as a parameter)."""
        return None

    def with_seed(self, seed: int) -> "Irregularity":
        """The same irregularity drawn with another seed (itself when not random)."""
        if not self.is_random:
            return self
        return dataclasses.replace(self, seed=seed)

    # -- plain data ---------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-data form ``{"kind": ..., parameter: value, ...}`` (JSON/TOML-ready).

        :func:`from_dict` reads it back to an equal object.
        """
        out = {"kind": self.kind}
        for f in dataclasses.fields(self):
            if not f.init or f.name.startswith("_"):
                continue
            value = getattr(self, f.name)
            if f.name in self._omit_if_default and value == f.default:
                continue
            out[f.name] = plain(value)
        return out

    @classmethod
    def _from_fields(cls, fields: dict) -> "Irregularity":
        names = [f.name for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_")]
        unknown = [k for k in fields if k not in names]
        if unknown:
            raise ValueError(
                f"unknown key {unknown[0]!r} in {cls.kind} irregularity (valid keys: "
                f"{', '.join(names)})"
            )
        missing = [
            f.name for f in dataclasses.fields(cls)
            if f.init and f.name in names and f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING and f.name not in fields
        ]
        if missing:
            raise ValueError(f"{cls.kind} irregularity is missing key {missing[0]!r}")
        return cls(**fields)

    # -- superposition ------------------------------------------------------------------------
    def __add__(self, other):
        if not isinstance(other, Irregularity):
            return NotImplemented
        return CombinedIrregularity((self, other))

    def __radd__(self, other):
        # ``sum(irregularities)`` starts from the integer 0.
        if isinstance(other, int) and not isinstance(other, bool) and other == 0:
            return self
        return NotImplemented


def irregularity_kinds() -> list[str]:
    """Names of the irregularity kinds of the plain-data form.

    Returns
    -------
    list of str
        e.g. ``["random", "dipped_joint", ...]``.
    """
    return sorted(_KINDS)


def from_dict(data: Mapping[str, Any]) -> Irregularity:
    """Build an irregularity from its plain-data form (the inverse of ``to_dict``).

    ``{"kind": "random", "spectrum": "sncf", "seed": 3}`` (``kind = "random"`` is implied by a
    ``spectrum`` key), ``{"kind": "dipped_joint", "depth": 0.002, "length": 0.4,
    "position": 15.0}``, ``{"kind": "combined", "components": [...]}`` and so on for every kind
    of :func:`irregularity_kinds`.

    Parameters
    ----------
    data : mapping
        The plain data.

    Returns
    -------
    Irregularity

    Raises
    ------
    ValueError
        Naming the unknown kind, an unknown key or a missing key.
    """
    if isinstance(data, Irregularity):
        return data
    if not isinstance(data, Mapping):
        raise ValueError(f"irregularity must be a table (mapping), got {data!r}")
    fields = dict(data)
    kind = fields.pop("kind", "random" if "spectrum" in fields else None)
    if kind is None:
        raise ValueError(
            "irregularity needs 'kind' (one of " + ", ".join(irregularity_kinds())
            + ") or 'spectrum'"
        )
    cls = _KINDS.get(kind)
    if cls is None:
        raise ValueError(
            f"irregularity kind must be one of {', '.join(irregularity_kinds())}, got {kind!r}"
        )
    return cls._from_fields(fields)


@dataclasses.dataclass(frozen=True)
class CombinedIrregularity(Irregularity):
    """Superposition of irregularities: ``Z0`` is the sum of the components' ``Z0``.

    Usually made with ``a + b``; nested combinations are flattened.

    Parameters
    ----------
    components : tuple of Irregularity
        At least one irregularity object.
    """

    components: tuple
    kind: ClassVar[str] = "combined"

    def __post_init__(self):
        try:
            items = tuple(self.components)
        except TypeError:
            raise ValueError(
                f"components must be a sequence of irregularity objects, got {self.components!r}"
            ) from None
        flat: list[Irregularity] = []
        for item in items:
            if isinstance(item, CombinedIrregularity):
                flat.extend(item.components)
            elif isinstance(item, Irregularity):
                flat.append(item)
            else:
                raise ValueError(
                    f"components must be irregularity objects, got {type(item).__name__}: "
                    f"{item!r}"
                )
        if not flat:
            raise ValueError("components must hold at least one irregularity, got none")
        object.__setattr__(self, "components", tuple(flat))

    @property
    def is_random(self) -> bool:  # type: ignore[override]
        """True when any component is random."""
        return any(c.is_random for c in self.components)

    @property
    def shortest_wavelength(self) -> float:
        """Shortest wavelength of any component [m]."""
        return min(c.shortest_wavelength for c in self.components)

    @property
    def label(self) -> str:
        return "+".join(c.label for c in self.components)

    def with_seed(self, seed: int) -> "CombinedIrregularity":
        """A copy whose random components use ``seed``, ``seed + 1``, ... in order."""
        return CombinedIrregularity(with_seeds(self.components, seed))

    def to_dict(self) -> dict:
        """``{"kind": "combined", "components": [component.to_dict(), ...]}``."""
        return {"kind": self.kind, "components": [c.to_dict() for c in self.components]}

    @classmethod
    def _from_fields(cls, fields: dict) -> "CombinedIrregularity":
        unknown = [k for k in fields if k != "components"]
        if unknown:
            raise ValueError(f"unknown key {unknown[0]!r} in combined irregularity "
                             "(valid keys: components)")
        items = fields.get("components")
        if not isinstance(items, (list, tuple)):
            raise ValueError(f"combined irregularity needs a list 'components', got {items!r}")
        return cls(tuple(from_dict(item) for item in items))

    def deviation(self, position, travelled, wheel_index) -> np.ndarray:
        """Sum of the components' ``Z0`` [m]."""
        pos, trav, wheel = evaluation_points(position, travelled, wheel_index)
        total = np.zeros(pos.shape)
        for item in self.components:
            total = total + item.deviation(pos, trav, wheel)
        return total

    def deviation_along(self, start, spacing: float, count: int) -> np.ndarray:
        """Sum of the components' :meth:`Irregularity.deviation_along` [m]."""
        total = None
        for item in self.components:
            part = item.deviation_along(start, spacing, count)
            total = part if total is None else total + part
        return total

    def describe(self) -> str:
        return " + ".join(item.describe() for item in self.components)


#: Up to this many points :func:`sum_of_sines` sums the terms directly.
_FEW_POINTS = 16


def sum_of_sines(x: np.ndarray, omega_1: float, d_omega: float, coeff: np.ndarray) -> np.ndarray:
    r"""Evaluate :math:`\sum_k a_k \sin(\Omega_k x + \varphi_k)` with equally spaced
    :math:`\Omega_k = \Omega_1 + (k-1)\Delta\Omega`.

    Written as :math:`\mathrm{Im}\,[e^{i\Omega_1 x} \sum_k c_k w^{k-1}]`, with
    :math:`c_k = a_k e^{i\varphi_k}` and :math:`w = e^{i\Delta\Omega x}`: a polynomial in
    :math:`w` on the unit circle, evaluated by Horner's rule. That costs one complex
    multiply-add per term and point and no trigonometric call per term, and the work is done in
    chunks of points so the temporaries stay small (a few hundred kB), whatever the number of
    points. ``|w| = 1`` keeps Horner's rule stable: the round-off is ~1e-13 of the amplitude.
    """
    flat = x.ravel()
    if flat.size <= _FEW_POINTS:
        # a few points: one vectorised pass over the terms beats Horner's loop over them
        omega = omega_1 + d_omega * np.arange(len(coeff))
        return (np.exp(1j * np.outer(flat, omega)) @ coeff).imag.reshape(x.shape)
    out = np.empty(flat.size)
    reversed_coeff = coeff[::-1]
    chunk = 8192
    for start in range(0, flat.size, chunk):
        xc = flat[start : start + chunk]
        w = np.exp(1j * d_omega * xc)
        acc = np.full(xc.shape, reversed_coeff[0], dtype=complex)
        for c in reversed_coeff[1:]:
            acc *= w
            acc += c
        acc *= np.exp(1j * omega_1 * xc)
        out[start : start + chunk] = acc.imag
    return out.reshape(x.shape)


def _along_points(start, spacing, count):
    """Validated start positions and the distances rolled of :meth:`Irregularity.deviation_along`."""
    x0 = np.atleast_1d(check_array_finite("start", start, "m")).astype(float)
    if x0.ndim != 1:
        raise ValueError(f"start must be one position per wheel [m], got shape {x0.shape}")
    if not (isinstance(spacing, (int, float, np.floating)) and math.isfinite(spacing)):
        raise ValueError(f"spacing must be a finite distance [m], got {spacing!r}")
    count = check_integer("count", count, low=1)
    return x0, float(spacing) * np.arange(count)


#: Largest chirp phase ``theta n^2 / 2`` [rad] in a block of :func:`sum_of_sines_along`: its
#: rounding (~1e-16 of it) then stays ~1e-14 rad, below the direct sum's own round-off.
_CHIRP_PHASE_MAX = 32.0
#: Most points or frequencies in one chirp-z block.
_CHIRP_BLOCK_MAX = 16384
#: Fewer terms than this are summed directly (the transform costs about as much as ~150 terms
#: per point).
_CHIRP_MIN_TERMS = 160


def sum_of_sines_along(start, spacing: float, count: int, omega_1: float, d_omega: float,
                       coeff: np.ndarray) -> np.ndarray:
    r""":func:`sum_of_sines` at ``x_n = x_0 + n h``, ``n = 0..count-1``, for each start ``x_0``.

    With equally spaced frequencies and points the sum
    :math:`\sum_k c_k e^{i\Omega_k x_n} = e^{i\Omega_1 x_n}\sum_k c'_k w^{k n}`
    (:math:`w = e^{i\Delta\Omega h}`, :math:`c'_k = c_k e^{i k \Delta\Omega x_0}`) is a chirp-z
    transform. By Bluestein's identity :math:`k n = (k^2 + n^2 - (n - k)^2) / 2` it is a
    convolution, done by FFT: ``O((count + N_f) log)`` operations instead of ``count N_f``.
    Points and frequencies go in blocks small enough that the chirp's phase
    :math:`\Delta\Omega h n^2 / 2` stays below :data:`_CHIRP_PHASE_MAX`, so the values are
    those of the direct sum to ~1e-14 of the amplitude (a sum of fewer than
    :data:`_CHIRP_MIN_TERMS` terms, or blocks too small to pay, are evaluated directly).

    Parameters
    ----------
    start : array_like, shape (n_starts,)
        First points [m].
    spacing : float
        Step ``h`` between points [m].
    count : int
        Points per start.
    omega_1, d_omega : float
        First frequency and frequency step [rad/m].
    coeff : ndarray of complex
        :math:`c_k = a_k e^{i\varphi_k}`.

    Returns
    -------
    ndarray, shape (count, n_starts)
        :math:`\sum_k a_k \sin(\Omega_k x_n + \varphi_k)`.
    """
    x0, rolled = _along_points(start, spacing, count)
    nk = len(coeff)
    theta = abs(d_omega * spacing)
    span = int(math.sqrt(2.0 * _CHIRP_PHASE_MAX / theta)) if theta > 0 else 2 * _CHIRP_BLOCK_MAX
    n_freq = min(nk, span // 2, _CHIRP_BLOCK_MAX)
    n_points = min(count, span - n_freq, _CHIRP_BLOCK_MAX)
    if nk < _CHIRP_MIN_TERMS or min(n_freq, n_points) < _CHIRP_MIN_TERMS:
        return np.column_stack([sum_of_sines(x + rolled, omega_1, d_omega, coeff) for x in x0])
    chirp = _Chirp(d_omega * spacing, n_freq, n_points)
    out = np.zeros((count, len(x0)))
    steps = np.arange(n_points)
    for f in range(0, nk, n_freq):
        part = coeff[f:f + n_freq]
        k = np.arange(len(part))
        omega_f = omega_1 + f * d_omega
        # exp(i W (x0 + s h + m h)) as a product of factors shared by the wheels or the blocks
        at_start = part[None, :] * np.exp(1j * d_omega * x0[:, None] * k[None, :])
        along = np.exp(1j * (omega_f * spacing) * steps)
        for s in range(0, count, n_points):
            length = min(n_points, count - s)
            shifted = at_start * np.exp(1j * (d_omega * spacing * s) * k)[None, :]
            first = np.exp(1j * omega_f * (x0 + spacing * s))
            out[s:s + length] += (first[:, None] * along[None, :length]
                                  * chirp.transform(shifted, length)).imag.T
    return out


class _Chirp:
    """Bluestein's chirp-z transform ``X_n = sum_k c_k w^(k n)``, ``w = exp(i theta)``, for up
    to ``n_freq`` inputs and ``n_points`` outputs (the chirps and the kernel's FFT made once)."""

    def __init__(self, theta: float, n_freq: int, n_points: int):
        self.size = _fft.next_fast_len(n_freq + n_points - 1)
        k = np.arange(n_freq, dtype=float)
        self.pre = np.exp(0.5j * theta * k * k)
        n = np.arange(n_points, dtype=float)
        self.post = np.exp(0.5j * theta * n * n)
        m = np.arange(-(n_freq - 1), n_points, dtype=float)
        conv = np.exp(-0.5j * theta * m * m)
        padded = np.zeros(self.size, complex)
        padded[:n_points] = conv[n_freq - 1:]
        if n_freq > 1:
            padded[self.size - n_freq + 1:] = conv[:n_freq - 1]
        self.kernel = _fft.fft(padded)

    def transform(self, c: np.ndarray, length: int) -> np.ndarray:
        """``X_n``, ``n = 0..length-1``, of the inputs ``c`` (rows of at most ``n_freq``)."""
        buf = np.zeros((c.shape[0], self.size), complex)
        buf[:, :c.shape[1]] = c * self.pre[:c.shape[1]]
        out = _fft.ifft(_fft.fft(buf, axis=1) * self.kernel, axis=1)
        return out[:, :length] * self.post[:length]
