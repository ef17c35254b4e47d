"""HoloViews bar charts of the sensitivity tables (the paper's Figures 8-12, and beyond).

HoloViews is imported inside the functions: ``import railviz`` never imports it. Every function
takes the tidy tables (``AnnSensitivityResult.contributions`` / ``.groups`` / ``.factors``,
``SobolResult.indices``, ``CalibrationResult`` tables, or the tables of
:func:`railviz.sensitivity.load_precomputed`) and returns HoloViews objects with options for
both the bokeh backend (interactive HTML) and the matplotlib backend (PNG/SVG);
:func:`railviz.sensitivity.figures.write_figures` writes them as files.

* Error bars are drawn over the bars: the spread across the recurrence group (ANN,
  ``low``/``high`` percentiles) or the confidence interval (Sobol, clipped to [0, 1]).
* Each panel is sorted by its own values (Olden by magnitude), and panels share no axis.
* ``null_floor`` draws the calibration's null floor as a dashed red line: a share at or below it
  is what an input receives from networks that learned nothing (Olden: at plus and minus it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from ._vocabulary import GROUPS, INPUT_LABELS, INPUT_SYMBOLS, OUTPUT_LABELS, OUTPUT_SYMBOLS

__all__ = ["contribution_bars", "group_bars", "factor_bars", "factor_comparison", "calibration_bars",
           "sobol_bars"]

_METHOD_TITLES = {"garson": "Garson (Goh's form)", "garson_classic": "Garson (classic form)",
                  "olden": "Olden (signed)"}
_COLORS = {"garson": "#4c72b0", "garson_classic": "#8c8cd9", "olden": "#dd8452"}
_FLOOR_COLOR = "#c0392b"
_SHORT_FACTORS = {"vehicle": "vehicle", "fastener": "fastener", "ground": "ground",
                  "irregularity": "irregularity", "speed_kmh": "speed"}


def _hv():
    """HoloViews with the bokeh and matplotlib backends registered (no notebook output)."""
    import holoviews as hv  # only when charting: `import railviz` never loads HoloViews

    for backend in ("bokeh", "matplotlib"):
        if backend not in hv.Store.renderers:
            hv.renderer(backend)
    return hv


def _table(obj, attr: str) -> pd.DataFrame:
    if isinstance(obj, pd.DataFrame):
        return obj
    if hasattr(obj, attr):
        return getattr(obj, attr)
    raise ValueError(f"expected a DataFrame or a result with .{attr}, got {type(obj).__name__}")


def _rows_each(table, kind: str, output: str, column: str, values, missing: str):
    """``(value, rows)`` of ``table``'s ``kind`` part for ``output``, one per value of ``column``.

    ``values`` is one value or a sequence; ``missing`` is the message (with ``{output}`` and
    ``{value}``) of the ValueError raised for a value without rows.
    """
    frame = _table(table, kind)
    for value in (values,) if isinstance(values, str) else tuple(values):
        rows = frame[(frame["output"] == output) & (frame[column] == value)]
        if rows.empty:
            raise ValueError(missing.format(output=output, value=value))
        yield value, rows


def _floor_value(null_floor, method: str, item: str) -> float | None:
    """The null floor of ``method``/``item`` from a float, a mapping, a table or a result."""
    if null_floor is None:
        return None
    if isinstance(null_floor, (int, float, np.floating)):
        return float(null_floor)
    if isinstance(null_floor, Mapping):
        v = null_floor.get(method)
        return None if v is None else float(v)
    table = _table(null_floor, "null_floor")
    v = table[(table["method"] == method) & (table["item"] == item)]["value"]
    return float(v.iloc[0]) if len(v) else None


def _style(hv, obj, title: str, width: int = 560, height: int = 340):
    return obj.opts(
        hv.opts.Overlay(title=title, width=width, height=height, show_legend=False,
                        fontsize={"title": "10pt"}, backend="bokeh"),
    ).opts(hv.opts.Overlay(title=title, fig_inches=(width / 90, height / 90), xrotation=30,
                           fontsize={"title": 9, "ticks": 8, "labels": 9}, backend="matplotlib"))


def _bars_with_errors(hv, d: pd.DataFrame, xdim, ydim, color: str, scale: float, sort: bool,
                      floor: float | None = None, signed: bool = False, clip=None):
    """Bars of ``d.value`` with error bars from ``d.low``/``d.high`` drawn on top."""
    d = d.copy()
    lo, hi = d["low"], d["high"]
    if clip is not None:
        lo, hi = lo.clip(*clip), hi.clip(*clip)
    d["y"] = d["value"] * scale
    d["neg"] = np.clip((d["value"] - lo) * scale, 0.0, None)
    d["pos"] = np.clip((hi - d["value"]) * scale, 0.0, None)
    if sort:
        d = d.sort_values("y", ascending=False, key=lambda s: s.abs(), kind="stable")
    bars = hv.Bars(list(zip(d["x"], d["y"])), kdims=[xdim], vdims=[ydim]).opts(
        color=color, tools=["hover"], backend="bokeh").opts(color=color, backend="matplotlib")
    errs = hv.ErrorBars(list(zip(d["x"], d["y"], d["neg"], d["pos"])), kdims=[xdim],
                        vdims=[ydim, "yerrneg", "yerrpos"]).opts(
        line_width=1.5, color="black", backend="bokeh").opts(color="black", backend="matplotlib")
    layers = bars * errs
    if floor is not None and np.isfinite(floor):
        for f in ((floor, -floor) if signed else (floor,)):
            layers = layers * hv.HLine(f * scale).opts(
                color=_FLOOR_COLOR, line_dash="dashed", line_width=1.5, backend="bokeh").opts(
                color=_FLOOR_COLOR, linestyle="dashed", backend="matplotlib")
    return layers


def _layout(hv, panels, cols: int):
    if len(panels) == 1:
        return panels[0]
    return hv.Layout(panels).cols(cols).opts(shared_axes=False, backend="bokeh").opts(
        hv.opts.Layout(shared_axes=False, sublabel_format="", hspace=0.4, vspace=0.6),
        backend="matplotlib")


def contribution_bars(table, output: str, methods: Sequence[str] | str = ("garson",), *,
                      sort: bool = True, labels: str = "symbol", null_floor=None):
    """Bar chart of the ANN input contributions for one output (Figures 8-11).

    Parameters
    ----------
    table : DataFrame or AnnSensitivityResult
        The ``contributions`` table.
    output : str
        Output column name, e.g. ``"rail_acceleration_m_s2"``.
    methods : str or sequence of str
        ``"garson"``, ``"garson_classic"`` and/or ``"olden"``; one panel each, each in its own
        order.
    sort : bool
        Inputs ordered by decreasing contribution (the paper's hierarchy).
    labels : {"symbol", "name"}
        Axis labels: the paper's symbols (V, Cp, ...) or descriptive names.
    null_floor : float, mapping, DataFrame or CalibrationResult, optional
        The null floor per method (``item == "input"``), drawn as a dashed line.

    Returns
    -------
    holoviews.Overlay or holoviews.Layout
        Bars of the recurrence-mean share [%] with error bars (5th-95th percentile across the
        recurrence group).
    """
    hv = _hv()
    panels = []
    for method, d in _rows_each(table, "contributions", output, "method", methods,
                                "no contributions for output {output!r} and method {value!r}"):
        d = d.assign(x=[INPUT_SYMBOLS.get(i, i) if labels == "symbol" else INPUT_LABELS.get(i, i)
                        for i in d["input"]])
        size = "group_size" if "group_size" in d else "n_sharing_ranking"
        n = int(d[size].iloc[0]) if size in d else None
        title = (f"{OUTPUT_SYMBOLS.get(output, output)}: {_METHOD_TITLES.get(method, method)}"
                 + (f", group of {n}" if n else ""))
        xdim = hv.Dimension("input", label=f"input — {OUTPUT_LABELS.get(output, output)}")
        ydim = hv.Dimension("contribution", label="contribution", unit="%")
        panel = _bars_with_errors(hv, d, xdim, ydim, _COLORS.get(method, "#4c72b0"), 100.0, sort,
                                  _floor_value(null_floor, method, "input"), method == "olden")
        panels.append(_style(hv, panel, title))
    return _layout(hv, panels, 2)


def group_bars(table, method: str = "garson", outputs: Sequence[str] | None = None, *,
               null_floor=None):
    """Group contributions (vehicle, track, speed, ground) per output (Figure 12).

    Parameters
    ----------
    table : DataFrame or AnnSensitivityResult
        The ``groups`` table.
    method : str
    outputs : sequence of str, optional
    null_floor : DataFrame or CalibrationResult, optional
        Null floors per group, drawn as dashed red marks on each bar.

    Returns
    -------
    holoviews.Overlay or holoviews.Layout
        One panel per output: the four group shares [%] (sums of their inputs' shares).
    """
    hv = _hv()
    g = _table(table, "groups")
    g = g[g["method"] == method]
    if g.empty:
        raise ValueError(f"no group contributions for method {method!r}")
    outputs = list(pd.unique(g["output"])) if outputs is None else list(outputs)
    panels = []
    for out in outputs:
        d = g[g["output"] == out]
        if d.empty:
            raise ValueError(f"no group contributions for output {out!r}")
        d = d.set_index("group").reindex([k for k in GROUPS if k in set(d["group"])]).reset_index()
        d = d.assign(x=d["group"])
        xdim = hv.Dimension("group", label="element of the system")
        ydim = hv.Dimension("contribution", label="contribution", unit="%")
        panel = _bars_with_errors(hv, d, xdim, ydim, "#55a868", 100.0, False)
        if null_floor is not None:
            marks = [(x, 100 * f) for x in d["x"]
                     if (f := _floor_value(null_floor, method, x)) is not None]
            if marks:
                panel = panel * hv.Scatter(marks, xdim, ydim).opts(
                    marker="dash", size=40, line_width=2, color=_FLOOR_COLOR, backend="bokeh").opts(
                    marker="_", s=900, color=_FLOOR_COLOR,
                    linewidth=2, backend="matplotlib")
        panels.append(_style(hv, panel, f"{OUTPUT_SYMBOLS.get(out, out)}: groups "
                                        f"({_METHOD_TITLES.get(method, method)})", 420, 300))
    return _layout(hv, panels, 3)


def factor_bars(table, output: str, method: str = "garson", *, null_floor=None, sort: bool = True):
    """Mean share of the inputs of each factorial factor, for one output or calibration case.

    Parameters
    ----------
    table : DataFrame or AnnSensitivityResult
        The ``factors`` table (``output`` or ``case`` column).
    output : str
        Output column or calibration case.
    method : str
    null_floor : optional
        As for :func:`contribution_bars` (``item == "factor"``).
    sort : bool

    Returns
    -------
    holoviews.Overlay
    """
    hv = _hv()
    f = _table(table, "factors")
    key = "output" if "output" in f.columns else "case"
    d = f[(f[key] == output) & (f["method"] == method)]
    if d.empty:
        raise ValueError(f"no factor means for {output!r} and method {method!r}")
    d = d.assign(x=[_SHORT_FACTORS.get(v, v) for v in d["factor"]])
    xdim = hv.Dimension("factor", label="factor")
    ydim = hv.Dimension("contribution", label="mean share of its inputs", unit="%")
    panel = _bars_with_errors(hv, d, xdim, ydim, _COLORS.get(method, "#4c72b0"), 100.0, sort,
                              _floor_value(null_floor, method, "factor"))
    name = OUTPUT_SYMBOLS.get(output, output)
    return _style(hv, panel, f"{name}: factor means ({_METHOD_TITLES.get(method, method)})")


def factor_comparison(table, sobol, output: str, method: str = "garson", index: str = "ST", *,
                      null_floor=None):
    """ANN factor means beside the factorial Sobol index of the same factors, for one output.

    Parameters
    ----------
    table : DataFrame or AnnSensitivityResult
        The ``factors`` table.
    sobol : DataFrame or SobolResult
        Factorial Sobol indices (five factors).
    output : str
    method : str
    index : {"ST", "S1"}
    null_floor : optional
        As for :func:`factor_bars`.

    Returns
    -------
    holoviews.Layout
        Two panels, each in its own order, sharing no axis.
    """
    hv = _hv()
    return _layout(hv, [factor_bars(table, output, method, null_floor=null_floor),
                        sobol_bars(sobol, output, index)], 2)


def calibration_bars(calibration, method: str = "garson"):
    """Factor means of every calibration case, with the null floor (what the ANN finds).

    Parameters
    ----------
    calibration : CalibrationResult or dict of DataFrames
        With ``factors``, ``summary`` and ``null_floor`` tables.
    method : str

    Returns
    -------
    holoviews.Layout
        One panel per case, titled with its formula and whether the true drivers come first.
    """
    hv = _hv()
    if isinstance(calibration, Mapping):
        factors, summary, floor = (calibration["calibration_factors"], calibration["calibration"],
                                   calibration["null_floor"])
    else:
        factors, summary, floor = calibration.factors, calibration.summary, calibration.null_floor
    summary = summary[summary["method"] == method]
    panels = []
    for row in summary.itertuples():
        if row.status != "ok":
            continue
        verdict = "true drivers first" if row.drivers_first else "true drivers NOT first"
        p = factor_bars(factors, row.case, method, null_floor=floor)
        panels.append(p.opts(title=f"{row.description}: {verdict}", backend="bokeh").opts(
            title=f"{row.description}: {verdict}", backend="matplotlib"))
    if not panels:
        raise ValueError(f"no calibration case with a hierarchy for method {method!r}")
    return _layout(hv, panels, 2)


def sobol_bars(table, output: str, indices: Sequence[str] | str = ("S1", "ST"), *, sort: bool = True):
    """Bar chart of Sobol indices of one output, with confidence intervals clipped to [0, 1].

    Parameters
    ----------
    table : DataFrame or SobolResult
        The ``indices`` table (factorial or simulator).
    output : str
    indices : str or sequence of str
        ``"S1"`` (first order) and/or ``"ST"`` (total); one panel each, each in its own order.
    sort : bool

    Returns
    -------
    holoviews.Overlay or holoviews.Layout
    """
    hv = _hv()
    panels = []
    for idx, d in _rows_each(table, "indices", output, "index", indices,
                             "no Sobol index {value!r} for output {output!r}"):
        d = d.assign(x=[INPUT_SYMBOLS.get(i, _SHORT_FACTORS.get(i, i)) for i in d["input"]])
        name = "first-order index S1" if idx == "S1" else "total index ST"
        xdim = hv.Dimension("input", label=f"input — {OUTPUT_LABELS.get(output, output)}")
        ydim = hv.Dimension(idx, label=name, unit="-")
        panel = _bars_with_errors(hv, d, xdim, ydim, "#8172b3" if idx == "S1" else "#c44e52",
                                  1.0, sort, clip=(0.0, 1.0))
        panels.append(_style(hv, panel, f"{OUTPUT_SYMBOLS.get(output, output)}: Sobol {name}"))
    return _layout(hv, panels, 2)
