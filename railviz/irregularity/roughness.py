r"""Short-wave roughness of wheel and rail from one-third-octave roughness spectra.

Acoustic roughness is given as a level per one-third-octave band of wavelength,
:math:`L_r = 20 \log_{10}(r_{rms} / r_0)` in dB re :math:`r_0` = 1 µm, where :math:`r_{rms}`
is the RMS roughness in the band (EN 15610). The wheel and the rail roughness add as energy,
band by band, to the combined roughness the contact sees,
:math:`L_{tot} = 10 \log_{10}(10^{L_{rail}/10} + 10^{L_{wheel}/10})`. :class:`RoughnessProfile`
turns a combined spectrum into a random profile by the spectral representation of the random
track profile (seeded phases), with the power of every band reproduced exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping

import numpy as np

from railviz._validation import check_array_finite, check_finite, check_integer
from railviz.units import UM

from .base import (TWO_PI, Irregularity, evaluation_points, fmt_length, plain, sum_of_sines,
                   sum_of_sines_along)

__all__ = [
    "ISO3095_WAVELENGTHS_CM",
    "ISO3095_LIMIT_DB",
    "RoughnessSpectrum",
    "roughness_spectrum",
    "roughness_spectrum_names",
    "combined_roughness",
    "RoughnessProfile",
]

#: Nominal centre wavelengths [cm] of the one-third-octave bands of the rail roughness limit
#: of the pass-by noise test track, ISO 3095:2013 Figure 2 (40 cm to 0.315 cm).
ISO3095_WAVELENGTHS_CM = (
    40.0, 31.5, 25.0, 20.0, 16.0, 12.5, 10.0, 8.0, 6.3, 5.0, 4.0,
    3.15, 2.5, 2.0, 1.6, 1.25, 1.0, 0.8, 0.63, 0.5, 0.4, 0.315,
)
#: The limit levels [dB re 1 µm] of those bands, ISO 3095:2013 Figure 2; the same curve is
#: listed as the "2007 TSI limit" in EN 15610:2009 Annex B.
ISO3095_LIMIT_DB = (
    17.1, 15.0, 13.0, 11.0, 9.0, 7.0, 4.9, 2.9, 0.9, -1.1, -3.2,
    -5.0, -5.6, -6.2, -6.8, -7.4, -8.0, -8.6, -9.2, -9.8, -10.4, -11.0,
)

# Half a one-third-octave band (base ten): the band edges are the centre times 10^(+-1/20).
_HALF_BAND = 10.0 ** 0.05


def _band_index(wavelength: float) -> int:
    """Index ``k`` of the base-ten one-third-octave band of a nominal centre wavelength [m]:
    the exact centre is ``10^(-k/10)`` m; nominal centres are rounded to 2-3 digits."""
    k = round(-10.0 * math.log10(wavelength))
    exact = 10.0 ** (-k / 10.0)
    if abs(wavelength / exact - 1.0) > 0.03:
        raise ValueError(
            f"roughness wavelengths must be one-third-octave band centres (e.g. 0.1, 0.08, "
            f"0.063, 0.05 m), got {wavelength!r} m"
        )
    return k


@dataclass(frozen=True)
class RoughnessSpectrum:
    """A roughness spectrum: levels by one-third-octave band of wavelength.

    Parameters
    ----------
    wavelengths : sequence of float
        Nominal centre wavelengths of the bands [m] (one-third-octave, base ten, e.g. 0.1,
        0.08, 0.063 ...), each band at most once.
    levels : sequence of float
        Roughness level of each band [dB re 1 µm].
    name : str, optional
        Registry name (empty for a user table).
    label : str, optional
        Name for people.
    source : str, optional
        Where the levels come from.
    """

    wavelengths: tuple
    levels: tuple
    name: str = field(default="", compare=False)
    label: str = field(default="", compare=False)
    source: str = field(default="", compare=False)

    def __post_init__(self):
        lam = check_array_finite("wavelengths", self.wavelengths, "m")
        lev = check_array_finite("levels", self.levels, "dB re 1 um")
        if lam.ndim != 1 or lam.size == 0:
            raise ValueError(f"wavelengths must be a non-empty list [m], got {self.wavelengths!r}")
        if lev.shape != lam.shape:
            raise ValueError(f"levels must have one value per wavelength ({lam.size}), "
                             f"got {lev.size}")
        if np.any(lam <= 0.0):
            raise ValueError(f"wavelengths must be > 0 [m], got {lam[lam <= 0][0]!r}")
        bands = [_band_index(float(w)) for w in lam]
        if len(set(bands)) != len(bands):
            raise ValueError("wavelengths must name each one-third-octave band once, got "
                             f"{self.wavelengths!r}")
        order = np.argsort(bands)  # longest wavelength first
        object.__setattr__(self, "wavelengths", tuple(float(lam[i]) for i in order))
        object.__setattr__(self, "levels", tuple(float(lev[i]) for i in order))

    @property
    def bands(self) -> tuple:
        """Band indices ``k`` (exact centre ``10^(-k/10)`` m), longest wavelength first."""
        return tuple(_band_index(w) for w in self.wavelengths)

    def to_dict(self):
        """The registry name, or ``{"wavelengths": [...], "levels": [...]}`` for a table."""
        if self.name:
            return self.name
        return {"wavelengths": plain(list(self.wavelengths)), "levels": plain(list(self.levels))}

    def shifted(self, offset_db: float) -> "RoughnessSpectrum":
        """The same spectrum with every level raised by ``offset_db`` [dB]."""
        return RoughnessSpectrum(self.wavelengths, tuple(v + offset_db for v in self.levels))


_ROUGHNESS = {
    "iso3095": RoughnessSpectrum(
        tuple(w / 100.0 for w in ISO3095_WAVELENGTHS_CM), ISO3095_LIMIT_DB, name="iso3095",
        label="ISO 3095 rail roughness limit",
        source="ISO 3095:2013, Figure 2; EN 15610:2009, Annex B (2007 TSI limit)"),
}


def roughness_spectrum_names() -> list[str]:
    """Names of the built-in roughness spectra.

    Returns
    -------
    list of str
        ``["iso3095"]``: the rail roughness limit of the pass-by noise test track.
    """
    return list(_ROUGHNESS)


def roughness_spectrum(spec) -> RoughnessSpectrum:
    """A roughness spectrum from a name, a table or a :class:`RoughnessSpectrum`.

    Parameters
    ----------
    spec : str, mapping or RoughnessSpectrum
        A name of :func:`roughness_spectrum_names` (case-insensitive), or a table
        ``{"wavelengths": [m, ...], "levels": [dB re 1 µm, ...]}``.

    Returns
    -------
    RoughnessSpectrum
    """
    if isinstance(spec, RoughnessSpectrum):
        return spec
    if isinstance(spec, str):
        key = spec.strip().lower().replace("_", "-")
        if key not in _ROUGHNESS:
            raise ValueError(f"roughness spectrum must be one of {roughness_spectrum_names()} "
                             f"or a table of wavelengths and levels, got {spec!r}")
        return _ROUGHNESS[key]
    if isinstance(spec, Mapping):
        unknown = [k for k in spec if k not in ("wavelengths", "levels")]
        if unknown or "wavelengths" not in spec or "levels" not in spec:
            raise ValueError("a roughness table needs exactly the keys 'wavelengths' [m] and "
                             f"'levels' [dB re 1 um], got {sorted(spec)}")
        return RoughnessSpectrum(tuple(spec["wavelengths"]), tuple(spec["levels"]))
    raise ValueError(f"roughness spectrum must be a name {roughness_spectrum_names()} or a "
                     f"table, got {spec!r}")


def combined_roughness(rail, wheel=None) -> RoughnessSpectrum:
    r"""Combined wheel/rail roughness: the energy sum of the two spectra, band by band.

    :math:`L_{tot} = 10 \log_{10}(10^{L_{rail}/10} + 10^{L_{wheel}/10})` [dB re 1 µm]. A band
    that only one spectrum gives takes that spectrum's level (the other adds nothing there).

    Parameters
    ----------
    rail : str, mapping or RoughnessSpectrum
        Rail roughness (see :func:`roughness_spectrum`).
    wheel : str, mapping, RoughnessSpectrum or None, optional
        Wheel roughness; ``None`` for a smooth wheel.

    Returns
    -------
    RoughnessSpectrum
    """
    rail = roughness_spectrum(rail)
    if wheel is None:
        return rail
    wheel = roughness_spectrum(wheel)
    energy: dict[int, float] = {}
    centre: dict[int, float] = {}
    for spec in (rail, wheel):
        for k, w, level in zip(spec.bands, spec.wavelengths, spec.levels):
            energy[k] = energy.get(k, 0.0) + 10.0 ** (level / 10.0)
            centre.setdefault(k, w)
    keys = sorted(energy)
    return RoughnessSpectrum(tuple(centre[k] for k in keys),
                             tuple(10.0 * math.log10(energy[k]) for k in keys))


def _spectrum_field(value):
    # Names stay names (their plain form); tables become RoughnessSpectrum (hashable).
    if value is None:
        return None
    spec = roughness_spectrum(value)
    return spec.name if spec.name else spec


@dataclass(frozen=True)
class RoughnessProfile(Irregularity):
    r"""Random short-wave roughness from one-third-octave spectra of rail and wheel.

    The combined level :math:`L_b` of each band ``b`` (:func:`combined_roughness`) gives its
    variance :math:`\sigma_b^2 = r_0^2\,10^{L_b/10}`, :math:`r_0` = 1 µm. Within the band
    :math:`[\Omega_{b,lo}, \Omega_{b,hi}]` (:math:`\Omega = 2\pi/\lambda`, edges at the centre
    wavelength times :math:`10^{\mp 1/20}`) the PSD is taken uniform per logarithmic
    bandwidth, :math:`S(\Omega) = \sigma_b^2 / (\Omega \ln(\Omega_{b,hi}/\Omega_{b,lo}))`, the
    reading of a constant-percentage band level. The profile is the spectral representation of
    the random track profile,

    .. math::

        z_0(x) = \sum_b \sum_{k=1}^{n} a_{bk} \sin(\Omega_{bk} x + \varphi_{bk}), \qquad
        \tfrac12 a_{bk}^2 = \int_{\Omega_{bk} - \delta_b/2}^{\Omega_{bk} + \delta_b/2}
        S\,d\Omega,

    with ``n = harmonics_per_band`` harmonics equally spaced (step :math:`\delta_b`) across
    each band, so each band's power :math:`\sum_k a_{bk}^2/2` is exactly :math:`\sigma_b^2`;
    phases uniform in [0, 2 pi) from ``numpy.random.default_rng(seed)``. Every wheel sees the
    same roughness at its own position (the combined roughness of a wheel that is the same all
    round).

    Parameters
    ----------
    rail : str, mapping or RoughnessSpectrum
        Rail roughness: a name of :func:`roughness_spectrum_names` (default ``"iso3095"``,
        the rail roughness limit of ISO 3095) or a table ``{"wavelengths": [m],
        "levels": [dB re 1 µm]}``.
    wheel : str, mapping, RoughnessSpectrum or None
        Wheel roughness, added band by band as energy; ``None`` (default): smooth wheels.
    seed : int
        Seed of the phases, >= 0.
    level_offset : float
        Added to every combined level [dB] (e.g. +10 for a rail ten decibels above the limit).
    wavelength_min, wavelength_max : float or None
        Keep the bands whose centre lies in this range [m]; ``None``: no bound.
    harmonics_per_band : int
        Harmonics per band ``n``, 1 to 4096. The pattern of band ``b`` repeats (with a phase
        shift) every :math:`2\pi/\delta_b \approx 4.3\,n` centre wavelengths.

    Notes
    -----
    The contact is a point: no contact filter is applied, so wavelengths shorter than the
    contact patch (about 10-15 mm) excite the model more than a real wheel. Set
    ``wavelength_min`` to leave them out.

    References
    ----------
    .. [1] ISO 3095:2013, Acoustics - Railway applications - Measurement of noise emitted by
       railbound vehicles, Figure 2 (rail roughness limit of the test track).
    .. [2] EN 15610:2009, Railway applications - Noise emission - Rail roughness measurement
       related to rolling noise generation (roughness level, one-third-octave bands).
    .. [3] Thompson, D.J. (2009), Railway noise and vibration: mechanisms, modelling and
       means of control, Elsevier (combined wheel/rail roughness).
    """

    rail: Any = "iso3095"
    wheel: Any = None
    seed: int = 1
    level_offset: float = 0.0
    wavelength_min: float | None = None
    wavelength_max: float | None = None
    harmonics_per_band: int = 64
    _bands: tuple = field(init=False, repr=False, compare=False)

    kind: ClassVar[str] = "roughness"
    is_random: ClassVar[bool] = True
    _omit_if_default: ClassVar[tuple] = ("wheel", "level_offset", "wavelength_min",
                                         "wavelength_max", "harmonics_per_band")

    def __post_init__(self):
        rail, wheel = _spectrum_field(self.rail), _spectrum_field(self.wheel)
        seed = check_integer("seed", self.seed, low=0, high=2**63 - 1)
        offset = check_finite("level_offset", self.level_offset, "dB")
        lo, hi = self.wavelength_min, self.wavelength_max
        lo = None if lo is None else check_finite("wavelength_min", lo, "m")
        hi = None if hi is None else check_finite("wavelength_max", hi, "m")
        n = check_integer("harmonics_per_band", self.harmonics_per_band, 1, 4096)
        for attr, value in (("rail", rail), ("wheel", wheel), ("seed", seed),
                            ("level_offset", offset), ("wavelength_min", lo),
                            ("wavelength_max", hi), ("harmonics_per_band", n)):
            object.__setattr__(self, attr, value)
        spectrum = self.spectrum
        keep = [i for i, w in enumerate(spectrum.wavelengths)
                if (lo is None or w >= lo) and (hi is None or w <= hi)]
        if not keep:
            raise ValueError(
                f"no roughness band has its centre in [{lo}, {hi}] m; the spectrum's bands run "
                f"from {spectrum.wavelengths[-1]:g} to {spectrum.wavelengths[0]:g} m")
        object.__setattr__(self, "_bands", self._harmonics(spectrum, keep, seed, n))

    @staticmethod
    def _harmonics(spectrum, keep, seed, n) -> tuple:
        """Per band: (first Omega [rad/m], step [rad/m], complex coefficients, level, k)."""
        phases = np.random.default_rng(seed).uniform(0.0, TWO_PI, (len(keep), n))
        out = []
        for row, i in enumerate(keep):
            k = spectrum.bands[i]
            centre = 10.0 ** (-k / 10.0)
            w_lo, w_hi = TWO_PI / (centre * _HALF_BAND), TWO_PI * _HALF_BAND / centre
            level = spectrum.levels[i]
            variance = (UM * 10.0 ** (level / 20.0)) ** 2
            step = (w_hi - w_lo) / n
            edges = w_lo + step * np.arange(n + 1)
            # exact integral of S = var / (Omega ln(hi/lo)) over each sub-interval
            power = variance * np.log(edges[1:] / edges[:-1]) / math.log(w_hi / w_lo)
            coeff = np.sqrt(2.0 * power) * np.exp(1j * phases[row])
            coeff.setflags(write=False)
            out.append((float(w_lo + 0.5 * step), float(step), coeff, level, k))
        return tuple(out)

    @property
    def spectrum(self) -> RoughnessSpectrum:
        """The combined wheel/rail spectrum, with ``level_offset`` applied (all bands)."""
        spec = combined_roughness(self.rail, self.wheel)
        return spec.shifted(self.level_offset) if self.level_offset else spec

    @property
    def band_wavelengths(self) -> np.ndarray:
        """Exact centre wavelengths of the bands used [m], longest first."""
        return np.array([10.0 ** (-b[4] / 10.0) for b in self._bands])

    @property
    def band_levels(self) -> np.ndarray:
        """Combined roughness level of each band used [dB re 1 µm]."""
        return np.array([b[3] for b in self._bands])

    @property
    def band_edges(self) -> np.ndarray:
        """Band edges in spatial angular frequency, shape (n_bands, 2) [rad/m]."""
        c = self.band_wavelengths
        return np.column_stack([TWO_PI / (c * _HALF_BAND), TWO_PI * _HALF_BAND / c])

    @property
    def omega(self) -> np.ndarray:
        """All harmonic frequencies :math:`\\Omega_{bk}` [rad/m], band by band."""
        n = self.harmonics_per_band
        return np.concatenate([w1 + step * np.arange(n) for w1, step, *_ in self._bands])

    @property
    def amplitude(self) -> np.ndarray:
        """All harmonic amplitudes :math:`a_{bk}` [m], in :attr:`omega` order."""
        return np.concatenate([np.abs(b[2]) for b in self._bands])

    @property
    def std(self) -> float:
        """Standard deviation of the generated roughness [m]: :math:`\\sqrt{\\sum a^2/2}`."""
        return float(np.sqrt(0.5 * np.sum(self.amplitude**2)))

    @property
    def shortest_wavelength(self) -> float:
        """Lower wavelength edge of the shortest band used [m]."""
        return float(self.band_wavelengths[-1] / _HALF_BAND)

    @property
    def label(self) -> str:
        return "roughness"

    def sample(self, x) -> np.ndarray:
        """Roughness :math:`z_0(x)` [m] at track positions ``x`` [m] (any shape)."""
        xs = check_array_finite("x", x, "m")
        out = self._evaluate(xs)
        return out[()] if out.ndim == 0 else out

    def _evaluate(self, x: np.ndarray) -> np.ndarray:
        total = np.zeros(x.shape)
        for w1, step, coeff, _, _ in self._bands:
            total += sum_of_sines(x, w1, step, coeff)
        return total

    def deviation(self, position, travelled, wheel_index) -> np.ndarray:
        """``Z0`` [m] at each wheel's own ``position`` (the same roughness for every wheel)."""
        pos, _, _ = evaluation_points(position, travelled, wheel_index)
        return self._evaluate(pos)

    def deviation_along(self, start, spacing: float, count: int) -> np.ndarray:
        """``Z0`` [m] under wheels rolling in equal steps (see
        :meth:`Irregularity.deviation_along`), band by band with :func:`sum_of_sines_along`."""
        total = np.zeros((count, np.size(start)))
        for w1, step, coeff, _, _ in self._bands:
            total += sum_of_sines_along(start, spacing, count, w1, step, coeff)
        return total

    def describe(self) -> str:
        def name(spec):
            return spec if isinstance(spec, str) else "table"

        parts = f"rail {name(self.rail)}" + ("" if self.wheel is None
                                             else f" + wheel {name(self.wheel)}")
        offset = f" {self.level_offset:+g} dB" if self.level_offset else ""
        lam = self.band_wavelengths
        return (f"roughness {parts}{offset}, seed {self.seed}, bands "
                f"{fmt_length(lam[-1])}-{fmt_length(lam[0])}, std {self.std * 1e6:.3g} um")
