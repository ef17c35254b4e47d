"""Sensitivity analysis of the study maxima.

* The paper's method (section 3): :func:`ann_sensitivity` -- ensembles of back-propagation
  networks, Table 6's admissibility filter (:data:`TABLE6`, or the literal
  :data:`TABLE6_TWO_SIDED`), Garson (both forms) and Olden contributions (:func:`garson`,
  :func:`olden`), the method of recurrence over a real group (:func:`recurrence`), Figure 12's
  groups, and the calibration of the method on synthetic responses of the same design
  (:mod:`railviz.sensitivity.calibration`).
* Beyond the paper: :func:`factorial_sobol` (exact Sobol indices of the factorial's five
  factors), :func:`group_sobol` (the same for the paper's groups of inputs, to set beside the
  ANN's group shares), :func:`simulator_sobol` (the Saltelli design on the eight inputs varied
  independently, :func:`paper_input_bounds`, run on the simulator as a resumable study) and
  :func:`sobol_on_simulator` (the same design on any model).
* :func:`compare`, :func:`ranking_agreement`, :func:`paper_comparison`, :func:`write_report` put
  the methods and the paper side by side; :func:`load_precomputed` returns the shipped tables of
  the paper's study; charts are in :mod:`railviz.sensitivity.plots` (HoloViews, imported lazily)
  and :func:`railviz.sensitivity.figures.write_figures` writes them as HTML and PNG files.

The outputs analysed by default are the dynamic ones (:data:`DYNAMIC_OUTPUTS`); the paper's
absolute maxima are :data:`ABSOLUTE_OUTPUTS`. See ``docs/sensitivity.md``.
"""

# The shared vocabulary is public as a whole (its __all__).
from ._vocabulary import *  # noqa: F403
from ._vocabulary import __all__ as _vocabulary
from .ann import (
    DEFAULT_METHOD,
    MAX_ITERATIONS,
    MAX_NETWORKS,
    METHODS,
    MLP,
    PAPER_ADMISSIBILITY,
    TABLE6,
    TABLE6_TWO_SIDED,
    Admissibility,
    AnnSensitivityResult,
    ann_sensitivity,
    train_mlps,
)
from .calibration import CALIBRATION_CASES, CalibrationCase, CalibrationResult
from .importance import GARSON_FORMS, garson, olden, olden_ranking, olden_share
from .recurrence import RecurrenceResult, rank_inputs, recurrence, required_group_size
from .report import (
    PAPER_HIERARCHY,
    PRECOMPUTED_PATH,
    REGENERATE_COMMAND,
    compare,
    compare_groups,
    load_precomputed,
    paper_comparison,
    ranking_agreement,
    to_tidy,
    write_precomputed,
    write_report,
)
from .simulator import (
    SobolModel,
    estimate_run_time,
    load_simulator_precomputed,
    load_simulator_sobol,
    simulator_sobol,
    simulator_sobol_study,
    sobol_model,
    write_simulator_precomputed,
)
from .sobol import (
    SOBOL_ESTIMATORS,
    SaltelliDesign,
    SobolResult,
    analyze_saltelli,
    check_sobol_sizes,
    factorial_sobol,
    group_sobol,
    input_bounds_from_table,
    paper_input_bounds,
    saltelli_design,
    sobol_on_simulator,
)

__all__ = [
    *_vocabulary,
    "CALIBRATION_CASES",
    "DEFAULT_METHOD",
    "GARSON_FORMS",
    "MAX_ITERATIONS",
    "MAX_NETWORKS",
    "METHODS",
    "MLP",
    "PAPER_ADMISSIBILITY",
    "PAPER_HIERARCHY",
    "PRECOMPUTED_PATH",
    "REGENERATE_COMMAND",
    "SOBOL_ESTIMATORS",
    "TABLE6",
    "TABLE6_TWO_SIDED",
    "Admissibility",
    "AnnSensitivityResult",
    "CalibrationCase",
    "CalibrationResult",
    "RecurrenceResult",
    "SaltelliDesign",
    "SobolModel",
    "SobolResult",
    "analyze_saltelli",
    "check_sobol_sizes",
    "estimate_run_time",
    "group_sobol",
    "load_simulator_precomputed",
    "load_simulator_sobol",
    "saltelli_design",
    "simulator_sobol",
    "simulator_sobol_study",
    "sobol_model",
    "write_simulator_precomputed",
    "ann_sensitivity",
    "compare",
    "compare_groups",
    "factorial_sobol",
    "garson",
    "input_bounds_from_table",
    "load_precomputed",
    "olden",
    "olden_ranking",
    "olden_share",
    "paper_comparison",
    "paper_input_bounds",
    "rank_inputs",
    "ranking_agreement",
    "recurrence",
    "required_group_size",
    "sobol_on_simulator",
    "to_tidy",
    "train_mlps",
    "write_precomputed",
    "write_report",
]
