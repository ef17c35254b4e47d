"""Unit conversions between SI and the display units railway engineers use.

railviz works in SI throughout (m, s, kg, N). These factors and functions are the one place
where a display unit meets SI; each factor says how many SI units one display unit is, so that
``value_si = value_display * FACTOR`` and ``value_display = value_si / FACTOR``.

>>> kmh_to_m_s(90.0)
25.0
>>> m_s_to_kmh(25.0)
90.0
>>> round(to_mm(0.0021), 6)
2.1
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "KMH",
    "MM",
    "UM",
    "KN",
    "MN_PER_M",
    "KN_S_PER_M",
    "US",
    "TONNE",
    "kmh_to_m_s",
    "m_s_to_kmh",
    "mm_to_m",
    "to_mm",
    "kn_to_n",
    "to_kn",
    "mn_per_m_to_n_per_m",
    "to_mn_per_m",
    "roughness_level_to_rms",
    "rms_to_roughness_level",
]

#: Metres per second in one km/h [m/s per km/h].
KMH = 1.0 / 3.6
#: Metres in one millimetre [m per mm].
MM = 1.0e-3
#: Metres in one micrometre [m per µm]; also the reference roughness ``r0`` of the roughness
#: level in dB (EN 15610, ISO 3095).
UM = 1.0e-6
#: Newtons in one kilonewton [N per kN].
KN = 1.0e3
#: N/m in one MN/m (stiffness) [N/m per MN/m].
MN_PER_M = 1.0e6
#: N s/m in one kN s/m (damping) [N s/m per kN s/m].
KN_S_PER_M = 1.0e3
#: Seconds in one microsecond [s per µs].
US = 1.0e-6
#: Kilograms in one tonne [kg per t].
TONNE = 1.0e3

# One function per direction and quantity, alike on purpose: each is a plain, documented
# function (units in its docstring, found by name in the API reference) rather than one made
# by a factory.


def kmh_to_m_s(speed_kmh):
    """Speed in km/h to m/s.

    Parameters
    ----------
    speed_kmh : float or array_like
        Speed [km/h].

    Returns
    -------
    float or ndarray
        Speed [m/s].
    """
    return speed_kmh * KMH


def m_s_to_kmh(speed):
    """Speed in m/s to km/h.

    Parameters
    ----------
    speed : float or array_like
        Speed [m/s].

    Returns
    -------
    float or ndarray
        Speed [km/h].
    """
    return speed / KMH


def mm_to_m(length_mm):
    """Length in mm to m.

    Parameters
    ----------
    length_mm : float or array_like
        Length [mm].

    Returns
    -------
    float or ndarray
        Length [m].
    """
    return length_mm * MM


def to_mm(length):
    """Length in m to mm.

    Parameters
    ----------
    length : float or array_like
        Length [m].

    Returns
    -------
    float or ndarray
        Length [mm].
    """
    return length / MM


def kn_to_n(force_kn):
    """Force in kN to N.

    Parameters
    ----------
    force_kn : float or array_like
        Force [kN].

    Returns
    -------
    float or ndarray
        Force [N].
    """
    return force_kn * KN


def to_kn(force):
    """Force in N to kN.

    Parameters
    ----------
    force : float or array_like
        Force [N].

    Returns
    -------
    float or ndarray
        Force [kN].
    """
    return force / KN


def mn_per_m_to_n_per_m(stiffness_mn_m):
    """Stiffness in MN/m to N/m.

    Parameters
    ----------
    stiffness_mn_m : float or array_like
        Stiffness [MN/m].

    Returns
    -------
    float or ndarray
        Stiffness [N/m].
    """
    return stiffness_mn_m * MN_PER_M


def to_mn_per_m(stiffness):
    """Stiffness in N/m to MN/m.

    Parameters
    ----------
    stiffness : float or array_like
        Stiffness [N/m].

    Returns
    -------
    float or ndarray
        Stiffness [MN/m].
    """
    return stiffness / MN_PER_M


def roughness_level_to_rms(level_db):
    """Roughness level in dB re 1 µm to the RMS roughness in the band [m].

    ``L = 20 log10(r_rms / r0)`` with ``r0 = 1 µm`` (EN 15610), so ``r_rms = r0 10^(L/20)``.

    Parameters
    ----------
    level_db : float or array_like
        Roughness level [dB re 1 µm].

    Returns
    -------
    float or ndarray
        RMS roughness in the band [m].
    """
    out = UM * np.power(10.0, np.asarray(level_db, dtype=float) / 20.0)
    return float(out) if out.ndim == 0 else out


def rms_to_roughness_level(rms):
    """RMS roughness in a band [m] to its level in dB re 1 µm.

    Parameters
    ----------
    rms : float
        RMS roughness [m], > 0.

    Returns
    -------
    float
        Roughness level [dB re 1 µm].
    """
    if not rms > 0.0:
        raise ValueError(f"rms must be > 0 [m], got {rms!r}")
    return 20.0 * math.log10(rms / UM)
