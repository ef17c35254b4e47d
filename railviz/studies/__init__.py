"""Parameter studies: cases, designs, Monte Carlo, parallel and resumable runs.

>>> from railviz import studies
>>> study = studies.Study(studies.paper_factorial())        # the 64 cases of section 3.1
>>> run = studies.run_study(study, "studies/paper")          # doctest: +SKIP
>>> table = studies.load_results("studies/paper")            # doctest: +SKIP

A study is a list of :class:`Case` objects (vehicle, track, speed, irregularity, solver
settings). :func:`run_study` runs it into a folder, one atomic record per finished case, so an
interrupted study resumes and a rerun recomputes nothing; :func:`run_cases` runs cases in memory
and returns the same table. See ``docs/studies.md``.
"""

from railviz.studies.case import (
    FACTOR_COLUMNS,
    IDENTITY_COLUMNS,
    INPUT_COLUMNS,
    NO_SEED,
    OUTPUT_COLUMNS,
    Case,
    irregularity_from_dict,
)
from railviz.studies.design import *  # noqa: F403
from railviz.studies.design import __all__ as _design
from railviz.studies.folder import (
    FolderBusyError,
    StudyStatus,
    load_results,
    study_status,
)
from railviz.studies.runner import (
    StudyInterrupted,
    StudyRun,
    run_cases,
    run_study,
    run_task,
    simulate_case,
)
from railviz.studies.store import convergence, summarize
from railviz.studies.studyfile import load_study, study_from_toml
from railviz.studies.validate import check_case

__all__ = [
    *_design,
    "Case",
    "irregularity_from_dict",
    "load_study",
    "study_from_toml",
    "run_study",
    "run_cases",
    "run_task",
    "simulate_case",
    "StudyRun",
    "StudyInterrupted",
    "StudyStatus",
    "FolderBusyError",
    "check_case",
    "load_results",
    "study_status",
    "summarize",
    "convergence",
    "OUTPUT_COLUMNS",
    "INPUT_COLUMNS",
    "FACTOR_COLUMNS",
    "IDENTITY_COLUMNS",
    "NO_SEED",
]
