"""One dashboard session: controls, live figures, key numbers, pinned runs, sweep and exports.

:class:`SimulationView` holds the session's state as parameters and sends its runs to the
server's :class:`~railviz.app.pool.RunPool`; results come back on a pool thread, are turned
into plot series there (:func:`~railviz.app.plots.figure_data`) and are shown on the page's
event loop. The newest request always wins: a newer change cancels the running one, and a
result of a superseded request is dropped.
"""

from __future__ import annotations

import asyncio
import html
import io
import logging
import threading
import time
import uuid
from functools import partial

import pandas as pd
import panel as pn
import param
from bokeh.document.events import ModelChangedEvent

from railviz.app import export, worker
from railviz.app.plots import MAX_PINS, X_AXES, FigureSet, Style, figure_data, png_of
from railviz.app.scenarios import SCENARIOS, scenario_names
from railviz.app.state import (
    DEFAULT_BUDGET, NO_IRREGULARITY, OFF, SIMULATION_PARAMETERS, RunOutcome, SimulationControls,
    describe_settings, summarize, unused_parameters,
)
from railviz.app.receptance import ReceptanceView
from railviz.app.sweep import SweepView
from railviz.app.widgets import PRIMARY, Field, button, slider_parameter

__all__ = ["SimulationView", "LocalPool", "summary_html", "prepare_figures"]

log = logging.getLogger("railviz.app")
NO_SCENARIO = "(choose a scenario)"


class LocalPool:
    """Runs every job at once in the calling thread: the pool of tests and notebooks.

    Parameters
    ----------
    budget : RunBudget, optional
        The limits each job gets.
    """

    def __init__(self, budget=DEFAULT_BUDGET):
        self.budget = budget

    def submit(self, session, kind, settings, on_done, function=worker.run_job, cancel_running=True):
        """Run a job now and hand its value to ``on_done`` (as :meth:`RunPool.submit` would).

        Parameters
        ----------
        session, kind : str
            Whose job and which kind (unused: nothing waits here).
        settings : dict
            The controls in display units.
        on_done : callable
            Called with the job's value.
        function : callable, optional
            The job (:mod:`railviz.app.worker`), called as ``function(None, settings, budget)``.
        cancel_running : bool, optional
            Unused: no job runs while another is submitted.

        Returns
        -------
        str
            ``"queued"``.
        """
        on_done(function(None, dict(settings), self.budget))
        return "queued"

    def cancel(self, session, kind=None):
        """Nothing to cancel: every job ran when it was submitted.

        Parameters
        ----------
        session : str
            The session.
        kind : str, optional
            The kind of job.
        """

    def queue_position(self, session, kind="run"):
        """Jobs ahead of this session's waiting one: always 0 here.

        Parameters
        ----------
        session : str
            The session.
        kind : str, optional
            The kind of job.

        Returns
        -------
        int
        """
        return 0


def _format(value, unit):
    if isinstance(value, float):
        text = f"{value:.4g}" if abs(value) < 1e5 else f"{value:.3e}"
    else:
        text = str(value)
    return text, ("" if unit == "-" else unit)


def summary_html(outcome: RunOutcome | None) -> str:
    """The key numbers of a run as an HTML grid (a placeholder before the first run).

    Parameters
    ----------
    outcome : RunOutcome or None
        The run on display; None or a failed run gives the placeholder.

    Returns
    -------
    str
        HTML: the settings in one line, then each key number with its unit.
    """
    if outcome is None or not outcome.ok:
        return "<div class='rv-summary rv-summary-empty'>No result yet.</div>"
    cells = []
    for name, (value, unit) in summarize(outcome).items():
        text, unit = _format(value, unit)
        cells.append(f"<div class='rv-item' data-name='{html.escape(name)}'>{html.escape(name)}: "
                     f"<b class='rv-value'>{text}</b> {html.escape(unit)}</div>")
    return (f"<div class='rv-summary'><div class='rv-label' style='font-weight:600;margin-bottom:4px'>"
            f"{html.escape(outcome.label)}</div>"
            "<div style='display:grid;grid-template-columns:repeat(auto-fill,minmax(260px,1fr));gap:2px 18px;"
            "font-size:0.95em'>" + "".join(cells) + "</div></div>")


def pins_table(runs: list[RunOutcome]) -> pd.DataFrame:
    """Key numbers of the runs, one row each, with their settings.

    Parameters
    ----------
    runs : list of RunOutcome
        Successful runs: the one on display first, then the pinned ones.

    Returns
    -------
    pandas.DataFrame
        Columns ``run`` ("now", "pin 1", ...), ``settings`` and the peaks, each named with its
        unit (e.g. ``Peak contact force [kN]``), rounded to 4 decimals.
    """
    rows = []
    for k, run in enumerate(runs):
        numbers = summarize(run)
        row = {"run": "now" if k == 0 else f"pin {k}", "settings": describe_settings(run.settings)}
        for key in ("Peak contact force", "Minimum contact force", "Dynamic factor", "Peak rail acceleration",
                    "Peak sleeper acceleration", "Peak rail–sleeper force", "Peak rail displacement"):
            value, unit = numbers[key]
            row[f"{key} [{unit}]" if unit != "-" else key] = round(value, 4)
        rows.append(row)
    return pd.DataFrame(rows)


class _Fields(dict):
    """The sidebar's fields, each built when first asked for (hidden groups cost nothing)."""

    CLASSES = {"speed_kmh": "rv-speed", "vehicle": "rv-vehicle", "n_vehicles": "rv-n-vehicles", "dt_us": "rv-dt"}

    def __init__(self, controls):
        super().__init__()
        self._controls = controls
        self.large = False

    def __missing__(self, name):
        field = self[name] = Field(self._controls, name, self.CLASSES.get(name))
        if self.large:
            field.set_large(True)
        return field

    def set_large(self, large: bool) -> None:
        """Large fonts in every field, and in those built later (presentation mode)."""
        self.large = large
        for field in self.values():
            field.set_large(large)


#: Shown before the status while a computation is in progress.
BUSY_MARK = ("<span class='rv-busy' title='computing' style='display:inline-block;width:0.7em;height:0.7em;"
             "border-radius:50%;background:#e8a317;margin-right:0.45em'></span>")

#: Larger fonts of the sidebar in presentation mode: Bokeh's widgets read --bokeh-font-size.
PRESENTATION_CSS = ":host { --bokeh-font-size: 16px; font-size: 16px; }"


class SimulationView(pn.viewable.Viewer):
    """Controls, figures, key numbers, comparisons and exports of one session.

    Parameters
    ----------
    pool : RunPool or LocalPool, optional
        Where the runs are computed; default the server's (:func:`railviz.app.pool.get_pool`).
    **params
        Values of the view's parameters (``controls`` default: new :class:`SimulationControls`).
    """

    controls = param.ClassSelector(class_=SimulationControls, doc="The session's controls.")
    x_axis = param.Selector(default="time", objects=X_AXES, label="Time histories against",
                            doc="Draw the time histories against time, or against the position of the "
                                "first wheel so that runs at different speeds line up along the track.")
    presentation = param.Boolean(default=False, label="Presentation mode (large fonts)",
                                 doc="Larger fonts and taller figures for a projector.")
    legends = param.Boolean(default=True, label="Legends", doc="Show the legends beside the figures.")
    scenario = param.Selector(default=NO_SCENARIO, objects=[NO_SCENARIO, *scenario_names()],
                              label="Teaching scenario",
                              doc="Sets the controls for a classic case and says what to look at.")
    shown = param.ClassSelector(class_=RunOutcome, default=None, allow_None=True,
                                doc="The successful run on display.")
    pins = param.List(default=[], item_type=RunOutcome, doc="Pinned runs, overlaid dashed (at most 6).")
    error = param.String(default="", doc="Message of the last failed run ('' if it succeeded).")
    busy = param.Boolean(default=False, doc="True while a computation is in progress.")
    status = param.String(default="Starting…",
                          doc="The status line: what is being computed, or how long the last run took.")
    runs = param.Integer(default=0, doc="Number of results delivered to the page.")

    def __init__(self, pool=None, **params):
        params.setdefault("controls", SimulationControls())
        super().__init__(**params)
        if pool is None:
            from railviz.app.pool import get_pool

            pool = get_pool()
        self.pool = pool
        self.session = uuid.uuid4().hex
        self._generation = 0
        self._cached_generation = -1  # the request answered from the pool's cache
        self._applying = False
        self._lock = threading.Lock()
        self._doc = pn.state.curdoc if (pn.state.curdoc and pn.state.curdoc.session_context) else None
        self._data = None
        self._table_shown = False  # the pins table is filled once its tab is built
        self.figures = FigureSet(_plot_pane)
        self.sweep = SweepView(self.controls, pool, self.session, self.schedule)
        self.receptance = ReceptanceView(self.controls, pool, self.session, self.schedule)
        self.controls.param.watch(self._on_controls, SIMULATION_PARAMETERS)
        if self._doc is not None:
            self._doc.on_change(self._on_document_change)
        self.param.watch(self._redraw, ["x_axis", "presentation", "legends", "pins"])
        self._build_widgets()

    # -- threads and the event loop --------------------------------------------------------------
    def schedule(self, fn, *args):
        """Run ``fn(*args)`` on the page's event loop (at once without a server).

        Safe to call from any thread; nothing happens if the session has closed.

        Parameters
        ----------
        fn : callable
            What to run.
        *args
            Its arguments.
        """
        if self._doc is None:
            fn(*args)
            return
        try:
            self._doc.add_next_tick_callback(partial(fn, *args))
        except Exception:  # noqa: BLE001 - the session was closed meanwhile
            pass

    def _on_document_change(self, event) -> None:
        """A slider let go (or stepped by a key) in the browser: take its value at once.

        Panel hands a widget's new value to Python some 50 ms after the browser sent it (to
        merge quick successive changes); the document has it at once. The same value arriving
        later through the widget then changes nothing.
        """
        if not isinstance(event, ModelChangedEvent) or event.attr != "value_throttled":
            return
        name = slider_parameter(getattr(event.model, "css_classes", None))
        if name is not None and name in self._fields and event.new is not None:
            self.schedule(self._fields[name].submit, event.new)

    # -- computation -----------------------------------------------------------------------------
    def _on_controls(self, *events):
        if self._applying:
            return  # a scenario sets many controls: one run at the end
        if {e.name for e in events} <= unused_parameters(self.controls.settings()):
            return  # e.g. the joint depth while the defect is a wheel flat: nothing to run
        self.request()

    def request(self):
        """Ask for a run with the current controls; a newer request supersedes this one."""
        with self._lock:
            self._generation += 1
            generation = self._generation
        settings = self.controls.settings()
        self.param.update(busy=True, status="Computing…")  # one redraw of the status line
        state = self.pool.submit(self.session, "run", settings, partial(self._delivered, generation))
        if state == "cached":
            self._cached_generation = generation
        if state == "queued" and self.busy:
            ahead = self.pool.queue_position(self.session)
            if ahead:
                self.status = f"Waiting for a free worker ({ahead} run{'s' * (ahead > 1)} ahead)…"

    def _delivered(self, generation, outcome):
        """Pool thread: prepare the plot series, then hand over to the event loop."""
        if outcome is None or generation != self._generation:
            return  # superseded: the newer request's result will come
        data = None
        if outcome.ok:
            try:
                data = figure_data(outcome, self.pins, X_AXES[self.x_axis])
            except Exception as exc:  # noqa: BLE001 - keep the page alive
                log.exception("plotting failed")
                outcome = RunOutcome(settings=outcome.settings, error=f"Plotting failed ({type(exc).__name__}).",
                                     label=outcome.label)
        self.schedule(self._apply, generation, outcome, data)

    def _apply(self, generation, outcome, data):
        """Event loop: show a result, unless a newer request superseded it."""
        if generation != self._generation:
            return
        start = time.perf_counter()
        # Freezing the document saves work when figures are replaced, costs some when not.
        rebuild = outcome.ok and not self.figures.fits(data, self.style)
        with pn.io.hold(self._doc, freeze=rebuild):
            if outcome.ok:
                self.shown = outcome
                self._data = data
                self.figures.show(data, self.style)
                self._summary.object = summary_html(outcome)
                self._update_table()
                for download in self._downloads:
                    download.disabled = False
                self._csv_download.filename = export.file_stem(outcome.settings) + ".csv"
                notes = outcome.notes
                self._resolution.object = "".join(f"<div class='rv-resolution-text'>{html.escape(n)}</div>"
                                                  for n in notes)
                self._resolution.visible = bool(notes)
                self.error = ""
                solver = summarize(outcome)["Solver run time"][0]
                drawing = f"drawing {time.perf_counter() - start:.2f} s on the server"
                status = (f"Shown from the server's finished runs; {drawing}." if generation == self._cached_generation
                          else f"Updated: solver {solver:.2f} s, {drawing}.")
            else:
                self.error = outcome.error or "Unknown error"
                status = ("Last change failed; the plots show the last valid run." if self.shown
                          else "No valid run yet.")
            self._error.object = html.escape(self.error)
            self._error.visible = bool(self.error)
            self._dt_note.object = self._dt_text()
            self.runs += 1
            self.param.update(status=status, busy=False)  # one redraw of the status line

    @property
    def style(self) -> Style:
        return Style(presentation=self.presentation, legends=self.legends)

    def _redraw(self, *events):
        if self.shown is None:
            return
        self._data = figure_data(self.shown, self.pins, X_AXES[self.x_axis])
        with pn.io.hold(self._doc, freeze=not self.figures.fits(self._data, self.style)):
            self.figures.show(self._data, self.style)
            self._update_table()
            self._pin_note.object = self._pins_text()

    # -- pins and scenarios ----------------------------------------------------------------------
    def pin(self):
        """Pin the run on display; it stays overlaid (dashed) as the controls change."""
        if self.shown is None:
            return
        pins = [p for p in self.pins if p.settings != self.shown.settings]
        self.pins = ([self.shown] + pins)[:MAX_PINS]

    def clear_pins(self):
        """Remove every pinned run."""
        self.pins = []

    def _update_table(self) -> None:
        # Only once the tab that shows it is built: a table nobody sees costs each run.
        if self._table_shown and self.shown is not None:
            self._table.object = pins_table([self.shown, *self.pins])

    def _pins_text(self) -> str:
        if not self.pins:
            return "No pinned runs. **Pin this run** keeps the run on display for comparison."
        return f"{len(self.pins)} pinned run{'s' * (len(self.pins) > 1)} (at most {MAX_PINS}); the table compares them."

    @param.depends("scenario", watch=True)
    def _on_scenario(self):
        scenario = SCENARIOS.get(self.scenario)
        if scenario is None:
            return
        self.apply_scenario(scenario.name)
        self.scenario = NO_SCENARIO  # the menu is ready for the next choice; the note stays

    def apply_scenario(self, name: str):
        """Set the controls to a scenario; a comparison scenario also runs and pins its partner.

        Parameters
        ----------
        name : str
            A name of :data:`railviz.app.scenarios.SCENARIOS`.

        Raises
        ------
        KeyError
            If there is no scenario of that name.
        """
        scenario = SCENARIOS[name]
        track = scenario.settings.get("track", SimulationControls.param.track.default)
        values = {**SimulationControls(track=track).settings(), **scenario.settings}
        self._applying = True
        try:
            self.controls.track = values.pop("track")
            self.controls.param.update(**values)
        finally:
            self._applying = False
        self.controls.notice = scenario.explanation
        self.pins = []
        if scenario.compare_with:
            other = dict(self.controls.settings(), **scenario.compare_with)
            other.update(_track_values(other["track"]))
            self.pool.submit(self.session, "pin", other, lambda outcome: self.schedule(self._pinned, outcome))
        self.request()

    def _pinned(self, outcome):
        if outcome is not None and outcome.ok:
            self.pins = [outcome, *self.pins][:MAX_PINS]

    # -- downloads -------------------------------------------------------------------------------
    async def _csv(self):
        """Every step of the run on display: its Result, or the worker's (which kept it).

        A coroutine, so that the page's server goes on serving every visitor while a worker
        writes (or repeats) the run; if it cannot, the status line says so.
        """
        if self.shown is None:
            return io.StringIO("")
        if self.shown.result is not None:
            return io.StringIO(self.shown.result.to_dataframe().to_csv(index=False))
        loop = asyncio.get_running_loop()
        answer = loop.create_future()

        def got(text):  # called from a pool thread
            loop.call_soon_threadsafe(lambda: answer.done() or answer.set_result(text))

        self.pool.submit(self.session, "csv", self.shown.settings, got, function=worker.csv_job, cancel_running=False)
        try:
            text = await asyncio.wait_for(answer, self.pool.budget.max_seconds + 10.0)
        except asyncio.TimeoutError:
            text = None
        if not isinstance(text, str) or not text:
            self.status = "The CSV could not be made (the run was cancelled or took too long); try again."
            return io.StringIO("")
        return io.StringIO(text)

    def caption(self) -> str:
        """The settings of the run on display (and of the pins), for figure captions."""
        if self.shown is None:
            return ""
        lines = ["railviz: " + describe_settings(self.shown.settings)
                 + f", dt {self.shown.settings['dt_us']:g} µs, {self.shown.settings['n_modes']} modes"]
        lines += [f"pin {k}: {describe_settings(p.settings)}" for k, p in enumerate(self.pins, 1)]
        return "\n".join(lines)

    def _png(self):
        if self._data is None:
            return io.BytesIO(b"")
        return io.BytesIO(png_of(self._data, self.caption()))

    def _text_file(self, make):
        if self.shown is None:
            return io.StringIO("")
        return io.StringIO(make(self.shown.settings))

    def _dt_text(self):
        limit = self.controls.max_time_step_us()
        return "" if limit is None else f"Largest time step for this train and track: {limit:.0f} µs."

    def load_pane_styles(self) -> None:
        """Have the browser take the style sheets that Panel sends with a pane's first update
        now (call it once the page has loaded), not at the visitor's first change.

        Panel builds a page's panes with a shorter list of design style sheets than it sends
        with their first update. Receiving the longer list, the browser loads those sheets and
        lays out the whole page again: some 0.2-0.4 s that made the first change after a page
        opened twice as slow as the next ones. Updating the panes a change updates, once, at
        load moves that cost to where nobody waits for an answer.
        """
        with pn.io.hold(self._doc):
            for pane in (self._status, self._summary, self._error, self._notice, self._resolution, self._dt_note):
                pane.param.trigger("object")

    def close(self):
        """Stop this session's jobs (called when the browser session ends)."""
        with self._lock:
            self._generation += 1
        self.pool.cancel(self.session)

    # -- layout ----------------------------------------------------------------------------------
    def _build_widgets(self):
        self._fields = _Fields(self.controls)
        self._summary = pn.pane.HTML(summary_html(None), sizing_mode="stretch_width", css_classes=["rv-summary-pane"])
        self._error = pn.pane.Alert("", alert_type="danger", visible=False, css_classes=["rv-error"],
                                    sizing_mode="stretch_width")
        self._notice = pn.pane.Alert("", alert_type="info", visible=False, css_classes=["rv-notice"],
                                     sizing_mode="stretch_width")
        self._resolution = pn.pane.Alert("", alert_type="warning", visible=False, css_classes=["rv-resolution"],
                                         sizing_mode="stretch_width")
        self._status = pn.pane.HTML("", css_classes=["rv-status"], sizing_mode="stretch_width",
                                    styles={"font-size": "0.85em"})
        self._csv_download = pn.widgets.FileDownload(callback=self._csv, filename="railviz_result.csv",
                                                     label="Results (CSV)", **PRIMARY, disabled=True,
                                                     css_classes=["rv-download"])
        self._png_download = pn.widgets.FileDownload(callback=self._png, filename="railviz_figures.png",
                                                     label="Figures (PNG)", disabled=True, css_classes=["rv-png"])
        self._toml_download = pn.widgets.FileDownload(
            callback=partial(self._text_file, export.study_toml), filename="railviz_case.toml",
            label="Study (TOML)", disabled=True, css_classes=["rv-toml"])
        self._py_download = pn.widgets.FileDownload(
            callback=partial(self._text_file, export.python_script), filename="railviz_case.py",
            label="Python script", disabled=True, css_classes=["rv-python"])
        self._downloads = [self._csv_download, self._png_download, self._toml_download, self._py_download]
        self._dt_note = pn.pane.Markdown("", styles={"font-size": "0.85em"}, margin=(0, 10))
        self._table = pn.pane.DataFrame(None, index=False, sizing_mode="stretch_width", css_classes=["rv-pins-table"])
        self._pin_note = pn.pane.Markdown(self._pins_text())
        self.controls.param.watch(self._show_notice, "notice")
        self._show_busy()

    def _show_notice(self, event):
        self._notice.object = html.escape(event.new)
        self._notice.visible = bool(event.new)

    @param.depends("busy", "status", watch=True)
    def _show_busy(self):
        # The busy mark is text in the status pane, not a spinner widget: a change of a
        # widget's CSS classes makes the browser lay out the whole page again (every figure),
        # a change of a pane's text does not; and a still mark costs no redrawing meanwhile.
        mark = BUSY_MARK if self.busy else ""
        self._status.object = (f"<div class='rv-status-text' data-busy='{int(self.busy)}'>"
                               f"{mark}{html.escape(self.status)}</div>")

    def _group(self, names, shown=True, **kw):
        """A column of fields, built the first time it is shown."""
        column = pn.Column(margin=0, sizing_mode="stretch_width", visible=shown, **kw)

        def fill(*_):
            if column.visible and not column.objects:
                column.objects = [self._fields[n] for n in names]

        fill()
        column.param.watch(fill, "visible")
        return column

    def _advanced_card(self, budget):
        card = pn.Card(title="Advanced", collapsed=True, sizing_mode="stretch_width", css_classes=["rv-advanced"])

        def fill(*_):  # built when first opened
            if not card.collapsed and not card.objects:
                card.objects = [self._fields["dt_us"], self._dt_note, self._fields["n_modes"],
                                self._fields["rail_model"], self._fields["filter_Hz"], self._fields["initial"],
                                pn.pane.Markdown(budget.describe(), styles={"font-size": "0.85em"},
                                                 css_classes=["rv-budget"])]

        card.param.watch(fill, "collapsed")
        return card

    def controls_panel(self):
        """The sidebar: scenario menu and every control, grouped."""
        f = self._fields
        c = self.controls
        reset = button("Reset to preset", sizing_mode="stretch_width",
                       description="Put back the track preset's fastener, ground, mode and joint values.")
        reset.on_click(lambda event: c.reset())
        random_part = self._group(["spectrum_class"], c.spectrum != NO_IRREGULARITY)
        seed = self._group(["seed"], c.spectrum != NO_IRREGULARITY or c.roughness != OFF)
        roughness = self._group(["roughness_level_dB", "roughness_shortest_mm"], c.roughness != OFF)
        corrugation = self._group(["corrugation_wavelength_mm", "corrugation_depth_um"], c.corrugation != OFF)
        stretch = self._group(["corrugation_length_m", "corrugation_position_m"], c.corrugation == "isolated")
        joint = self._group(["joint_depth_mm", "joint_length_m", "joint_position_m"], c.defect == "dipped joint")
        flat = self._group(["flat_depth_mm", "flat_length_mm", "flat_wheel"], c.defect == "wheel flat")

        def visibility(*_):
            joint.visible = c.defect == "dipped joint"
            flat.visible = c.defect == "wheel flat"
            random_part.visible = c.spectrum != NO_IRREGULARITY
            seed.visible = c.spectrum != NO_IRREGULARITY or c.roughness != OFF
            roughness.visible = c.roughness != OFF
            corrugation.visible = c.corrugation != OFF
            stretch.visible = c.corrugation == "isolated"

        c.param.watch(visibility, ["defect", "spectrum", "roughness", "corrugation"])
        budget = getattr(self.pool, "budget", DEFAULT_BUDGET)
        self._sidebar = pn.Column(
            self._status,
            pn.widgets.Select.from_param(self.param.scenario, sizing_mode="stretch_width", css_classes=["rv-scenario"]),
            "#### Vehicle and track",
            f["vehicle"], f["n_vehicles"], f["track"], f["speed_kmh"],
            "#### Fastener and ground",
            f["rail_pad_stiffness_MN_m"], f["rail_pad_damping_kNs_m"],
            f["subgrade_stiffness_MN_m"], f["subgrade_damping_kNs_m"], reset,
            "#### Track condition",
            f["spectrum"], random_part, seed,
            f["roughness"], roughness, f["corrugation"], corrugation, stretch,
            f["defect"], joint, flat,
            self._advanced_card(budget),
            "#### Display",
            pn.widgets.RadioButtonGroup.from_param(self.param.x_axis, sizing_mode="stretch_width"),
            pn.widgets.Checkbox.from_param(self.param.presentation, css_classes=["rv-presentation"]),
            pn.widgets.Checkbox.from_param(self.param.legends),
            sizing_mode="stretch_width", css_classes=["rv-sidebar"],
            stylesheets=[PRESENTATION_CSS] if self.presentation else [],
        )
        return self._sidebar

    @param.depends("presentation", watch=True)
    def _sidebar_fonts(self):
        sidebar = getattr(self, "_sidebar", None)
        with pn.io.hold(self._doc):
            self._fields.set_large(self.presentation)
            if sidebar is not None:
                sidebar.stylesheets = [PRESENTATION_CSS] if self.presentation else []

    def show_cached(self) -> bool:
        """Show the pool's finished run of the current settings at once, if it has one (the
        first page then arrives with its plots); False if it has none.

        Call it before :meth:`results_panel`: figures drawn ahead for this run
        (:func:`prepare_figures`) are then taken as they are.
        """
        cached = getattr(self.pool, "cached", None)
        outcome = cached(self.controls.settings()) if cached is not None else None
        if outcome is None:
            return False
        if not self.pins and self.x_axis == "time" and self.style == Style():
            self.figures = _take_figures(outcome) or self.figures
        with self._lock:
            self._generation += 1
            generation = self._cached_generation = self._generation
        self._apply(generation, outcome, figure_data(outcome, self.pins, X_AXES[self.x_axis]))
        return True

    def results_panel(self):
        """The main area: messages, key numbers, figures (a responsive grid) and downloads."""
        grid = pn.FlexBox(*self.figures.panes.values(), flex_wrap="wrap", sizing_mode="stretch_width",
                          css_classes=["rv-plots"])
        return pn.Column(
            self._error, self._notice, self._resolution, self._summary,
            pn.FlexBox(*self._pin_buttons(), *self._downloads, flex_wrap="wrap", sizing_mode="stretch_width"),
            grid, sizing_mode="stretch_width")

    def _pin_buttons(self):
        pin = button("Pin this run", primary=True, css_classes=["rv-pin"],
                     description="Keep the run on display, overlaid dashed, to compare with the next ones.")
        pin.on_click(lambda e: self.pin())
        clear = button("Clear pins", css_classes=["rv-clear-pins"])
        clear.on_click(lambda e: self.clear_pins())
        return pin, clear

    def compare_panel(self):
        """Pinned runs (table of key numbers) and the sweep."""
        self._table_shown = True
        self._update_table()
        return pn.Column(
            "### Pinned runs",
            self._pin_note, pn.Row(*self._pin_buttons()), self._table,
            self.sweep, sizing_mode="stretch_width")

    def __panel__(self):
        return pn.Row(pn.Column(self.controls_panel(), width=340), self.results_panel(),
                      sizing_mode="stretch_width")


def _plot_pane(name: str) -> pn.pane.Bokeh:
    return pn.pane.Bokeh(None, sizing_mode="stretch_width", min_width=360, css_classes=["rv-plot", f"rv-plot-{name}"],
                         styles={"flex": "1 1 560px"})


# Figures drawn ahead for the next page: building seven Bokeh figures is a good part of what a
# new page costs the server, and it can be done before the visitor asks, off the page's path.
_SPARE: dict = {}  # settings key -> FigureSet with that run drawn, default style, no pins
_SPARE_LOCK = threading.Lock()


def _key(settings: dict) -> tuple:
    return tuple(sorted(settings.items()))


def prepare_figures(outcome: RunOutcome) -> None:
    """Draw a run into new figures kept for the next page that opens on its settings.

    Building the figures is a good part of what a new page costs the server; done ahead, off
    the page's path, the page only takes them (see :meth:`SimulationView.show_cached`). One
    set is kept: figures for other settings are dropped. Nothing is drawn if figures for
    these settings are already waiting.

    Parameters
    ----------
    outcome : RunOutcome
        A successful run (full or compact), drawn in the default style with no pinned runs.
    """
    with _SPARE_LOCK:
        if _key(outcome.settings) in _SPARE:
            return
    figures = FigureSet(_plot_pane)
    figures.show(figure_data(outcome), Style())
    with _SPARE_LOCK:
        _SPARE.clear()  # one page ahead is enough
        _SPARE[_key(outcome.settings)] = figures


def _take_figures(outcome: RunOutcome) -> FigureSet | None:
    with _SPARE_LOCK:
        return _SPARE.pop(_key(outcome.settings), None)


def _track_values(track: str) -> dict:
    from railviz.app.state import _preset_display_values

    return _preset_display_values(track)
