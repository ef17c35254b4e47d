"""Argument checks shared by all parameter objects.

Every check raises :class:`ValueError` with a message that names the parameter, the value it got
and the valid range, e.g. ``rail_pad_stiffness must be > 0 [N/m], got -1.0``.
"""

from __future__ import annotations

import math
import re
from numbers import Real

import numpy as np

__all__ = [
    "RailvizWarning",
    "MAX_VEHICLES",
    "MAX_MODES",
    "MAX_TRACK_LENGTH",
    "MAX_SAMPLES",
    "MAX_TASKS",
    "MAX_SPEED",
    "check_positive",
    "check_nonnegative",
    "check_finite",
    "check_in_range",
    "check_integer",
    "check_array_finite",
    "without_file_content",
]


# Upper limits on the size of a request, each with its reason. They are checked before anything
# is allocated, so that no request a user can type takes a shared machine's memory or hours of
# its time by accident; docs/reliability.md lists them.

#: Most vehicles in one train [-]: 200 wheels, whose contact problem is solved every time step
#: (a dense nw x nw Newton system), on a track of at most :data:`MAX_TRACK_LENGTH`.
MAX_VEHICLES = 50
#: Most rail modes ``K`` [-]: the modal rail's matrices are dense (K x sleepers); 5,000 modes
#: resolve half-wavelengths of 0.3 m on a 1,500 m section, far beyond the model's validity.
MAX_MODES = 5000
#: Longest track section [m]: the default mode count ``2 l / l_s`` must stay within
#: :data:`MAX_MODES` for sleeper spacings down to 0.6 m, and the dense system matrices (order
#: ``K + 2 N`` ~ 6.7 per metre) then already take about 2 GB.
MAX_TRACK_LENGTH = 1500.0
#: Most Monte Carlo samples per case [-]: 100,000 samples give a mean to about 0.3 % of the
#: spread; more only lengthens the run (and the study folder holds one record per sample).
MAX_SAMPLES = 100_000
#: Most tasks (cases x samples) in one study [-]: each is a record file in the study folder and
#: a row held in memory, and 100,000 runs of the paper's case take about a core-day.
MAX_TASKS = 100_000
#: Highest running speed [m/s] (720 km/h): twice the fastest wheel-on-rail trains; beyond, the
#: run's time steps per sleeper bay fall below what resolves the sleeper-passing excitation.
MAX_SPEED = 200.0


class RailvizWarning(UserWarning):
    """Warning issued by railviz (the test suite turns these into errors)."""


def _as_float(name: str, value, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise ValueError(f"{name} must be a real number [{unit}], got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite [{unit}], got {value!r}")
    return value


def check_finite(name: str, value, unit: str = "-") -> float:
    """Return ``value`` as float after checking it is a finite real number."""
    return _as_float(name, value, unit)


def check_positive(name: str, value, unit: str = "-") -> float:
    """Return ``value`` as float after checking ``0 < value < inf``."""
    value = _as_float(name, value, unit)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0 [{unit}], got {value!r}")
    return value


def check_nonnegative(name: str, value, unit: str = "-") -> float:
    """Return ``value`` as float after checking ``0 <= value < inf``."""
    value = _as_float(name, value, unit)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0 [{unit}], got {value!r}")
    return value


def check_in_range(
    name: str,
    value,
    low: float,
    high: float,
    unit: str = "-",
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
) -> float:
    """Return ``value`` as float after checking it lies in the given interval."""
    value = _as_float(name, value, unit)
    ok_low = value >= low if low_inclusive else value > low
    ok_high = value <= high if high_inclusive else value < high
    if not (ok_low and ok_high):
        lo = "[" if low_inclusive else "("
        hi = "]" if high_inclusive else ")"
        raise ValueError(f"{name} must be in {lo}{low:g}, {high:g}{hi} [{unit}], got {value!r}")
    return value


def check_integer(name: str, value, low: int = 1, high: int | None = None) -> int:
    """Return ``value`` as int after checking it is an integer in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, (float, np.floating)) and float(value).is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if value < low or (high is not None and value > high):
        rng = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be an integer in {rng}, got {value!r}")
    return value


def check_array_finite(name: str, values, unit: str = "-") -> np.ndarray:
    """Return ``values`` as a float array after checking every entry is finite."""
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].ravel()[0]
        raise ValueError(f"all entries of {name} must be finite [{unit}], got {bad!r}")
    return arr


# "PATH, line N: problem ..., got 'the line'" -> keep the place and the problem only.
_FILE_LINE = re.compile(r"^(?P<head>.*?, line \d+: [^:']*?)(?:, got|:)\s.*$", re.S)


def without_file_content(message: str) -> str:
    """An error message about a file with any quoted content of the file removed.

    Messages of the profile reader quote the offending line; a study, a command or a server
    must not echo the content of a file the user only named, which may not be a profile at
    all (``/etc/shadow``).
    """
    m = _FILE_LINE.match(message)
    if m:
        return m.group("head").rstrip(" ,") + " (content not shown)"
    return message
