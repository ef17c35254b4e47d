"""Sobol indices of the simulator over the paper's eight inputs, run as a resumable study.

:func:`simulator_sobol` draws the Saltelli design of :func:`~railviz.sensitivity.saltelli_design`
(the eight inputs varied independently over the ranges of :func:`paper_input_bounds`), turns
every row into a case with :func:`railviz.studies.case_from_inputs`, and runs those cases as a
study with :func:`railviz.studies.run_study` into a folder: on local cores (joblib), on a Dask
cluster (``scheduler=``) or on a Dask local cluster (``local_cluster=True``). One record per
finished case is written at once, so an interrupted run resumes where it stopped and a rerun
recomputes nothing. The outputs are then taken from the study table (by case id) and the
indices computed by :func:`~railviz.sensitivity.analyze_saltelli` (by default the ``"ratio"``
estimators, exact for an input that does nothing or everything; SALib's with
``estimator="saltelli"``).

The folder holds the study (``study.toml``, ``cases/``, ``results.csv``, see
``docs/studies.md``) and ``sobol.json``, the design's settings. :func:`load_simulator_sobol`
recomputes the indices from a folder without running anything.

Growing ``n_base`` in the same folder reuses the runs already made: the base samples are the
first ``N`` points of one Sobol sequence, so the design with ``2 N`` begins with the design
with ``N``.

:func:`sobol_model` is the simulator as a plain function of the eight inputs (in memory, not
resumable), for :func:`~railviz.sensitivity.sobol_on_simulator` or any other design.
"""

from __future__ import annotations

import inspect
import json
import os
import shutil
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from railviz.result import ABSOLUTE_OUTPUTS, DYNAMIC_OUTPUTS
from railviz.simulation import run_layout
from railviz.studies import (
    INPUT_COLUMNS,
    OUTPUT_COLUMNS,
    Case,
    Study,
    StudyDefinitionError,
    case_from_inputs,
    run_cases,
    run_study,
)
from railviz.studies.case import EXTRA_OUTPUT_COLUMNS
from railviz.studies.store import CaseStore, atomic_write_text

from .sobol import (
    SaltelliDesign,
    SobolResult,
    _check_estimator,
    analyze_saltelli,
    check_sobol_sizes,
    paper_input_bounds,
    saltelli_design,
)

__all__ = [
    "SobolModel",
    "sobol_model",
    "simulator_sobol",
    "simulator_sobol_study",
    "load_simulator_sobol",
    "estimate_run_time",
    "write_simulator_precomputed",
    "load_simulator_precomputed",
    "SIMULATOR_OUTPUTS",
    "SIMULATOR_PRECOMPUTED_PATH",
    "SOBOL_SETTINGS_FILE",
]

#: Outputs analysed by default: every output column of the study table.
SIMULATOR_OUTPUTS: tuple[str, ...] = (*OUTPUT_COLUMNS, *EXTRA_OUTPUT_COLUMNS)
#: The shipped indices of the paper's problem (:func:`load_simulator_precomputed`).
SIMULATOR_PRECOMPUTED_PATH = Path(__file__).resolve().parent.parent / "data" / "sobol_simulator_paper.csv"
#: The design's settings in a simulator-Sobol study folder.
SOBOL_SETTINGS_FILE = "sobol.json"
#: Rough CPU cost of one time step per rail mode on one core [s] (measured with the paper's
#: cases: about 0.2 s of CPU for a run of 6 000 steps with 150 modes); only for the time estimate
#: printed before a long run, when the folder has no finished records to calibrate it.
SECONDS_PER_STEP_MODE = 2.0e-7
#: Estimated runs longer than this are announced with their estimated time [s].
ANNOUNCE_AFTER_S = 60.0


# --------------------------------------------------------------------------------------------
# the simulator as a function of the eight inputs (in memory)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SobolModel:
    """``model(X) -> dict`` of the outputs for an ``(n, 8)`` array of the paper's inputs.

    Made by :func:`sobol_model`; each row becomes a case with :func:`case_from_inputs`, the
    rows run with :func:`railviz.studies.run_cases`, and a failed run gives NaN. Picklable.
    """

    n_jobs: int | None = -1
    progress: bool = False
    scheduler: str | None = None
    local_cluster: bool = False
    case_options: tuple = ()

    def cases(self, inputs) -> list[Case]:
        """The cases of the rows of ``inputs`` (``(n, 8)``, SI units)."""
        x = np.asarray(inputs, dtype=float)
        if x.ndim != 2 or x.shape[1] != len(INPUT_COLUMNS):
            raise ValueError(f"inputs must be an (n, {len(INPUT_COLUMNS)}) array "
                             f"({', '.join(INPUT_COLUMNS)}), got shape {x.shape}")
        options = dict(self.case_options)
        return [case_from_inputs(row, **options) for row in x]

    def __call__(self, inputs) -> dict:
        cases = self.cases(inputs)
        if not cases:
            return {name: np.empty(0) for name in SIMULATOR_OUTPUTS}
        table = run_cases(cases, n_jobs=self.n_jobs, progress=self.progress,
                          scheduler=self.scheduler, local_cluster=self.local_cluster)
        return _outputs_by_case(table, [c.case_id for c in cases], SIMULATOR_OUTPUTS)


def _check_case_options(case_options: Mapping, who: str) -> dict:
    allowed = [p for p in inspect.signature(case_from_inputs).parameters if p != "inputs"]
    for key in case_options:
        if key not in allowed:
            raise StudyDefinitionError(f"unknown option {key!r} of {who} (valid: {', '.join(allowed)})")
    return dict(case_options)


def sobol_model(
    *,
    n_jobs: int | None = -1,
    progress: bool = False,
    scheduler: str | None = None,
    local_cluster: bool = False,
    **case_options,
) -> SobolModel:
    """The simulator as a function of the paper's eight inputs, for Sobol (or any) designs.

    ``model = sobol_model(); outputs = model(X)`` with ``X`` an ``(n, 8)`` array in
    :data:`~railviz.studies.INPUT_COLUMNS` order (SI units, irregularity code 1 or 2) returns
    a dict of the outputs (:data:`SIMULATOR_OUTPUTS`) as ``(n,)`` arrays, NaN where a run
    failed. Runs in memory: use :func:`simulator_sobol` for a resumable run.

    Parameters
    ----------
    n_jobs, scheduler, local_cluster, progress
        As in :func:`railviz.studies.run_cases`.
    **case_options
        Go to :func:`~railviz.studies.case_from_inputs` (``base_vehicle``, ``base_track``,
        ``seed``, ``fra_class``, ``dt`` [s], ``n_modes``, ``initial``), which says how the
        whole-vehicle mass becomes vehicle parameters (the car body mass changes, as with
        payload).

    Returns
    -------
    SobolModel
    """
    options = _check_case_options(case_options, "sobol_model")
    return SobolModel(n_jobs=n_jobs, progress=progress, scheduler=scheduler,
                      local_cluster=local_cluster, case_options=tuple(sorted(options.items())))


def _resolve_outputs(outputs) -> tuple[str, ...]:
    """``None`` (all), ``"absolute"``, ``"dynamic"`` or output names -> names."""
    if outputs is None:
        return SIMULATOR_OUTPUTS
    if isinstance(outputs, str):
        sets = {"absolute": ABSOLUTE_OUTPUTS, "dynamic": DYNAMIC_OUTPUTS + ("dynamic_factor",)}
        outputs = sets.get(outputs, (outputs,))
    outputs = tuple(dict.fromkeys(outputs))
    unknown = [o for o in outputs if o not in SIMULATOR_OUTPUTS]
    if unknown:
        raise ValueError(f"unknown output(s) {unknown} (valid: 'absolute', 'dynamic' or "
                         f"names among {', '.join(SIMULATOR_OUTPUTS)})")
    return outputs


def _outputs_by_case(table: pd.DataFrame, case_ids: Sequence[str], outputs) -> dict:
    """Outputs on the rows ``case_ids`` (repeats allowed), NaN without a successful run."""
    missing = [o for o in outputs if o not in table.columns]
    if missing:
        raise ValueError(f"the study table has no column(s) {missing} (valid: "
                         f"{', '.join(c for c in SIMULATOR_OUTPUTS if c in table.columns)})")
    ok = table[table["status"] == "ok"].drop_duplicates("case_id").set_index("case_id")
    out = {}
    for name in outputs:
        values = ok[name].to_dict()
        out[name] = np.array([values.get(c, np.nan) for c in case_ids], dtype=float)
    return out


# --------------------------------------------------------------------------------------------
# the design as a study
# --------------------------------------------------------------------------------------------
def simulator_sobol_study(
    n_base: int = 1024,
    seed: int = 0,
    *,
    problem_bounds: Mapping | None = None,
    groups: Mapping[str, Sequence[str]] | None = None,
    num_resamples: int = 1000,
    name: str = "simulator-sobol",
    **case_options,
) -> tuple[SaltelliDesign, Study, list[str]]:
    """The Saltelli design of the eight inputs and the study that runs it.

    Parameters
    ----------
    n_base : int
        Base samples ``N`` [-], a power of two; the design has ``N (k + 2)`` rows (``k = 8``
        inputs, or the number of groups).
    seed : int
        Seeds the scrambled Sobol sequence [-].
    problem_bounds : dict, optional
        The inputs' ranges; default :func:`paper_input_bounds` (its ``names`` must be the eight
        :data:`~railviz.studies.INPUT_COLUMNS` in that order).
    groups : mapping, optional
        Indices of groups of inputs (see :func:`~railviz.sensitivity.saltelli_design`).
    num_resamples : int
        Bootstrap replicates of the later analysis, checked now with ``n_base``.
    name : str
        The study's name.
    **case_options
        Go to :func:`~railviz.studies.case_from_inputs`.

    Returns
    -------
    (SaltelliDesign, Study, list of str)
        The design, the study of its distinct cases (a row of the design that repeats another,
        as when the irregularity switch rounds to the same spectrum, is one case) and the case
        id of every row of the design.
    """
    options = _check_case_options(case_options, "simulator_sobol")
    problem = paper_input_bounds() if problem_bounds is None else dict(problem_bounds)
    if list(problem.get("names", ())) != list(INPUT_COLUMNS):
        raise ValueError(f"problem_bounds['names'] must be the eight inputs "
                         f"{list(INPUT_COLUMNS)}, got {problem.get('names')!r}")
    design = saltelli_design(problem, n_base, seed, groups=groups, num_resamples=num_resamples)
    cases = [case_from_inputs(row, **options) for row in design.inputs]
    ids = [c.case_id for c in cases]
    unique = tuple({c.case_id: c for c in cases}.values())
    return design, Study(unique, name=name), ids


def _settings(design: SaltelliDesign, groups, case_options) -> dict:
    return {"kind": "simulator-sobol", "seed": design.seed, "problem": design.problem,
            "groups": None if groups is None else {k: list(v) for k, v in dict(groups).items()},
            "case_options": dict(sorted(case_options.items()))}


def _check_folder(folder: Path, settings: dict) -> None:
    """Refuse a folder that holds another study (or a Sobol design with other settings)."""
    path = folder / SOBOL_SETTINGS_FILE
    if path.is_file():
        old = json.loads(path.read_text(encoding="utf-8"))
        old.pop("n_base", None)
        new = json.loads(json.dumps(settings))  # the same JSON types as the file
        if old != new:
            diff = [k for k in new if old.get(k) != new.get(k)]
            raise ValueError(f"{folder} holds a simulator-Sobol study with other settings "
                             f"({', '.join(diff)}); use another folder or the same settings")
    elif (folder / "study.toml").is_file() or (folder / "cases").is_dir():
        raise ValueError(f"{folder} holds a study that is not a simulator-Sobol design; "
                         "use an empty or new folder")


def estimate_run_time(cases: Sequence[Case], *, folder: str | os.PathLike | None = None) -> float:
    """Rough CPU time to simulate ``cases`` on one core [s].

    The cost of a run grows with its time steps and rail modes. The cost per step and mode is
    taken from the finished records in ``folder`` when there are some (this machine, this
    solver), else from :data:`SECONDS_PER_STEP_MODE`.

    Parameters
    ----------
    cases : sequence of Case
        The cases to run.
    folder : path, optional
        A study folder whose records calibrate the estimate.

    Returns
    -------
    float
        Estimated seconds on one core [s].
    """
    per_step_mode = SECONDS_PER_STEP_MODE
    if folder is not None:
        wall = work = 0.0
        for rec in CaseStore(folder).read_all().values():
            rep = rec.get("report") or {}
            if rec.get("status") == "ok" and rep.get("steps") and rep.get("n_modes"):
                wall += float(rec.get("wall_time_s", 0.0))
                work += float(rep["steps"]) * float(rep["n_modes"])
        if work > 0.0 and wall > 0.0:
            per_step_mode = wall / work
    total = 0.0
    layout: dict = {}
    for case in cases:
        track = case.resolved_track()
        key = (track.length, track.sleeper_spacing, case.dt)
        if key not in layout:  # steps = travel / (V dt): the travel is the same for most cases
            _, steps, _ = run_layout(case.train(), track, 1.0, case.dt)
            layout[key] = (steps * case.dt, track.mode_count if case.n_modes is None
                           else case.n_modes)
        travel, modes = layout[key]
        total += travel / (case.speed * case.dt) * float(modes or 1) * per_step_mode
    return total


def _workers(n_jobs, scheduler, local_cluster) -> int | None:
    if scheduler:
        return None
    cores = os.cpu_count() or 1
    if n_jobs is None:
        return cores
    return n_jobs if n_jobs > 0 else max(1, cores + 1 + n_jobs)


def _announce(todo: Sequence[Case], folder: Path, n_jobs, scheduler, local_cluster, n_total) -> None:
    seconds = estimate_run_time(todo, folder=folder)
    if seconds < ANNOUNCE_AFTER_S:
        return
    workers = _workers(n_jobs, scheduler, local_cluster)
    where = (f"about {_duration(seconds / workers)} on {workers} worker(s)" if workers
             else "divided by the cluster's workers")
    print(f"simulator Sobol: {len(todo)} of {n_total} runs to do, about {_duration(seconds)} of "
          f"CPU time ({where}); interrupt at will, rerun to resume", file=sys.stderr)


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def simulator_sobol(
    folder: str | os.PathLike,
    n_base: int = 1024,
    seed: int = 0,
    *,
    outputs: Sequence[str] | None = None,
    groups: Mapping[str, Sequence[str]] | None = None,
    problem_bounds: Mapping | None = None,
    # where to run: run_study's own options, spelled as there and passed on unchanged
    n_jobs: int | None = -1,
    scheduler: str | None = None,
    scheduler_security=None,
    local_cluster: bool = False,
    progress: bool = True,
    estimator: str = "ratio",
    num_resamples: int = 1000,
    conf_level: float = 0.95,
    evaluate: Callable[[Case], dict] | None = None,
    **case_options,
) -> SobolResult:
    """Sobol indices of the simulator: the Saltelli design run as a resumable study.

    Parameters
    ----------
    folder : path
        Study folder (created if needed; an interrupted run in it resumes).
    n_base : int
        Base samples ``N`` [-], a power of two; ``N (k + 2)`` runs (10 240 for ``N = 1024`` and
        the eight inputs, fewer when rows repeat).
    seed : int
        Seeds the Sobol sequence and the bootstrap [-].
    outputs : str or sequence of str, optional
        Output columns of the study table to analyse: ``"absolute"`` (the six maxima as in the
        paper, :data:`railviz.result.ABSOLUTE_OUTPUTS`), ``"dynamic"`` (with the static and
        self-weight parts taken out, :data:`railviz.result.DYNAMIC_OUTPUTS`, and the dynamic
        factor) or names; default: all of :data:`SIMULATOR_OUTPUTS` (both sets).
    groups : mapping, optional
        Indices of groups of inputs (see :func:`~railviz.sensitivity.saltelli_design`).
    problem_bounds : dict, optional
        The inputs' ranges; default :func:`paper_input_bounds`.
    n_jobs, scheduler, scheduler_security, local_cluster : optional
        Where to run, as in :func:`railviz.studies.run_study` (local processes, a Dask
        scheduler ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` with its TLS settings, a Dask
        local cluster).
    progress : bool
        Progress bar, and a one-line time estimate before a long run, on stderr.
    estimator : {"ratio", "janon", "martinez", "saltelli"}
        The estimators of the indices (see :func:`~railviz.sensitivity.analyze_saltelli`),
        checked before anything runs.
    num_resamples, conf_level : int, float
        Bootstrap of the intervals (see :func:`~railviz.sensitivity.analyze_saltelli`).
    evaluate : callable, optional
        ``evaluate(case) -> dict`` instead of the simulator (as in ``run_study``).
    **case_options
        Go to :func:`~railviz.studies.case_from_inputs` (base vehicle and track, irregularity
        seed and FRA class, ``dt`` [s], ``n_modes``, ``initial``).

    Returns
    -------
    SobolResult
        ``kind == "simulator"``; ``samples`` has the design, the outputs and the case ids;
        ``settings["folder"]`` and ``settings["run"]`` (the :class:`~railviz.studies.StudyRun`).

    Raises
    ------
    ValueError
        Bad sizes (before anything is allocated or written), a folder holding another study,
        or tasks lost by the backend (rerun to finish them).
    KeyboardInterrupt
        After saving what finished, when interrupted; rerun to resume.
    """
    options = _check_case_options(case_options, "simulator_sobol")
    estimator = _check_estimator(estimator)
    design, study, ids = simulator_sobol_study(n_base, seed, problem_bounds=problem_bounds,
                                               groups=groups, num_resamples=num_resamples,
                                               **options)
    outputs = _resolve_outputs(outputs)
    folder = Path(folder)
    settings = _settings(design, groups, options)
    _check_folder(folder, settings)
    new = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / SOBOL_SETTINGS_FILE,
                      json.dumps({**settings, "n_base": design.n_base}, indent=1) + "\n")
    try:
        if progress:
            done = set(CaseStore(folder).read_all())
            _announce([c for c in study.cases if c.case_id not in done], folder, n_jobs,
                      scheduler, local_cluster, len(study.cases))
        # the folder was checked above (same Sobol design, or new): its study definition may be
        # replaced by this one, e.g. a design with another n_base (the records are kept)
        run = run_study(study, folder, n_jobs=n_jobs, scheduler=scheduler,
                        scheduler_security=scheduler_security, local_cluster=local_cluster,
                        progress=progress, evaluate=evaluate, force=True)
    except Exception:
        if new and not (folder / "cases").exists():  # nothing ran (no scheduler, ...): no trace
            shutil.rmtree(folder, ignore_errors=True)
        raise
    if run.lost:
        raise ValueError(f"{run.lost} of {run.total} runs were lost ({run.backend_error or 'no message'}); "
                         f"rerun to finish them")
    result = _analyse(design, run.table, ids, outputs, estimator, num_resamples, conf_level,
                      seed)
    result.settings.update(folder=str(folder), run=run, case_options=options)
    return result


def _analyse(design, table, ids, outputs, estimator, num_resamples, conf_level,
             seed) -> SobolResult:
    values = _outputs_by_case(table, ids, outputs)
    result = analyze_saltelli(design, values, estimator=estimator, num_resamples=num_resamples,
                              conf_level=conf_level, seed=seed)
    result.samples.insert(0, "case_id", ids)
    return result


# Options spelled out like sobol.analyze_saltelli's and factorial_sobol's on purpose: each
# public function lists its own (help(), the docs), the checks are shared.
def load_simulator_sobol(
    folder: str | os.PathLike,
    *,
    n_base: int | None = None,
    outputs: Sequence[str] | None = None,
    estimator: str = "ratio",
    num_resamples: int = 1000,
    conf_level: float = 0.95,
) -> SobolResult:
    """The Sobol indices of a finished :func:`simulator_sobol` folder, without running anything.

    Parameters
    ----------
    folder : path
        A folder written by :func:`simulator_sobol`.
    n_base : int, optional
        Analyse the first ``n_base`` base samples only (a power of two, at most the folder's):
        the indices of the smaller design, e.g. of the part an unfinished run has done.
    outputs : str or sequence of str, optional
        As in :func:`simulator_sobol`; default: every output of :data:`SIMULATOR_OUTPUTS`.
    estimator : {"ratio", "janon", "martinez", "saltelli"}
        The estimators (see :func:`~railviz.sensitivity.analyze_saltelli`): the same records
        can be analysed with each.
    num_resamples, conf_level : int, float
        Bootstrap of the intervals over the base samples.

    Returns
    -------
    SobolResult

    Raises
    ------
    ValueError
        Not a simulator-Sobol folder, or runs missing (rerun :func:`simulator_sobol`).
    """
    estimator = _check_estimator(estimator)
    folder = Path(folder)
    path = folder / SOBOL_SETTINGS_FILE
    if not path.is_file():
        raise ValueError(f"{folder} is not a simulator-Sobol folder (no {SOBOL_SETTINGS_FILE})")
    s = json.loads(path.read_text(encoding="utf-8"))
    if n_base is None:
        n_base = s["n_base"]
    elif check_sobol_sizes(n_base, num_resamples)[0] > s["n_base"]:
        raise ValueError(f"n_base must be at most the folder's {s['n_base']}, got {n_base}")
    problem = {k: v for k, v in s["problem"].items() if k != "groups"}
    design, study, ids = simulator_sobol_study(n_base, s["seed"], problem_bounds=problem,
                                               groups=s.get("groups"),
                                               num_resamples=num_resamples,
                                               **s.get("case_options", {}))
    # the records of this design's cases (no need for the table of a bigger, unfinished design)
    store = CaseStore(folder)
    records = [store.read(c.case_id) for c in study.cases]
    left = sum(r is None for r in records)
    if left:
        raise ValueError(f"{folder}: {left} of {len(study.cases)} runs are not done; rerun "
                         "simulator_sobol with the same settings to finish them")
    table = pd.DataFrame([{"case_id": r["case_id"], "status": r["status"], **r.get("outputs", {})}
                          for r in records])
    result = _analyse(design, table, ids, _resolve_outputs(outputs), estimator, num_resamples,
                      conf_level, s["seed"])
    result.settings.update(folder=str(folder), case_options=s.get("case_options", {}))
    return result


# --------------------------------------------------------------------------------------------
# the shipped indices
# --------------------------------------------------------------------------------------------
def write_simulator_precomputed(result: SobolResult, path: str | os.PathLike | None = None) -> Path:
    """Write the indices of a simulator Sobol result as a tidy CSV.

    The rows are ``result.indices`` with ``analysis = "sobol_simulator"`` first (the format of
    :func:`railviz.sensitivity.to_tidy`) and the design's size in ``n_base`` and, per output,
    ``n_base_used`` (base samples without a failed run).

    Parameters
    ----------
    result : SobolResult
        From :func:`simulator_sobol` or :func:`load_simulator_sobol`.
    path : path, optional
        Default: the package's :data:`SIMULATOR_PRECOMPUTED_PATH`.

    Returns
    -------
    Path
        The file written (atomically).
    """
    if not isinstance(result, SobolResult) or result.kind != "simulator":
        raise ValueError("result must be a simulator SobolResult (simulator_sobol, "
                         "load_simulator_sobol)")
    path = SIMULATOR_PRECOMPUTED_PATH if path is None else Path(path)
    used = result.summary.set_index("output")["n_base_used"]
    df = result.indices.assign(n_base=result.settings["n_base"],
                               n_base_used=result.indices["output"].map(used))
    df.insert(0, "analysis", "sobol_simulator")
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, df.to_csv(index=False, lineterminator="\n"))
    return path


def load_simulator_precomputed(path: str | os.PathLike | None = None) -> pd.DataFrame:
    """The shipped simulator Sobol indices of the paper's problem (both output sets).

    Parameters
    ----------
    path : path, optional
        A file written by :func:`write_simulator_precomputed`; default: the package's
        :data:`SIMULATOR_PRECOMPUTED_PATH` (``N = 4096`` base samples, seed 0, the paper's
        cases of :func:`~railviz.studies.case_from_inputs`).

    Returns
    -------
    DataFrame
        Like ``SobolResult.indices`` (``output, input, symbol, index, value, low, high, rank,
        estimate, half_width``) plus ``n_base`` and ``n_base_used``.
    """
    path = SIMULATOR_PRECOMPUTED_PATH if path is None else Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"no simulator Sobol indices at {path}; compute them with "
            "railviz.sensitivity.simulator_sobol(FOLDER, 4096) and write_simulator_precomputed")
    df = pd.read_csv(path)
    if "analysis" not in df.columns or not (df["analysis"] == "sobol_simulator").all():
        raise ValueError(f"{path} is not a simulator Sobol table (analysis 'sobol_simulator')")
    return df.drop(columns="analysis")
