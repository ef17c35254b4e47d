"""Write the sensitivity charts as files usable offline: HTML (inline BokehJS) and PNG.

:func:`write_figures` renders every chart of :mod:`railviz.sensitivity.plots` twice: as a
standalone interactive HTML page with its JavaScript inlined (it opens without a network), and
as a static PNG drawn by matplotlib. A chart that cannot be written raises; no file is left
half-written (each is written to a temporary name and renamed when complete).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from railviz._files import atomic_path

from . import plots
from .ann import DEFAULT_METHOD, METHODS

__all__ = ["FORMATS", "write_figures", "save_chart"]

#: File formats written by default.
FORMATS: tuple[str, ...] = ("html", "png")


def save_chart(obj, path, title: str | None = None) -> Path:
    """Save one HoloViews chart to ``path`` (``.html``: bokeh, inline resources; ``.png`` or
    ``.svg``: matplotlib), atomically, with the usual file mode.

    Parameters
    ----------
    obj : HoloViews object
    path : path-like
        Target file; its suffix selects the format.
    title : str, optional
        Title of the HTML page.

    Returns
    -------
    Path
    """
    import holoviews as hv  # only when charting: `import railviz` never loads HoloViews

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if fmt not in ("html", "png", "svg"):
        raise ValueError(f"chart format must be html, png or svg, got {path.suffix!r} ({path})")
    path.parent.mkdir(parents=True, exist_ok=True)
    # hv.save picks the format by the file name's suffix: the temporary name keeps it.
    with atomic_path(path, suffix=path.suffix) as tmp:
        if fmt == "html":
            hv.save(obj, str(tmp), backend="bokeh", resources="inline", title=title or path.stem)
        else:
            hv.save(obj, str(tmp), backend="matplotlib", fmt=fmt)
    return path


def _charts(ann, factorial, simulator):
    """(file stem, chart, page title) of every chart the results support."""
    if ann is not None:
        floor = ann.calibration.null_floor if ann.calibration is not None else None
        for out in ann.settings["outputs"]:
            if out in ann.outputs_without_hierarchy:
                continue
            yield (f"ann_{out}", plots.contribution_bars(ann, out, METHODS, null_floor=floor),
                   f"ANN contributions: {out}")
            if factorial is not None and out in set(factorial.indices["output"]):
                yield (f"ann_factors_{out}",
                       plots.factor_comparison(ann, factorial, out, DEFAULT_METHOD, null_floor=floor),
                       f"ANN factor means and factorial Sobol ST: {out}")
            else:
                yield (f"ann_factors_{out}", plots.factor_bars(ann, out, DEFAULT_METHOD,
                                                               null_floor=floor),
                       f"ANN factor means: {out}")
        if not ann.groups.empty:
            yield ("ann_groups", plots.group_bars(ann, DEFAULT_METHOD, null_floor=floor),
                   "ANN groups (Figure 12)")
        if ann.calibration is not None and not ann.calibration.factors.empty:
            yield ("ann_calibration", plots.calibration_bars(ann.calibration, DEFAULT_METHOD),
                   "ANN calibration cases")
    for name, res in (("sobol_factorial", factorial), ("sobol_simulator", simulator)):
        if res is None:
            continue
        for out in res.settings["outputs"]:
            yield f"{name}_{out}", plots.sobol_bars(res, out), f"{name}: {out}"


def write_figures(directory, ann=None, factorial=None, simulator=None, *,
                  formats: Sequence[str] = FORMATS) -> list[Path]:
    """Write every chart of the results into ``directory``, in each of ``formats``.

    Parameters
    ----------
    directory : path-like
        Output folder (created).
    ann : AnnSensitivityResult, optional
        Contributions of each output (three measures, with the null floor), factor means,
        Figure 12 groups and the calibration cases. Outputs without a hierarchy get no chart.
    factorial, simulator : SobolResult, optional
        Sobol indices (S1 and ST) of each output.
    formats : sequence of {"html", "png", "svg"}

    Returns
    -------
    list of Path
        The files written.
    """
    directory = Path(directory)
    bad = [f for f in formats if f not in ("html", "png", "svg")]
    if bad:
        raise ValueError(f"formats must be among html, png, svg, got {bad}")
    written = []
    for stem, chart, title in _charts(ann, factorial, simulator):
        for fmt in formats:
            written.append(save_chart(chart, directory / f"{stem}.{fmt}", title=title))
    return written
