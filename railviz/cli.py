"""Command-line interface: ``railviz simulate``, ``railviz presets``, ``railviz study``,
``railviz sensitivity``, ``railviz receptance``, ``railviz decay-rate``, ``railviz app``.

Bad input prints one line ``railviz: error: ...`` and exits with status 2; no partial output
file is left behind (results are written to a temporary file and renamed when complete).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import sys
import textwrap
import warnings

from tqdm import tqdm

import railviz
from railviz import _argtypes as argtypes
from railviz import _receptance_cli as receptance_cli
from railviz import irregularity as irr
from railviz import presets
from railviz._files import atomic_write_csv
from railviz._validation import without_file_content
from railviz._warnings import one_line
from railviz.app import _cli as app_cli
from railviz.parameters import SPEED, field_info
from railviz.sensitivity import _cli as sensitivity_cli
from railviz.studies import _cli as study_cli
from railviz.units import kmh_to_m_s, m_s_to_kmh

__all__ = ["main", "build_parser"]

#: The running speed as ``--speed-kmh`` takes it: the limit of :data:`railviz.parameters.SPEED`.
_SPEED_KMH = dataclasses.replace(SPEED, name="--speed-kmh", unit="km/h",
                                 high=float(m_s_to_kmh(SPEED.high)))
_MODES = field_info(railviz.Track, "mode_count")
_LENGTH = field_info(railviz.Track, "length")


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def _irregularity_from_args(args):
    parts = []
    if args.irregularity and args.irregularity != "none":
        parts.append(irr.RandomProfile(args.irregularity, seed=args.seed))
    if args.profile:
        try:
            parts.append(irr.MeasuredProfile.from_csv(args.profile))
        except ValueError as exc:  # never echo the content of a file that is not a profile
            raise CliError(without_file_content(str(exc))) from None
    for text in args.dip or []:
        parts.append(irr.parse_dip(text))
    for text in args.wheel_flat or []:
        parts.append(irr.parse_wheel_flat(text))  # radius from the vehicle unless given
    for text in args.roughness or []:
        parts.append(irr.parse_roughness(text))
    for text in args.corrugation or []:
        parts.append(irr.parse_corrugation(text))
    if not parts:
        return None
    total = parts[0]
    for p in parts[1:]:
        total = total + p
    return total


def _observe_list(text):
    """``--observe 10,32.2`` -> [10.0, 32.2] (None if not given)."""
    if text is None:
        return None
    values = []
    for part in text.split(","):
        try:
            values.append(float(part))
        except ValueError:
            raise CliError(f"--observe must be positions in metres separated by commas, "
                           f"got {text!r}") from None
    return values


#: The simulate() parameters an error may name, as the options that set them.
_OPTION_OF = {"length": "--track-length", "start": "--start", "stop": "--stop", "end_distance": "--end-distance",
              "observe": "--observe", "dt": "--dt", "filter_cutoff": "--filter",
              "spacing": "--spacing", "n_modes": "--modes", "spectrum": "--irregularity"}


def _in_option_words(message: str) -> str:
    """An error of ``simulate`` that names a parameter, naming the option instead.

    ``spacing[0] must be ...`` becomes ``--spacing must be ...``: each option sets one value.
    """
    head, sep, rest = message.partition(" ")
    name = head.partition("[")[0]
    message = f"{_OPTION_OF[name]}{sep}{rest}" if name in _OPTION_OF else message
    # the remedies a refused section length names, as options
    return message.replace("fit_length=True", "--fit-length").replace("start/stop or observe",
                                                                      "--start/--stop or --observe")


def _filter_option(value):
    """``--filter``: none given -> the run's default ("auto"), 0 -> unfiltered, else [Hz]."""
    if value is None:
        return "auto"
    return None if value <= 0 else value


def _run_simulation(args):
    """The run the options ask for."""
    _SPEED_KMH.check(args.speed_kmh)
    vehicle = presets.vehicle(args.vehicle)
    track = presets.track(args.track)
    train = railviz.Train.of(vehicle, args.vehicles, args.spacing)
    if args.track_length is not None:
        track = track.replace(length=args.track_length, mode_count=None)
    # --fit-length lengthens any section, and a whole train gets the preset's section
    # lengthened by whole sleeper bays (to the --observe points too); a --track-length is run
    # as given, or refused if too short.
    if args.fit_length or (args.vehicles > 1 and args.track_length is None):
        fit_length = True
    else:
        fit_length = False if args.track_length is not None else None
    return railviz.simulate(
        train, track, kmh_to_m_s(args.speed_kmh), _irregularity_from_args(args), dt=args.dt,
        n_modes=args.modes, initial=args.initial, filter_cutoff=_filter_option(args.filter),
        progress=not args.quiet, observe=_observe_list(args.observe), start=args.start, stop=args.stop,
        end_distance=args.end_distance, fit_length=fit_length,
    )


def _cmd_simulate(args) -> int:
    try:
        result = _run_simulation(args)
    except ValueError as exc:
        raise CliError(_in_option_words(str(exc))) from None
    if args.out:
        atomic_write_csv(args.out, result.to_dataframe())
    print(f"railviz {railviz.__version__}: {result.description['vehicle']} on "
          f"{result.description['track']} at {args.speed_kmh:g} km/h, irregularity: "
          f"{result.description['irregularity']}")
    for note in result.description["resolution"]:
        print(f"  note: {note}")
    for name, (value, unit) in result.summary().items():
        if isinstance(value, float):
            text = f"{value:.4g}"
        else:
            text = str(value)
        print(f"  {name:<28s} {text} {unit if unit != '-' else ''}".rstrip())
    if len(result.points) > 1 or args.observe is not None:
        for p in result.points:
            m = result.maxima(position=p.position)
            print(f"  at {p.position:g} m (sleeper {p.sleeper} at {p.sleeper_position:g} m): "
                  f"rail acceleration {m['rail_acceleration_m_s2']:.4g} m/s^2, "
                  f"rail displacement {m['rail_displacement_m']:.4g} m, "
                  f"rail-sleeper force {m['rail_sleeper_force_N']:.4g} N")
    rep = result.report
    print(f"  {'steps':<28s} {rep.steps} (dt = {rep.dt:g} s, {rep.n_modes} modes, "
          f"{rep.contact_iterations / max(rep.steps, 1):.2f} contact iterations/step, "
          f"{'converged' if rep.converged else 'NOT converged'})")
    if args.out:
        print(f"  wrote {args.out}")
    return 0


#: What a parameter left at ``None`` means, for ``railviz presets NAME``.
_DEFAULT_RULES = {
    "sleeper_count": "all that fit from first_sleeper on (n_sleepers below)",
    "mode_count": "round(2 l / l_s) (n_modes below)",
    "hertz_constant": "from the wheel and rail head radii (below)",
    "ballast_mass": "none: a two-layer track",
    "rail_area": "m_r / 7850 kg/m^3",
    "rail_second_moment": "EI / 210 GPa",
}


def _format_value(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _print_preset(name: str) -> None:
    """One preset: its source, its parameters with units, then the values derived from them."""
    model = presets.get(name)
    kind = "vehicle" if isinstance(model, presets.Vehicle) else "track"
    print(f"{model.name}  ({kind})")
    for line in textwrap.wrap(model.source, width=92):
        print(f"  {line}")
    print("  parameters")
    for f in dataclasses.fields(model):
        if f.name in ("name", "source"):
            continue
        value = getattr(model, f.name)
        info = field_info(model, f.name)
        unit = info.unit if info is not None else "-"
        if value is None:
            text, note = "default", _DEFAULT_RULES.get(f.name, "")
        else:
            text, note = _format_value(value), ""
        print(f"    {f.name:<32s} {text:>12s}  {unit:<8s} {note}".rstrip())
    print("  derived")
    for key, (value, unit, meaning) in presets.derived(model).items():
        print(f"    {key:<32s} {_format_value(value):>12s}  {unit:<8s} {meaning}".rstrip())


def _cmd_presets(args) -> int:
    if args.name:
        _print_preset(args.name)
        return 0
    for kind, names in (("vehicles", presets.vehicle_names()), ("tracks", presets.track_names())):
        print(kind)
        for name in names:
            source = presets.get(name).source.split(". ")[0].rstrip(".")
            print(f"  {name:<22s} {source}")
    print("railviz presets NAME shows one preset's parameters and derived values.")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``railviz`` command."""
    parser = argparse.ArgumentParser(
        prog="railviz",
        description="Vertical dynamic interaction of railway vehicles and track.",
    )
    parser.add_argument("--version", action="version", version=f"railviz {railviz.__version__}")
    # Every subcommand's --help shows the defaults.
    sub = parser.add_subparsers(
        dest="command", required=True,
        parser_class=functools.partial(argparse.ArgumentParser,
                                       formatter_class=argtypes.DefaultsHelpFormatter))

    sim = sub.add_parser("simulate", help="run one vehicle or train over a track")
    sim.add_argument("--vehicle", default="ALn688", help=f"vehicle preset {presets.vehicle_names()}")
    sim.add_argument("--vehicles", type=argtypes.vehicles, default=1,
                     help="number of vehicles in the train (identical, coupled end to end)")
    sim.add_argument("--spacing", type=float, default=None,
                     help="distance between vehicle centres [m] (default: vehicle length)")
    sim.add_argument("--track", default="alcamo-marsala", help=f"track preset {presets.track_names()}")
    sim.add_argument("--track-length", type=argtypes.track_length, default=None,
                     help=f"override the track section's length l [m], {_LENGTH.range_text}")
    sim.add_argument("--fit-length", action="store_true",
                     help="lengthen the section by whole sleeper bays (same build-up) if it is "
                          "too short for every wheel to pass the observation points inside "
                          "the measuring window; a preset at its own length is lengthened so "
                          "anyway, a --track-length too short is refused without this")
    sim.add_argument("--speed-kmh", type=float, default=90.0,
                     help=f"running speed V [km/h], {_SPEED_KMH.range_text}")
    sim.add_argument("--irregularity", default="none",
                     help=f"random profile spectrum, one of {irr.spectrum_names()} or none")
    sim.add_argument("--seed", type=int, default=1, help="seed of the random profile's phases")
    sim.add_argument("--profile", default=None,
                     help="CSV file of chainage [m] and vertical deviation [m] (added)")
    sim.add_argument("--dip", action="append", metavar="depth=D,length=L,position=X",
                     help="cosine dip or dipped joint, values in metres (repeatable)")
    sim.add_argument("--wheel-flat", action="append", metavar="depth=D,length=L,wheel=J",
                     help="wheel flat on one wheel, metres, wheel 0-based (repeatable)")
    sim.add_argument("--roughness", action="append", nargs="?", const="",
                     metavar="rail=NAME,wheel=NAME,seed=S,offset=DB,wavelength_min=M",
                     help="random short-wave wheel/rail roughness from one-third-octave "
                          f"spectra {irr.roughness_spectrum_names()} (repeatable)")
    sim.add_argument("--corrugation", action="append",
                     metavar="wavelength=W,depth=D[,length=L,position=X]",
                     help="rail corrugation, metres; periodic without length (repeatable)")
    sim.add_argument("--dt", type=argtypes.positive_float, default=None,
                     help="time step [s] (default: 1e-4, or shorter when the irregularity's "
                          "shortest wavelength needs it: 10 steps a period of V/lambda_min)")
    sim.add_argument("--modes", type=argtypes.modes, default=None,
                     help=f"{_MODES.description} {_MODES.symbol}, {_MODES.range_text} "
                          "(default: the track's, round(2 l / l_s))")
    sim.add_argument("--initial", choices=["static", "rest"], default="static",
                     help="start from static equilibrium (default) or from rest as the paper")
    sim.add_argument("--filter", type=argtypes.filter_cutoff, default=None,
                     help="low-pass cut-off for accelerations [Hz] (0: none; default: 500, or "
                          "1.5 V/lambda_min when the irregularity excites higher)")
    sim.add_argument("--observe", default=None, metavar="X[,X...]",
                     help="observation points along the rail [m], comma-separated "
                          "(default: mid-track)")
    sim.add_argument("--start", type=float, default=None,
                     help="front wheel position at the start of the run [m] (default: last "
                          "wheel one sleeper spacing from the rail's start)")
    sim.add_argument("--stop", type=float, default=None,
                     help="front wheel position at the end of the run [m] (default: one "
                          "sleeper spacing before the rail's end)")
    sim.add_argument("--end-distance", type=float, default=None,
                     help="least distance of every wheel from the rail ends in the measuring "
                          "window of the maxima [m] (default: 2 pi characteristic lengths)")
    sim.add_argument("--out", type=argtypes.out_path, default=None,
                     help="write the time histories to this CSV file")
    sim.add_argument("--no-progress", action="store_true", dest="quiet", help="no progress bar")
    sim.add_argument("--quiet", action="store_true", dest="quiet", help=argparse.SUPPRESS)
    sim.set_defaults(func=_cmd_simulate)

    pre = sub.add_parser(
        "presets", help="list presets, or show one preset's parameters and derived values",
        description="Without NAME: list the vehicle and track presets. With NAME: the preset's "
                    "source, its parameters with units, and the values derived from them "
                    "(static wheel load and Hertz constant; sleepers, modes, degrees of "
                    "freedom and characteristic length of a track).")
    pre.add_argument("name", nargs="?", default=None, metavar="NAME",
                     help=f"preset name, one of {presets.vehicle_names() + presets.track_names()}"
                          " (case and -/_ insensitive)")
    pre.set_defaults(func=_cmd_presets)

    for module in (study_cli, sensitivity_cli, receptance_cli, app_cli):
        module.register(sub)
    return parser


class _OneLineWarnings:
    """Shows each distinct warning once, as ``railviz: warning: ...``, without a source line.

    A study checks each of its cases, and many cases may raise the same warning: the user
    needs to read it once.
    """

    def __init__(self):
        self.shown: set[str] = set()

    def __call__(self, message, category, filename, lineno, file=None, line=None):
        text = one_line(message)
        if text not in self.shown:
            self.shown.add(text)
            # tqdm.write puts the line above a progress bar instead of through it
            tqdm.write(f"railviz: warning: {text}", file=sys.stderr if file is None else file)


def main(argv=None) -> int:
    """Entry point of the ``railviz`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _OneLineWarnings()
            return int(args.func(args) or 0)
    except (ValueError, OSError, CliError) as exc:
        print(f"railviz: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("railviz: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print("railviz: error: out of memory; ask for less (a shorter track, fewer modes, "
              "vehicles or samples)", file=sys.stderr)
        return 1
    except RuntimeError as exc:  # e.g. SimulationDivergedError
        print(f"railviz: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
