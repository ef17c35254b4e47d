"""Side-by-side comparison of the ANN hierarchy, the Sobol indices and the paper; reports, files.

* :func:`compare` lines up, per output, the ANN contributions and the Sobol indices of the same
  items. Against the factorial analysis (five factors) the ANN value of a factor is the *mean*
  of the shares of the inputs it sets (vehicle = mean of Mv and Ks2, ...), so that a factor
  setting two inputs is not favoured over one setting a single input.
* :func:`compare_groups` lines up the ANN's Figure 12 group shares and the exact group Sobol
  indices of :func:`~railviz.sensitivity.group_sobol` (one index per group, not a sum).
* :func:`ranking_agreement` condenses a comparison: Spearman's rank correlation per output,
  the top item of each method and the items whose ranks differ most.
* :data:`PAPER_HIERARCHY` and :func:`paper_comparison`: the paper's hierarchies (its section
  3.3) beside railviz's, with the reason for every disagreement.
* :func:`write_report` writes a markdown report of everything available.
* :func:`to_tidy`, :func:`write_precomputed`, :func:`load_precomputed`: one CSV file holding all
  tables (the format of ``railviz/data/sensitivity_paper.csv``, read by the dashboard).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from railviz._files import atomic_write_text

from ._vocabulary import (
    CONFOUNDED_PAIRS,
    FACTOR_LABELS,
    FACTORS,
    GROUPS,
    INPUT_SYMBOLS,
    INPUTS_OF_FACTOR,
    OUTPUT_SYMBOLS,
)
from .ann import DEFAULT_METHOD, METHODS, AnnSensitivityResult
from .sobol import SobolResult

__all__ = [
    "PAPER_HIERARCHY",
    "PAPER_OUTPUT",
    "PRECOMPUTED_PATH",
    "REGENERATE_COMMAND",
    "compare",
    "compare_groups",
    "ranking_agreement",
    "paper_comparison",
    "write_report",
    "to_tidy",
    "write_precomputed",
    "load_precomputed",
    "ANALYSES",
]

#: Where the package keeps the precomputed tables of the paper's 64-case study.
PRECOMPUTED_PATH = Path(__file__).resolve().parent.parent / "data" / "sensitivity_paper.csv"
#: How to regenerate them.
REGENERATE_COMMAND = ("railviz study paper --out <study-dir> && railviz sensitivity <study-dir> "
                      "--out <dir> --write-package-data")

#: The paper's hierarchies (section 3.3, Figures 9-11), most important first, as input
#: symbols; ``note`` records how the text was read. (One entry per figure, alike on purpose:
#: the readings are data, each to be checked against its figure.)
PAPER_HIERARCHY: dict[str, dict] = {
    "Zw": dict(order=("Kp", "Kf", "Cf", "Cp", "V", "Ks2", "Mv", "Irr"),
               note="Fig. 9a: fastener and ground stiffness first (Kf slightly lower); Cf, Cp "
                    "and V comparable; Ks2, Mv, Irr lowest in this order"),
    "Zr": dict(order=("Kp", "Kf", "Cf", "Cp", "V", "Ks2", "Mv", "Irr"),
               note="Fig. 9b: almost coincident with the wheel displacement"),
    "Aw": dict(order=("V", "Cf", "Mv", "Kp", "Ks2", "Kf", "Cp", "Irr"),
               note="Fig. 10a: speed first; Cf, Mv, Kp, Ks2, Kf 11-17 %; Cp, Irr lowest"),
    "Ar": dict(order=("V", "Cf", "Mv", "Kp", "Irr", "Ks2", "Kf", "Cp"),
               note="Fig. 10b: speed, then Cf (19 %); the text names the fastener stiffness "
                    "twice, the last (lowest) one is read as the fastener damping Cp"),
    "Pwr": dict(order=("V", "Mv", "Cf", "Ks2", "Kf", "Cp", "Kp", "Irr"),
                note="Fig. 11a: speed 21 %; Mv and Cf 16 %; Ks2, Kf, Cp, Kp 9-16 %; Irr 5 %"),
    "Frs": dict(order=("V", "Cf", "Mv", "Cp", "Ks2", "Kp", "Irr", "Kf"),
                note="Fig. 11b: speed 33 %; Cf, Mv, Cp, Ks2 10-15 %; Kp, Irr, Kf just above 5 %"),
}
#: Which of the paper's outputs each analysed output stands for.
PAPER_OUTPUT = {
    "wheel_displacement_m": "Zw", "wheel_displacement_relative_m": "Zw",
    "rail_displacement_m": "Zr", "rail_displacement_relative_m": "Zr",
    "wheel_acceleration_m_s2": "Aw", "rail_acceleration_m_s2": "Ar",
    "contact_force_N": "Pwr", "contact_force_increment_N": "Pwr", "dynamic_factor": "Pwr",
    "rail_sleeper_force_N": "Frs", "rail_sleeper_force_increment_N": "Frs",
}
_SYMBOL_INPUT = {v: k for k, v in INPUT_SYMBOLS.items()}
_FACTOR_OF_INPUT = {i: f for f, ins in INPUTS_OF_FACTOR.items() for i in ins}
_TRIVIAL_PART = {
    "wheel_displacement_m": "the irregularity profile itself",
    "rail_displacement_m": "the settlement under the track's own weight",
    "contact_force_N": "the static wheel load",
    "rail_sleeper_force_N": "the static share of the wheel loads",
}


def _contrib_table(ann) -> pd.DataFrame:
    if isinstance(ann, AnnSensitivityResult):
        return ann.contributions
    if isinstance(ann, pd.DataFrame):
        return ann
    raise ValueError(f"ann must be an AnnSensitivityResult or its contributions table, got {type(ann).__name__}")


def _indices_table(sobol) -> pd.DataFrame:
    if isinstance(sobol, SobolResult):
        return sobol.indices
    if isinstance(sobol, pd.DataFrame):
        return sobol
    raise ValueError(f"sobol must be a SobolResult or its indices table, got {type(sobol).__name__}")


def compare(ann, sobol, *, method: str = DEFAULT_METHOD, index: str = "ST") -> pd.DataFrame:
    """Line up ANN contributions and Sobol indices, per output and item.

    Parameters
    ----------
    ann : AnnSensitivityResult or DataFrame
        The ANN result (or its ``contributions`` table).
    sobol : SobolResult or DataFrame
        A factorial (five factors) or simulator (eight inputs) Sobol result.
    method : {"garson", "garson_classic", "olden"}
        ANN contribution measure (Olden: absolute shares).
    index : {"ST", "S1"}
        Sobol index compared. ``ST`` (default) is the closer analogue of a weight-based share,
        which includes the input's interactions.

    Returns
    -------
    DataFrame
        ``output, item, ann_value, ann_rank, sobol_value, sobol_low, sobol_high, sobol_rank,
        rank_difference`` (ANN rank minus Sobol rank; 1 = most important). Against a factorial
        analysis ``item`` is a factor and ``ann_value`` the mean share of its inputs.
    """
    c = _contrib_table(ann)
    s = _indices_table(sobol)
    c = c[c["method"] == method]
    if c.empty:
        raise ValueError(f"the ANN table has no rows for method {method!r}")
    s = s[s["index"] == index]
    if s.empty:
        raise ValueError(f"the Sobol table has no rows for index {index!r}")
    factorial = set(s["input"]).issubset(set(FACTORS) | set(INPUTS_OF_FACTOR))
    rows = []
    for out in [o for o in pd.unique(c["output"]) if o in set(s["output"])]:
        co = c[c["output"] == out].set_index("input")["value"].abs()
        so = s[s["output"] == out].set_index("input")
        if factorial:
            ann_vals = {f: float(np.mean([co.get(i, np.nan) for i in INPUTS_OF_FACTOR.get(f, (f,))]))
                        for f in so.index}
        else:
            ann_vals = {i: float(co.get(i, np.nan)) for i in so.index}
        items = [i for i in so.index if np.isfinite(ann_vals[i])]
        a = pd.Series({i: ann_vals[i] for i in items})
        b = so.loc[items, "value"]
        ar = a.rank(ascending=False, method="min")
        br = b.rank(ascending=False, method="min")
        for i in items:
            rows.append(dict(output=out, item=i, symbol=INPUT_SYMBOLS.get(i, i),
                             ann_value=a[i], ann_rank=int(ar[i]), sobol_value=float(b[i]),
                             sobol_low=float(so.loc[i, "low"]), sobol_high=float(so.loc[i, "high"]),
                             sobol_rank=int(br[i]), rank_difference=int(ar[i] - br[i])))
    out = pd.DataFrame(rows)
    out.attrs.update(method=method, index=index, against="factorial" if factorial else "inputs")
    return out


def compare_groups(ann: AnnSensitivityResult, groups: SobolResult, *, method: str = DEFAULT_METHOD,
                   index: str = "ST") -> pd.DataFrame:
    """Line up the ANN's group shares (Figure 12) and the group Sobol indices, per output.

    Parameters
    ----------
    ann : AnnSensitivityResult
        Its ``groups`` table (sums of the members' shares, means over the recurrence group).
    groups : SobolResult
        From :func:`~railviz.sensitivity.group_sobol` (``kind == "factorial-groups"``).
    method : {"garson", "garson_classic", "olden"}
        ANN contribution measure.
    index : {"ST", "S1"}
        Sobol index compared.

    Returns
    -------
    DataFrame
        ``output, group, ann_value, ann_low, ann_high, ann_null_floor, ann_rank, sobol_value,
        sobol_low, sobol_high, sobol_rank, rank_difference`` [-]; ``ann_null_floor`` is the
        group's share in the calibration's null ensemble (NaN without a calibration).
    """
    if not isinstance(ann, AnnSensitivityResult):
        raise ValueError(f"ann must be an AnnSensitivityResult, got {type(ann).__name__}")
    if not isinstance(groups, SobolResult) or groups.kind != "factorial-groups":
        raise ValueError("groups must be a group_sobol result (kind 'factorial-groups')")
    a = ann.groups[ann.groups["method"] == method] if not ann.groups.empty else ann.groups
    s = groups.indices[groups.indices["index"] == index]
    floors = {}
    if ann.calibration is not None:
        nf = ann.calibration.null_floor
        floors = nf[nf["method"] == method].set_index("item")["value"].to_dict()
    rows = []
    for out in [o for o in pd.unique(a["output"]) if o in set(s["output"])]:
        ao = a[a["output"] == out].set_index("group")
        so = s[s["output"] == out].set_index("input")
        items = [g for g in so.index if g in ao.index]
        ar = ao.loc[items, "value"].rank(ascending=False, method="min")
        br = so.loc[items, "value"].rank(ascending=False, method="min")
        for g in items:
            rows.append(dict(output=out, group=g, ann_value=float(ao.loc[g, "value"]),
                             ann_low=float(ao.loc[g, "low"]), ann_high=float(ao.loc[g, "high"]),
                             ann_null_floor=float(floors.get(g, np.nan)), ann_rank=int(ar[g]),
                             sobol_value=float(so.loc[g, "value"]),
                             sobol_low=float(so.loc[g, "low"]), sobol_high=float(so.loc[g, "high"]),
                             sobol_rank=int(br[g]), rank_difference=int(ar[g] - br[g])))
    out = pd.DataFrame(rows)
    out.attrs.update(method=method, index=index)
    return out


def ranking_agreement(comparison: pd.DataFrame, *, threshold: int = 2) -> pd.DataFrame:
    """Per-output agreement of the two rankings in a :func:`compare` table.

    Returns
    -------
    DataFrame
        ``output, n_items, spearman`` (rank correlation of the values; NaN if one side is
        constant), ``top_ann, top_sobol, top_agree``, ``disagreements`` (items whose ranks differ
        by ``threshold`` or more, as ``"Kp: ANN 1 / Sobol 4"``).
    """
    from scipy.stats import spearmanr  # scipy.stats takes a second: not at every CLI start

    rows = []
    for out, g in comparison.groupby("output", sort=False):
        if len(g) >= 2 and g["ann_value"].nunique() > 1 and g["sobol_value"].nunique() > 1:
            rho = float(spearmanr(g["ann_value"], g["sobol_value"]).statistic)
        else:
            rho = float("nan")
        top_a = g.sort_values(["ann_rank", "item"]).iloc[0]["item"]
        top_s = g.sort_values(["sobol_rank", "item"]).iloc[0]["item"]
        bad = g[g["rank_difference"].abs() >= threshold]
        rows.append(dict(
            output=out, n_items=len(g), spearman=rho, top_ann=top_a, top_sobol=top_s,
            top_agree=bool(top_a == top_s),
            disagreements="; ".join(f"{r.symbol}: ANN {r.ann_rank} / Sobol {r.sobol_rank}"
                                    for r in bad.itertuples()),
        ))
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------------
# Markdown
# --------------------------------------------------------------------------------------------


def _top(values: pd.Series) -> str:
    return str(values.abs().sort_values(ascending=False, kind="stable").index[0])


def _reason(output: str, ours: str, paper: str, values: pd.Series, floor: float,
            sobol_top: str | None) -> str:
    """Why railviz's most important input differs from the paper's (rules, in order)."""
    if ours == paper:
        return "agrees"
    reasons = []
    pair = {_SYMBOL_INPUT[ours], _SYMBOL_INPUT[paper]}
    if any(pair == set(p) for p in CONFOUNDED_PAIRS):
        reasons.append(f"{ours} and {paper} are tied by the factorial: which of the two a network "
                       "credits is not identifiable, only their factor is")
    else:
        v = abs(float(values.get(paper, np.nan)))
        if np.isfinite(floor) and v <= floor:
            reasons.append(f"railviz's networks give the paper's first input {paper} "
                           f"{100 * v:.1f} %, at or below the null floor ({100 * floor:.1f} %, the "
                           "largest share an input gets from networks that learned nothing): this "
                           "method cannot tell its effect from none")
        else:
            reasons.append(f"railviz ranks {paper} lower ({100 * v:.1f} %) than {ours}")
        if sobol_top is not None:
            ours_f = _FACTOR_OF_INPUT[_SYMBOL_INPUT[ours]]
            verdict = ("also put" if sobol_top == ours_f else "put")
            reasons.append(f"the factorial Sobol indices {verdict} {FACTOR_LABELS[sobol_top]} first")
    if output in _TRIVIAL_PART:
        reasons.append(f"absolute maximum: dominated by {_TRIVIAL_PART[output]}; the dynamic "
                       "output isolates the dynamics")
    return "; ".join(reasons)


def paper_comparison(ann: AnnSensitivityResult, factorial: SobolResult | None = None, *,
                     method: str = DEFAULT_METHOD) -> pd.DataFrame:
    """The paper's hierarchy (section 3.3) beside railviz's, per analysed output.

    Parameters
    ----------
    ann : AnnSensitivityResult
    factorial : SobolResult, optional
        Exact factorial indices; used to say whether the variance of the simulated output
        supports railviz's or the paper's first factor.
    method : str
        ANN measure (:data:`~railviz.sensitivity.METHODS`).

    Returns
    -------
    DataFrame
        ``output, paper_output, paper_order, railviz_order, paper_top, railviz_top,
        railviz_top_factor, sobol_top_factor, top_agree, reason``.
    """
    c = ann.contributions
    sob = None
    if factorial is not None:
        sob = factorial.indices[factorial.indices["index"] == "ST"]
    floor = ann.calibration.floor(method) if ann.calibration is not None else float("nan")
    rows = []
    for out in ann.settings["outputs"]:
        key = PAPER_OUTPUT.get(out)
        if key is None:
            continue
        paper = PAPER_HIERARCHY[key]["order"]
        d = c[(c["output"] == out) & (c["method"] == method)]
        row = dict(output=out, paper_output=key, paper_order=" > ".join(paper), paper_top=paper[0])
        s_top = None
        if sob is not None and out in set(sob["output"]):
            so = sob[sob["output"] == out].set_index("input")["value"]
            s_top = str(so.sort_values(ascending=False, kind="stable").index[0])
        if d.empty:
            row.update(railviz_order="", railviz_top="", railviz_top_factor="",
                       sobol_top_factor=s_top or "", top_agree=False,
                       reason="no ANN hierarchy: too few networks passed Table 6")
            rows.append(row)
            continue
        d = d.sort_values("rank")
        values = d.set_index("symbol")["value"]
        f = ann.factors
        f = f[(f["output"] == out) & (f["method"] == method)].sort_values(["rank", "factor"])
        ours = str(d["symbol"].iloc[0])
        row.update(railviz_order=" > ".join(d["symbol"]), railviz_top=ours,
                   railviz_top_factor=str(f["factor"].iloc[0]) if len(f) else "",
                   sobol_top_factor=s_top or "", top_agree=ours == paper[0],
                   reason=_reason(out, ours, paper[0], values, floor, s_top))
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------------
# Markdown
# --------------------------------------------------------------------------------------------


def _fmt(v, pct: bool = False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return f"{100 * v:.1f}" if pct else f"{v:.3g}"
    return str(v)


def _md_table(df: pd.DataFrame, pct_cols=()) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(str(c) for c in cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(_fmt(v, c in pct_cols) for c, v in zip(cols, row)) + " |")
    return "\n".join(lines)


def _interval(lo, hi) -> str:
    return f"{100 * lo:.1f}–{100 * hi:.1f}"


def _filter_section(ann: AnnSensitivityResult) -> list[str]:
    st = ann.settings
    s = ann.summary
    lines = [
        "## Neural networks: settings and Table 6",
        "",
        f"{st['n_networks']} networks per output, {st['hidden_layers']} hidden layers of "
        f"{st['hidden_units']} logistic units, {st['output_activation']} output, learning rate "
        f"{st['learning_rate']}, momentum {st['momentum']}, {st['iterations']} iterations "
        f"(an iteration is {st['iteration']}), {st['n_cases']} cases with {st['n_test']} test "
        f"cases per network, seed {st['seed']}.",
        "",
        f"Table 6 is read as **{st['reading']}** values. Share of networks kept under both "
        "readings (the paper kept 42 %); a network failing the chosen reading is never used:",
        "",
        _md_table(s[["output", "n_admissible", "share_kept_acceptable", "share_kept_two_sided",
                     "status"]].rename(columns={"share_kept_acceptable": "kept % (acceptable)",
                                                "share_kept_two_sided": "kept % (two-sided)"}),
                  pct_cols=("kept % (acceptable)", "kept % (two-sided)")),
        "",
    ]
    for msg in ann.messages:
        lines += [f"**{msg}.**", ""]
    return lines


def _calibration_section(ann: AnnSensitivityResult) -> list[str]:
    cal = ann.calibration
    if cal is None:
        return []
    pairs = ", ".join(f"{INPUT_SYMBOLS[a]} with {INPUT_SYMBOLS[b]}" for a, b in CONFOUNDED_PAIRS)
    summ = cal.summary[["case", "description", "truth", "method", "top_factor", "top_input",
                        "drivers_first", "share_kept"]]
    floors = cal.null_floor.pivot(index="item", columns="method", values="value").reset_index()
    fac = cal.factors[cal.factors["method"] == DEFAULT_METHOD].pivot(
        index="case", columns="factor", values="value").reindex(columns=list(FACTORS)).reset_index()
    return [
        "## Calibration: the same ensemble on known responses",
        "",
        f"The factorial confounds {pairs}: each pair always changes together, so no analysis of "
        "this design can split a pair's importance between its two members. Results for a tied "
        "pair are read as one item, its factor.",
        "",
        "Does the ANN put the true driver(s) first (factor means)?",
        "",
        _md_table(summ, pct_cols=("share_kept",)),
        "",
        f"Factor means of {DEFAULT_METHOD} per case, %:",
        "",
        _md_table(fac, pct_cols=list(FACTORS)),
        "",
        "Null floor (networks trained on permuted outputs): the largest mean share an input, a "
        "factor mean or a Figure 12 group receives when the output does not depend on the "
        "inputs at all. Shares at or below it cannot be told from no effect. %:",
        "",
        _md_table(floors, pct_cols=list(METHODS)),
        "",
    ]


def _output_section(ann: AnnSensitivityResult, out: str) -> list[str]:
    c = ann.contributions
    d = c[c["output"] == out]
    if d.empty:
        return []
    r0 = d[d["method"] == DEFAULT_METHOD].iloc[0]
    floor = ann.calibration.floor(DEFAULT_METHOD) if ann.calibration is not None else float("nan")
    tab = {}
    for method in METHODS:
        m = d[d["method"] == method].set_index("symbol")
        tab[f"{method} %"] = m["value"]
        tab[f"{method} group range %"] = [_interval(lo, hi) for lo, hi in zip(m["low"], m["high"])]
        tab[f"{method} rank"] = m["rank"]
    g = d[d["method"] == DEFAULT_METHOD].set_index("symbol")
    tab["all admissible range %"] = [_interval(lo, hi) for lo, hi in zip(g["all_low"], g["all_high"])]
    t = pd.DataFrame(tab).sort_values(f"{DEFAULT_METHOD} rank").reset_index(names="input")
    groups = ", ".join(
        f"{m}: {int(x['group_size'].iloc[0])} networks (required {int(x['group_required'].iloc[0])}, "
        f"top {int(x['ranking_depth'].iloc[0])} shared, {x['recurrence_rule'].iloc[0]})"
        for m, x in d.groupby("method", sort=False))
    below = [s for s, v in g["value"].items() if abs(v) <= floor] if np.isfinite(floor) else []
    lines = [
        f"### {out} ({OUTPUT_SYMBOLS.get(out, out)})",
        "",
        f"{int(r0['n_admissible'])} of {int(r0['n_networks'])} networks admissible. Recurrence "
        f"groups — {groups}. Each method ranks by its own values (Olden by magnitude; its sign "
        "is the direction of the effect).",
        "",
        _md_table(t, pct_cols=[f"{m} %" for m in METHODS]),
        "",
    ]
    if below:
        lines += [f"At or below the {DEFAULT_METHOD} null floor ({100 * floor:.1f} %): "
                  f"{', '.join(below)}.", ""]
    return lines


def _ann_section(ann: AnnSensitivityResult) -> list[str]:
    lines = _filter_section(ann) + _calibration_section(ann)
    lines += ["## Hierarchies of the outputs", "",
              f"Default measure: {DEFAULT_METHOD} (Goh's form, output weights kept: a hidden unit "
              "the output does not use carries no importance). `garson_classic` is the form "
              "where the output weights cancel (NeuralNetTools). Values are means over the "
              "recurrence group; the ranges are its 5th–95th percentiles.", ""]
    for out in ann.settings["outputs"]:
        lines += _output_section(ann, out)
    gr = ann.groups[ann.groups["method"] == DEFAULT_METHOD] if not ann.groups.empty else ann.groups
    if not gr.empty:
        piv = gr.pivot(index="output", columns="group", values="value").reindex(columns=list(GROUPS))
        lines += ["### Groups (Figure 12), sums of shares, %", "",
                  _md_table(piv.reset_index(), pct_cols=list(GROUPS)), ""]
    return lines


def _sobol_section(title: str, sobol: SobolResult) -> list[str]:
    lines = [f"## {title}", "", f"Method: {sobol.settings.get('method', sobol.kind)}. Intervals "
             "are shown clipped to [0, 1]: an index is a share of variance, and a bootstrap or "
             "Monte Carlo interval that reaches beyond it does so by resampling noise (the "
             "files keep the raw bounds).", ""]
    for out in pd.unique(sobol.indices["output"]):
        d = sobol.indices[sobol.indices["output"] == out]
        s1 = d[d["index"] == "S1"].set_index("input")
        st = d[d["index"] == "ST"].set_index("input")
        s1 = s1.reindex(st.index)
        tab = pd.DataFrame({
            "item": [INPUT_SYMBOLS.get(i, i) for i in st.index],
            "S1": s1["value"].to_numpy(),
            "S1 interval": [f"{max(lo, 0):.3f} – {min(hi, 1):.3f}" for lo, hi in zip(s1["low"], s1["high"])],
            "ST": st["value"].to_numpy(),
            "ST interval": [f"{max(lo, 0):.3f} – {min(hi, 1):.3f}" for lo, hi in zip(st["low"], st["high"])],
        }).sort_values("ST", ascending=False)
        lines += [f"### {out}", "", _md_table(tab), ""]
    if not sobol.summary.empty:
        lines += ["Summary:", "", _md_table(sobol.summary), ""]
    return lines


def _comparison_section(title: str, ann, sobol, method: str, index: str) -> list[str]:
    cmp_ = compare(ann, sobol, method=method, index=index)
    if cmp_.empty:
        return []
    agr = ranking_agreement(cmp_)
    against = ("factor means of the ANN shares (vehicle = mean of Mv and Ks2, ...)"
               if cmp_.attrs.get("against") == "factorial" else "the ANN shares of the inputs")
    lines = [f"## {title}", "",
             f"{against} against Sobol {index}; Spearman's rank correlation per output, the top "
             "item of each and the items ranked two or more places apart.", "",
             _md_table(agr), ""]
    n_bad = int((~agr["top_agree"]).sum())
    if n_bad:
        lines.append(f"The most important item differs for {n_bad} of {len(agr)} outputs: "
                     + ", ".join(f"{r.output} (ANN {r.top_ann}, Sobol {r.top_sobol})"
                                 for r in agr[~agr["top_agree"]].itertuples()) + ".")
    else:
        lines.append("Both methods name the same most important item for every output.")
    lines.append("")
    return lines


def _group_section(ann, groups: SobolResult, method: str, index: str) -> list[str]:
    cmp_ = compare_groups(ann, groups, method=method, index=index)
    if cmp_.empty:
        return []
    tab = pd.DataFrame({
        "output": cmp_["output"], "group": cmp_["group"],
        f"ANN {method}, %": [f"{100 * v:.1f} ({100 * lo:.1f} – {100 * hi:.1f})"
                             for v, lo, hi in zip(cmp_["ann_value"], cmp_["ann_low"], cmp_["ann_high"])],
        "ANN null floor, %": [_fmt(v, pct=True) for v in cmp_["ann_null_floor"]],
        f"Sobol {index}": [f"{v:.3f} ({max(lo, 0):.3f} – {min(hi, 1):.3f})"
                           for v, lo, hi in zip(cmp_["sobol_value"], cmp_["sobol_low"], cmp_["sobol_high"])],
        "ANN rank": cmp_["ann_rank"], "Sobol rank": cmp_["sobol_rank"],
    })
    return ["## Groups (Figure 12) against group Sobol indices", "",
            "The ANN value of a group is the sum of its members' shares (the paper's Figure 12; "
            "a group of three inputs collects three shares, see its null floor); the Sobol value "
            f"is one exact index of the whole group on the factorial (`group_sobol`, {index}, "
            "interval clipped to [0, 1]). Groups: " + "; ".join(
                f"{g} = {', '.join(INPUT_SYMBOLS.get(i, i) for i in members)}"
                for g, members in GROUPS.items()) + ".", "", _md_table(tab), ""]


def _paper_section(ann, factorial) -> list[str]:
    t = paper_comparison(ann, factorial)
    if t.empty:
        return []
    notes = "; ".join(f"{k}: {v['note']}" for k, v in PAPER_HIERARCHY.items())
    return ["## The paper's hierarchies beside railviz's", "",
            f"The paper's order is read from its section 3.3 ({notes}). railviz's order is the "
            f"{DEFAULT_METHOD} ranking.", "",
            _md_table(t[["output", "paper_output", "paper_order", "railviz_order",
                         "railviz_top_factor", "sobol_top_factor", "top_agree", "reason"]]), ""]


def write_report(path, ann: AnnSensitivityResult | None = None, factorial: SobolResult | None = None,
                 simulator: SobolResult | None = None, *, groups: SobolResult | None = None,
                 method: str = DEFAULT_METHOD, index: str = "ST",
                 title: str = "railviz sensitivity report") -> str:
    """Write a markdown report of the analyses given; returns its text.

    Parameters
    ----------
    path : path-like or None
        Where to write (``None``: only return the text).
    ann, factorial, simulator : results, optional
    groups : SobolResult, optional
        Group Sobol indices (:func:`~railviz.sensitivity.group_sobol`), set beside the ANN's
        Figure 12 groups.
    method : str
        ANN measure of the comparisons with Sobol.
    index : {"ST", "S1"}
        Sobol index of the comparisons.
    title : str
    """
    lines = [f"# {title}", ""]
    if ann is not None:
        lines += _ann_section(ann)
    if factorial is not None:
        lines += _sobol_section("Sobol indices of the factorial's five factors (exact)", factorial)
    if simulator is not None:
        lines += _sobol_section("Sobol indices of the eight inputs on the simulator", simulator)
    if ann is not None and not ann.contributions.empty:
        if factorial is not None:
            lines += _comparison_section("ANN against the factorial Sobol indices", ann, factorial,
                                         method, index)
        if simulator is not None:
            lines += _comparison_section("ANN against the simulator Sobol indices", ann, simulator,
                                         method, index)
        if groups is not None:
            lines += _group_section(ann, groups, method, index)
        lines += _paper_section(ann, factorial)
    text = "\n".join(lines)
    if path is not None:
        _write_text(Path(path), text)
    return text


def _write_text(path: Path, text: str) -> None:
    """Write atomically with the usual file mode (no half-written report is left behind)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, text)


# --------------------------------------------------------------------------------------------
# One tidy file
# --------------------------------------------------------------------------------------------

#: The tables of a tidy file, by the value of its ``analysis`` column.
ANALYSES = ("ann", "groups", "ann_factors", "ann_summary", "calibration", "calibration_factors",
            "null_floor", "sobol_factorial", "sobol_simulator")
#: The simulator Sobol table shipped beside the ANN file.
SOBOL_SIMULATOR_PATH = PRECOMPUTED_PATH.with_name("sobol_simulator_paper.csv")


def to_tidy(ann: AnnSensitivityResult | None = None, factorial: SobolResult | None = None,
            simulator: SobolResult | None = None) -> pd.DataFrame:
    """All tables stacked in one DataFrame with an ``analysis`` column.

    ``analysis`` is ``"ann"`` (the ``contributions`` table), ``"groups"``, ``"ann_factors"``,
    ``"ann_summary"`` (one row per output, with its ``status``), ``"calibration"`` (the
    calibration verdicts), ``"calibration_factors"``, ``"null_floor"``, ``"sobol_factorial"``
    or ``"sobol_simulator"`` (the ``indices`` tables).
    """
    parts = []
    if ann is not None:
        parts += [ann.contributions.assign(analysis="ann"), ann.groups.assign(analysis="groups"),
                  ann.factors.assign(analysis="ann_factors"),
                  ann.summary.assign(analysis="ann_summary")]
        if ann.calibration is not None:
            parts += [ann.calibration.summary.assign(analysis="calibration"),
                      ann.calibration.factors.assign(analysis="calibration_factors"),
                      ann.calibration.null_floor.assign(analysis="null_floor")]
    if factorial is not None:
        parts.append(factorial.indices.assign(analysis="sobol_factorial"))
    if simulator is not None:
        parts.append(simulator.indices.assign(analysis="sobol_simulator"))
    parts = [p for p in parts if not p.empty]
    if not parts:
        raise ValueError("to_tidy needs at least one result with rows")
    df = pd.concat(parts, ignore_index=True, sort=False)
    return df[["analysis"] + [c for c in df.columns if c != "analysis"]]


def write_precomputed(path, ann=None, factorial=None, simulator=None) -> Path:
    """Write :func:`to_tidy` of the results to ``path`` (CSV, written atomically)."""
    path = Path(path)
    _write_text(path, to_tidy(ann, factorial, simulator).to_csv(index=False))
    return path


def load_precomputed(path=None) -> dict[str, pd.DataFrame]:
    """The precomputed sensitivity tables of the paper's study (for the dashboard).

    Parameters
    ----------
    path : path-like, optional
        A file written by :func:`write_precomputed` (default: the package's
        ``railviz/data/sensitivity_paper.csv``; then the simulator Sobol table
        ``railviz/data/sobol_simulator_paper.csv`` is read too, when present).

    Returns
    -------
    dict
        One DataFrame per name of :data:`ANALYSES`; analyses absent from the files map to
        empty DataFrames. ``"ann_summary"`` says, per output, whether it has a hierarchy.

    Raises
    ------
    FileNotFoundError
        If the file does not exist; the message names the command that regenerates it.
    """
    default = path is None
    path = PRECOMPUTED_PATH if default else Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"no precomputed sensitivity tables at {path}; generate them with `{REGENERATE_COMMAND}`"
        )
    df = pd.read_csv(path)
    if "analysis" not in df.columns:
        raise ValueError(f"{path} is not a railviz sensitivity table (no 'analysis' column)")
    out = {}
    for name in ANALYSES:
        part = df[df["analysis"] == name].drop(columns="analysis")
        out[name] = part.dropna(axis=1, how="all").reset_index(drop=True)
    if default and out["sobol_simulator"].empty and SOBOL_SIMULATOR_PATH.is_file():
        sim = pd.read_csv(SOBOL_SIMULATOR_PATH)
        if "analysis" in sim.columns:
            sim = sim[sim["analysis"] == "sobol_simulator"].drop(columns="analysis")
        out["sobol_simulator"] = sim.dropna(axis=1, how="all").reset_index(drop=True)
    return out
