"""Whether a run's time step and rail modes resolve the shortest wavelength of its irregularity.

At speed ``v`` a wavelength :math:`\\lambda` excites the contact at :math:`f = v/\\lambda`
[Hz]. The shortest wavelength of an irregularity (its ``shortest_wavelength``) sets the highest
such frequency, :math:`f_{max} = v / \\lambda_{min}`, and the run must resolve it:

- the time step: at least ``steps_per_period`` (default 10) steps per period,
  :math:`\\Delta t \\le \\lambda_{min} / (10\\,v)` (Newmark's average-acceleration rule then
  shifts the frequency of that harmonic by under 1 %);
- the rail modes: the highest modal frequency at least :math:`f_{max}`, or the rail cannot
  respond at the frequencies the irregularity drives;
- a low-pass filter of the reported accelerations below :math:`f_{max}` hides the top of the
  band (a note, not an error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railviz._validation import check_integer, check_positive
from railviz.units import m_s_to_kmh

__all__ = ["ResolutionLimit", "excitation_frequency", "limit_in_words", "resolution_check", "resolution_limits"]


def excitation_frequency(irregularity, speed: float) -> float:
    """Highest frequency the irregularity excites at a speed, :math:`v/\\lambda_{min}` [Hz].

    Parameters
    ----------
    irregularity : Irregularity or None
        Anything with a ``shortest_wavelength`` [m] attribute (missing: none).
    speed : float
        Running speed [m/s], > 0.

    Returns
    -------
    float
        [Hz]; 0.0 for a smooth rail or an irregularity without a shortest wavelength.
    """
    speed = check_positive("speed", speed, "m/s")
    wavelength = getattr(irregularity, "shortest_wavelength", math.inf)
    if irregularity is None or not math.isfinite(wavelength) or wavelength <= 0.0:
        return 0.0
    return speed / wavelength


@dataclass(frozen=True)
class ResolutionLimit:
    """One part of a run that cannot resolve its irregularity's shortest wavelength.

    Attributes
    ----------
    kind : str
        ``"time_step"``, ``"rail_modes"`` or ``"filter"``.
    wavelength : float
        Shortest wavelength of the irregularity, :math:`\\lambda_{min}` [m].
    speed : float
        Running speed [m/s].
    frequency : float
        Highest excited frequency, :math:`f_{max} = v/\\lambda_{min}` [Hz].
    value : float
        The run's setting: the time step [s] (``"time_step"``), the highest rail mode's
        frequency [Hz] (``"rail_modes"``) or the filter's cut-off [Hz] (``"filter"``).
    needed : float
        What would resolve the band, in the same unit: the largest time step [s], or
        :math:`f_{max}` [Hz] for the other two.
    steps_per_period : int
        Time steps required per period of :math:`f_{max}` [-].
    """

    kind: str
    wavelength: float
    speed: float
    frequency: float
    value: float
    needed: float
    steps_per_period: int

    @property
    def steps_given(self) -> float:
        """Time steps per period of :math:`f_{max}` the run's time step gives [-] (``"time_step"``)."""
        return 1.0 / (self.value * self.frequency)


def resolution_limits(irregularity, speed: float, dt: float, *,
                      highest_mode_frequency: float | None = None, rail_modes=None,
                      filter_cutoff: float | None = None,
                      steps_per_period: int = 10) -> list[ResolutionLimit]:
    """What a run cannot resolve of its irregularity's band, as numbers (empty: all is well).

    The parameters are those of :func:`resolution_check`, which gives the same limits in words.

    Returns
    -------
    list of ResolutionLimit
        At most one per kind, in the order time step, rail modes, filter.
    """
    dt = check_positive("dt", dt, "s")
    steps = check_integer("steps_per_period", steps_per_period, 2)
    f_max = excitation_frequency(irregularity, speed)
    if f_max == 0.0:
        return []
    common = dict(wavelength=float(irregularity.shortest_wavelength), speed=float(speed),
                  frequency=f_max, steps_per_period=steps)
    limits = []
    dt_needed = 1.0 / (steps * f_max)
    if dt > dt_needed * (1.0 + 1e-9):
        limits.append(ResolutionLimit("time_step", value=dt, needed=dt_needed, **common))
    if highest_mode_frequency is None and rail_modes is not None:
        highest_mode_frequency = float(np.max(rail_modes.angular_frequency)) / (2.0 * math.pi)
    if highest_mode_frequency is not None:
        f_modes = check_positive("highest_mode_frequency", highest_mode_frequency, "Hz")
        if f_modes < f_max:
            limits.append(ResolutionLimit("rail_modes", value=f_modes, needed=f_max, **common))
    if filter_cutoff is not None:
        cutoff = check_positive("filter_cutoff", filter_cutoff, "Hz")
        if cutoff < f_max:
            limits.append(ResolutionLimit("filter", value=cutoff, needed=f_max, **common))
    return limits


def resolution_check(irregularity, speed: float, dt: float, *,
                     highest_mode_frequency: float | None = None, rail_modes=None,
                     filter_cutoff: float | None = None,
                     steps_per_period: int = 10) -> list[str]:
    """What a run cannot resolve of its irregularity's band, in words (empty: all is well).

    Parameters
    ----------
    irregularity : Irregularity or None
        The run's irregularity (its ``shortest_wavelength`` [m] is read).
    speed : float
        Running speed [m/s], > 0.
    dt : float
        Time step [s], > 0.
    highest_mode_frequency : float or None, optional
        Natural frequency of the run's highest rail mode [Hz]; ``None`` skips the mode check.
    rail_modes : object or None, optional
        The run's rail modes, anything with an ``angular_frequency`` array [rad/s] (such as
        :class:`railviz.rail.RailModes`); its highest frequency is used when
        ``highest_mode_frequency`` is not given.
    filter_cutoff : float or None, optional
        Low-pass cut-off of the reported accelerations [Hz]; ``None``: unfiltered.
    steps_per_period : int, optional
        Time steps required per period of the highest excited frequency [-], >= 2.

    Returns
    -------
    list of str
        One plain sentence per problem, naming the wavelength, the frequency and the remedy
        (in SI units; :func:`resolution_limits` gives the numbers).
    """
    limits = resolution_limits(irregularity, speed, dt, highest_mode_frequency=highest_mode_frequency,
                               rail_modes=rail_modes, filter_cutoff=filter_cutoff,
                               steps_per_period=steps_per_period)
    return [limit_in_words(limit) for limit in limits]


def limit_in_words(limit: ResolutionLimit) -> str:
    """One plain sentence (SI units) saying what ``limit`` cannot resolve and the remedy.

    Parameters
    ----------
    limit : ResolutionLimit
        One limit of :func:`resolution_limits`.

    Returns
    -------
    str
    """
    where = (f"the shortest wavelength of the irregularity, {limit.wavelength * 1e3:.3g} mm, excites "
             f"{limit.frequency:.4g} Hz at {m_s_to_kmh(limit.speed):.4g} km/h")
    if limit.kind == "time_step":
        return (f"{where}: dt = {limit.value:g} s gives {limit.steps_given:.2g} steps per period "
                f"(needs {limit.steps_per_period}); use dt <= {limit.needed:.3g} s or leave the shorter "
                "wavelengths out")
    if limit.kind == "rail_modes":
        return (f"{where}, but the highest rail mode is at {limit.value:.4g} Hz: use "
                "more rail modes or leave the shorter wavelengths out")
    return (f"{where}, above the {limit.value:g} Hz low-pass filter of the reported "
            "accelerations: raise the filter to see the whole band")
