"""One simulation case of a study, and the irregularity it runs over.

A :class:`Case` says everything :func:`railviz.simulate` needs: the vehicle (a preset name or a
:class:`~railviz.Vehicle`), how many of them run as a train, the track (a preset name or a
:class:`~railviz.Track`), the speed, the irregularity and the solver settings. It is a frozen,
picklable value; its :attr:`Case.case_id` is a short hash of its canonical JSON (presets
resolved to their parameter values), so the same definition always maps to the same result file
in a study folder. That is what lets an interrupted study resume and a rerun recompute nothing.

The irregularity is held as :mod:`railviz.irregularity` objects (frozen and hashable); their
plain-data form (``to_dict`` / :func:`railviz.irregularity.from_dict`) is what ``study.toml``
stores and the case id hashes, and a Monte Carlo study swaps the seeds of the random ones.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from railviz import irregularity as rv_irregularity
from railviz import presets
from railviz._validation import MAX_MODES, MAX_VEHICLES, check_integer, check_positive
from railviz.irregularity import with_seeds
from railviz.studies.schema import (  # the column names are re-exported from here too
    COLUMNS,
    EXTRA_OUTPUT_COLUMNS,
    FACTOR_COLUMNS,
    IDENTITY_COLUMNS,
    INPUT_COLUMNS,
    OUTPUT_COLUMNS,
    RESERVED_LABELS,
    SETTING_COLUMNS,
)
from railviz.simulation import default_filter_cutoff, default_time_step
from railviz.track import Track
from railviz.units import kmh_to_m_s, m_s_to_kmh
from railviz.vehicle import Train, Vehicle

__all__ = [
    "Case",
    "irregularity_from_dict",
    "OUTPUT_COLUMNS",
    "INPUT_COLUMNS",
    "FACTOR_COLUMNS",
    "IDENTITY_COLUMNS",
    "NO_SEED",
]

#: Seed written in the table for a case without a random irregularity.
NO_SEED = -1

_HASH_SCHEMA = 1


# --------------------------------------------------------------------------------------------
# irregularity specifications
# --------------------------------------------------------------------------------------------
def _check_str(name: str, value) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{name} must be a non-empty string, got {value!r}")
    return value


def irregularity_from_dict(table: Mapping[str, Any]):
    """An irregularity from its plain-data (TOML/JSON) form.

    The study file's form: ``{"spectrum": "sncf", "seed": 3}`` (``kind = "random"`` implied by
    ``spectrum``), ``{"kind": "dipped_joint", "depth": 0.002, "length": 0.4,
    "position": 15.0}``, ``{"kind": "wheel_flat", "depth": 0.001, "length": 0.05}``,
    ``{"kind": "profile", "path": "measured.csv"}``, ``{"kind": "roughness", "rail":
    "iso3095"}``, ``{"kind": "corrugation", "wavelength": 0.05, "depth": 5e-5}``; see
    :func:`railviz.irregularity.from_dict`. Raises ``ValueError`` naming the offending key.
    """
    if not isinstance(table, Mapping):
        raise ValueError(f"irregularity must be a table, got {table!r}")
    return rv_irregularity.from_dict(table)


def _as_components(irregularity) -> tuple:
    """The case's irregularity as a flat tuple of irregularity objects."""
    if irregularity is None:
        return ()
    if isinstance(irregularity, str):
        if irregularity.lower() == "none":
            return ()
        return (rv_irregularity.RandomProfile(irregularity),)
    if isinstance(irregularity, rv_irregularity.CombinedIrregularity):
        return irregularity.components
    if isinstance(irregularity, rv_irregularity.Irregularity):
        return (irregularity,)
    if isinstance(irregularity, Mapping):
        return _as_components(irregularity_from_dict(irregularity))
    if isinstance(irregularity, (list, tuple)):
        out = []
        for item in irregularity:
            out.extend(_as_components(item))
        return tuple(out)
    raise ValueError(
        "irregularity must be None, a spectrum name, a railviz.irregularity object, its "
        f"plain-data table or a sequence of them, got {type(irregularity).__name__}"
    )


# --------------------------------------------------------------------------------------------
# the case
# --------------------------------------------------------------------------------------------
def _jsonable(value):
    """Plain-JSON form of a parameter value (numpy scalars become Python numbers)."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"parameter values must be finite, got {value!r}")
        return float(value)
    if hasattr(value, "item") and not hasattr(value, "__len__"):  # numpy scalar
        return _jsonable(value.item())
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    raise ValueError(f"cannot serialise parameter value {value!r}")


#: Track fields that only a Timoshenko rail uses. The hashed form of a track with the
#: (default) Euler rail leaves them and ``rail_model`` out: they do not change its results,
#: and studies defined before they existed keep their case ids.
_TIMOSHENKO_ONLY = frozenset({
    "rail_model", "rail_shear_modulus", "rail_shear_coefficient", "rail_area",
    "rail_second_moment",
})


def model_parameters(obj, *, physics_only: bool = False) -> dict:
    """Fields of a Vehicle/Track dataclass as a plain dict.

    With ``physics_only`` the fields that do not enter the results (``compare=False``, e.g.
    ``source``, and the Timoshenko section data of an Euler rail) are left out; that is the
    form hashed into the case id.
    """
    euler = getattr(obj, "rail_model", None) == "euler"
    out = {}
    for f in dataclasses.fields(obj):
        if physics_only and (not f.compare or (euler and f.name in _TIMOSHENKO_ONLY)):
            continue
        out[f.name] = _jsonable(getattr(obj, f.name))
    return out


def canonical_json(obj) -> str:
    """Deterministic JSON text: sorted keys, no spaces, shortest round-trip floats."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def short_hash(text: str, n: int = 12) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:n]


def _labels_tuple(labels) -> tuple:
    if labels is None:
        return ()
    items = labels.items() if isinstance(labels, Mapping) else labels
    out = []
    for item in items:
        try:
            key, value = item
        except (TypeError, ValueError):
            raise ValueError(f"labels must be a mapping of name -> value, got {labels!r}") from None
        if not isinstance(key, str) or not key:
            raise ValueError(f"label names must be non-empty strings, got {key!r}")
        if key in RESERVED_LABELS:
            raise ValueError(
                f"label {key!r} would overwrite a column of the study table; reserved names: "
                f"{', '.join(sorted(RESERVED_LABELS))}"
            )
        value = _jsonable(value)
        if isinstance(value, (list, dict)) or value is None:
            raise ValueError(f"label {key!r} must be a string or a number, got {value!r}")
        _check_label_type(key, value)
        out.append((key, value))
    return tuple(out)


def _check_label_type(key: str, value) -> None:
    """A label of a factor column keeps the column's type (``speed_kmh = "fast"`` is refused)."""
    column = COLUMNS.get(key)
    if column is None:
        return
    is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if column.dtype == "str" and not isinstance(value, str):
        raise ValueError(f"label {key!r} must be a string (the {key} column holds text), "
                         f"got {value!r}")
    if column.dtype == "float" and not (is_number and math.isfinite(value)):
        raise ValueError(f"label {key!r} must be a finite number [{column.unit}] (the {key} "
                         f"column holds numbers), got {value!r}")


@dataclass(frozen=True)
class Case:
    """One simulation of a study.

    Parameters
    ----------
    vehicle : str or Vehicle
        A preset name (:func:`railviz.presets.vehicle_names`) or a :class:`~railviz.Vehicle`.
    track : str or Track
        A preset name (:func:`railviz.presets.track_names`) or a :class:`~railviz.Track`.
    speed : float
        Running speed [m/s]. Use :meth:`from_kmh` to give it in km/h.
    irregularity : Irregularity, str, mapping, sequence or None, optional
        What the wheels run over: ``None`` (smooth rail), a spectrum name (a
        :class:`~railviz.irregularity.RandomProfile` with seed 1 and the spectrum's default
        band), a :mod:`railviz.irregularity` object (a sum is split into its parts), its
        plain-data table, or a sequence of these (added together).
    n_vehicles : int, optional
        Number of identical vehicles running as a train [-].
    spacing : float or None, optional
        Distance between vehicle centres in the train [m]; default the vehicle length.
    dt : float, optional
        Time step [s]. Default: 1e-4 s, or shorter when the irregularity's shortest wavelength
        needs it at this speed (:func:`railviz.simulation.default_time_step`, band only; the
        case then stores the chosen step).
    n_modes : int or None, optional
        Rail mode count ``K`` [-]; ``None`` uses the track's default.
    initial : str, optional
        Initial state passed to :func:`railviz.simulate` (``"static"`` equilibrium by default).
    filter_cutoff : float, "auto" or None, optional
        Low-pass cut-off of the reported accelerations [Hz]; ``None`` leaves them unfiltered.
        ``"auto"`` (default) stores :func:`railviz.simulation.default_filter_cutoff`: 500 Hz,
        or above the irregularity's band when it reaches higher.
    observe : sequence of float or None, optional
        Observation points along the rail for the track outputs [m]; ``None``: mid-track. The
        table's track outputs are the first point's. Enters the case id only when set.
    labels : mapping, optional
        Factor labels for the study table (e.g. ``{"fastener": "rigid"}``). Defaults are
        derived from the case (vehicle and track names, fastener and ground from a
        ``uic60-<fastener>-<ground>`` preset name, irregularity, speed in km/h); given labels
        override them and extra ones become extra columns. Labels do not enter the case id.
    """

    vehicle: Any
    track: Any
    speed: float
    irregularity: Any = None
    n_vehicles: int = 1
    spacing: float | None = None
    dt: float | None = None
    n_modes: int | None = None
    initial: str = "static"
    filter_cutoff: float | str | None = "auto"
    labels: Any = field(default=(), compare=False)
    observe: Any = None

    def __post_init__(self):
        if isinstance(self.vehicle, Train):
            raise ValueError(
                "vehicle must be a preset name or a Vehicle; give a train as "
                "vehicle=..., n_vehicles=N, spacing=S"
            )
        if not isinstance(self.vehicle, (str, Vehicle)):
            raise ValueError(
                f"vehicle must be a preset name or a Vehicle, got {type(self.vehicle).__name__}"
            )
        if not isinstance(self.track, (str, Track)):
            raise ValueError(
                f"track must be a preset name or a Track, got {type(self.track).__name__}"
            )
        set_ = object.__setattr__
        set_(self, "speed", check_positive("speed", self.speed, "m/s"))
        set_(self, "irregularity", _as_components(self.irregularity))
        set_(self, "n_vehicles", check_integer("n_vehicles", self.n_vehicles, 1, MAX_VEHICLES))
        if self.spacing is not None:
            set_(self, "spacing", check_positive("spacing", self.spacing, "m"))
        if self.dt is None:  # the chosen step is stored: the paper's cases keep 1e-4 s (and ids)
            set_(self, "dt", default_time_step(self.irregularity, self.speed))
        set_(self, "dt", check_positive("dt", self.dt, "s"))
        if self.n_modes is not None:
            set_(self, "n_modes", check_integer("n_modes", self.n_modes, 1, MAX_MODES))
        set_(self, "initial", _check_str("initial", self.initial))
        if self.observe is not None:
            raw = self.observe if isinstance(self.observe, (list, tuple)) else (self.observe,)
            try:
                points = tuple(float(x) for x in raw)
            except (TypeError, ValueError):
                raise ValueError(f"observe must be positions along the rail [m], got "
                                 f"{self.observe!r}") from None
            if not points or not all(math.isfinite(x) and x > 0 for x in points):
                raise ValueError(f"observe must be positive positions along the rail [m], got "
                                 f"{self.observe!r}")
            set_(self, "observe", points)
        if isinstance(self.filter_cutoff, str) and self.filter_cutoff == "auto":
            set_(self, "filter_cutoff",
                 default_filter_cutoff(self.irregularity, self.speed, self.dt))
        if self.filter_cutoff is not None:
            set_(self, "filter_cutoff",
                 check_positive("filter_cutoff", self.filter_cutoff, "Hz"))
        set_(self, "labels", _labels_tuple(self.labels))

    # -- construction helpers ---------------------------------------------------------------
    @classmethod
    def from_kmh(cls, vehicle, track, speed_kmh: float, irregularity=None, **kwargs) -> "Case":
        """A case with the speed given in km/h (converted once; the label keeps the km/h)."""
        speed_kmh = check_positive("speed_kmh", speed_kmh, "km/h")
        labels = dict(kwargs.pop("labels", None) or {})
        labels.setdefault("speed_kmh", speed_kmh)
        return cls(vehicle, track, kmh_to_m_s(speed_kmh), irregularity, labels=labels, **kwargs)

    def replace(self, **changes) -> "Case":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # -- resolved models --------------------------------------------------------------------
    def resolved_vehicle(self):
        """The :class:`~railviz.Vehicle` (preset looked up by name)."""
        if isinstance(self.vehicle, str):
            return presets.vehicle(self.vehicle)
        return self.vehicle

    def resolved_track(self):
        """The :class:`~railviz.Track` (preset looked up by name)."""
        if isinstance(self.track, str):
            return presets.track(self.track)
        return self.track

    def train(self):
        """The vehicle, or a :class:`~railviz.Train` of ``n_vehicles`` of them."""
        vehicle = self.resolved_vehicle()
        if self.n_vehicles == 1:
            return vehicle
        return Train.of(vehicle, self.n_vehicles, self.spacing)

    def build_irregularity(self):
        """The :mod:`railviz.irregularity` object, or ``None`` for a smooth rail."""
        if not self.irregularity:
            return None
        radius = self.resolved_vehicle().wheel_radius
        parts = [part.with_wheel_radius(radius)
                 if isinstance(part, rv_irregularity.WheelFlat) and part.wheel_radius is None
                 else part for part in self.irregularity]
        return parts[0] if len(parts) == 1 else rv_irregularity.CombinedIrregularity(parts)

    def check(self) -> "Case":
        """Build vehicle, train, track and irregularity (not the simulation); returns self.

        Raises ``ValueError`` for unknown presets or inconsistent parameters. The full check,
        that ``simulate`` would start, is :func:`railviz.studies.validate.check_case`, which
        every :class:`~railviz.studies.Study` runs on its cases.
        """
        self.train()
        self.resolved_track()
        self.build_irregularity()
        return self

    # -- seeds ------------------------------------------------------------------------------
    @property
    def is_random(self) -> bool:
        """True when the irregularity has a random part (so Monte Carlo samples differ)."""
        return any(part.is_random for part in self.irregularity)

    @property
    def seed(self) -> int:
        """Seed of the first random irregularity part, or :data:`NO_SEED`."""
        for part in self.irregularity:
            if part.is_random:
                return part.seed
        return NO_SEED

    def with_seed(self, seed: int) -> "Case":
        """A copy whose random parts use ``seed`` (the i-th random part gets ``seed + i``)."""
        return dataclasses.replace(self, irregularity=with_seeds(self.irregularity, seed))

    # -- identity ---------------------------------------------------------------------------
    def definition(self, *, resolve: bool = True) -> dict:
        """Canonical plain-data form of the case.

        With ``resolve`` (the hashed form) presets are replaced by their parameter values and
        labels and documentation fields are left out; without it, presets stay as names and
        labels are kept (the form written to ``study.toml``).
        """
        if resolve:
            vehicle = model_parameters(self.resolved_vehicle(), physics_only=True)
            track = model_parameters(self.resolved_track(), physics_only=True)
        else:
            vehicle = self.vehicle if isinstance(self.vehicle, str) else model_parameters(
                self.vehicle)
            track = self.track if isinstance(self.track, str) else model_parameters(self.track)
        d = {
            "vehicle": vehicle,
            "n_vehicles": self.n_vehicles,
            "spacing": self.spacing,
            "track": track,
            "speed": self.speed,
            "irregularity": [part.to_dict() for part in self.irregularity],
            "dt": self.dt,
            "n_modes": self.n_modes,
            "initial": self.initial,
            "filter_cutoff": self.filter_cutoff,
        }
        if self.observe is not None:  # only when set, so that other cases keep their ids
            d["observe"] = list(self.observe)
        if resolve:
            d["schema"] = _HASH_SCHEMA
        else:
            d["labels"] = dict(self.labels)
        return d

    @property
    def case_id(self) -> str:
        """Short hash (12 hex digits) of the canonical JSON of the resolved definition."""
        cached = self.__dict__.get("_case_id")
        if cached is None:
            cached = short_hash(canonical_json(self.definition(resolve=True)))
            object.__setattr__(self, "_case_id", cached)
        return cached

    # -- table row --------------------------------------------------------------------------
    def factor_labels(self) -> dict:
        """Factor columns for the study table (defaults derived, then the given labels)."""
        vehicle = self.vehicle if isinstance(self.vehicle, str) else self.vehicle.name
        track = self.track if isinstance(self.track, str) else self.track.name
        levels = presets.table_4_levels(track)
        if self.irregularity:
            irr = "+".join(part.label for part in self.irregularity)
        else:
            irr = "none"
        out = {
            "vehicle": vehicle,
            "track": track,
            "fastener": levels.get("fastener", ""),
            "ground": levels.get("ground", ""),
            "irregularity": irr,
            "speed_kmh": round(m_s_to_kmh(self.speed), 9),
        }
        out.update(dict(self.labels))
        return out

    def inputs(self) -> dict:
        """The paper's eight network inputs (section 3.2), named with units."""
        vehicle = self.resolved_vehicle()
        track = self.resolved_track()
        return {
            "speed_m_s": self.speed,
            "rail_pad_damping_N_s_m": track.rail_pad_damping,
            "rail_pad_stiffness_N_m": track.rail_pad_stiffness,
            "vehicle_mass_kg": vehicle.total_mass,
            "secondary_stiffness_N_m": vehicle.secondary_stiffness,
            "subgrade_stiffness_N_m": track.subgrade_stiffness,
            "subgrade_damping_N_s_m": track.subgrade_damping,
            "irregularity_code": irregularity_code(self),
        }

    def settings(self) -> dict:
        """Solver-setting columns of the study table."""
        n_modes = self.n_modes
        if n_modes is None:
            n_modes = getattr(self.resolved_track(), "n_modes", None)
        return {
            "n_vehicles": self.n_vehicles,
            "dt_s": self.dt,
            "n_modes": -1 if n_modes is None else int(n_modes),
            "initial": self.initial,
        }


def irregularity_code(case: Case) -> int:
    """Ordinal code of the random track profile for the networks.

    The registry code of the first :class:`~railviz.irregularity.RandomProfile`'s spectrum
    (:attr:`railviz.irregularity.SpectrumInfo.code`): 1 = SNCF, 2 = FRA (any class), 3 = German
    low disturbance, 4 = German high disturbance; 0 = no random track profile (smooth rail,
    defects, measured profiles, roughness only). Codes 1 and 2 are the paper's ``Irr`` input.
    """
    for part in case.irregularity:
        if isinstance(part, rv_irregularity.RandomProfile):
            return rv_irregularity.spectrum_info(part.spectrum).code
    return 0
