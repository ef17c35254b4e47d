"""Study definitions: a list of cases, Monte Carlo settings, TOML files and named designs.

A :class:`Study` is an ordered tuple of distinct :class:`~railviz.studies.Case` objects plus the
Monte Carlo settings (number of irregularity samples, study seed, percentiles). It can be built

- in Python: ``Study([Case.from_kmh("ETR500", "uic60-rigid-sand", 108, "sncf"), ...])``, or
  with :func:`factorial` (the full factorial of some factors over a base case);
- from a TOML file: :func:`load_study` (format in ``docs/studies.md``, example
  ``examples/speed_sweep.toml``); errors name the file, the case or table, the key and the
  problem, and are raised before anything runs;
- from a named design: :func:`design` (``"paper"``: the 64 cases of the paper's section 3.1,
  :func:`paper_factorial`; ``"validation"``: the ALn 688 validation run).

Seeds
-----
A task is one (case, sample) pair. With ``n_samples == 1`` and no study seed, each case runs
with its own irregularity seed, exactly as defined. Otherwise sample ``k`` of *every* case runs
with the seed ``sample_seeds(study_seed, N)[k]``, drawn from
``numpy.random.SeedSequence(study_seed).spawn`` (study seed 0 when none is given). The seeds
depend only on the study seed and the sample number, never on the execution order or the
number of workers; adding samples keeps the first ones. All cases share the same seed for the
same sample (common random numbers): within a sample, cases with the same spectrum run over
the same profile, so differences between cases come from their factors, not from the luck of
the draw. Cases without a random irregularity (smooth rail, defects, measured profiles) run
once, as sample 0 with seed -1, whatever ``n_samples`` is.
"""

from __future__ import annotations

import dataclasses
import inspect
import itertools
import os
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import tomli_w

from railviz import presets
from railviz._files import atomic_write_text, railviz_version
from railviz._validation import MAX_SAMPLES, MAX_TASKS, check_in_range, check_integer
from railviz.irregularity import RandomProfile, find_spectrum, spectra, spectrum_families
from railviz.studies.case import NO_SEED, Case
from railviz.studies.schema import INPUT_COLUMNS
from railviz.studies.validate import check_case
from railviz.units import kmh_to_m_s

__all__ = [
    "Study",
    "Task",
    "StudyDefinitionError",
    "factorial",
    "paper_factorial",
    "case_from_inputs",
    "design",
    "design_names",
    "sample_seeds",
    "PAPER_SPEEDS_KMH",
    "PAPER_FRA_CLASS",
]

#: Speeds of the paper's factorial (section 3.1) [km/h].
PAPER_SPEEDS_KMH = (54.0, 72.0, 108.0, 144.0)
#: FRA class read for the paper's "America Railway Standard for the ordinary speed railway".
PAPER_FRA_CLASS = 5
#: Rail modes for the paper's 30 m UIC60 section: 3 l / l_s. The default rule 2 l / l_s
#: (100 here) converges the forces and displacements but leaves the peak rail acceleration,
#: one of the study's six outputs, about 5 % off (4.12 / 3.92 / 3.97 m/s^2 with 100 / 150 /
#: 200 modes for the ETR500 at 144 km/h on FRA class 5).
PAPER_N_MODES = 150
#: Study seed used for Monte Carlo when none is given.
DEFAULT_STUDY_SEED = 0


class StudyDefinitionError(ValueError):
    """A study definition (Python arguments or TOML file) that cannot be run.

    The message names where (file, table or case number), the key and the problem.
    """


def sample_seeds(study_seed: int, n: int) -> list[int]:
    """Seeds of samples ``0 .. n-1``: independent streams of ``SeedSequence(study_seed)``.

    Each seed is a 63-bit integer from ``SeedSequence(study_seed).spawn(n)[k]``; sample ``k``
    gets the same seed whatever ``n`` is.
    """
    study_seed = check_integer("seed", study_seed, 0)
    n = check_integer("n_samples", n, 1)
    children = np.random.SeedSequence(study_seed).spawn(n)
    return [int(c.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1)) for c in children]


@dataclass(frozen=True)
class Task:
    """One (case, sample) to compute. ``case`` is the case as run (sample seed in place)."""

    key: str
    case_id: str
    sample: int
    seed: int
    case: Case


@dataclass(frozen=True)
class Study:
    """An ordered set of distinct cases with Monte Carlo settings.

    Parameters
    ----------
    cases : sequence of Case
        The cases; two cases with the same :attr:`Case.case_id` are an error.
    n_samples : int, optional
        Irregularity samples per case with a random irregularity [-].
    seed : int or None, optional
        Study seed from which the sample seeds derive (see the module docstring).
    percentiles : sequence of float, optional
        Percentiles of the maxima reported by the Monte Carlo summary [%].
    name : str, optional
        A label, written to ``study.toml`` and ``meta.json``.
    check : bool, optional
        Check every case as :func:`railviz.simulate` would (:func:`~.validate.check_case`)
        and refuse the study if one cannot start. Only in-memory runs that record such cases
        as failed (:func:`~railviz.studies.run_cases`) turn it off.
    """

    cases: tuple
    n_samples: int = 1
    seed: int | None = None
    percentiles: tuple = (5.0, 50.0, 95.0)
    name: str = ""
    check: bool = dataclasses.field(default=True, compare=False, repr=False)

    def __post_init__(self):
        cases = tuple(self.cases)
        if not cases:
            raise StudyDefinitionError("a study needs at least one case, got none")
        seen: dict[str, int] = {}
        for i, case in enumerate(cases):
            if not isinstance(case, Case):
                raise StudyDefinitionError(
                    f"cases[{i}] must be a Case, got {type(case).__name__}"
                )
            cid = case.case_id
            if cid in seen:
                raise StudyDefinitionError(
                    f"cases[{i}] is the same case as cases[{seen[cid]}] (case_id {cid})"
                )
            seen[cid] = i
        object.__setattr__(self, "cases", cases)
        object.__setattr__(self, "n_samples",
                           check_integer("n_samples", self.n_samples, 1, MAX_SAMPLES))
        n_tasks = sum(self.n_samples if c.is_random else 1 for c in cases)
        if n_tasks > MAX_TASKS:
            raise StudyDefinitionError(
                f"a study may have at most {MAX_TASKS} tasks (cases x samples; each is a record "
                f"file and a run), got {n_tasks} ({len(cases)} cases, n_samples {self.n_samples})")
        if self.seed is not None:
            object.__setattr__(self, "seed", check_integer("seed", self.seed, 0))
        pct = tuple(check_in_range("percentiles", q, 0.0, 100.0, "%") for q in self.percentiles)
        object.__setattr__(self, "percentiles", pct)
        if not isinstance(self.name, str):
            raise StudyDefinitionError(f"name must be a string, got {self.name!r}")
        for i, case in enumerate(cases if self.check else ()):
            try:
                check_case(case)
            except ValueError as exc:
                raise StudyDefinitionError(f"cases[{i}] (case {case.case_id}): {exc}") from None

    def __len__(self) -> int:
        return len(self.cases)

    def __repr__(self) -> str:
        # a line, not every case written out (a paper study's would run to pages)
        name = f"{self.name!r}, " if self.name else ""
        seed = "" if self.seed is None else f", seed {self.seed}"
        return (f"Study({name}{len(self.cases)} cases, {self.n_samples} "
                f"sample{'s' if self.n_samples > 1 else ''} each{seed})")

    def replace(self, **changes) -> "Study":
        return dataclasses.replace(self, **changes)

    @property
    def monte_carlo(self) -> bool:
        """True when sample seeds replace the cases' own seeds."""
        return self.n_samples > 1 or self.seed is not None

    def sample_seeds(self) -> list[int]:
        """Seeds of the samples (see the module docstring)."""
        seed = DEFAULT_STUDY_SEED if self.seed is None else self.seed
        return sample_seeds(seed, self.n_samples)

    def tasks(self) -> list[Task]:
        """All (case, sample) tasks, case by case, samples in order."""
        seeds = self.sample_seeds() if self.monte_carlo else None
        out = []
        for case in self.cases:
            cid = case.case_id
            if not case.is_random:
                out.append(Task(cid, cid, 0, NO_SEED, case))
            elif seeds is None:
                out.append(Task(cid, cid, 0, case.seed, case))
            else:
                for k, s in enumerate(seeds):
                    run = case.with_seed(s)
                    out.append(Task(run.case_id, cid, k, s, run))
        return out

    def rows(self) -> list[dict]:
        """Inputs of the study table, one dict per task (with the record ``key``)."""
        rows = []
        cache: dict[str, dict] = {}
        for task in self.tasks():
            base = cache.get(task.case_id)
            if base is None:
                case = task.case
                base = {**case.factor_labels(), **case.inputs(), **case.settings()}
                cache[task.case_id] = base
            rows.append({"key": task.key, "case_id": task.case_id, "sample": task.sample,
                         "seed": task.seed, **base})
        return rows

    # -- TOML -------------------------------------------------------------------------------
    def to_toml(self) -> str:
        """The definition as TOML, every case written out (read back by :func:`study_from_toml`)."""
        head = {"name": self.name, "samples": self.n_samples}
        if self.seed is not None:
            head["seed"] = self.seed
        head["percentiles"] = list(self.percentiles)
        doc = {"study": head, "case": [_case_to_table(case) for case in self.cases]}
        return (f"# railviz study definition (railviz {railviz_version()}); "
                "read with railviz.studies.load_study\n\n" + tomli_w.dumps(doc))

    def save(self, path: str | os.PathLike) -> None:
        """Write :meth:`to_toml` to ``path`` atomically (readable, 0644 under umask 022)."""
        atomic_write_text(path, self.to_toml())


def _case_to_table(case: Case) -> dict:
    d = case.definition(resolve=False)
    table = {}
    for key in ("vehicle", "track"):
        value = d[key]
        table[key] = value if isinstance(value, str) else {
            k: v for k, v in value.items() if v is not None}
    table["speed"] = d["speed"]
    if d["irregularity"]:
        table["irregularity"] = [
            {k: v for k, v in spec.items() if not (k == "sha256")} for spec in d["irregularity"]
        ]
    for key in ("n_vehicles", "spacing", "dt", "n_modes", "initial"):
        if d[key] is not None:
            table[key] = d[key]
    table["filter_cutoff"] = "none" if d["filter_cutoff"] is None else d["filter_cutoff"]
    if d.get("observe") is not None:
        table["observe"] = list(d["observe"])
    if d["labels"]:
        table["labels"] = d["labels"]
    return table


# --------------------------------------------------------------------------------------------
# building designs in Python
# --------------------------------------------------------------------------------------------
def factorial(base: Case, **factors: Sequence) -> list[Case]:
    """The full factorial of ``factors`` over a base case.

    Each keyword is a :class:`Case` field (``vehicle``, ``track``, ``speed``, ``irregularity``,
    ``dt``, ...) or ``speed_kmh``, with a sequence of values; the first factor varies slowest.

    >>> base = Case.from_kmh("ETR500", "uic60-rigid-sand", 108, "sncf")   # doctest: +SKIP
    >>> cases = factorial(base, speed_kmh=[54, 108], vehicle=["C62A", "ETR500"])  # +SKIP
    """
    names = [f.name for f in dataclasses.fields(Case)]
    for key, values in factors.items():
        if key not in names and key != "speed_kmh":
            raise StudyDefinitionError(
                f"factorial: unknown factor {key!r} (valid: {', '.join(names)}, speed_kmh)"
            )
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise StudyDefinitionError(f"factorial: {key} must be a sequence of values")
    keys = list(factors)
    out = []
    for combo in itertools.product(*(list(factors[k]) for k in keys)):
        changes = dict(zip(keys, combo))
        labels = dict(base.labels)
        if "speed_kmh" in changes:
            kmh = changes.pop("speed_kmh")
            changes["speed"] = kmh_to_m_s(float(kmh))
            labels["speed_kmh"] = float(kmh)
        elif "speed" in changes:
            labels.pop("speed_kmh", None)
        for key in ("vehicle", "track"):
            if key in changes:
                labels.pop(key, None)
        if "track" in changes:  # fastener and ground are read off the new track's name
            labels.pop("fastener", None)
            labels.pop("ground", None)
        if "irregularity" in changes:
            labels.pop("irregularity", None)
        changes.setdefault("labels", labels)
        out.append(dataclasses.replace(base, **changes))
    return out


def paper_factorial(
    *,
    seed: int = 1,
    fra_class: int = PAPER_FRA_CLASS,
    dt: float = 1e-4,
    n_modes: int | None = PAPER_N_MODES,
    initial: str = "static",
    track_changes: Mapping[str, Any] | None = None,
    vehicles: Sequence[str] = ("C62A", "ETR500"),
    speeds_kmh: Sequence[float] = PAPER_SPEEDS_KMH,
) -> list[Case]:
    """The 64 cases of the paper's sensitivity study (section 3.1, Tables 3 and 4).

    {C62A, ETR500} x {rigid, elastic fastener} x {sand, clay} x {SNCF, FRA} x
    {54, 72, 108, 144 km/h}, one vehicle on the UIC60 track of Table 4 (presets
    ``uic60-<fastener>-<ground>``), in that order (speed fastest).

    Parameters
    ----------
    seed : int, optional
        Irregularity seed of every case (one profile per spectrum, the same for all cases).
    fra_class : int, optional
        FRA class for the paper's "America Railway Standard for the ordinary speed railway".
        Default 5: the lowest (roughest) FRA class whose passenger speed limit, 90 mph =
        144.8 km/h, covers all four speeds of the study (class 4 allows only 80 mph =
        128.7 km/h, below the 144 km/h case). Class 5 is also the spectrum usually applied to
        conventional ("ordinary speed") lines in the vehicle–track literature the paper draws on.
    dt : float, optional
        Time step [s].
    n_modes : int or None, optional
        Rail mode count; default :data:`PAPER_N_MODES` (150, i.e. ``3 l / l_s``, so that the
        peak rail acceleration converges); ``None`` uses the track's ``2 l / l_s`` (100).
    initial : str, optional
        Initial state (``"static"`` equilibrium).
    track_changes : mapping, optional
        Parameters changed on all four tracks (e.g. ``{"ballast_stiffness": 1.2e8}``); the
        tracks are then :class:`~railviz.Track` objects, labels stay the preset names. A
        ``length`` set so is run as given: one too short for mid-track is refused.
    vehicles, speeds_kmh : sequence, optional
        Subsets for quick runs; the defaults are the paper's.

    Returns
    -------
    list of Case
        64 cases with the default arguments.
    """
    fra_class = check_integer("fra_class", fra_class, 1, 6)
    paper_spectra = (_paper_spectrum(1, fra_class), _paper_spectrum(2, fra_class))
    out = []
    for vehicle in vehicles:
        for fastener in ("rigid", "elastic"):
            for ground in ("sand", "clay"):
                name = f"uic60-{fastener}-{ground}"
                track = presets.track(name)
                if track_changes:
                    track = dataclasses.replace(track, **dict(track_changes))
                else:
                    track = name
                for spectrum in paper_spectra:
                    for kmh in speeds_kmh:
                        out.append(Case.from_kmh(
                            vehicle, track, kmh, (_random_spec(spectrum, seed),),
                            dt=dt, n_modes=n_modes, initial=initial,
                            labels={"vehicle": vehicle, "track": name, "fastener": fastener,
                                    "ground": ground, "irregularity": spectrum,
                                    "speed_kmh": float(kmh)},
                        ))
    return out


def _paper_spectrum(code: int, fra_class: int) -> str:
    """The spectrum of the paper's irregularity level ``code`` (its ``Irr`` input).

    The registry's spectrum with that code (:attr:`~railviz.irregularity.SpectrumInfo.code`),
    the class ``fra_class`` of a family of several (FRA).
    """
    family = {info.family for info in spectra() if info.code == code}.pop()
    levels = spectrum_families()[family]
    return find_spectrum(family, fra_class if len(levels) > 1 else "").name


def _random_spec(spectrum, seed):
    return RandomProfile(spectrum, seed=seed)


def validation_case(*, seed: int = 1, dt: float = 1e-4, n_modes: int | None = None,
                    initial: str = "static") -> list[Case]:
    """The paper's validation run: ALn 688 at 90 km/h on the Alcamo–Marsala track, FRA class 6."""
    return [Case.from_kmh("ALn688", "alcamo-marsala", 90.0, (_random_spec("fra6", seed),),
                          dt=dt, n_modes=n_modes, initial=initial)]


_DESIGNS = {"paper": paper_factorial, "validation": validation_case}


def design_names() -> list[str]:
    """Names of the built-in designs."""
    return list(_DESIGNS)


def design(name: str, **options) -> list[Case]:
    """The cases of a named design (``"paper"``, ``"validation"``) with its options."""
    if name not in _DESIGNS:
        raise StudyDefinitionError(
            f"design must be one of {', '.join(_DESIGNS)}, got {name!r}"
        )
    func = _DESIGNS[name]
    params = inspect.signature(func).parameters
    for key in options:
        if key not in params:
            raise StudyDefinitionError(
                f"unknown option {key!r} of design {name!r} (valid: {', '.join(params)})"
            )
    return func(**options)


# --------------------------------------------------------------------------------------------
# cases from the paper's eight inputs (the bridge to variance-based sensitivity analysis)
# --------------------------------------------------------------------------------------------
def case_from_inputs(
    inputs: Mapping[str, float] | Sequence[float],
    *,
    base_vehicle: str = "C62A",
    base_track: str = "uic60-rigid-sand",
    seed: int = 1,
    fra_class: int = PAPER_FRA_CLASS,
    dt: float = 1e-4,
    n_modes: int | None = PAPER_N_MODES,
    initial: str = "static",
) -> Case:
    """A case from the paper's eight inputs (section 3.2), each set independently.

    Parameters
    ----------
    inputs : mapping or sequence
        The eight inputs in SI units, as a mapping keyed by the study-table names or a sequence
        in :data:`~railviz.studies.INPUT_COLUMNS` order: speed [m/s], rail pad damping
        [N s/m], rail pad stiffness [N/m], vehicle mass Mv [kg], secondary stiffness [N/m],
        subgrade stiffness [N/m], subgrade damping [N s/m], irregularity code (1 = SNCF,
        2 = FRA; a value in [1, 2] is rounded, below 1.5 meaning SNCF).
    base_vehicle : str, optional
        Vehicle whose other parameters are kept. The whole-vehicle mass ``Mv = Mc + 2 Mt + 4 Mw``
        is reached by changing the **car body** mass only, as a change of payload does; bogies
        and wheelsets stay as they are and the body pitch inertia scales with the body mass
        (same mass distribution along the body). The default C62A is an open wagon whose mass
        really does vary with its load (its tare is about 22 t), so the paper's range of Mv,
        48.5 t (the ETR 500's mass) to 84 t (the loaded C62A), stays physical.
    base_track : str, optional
        Track whose other parameters are kept (the four UIC60 presets share them, Table 4).
    seed, fra_class, dt, n_modes, initial : optional
        As in :func:`paper_factorial`: one profile per spectrum, the same for every case.

    Returns
    -------
    Case
        With labels ``vehicle``/``track`` naming the bases and ``fastener``/``ground`` empty.
    """
    if isinstance(inputs, Mapping):
        missing = [k for k in INPUT_COLUMNS if k not in inputs]
        if missing:
            raise ValueError(f"inputs is missing {missing[0]!r} (needs {', '.join(INPUT_COLUMNS)})")
        values = [inputs[k] for k in INPUT_COLUMNS]
    else:
        values = list(inputs)
        if len(values) != len(INPUT_COLUMNS):
            raise ValueError(f"inputs must have {len(INPUT_COLUMNS)} values "
                             f"({', '.join(INPUT_COLUMNS)}), got {len(values)}")
    v = dict(zip(INPUT_COLUMNS, (float(x) for x in values)))
    code = check_in_range("irregularity_code", v["irregularity_code"], 0.5, 2.5)
    fra_class = check_integer("fra_class", fra_class, 1, 6)
    spectrum = _paper_spectrum(1 if code < 1.5 else 2, fra_class)

    vehicle = presets.vehicle(base_vehicle)
    running_gear = vehicle.total_mass - vehicle.car_body_mass  # bogies and wheelsets [kg]
    body = v["vehicle_mass_kg"] - running_gear
    if body <= 0.0:
        raise ValueError(
            f"vehicle_mass_kg must be > {running_gear:g} "
            f"[kg] (bogies and wheelsets of the {base_vehicle}), got {v['vehicle_mass_kg']!r}")
    vehicle = vehicle.replace(
        car_body_mass=body,
        car_body_pitch_inertia=vehicle.car_body_pitch_inertia * body / vehicle.car_body_mass,
        secondary_stiffness=v["secondary_stiffness_N_m"],
    )
    track = presets.track(base_track).replace(
        rail_pad_damping=v["rail_pad_damping_N_s_m"],
        rail_pad_stiffness=v["rail_pad_stiffness_N_m"],
        subgrade_stiffness=v["subgrade_stiffness_N_m"],
        subgrade_damping=v["subgrade_damping_N_s_m"],
    )
    return Case(vehicle, track, v["speed_m_s"], (RandomProfile(spectrum, seed=seed),), dt=dt,
                n_modes=n_modes, initial=initial,
                labels={"vehicle": base_vehicle, "track": base_track, "fastener": "",
                        "ground": "", "irregularity": spectrum})
