"""Published spectra of the vertical track profile and their registry.

Each spectrum is registered once, as a :class:`SpectrumInfo`: its name, family and level (the
track class or the disturbance level), its label, its one-sided PSD :math:`S(\\Omega)`
[m^2/(rad/m)], its default wavelength band and its ordinal code for the study table and the
sensitivity networks. Everything else (the random profile, the CLI, the dashboard, studies,
sensitivity) looks spectra up here instead of parsing their names.

Default band rule: a spectrum's default band is the band its source states it for (FRA:
1.524-304.8 m, 5 ft to 1000 ft); where the source states none (German ORE B176, SNCF) railviz
uses 1-100 m. See ``docs/irregularity.md`` for the rule and for why the section length does
not change it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import quad

from railviz._validation import check_array_finite, check_positive

__all__ = [
    "CM2_TO_M2",
    "FRA_K",
    "FRA_OMEGA_C",
    "FRA_AV_CM2",
    "FRA_BAND",
    "GERMAN_OMEGA_C",
    "GERMAN_OMEGA_R",
    "GERMAN_AV",
    "GERMAN_BAND",
    "SNCF_A",
    "SNCF_N0",
    "SNCF_BAND",
    "SpectrumInfo",
    "spectrum_names",
    "spectrum_info",
    "spectra",
    "spectrum_families",
    "find_spectrum",
    "psd",
    "default_band",
    "profile_std",
]

TWO_PI = 2.0 * math.pi

# ---------------------------------------------------------------------------------------------
# Spectrum constants (each traceable to its source; see docs/irregularity.md)
# ---------------------------------------------------------------------------------------------

#: Conversion factor cm^2 -> m^2. The FRA formula is published in cm^2/(rad/m) with ``A_v`` in
#: cm^2 rad/m; railviz converts ``A_v`` to m^2 rad/m once, here, and works in SI afterwards.
CM2_TO_M2 = 1.0e-4

#: FRA vertical profile: dimensionless factor ``k`` [-] (Hamid et al.; Lei & Noda 2002).
FRA_K = 0.25
#: FRA vertical profile: cut-off spatial angular frequency ``Omega_c`` [rad/m].
FRA_OMEGA_C = 0.8245
#: FRA vertical profile roughness ``A_v`` per track class [cm^2 rad/m] as published.
FRA_AV_CM2 = {1: 1.2107, 2: 1.0181, 3: 0.6816, 4: 0.5376, 5: 0.2095, 6: 0.0339}
#: Wavelength band [m] the FRA spectra are stated for (5 ft to 1000 ft).
FRA_BAND = (1.524, 304.8)

#: German high-speed spectra (ORE B176): cut-off ``Omega_c`` [rad/m].
GERMAN_OMEGA_C = 0.8246
#: German high-speed spectra (ORE B176): low cut-off ``Omega_r`` [rad/m].
GERMAN_OMEGA_R = 0.0206
#: German high-speed spectra: roughness ``A_v`` [m^2 rad/m] for low and high disturbance.
GERMAN_AV = {"german-low": 4.032e-7, "german-high": 1.080e-6}
#: Wavelength band [m] railviz uses for the German spectra: the sources state none.
GERMAN_BAND = (1.0, 100.0)

#: SNCF high-speed spectrum ``S(n) = A / (1 + n/n0)^3``: level ``A`` [m^2/(cycle/m)].
#: ESTIMATE: no trustworthy published level was found; ``A`` is set so that the standard
#: deviation over 1-100 m wavelengths is 1.0 mm (0.65 mm over the EN 13848 D1 band 3-25 m),
#: typical of a well maintained high-speed line. See docs/irregularity.md.
SNCF_A = 6.0e-5
#: SNCF high-speed spectrum: corner spatial frequency ``n0`` [cycle/m] (about 20 m wavelength).
SNCF_N0 = 0.0489
#: Wavelength band [m] railviz uses for the SNCF spectrum: the source states none.
SNCF_BAND = (1.0, 100.0)


def _fra_psd(omega: np.ndarray, a_v_cm2: float) -> np.ndarray:
    # S = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2)); A_v converted to m^2 rad/m.
    a_v = a_v_cm2 * CM2_TO_M2
    w2 = omega * omega
    return FRA_K * a_v * FRA_OMEGA_C**2 / (w2 * (w2 + FRA_OMEGA_C**2))


def _german_psd(omega: np.ndarray, a_v: float) -> np.ndarray:
    w2 = omega * omega
    return a_v * GERMAN_OMEGA_C**2 / ((w2 + GERMAN_OMEGA_R**2) * (w2 + GERMAN_OMEGA_C**2))


def _sncf_psd(omega: np.ndarray, level: float) -> np.ndarray:
    # S_Omega(Omega) = S_n(Omega / 2pi) / 2pi, so that S_Omega dOmega = S_n dn.
    omega_0 = TWO_PI * SNCF_N0
    return (level / TWO_PI) / (1.0 + omega / omega_0) ** 3


@dataclass(frozen=True)
class SpectrumInfo:
    """One registered spectrum of the vertical track profile.

    Attributes
    ----------
    name : str
        Registry name, e.g. ``"fra6"`` (what users type).
    family : str
        Family key, e.g. ``"fra"``, ``"german"``, ``"sncf"``.
    family_label : str
        Family name for people, e.g. ``"FRA"``.
    level : str
        Track class or disturbance level within the family, e.g. ``"6"``, ``"low"``; ``""``
        for a family of one spectrum.
    label : str
        Full name for people, e.g. ``"FRA class 6"``.
    band : tuple of float
        Default wavelength band ``(wavelength_min, wavelength_max)`` [m].
    code : int
        Ordinal code of the study table's ``irregularity_code`` column: 1 SNCF, 2 FRA (any
        class), 3 German low, 4 German high disturbance.
    amplitude : float
        The spectrum's level constant as published (``A_v`` [cm^2 rad/m] for FRA,
        ``A_v`` [m^2 rad/m] for German, ``A`` [m^2/(cycle/m)] for SNCF).
    source : str
        Short reference (details in docs/irregularity.md).
    """

    name: str
    family: str
    family_label: str
    level: str
    label: str
    band: tuple
    code: int
    amplitude: float
    source: str
    #: ``(omega, amplitude) -> S`` [m^2/(rad/m)].
    function: Callable = field(default=None, repr=False, compare=False)

    def psd(self, omega) -> np.ndarray:
        """One-sided PSD :math:`S(\\Omega)` [m^2/(rad/m)] at ``omega`` [rad/m] (unchecked)."""
        return self.function(omega, self.amplitude)


def _build_registry() -> dict[str, SpectrumInfo]:
    reg: dict[str, SpectrumInfo] = {}
    fra_source = "Hamid et al. (1983), FRA report DOT/FRA/ORD-83/03; Lei & Noda (2002)"
    for cls, a_v in FRA_AV_CM2.items():
        reg[f"fra{cls}"] = SpectrumInfo(
            f"fra{cls}", "fra", "FRA", str(cls), f"FRA class {cls}", FRA_BAND, 2, a_v,
            fra_source, _fra_psd)
    reg["sncf"] = SpectrumInfo(
        "sncf", "sncf", "SNCF", "", "SNCF high-speed", SNCF_BAND, 1, SNCF_A,
        "SNCF high-speed spectrum form; level estimated (docs/irregularity.md)", _sncf_psd)
    for key, code in (("low", 3), ("high", 4)):
        name = f"german-{key}"
        reg[name] = SpectrumInfo(
            name, "german", "German", key, f"German {key} disturbance", GERMAN_BAND, code,
            GERMAN_AV[name], "ORE B176 (ERRI), as given by Zhai and by Lei (2017)", _german_psd)
    return reg


_REGISTRY = _build_registry()


def spectrum_info(name) -> SpectrumInfo:
    """The registered spectrum of a name (case-insensitive, ``_`` read as ``-``).

    Parameters
    ----------
    name : str
        Spectrum name, one of :func:`spectrum_names`.

    Returns
    -------
    SpectrumInfo

    Raises
    ------
    ValueError
        For an unknown name, listing the valid ones.
    """
    if not isinstance(name, str):
        raise ValueError(f"spectrum must be a name, one of {spectrum_names()}, got {name!r}")
    key = name.strip().lower().replace("_", "-")
    try:
        return _REGISTRY[key]
    except KeyError:
        raise ValueError(f"spectrum must be one of {spectrum_names()}, got {name!r}") from None


def spectrum_names() -> list[str]:
    """Names of the built-in vertical-profile spectra.

    Returns
    -------
    list of str
        ``["fra1", ..., "fra6", "sncf", "german-low", "german-high"]``.
    """
    return list(_REGISTRY)


def spectra() -> list[SpectrumInfo]:
    """Every registered spectrum, in :func:`spectrum_names` order.

    Returns
    -------
    list of SpectrumInfo
    """
    return list(_REGISTRY.values())


def spectrum_families() -> dict[str, dict[str, str]]:
    """The spectra grouped by family: ``{family: {level: name}}``.

    Returns
    -------
    dict
        e.g. ``{"fra": {"1": "fra1", ..., "6": "fra6"}, "sncf": {"": "sncf"},
        "german": {"low": "german-low", "high": "german-high"}}``.
    """
    out: dict[str, dict[str, str]] = {}
    for info in _REGISTRY.values():
        out.setdefault(info.family, {})[info.level] = info.name
    return out


def find_spectrum(family: str, level: str = "") -> SpectrumInfo:
    """The spectrum of a family and level, e.g. ``find_spectrum("fra", "5")``.

    Parameters
    ----------
    family : str
        Family key (:attr:`SpectrumInfo.family`).
    level : str or int, optional
        Level within the family (:attr:`SpectrumInfo.level`).

    Returns
    -------
    SpectrumInfo
        The one registered spectrum of that family and level.

    Raises
    ------
    ValueError
        For an unknown family, or a level the family does not have.
    """
    families = spectrum_families()
    if family not in families:
        raise ValueError(f"spectrum family must be one of {list(families)}, got {family!r}")
    levels = families[family]
    key = str(level)
    if key not in levels:
        valid = ", ".join(repr(k) for k in levels)
        raise ValueError(f"level of spectrum family {family!r} must be one of {valid}, "
                         f"got {level!r}")
    return _REGISTRY[levels[key]]


def psd(name: str, omega) -> np.ndarray:
    r"""One-sided PSD of the vertical track profile, ``S(Omega)`` [m^2/(rad/m)].

    Parameters
    ----------
    name : str
        Spectrum name, one of :func:`spectrum_names` (case-insensitive).
    omega : array_like
        Spatial angular frequency :math:`\Omega = 2\pi/\lambda` [rad/m], every entry > 0.

    Returns
    -------
    ndarray
        :math:`S(\Omega)` [m^2/(rad/m)], same shape as ``omega``. The variance of the profile
        over a band is :math:`\int S(\Omega)\,d\Omega`.

    Notes
    -----
    - ``"fra1"`` .. ``"fra6"``, US FRA classes 1 (worst) to 6 (best):
      :math:`S = k A_v \Omega_c^2 / (\Omega^2 (\Omega^2 + \Omega_c^2))`, ``k = 0.25``,
      :math:`\Omega_c` = 0.8245 rad/m, :math:`A_v` from :data:`FRA_AV_CM2`. The published
      formula gives cm^2/(rad/m) with :math:`A_v` in cm^2 rad/m; railviz multiplies
      :math:`A_v` by 1e-4 (:data:`CM2_TO_M2`) once, so the result is in m^2/(rad/m).
    - ``"german-low"``, ``"german-high"`` (ORE B176 high-speed spectra):
      :math:`S = A_v \Omega_c^2 / ((\Omega^2 + \Omega_r^2)(\Omega^2 + \Omega_c^2))`,
      :math:`\Omega_c` = 0.8246 rad/m, :math:`\Omega_r` = 0.0206 rad/m,
      :math:`A_v` = 4.032e-7 / 1.080e-6 m^2 rad/m.
    - ``"sncf"`` (French high-speed lines): :math:`S(n) = A / (1 + n/n_0)^3` over the spatial
      frequency ``n`` [cycle/m], :math:`n_0` = 0.0489 cycle/m, converted to
      :math:`\Omega = 2\pi n` by :math:`S(\Omega) = S(n = \Omega/2\pi) / 2\pi`. The level
      ``A`` = 6.0e-5 m^2/(cycle/m) is an **estimate** (see :data:`SNCF_A`).

    References
    ----------
    .. [1] Hamid, A., Rasmussen, K., Baluja, M., Yang, T.-L. (1983), "Analytical descriptions
       of track geometry variations", FRA report DOT/FRA/ORD-83/03; as tabulated in Lei, X.,
       Noda, N.-A. (2002), "Analyses of dynamic response of vehicle and track coupling system
       with random irregularity of track vertical profile", J. Sound Vib. 258(1), 147-165.
    .. [2] ORE B176 (ERRI); the German high-speed spectra as given in Zhai, W.,
       "Vehicle-track coupled dynamics", and in Lei, X. (2017), "High speed railway track
       dynamics", Springer, ch. 5.
    .. [3] SNCF spectrum form as used for French high-speed (TGV) lines; level estimated,
       see docs/irregularity.md.
    """
    info = spectrum_info(name)
    w = check_array_finite("omega", omega, "rad/m")
    if np.any(w <= 0.0):
        bad = w[w <= 0.0].ravel()[0]
        raise ValueError(f"omega must be > 0 [rad/m], got {bad!r}")
    out = np.asarray(info.psd(w), dtype=float)
    return out[()] if out.ndim == 0 else out


def default_band(name: str) -> tuple[float, float]:
    """Default wavelength band ``(wavelength_min, wavelength_max)`` [m] of a spectrum.

    The band the spectrum's source states it for: FRA 1.524-304.8 m (5 ft to 1000 ft). Where
    the source states none (German, SNCF) railviz uses 1-100 m. :class:`RandomProfile`, the
    command line, the dashboard and studies all take their default from here.

    Parameters
    ----------
    name : str
        A registered spectrum (see :func:`spectrum_names`).

    Returns
    -------
    tuple of float
        Shortest and longest wavelength [m].
    """
    return spectrum_info(name).band


def check_band(wavelength_min, wavelength_max) -> tuple[float, float]:
    """Validated ``(wavelength_min, wavelength_max)`` [m], ``0 < min < max``."""
    lo = check_positive("wavelength_min", wavelength_min, "m")
    hi = check_positive("wavelength_max", wavelength_max, "m")
    if hi <= lo:
        raise ValueError(
            f"wavelength_max must be > wavelength_min = {lo!r} [m], got {wavelength_max!r}"
        )
    return lo, hi


def _window_factor(omega: float, section_length: float | None) -> float:
    # Share of a harmonic's variance seen about the mean of a window of length L:
    # 1 - sinc^2(Omega L / 2) (the window mean takes the rest).
    if section_length is None:
        return 1.0
    u = 0.5 * omega * section_length
    return 1.0 - (math.sin(u) / u) ** 2


def profile_std(name: str, wavelength_min=None, wavelength_max=None, *,
                section_length=None) -> float:
    r"""Standard deviation [m] of the profile over a wavelength band.

    :math:`\sigma = \sqrt{\int_{2\pi/\lambda_{max}}^{2\pi/\lambda_{min}} S(\Omega)\,d\Omega}`,
    integrated with :func:`scipy.integrate.quad`. With ``section_length`` ``L``, the expected
    standard deviation about the mean of a section of that length,
    :math:`\sqrt{\int S(\Omega)\,(1 - \mathrm{sinc}^2(\Omega L/2))\,d\Omega}`: wavelengths
    much longer than the section only shift it and count for little.

    Parameters
    ----------
    name : str
        Spectrum name, one of :func:`spectrum_names`.
    wavelength_min, wavelength_max : float, optional
        Band [m]; each defaults to the spectrum's :func:`default_band`.
    section_length : float, optional
        Length ``L`` of the section the profile is seen on [m], > 0; ``None`` (default) for
        the whole, unbounded profile.

    Returns
    -------
    float
        Standard deviation of the vertical profile [m].
    """
    info = spectrum_info(name)
    lo = info.band[0] if wavelength_min is None else wavelength_min
    hi = info.band[1] if wavelength_max is None else wavelength_max
    lo, hi = check_band(lo, hi)
    if section_length is not None:
        section_length = check_positive("section_length", section_length, "m")
    w_lo, w_hi = TWO_PI / hi, TWO_PI / lo
    # Integrate over ln(Omega): the spectra fall by decades across the band, and the
    # logarithmic variable spreads the integrand evenly for quad.
    value, _ = quad(
        lambda u: float(info.psd(np.exp(u))) * math.exp(u)
        * _window_factor(math.exp(u), section_length),
        math.log(w_lo),
        math.log(w_hi),
        epsabs=0.0,
        epsrel=1e-10,
        limit=400,
    )
    return math.sqrt(value)
