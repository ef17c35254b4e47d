"""Random vertical profile from a registered spectrum (paper eqs. 27-28)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from railviz._validation import check_array_finite, check_integer

from .base import TWO_PI, Irregularity, evaluation_points, sum_of_sines, sum_of_sines_along
from .spectra import check_band, spectrum_info

__all__ = ["RandomProfile"]


@dataclass(frozen=True)
class RandomProfile(Irregularity):
    r"""Random vertical profile from a spectrum (spectral representation, paper eqs. 27-28).

    .. math::

        z_0(x) = \sum_{k=1}^{N_f} \sqrt{2 S(\Omega_k) \Delta\Omega}\,
                 \sin(\Omega_k x + \varphi_k), \qquad
        \Omega_k = \Omega_{inf} + (k - \tfrac12)\Delta\Omega, \qquad
        \Delta\Omega = (\Omega_{sup} - \Omega_{inf}) / N_f

    with :math:`\Omega_{inf} = 2\pi/\lambda_{max}`, :math:`\Omega_{sup} = 2\pi/\lambda_{min}`
    and phases :math:`\varphi_k` uniform in [0, 2 pi) drawn from
    ``numpy.random.default_rng(seed)`` (same seed, same profile, on every machine). The
    variance of the profile is :math:`\sum_k S(\Omega_k)\Delta\Omega \approx
    \int S\,d\Omega` over the band (see :func:`profile_std`). All wheels see the same profile,
    each at its own position. (Eq. 28 of the paper prints :math:`\Delta\Omega` with ``/2``; the
    ``/N_f`` here is the intended form.)

    Parameters
    ----------
    spectrum : str
        Spectrum name, one of :func:`spectrum_names` (default ``"fra6"``).
    seed : int
        Seed of the phase generator, >= 0.
    wavelength_min : float or None
        Shortest wavelength :math:`\lambda_{min}` [m], > 0; ``None`` (default): the
        spectrum's :func:`default_band`.
    wavelength_max : float or None
        Longest wavelength :math:`\lambda_{max}` [m], > ``wavelength_min``; ``None``
        (default): the spectrum's :func:`default_band`.
    n_frequencies : int
        Number of harmonics :math:`N_f`, 1 to 1e6.

    References
    ----------
    .. [1] Muscolino, G. (2002), Dinamica delle strutture, McGraw-Hill (spectral
       representation, as cited by the paper, eq. 27).
    .. [2] Shinozuka, M., Deodatis, G. (1991), "Simulation of stochastic processes by spectral
       representation", Appl. Mech. Rev. 44(4), 191-204.
    """

    spectrum: str = "fra6"
    seed: int = 1
    wavelength_min: float | None = None
    wavelength_max: float | None = None
    n_frequencies: int = 1000
    _omega: np.ndarray = field(init=False, repr=False, compare=False)
    _amplitude: np.ndarray = field(init=False, repr=False, compare=False)
    _phase: np.ndarray = field(init=False, repr=False, compare=False)
    _coeff: np.ndarray = field(init=False, repr=False, compare=False)

    kind: ClassVar[str] = "random"
    is_random: ClassVar[bool] = True

    def __post_init__(self):
        info = spectrum_info(self.spectrum)
        seed = check_integer("seed", self.seed, low=0, high=2**63 - 1)
        lo = info.band[0] if self.wavelength_min is None else self.wavelength_min
        hi = info.band[1] if self.wavelength_max is None else self.wavelength_max
        lo, hi = check_band(lo, hi)
        n_f = check_integer("n_frequencies", self.n_frequencies, low=1, high=1_000_000)
        for attr, value in (
            ("spectrum", info.name),
            ("seed", seed),
            ("wavelength_min", lo),
            ("wavelength_max", hi),
            ("n_frequencies", n_f),
        ):
            object.__setattr__(self, attr, value)

        w_inf, w_sup = TWO_PI / hi, TWO_PI / lo
        d_omega = (w_sup - w_inf) / n_f
        omega = w_inf + (np.arange(1, n_f + 1) - 0.5) * d_omega
        amplitude = np.sqrt(2.0 * info.psd(omega) * d_omega)
        phase = np.random.default_rng(seed).uniform(0.0, TWO_PI, n_f)
        coeff = amplitude * np.exp(1j * phase)
        for arr in (omega, amplitude, phase, coeff):
            arr.setflags(write=False)
        object.__setattr__(self, "_omega", omega)
        object.__setattr__(self, "_amplitude", amplitude)
        object.__setattr__(self, "_phase", phase)
        object.__setattr__(self, "_coeff", coeff)

    @property
    def omega(self) -> np.ndarray:
        """Spatial angular frequencies :math:`\\Omega_k` [rad/m] (read-only)."""
        return self._omega

    @property
    def amplitude(self) -> np.ndarray:
        """Harmonic amplitudes :math:`\\sqrt{2 S(\\Omega_k)\\Delta\\Omega}` [m] (read-only)."""
        return self._amplitude

    @property
    def phase(self) -> np.ndarray:
        """Phases :math:`\\varphi_k` [rad] (read-only)."""
        return self._phase

    @property
    def d_omega(self) -> float:
        """Frequency step :math:`\\Delta\\Omega` [rad/m]."""
        return (TWO_PI / self.wavelength_min - TWO_PI / self.wavelength_max) / self.n_frequencies

    @property
    def std(self) -> float:
        """Standard deviation of the generated profile [m]: :math:`\\sqrt{\\sum a_k^2 / 2}`."""
        return float(np.sqrt(0.5 * np.sum(self._amplitude**2)))

    @property
    def shortest_wavelength(self) -> float:
        """Shortest wavelength of the band, :math:`\\lambda_{min}` [m]."""
        return self.wavelength_min

    def sample(self, x) -> np.ndarray:
        """Profile :math:`z_0(x)` [m] at track positions ``x`` [m] (any shape)."""
        xs = check_array_finite("x", x, "m")
        out = sum_of_sines(xs, float(self._omega[0]), self.d_omega, self._coeff)
        return out[()] if out.ndim == 0 else out

    def deviation(self, position, travelled, wheel_index) -> np.ndarray:
        """``Z0`` [m] at each wheel's own ``position``; ``travelled`` and ``wheel_index`` are
        checked but do not matter (every wheel runs over the same profile)."""
        pos, _, _ = evaluation_points(position, travelled, wheel_index)
        return sum_of_sines(pos, float(self._omega[0]), self.d_omega, self._coeff)

    def deviation_along(self, start, spacing: float, count: int) -> np.ndarray:
        """``Z0`` [m] under wheels rolling in equal steps (see
        :meth:`Irregularity.deviation_along`), by a chirp-z transform."""
        return sum_of_sines_along(start, spacing, count, float(self._omega[0]), self.d_omega,
                                  self._coeff)

    def describe(self) -> str:
        return (
            f"random profile {self.spectrum} ({spectrum_info(self.spectrum).label}), seed "
            f"{self.seed}, wavelengths {self.wavelength_min:g}-{self.wavelength_max:g} m, "
            f"std {self.std * 1e3:.2f} mm"
        )

    @property
    def label(self) -> str:
        """The spectrum name."""
        return self.spectrum
