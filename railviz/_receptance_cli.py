"""``railviz receptance`` and ``railviz decay-rate``: the track's frequency response.

::

    railviz receptance --track NAME [--rail-model euler|timoshenko] [--rail 60E1]
                       [--position midspan|sleeper|X] [--response-position ...]
                       [--fmin 20] [--fmax 3000] [--points 500] [--modes K] [--out FILE.csv]
    railviz decay-rate --track NAME [--rail-model ...] [--rail ...] [--position ...]
                       [--fmin 100] [--fmax 5000] [--points-per-band 12] [--modes K]
                       [--out FILE.csv]

Bad input prints one line ``railviz: error: ...`` and exits with status 2 (values are checked
here, not by argparse, so the message is one line); no partial file is left behind.
"""

from __future__ import annotations

import math

import numpy as np

import railviz
from railviz import presets
from railviz._files import atomic_write_csv
from railviz._validation import MAX_MODES
from railviz.frequency_response import RESONANCE_LABELS, resonances

__all__ = ["register"]


def _number(flag: str, text: str, low: float, high: float, unit: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{flag} must be a number in [{low:g}, {high:g}] [{unit}], "
                         f"got {text!r}") from None
    if not (math.isfinite(value) and low <= value <= high):
        raise ValueError(f"{flag} must be a number in [{low:g}, {high:g}] [{unit}], got {text!r}")
    return value


def _integer(flag: str, text, low: int, high: int) -> int:
    try:
        value = int(str(text))
    except ValueError:
        raise ValueError(f"{flag} must be an integer in [{low}, {high}], got {text!r}") from None
    if not low <= value <= high:
        raise ValueError(f"{flag} must be an integer in [{low}, {high}], got {text!r}")
    return value


def _position(flag: str, text: str):
    key = text.strip().lower()
    if key in ("midspan", "mid-span", "sleeper"):
        return key.replace("-", "")
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{flag} must be midspan, sleeper or a position [m], got {text!r}") from None


def _track(args):
    track = presets.track(args.track)
    if args.rail:
        track = track.replace(**presets.rail(args.rail).track_fields())
    changes = {"rail_model": args.rail_model}
    if args.modes is not None:
        changes["mode_count"] = _integer("--modes", args.modes, 1, MAX_MODES)
    return track.replace(**changes)


def _print_resonances(track) -> None:
    for key, value in resonances(track).items():
        print(f"  {RESONANCE_LABELS[key]:<48s} {value:8.1f} Hz")


def _cmd_receptance(args) -> int:
    fmin = _number("--fmin", args.fmin, 0.0, 1e5, "Hz")
    fmax = _number("--fmax", args.fmax, 0.0, 1e5, "Hz")
    if not fmax > fmin:
        raise ValueError(f"--fmax must be > --fmin ({fmin:g} Hz) [Hz], got {args.fmax!r}")
    points = _integer("--points", args.points, 2, 100_000)
    position = _position("--position", args.position)
    response = (None if args.response_position is None
                else _position("--response-position", args.response_position))
    track = _track(args)
    # Log-spaced from fmin (linear from 0 if fmin is 0: a log axis cannot start there).
    frequency = (np.geomspace(fmin, fmax, points) if fmin > 0
                 else np.linspace(0.0, fmax, points))
    result = railviz.receptance(track, frequency, position, response)
    if args.out:
        atomic_write_csv(args.out, result.to_dataframe())
    kind = "point" if result.is_point else "transfer"
    print(f"railviz {railviz.__version__}: {kind} receptance of {track.name} "
          f"({track.rail_model} rail, {result.n_modes} modes), force at "
          f"{result.force_position:.4g} m, response at {result.response_position:.4g} m")
    i = int(np.argmax(result.magnitude))
    print(f"  {'frequencies':<48s} {points} from {fmin:g} to {fmax:g} Hz")
    print(f"  {'static flexibility (lowest frequency)':<48s} {result.magnitude[0]:.4g} m/N")
    print(f"  {'largest receptance':<48s} {result.magnitude[i]:.4g} m/N at "
          f"{result.frequency[i]:.1f} Hz")
    _print_resonances(track)
    if args.out:
        print(f"  wrote {args.out}")
    return 0


def _cmd_decay_rate(args) -> int:
    fmin = _number("--fmin", args.fmin, 1.0, 1e5, "Hz")
    fmax = _number("--fmax", args.fmax, fmin, 1e5, "Hz")
    points = _integer("--points-per-band", args.points_per_band, 2, 200)
    track = _track(args)
    result = railviz.decay_rate(track, fmin=fmin, fmax=fmax,
                                position=_position("--position", args.position),
                                points_per_band=points)
    if args.out:
        atomic_write_csv(args.out, result.to_dataframe())
    span = abs(result.positions[-1] - result.positions[0])
    print(f"railviz {railviz.__version__}: decay rate of {track.name} ({track.rail_model} rail), "
          f"{len(result.positions)} positions over {span:.3g} m "
          f"(lower limit {result.lower_limit:.3g} dB/m)")
    for f, dr in zip(result.band_centre, result.decay_rate):
        print(f"  {f:8g} Hz  {dr:8.3f} dB/m")
    if args.out:
        print(f"  wrote {args.out}")
    return 0


def _common(p, fmin: str, fmax: str) -> None:
    p.add_argument("--track", default="alcamo-marsala", help=f"track preset {presets.track_names()}")
    p.add_argument("--rail-model", default="euler", metavar="euler|timoshenko",
                   help="beam theory of the rail (default: euler)")
    p.add_argument("--rail", default=None, metavar="PROFILE",
                   help=f"put this rail profile in the track {presets.rail_names()}")
    p.add_argument("--position", default="midspan", metavar="midspan|sleeper|X",
                   help="excitation point: mid-span, over a sleeper, or X metres (default: midspan)")
    p.add_argument("--fmin", default=fmin, help=f"lowest frequency [Hz] (default: {fmin})")
    p.add_argument("--fmax", default=fmax, help=f"highest frequency [Hz] (default: {fmax})")
    p.add_argument("--modes", default=None, help="number of rail modes (default: the track's)")
    p.add_argument("--out", default=None, metavar="FILE.csv", help="write a tidy CSV table")


def register(subparsers) -> None:
    """Add ``receptance`` and ``decay-rate`` to an argparse ``subparsers`` object."""
    rec = subparsers.add_parser(
        "receptance", help="point or transfer receptance of a track [m/N] over frequency",
        description="Receptance of the track model (the same as the time domain's), solved "
                    "directly at each frequency.")
    _common(rec, "20", "3000")
    rec.add_argument("--response-position", default=None, metavar="midspan|sleeper|X",
                     help="read the response here (transfer receptance; default: --position)")
    rec.add_argument("--points", default="500", help="number of frequencies, log-spaced")
    rec.set_defaults(func=_cmd_receptance)

    dec = subparsers.add_parser(
        "decay-rate", help="track decay rate [dB/m] by one-third-octave band (EN 15461 method)",
        description="Decay rate from transfer receptances along the rail, summed as in the "
                    "EN 15461 field measurement.")
    _common(dec, "100", "5000")
    dec.add_argument("--points-per-band", default="12", help="frequencies per band")
    dec.set_defaults(func=_cmd_decay_rate)
