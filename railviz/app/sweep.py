"""Sweep panel: a peak response (force, acceleration, dynamic factor) against speed or a stiffness.

The points run one after another through the server's worker pool (kind ``"sweep"``, so a
sweep never cancels the session's live run, nor the other way round), each from the settings
on display with one control changed; the plot and a progress bar update as points arrive.
"""

from __future__ import annotations

import math
from functools import partial

import holoviews as hv
import numpy as np
import panel as pn
import param

from railviz.app import worker
from railviz.app.state import PEAKS, SimulationControls, title_of, unit_of
from railviz.app.widgets import button, param_row

__all__ = ["SweepView", "SWEEP_VARIABLES"]

#: Controls a sweep can vary.
SWEEP_VARIABLES = ("speed_kmh", "rail_pad_stiffness_MN_m", "subgrade_stiffness_MN_m",
                   "rail_pad_damping_kNs_m", "subgrade_damping_kNs_m")
MAX_POINTS = 15


class SweepView(pn.viewable.Viewer):
    """A sweep of one control over a range, plotting a chosen peak.

    Each point is a run of the settings on display with the control varied, computed in the
    worker pool one after another.

    Parameters
    ----------
    controls : SimulationControls
        The session's controls: the settings every point starts from.
    pool : RunPool or LocalPool
        Where the points run (:func:`railviz.app.worker.peak_job`).
    session : str
        The session's id in the pool (the sweep has a queue of its own).
    schedule : callable
        ``schedule(function, *args)`` runs ``function`` on the page's event loop.
    **params
        Values of the sweep's parameters.
    """

    variable = param.Selector(default="speed_kmh", objects={
        SimulationControls.param[v].label: v for v in SWEEP_VARIABLES}, label="Vary",
        doc="The control the sweep changes; everything else stays as on display.")
    start = param.Number(default=40.0, label="From", doc="First value, in the unit of the control varied.")
    stop = param.Number(default=200.0, label="To", doc="Last value, in the unit of the control varied.")
    points = param.Integer(default=7, bounds=(2, MAX_POINTS), label="Points",
                           doc=f"How many runs, evenly spaced from 'From' to 'To' (2 to {MAX_POINTS}).")
    peak = param.Selector(default="contact_force", objects={v[0] + f" [{v[1]}]": k for k, v in PEAKS.items()},
                          label="Peak plotted", doc="Which peak of each run the plot shows.")
    running = param.Boolean(default=False, doc="True while the sweep runs.")
    message = param.String(default="", doc="The last message of the sweep.")

    def __init__(self, controls: SimulationControls, pool, session: str, schedule, **params):
        super().__init__(**params)
        self.controls = controls
        self._pool = pool
        self._session = session
        self._schedule = schedule  # runs a function on the page's event loop
        self.values: list[float] = []
        self.results: list = []  # dict of peaks, or an error message, per point
        self._pipe = hv.streams.Pipe(data=self._plot_data())
        self._progress = pn.indicators.Progress(value=0, max=100, visible=False, sizing_mode="stretch_width",
                                                css_classes=["rv-sweep-progress"])
        self._text = pn.pane.HTML("", css_classes=["rv-sweep-message"], sizing_mode="stretch_width")
        self._run = button("Run the sweep", primary=True, css_classes=["rv-sweep-run"])
        self._stop = button("Stop", disabled=True, css_classes=["rv-sweep-stop"])
        self._run.on_click(lambda e: self.run())
        self._stop.on_click(lambda e: self.cancel())
        self._set_range()

    @param.depends("variable", watch=True)
    def _set_range(self):
        if self.variable == "speed_kmh":
            self.start, self.stop = 40.0, 200.0
        else:
            value = getattr(self.controls, self.variable)
            self.start, self.stop = float(f"{value * 0.5:.3g}"), float(f"{value * 2:.3g}")

    # -- running ---------------------------------------------------------------------------------
    def check(self) -> str:
        """'' if the range is valid, else why not (in the control's unit)."""
        p = self.controls.param[self.variable]
        unit = unit_of(p)
        low, high = p.bounds
        for name, value in (("From", self.start), ("To", self.stop)):
            if not math.isfinite(value) or value < low or (high is not None and value > high):
                return f"{name}: {value:g} {unit} is outside the control's range, {low:g} to {high:g} {unit}."
        if self.start >= self.stop:
            return "'From' must be below 'To'."
        return ""

    def run(self):
        """Start the sweep from the settings on display."""
        if self.running:
            return
        problem = self.check()
        if problem:
            self.message = problem
            self._text.object = f"<span style='color:#b00020'>{problem}</span>"
            return
        self.values = [float(v) for v in np.linspace(self.start, self.stop, self.points)]
        self.results = []
        self._base = self.controls.settings()
        self.running = True
        self._run.disabled, self._stop.disabled = True, False
        self._progress.visible = True
        self._update()
        self._next()

    def _next(self):
        k = len(self.results)
        if not self.running:
            return
        if k >= len(self.values):
            self._finish("Done.")
            return
        settings = dict(self._base, **{self.variable: self.values[k]})
        self._pool.submit(self._session, "sweep", settings, partial(self._arrived, k),
                          function=worker.peak_job, cancel_running=False)

    def _arrived(self, k, value):
        self._schedule(self._record, k, value)

    def _record(self, k, value):
        if not self.running or k != len(self.results):
            return
        if value is None:  # refused before it started (a budget or input message comes as outcome)
            self._finish("Stopped.")
            return
        if not isinstance(value, dict):
            value = getattr(value, "error", None) or str(value)
        self.results.append(value)
        self._update()
        self._next()

    def cancel(self):
        """Stop the sweep; the points done so far stay on the plot."""
        self._pool.cancel(self._session, "sweep")
        self._finish("Stopped.")

    def _finish(self, text):
        self.running = False
        self._run.disabled, self._stop.disabled = False, True
        self._update(text)

    # -- display ---------------------------------------------------------------------------------
    def _plot_data(self):
        xs = self.values[:len(self.results)]
        ys = [r[self.peak] if isinstance(r, dict) else np.nan for r in self.results]
        return np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)

    @param.depends("peak", watch=True)
    def _update(self, text: str | None = None):
        self._pipe.send(self._plot_data())
        n, total = len(self.results), max(len(self.values), 1)
        self._progress.value = int(100 * n / total)
        errors = [r for r in self.results if isinstance(r, str)]
        parts = [f"{n} of {len(self.values)} runs done."]
        if errors:
            parts.append(f"{len(errors)} failed: {errors[-1]}")
        if text:
            parts.append(text)
        self.message = " ".join(parts)
        self._text.object = f"<div class='rv-sweep-text'>{self.message}</div>"

    def _element(self, data):
        xs, ys = data
        p = self.controls.param[self.variable]
        label, unit, _ = PEAKS[self.peak]
        xdim = hv.Dimension("x", label=title_of(p), unit=unit_of(p) or None)
        ydim = hv.Dimension("y", label=label, unit=None if unit == "-" else unit)
        curve = hv.Curve((xs, ys), kdims=[xdim], vdims=[ydim])
        return (curve * hv.Scatter((xs, ys), kdims=[xdim], vdims=[ydim]).opts(size=7, tools=["hover"])).opts(
            hv.opts.Overlay(title=f"{label} against {title_of(p).lower()}", responsive=True,
                            height=320, show_grid=True, framewise=True, fontscale=1.1))

    def __panel__(self):
        plot = hv.DynamicMap(self._element, streams=[self._pipe])
        return pn.Column(
            "### Sweep",
            pn.pane.Markdown("Plot a peak against the speed or a stiffness: each point is one run from "
                             "the settings on display, computed in the background."),
            param_row(self, {"variable": 220, "start": 110, "stop": 110, "points": 90, "peak": 240}),
            pn.Row(self._run, self._stop), self._progress, self._text,
            pn.pane.HoloViews(plot, sizing_mode="stretch_width", css_classes=["rv-sweep-plot"]),
            sizing_mode="stretch_width",
        )
