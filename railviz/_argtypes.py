"""argparse ``type=`` converters and the help formatter shared by the command-line sub-commands.

Each converter rejects a bad value with :class:`argparse.ArgumentTypeError`, which argparse
prints as a one-line usage error with exit status 2, before anything runs.
:class:`DefaultsHelpFormatter` gives every option's ``--help`` line its default, spelt
``(default: X)`` in every sub-command.
"""

from __future__ import annotations

import argparse
import math

from railviz._validation import MAX_SAMPLES, MAX_VEHICLES
from railviz.parameters import FieldInfo, field_info
from railviz.track import Track

__all__ = ["DefaultsHelpFormatter", "integer", "from_field", "positive_int", "nonnegative_int", "jobs", "positive_float",
           "number", "samples", "modes", "vehicles", "track_length", "filter_cutoff", "out_path"]


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """Appends ``(default: X)`` to an option's help unless its text already states a default.

    Options without a value (flags), without a default (``None``) or hidden are left alone.
    """

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" in text or action.default in (None, False, argparse.SUPPRESS)
                or not action.option_strings or text == argparse.SUPPRESS):
            return text
        return f"{text} (default: %(default)s)"


def integer(low: int, high: int | None = None, *, allow: tuple = (), what: str = ""):
    """A converter accepting integers in ``[low, high]`` (and the values in ``allow``)."""
    rng = f">= {low}" if high is None else f"in [{low}, {high}]"
    text_of = what or f"an integer {rng}"

    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {text_of}, got {text!r}") from None
        if value in allow:
            return value
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be {text_of}, got {text!r}")
        return value

    return convert


def number(low: float | None = None, high: float | None = None, *, unit: str = "-",
           low_open: bool = False, allow_zero: bool = False, why: str = ""):
    """A converter accepting finite numbers in ``[low, high]`` (``(low, ...`` if ``low_open``).

    ``allow_zero`` also accepts 0 (e.g. "0: no filter"); ``why`` is added to the message.
    """
    lo = "" if low is None else ("(" if low_open else "[") + f"{low:g}"
    hi = "" if high is None else f"{high:g}]"
    rng = (f"in {lo}, {hi}" if low is not None and high is not None
           else f"> {low:g}" if low_open else f">= {low:g}" if low is not None
           else f"<= {high:g}" if high is not None else "finite")
    tail = f" ({why})" if why else ""

    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number [{unit}], got {text!r}") from None
        if allow_zero and value == 0.0:
            return 0.0
        bad = (not math.isfinite(value) or (low is not None and (value <= low if low_open
                                                                 else value < low))
               or (high is not None and value > high))
        if bad:
            raise argparse.ArgumentTypeError(f"must be {rng} [{unit}]{tail}, got {text!r}")
        return value

    return convert


def from_field(info: FieldInfo):
    """A converter accepting the valid range of a declared parameter (counts as integers)."""
    if info.integer:
        return integer(int(info.low), None if info.high is None else int(info.high))
    return number(info.low, info.high, unit=info.unit,
                  low_open=info.low is not None and not info.low_inclusive)


#: An integer >= 1.
positive_int = integer(1)
#: An integer >= 0.
nonnegative_int = integer(0)
#: A number of parallel jobs: >= 1, or -1 for all cores.
jobs = integer(1, allow=(-1,), what="a positive integer or -1 (all cores)")
#: Monte Carlo samples per case.
samples = integer(1, MAX_SAMPLES)
#: Rail mode count.
modes = from_field(field_info(Track, "mode_count"))
#: Vehicles in a train.
vehicles = integer(1, MAX_VEHICLES)
#: Length of a track section [m].
track_length = from_field(field_info(Track, "length"))
#: Low-pass cut-off of the accelerations [Hz]: 0 for none, else at least 1 Hz (a lower one
#: would filter away the response itself and makes the filter design singular).
filter_cutoff = number(1.0, None, unit="Hz", allow_zero=True, why="0: no filter")


def positive_float(text: str) -> float:
    """A finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not value > 0 or math.isinf(value):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def out_path(text: str) -> str:
    """A non-empty path (an empty one would write into the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a file or folder, got an empty path")
    if "\0" in text:
        raise argparse.ArgumentTypeError("must not contain a NUL character")
    return text
