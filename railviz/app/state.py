"""GUI-free state of the railviz dashboard.

:class:`SimulationControls` holds every control of the dashboard in *display* units (km/h, mm,
MN/m, kN s/m, µs). It converts them to SI exactly once, in :func:`build_inputs`, builds the
railviz model objects from the presets and checks the run against the server's
:class:`RunBudget`. There is no physics here: the app converts units and calls the public API
(``railviz.simulate``, ``railviz.presets``, ``railviz.irregularity``, ``railviz.fit_track``).

The same object works in a script, a notebook and the served app::

    controls = SimulationControls(speed_kmh=120)
    outcome = run_settings(controls.settings())   # never raises for bad input
    outcome.result.dynamic_factor

Hard ``bounds`` reject values that can never make sense (a negative stiffness); ``softbounds``
set the slider range. :meth:`SimulationControls.try_set` is what a typed value goes through: a
value out of range is refused with a message in the control's unit and nothing changes.
Wheels are numbered from 1 (the front wheel of the first vehicle) everywhere in the app; the
command line's ``--wheel-flat ... wheel=J`` and :class:`railviz.irregularity.WheelFlat` count
from 0.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import param

import railviz
from railviz import irregularity as rv_irregularity
from railviz import presets
from railviz._validation import MAX_MODES, MAX_VEHICLES
from railviz.parameters import SPEED
from railviz.simulation import run_layout
from railviz.units import KMH, KN, KN_S_PER_M, MM, MN_PER_M, US, m_s_to_kmh

__all__ = [
    "SimulationControls", "SimulationInputs", "RunOutcome", "RunCancelled", "RunBudget",
    "BudgetExceeded", "SIMULATION_PARAMETERS", "TRACK_PARAMETERS", "build_inputs", "run_inputs",
    "run_settings", "unused_parameters", "summarize", "spectrum_families", "describe_settings",
    "DEFAULT_BUDGET", "resolution_notes", "Quantity", "unit_of", "title_of",
]

log = logging.getLogger("railviz.app")

# --- unit conversion: display units meet SI through railviz.units -------------------------------------

DEFAULT_VEHICLE = "ALn688"
DEFAULT_TRACK = "alcamo-marsala"
DEFAULT_SPECTRUM = "fra6"
NO_IRREGULARITY = "none"
DEFECTS = ["none", "dipped joint", "wheel flat"]
OFF = "off"
#: Roughness spectra offered by the dashboard: label -> registry name.
ROUGHNESS_SPECTRA = {"off": OFF, "ISO 3095 limit (noise test track)": "iso3095"}
CORRUGATION = [OFF, "periodic", "isolated"]
UM_PER_M = 1.0e6  # µm per m


# --- irregularity spectra -------------------------------------------------------------------------
def spectrum_families() -> dict[str, dict[str, str]]:
    """The spectra of railviz's registry grouped as ``{family: {class: name}}``.

    ``{"fra": {"1": "fra1", ...}, "german": {"low": "german-low", ...}, "sncf": {"": "sncf"}}``
    (:func:`railviz.irregularity.spectrum_families`).
    """
    return rv_irregularity.spectrum_families()


def _spectrum_name(family: str, cls: str) -> str | None:
    if family == NO_IRREGULARITY:
        return None
    classes = spectrum_families().get(family)
    if not classes:
        raise ValueError(f"Irregularity spectrum: unknown family {family!r}")
    if cls not in classes:
        valid = ", ".join(c or "(none)" for c in classes)
        raise ValueError(f"Track class {cls!r} is not defined for the {family} spectrum (valid: {valid})")
    return classes[cls]


def _family_label(family: str) -> str:
    """The family's name for people, e.g. 'FRA' (from the spectrum registry)."""
    name = next(iter(spectrum_families().get(family, {}).values()), None)
    return rv_irregularity.spectrum_info(name).family_label if name else family


_FAMILIES = spectrum_families()
_DEFAULT_FAMILY, _DEFAULT_CLASS = next(((f, c) for f, cs in _FAMILIES.items() for c, n in cs.items()
                                        if n == DEFAULT_SPECTRUM), (NO_IRREGULARITY, ""))


# --- what each track preset fills: parameter -> (Track attribute, SI per display unit) ---------
TRACK_PARAMETERS: dict[str, tuple[str, float]] = {
    "rail_pad_stiffness_MN_m": ("rail_pad_stiffness", MN_PER_M),
    "rail_pad_damping_kNs_m": ("rail_pad_damping", KN_S_PER_M),
    "subgrade_stiffness_MN_m": ("subgrade_stiffness", MN_PER_M),
    "subgrade_damping_kNs_m": ("subgrade_damping", KN_S_PER_M),
}
#: Controls a track preset fills (besides the four above).
PRESET_FILLED = (*TRACK_PARAMETERS, "n_modes", "joint_position_m", "corrugation_position_m")


def _preset_display_values(track_name: str) -> dict[str, float]:
    track = presets.track(track_name)
    values = {}
    for name, (attribute, scale) in TRACK_PARAMETERS.items():
        values[name] = _round_sig(getattr(track, attribute) / scale)
    values["joint_position_m"] = round(track.length / 2.0, 1)
    values["corrugation_position_m"] = round(track.length / 2.0, 1)
    values["n_modes"] = int(track.n_modes)
    return values


def _round_sig(value: float, digits: int = 6) -> float:
    if value == 0 or not math.isfinite(value):
        return value
    return round(value, digits - 1 - int(math.floor(math.log10(abs(value)))))


def _nice_range(attribute: str, scale: float) -> tuple[float, float]:
    """A slider range covering every track preset: a fifth of the smallest to 3x the largest, one digit."""
    values = [getattr(presets.track(n), attribute) / scale for n in presets.track_names()]
    values = [v for v in values if v > 0 and math.isfinite(v)] or [1.0]
    low, high = min(values) / 5.0, max(values) * 3.0
    low_exp, high_exp = 10.0 ** math.floor(math.log10(low)), 10.0 ** math.floor(math.log10(high))
    return math.floor(low / low_exp) * low_exp, math.ceil(high / high_exp) * high_exp


_DEFAULTS = _preset_display_values(DEFAULT_TRACK)
_SOFT = {name: _nice_range(attr, scale) for name, (attr, scale) in TRACK_PARAMETERS.items()}


class Quantity(param.Number):
    """A number control in a unit: its declaration is the one place that unit is stated.

    The label shown is ``"<label> [<unit>]"``; :func:`unit_of` and :func:`title_of` give the
    two parts back (messages, sweep axes, the one-line description of a run), so a unit is
    never read back out of a label.

    Parameters
    ----------
    default : float, optional
        The value at start, in ``unit``.
    unit : str, optional
        The display unit of the value, e.g. ``"km/h"`` ('' for a pure number).
    label : str, optional
        The control's name for people, without the unit, e.g. ``"Speed"``; needed with a
        unit.
    **params
        Any other argument of :class:`param.Number` (``bounds``, ``softbounds``, ``step``,
        ``doc``), in ``unit``.

    Raises
    ------
    ValueError
        If a unit is given without a label.
    """

    __slots__ = ["unit"]
    _slot_defaults = dict(param.Number._slot_defaults, unit="")

    def __init__(self, default=param.Undefined, *, unit=param.Undefined, label=param.Undefined, **params):
        self.unit = unit
        if unit not in (param.Undefined, ""):
            if label in (param.Undefined, None):  # the label is where the page shows the unit
                raise ValueError(f"a Quantity in {unit!r} needs a label, got {label!r}")
            label = f"{label} [{unit}]"
        super().__init__(default=default, label=label, **params)


def _track_number(name: str, label: str, unit: str, doc: str) -> Quantity:
    """A fastener or ground control: the default track's value, a slider over every preset's."""
    low = 0.0 if "damping" in name else 1e-3  # a stiffness must stay positive, a damping may be 0
    return Quantity(default=_DEFAULTS[name], bounds=(low, 1e6 if low else 1e5), softbounds=_SOFT[name],
                    label=label, unit=unit, doc=doc)


#: The rail models of :class:`railviz.Track` (``rail_model``), by their name in the sidebar.
RAIL_MODELS = {"Euler–Bernoulli (the paper's)": "euler", "Timoshenko (shear, rotary inertia)": "timoshenko"}

# Parameters whose change needs a new simulation.
SIMULATION_PARAMETERS = [
    "vehicle", "n_vehicles", "track", "speed_kmh",
    *TRACK_PARAMETERS, "rail_model",
    "spectrum", "spectrum_class", "seed",
    "roughness", "roughness_level_dB", "roughness_shortest_mm",
    "corrugation", "corrugation_wavelength_mm", "corrugation_depth_um", "corrugation_length_m",
    "corrugation_position_m",
    "defect", "joint_depth_mm", "joint_length_m", "joint_position_m",
    "flat_depth_mm", "flat_length_mm", "flat_wheel",
    "dt_us", "n_modes", "filter_Hz", "initial",
]

_DEFECT_PARAMETERS = {
    "dipped joint": {"joint_depth_mm", "joint_length_m", "joint_position_m"},
    "wheel flat": {"flat_depth_mm", "flat_length_mm", "flat_wheel"},
}
_ROUGHNESS_PARAMETERS = {"roughness_level_dB", "roughness_shortest_mm"}
_CORRUGATION_PARAMETERS = {"corrugation_wavelength_mm", "corrugation_depth_um", "corrugation_length_m",
                           "corrugation_position_m"}


def unused_parameters(settings: dict) -> set[str]:
    """Parameters that do not enter the run with these settings.

    E.g. a joint's depth when the defect is a wheel flat: changing them alone needs no new
    simulation.

    Parameters
    ----------
    settings : dict
        The controls in display units, as :meth:`SimulationControls.settings` gives them
        (every name of :data:`SIMULATION_PARAMETERS`).

    Returns
    -------
    set of str
        Names of :data:`SIMULATION_PARAMETERS` the run ignores.
    """
    unused = set().union(*(names for defect, names in _DEFECT_PARAMETERS.items()
                           if defect != settings["defect"]))
    if settings["spectrum"] == NO_IRREGULARITY:
        unused.add("spectrum_class")
        if settings["roughness"] == OFF:
            unused.add("seed")  # the seed draws the random profile and the roughness
    if settings["roughness"] == OFF:
        unused |= _ROUGHNESS_PARAMETERS
    if settings["corrugation"] == OFF:
        unused |= _CORRUGATION_PARAMETERS
    elif settings["corrugation"] == "periodic":
        unused |= {"corrugation_length_m", "corrugation_position_m"}
    return unused


# --- the server's budget per run ----------------------------------------------------------------
class BudgetExceeded(ValueError):
    """A run larger than the server's :class:`RunBudget` allows."""


@dataclass(frozen=True)
class RunBudget:
    """Largest run one dashboard visitor may start, so that no visitor can hold the server.

    Parameters
    ----------
    max_vehicles : int
        Vehicles in the train [-].
    max_track_length_m : float
        Length of the track section, after lengthening for a train [m].
    max_steps : int
        Time steps of one run [-].
    max_seconds : float
        Wall time after which a run is stopped [s].
    heavy_work : float
        Runs above this many step-DOFs (steps x degrees of freedom) count as heavy: at most
        all workers but one take heavy runs, so a light run always finds a worker [-].
    """

    max_vehicles: int = 6
    max_track_length_m: float = 400.0
    max_steps: int = 400_000
    max_seconds: float = 120.0
    heavy_work: float = 3.0e7

    def describe(self) -> str:
        """The budget in one sentence, for the page."""
        return (f"Each run on this server is limited to {self.max_vehicles} vehicles, "
                f"{self.max_track_length_m:g} m of track, {self.max_steps:,} time steps and "
                f"{self.max_seconds:g} s of computing.")

    def work(self, inputs: "SimulationInputs") -> float:
        """Step-DOFs of a run: steps x degrees of freedom [-] (a proxy for its cost).

        Parameters
        ----------
        inputs : SimulationInputs
            The run (:func:`build_inputs`).

        Returns
        -------
        float
            ``steps * (K + 2 N + 10 V)`` [-]: rail modes, sleepers and ballast masses, vehicles.
        """
        return float(inputs.steps) * (inputs.track.n_modes + 2 * inputs.track.n_sleepers
                                      + 10 * len(inputs.train.vehicles))

    def check(self, inputs: "SimulationInputs") -> None:
        """Raise :class:`BudgetExceeded`, in the controls' units, if the run is too large.

        Parameters
        ----------
        inputs : SimulationInputs
            The run (:func:`build_inputs`).

        Raises
        ------
        BudgetExceeded
            If the train has more vehicles, the section is longer [m] or the run has more time
            steps than this budget allows; the message says which and what to change.
        """
        n = len(inputs.train.vehicles)
        if n > self.max_vehicles:
            raise BudgetExceeded(f"Vehicles in the train: this server runs at most {self.max_vehicles} "
                                 f"vehicles, got {n}")
        if inputs.track.length > self.max_track_length_m:
            raise BudgetExceeded(f"Track: this server runs sections of at most {self.max_track_length_m:g} m, "
                                 f"this train needs {inputs.track.length:.0f} m")
        if inputs.steps > self.max_steps:
            raise BudgetExceeded(
                f"This run needs {inputs.steps:,} time steps, more than the {self.max_steps:,} this server "
                "allows: raise the speed or the time step")


DEFAULT_BUDGET = RunBudget()


@dataclass(frozen=True)
class SimulationInputs:
    """The railviz objects and options of one run, in SI units.

    Attributes
    ----------
    train : railviz.Train
        The train.
    track : railviz.Track
        The track section, lengthened for a long train.
    speed : float
        Running speed [m/s].
    irregularity : railviz.irregularity object or None
        The vertical profile under the wheels (None: a smooth rail).
    options : dict
        Keyword arguments of :func:`railviz.simulate`: ``dt`` [s], ``initial`` and
        ``filter_cutoff`` [Hz].
    steps : int
        Time steps of the run [-].
    """

    train: Any  # railviz.Train
    track: Any  # railviz.Track (lengthened for a long train)
    speed: float  # [m/s]
    irregularity: Any  # railviz.irregularity object or None
    options: dict  # keyword arguments of railviz.simulate (dt [s], initial)
    steps: int = 0  # time steps of the run

    @property
    def n_wheels(self) -> int:
        return 4 * len(self.train.vehicles)


@dataclass(frozen=True)
class RunOutcome:
    """What one run produced: a Result, or a message for the page saying why not.

    A run from a worker process carries, instead of the Result (8 MB), its key numbers
    (``summary``, as :func:`summarize` gives them) and its plot-ready curves (``series``,
    :class:`railviz.app.plots.RunSeries`); :meth:`compact` makes that form.

    Attributes
    ----------
    settings : dict
        The controls in display units, as run.
    result : railviz.Result or None
        The run's Result; None on error or in the compact form.
    error : str or None
        Why the run failed, for the page (None: it succeeded).
    elapsed : float
        Wall time of building and running [s].
    label : str
        The settings in one line (:func:`describe_settings`).
    notes : tuple of str
        What the run cannot resolve, in the controls' units (:func:`resolution_notes`).
    summary : dict or None
        Key numbers ``{name: (value, unit)}`` in the compact form.
    series : railviz.app.plots.RunSeries or None
        Plot-ready curves in the compact form.
    """

    settings: dict  # the controls in display units, as run
    result: Any = None  # railviz Result, None on error or in the compact form
    error: str | None = None
    elapsed: float = 0.0  # [s] wall time of building and running
    label: str = ""
    notes: tuple = ()  # what the run cannot resolve, in the controls' units (resolution_notes)
    summary: dict | None = None  # key numbers, {name: (value, unit)}
    series: Any = None  # plot-ready curves (railviz.app.plots.RunSeries)

    @property
    def ok(self) -> bool:
        return (self.result is not None or self.series is not None) and self.error is None

    def compact(self, series) -> "RunOutcome":
        """This successful run with its key numbers and ``series`` in place of the Result.

        The compact form is what a worker process hands to the server: a few hundred kB
        instead of the Result's megabytes.

        Parameters
        ----------
        series : railviz.app.plots.RunSeries
            The run's plot-ready curves (:func:`railviz.app.plots.run_series` of the Result).

        Returns
        -------
        RunOutcome
            A copy with ``result`` None, ``summary`` set (:func:`summarize`, display units)
            and ``series`` set; settings, label, notes and elapsed time unchanged.

        Raises
        ------
        AttributeError
            If this outcome has neither a Result nor a summary (a failed run).
        """
        return dataclasses.replace(self, result=None, summary=summarize(self), series=series)


def _bounds_text(p: param.Parameter, unit: str) -> str:
    low, high = p.bounds if p.bounds is not None else (None, None)
    unit = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f"from {low:g} to {high:g}{unit}"
    if low is not None:
        return f"at least {low:g}{unit}"
    return f"at most {high:g}{unit}" if high is not None else "any number"


def unit_of(p: param.Parameter) -> str:
    """The display unit of a control, as its declaration states it.

    Parameters
    ----------
    p : param.Parameter
        A control, e.g. ``SimulationControls.param.speed_kmh``.

    Returns
    -------
    str
        ``"km/h"`` for the speed; '' for a control without a unit (a choice, a count, a seed).
    """
    return getattr(p, "unit", "") or ""


def title_of(p: param.Parameter) -> str:
    """A control's label without its unit: ``"Speed"`` for ``"Speed [km/h]"``.

    Parameters
    ----------
    p : param.Parameter
        A control.

    Returns
    -------
    str
        The label as declared (:class:`Quantity`), or the parameter's name if it has none.
    """
    label, unit = p.label or p.name or "", unit_of(p)
    return label.removesuffix(f" [{unit}]") if unit else label


class SimulationControls(param.Parameterized):
    """Controls of one dashboard session, in engineering units.

    A change of ``track`` fills the fastener, ground, mode-count, joint-position and
    corrugated-stretch-centre controls from that preset and says in :attr:`notice` which
    edited values it replaced; :meth:`reset` restores them. A change of spectrum family keeps
    the class chosen before in that family. Each parameter's ``doc`` says what it is, in the
    words of its tooltip on the page.

    Parameters
    ----------
    **params
        Values of the controls, in display units; those of a track preset that are not given
        come from the preset of ``track``.
    """

    # vehicle and train
    vehicle = param.Selector(
        default=DEFAULT_VEHICLE, objects=presets.vehicle_names(), label="Vehicle",
        doc="The railcar: ALn688 (Italian diesel railcar, 46 t), C62A (freight wagon) or ETR500 "
            "(high-speed power car).")
    n_vehicles = param.Integer(
        # the slider spans what a server with the default budget runs; more can be typed
        default=1, bounds=(1, MAX_VEHICLES), softbounds=(1, RunBudget.max_vehicles), label="Vehicles in the train",
        doc="How many identical vehicles are coupled; typical 1 (a railcar) to 6 (a short train).")
    # track
    track = param.Selector(
        default=DEFAULT_TRACK, objects=presets.track_names(), label="Track",
        doc="The track build-up: the paper's Alcamo–Marsala line or a UIC60 track with rigid or "
            "elastic fasteners on sand or clay. Choosing one fills the fastener and ground values.")
    speed_kmh = Quantity(
        default=90.0, bounds=(1.0, m_s_to_kmh(SPEED.high)), softbounds=(10.0, 400.0), step=5.0,
        label="Speed", unit="km/h",
        doc="Running speed; typical 60–160 km/h on a regional line, up to 300 km/h high speed.")
    rail_pad_stiffness_MN_m = _track_number(
        "rail_pad_stiffness_MN_m", "Fastener stiffness", "MN/m",
        "How stiff the rail pad under each rail seat is; typical 100 MN/m (elastic pad) to 1000 MN/m "
        "(rigid fastening).")
    rail_pad_damping_kNs_m = _track_number(
        "rail_pad_damping_kNs_m", "Fastener damping", "kN·s/m",
        "How much the rail pad dissipates; typical 20–80 kN·s/m.")
    subgrade_stiffness_MN_m = _track_number(
        "subgrade_stiffness_MN_m", "Ground stiffness", "MN/m",
        "Stiffness of the ground under one sleeper; typical 50–100 MN/m for clay, 200–300 MN/m for a "
        "stiff sand.")
    subgrade_damping_kNs_m = _track_number(
        "subgrade_damping_kNs_m", "Ground damping", "kN·s/m",
        "How much the ground under one sleeper dissipates; typical 30–90 kN·s/m.")
    # irregularity
    spectrum = param.Selector(
        default=_DEFAULT_FAMILY,
        objects={**{_family_label(f): f for f in _FAMILIES}, "none (smooth rail)": NO_IRREGULARITY},
        label="Irregularity spectrum",
        doc="The family of published roughness spectra the random track profile is drawn from, or "
            "a perfectly smooth rail.")
    spectrum_class = param.Selector(
        # Every class of every spectrum, so that any pair can be passed to the constructor;
        # each instance narrows the list to the classes of its spectrum.
        default=_DEFAULT_CLASS, objects=list(dict.fromkeys(c for f in _FAMILIES.values() for c in f)) or [""],
        label="Track class",
        doc="How rough the track is within the family: FRA class 1 is the roughest, 6 the smoothest; "
            "German low or high disturbance.")
    seed = param.Integer(
        default=1, bounds=(0, 2**32 - 1), label="Seed",
        doc="Which random profile of the spectrum (and of the roughness) is drawn; the same seed gives "
            "the same profile.")
    roughness = param.Selector(
        default=OFF, objects=ROUGHNESS_SPECTRA, label="Short-wave roughness",
        doc="Fine unevenness of the rail head, wavelengths from a few millimetres to 40 cm, the kind "
            "measured for rolling noise: off, or the roughness limit of the standard pass-by noise test "
            "track (a smooth, well-ground rail). It makes the rail ring at hundreds of hertz.")
    # The number controls below look alike on purpose: each declaration is the one place that
    # holds its control's range, slider span, step, unit and help text.
    roughness_level_dB = Quantity(
        default=0.0, bounds=(-40.0, 40.0), softbounds=(-20.0, 30.0), step=1.0,
        label="Roughness above the limit", unit="dB",
        doc="Raises every band of the roughness spectrum (levels in dB re 1 µm) by this much; 0 is the "
            "limit itself, about 0.9 µm RMS in the 6.3 cm band. A freshly ground rail is 5–10 dB below "
            "it, a rough rail 10–20 dB above; +6 dB doubles the roughness.")
    roughness_shortest_mm = Quantity(
        default=10.0, bounds=(3.0, 400.0), softbounds=(3.0, 100.0), step=1.0,
        label="Shortest roughness wavelength", unit="mm",
        doc="Bands of shorter wavelength are left out. The contact patch of a real wheel, about "
            "10–15 mm long, smooths out the shorter ones; the spectrum runs from 3 mm to 400 mm.")
    corrugation = param.Selector(
        default=OFF, objects=CORRUGATION, label="Rail corrugation",
        doc="A regular wave worn into the rail head: off, along the whole track (periodic), or over a "
            "stretch of it (isolated).")
    # (alike on purpose, as the roughness controls above: one declaration per control)
    corrugation_wavelength_mm = Quantity(
        default=50.0, bounds=(5.0, 2000.0), softbounds=(10.0, 300.0), step=1.0,
        label="Corrugation wavelength", unit="mm",
        doc="Distance from one crest to the next; typical 30–80 mm (short pitch, on straight fast lines) "
            "to 150–300 mm (long pitch, on curves). The train hears it at speed ÷ wavelength.")
    corrugation_depth_um = Quantity(
        default=20.0, bounds=(0.1, 5000.0), softbounds=(1.0, 200.0), step=1.0,
        label="Corrugation depth", unit="µm",
        doc="Depth from crest to trough; typical 10–100 µm (0.01–0.1 mm). Deeper than about 50 µm it "
            "is heard as a roar and usually ground away.")
    corrugation_length_m = Quantity(
        default=5.0, bounds=(0.01, 10_000.0), softbounds=(0.5, 30.0), step=0.5,
        label="Corrugated stretch", unit="m",
        doc="Length of an isolated corrugated stretch, rounded to whole waves; typical a few metres.")
    corrugation_position_m = Quantity(
        default=_DEFAULTS["corrugation_position_m"], bounds=(0.0, 10_000.0), softbounds=(0.0, 200.0),
        step=0.5, label="Corrugated stretch centre", unit="m",
        doc="Where the middle of an isolated corrugated stretch is, from the start of the track section.")
    defect = param.Selector(default="none", objects=DEFECTS, label="Discrete defect",
                            doc="A dipped rail joint or a flat spot on one wheel, added to the random "
                                "profile.")
    joint_depth_mm = Quantity(default=2.0, bounds=(0.01, 50.0), softbounds=(0.1, 10.0), step=0.1,
                              label="Joint dip depth", unit="mm",
                              doc="How deep the rail dips at the joint; typical 1–5 mm.")
    joint_length_m = Quantity(default=0.6, bounds=(0.01, 20.0), softbounds=(0.1, 3.0), step=0.05,
                              label="Joint dip length", unit="m",
                              doc="Length of the dip along the rail; typical 0.5–1 m.")
    joint_position_m = Quantity(default=_DEFAULTS["joint_position_m"], bounds=(0.0, 10_000.0),
                                softbounds=(0.0, 200.0), step=0.5, label="Joint position", unit="m",
                                doc="Where the middle of the dip is, measured from the start of "
                                    "the track section.")
    flat_depth_mm = Quantity(default=0.5, bounds=(0.01, 20.0), softbounds=(0.1, 3.0), step=0.1,
                             label="Wheel flat depth", unit="mm",
                             doc="How deep the flat spot is; typical 0.3–1 mm. At most length² / "
                                 "(16 × wheel radius).")
    flat_length_mm = Quantity(default=80.0, bounds=(1.0, 1000.0), softbounds=(20.0, 300.0), step=5.0,
                              label="Wheel flat length", unit="mm",
                              doc="Length of the flat spot along the wheel; typical 40–100 mm.")
    flat_wheel = param.Integer(default=1, bounds=(1, 80), softbounds=(1, 8), label="Wheel with the flat",
                               doc="Which wheel has the flat, counted from the front of the train "
                                   "(1 = first wheel).")
    # advanced
    dt_us = Quantity(default=100.0, bounds=(0.1, 100_000.0), softbounds=(10.0, 1000.0), step=10.0,
                     label="Time step", unit="µs",
                     doc="Time between two computed instants; 100 µs resolves the track up to about "
                         "1.5 kHz. Smaller is more accurate and slower.")
    n_modes = param.Integer(default=_DEFAULTS["n_modes"], bounds=(1, MAX_MODES), softbounds=(10, 600), step=10,
                            label="Rail modes",
                            doc="How many bending shapes describe the rail; the track preset gives "
                                "two per sleeper bay. More is more accurate and slower.")
    filter_Hz = Quantity(
        default=500.0, bounds=(1.0, 100_000.0), softbounds=(100.0, 5000.0), step=50.0,
        label="Acceleration filter", unit="Hz",
        doc="The rail, sleeper and wheel accelerations are low-pass filtered at this frequency, as a "
            "measuring chain is; typical 500 Hz for track dynamics, 2000–5000 Hz to see the pinned–pinned "
            "resonance near 1 kHz. It must stay below half the sampling rate (5000 Hz at 100 µs).")
    rail_model = param.Selector(
        default="euler", objects=RAIL_MODELS, label="Rail model",
        doc="How the rail bends: as an Euler–Bernoulli beam (the paper's), or as a Timoshenko beam, "
            "which adds shear deformation and rotary inertia; they differ above about 500 Hz (the "
            "pinned–pinned resonance is lower with Timoshenko).")
    initial = param.Selector(default="static", objects=["static", "rest"], label="Initial state",
                             doc="'static': start with the train resting on the deflected track; "
                                 "'rest': start undeformed, as the paper did (a start-up transient).")
    notice = param.String(default="", doc="What the last preset or scenario change set or reset.")

    def __init__(self, **params):
        super().__init__(**params)
        # The class given (or the default, FRA's 6) is remembered only for a family that has it:
        # SimulationControls(spectrum="none") or (spectrum="german") then start on that
        # family's own default class.
        classes = spectrum_families().get(self.spectrum, {"": ""})
        self._last_class = {self.spectrum: self.spectrum_class} if self.spectrum_class in classes else {}
        # Fill from the track preset whatever the caller did not set explicitly.
        self._fill_from_track(skip=set(params))
        self._update_classes()

    # -- typed values ----------------------------------------------------------------------------
    def try_set(self, name: str, value) -> str:
        """Set a control from a typed value; '' if done, else why it was refused.

        A refused value changes nothing. The message gives the allowed range in the control's
        unit, e.g. ``"Speed: -5 km/h refused; allowed from 1 to 720 km/h."``.

        Parameters
        ----------
        name : str
            The control, e.g. ``"speed_kmh"``.
        value : object
            The value as typed (text or number, in the control's unit) or chosen.

        Returns
        -------
        str
            '' if the value was set, else why it was refused.

        Raises
        ------
        KeyError
            If ``name`` is not a control.
        """
        p = self.param[name]
        unit, label = unit_of(p), title_of(p)
        if isinstance(p, param.Number):
            try:
                number = float(value)
            except (TypeError, ValueError):
                return f"{label}: {value!r} is not a number; allowed {_bounds_text(p, unit)}."
            if isinstance(p, param.Integer) and number != int(number):
                return f"{label}: {number:g} refused, a whole number is needed; allowed {_bounds_text(p, unit)}."
            low, high = p.bounds if p.bounds is not None else (None, None)
            if not math.isfinite(number) or (low is not None and number < low) or (
                    high is not None and number > high):
                return f"{label}: {number:g} {unit} refused; allowed {_bounds_text(p, unit)}.".replace("  ", " ")
            value = int(number) if isinstance(p, param.Integer) else number
        try:
            setattr(self, name, value)
        except ValueError:
            return f"{label}: {value!r} is not one of the choices."
        return ""

    # -- presets ---------------------------------------------------------------------------------
    @param.depends("track", watch=True)
    def _on_track(self):
        self._fill_from_track(report=True)

    def _fill_from_track(self, skip=(), report=False):
        values = {k: v for k, v in _preset_display_values(self.track).items() if k not in skip}
        length = presets.track(self.track).length
        self.param.joint_position_m.softbounds = (0.0, float(length))
        self.param.corrugation_position_m.softbounds = (0.0, float(length))
        changed = [(k, getattr(self, k), v) for k, v in values.items() if getattr(self, k) != v]
        self.param.update(values)
        if report and changed:
            parts = [f"{self.param[k].label} {old:g} → {new:g}" for k, old, new in changed]
            self.notice = f"The {self.track} preset set: " + "; ".join(parts) + "."

    @param.depends("n_vehicles", watch=True, on_init=True)
    def _on_train(self):
        # The wheel-flat slider spans the train's wheels (4 per vehicle).
        self.param.flat_wheel.softbounds = (1, max(2, 4 * self.n_vehicles))

    def reset(self):
        """Restore the fastener, ground, mode-count, joint and corrugation positions of the track preset."""
        self._fill_from_track(report=True)

    def preset_values(self) -> dict[str, float]:
        """The values the current track preset gives to the controls (display units)."""
        return _preset_display_values(self.track)

    def edited(self) -> list[str]:
        """Controls the preset fills whose value differs from the preset's (display units)."""
        return [k for k, v in self.preset_values().items() if getattr(self, k) != v]

    @param.depends("spectrum", watch=True)
    def _update_classes(self):
        classes = list(spectrum_families().get(self.spectrum, {"": ""}))
        self.param.spectrum_class.objects = classes
        if self.spectrum_class not in classes or self._last_class.get(self.spectrum, self.spectrum_class) != \
                self.spectrum_class:
            # The class chosen before in this family; else the smoothest (FRA 6) or the first level.
            default = classes[-1] if all(c.isdigit() for c in classes) else classes[0]
            self.spectrum_class = self._last_class.get(self.spectrum, default)

    @param.depends("spectrum_class", watch=True)
    def _remember_class(self):
        self._last_class[self.spectrum] = self.spectrum_class

    # -- running ---------------------------------------------------------------------------------
    def settings(self) -> dict:
        """A snapshot of the simulation parameters (display units), safe to use from a thread."""
        return {name: getattr(self, name) for name in SIMULATION_PARAMETERS}

    def build(self, budget: RunBudget | None = None) -> SimulationInputs:
        """Build the railviz objects of the current settings (:func:`build_inputs`).

        Parameters
        ----------
        budget : RunBudget, optional
            The server's limits; None checks none.

        Returns
        -------
        SimulationInputs

        Raises
        ------
        ValueError
            With a message for the user, in the controls' units (:class:`BudgetExceeded` for
            a run over ``budget``).
        """
        return build_inputs(self.settings(), budget)

    def max_time_step_us(self) -> float | None:
        """Largest time step railviz accepts for the current train and track [µs] (None if unknown)."""
        try:
            train, track = _train_and_track(self.settings())
            return railviz.max_time_step(train, track) / US
        except Exception:  # noqa: BLE001 - an invalid combination has no limit to show
            return None


def describe_settings(settings: dict) -> str:
    """The settings in one line, e.g. 'ALn688 on alcamo-marsala at 90 km/h, FRA 6, seed 1'.

    Parameters
    ----------
    settings : dict
        The controls in display units, as :meth:`SimulationControls.settings` gives them
        (every name of :data:`SIMULATION_PARAMETERS`).

    Returns
    -------
    str
        Train, track, speed [km/h], irregularity and defects, a rail model other than Euler's,
        and each fastener or ground value that differs from the track preset's.
    """
    n = settings["n_vehicles"]
    train = settings["vehicle"] if n == 1 else f"{n} × {settings['vehicle']}"
    irr = "smooth rail" if settings["spectrum"] == NO_IRREGULARITY else (
        f"{_family_label(settings['spectrum'])} {settings['spectrum_class']}".strip()
        + f", seed {settings['seed']}")
    if settings.get("roughness", OFF) != OFF:
        level = settings["roughness_level_dB"]
        irr += f" + roughness ISO 3095{f' {level:+g} dB' if level else ''}"
    if settings.get("corrugation", OFF) != OFF:
        irr += (f" + {settings['corrugation']} corrugation {settings['corrugation_wavelength_mm']:g} mm, "
                f"{settings['corrugation_depth_um']:g} µm")
    if settings["defect"] == "dipped joint":
        irr += f" + dipped joint {settings['joint_depth_mm']:g} mm"
    elif settings["defect"] == "wheel flat":
        irr += f" + flat {settings['flat_depth_mm']:g} mm on wheel {settings['flat_wheel']}"
    text = f"{train} on {settings['track']} at {settings['speed_kmh']:g} km/h, {irr}"
    if settings.get("rail_model", "euler") != "euler":
        text += f", {settings['rail_model'].capitalize()} rail"
    changed = [k for k, v in _preset_display_values(settings["track"]).items()
               if k in TRACK_PARAMETERS and not math.isclose(settings[k], v)]
    for k in changed:
        text += f", {title_of(SimulationControls.param[k]).lower()} {settings[k]:g}"
    return text


@contextlib.contextmanager
def _context(what: str):
    """Prefix a model's ValueError with the control group it came from."""
    try:
        yield
    except ValueError as exc:
        raise ValueError(f"{what}: {exc}") from None


def _train_and_track(s: dict):
    vehicle = presets.vehicle(s["vehicle"])
    train = railviz.Train.of(vehicle, int(s["n_vehicles"]))
    preset = presets.track(s["track"])
    shown = _preset_display_values(s["track"])
    changes = {attr: float(s[name]) * scale for name, (attr, scale) in TRACK_PARAMETERS.items()
               if not math.isclose(float(s[name]), shown[name], rel_tol=1e-12)}  # else the exact preset
    track = dataclasses.replace(preset, mode_count=int(s["n_modes"]),
                                rail_model=s.get("rail_model", preset.rail_model), **changes)
    if train.n_vehicles > 1:  # a train runs on the same build-up, lengthened (as simulate does)
        track = railviz.fit_track(track, train)  # every wheel passes mid-track
    return train, track


def _on_track(what: str, position: float, track) -> float:
    if not 0.0 <= position <= track.length:
        raise ValueError(f"{what} must lie on the track, from 0 to {track.length:g} m, got {position:g} m")
    return float(position)


def _irregularity(s: dict, track, vehicle, n_wheels: int):
    """The irregularity of the settings: random profile + roughness + corrugation + a defect (or None)."""
    parts = []
    spectrum = _spectrum_name(s["spectrum"], s["spectrum_class"])
    if spectrum is not None:
        parts.append(rv_irregularity.RandomProfile(spectrum=spectrum, seed=int(s["seed"])))
    if s["roughness"] != OFF:
        with _context("Short-wave roughness"):
            parts.append(rv_irregularity.RoughnessProfile(
                rail=s["roughness"], seed=int(s["seed"]), level_offset=float(s["roughness_level_dB"]),
                wavelength_min=float(s["roughness_shortest_mm"]) * MM))
    if s["corrugation"] != OFF:
        isolated = s["corrugation"] == "isolated"
        depth_limit_um = rv_irregularity.DIP_MAX_SLOPE * s["corrugation_wavelength_mm"] * MM / math.pi * UM_PER_M
        if s["corrugation_depth_um"] > depth_limit_um:
            raise ValueError(f"Corrugation depth: {s['corrugation_depth_um']:g} µm is too deep for a "
                             f"{s['corrugation_wavelength_mm']:g} mm wavelength; allowed up to {depth_limit_um:.4g} µm")
        position = _on_track("Corrugated stretch centre", s["corrugation_position_m"], track) if isolated else None
        with _context("Corrugation"):
            parts.append(rv_irregularity.Corrugation(
                wavelength=s["corrugation_wavelength_mm"] * MM, depth=s["corrugation_depth_um"] / UM_PER_M,
                length=float(s["corrugation_length_m"]) if isolated else None, position=position))
    if s["defect"] == "dipped joint":
        position = _on_track("Joint position", s["joint_position_m"], track)
        with _context("Dipped joint"):
            parts.append(rv_irregularity.DippedJoint(
                depth=s["joint_depth_mm"] * MM, length=float(s["joint_length_m"]), position=position))
    elif s["defect"] == "wheel flat":
        if not 1 <= s["flat_wheel"] <= n_wheels:
            raise ValueError(f"Wheel with the flat must be from 1 to {n_wheels} (the train has "
                             f"{n_wheels} wheels), got {s['flat_wheel']}")
        limit_mm = (s["flat_length_mm"] * MM) ** 2 / (16.0 * vehicle.wheel_radius) / MM
        if s["flat_depth_mm"] > limit_mm:
            raise ValueError(f"Wheel flat depth: {s['flat_depth_mm']:g} mm is deeper than a flat of "
                             f"{s['flat_length_mm']:g} mm can be on this wheel; allowed up to {limit_mm:.3g} mm")
        with _context("Wheel flat"):
            parts.append(rv_irregularity.WheelFlat(
                depth=s["flat_depth_mm"] * MM, length=s["flat_length_mm"] * MM,
                wheel=int(s["flat_wheel"]) - 1, wheel_radius=vehicle.wheel_radius))
    irregularity = None
    for part in parts:
        irregularity = part if irregularity is None else irregularity + part
    return irregularity


def build_inputs(settings: dict, budget: RunBudget | None = None) -> SimulationInputs:
    """Convert display-unit settings to SI, build the railviz objects and check the budget.

    Parameters
    ----------
    settings : dict
        The controls in display units, as :meth:`SimulationControls.settings` gives them
        (every name of :data:`SIMULATION_PARAMETERS`).
    budget : RunBudget, optional
        The server's limits; None checks none.

    Returns
    -------
    SimulationInputs
        The run's train, track, speed, irregularity and options, in SI units.

    Raises
    ------
    ValueError
        For a value or a combination the model rejects; the message names the control and
        speaks its unit. :class:`BudgetExceeded` for a run larger than ``budget``.
    """
    s = settings
    train, track = _train_and_track(s)
    vehicle = train.vehicles[0]
    n_wheels = 4 * int(s["n_vehicles"])
    dt = float(s["dt_us"]) / 1e6  # [s]; a division keeps 100 µs exactly 1e-4 s
    dt_max = railviz.max_time_step(train, track)
    if dt > dt_max:
        raise ValueError(f"Time step: {s['dt_us']:g} µs is too large for this train and track; "
                         f"allowed up to {math.floor(dt_max / US):g} µs")

    irregularity = _irregularity(s, track, vehicle, n_wheels)
    speed = float(s["speed_kmh"]) * KMH  # [m/s]
    with _context("Speed"):
        _, steps, _ = run_layout(train, track, speed, dt)
    nyquist = 0.5 / dt
    if not float(s["filter_Hz"]) < nyquist:
        raise ValueError(f"Acceleration filter: {s['filter_Hz']:g} Hz is too high for a {s['dt_us']:g} µs time "
                         f"step; allowed below {nyquist:g} Hz (half the sampling rate)")
    inputs = SimulationInputs(train=train, track=track, speed=speed, irregularity=irregularity,
                              options={"dt": dt, "initial": s["initial"], "filter_cutoff": float(s["filter_Hz"])},
                              steps=int(steps))
    if budget is not None:
        budget.check(inputs)
    return inputs


class RunCancelled(Exception):
    """Raised by a progress callback to abandon a run (a newer request superseded it)."""


class RunTimedOut(RunCancelled):
    """Raised by a progress callback when a run exceeds its wall-time budget."""


def run_inputs(inputs: SimulationInputs, callback=None):
    """Run :func:`railviz.simulate` on built inputs (may raise).

    Parameters
    ----------
    inputs : SimulationInputs
        The run (:func:`build_inputs`).
    callback : callable, optional
        ``callback(fraction_done)``, called between chunks of steps with the fraction done
        [-]; raising :class:`RunCancelled` in it abandons the run.

    Returns
    -------
    railviz.Result
        The run's time histories and maxima.

    Raises
    ------
    RunCancelled
        From ``callback``.
    railviz.SimulationDivergedError
        If the time integration diverges.
    """
    return railviz.simulate(inputs.train, inputs.track, inputs.speed, inputs.irregularity,
                            callback=callback, **inputs.options)


def run_settings(settings: dict, callback=None, budget: RunBudget | None = None) -> RunOutcome:
    """Build and run; any failure becomes a message in the outcome (the app keeps working).

    Parameters
    ----------
    settings : dict
        The controls in display units, as :meth:`SimulationControls.settings` gives them
        (every name of :data:`SIMULATION_PARAMETERS`).
    callback : callable, optional
        ``callback(fraction_done)`` between chunks of steps (see :func:`run_inputs`).
    budget : RunBudget, optional
        The server's limits; None checks none.

    Returns
    -------
    RunOutcome
        The Result and what the run cannot resolve, or the error message for the page (bad
        input, over the budget, diverged, failed); the wall time either way [s].

    Raises
    ------
    RunCancelled
        Raised by ``callback`` (also :class:`RunTimedOut`): the only exception that
        propagates.
    """
    start = time.perf_counter()
    label = describe_settings(settings)
    try:
        inputs = build_inputs(settings, budget)
        if inputs.track.length != presets.track(settings["track"]).length:
            label += f" (section lengthened to {inputs.track.length:g} m for the train)"
        result = run_inputs(inputs, callback)
        notes = tuple(resolution_notes(result))
    except RunCancelled:
        raise
    except BudgetExceeded as exc:
        error = f"Too large for this server: {exc}"
    except railviz.SimulationDivergedError as exc:
        error = f"The simulation diverged: {exc}. Try a smaller time step or values closer to the preset."
    except ValueError as exc:
        error = f"Invalid input: {exc}"
    except Exception as exc:  # noqa: BLE001 - the page must survive whatever the solver does
        log.exception("simulation failed")
        error = f"The simulation failed ({type(exc).__name__})."
    else:
        return RunOutcome(settings=dict(settings), result=result, elapsed=time.perf_counter() - start,
                          label=label, notes=notes)
    return RunOutcome(settings=dict(settings), error=error, elapsed=time.perf_counter() - start, label=label)


# --- what the run cannot resolve ------------------------------------------------------------------
def resolution_notes(result) -> list[str]:
    """What the time step, the rail modes or the filter of a run cannot resolve of its
    irregularity's band, in the controls' units (µs, mm, Hz).

    Parameters
    ----------
    result : railviz.Result
        The run; its own limits (``Result.description["resolution_limits"]``, see
        :func:`railviz.irregularity.resolution_limits`) are put in words here, so the notes
        are always those of the run (which may have lengthened its section and added modes).

    Returns
    -------
    list of str
        One sentence per limit (empty: the run resolves its band).
    """
    return [_resolution_note(limit) for limit in result.description.get("resolution_limits", ())]


def _resolution_note(limit) -> str:
    where = (f"The shortest wavelength of the irregularity, {limit.wavelength / MM:.3g} mm, "
             f"excites {limit.frequency:.4g} Hz at {m_s_to_kmh(limit.speed):.4g} km/h")
    if limit.kind == "time_step":
        return (f"{where}: a time step of {limit.value / US:g} µs gives {limit.steps_given:.2g} steps per "
                f"period (needs {limit.steps_per_period}); use a time step of at most "
                f"{math.floor(limit.needed / US):g} µs or leave the shorter wavelengths out.")
    if limit.kind == "rail_modes":
        return (f"{where}, but the highest rail mode is at {limit.value:.4g} Hz: use more rail modes "
                "(Advanced) or leave the shorter wavelengths out.")
    return (f"{where}, above the {limit.value:g} Hz acceleration filter: raise the acceleration "
            "filter (Advanced) to see the whole band.")


# --- key numbers ----------------------------------------------------------------------------------
def summarize(outcome: RunOutcome) -> dict[str, tuple[Any, str]]:
    """Key numbers of a successful run, in display units.

    Parameters
    ----------
    outcome : RunOutcome
        A successful run: its Result, or the summary of its compact form.

    Returns
    -------
    dict of str to (value, str)
        ``{name: (value, unit)}``: degrees of freedom, static wheel load [kN], peak and minimum
        contact force [kN], dynamic factor [-], peak rail and sleeper accelerations [m/s²],
        peak rail–sleeper force [kN], peak rail displacement [mm], steps with loss of contact,
        solver run time [s].
    """
    if outcome.summary is not None:
        return outcome.summary
    r = outcome.result
    force = np.asarray(r.contact_force)
    loads = np.asarray(r.static_wheel_loads, dtype=float)
    report = r.report
    maxima = r.maxima()
    return {
        "Degrees of freedom": (int(r.n_dof), "-"),
        "Static wheel load": (float(np.mean(loads)) / KN, "kN"),
        "Peak contact force": (float(np.max(force)) / KN, "kN"),
        "Minimum contact force": (float(np.min(force)) / KN, "kN"),
        "Dynamic factor": (float(r.dynamic_factor), "-"),
        "Peak rail acceleration": (float(maxima["rail_acceleration_m_s2"]), "m/s²"),
        "Peak sleeper acceleration": (float(np.max(np.abs(r.sleeper_acceleration))), "m/s²"),
        "Peak rail–sleeper force": (float(np.max(np.abs(r.rail_sleeper_force))) / KN, "kN"),
        "Peak rail displacement": (float(maxima["rail_displacement_m"]) / MM, "mm"),
        "Steps with loss of contact": (int(report.steps_with_loss_of_contact), f"of {int(report.steps)}"),
        "Solver run time": (float(report.wall_time), "s"),
    }


#: Peaks a sweep can plot: name -> (label, unit, function of a Result giving the value in that unit).
PEAKS = {
    "contact_force": ("Peak contact force", "kN", lambda r: float(np.max(r.contact_force)) / KN),
    "dynamic_factor": ("Dynamic factor", "-", lambda r: float(r.dynamic_factor)),
    "rail_acceleration": ("Peak rail acceleration", "m/s²",
                          lambda r: float(np.max(np.abs(r.rail_acceleration)))),
    "sleeper_acceleration": ("Peak sleeper acceleration", "m/s²",
                             lambda r: float(np.max(np.abs(r.sleeper_acceleration)))),
    "rail_sleeper_force": ("Peak rail–sleeper force", "kN",
                           lambda r: float(np.max(np.abs(r.rail_sleeper_force))) / KN),
    "rail_displacement": ("Peak rail displacement", "mm",
                          lambda r: float(np.max(np.abs(r.rail_displacement))) / MM),
}


def peaks(result) -> dict[str, float]:
    """The :data:`PEAKS` of one result, in display units.

    Parameters
    ----------
    result : railviz.Result
        A run.

    Returns
    -------
    dict of str to float
        Name of :data:`PEAKS` -> its value in that peak's unit (kN, m/s², mm, or - for the
        dynamic factor).
    """
    return {name: fn(result) for name, (_, _, fn) in PEAKS.items()}
