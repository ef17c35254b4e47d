"""Variance-based (Sobol) sensitivity of the six maxima -- beyond the paper.

Three analyses:

* :func:`factorial_sobol` -- **exact** first-order and total indices of the five factors of a
  full-factorial study (train, fastener, ground, spectrum, speed), from the ANOVA decomposition
  of the table itself: with every factor uniform over its levels,
  ``S_i = Var(E[Y | X_i]) / Var(Y)`` and ``ST_i = E[Var(Y | X_~i)] / Var(Y)`` are finite sums
  over the cells of the design, no sampling involved. They answer "how much of the spread over
  the 64 cases does each factor explain", but cannot split a factor into the inputs it sets
  together (the vehicle sets Mv and Ks2, the fastener Kp and Cp, the ground Kf and Cf).
* :func:`group_sobol` -- the same exact decomposition for groups of inputs made of whole
  factors (the paper's four groups of Figure 12), what the ANN's group shares compare with.
* :func:`sobol_on_simulator` -- Monte Carlo (pick-freeze) indices of the **eight inputs varied
  independently** over the paper's ranges (:func:`paper_input_bounds`), by running the simulator
  on SALib's Saltelli design (:func:`saltelli_design`, :func:`analyze_saltelli`). This separates the
  tied pairs. :func:`railviz.sensitivity.simulator_sobol` runs that design on the simulator as
  a resumable study.

Confidence intervals
--------------------
Factorial: a bootstrap, percentile intervals. With several Monte Carlo samples per case
(irregularity realisations), the samples are resampled within each case and the cell means
recomputed: the interval shows the Monte Carlo uncertainty of the indices (Monte Carlo scatter
also biases very small indices up a little: the ``noise_share`` column of ``summary`` says how
much scatter there is). With one sample per case the exact indices have no sampling error; the
interval then comes from resampling the cases. Naive case resampling drops about a third of the
cells per replicate and leaves the others without the partners ``ST`` needs (biasing it down),
so each index is first written as a mean of per-case terms computed on the whole grid
(:func:`_case_terms`, Jansen's pick-freeze identities) and the bootstrap reweights those terms --
the way a Monte Carlo Sobol estimator is bootstrapped over its base samples. This interval says
how much the indices rest on individual cases: a robustness measure, not a Monte Carlo error.
A reweighted replicate is not an exact decomposition and can leave [0, 1]; the percentile
interval is clipped to [0, 1], where every index lies.

Simulator: a bootstrap (``num_resamples``) over the base samples of the chosen estimator
(:func:`analyze_saltelli`: by default the ``"ratio"`` form, exact for an input that does nothing
or everything; SALib's own bootstrap for ``"saltelli"``); ``low``/``high`` = estimate -/+ the
half-width at ``conf_level``, clipped to [0, 1] (``estimate`` and ``half_width`` keep the raw
figures). The estimators are not bounded: an index near 0 can be estimated slightly below 0 and
``value`` is then 0.

References
----------
Jansen, M. J. W. (1999). Analysis of variance designs for model output. Computer Physics
Communications 117, 35-43.
Sobol', I. M. (2001). Global sensitivity indices for nonlinear mathematical models and their
Monte Carlo estimates. Mathematics and Computers in Simulation 55, 271-280.
Saltelli, A. et al. (2010). Variance based sensitivity analysis of model output. Design and
estimator for the total sensitivity index. Computer Physics Communications 181, 259-270.
Herman, J., Usher, W. (2017). SALib: an open-source Python library for sensitivity analysis.
Journal of Open Source Software 2(9), 97.
Janon, A., Klein, T., Lagnoux, A., Nodet, M., Prieur, C. (2014). Asymptotic normality and
efficiency of two Sobol index estimators. ESAIM: Probability and Statistics 18, 342-364.
Martinez, J.-M. (2011). Analyse de sensibilite globale par decomposition de la variance.
Journee des GdR Ondes et MASCOT Num, Institut Henri Poincare, Paris.
"""

from __future__ import annotations

import builtins
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from statistics import NormalDist

import numpy as np
import pandas as pd
from SALib.sample import sobol as sobol_sample
from tqdm.auto import tqdm

from railviz._validation import check_integer
from railviz._warnings import warn

from ._vocabulary import (
    FACTORS,
    GROUPS,
    INPUT_SYMBOLS,
    INPUTS,
    INPUT_UNITS,
    INPUTS_OF_FACTOR,
    OUTPUTS,
    PAPER_LEVELS,
    paper_input_ranges,
    prepare_table,
)

__all__ = [
    "SobolResult",
    "SaltelliDesign",
    "paper_input_bounds",
    "input_bounds_from_table",
    "factorial_sobol",
    "group_sobol",
    "saltelli_design",
    "analyze_saltelli",
    "sobol_on_simulator",
    "check_sobol_sizes",
    "MAX_BASE_SAMPLES",
    "MAX_BOOTSTRAP",
    "MAX_BOOTSTRAP_DRAWS",
    "SOBOL_ESTIMATORS",
]


# A frozen result class after the export list, as in railviz.assembly: alike in shape only.
@dataclass(frozen=True)
class SobolResult:
    """Sobol indices in a tidy table.

    Attributes
    ----------
    indices : DataFrame
        ``output, input, symbol, index`` (``"S1"`` first order, ``"ST"`` total), ``value, low,
        high`` (confidence interval), ``rank`` (1 = largest ``ST`` of the output).
    kind : str
        ``"factorial"`` (exact, five factors) or ``"simulator"`` (Saltelli design, eight inputs).
    summary : DataFrame
        Per output: variance of the output, sum of ``S1`` (1 minus it = interaction share), and
        the method details (runs, cells, bootstrap kind).
    samples : DataFrame, optional
        Simulator analysis only: the design (inputs in SI units) and the model outputs.
    settings : dict
    """

    indices: pd.DataFrame
    kind: str
    summary: pd.DataFrame
    samples: pd.DataFrame | None = field(default=None, repr=False)
    settings: dict = field(default_factory=dict)

    def pivot(self, index: str = "ST") -> pd.DataFrame:
        """Table outputs x inputs of one index."""
        d = self.indices[self.indices["index"] == index]
        return d.pivot(index="output", columns="input", values="value")

    def ranking(self, output: str, index: str = "ST") -> list[str]:
        """Inputs of ``output`` by decreasing index."""
        d = self.indices[(self.indices["output"] == output) & (self.indices["index"] == index)]
        return list(d.sort_values("value", ascending=False, kind="stable")["input"])


# --------------------------------------------------------------------------------------------
# Input ranges
# --------------------------------------------------------------------------------------------



def paper_input_bounds(*, log_scale: Sequence[str] | None = None) -> dict:
    """Ranges of the eight inputs spanned by the paper's study (Tables 3-4, speeds 54-144 km/h).

    Parameters
    ----------
    log_scale : sequence of str, optional
        Inputs sampled uniformly in their logarithm rather than linearly. Default: the three
        that span about an order of magnitude or more (fastener stiffness and damping,
        suspension stiffness), so that the design does not crowd at the stiff end. Pass ``()``
        for uniform sampling of everything.

    Returns
    -------
    dict
        A SALib-style problem: ``names`` (study-table columns, :data:`INPUTS` order),
        ``bounds`` ([low, high] in SI units), ``num_vars``, plus ``scales`` ("linear", "log" or
        "switch"), ``units`` and ``source``. The irregularity is a switch: the design variable is
        uniform on [0, 1] and rounded (below 0.5: code 1 = SNCF spectrum, else code 2 = FRA).

    Notes
    -----
    Values are the spans of the paper's factorial as railviz builds it
    (:func:`~railviz.sensitivity.paper_input_ranges`, from the cases of
    :func:`railviz.studies.paper_factorial`: the presets of those tables, the spectra's codes,
    the speeds converted by :mod:`railviz.units`), so they follow the presets' reading of the
    tables: in particular Table 4's elastic-fastener damping (printed 12 000e3 N s/m) is read
    as 120e3 N s/m. The units are the study table's (:mod:`railviz.studies.schema`).
    """
    # the factorial's levels, read from its cases (presets, spectrum codes, km/h -> m/s)
    bounds = {name: (float(lo), float(hi)) for name, (lo, hi) in paper_input_ranges().items()}
    if log_scale is None:
        log_scale = ("rail_pad_damping_N_s_m", "rail_pad_stiffness_N_m", "secondary_stiffness_N_m")
    speeds = [float(v) for v in PAPER_LEVELS["speed_kmh"]]
    return _problem(bounds, log_scale,
                    source=f"paper Tables 3-4, speeds {min(speeds):g}-{max(speeds):g} km/h")


def input_bounds_from_table(table: pd.DataFrame, *, log_scale: Sequence[str] | None = None) -> dict:
    """Like :func:`paper_input_bounds`, with the ranges taken from a study table's columns."""
    df = prepare_table(table, INPUTS, ())
    bounds = {c: (float(df[c].min()), float(df[c].max())) for c in INPUTS}
    bounds["irregularity_code"] = (1.0, 2.0)
    for c, (lo, hi) in bounds.items():
        if not hi > lo:
            raise ValueError(f"input {c} does not vary over the study table (all {lo!r})")
    if log_scale is None:
        log_scale = tuple(c for c, (lo, hi) in bounds.items()
                          if c != "irregularity_code" and lo > 0 and hi / lo >= 5.0)
    return _problem(bounds, log_scale, source="study table")


def _problem(bounds: Mapping[str, tuple[float, float]], log_scale, source: str) -> dict:
    log_scale = set(log_scale)
    unknown = log_scale - set(bounds)
    if unknown:
        raise ValueError(f"log_scale names unknown inputs {sorted(unknown)}; valid: {list(bounds)}")
    names = list(bounds)
    scales = []
    for n in names:
        if n == "irregularity_code":
            scales.append("switch")
        elif n in log_scale:
            if bounds[n][0] <= 0:
                raise ValueError(f"{n} cannot be log-scaled with a lower bound {bounds[n][0]!r} <= 0")
            scales.append("log")
        else:
            scales.append("linear")
    return {
        "num_vars": len(names),
        "names": names,
        "bounds": [[float(lo), float(hi)] for lo, hi in bounds.values()],
        "scales": scales,
        "units": [INPUT_UNITS.get(n, "-") for n in names],
        "source": source,
    }


def _design_problem(problem: Mapping) -> dict:
    """SALib problem in the design space (log10 for log inputs, [0, 1] for switches)."""
    b = []
    for (lo, hi), sc in zip(problem["bounds"], problem.get("scales", ["linear"] * len(problem["bounds"]))):
        if sc == "log":
            b.append([math.log10(lo), math.log10(hi)])
        elif sc == "switch":
            b.append([0.0, 1.0])
        else:
            b.append([float(lo), float(hi)])
    out = {"num_vars": len(b), "names": list(problem["names"]), "bounds": b}
    if problem.get("groups") is not None:
        out["groups"] = list(problem["groups"])
    return out


def _to_physical(U: np.ndarray, problem: Mapping) -> np.ndarray:
    X = np.array(U, dtype=float, copy=True)
    scales = problem.get("scales", ["linear"] * X.shape[1])
    for j, ((lo, hi), sc) in enumerate(zip(problem["bounds"], scales)):
        if sc == "log":
            X[:, j] = 10.0 ** X[:, j]
        elif sc == "switch":
            X[:, j] = np.where(X[:, j] < 0.5, lo, hi)
    return X


def _check_problem(problem: Mapping) -> None:
    for key in ("names", "bounds"):
        if key not in problem:
            raise ValueError(f"problem_bounds must have a {key!r} entry (see paper_input_bounds())")
    if len(problem["names"]) != len(problem["bounds"]):
        raise ValueError("problem_bounds: 'names' and 'bounds' must have the same length")
    for n, (lo, hi) in zip(problem["names"], problem["bounds"]):
        if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
            raise ValueError(f"bounds of {n} must be finite with high > low, got {[lo, hi]!r}")


# --------------------------------------------------------------------------------------------
# Exact indices of a full factorial
# --------------------------------------------------------------------------------------------

#: Most bootstrap replicates accepted (factorial and simulator) [-].
MAX_BOOTSTRAP = 100_000


def _axis_groups(k: int, axis_groups) -> list[tuple[int, ...]]:
    return [(i,) for i in range(k)] if axis_groups is None else [tuple(g) for g in axis_groups]


def _weighted_indices(F: np.ndarray, Wt: np.ndarray, axis_groups=None):
    """First-order and total indices of the factors (or groups of them) of a weighted grid.

    ``F``: cell responses on the grid of factor levels (one axis per factor, NaN = missing
    cell); ``Wt``: non-negative cell weights (0 for missing cells); ``axis_groups``: the axes of
    each group (default: every axis alone). With unit weights on a complete grid the indices
    are exact for equally likely levels:

    * ``S_g = Var(E[Y | X_g]) / Var(Y)`` -- the weighted variance of the means of ``Y`` over
      the cells that share the levels of the group's factors;
    * ``ST_g = E[Var(Y | X_~g)] / Var(Y)`` -- the weighted mean, over the groups of cells that
      share all other factors, of the weighted variance within the group.

    With unit weights on a complete grid, ``0 <= S_g <= ST_g <= 1``.
    """
    k = F.ndim
    groups = _axis_groups(k, axis_groups)
    present = np.isfinite(F)
    w = np.where(present, Wt, 0.0)
    f = np.where(present, F, 0.0)
    wsum = w.sum()
    mean = (w * f).sum() / wsum
    var = (w * (f - mean) ** 2).sum() / wsum
    S1 = np.full(len(groups), np.nan)
    ST = np.full(len(groups), np.nan)
    if not var > 0.0:
        return S1, ST, var
    for n, axes_in in enumerate(groups):
        axes_out = tuple(j for j in range(k) if j not in axes_in)
        wl = w.sum(axis=axes_out)
        fl = (w * f).sum(axis=axes_out)
        ok = wl > 0
        m = fl[ok] / wl[ok]
        S1[n] = (wl[ok] * (m - mean) ** 2).sum() / wsum / var
        wg = w.sum(axis=axes_in, keepdims=True)
        mg = np.divide((w * f).sum(axis=axes_in, keepdims=True), wg, out=np.zeros_like(wg),
                       where=wg > 0)
        ST[n] = (w * (f - mg) ** 2).sum() / wsum / var
    return S1, ST, var


def _case_terms(F: np.ndarray, axis_groups=None):
    """Per-cell terms whose means give the exact indices (for the bootstrap over cases).

    For every present cell ``c`` of the grid ``F`` and every group ``g`` of axes (default:
    every axis alone), with ``1/2 mean_c' (a - F(c'))^2 = 1/2 ((a - m)^2 + v)`` for the mean
    ``m`` and variance ``v`` of the partners ``c'``:

    * ``V(c) = 1/2 mean_c' (F(c) - F(c'))^2`` over all cells -- mean over c: ``Var(Y)``;
    * ``R_g(c) = 1/2 mean (F(c) - F(c'))^2`` over the cells ``c'`` at the same levels of the
      factors of ``g`` -- mean over c: ``E[Var(Y | X_g)]``;
    * ``T_g(c) = 1/2 mean (F(c) - F(c'))^2`` over the cells ``c'`` that differ from ``c`` in
      the factors of ``g`` only -- mean over c: ``E[Var(Y | X_~g)]`` (Jansen's identity).

    So ``S_g = 1 - mean R_g / mean V`` and ``ST_g = mean T_g / mean V``; a bootstrap that
    reweights the cells reweights these terms, and every cell keeps all its partners (the terms
    are computed once on the whole grid), as when a Monte Carlo Sobol estimator is bootstrapped
    over its base samples.
    """
    k = F.ndim
    groups = _axis_groups(k, axis_groups)
    present = np.isfinite(F)
    vals = F[present]
    m, v = vals.mean(), vals.var()
    V = 0.5 * ((vals - m) ** 2 + v)
    R = np.empty((len(groups), vals.size))
    T = np.empty((len(groups), vals.size))

    def half_mean_square(axes):
        mean = np.nanmean(F, axis=axes, keepdims=True)
        return (0.5 * ((F - mean) ** 2 + np.nanvar(F, axis=axes, keepdims=True)))[present]

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices of missing cells
        for n, axes_in in enumerate(groups):
            R[n] = half_mean_square(tuple(j for j in range(k) if j not in axes_in))
            T[n] = half_mean_square(tuple(axes_in))
    return V, R, T


# The keyword options and numpydoc header of factorial_sobol, analyze_saltelli and
# simulator.load_simulator_sobol look alike on purpose: each public function lists its own.
def factorial_sobol(
    table: pd.DataFrame,
    factors: Sequence[str] = FACTORS,
    outputs: Sequence[str] | None = None,
    n_bootstrap: int = 1000,
    seed: int = 0,
    conf_level: float = 0.95,
) -> SobolResult:
    """Exact Sobol indices of the factors of a full-factorial study table.

    Parameters
    ----------
    table : DataFrame
        Study table; rows with ``status == "ok"`` are used.
    factors : sequence of str
        Factor columns (default: vehicle, fastener, ground, irregularity, speed_kmh). Each
        distinct value is a level; the levels are taken as equally likely.
    outputs : sequence of str, optional
        Default: the six maxima.
    n_bootstrap : int
        Bootstrap replicates for the confidence intervals, 0 to :data:`MAX_BOOTSTRAP` (0: none,
        ``low = high = value``).
    seed : int
        Seeds the bootstrap.
    conf_level : float
        Coverage of the percentile interval [-].

    Returns
    -------
    SobolResult
        ``kind == "factorial"``; ``input`` holds the factor names.

    Notes
    -----
    The response of a cell is the mean over its Monte Carlo samples. The indices are exact for
    the design (a finite population of equally likely cells), not estimates. A table that misses
    cells (failed runs) is analysed as it is, with a warning: the indices then describe the
    cells present. Bootstrap replicates of an index can leave [0, 1] (the reweighted terms are
    no longer a complete grid); the interval is clipped to [0, 1], where every index lies.
    """
    factors = tuple(factors)
    return _factorial(table, factors, {f: (f,) for f in factors}, outputs, n_bootstrap, seed,
                      conf_level, kind="factorial")


def group_sobol(
    table: pd.DataFrame,
    groups: Mapping[str, Sequence[str]] | None = None,
    outputs: Sequence[str] | None = None,
    n_bootstrap: int = 1000,
    seed: int = 0,
    conf_level: float = 0.95,
) -> SobolResult:
    """Exact Sobol indices of groups of inputs from a full-factorial study table.

    The factorial sets its eight inputs in tied pairs (a vehicle sets Mv and Ks2, a fastener
    Kp and Cp, a ground Kf and Cf), so it can measure a group only as the set of factors that
    set its inputs. The group's first-order index ``S_g = Var(E[Y | X_g]) / Var(Y)`` is the
    variance of the means of ``Y`` over the cells that share the group's factor levels; its
    total index ``ST_g = E[Var(Y | X_~g)] / Var(Y)``. This is what the ANN's group shares
    (Figure 12) are to be compared with: one number per group from the factors' means, not a
    sum of the inputs' shares against one factor's index.

    Parameters
    ----------
    table : DataFrame
        Full-factorial study table (the factor columns of :data:`FACTORS`); rows with
        ``status == "ok"`` are used.
    groups : mapping of str to sequence of str, optional
        Group name -> its members, each an input column (:data:`INPUTS`) or a factor
        (:data:`FACTORS`). Default: the paper's four groups :data:`GROUPS` (vehicle, track,
        speed, ground). A group must hold whole factors: both inputs of a tied pair or neither.
    outputs : sequence of str, optional
        Default: the six maxima.
    n_bootstrap, seed, conf_level : int, int, float
        As in :func:`factorial_sobol`.

    Returns
    -------
    SobolResult
        ``kind == "factorial-groups"``; ``input`` holds the group names, ``symbol`` the
        members' symbols (``"Mv+Ks2"``); ``settings["groups"]`` the factors of each group.

    Raises
    ------
    ValueError
        A member that is neither an input nor a factor, or a group that splits a tied pair.
    """
    groups = dict(GROUPS if groups is None else groups)
    if not groups:
        raise ValueError("groups must name at least one group, got none")
    factor_of = {i: f for f, ins in INPUTS_OF_FACTOR.items() for i in ins}
    by_factor: dict[str, tuple[str, ...]] = {}
    symbols = {}
    for name, members in groups.items():
        members = (members,) if isinstance(members, str) else tuple(members)
        if not members:
            raise ValueError(f"group {name!r} has no members")
        facs, inputs = [], []
        for m in members:
            if m in INPUTS_OF_FACTOR:
                facs.append(m)
                inputs.extend(INPUTS_OF_FACTOR[m])
            elif m in factor_of:
                facs.append(factor_of[m])
                inputs.append(m)
            else:
                raise ValueError(f"group {name!r}: {m!r} is neither an input ({', '.join(INPUTS)}) "
                                 f"nor a factor ({', '.join(FACTORS)})")
        facs = list(dict.fromkeys(facs))
        for f in facs:
            split = [i for i in INPUTS_OF_FACTOR[f] if i not in inputs]
            if split:
                raise ValueError(
                    f"group {name!r} holds {', '.join(i for i in INPUTS_OF_FACTOR[f] if i in inputs)} "
                    f"but not {', '.join(split)}: the factorial sets them together (factor {f!r}), "
                    "so it cannot measure them apart; use sobol_on_simulator(..., groups=...)")
        by_factor[name] = tuple(facs)
        symbols[name] = "+".join(INPUT_SYMBOLS.get(i, i) for i in dict.fromkeys(inputs))
    factors = tuple(f for f in FACTORS if any(f in g for g in by_factor.values()))
    missing = [f for f in FACTORS if f not in factors]
    # factors outside every group still vary over the table: they stay axes of the grid
    res = _factorial(table, factors + tuple(missing), by_factor, outputs, n_bootstrap, seed,
                     conf_level, kind="factorial-groups", symbols=symbols)
    res.settings["groups"] = by_factor
    return res


def _factorial(table, factors, groups, outputs, n_bootstrap, seed, conf_level, *, kind,
               symbols=None) -> SobolResult:
    """Indices of ``groups`` (name -> factors) over the grid of ``factors``."""
    outputs = tuple(OUTPUTS if outputs is None else outputs)
    missing = [c for c in (*factors, *outputs) if c not in table.columns]
    if missing:
        raise ValueError(f"the study table lacks the column(s) {missing}; see docs/api.md, 'Study table'")
    n_bootstrap = check_integer("n_bootstrap", n_bootstrap, 0, MAX_BOOTSTRAP)
    if not 0.0 < conf_level < 1.0:
        raise ValueError(f"conf_level must be in (0, 1), got {conf_level!r}")
    names = list(groups)
    axis_groups = [tuple(factors.index(f) for f in groups[g]) for g in names]
    symbols = symbols or {g: g for g in names}
    df = table
    if "status" in df.columns:
        df = df[df["status"].astype(str) == "ok"]
    levels = [sorted(pd.unique(df[f]).tolist(), key=str) for f in factors]
    n_levels = [len(lv) for lv in levels]
    if any(n < 2 for n in n_levels):
        flat = [f for f, n in zip(factors, n_levels) if n < 2]
        raise ValueError(f"factor(s) {flat} have fewer than two levels among the usable rows")
    codes_all = np.column_stack([
        df[f].map({v: i for i, v in enumerate(lv)}).to_numpy(dtype=np.int64)
        for f, lv in zip(factors, levels)
    ])
    n_full = int(np.prod(n_levels))
    rng = np.random.default_rng(seed)
    alpha = 1.0 - conf_level
    rows, summary = [], []
    for out in outputs:
        y_all = pd.to_numeric(df[out], errors="coerce").to_numpy(dtype=float)
        ok = np.isfinite(y_all)
        codes, y = codes_all[ok], y_all[ok]
        key = np.ravel_multi_index(codes.T, n_levels)
        cells, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
        if cells.size < n_full:
            warn(
                f"{out}: the table has {cells.size} of the {n_full} cells of the full factorial; "
                "indices describe the cells present",
                stacklevel=3,
            )
        cell_mean = np.bincount(inv, weights=y) / counts

        def grid(values):
            g = np.full(n_full, np.nan)
            g[cells] = values
            return g.reshape(n_levels)

        F = grid(cell_mean)
        ones = grid(np.ones(cells.size))
        S1, ST, var = _weighted_indices(F, ones, axis_groups)
        replicated = bool(np.all(counts > 1))
        boot_S1, boot_ST = _factorial_bootstrap(F, ones, y, inv, counts, cells.size, axis_groups,
                                                n_bootstrap, replicated, grid, rng)
        for name, val, boot in (("S1", S1, boot_S1), ("ST", ST, boot_ST)):
            if n_bootstrap:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    lo, hi = np.nanpercentile(boot, [100 * alpha / 2, 100 * (1 - alpha / 2)], axis=0)
                lo, hi = np.clip(lo, 0.0, 1.0), np.clip(hi, 0.0, 1.0)
            else:
                lo, hi = val, val
            for j, g in enumerate(names):
                rows.append(dict(output=out, input=g, symbol=symbols[g], index=name,
                                 value=float(val[j]), low=float(lo[j]), high=float(hi[j])))
        summary.append(dict(
            output=out, variance=float(var), sum_S1=float(np.nansum(S1)),
            interaction_share=float(1.0 - np.nansum(S1)), n_cells=int(cells.size),
            n_cells_full=n_full, samples_per_cell=float(counts.mean()),
            noise_share=_noise_share(y, inv, counts),
            bootstrap=("samples within cells" if replicated else "cases (per-case terms)")
            if n_bootstrap else "none",
            n_bootstrap=n_bootstrap,
        ))
    return SobolResult(
        indices=_add_rank(pd.DataFrame(rows)),
        kind=kind,
        summary=pd.DataFrame(summary),
        settings=dict(factors=factors, levels=dict(zip(factors, levels)), outputs=outputs,
                      n_bootstrap=n_bootstrap, seed=seed, conf_level=conf_level,
                      method="exact ANOVA decomposition over equally likely cells; "
                             "percentile bootstrap intervals clipped to [0, 1]"),
    )


def _factorial_bootstrap(F, ones, y, inv, counts, n_cells, axis_groups, n_bootstrap, replicated,
                         grid, rng):
    """Bootstrap replicates of (S1, ST), shape (n_bootstrap, n_groups) each."""
    n_groups = len(axis_groups)
    boot_S1 = np.full((n_bootstrap, n_groups), np.nan)
    boot_ST = np.full((n_bootstrap, n_groups), np.nan)
    if not n_bootstrap:
        return boot_S1, boot_ST
    if replicated:
        # resample the Monte Carlo samples within every cell, recompute the cell means;
        # rows sorted by cell: cell c occupies sorted positions starts[c] : starts[c] + n_c
        order = np.argsort(inv, kind="stable")
        y_sorted, inv_sorted = y[order], inv[order]
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        for b in range(n_bootstrap):
            pick = starts[inv_sorted] + (rng.random(len(y)) * counts[inv_sorted]).astype(np.int64)
            mb = np.bincount(inv_sorted, weights=y_sorted[pick]) / counts
            boot_S1[b], boot_ST[b], _ = _weighted_indices(grid(mb), ones, axis_groups)
        return boot_S1, boot_ST
    # resample the cases (cells) with replacement, reweighting their exact-index terms
    Vc, Rc, Tc = _case_terms(F, axis_groups)
    counts_b = rng.multinomial(n_cells, np.full(n_cells, 1.0 / n_cells),
                               size=n_bootstrap).astype(float)
    vb = counts_b @ Vc
    ok_b = vb > 0
    boot_S1[ok_b] = 1.0 - (counts_b @ Rc.T)[ok_b] / vb[ok_b, None]
    boot_ST[ok_b] = (counts_b @ Tc.T)[ok_b] / vb[ok_b, None]
    return boot_S1, boot_ST


def _noise_share(y: np.ndarray, inv: np.ndarray, counts: np.ndarray) -> float:
    """Share of the variance of single runs that lies within cells (Monte Carlo scatter)."""
    if np.all(counts == 1):
        return 0.0
    cell_mean = np.bincount(inv, weights=y) / counts
    within = ((y - cell_mean[inv]) ** 2).mean()
    total = ((y - y.mean()) ** 2).mean()
    return float(within / total) if total > 0 else 0.0


def _add_rank(indices: pd.DataFrame) -> pd.DataFrame:
    if indices.empty:
        indices["rank"] = []
        return indices
    st = indices[indices["index"] == "ST"].copy()
    st["rank"] = st.groupby("output")["value"].rank(ascending=False, method="first")
    ranks = st.set_index(["output", "input"])["rank"]
    indices = indices.copy()
    indices["rank"] = [int(ranks.get((o, i), 0)) for o, i in zip(indices["output"], indices["input"])]
    return indices


# --------------------------------------------------------------------------------------------
# Saltelli design on the simulator
# --------------------------------------------------------------------------------------------

#: Most base samples ``N`` accepted; the design then has ``N (d + 2)`` rows [-].
MAX_BASE_SAMPLES = 2**18
#: Most bootstrap draws ``N x num_resamples`` (SALib holds a few arrays of that size) [-].
MAX_BOOTSTRAP_DRAWS = 2**24


def check_sobol_sizes(n_base, num_resamples=1000) -> tuple[int, int]:
    """Check the base samples and bootstrap replicates of a Saltelli design before allocating.

    Parameters
    ----------
    n_base : int
        Base samples ``N`` [-]: a power of two in [2, :data:`MAX_BASE_SAMPLES`].
    num_resamples : int
        Bootstrap replicates [-]: 1 to :data:`MAX_BOOTSTRAP`, with ``N x num_resamples`` at most
        :data:`MAX_BOOTSTRAP_DRAWS`.

    Returns
    -------
    (int, int)
        The two values as integers.

    Raises
    ------
    ValueError
        Naming the parameter, its value and the valid range.
    """
    n_base = check_integer("n_base", n_base, 2, MAX_BASE_SAMPLES)
    if n_base & (n_base - 1):
        raise ValueError(f"n_base must be a power of two in [2, {MAX_BASE_SAMPLES}] for the "
                         f"Sobol sequence, got {n_base}")
    num_resamples = check_integer("num_resamples", num_resamples, 1, MAX_BOOTSTRAP)
    if n_base * num_resamples > MAX_BOOTSTRAP_DRAWS:
        raise ValueError(
            f"num_resamples must be in [1, {MAX_BOOTSTRAP_DRAWS // n_base}] with n_base = {n_base} "
            f"(the bootstrap holds n_base x num_resamples <= {MAX_BOOTSTRAP_DRAWS} draws), "
            f"got {num_resamples}")
    return n_base, num_resamples


def _group_labels(problem: Mapping, groups: Mapping[str, Sequence[str]] | None):
    """SALib's ``groups`` list (one group name per variable) and the analysed items."""
    names = list(problem["names"])
    if groups is None:
        return None, names
    label: dict[str, str] = {}
    for gname, members in dict(groups).items():
        members = (members,) if isinstance(members, str) else tuple(members)
        expanded = []
        for m in members:
            if m not in names and m in INPUTS_OF_FACTOR:
                expanded.extend(INPUTS_OF_FACTOR[m])
            else:
                expanded.append(m)
        if not expanded:
            raise ValueError(f"group {gname!r} has no members")
        for m in expanded:
            if m not in names:
                raise ValueError(f"group {gname!r}: {m!r} is not an input of the problem "
                                 f"({', '.join(names)})")
            if m in label:
                raise ValueError(f"{m!r} is in two groups ({label[m]!r} and {gname!r})")
            label[m] = str(gname)
    per_var = [label.get(n, n) for n in names]  # inputs in no group form their own
    return per_var, list(dict.fromkeys(per_var))


@dataclass(frozen=True)
class SaltelliDesign:
    """A Saltelli design of first-order and total indices (no second order).

    Made by :func:`saltelli_design`. Base sample ``i`` occupies rows
    ``i (k + 2) ... i (k + 2) + k + 1`` of :attr:`inputs` (``k`` items): ``A_i``, the ``k``
    rows ``AB_i`` with one item taken from ``B_i``, then ``B_i``. The base samples are the
    first ``N`` points of one scrambled Sobol sequence, so a design with ``2 N`` base samples
    begins with the ``N (k + 2)`` rows of the design with ``N``.

    Attributes
    ----------
    problem : dict
        The problem in physical units (:func:`paper_input_bounds`), with ``groups`` when the
        items are groups.
    n_base, seed : int
        Base samples ``N`` [-] and seed of the scrambling [-].
    items : tuple of str
        What gets an index: the inputs, or the group names.
    inputs : ndarray, shape (N (k + 2), d)
        The design in physical units (columns in ``problem["names"]`` order).
    """

    problem: dict
    n_base: int
    seed: int
    items: tuple
    inputs: np.ndarray = field(repr=False)

    @property
    def block(self) -> int:
        """Rows per base sample, ``k + 2`` [-]."""
        return len(self.items) + 2

    @property
    def n_runs(self) -> int:
        """Rows of the design (model runs) [-]."""
        return len(self.inputs)


def saltelli_design(problem_bounds: Mapping | None = None, n_base: int = 1024, seed: int = 0, *,
                    groups: Mapping[str, Sequence[str]] | None = None,
                    num_resamples: int = 1000) -> SaltelliDesign:
    """The Saltelli design (SALib) of a problem, in physical units.

    Parameters
    ----------
    problem_bounds : dict, optional
        As returned by :func:`paper_input_bounds` (the default).
    n_base : int
        Base samples ``N`` [-], a power of two; the design has ``N (k + 2)`` rows.
    seed : int
        Seeds the scrambling of the Sobol sequence [-].
    groups : mapping of str to sequence of str, optional
        Group name -> inputs of the problem (for the paper's problem a factor name such as
        ``"vehicle"`` stands for its inputs). The indices are then those of the groups (SALib's
        groups): ``k`` is the number of groups, inputs in no group count as their own.
    num_resamples : int
        Bootstrap replicates the analysis will draw, checked here with ``n_base`` (see
        :func:`check_sobol_sizes`) before anything is allocated.

    Returns
    -------
    SaltelliDesign
    """
    problem = paper_input_bounds() if problem_bounds is None else dict(problem_bounds)
    _check_problem(problem)
    n_base, _ = check_sobol_sizes(n_base, num_resamples)
    seed = check_integer("seed", seed, 0)
    per_var, items = _group_labels(problem, groups)
    if per_var is not None:
        problem["groups"] = per_var
    U = sobol_sample.sample(_design_problem(problem), n_base, calc_second_order=False,
                            scramble=True, seed=seed)
    return SaltelliDesign(problem=problem, n_base=n_base, seed=seed, items=tuple(items),
                          inputs=_to_physical(U, problem))


def _model_outputs(result, n: int, output_names: Sequence[str]) -> np.ndarray:
    if isinstance(result, pd.DataFrame):
        result = {c: result[c].to_numpy() for c in result.columns}
    if isinstance(result, Mapping):
        missing = [o for o in output_names if o not in result]
        if missing:
            raise ValueError(f"the model's result lacks the output(s) {missing}")
        Y = np.column_stack([np.asarray(result[o], dtype=float).reshape(n) for o in output_names])
    else:
        Y = np.asarray(result, dtype=float)
        if Y.ndim == 1 and len(output_names) == 1:
            Y = Y[:, None]
        if Y.shape != (n, len(output_names)):
            raise ValueError(
                f"the model must return a dict of outputs or an array of shape "
                f"({n}, {len(output_names)}), got shape {Y.shape}"
            )
    return Y


#: Estimators of :func:`analyze_saltelli`: ``"ratio"`` (the default: exact when an input does
#: nothing or everything), ``"janon"`` (Janon et al. 2014), ``"martinez"`` (correlation
#: coefficients) and ``"saltelli"`` (SALib: Saltelli 2010 first order, Jansen total).
SOBOL_ESTIMATORS: tuple[str, ...] = ("ratio", "janon", "martinez", "saltelli")
#: Bootstrap weights held at once (rows x base samples) [-]: bounds the memory of a replicate batch.
_BOOTSTRAP_CHUNK = 2**22


def _pick_freeze_terms(Yb: np.ndarray, estimator: str) -> np.ndarray:
    """Per-base-sample terms whose means give the indices, shape ``(N, m)``.

    ``Yb`` is ``(N, k + 2)``: ``f(A), f(AB_1) ... f(AB_k), f(B)``, centred on their mean (the
    estimators do not depend on a common shift; centring keeps the sums accurate for outputs
    such as forces of 1e5 N that vary by 1e3 N). Every estimator below is a smooth function of
    means of these terms, so a bootstrap over base samples only reweights the rows.
    """
    a, ab, b = Yb[:, :1], Yb[:, 1:-1], Yb[:, -1:]
    if estimator == "ratio":
        # Saltelli's first-order and Jansen's total terms, each over the same term with the
        # whole row swapped (AB_i -> B), which estimates the variance
        return np.hstack([b * (ab - a), b * (b - a), (a - ab) ** 2, (a - b) ** 2])
    if estimator == "janon":
        # the pairs (f(B), f(AB_i)), sharing x_i, and (f(A), f(AB_i)), sharing all but x_i
        return np.hstack([b * ab, 0.5 * (b + ab), 0.5 * (b * b + ab * ab),
                          a * ab, 0.5 * (a + ab), 0.5 * (a * a + ab * ab)])
    # martinez: the correlations of the same two pairs
    return np.hstack([a, a * a, b, b * b, ab, ab * ab, b * ab, a * ab])


def _janon(prod: np.ndarray, mid: np.ndarray, square: np.ndarray) -> np.ndarray:
    """Janon et al. (2014), eq. (2.8), from the pair's means of ``y z``, ``(y + z)/2``,
    ``(y^2 + z^2)/2``: the pooled mean and second moment of the pair."""
    return (prod - mid**2) / (square - mid**2)


def _indices_from_means(M: np.ndarray, k: int, estimator: str) -> tuple[np.ndarray, np.ndarray]:
    """(S1, ST) of ``k`` items from the means ``M`` (``(..., m)``) of :func:`_pick_freeze_terms`."""
    col = lambda j, width=k: M[..., j:j + width]  # noqa: E731 - the j-th block of terms
    with np.errstate(divide="ignore", invalid="ignore"):
        if estimator == "ratio":
            # E[f(B) (f(AB_i) - f(A))] = V_i, E[f(B) (f(B) - f(A))] = V;
            # E[(f(A) - f(AB_i))^2] = 2 V ST_i, E[(f(A) - f(B))^2] = 2 V
            return col(0) / col(k, 1), col(k + 1) / col(2 * k + 1, 1)
        if estimator == "janon":
            S1 = _janon(col(0), col(k), col(2 * k))
            return S1, 1.0 - _janon(col(3 * k), col(4 * k), col(5 * k))
        ma, maa, mb, mbb = (col(j, 1) for j in range(4))
        mab, mabab, mbab, maab = (col(4 + j * k) for j in range(4))
        sab = np.sqrt(mabab - mab**2)
        S1 = (mbab - mb * mab) / (np.sqrt(mbb - mb**2) * sab)
        ST = 1.0 - (maab - ma * mab) / (np.sqrt(maa - ma**2) * sab)
        return S1, ST


def _bootstrap_sd(T: np.ndarray, k: int, estimator: str, num_resamples: int,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Bootstrap standard deviations of (S1, ST), resampling the base samples (rows of ``T``)."""
    n = len(T)
    per_chunk = max(1, _BOOTSTRAP_CHUNK // n)
    S1, ST = [], []
    for start in range(0, num_resamples, per_chunk):
        size = min(per_chunk, num_resamples - start)
        counts = rng.multinomial(n, np.full(n, 1.0 / n), size=size)
        s1, st = _indices_from_means(counts @ T / n, k, estimator)
        S1.append(s1)
        ST.append(st)
    S1, ST = np.vstack(S1), np.vstack(ST)
    ddof = 1 if num_resamples > 1 else 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN items of a degenerate output
        return np.nanstd(S1, axis=0, ddof=ddof), np.nanstd(ST, axis=0, ddof=ddof)


def _pick_freeze_indices(Yb: np.ndarray, estimator: str, num_resamples: int, z: float,
                         rng: np.random.Generator) -> dict:
    """``{"S1": (estimate, half_width), "ST": (...)}`` of one output on complete base samples."""
    k = Yb.shape[1] - 2
    T = _pick_freeze_terms(Yb - Yb.mean(), estimator)
    S1, ST = _indices_from_means(T.mean(axis=0), k, estimator)
    sd1, sdT = _bootstrap_sd(T, k, estimator, num_resamples, rng)
    return {"S1": (S1, z * sd1), "ST": (ST, z * sdT)}


def _salib_indices(problem: Mapping, Yb: np.ndarray, num_resamples: int, conf_level: float,
                   seed: int) -> dict:
    """SALib's Saltelli 2010 / Jansen indices and bootstrap half-widths of one output."""
    # SALib's analysis module pulls in scipy.stats (seconds of import on a loaded machine): it is
    # imported only when this estimator is asked for
    from SALib.analyze import sobol as sobol_analyze

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = sobol_analyze.analyze(problem, Yb.reshape(-1), calc_second_order=False,
                                    num_resamples=num_resamples, conf_level=conf_level,
                                    seed=seed)
    return {name: (np.asarray(res[name], dtype=float), np.asarray(res[f"{name}_conf"], dtype=float))
            for name in ("S1", "ST")}


_ESTIMATOR_METHOD = {
    "ratio": "S1 = E[f(B) (f(AB_i) - f(A))] / E[f(B) (f(B) - f(A))], "
             "ST = E[(f(A) - f(AB_i))^2] / E[(f(A) - f(B))^2]",
    "janon": "Janon et al. 2014: S1 on the pair (f(B), f(AB_i)), ST = 1 - the same on "
             "(f(A), f(AB_i))",
    "martinez": "Martinez's correlations: S1 = corr(f(B), f(AB_i)), ST = 1 - corr(f(A), f(AB_i))",
    "saltelli": "SALib: Saltelli 2010 first order, Jansen total",
}


def _check_estimator(estimator: str) -> str:
    if estimator not in SOBOL_ESTIMATORS:
        raise ValueError(f"estimator must be one of {', '.join(SOBOL_ESTIMATORS)}, "
                         f"got {estimator!r}")
    return estimator


# Options spelled out like factorial_sobol's and load_simulator_sobol's on purpose (see there).
def analyze_saltelli(
    design: SaltelliDesign,
    outputs: Mapping[str, np.ndarray],
    *,
    estimator: str = "ratio",
    num_resamples: int = 1000,
    conf_level: float = 0.95,
    seed: int = 0,
) -> SobolResult:
    """First-order and total Sobol indices of a run design, with bootstrap intervals.

    Parameters
    ----------
    design : SaltelliDesign
        The design that was run.
    outputs : mapping of str to array
        Output name -> its values on the design's rows (``(n_runs,)``); a failed run is NaN.
    estimator : {"ratio", "janon", "martinez", "saltelli"}
        ``"ratio"`` (default): Saltelli's first-order and Jansen's total estimators, each
        divided by the same estimator with the whole row swapped (``AB_i`` -> ``B``), which
        estimates the variance on the same base samples:
        ``S1_i = E[f(B) (f(AB_i) - f(A))] / E[f(B) (f(B) - f(A))]`` and
        ``ST_i = E[(f(A) - f(AB_i))^2] / E[(f(A) - f(B))^2]``. Both are exact (no scatter) for
        an input that does nothing or everything, so their intervals shrink as an index tends
        to 0 or 1. ``"janon"``: Janon et al. (2014), asymptotically efficient for a pair of
        runs, whose first-order variance vanishes as the index tends to 1 (but is largest near
        0); the total is 1 - the same estimator on ``(f(A), f(AB_i))``. ``"martinez"``:
        correlation coefficients. ``"saltelli"``: SALib's Saltelli 2010 / Jansen estimators and
        SALib's bootstrap, for comparison.
    num_resamples : int
        Bootstrap replicates over the base samples [-].
    conf_level : float
        Coverage of the intervals [-].
    seed : int
        Seeds the bootstrap [-].

    Returns
    -------
    SobolResult
        ``kind == "simulator"``. ``estimate`` is the estimate and ``half_width`` its bootstrap
        half-width (``z`` times the bootstrap standard deviation); ``value``, ``low`` and
        ``high`` are ``estimate`` and ``estimate -/+ half_width`` clipped to [0, 1], where every
        Sobol index lies (a small index can be estimated below 0, a large one above 1).

    Notes
    -----
    Base samples whose block of ``k + 2`` runs contains a failed run (NaN) are dropped whole, so
    the remaining design is still a valid Saltelli design; the count is in ``summary``. An
    output that does not vary over the design has no indices (NaN).
    """
    estimator = _check_estimator(estimator)
    _, num_resamples = check_sobol_sizes(design.n_base, num_resamples)
    if not 0.0 < conf_level < 1.0:
        raise ValueError(f"conf_level must be in (0, 1), got {conf_level!r}")
    salib_problem = _design_problem(design.problem)
    z = NormalDist().inv_cdf(0.5 + conf_level / 2.0)
    rng = np.random.default_rng(seed)
    rows, summary = [], []
    for out, values in outputs.items():
        y = np.asarray(values, dtype=float).reshape(-1)
        if y.size != design.n_runs:
            raise ValueError(f"output {out!r} has {y.size} values for a design of "
                             f"{design.n_runs} runs")
        Yb = y.reshape(design.n_base, design.block)
        good = np.all(np.isfinite(Yb), axis=1)
        n_good = int(good.sum())
        if n_good < 2:
            raise ValueError(f"{out}: fewer than two complete base samples (failed runs are NaN)")
        Yk = Yb[good]
        boot_seed = int(rng.integers(1, 2**31))  # SALib ignores a seed of 0
        if np.ptp(Yk) > 1e-12 * max(1.0, float(np.max(np.abs(Yk)))):
            if estimator == "saltelli":
                est = _salib_indices(salib_problem, Yk, num_resamples, conf_level, boot_seed)
            else:
                est = _pick_freeze_indices(Yk, estimator, num_resamples, z,
                                           np.random.default_rng(boot_seed))
        else:  # a constant output: no variance to share
            nan = np.full(len(design.items), np.nan)
            est = {"S1": (nan, nan), "ST": (nan, nan)}
        for name, (val, conf) in est.items():
            for j, item in enumerate(design.items):
                rows.append(dict(
                    output=out, input=item, symbol=INPUT_SYMBOLS.get(item, item), index=name,
                    value=float(np.clip(val[j], 0.0, 1.0)),
                    low=float(np.clip(val[j] - conf[j], 0.0, 1.0)),
                    high=float(np.clip(val[j] + conf[j], 0.0, 1.0)),
                    estimate=float(val[j]), half_width=float(conf[j])))
        s1 = est["S1"][0]
        summary.append(dict(output=out, variance=float(np.var(Yk)),
                            sum_S1=float(np.sum(s1)), interaction_share=float(1.0 - np.sum(s1)),
                            n_runs=design.n_runs, n_base=design.n_base, n_base_used=n_good,
                            n_failed_runs=int(np.sum(~np.isfinite(y))),
                            max_half_width=float(np.nanmax(np.r_[est["S1"][1], est["ST"][1]]))
                            if np.isfinite(s1).any() else float("nan"),
                            estimator=estimator,
                            bootstrap=f"{num_resamples} resamples of the base samples, "
                                      "clipped to [0, 1]"))
    indices = _add_rank(pd.DataFrame(rows))
    samples = pd.DataFrame(design.inputs, columns=list(design.problem["names"]))
    for out, values in outputs.items():
        samples[out] = np.asarray(values, dtype=float).reshape(-1)
    return SobolResult(
        indices=indices,
        kind="simulator",
        summary=pd.DataFrame(summary),
        samples=samples,
        settings=dict(problem=design.problem, n_base=design.n_base, seed=design.seed,
                      items=design.items, num_resamples=num_resamples, conf_level=conf_level,
                      outputs=tuple(outputs), estimator=estimator,
                      method="Saltelli design on a scrambled Sobol sequence (SALib); "
                             f"{_ESTIMATOR_METHOD[estimator]}; intervals estimate -/+ "
                             "bootstrap half-width over the base samples, clipped to [0, 1]"),
    )


def sobol_on_simulator(
    model: Callable,
    problem_bounds: Mapping | None = None,
    n_base: int = 512,
    seed: int = 0,
    progress: bool = False,
    *,
    outputs: Sequence[str] | None = None,
    groups: Mapping[str, Sequence[str]] | None = None,
    map: Callable | None = None,  # noqa: A002 - mirrors the builtin, e.g. executor.map
    chunk_size: int = 64,
    estimator: str = "ratio",
    num_resamples: int = 1000,
    conf_level: float = 0.95,
) -> SobolResult:
    """Sobol first-order and total indices by running a model on a Saltelli/Sobol design.

    For the simulator itself, :func:`railviz.sensitivity.simulator_sobol` runs the same design
    as a resumable study (parallel, on a Dask cluster if wanted) and calls the same analysis.

    Parameters
    ----------
    model : callable
        ``model(X) -> dict or ndarray``: ``X`` is an ``(n, d)`` array of inputs in SI units
        (columns in ``problem_bounds["names"]`` order; for the paper's problem the eight
        :data:`INPUTS`, irregularity as code 1 or 2). Returns a dict of ``(n,)`` arrays keyed by
        output name, a DataFrame, or an ``(n, n_outputs)`` array. A failed run is a NaN.
    problem_bounds : dict, optional
        Problem definition as returned by :func:`paper_input_bounds` (the default).
    n_base : int
        Base samples ``N`` (a power of two, at most :data:`MAX_BASE_SAMPLES`); the model is run
        ``N (d + 2)`` times (5 120 for ``N = 512`` and eight inputs; second-order indices are
        not computed).
    seed : int
        Seeds the scrambled Sobol sequence and the bootstrap.
    progress : bool
        tqdm progress bar over model runs.
    outputs : sequence of str, optional
        Output names (default: the six maxima; with an array-returning model, the column names).
    groups : mapping of str to sequence of str, optional
        Indices of groups of inputs instead of single inputs (see :func:`saltelli_design`).
    map : callable, optional
        ``map(func, chunks)`` used to evaluate the chunks of the design, e.g. the ``map`` of a
        ``concurrent.futures`` executor; default: the builtin (serial). It must return the
        results in order.
    chunk_size : int
        Design rows per model call.
    estimator : {"ratio", "janon", "martinez", "saltelli"}
        The estimators of the indices (see :func:`analyze_saltelli`), checked before the model
        runs.
    num_resamples, conf_level : int, float
        The bootstrap over the base samples (see :func:`analyze_saltelli`: intervals clipped
        to [0, 1]).

    Returns
    -------
    SobolResult
        ``kind == "simulator"``; ``samples`` holds the design and the outputs.
    """
    estimator = _check_estimator(estimator)
    design = saltelli_design(problem_bounds, n_base, seed, groups=groups,
                             num_resamples=num_resamples)
    chunk_size = check_integer("chunk_size", chunk_size, 1)
    outputs = tuple(OUTPUTS if outputs is None else outputs)
    X = design.inputs
    chunks = [X[i : i + chunk_size] for i in range(0, len(X), chunk_size)]

    def evaluate(chunk):
        return _model_outputs(model(chunk), len(chunk), outputs)

    mapper = map if map is not None else builtins.map
    bar = None
    if progress:
        bar = tqdm(total=len(X), desc="simulator runs", unit="run")
    parts = []
    try:
        for chunk, res in zip(chunks, mapper(evaluate, chunks)):
            parts.append(res)
            if bar is not None:
                bar.update(len(chunk))
    finally:
        if bar is not None:
            bar.close()
    Y = np.vstack(parts)
    return analyze_saltelli(design, {o: Y[:, k] for k, o in enumerate(outputs)},
                            estimator=estimator, num_resamples=num_resamples,
                            conf_level=conf_level, seed=seed)
