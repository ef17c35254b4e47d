"""The paper's neural-network sensitivity analysis (section 3.2, Tables 5-6, Figures 8-12).

For each of the six maxima of a study, an ensemble of small back-propagation networks maps the
eight normalised inputs (V, Cp, Kp, Mv, Ks2, Kf, Cf, irregularity type) to the normalised
output. Networks whose errors and correlations fall in Table 6's admissibility ranges are kept;
input contributions come from their weights (:mod:`railviz.sensitivity.importance`) and are
condensed by the method of recurrence (:mod:`railviz.sensitivity.recurrence`).

Choices the paper leaves open (also in ``docs/sensitivity.md``)
------------------------------------------------------------------
* **Iteration** = one full-batch epoch: the gradient of the loss over all training cases,
  then one momentum step. The alternative reading (one pattern presented per iteration) would
  give 58 times less training; an epoch is the reading under which 100k-200k iterations is
  "enough", and the one that costs the most, so the benchmark targets it.
* **Loss** = half the mean squared error over the training cases (scikit-learn's
  ``squared_error``); the learning rate therefore acts on the mean gradient.
* **Update** = classical momentum, ``v <- 0.8 v - lr g``, ``w <- w + v`` (Table 5's momentum
  factor; scikit-learn's SGD with ``nesterovs_momentum=False``).
* **Output unit**: linear by default (``output_activation="linear"``). Outputs are normalised by
  their maximum, so the largest case has the target 1.0, which a logistic unit reaches only
  asymptotically, pushing its weights to grow without bound on that case; a linear unit is the
  regression standard and matches scikit-learn. Hidden units are logistic sigmoids (Table 5's
  transfer function). ``"sigmoid"`` is available.
* **Architecture draw**: number of hidden layers uniform in {1, 2, 3}, each layer's width
  uniform in {5, ..., 9} independently, learning rate uniform in [0.01, 0.1], iteration count
  uniform in [100 000, 200 000]. Table 5's "6 input nodes" is read as a misprint for the eight
  inputs section 3.2 lists.
* **Initial weights**: Glorot-uniform as scikit-learn uses for logistic units,
  ``U(-b, b)``, ``b = sqrt(2 / (fan_in + fan_out))``, for weights and biases.
* **Split**: for every network its own random 58/6 train/test split (Table 5: test set 10 % of
  the training set, chosen at random), drawn with scikit-learn's ``train_test_split``.
* **Normalisation**: every input and output divided by its maximum absolute value over the
  study (scikit-learn's ``MaxAbsScaler``), before the split, as the paper describes.
* **Several Monte Carlo samples per case** are averaged first, so a case is never both in the
  training and in the test set.

Beyond the paper (the choices are in ``docs/sensitivity.md``)
--------------------------------------------------------------
* **Table 6** is read by default as acceptable values: RMS errors at most 0.10 (training) and
  0.12 (test), correlations at least 0.5 (:data:`TABLE6`). The literal two-sided reading
  (:data:`TABLE6_TWO_SIDED`) rejects a network whose error is *below* 0.02, i.e. one that fits
  well. Both kept shares are reported; a network failing the chosen reading is never used. An
  output that keeps fewer than ``min_group`` networks gets no hierarchy.
* **Garson** in both forms (``"garson"``: Goh's |v|-weighted form, the default; and
  ``"garson_classic"``: the NeuralNetTools form), and **Olden** ranked by magnitude.
* **Recurrence** over a real group (:mod:`railviz.sensitivity.recurrence`).
* **Calibration** (:mod:`railviz.sensitivity.calibration`): the same ensemble on synthetic
  responses with known drivers, and on permuted outputs (the null floor).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from railviz._warnings import warn

from ._ensemble import (
    DEFAULT_METHOD,
    METHODS,
    READINGS,
    TABLE6,
    TABLE6_TWO_SIDED,
    Admissibility,
    EnsembleTarget,
    condense,
    ensemble_settings,
    run_ensembles,
)
from ._trainer import MAX_ITERATIONS, MAX_NETWORKS, MLP, PRECISIONS, train_mlps
from ._vocabulary import (  # re-exported: the vocabulary of the analysis
    ABSOLUTE_OUTPUTS, CONFOUNDED_PAIRS, DYNAMIC_OUTPUTS, FACTORS, GROUPS, INPUT_LABELS,
    INPUT_SYMBOLS, INPUTS, INPUTS_OF_FACTOR, OUTPUT_LABELS, OUTPUT_SETS, OUTPUT_SYMBOLS, OUTPUTS,
    prepare_table, resolve_outputs,
)
from .calibration import calibration_targets, condense_calibration

__all__ = [
    "ABSOLUTE_OUTPUTS",
    "DYNAMIC_OUTPUTS",
    "OUTPUTS",
    "OUTPUT_SETS",
    "INPUTS",
    "INPUT_SYMBOLS",
    "OUTPUT_SYMBOLS",
    "OUTPUT_LABELS",
    "INPUT_LABELS",
    "GROUPS",
    "FACTORS",
    "INPUTS_OF_FACTOR",
    "CONFOUNDED_PAIRS",
    "METHODS",
    "DEFAULT_METHOD",
    "Admissibility",
    "TABLE6",
    "TABLE6_TWO_SIDED",
    "PAPER_ADMISSIBILITY",
    "MAX_NETWORKS",
    "MAX_ITERATIONS",
    "MLP",
    "AnnSensitivityResult",
    "EnsembleTarget",
    "prepare_table",
    "resolve_outputs",
    "train_mlps",
    "run_ensembles",
    "ann_sensitivity",
]

#: Kept for existing callers: the default reading of Table 6.
PAPER_ADMISSIBILITY = TABLE6


@dataclass(frozen=True)
class AnnSensitivityResult:
    """Result of :func:`ann_sensitivity`.

    Attributes
    ----------
    contributions : DataFrame
        Tidy, one row per output, input and method (:data:`METHODS`): ``value`` (mean over the
        recurrence group; Garson shares sum to 1, Olden shares are signed with absolute values
        summing to 1 per network), ``low, high`` (percentiles across the group), ``rank``
        (1 = largest ``|value|``), ``all_mean, all_low, all_high`` (over all admissible
        networks), ``n_networks, n_admissible, share_kept, group_size, group_required,
        ranking_depth, recurrence_rule``. Outputs without a hierarchy have no rows.
    groups : DataFrame
        ``output, group, method, value, low, high, group_size`` for the groups of
        :data:`GROUPS` (Figure 12; per-network sums, Olden of absolute shares).
    factors : DataFrame
        ``output, factor, method, value, low, high, rank, group_size``: per-network *means* of
        the shares of the inputs each factorial factor sets (:data:`INPUTS_OF_FACTOR`), averaged
        over the recurrence group -- the quantity to compare with factorial Sobol indices.
    summary : DataFrame
        One row per output: ``n_networks``, ``n_admissible``, ``share_kept`` (chosen reading),
        ``share_kept_acceptable``, ``share_kept_two_sided``, ``reading``, ``status`` (``"ok"``,
        ``"no admissible network"`` or ``"too few admissible networks"``), ``message``.
    networks : DataFrame
        One row per trained network: architecture, learning rate, iterations, errors,
        correlations, ``admissible`` (chosen reading), ``admissible_acceptable``,
        ``admissible_two_sided``, ``in_group_<method>``, test cases.
    network_contributions : DataFrame
        ``output, network, method, input, value`` for every trained network.
    calibration : CalibrationResult or None
        The calibration cases (:mod:`railviz.sensitivity.calibration`), when run.
    models : dict
        Output name -> tuple of :class:`MLP`.
    settings : dict
        The parameters of the analysis.
    """

    contributions: pd.DataFrame
    groups: pd.DataFrame
    factors: pd.DataFrame
    summary: pd.DataFrame
    networks: pd.DataFrame
    network_contributions: pd.DataFrame
    calibration: object = None
    models: dict = field(default_factory=dict, repr=False)
    settings: dict = field(default_factory=dict)

    @property
    def share_kept(self) -> float:
        """Share of all trained networks that passed the chosen Table 6 reading [-]."""
        return float(self.networks["admissible"].mean())

    @property
    def outputs_without_hierarchy(self) -> tuple[str, ...]:
        """Outputs that kept too few admissible networks to form a hierarchy."""
        s = self.summary
        return tuple(s.loc[s["status"] != "ok", "output"])

    @property
    def messages(self) -> list[str]:
        """Plain one-line messages about outputs without a hierarchy (for the console)."""
        s = self.summary
        return list(s.loc[s["status"] != "ok", "message"])

    def ranking(self, output: str, method: str = DEFAULT_METHOD) -> list[str]:
        """Inputs of ``output`` ordered by decreasing recurrence-mean contribution."""
        c = self.contributions
        c = c[(c["output"] == output) & (c["method"] == method)]
        return list(c.sort_values("rank")["input"])


def _normalised_inputs(df: pd.DataFrame, inputs: Sequence[str]) -> tuple[np.ndarray, list[str]]:
    X_raw = df[list(inputs)].to_numpy(dtype=float)
    varying = np.ptp(X_raw, axis=0) > 0.0
    if not varying.all():
        dropped = [c for c, v in zip(inputs, varying) if not v]
        warn(f"inputs constant over the study are left out of the networks: {dropped}",
             stacklevel=3)
    used = [c for c, v in zip(inputs, varying) if v]
    if not used:
        raise ValueError("no input varies over the study table")
    X = X_raw[:, varying]
    return X / np.max(np.abs(X), axis=0), used


def _scaled(y: np.ndarray) -> np.ndarray:
    scale = np.max(np.abs(y))
    return y / scale if scale > 0 else y


def ann_sensitivity(
    table: pd.DataFrame,
    outputs: str | Sequence[str] | None = None,
    n_networks: int = 60,
    iterations=(100_000, 200_000),
    seed: int = 0,
    progress: bool = False,
    *,
    inputs: Sequence[str] = INPUTS,
    hidden_layers=(1, 3),
    hidden_units=(5, 9),
    learning_rate=(0.01, 0.1),
    momentum: float = 0.8,
    n_test: int | None = None,
    output_activation: str = "linear",
    admissibility: Admissibility | str = TABLE6,
    min_group: int = 5,
    min_share: float = 0.2,
    percentiles: tuple[float, float] = (5.0, 95.0),
    calibrate: bool = True,
    n_threads: int | None = None,
    precision: str = "float32",
) -> AnnSensitivityResult:
    """The paper's ANN sensitivity analysis of a study table, with its calibration.

    Parameters
    ----------
    table : DataFrame
        Study table (docs/api.md, "Study table"); rows with ``status == "ok"`` are used.
    outputs : str or sequence of str, optional
        Output columns or set names (``"dynamic"``, the default, or ``"absolute"``).
    n_networks : int
        Networks per output (paper: 60; at most :data:`MAX_NETWORKS`).
    iterations : int or (int, int)
        Full-batch epochs per network, or the range they are drawn from (paper: 100k-200k; at
        most :data:`MAX_ITERATIONS`).
    seed : int
        Seeds everything (architectures, learning rates, splits, initial weights, calibration);
        each output draws from its own stream derived from ``seed`` and its name.
    progress : bool
        Show a tqdm progress bar (networks trained).
    inputs : sequence of str
        Input columns (default: the paper's eight). Constant columns are dropped with a warning.
    hidden_layers, hidden_units : (int, int)
        Ranges of the number of hidden layers and of their widths (paper: 1-3 and 5-9).
    learning_rate : (float, float)
        Range of the learning rate [-] (paper: 0.01-0.1).
    momentum : float
        Momentum factor [-] (paper: 0.8).
    n_test : int, optional
        Test cases per network (default ``round(6/64 * n_cases)``, at least 3: the paper's 6).
    output_activation : {"linear", "sigmoid"}
        Output unit (see the module notes for why linear is the default).
    admissibility : Admissibility or {"acceptable", "two-sided"}
        Reading of Table 6 (default: acceptable values, :data:`TABLE6`).
    min_group, min_share : int, float
        A recurrence group holds at least ``max(min_group, min_share * n_admissible)``
        networks; an output with fewer than ``min_group`` admissible networks has no hierarchy.
    percentiles : (float, float)
        Spread reported as ``low``/``high`` [%].
    calibrate : bool
        Also train the calibration ensembles (:mod:`railviz.sensitivity.calibration`) on the
        same design (about as many networks again as five outputs).
    n_threads : int, optional
        Worker threads for training.
    precision : {"float32", "float64"}
        Arithmetic of the training passes; the weights are float64 in both. ``"float32"`` is
        about 2.5 times faster and gives the same tables to within the spread of the ensemble
        (``docs/sensitivity.md``, "Speed"); ``"float64"`` reproduces scikit-learn's trainer.

    Returns
    -------
    AnnSensitivityResult
        Outputs whose networks fail the filter are listed in ``summary`` (``status``) and
        :attr:`AnnSensitivityResult.outputs_without_hierarchy`; they have no hierarchy rows.
    """
    outputs = resolve_outputs(outputs)
    if isinstance(admissibility, str):
        if admissibility not in READINGS:
            raise ValueError(f"admissibility must be one of {list(READINGS)} or an Admissibility, "
                             f"got {admissibility!r}")
        admissibility = READINGS[admissibility]
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {list(PRECISIONS)}, got {precision!r}")
    st = ensemble_settings(n_networks, iterations, hidden_layers, hidden_units, learning_rate,
                            momentum, output_activation, min_group, min_share, percentiles)
    df = prepare_table(table, inputs, outputs)
    X, used = _normalised_inputs(df, inputs)
    targets = [EnsembleTarget(o, _scaled(df[o].to_numpy(dtype=float))) for o in outputs]
    cal_targets = calibration_targets(df, used, outputs[0], st["n_networks"], seed) if calibrate else []
    ensembles = run_ensembles(X, targets + cal_targets, seed=seed, n_test=n_test,
                              progress=progress, n_threads=n_threads, settings=st,
                              precision=precision)
    tables = condense(ensembles[: len(targets)], used, st, admissibility)
    calibration = (condense_calibration(ensembles[len(targets):], used, st, admissibility)
                   if calibrate else None)
    n_cases = X.shape[0]
    settings = dict(
        st, seed=seed, n_cases=n_cases,
        n_test=n_test if n_test is not None else max(3, int(round(n_cases * 6 / 64))),
        admissibility=admissibility, reading=admissibility.reading, inputs=tuple(used),
        precision=precision,
        outputs=outputs, methods=METHODS, default_method=DEFAULT_METHOD,
        iteration="one full-batch epoch (gradient of 0.5*MSE over the training cases)",
        normalisation="divided by the maximum absolute value over the study",
    )
    return AnnSensitivityResult(
        contributions=tables["contributions"], groups=tables["groups"], factors=tables["factors"],
        summary=tables["summary"], networks=tables["networks"],
        network_contributions=tables["network_contributions"], calibration=calibration,
        models={e.name: tuple(e.models) for e in ensembles[: len(targets)]}, settings=settings,
    )
