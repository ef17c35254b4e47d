"""Track receptance tab: the frequency-domain view of the track on display.

Magnitude and phase of the point receptance (:func:`railviz.receptance`) on log axes, Euler
and Timoshenko rails overlaid, the named resonances (:func:`railviz.resonances`) as labelled
lines, and the decay rate by one-third-octave band (:func:`railviz.decay_rate`). It is
computed in the server's worker pool (kind ``"receptance"``) when the tab is open and the
track controls change.
"""

from __future__ import annotations

import html

import numpy as np
import panel as pn
import param

from railviz.app import worker
from railviz.app.state import TRACK_PARAMETERS, Quantity
from railviz.app.widgets import button

__all__ = ["ReceptanceView", "TRACK_CONTROLS"]

#: Controls that change the track (a change while the tab is open recomputes it).
TRACK_CONTROLS = ["track", "n_modes", "n_vehicles", *TRACK_PARAMETERS]
COLORS = {"euler": "#1f77b4", "timoshenko": "#d62728"}
NAMES = {"euler": "Euler rail", "timoshenko": "Timoshenko rail"}


class ReceptanceView(pn.viewable.Viewer):
    """Receptance, resonances and decay rate of the session's track.

    Computed in the worker pool while the tab is on display (:attr:`active`), again when a
    track control or one of the tab's own changes.

    Parameters
    ----------
    controls : SimulationControls
        The session's controls; their track (with its fastener and ground values) is shown.
    pool : RunPool or LocalPool
        Where the receptance is computed (:func:`railviz.app.worker.receptance_job`).
    session : str
        The session's id in the pool (its own queue for the receptance).
    schedule : callable
        ``schedule(function, *args)`` runs ``function`` on the page's event loop (results come
        back on a pool thread).
    **params
        Values of the tab's parameters.
    """

    position = param.Selector(default="midspan", objects={"mid-span (between sleepers)": "midspan",
                                                          "over a sleeper": "sleeper"},
                              label="Force and response at", doc="Where the harmonic force acts on the rail.")
    fmin_Hz = Quantity(default=20.0, bounds=(1.0, 1000.0), label="From", unit="Hz", doc="Lowest frequency.")
    fmax_Hz = Quantity(default=3000.0, bounds=(100.0, 10_000.0), label="To", unit="Hz", doc="Highest frequency.")
    points = param.Integer(default=200, bounds=(20, 1000), label="Frequencies",
                           doc="How many frequencies, log-spaced.")
    active = param.Boolean(default=False, doc="True while the tab is on display.")
    message = param.String(default="", doc="The line above the figures: the resonances, or why nothing is shown.")

    def __init__(self, controls, pool, session: str, schedule, **params):
        super().__init__(**params)
        self.controls = controls
        self._pool = pool
        self._session = session
        self._schedule = schedule
        self._stale = True
        self.data = None
        self._figures = None  # ReceptanceFigures on display
        self._panes = {k: pn.pane.Bokeh(None, sizing_mode="stretch_width", css_classes=[f"rv-receptance-{k}"],
                                        styles={"flex": "1 1 560px"}) for k in ("magnitude", "phase", "decay")}
        self._text = pn.pane.HTML("", css_classes=["rv-receptance-message"], sizing_mode="stretch_width")
        self._button = button("Compute", primary=True, css_classes=["rv-receptance-run"])
        self._button.on_click(lambda e: self.refresh())
        controls.param.watch(self._track_changed, TRACK_CONTROLS)
        self.param.watch(self._track_changed, ["position", "fmin_Hz", "fmax_Hz", "points"])

    def _track_changed(self, *events):
        self._stale = True
        if self.active:
            self.refresh()

    @param.depends("active", watch=True)
    def _on_active(self):
        if self.active and self._stale:
            self.refresh()

    def refresh(self):
        """Compute the receptance of the track on display (in the worker pool)."""
        if self.fmin_Hz >= self.fmax_Hz:
            self._say("'From' must be below 'To'.", error=True)
            return
        self._stale = False
        settings = dict(self.controls.settings(), position=self.position, fmin_Hz=self.fmin_Hz,
                        fmax_Hz=self.fmax_Hz, points=self.points)
        self._say(f"Computing the receptance of {self.controls.track} ({self.points} frequencies)…")
        self._pool.submit(self._session, "receptance", settings,
                          lambda value: self._schedule(self._show, value), function=worker.receptance_job)

    def _say(self, text, error=False):
        self.message = text
        color = "#b00020" if error else "inherit"
        self._text.object = f"<div class='rv-receptance-text' style='color:{color}'>{html.escape(text)}</div>"

    def _show(self, value):
        if value is None:
            return  # superseded by a newer request
        if isinstance(value, str):
            self._say(value, error=True)
            return
        if hasattr(value, "error"):  # refused before it ran (a RunOutcome with the reason)
            self._say(value.error or "Not computed.", error=True)
            return
        self.data = value
        doc = pn.state.curdoc if (pn.state.curdoc and pn.state.curdoc.session_context) else None
        shape = _shape(value)
        if self._figures is not None and self._figures.shape == shape:
            with pn.io.hold(doc):  # the same curves and lines: new data into the figures on display
                self._figures.update(value)
        else:
            with pn.io.hold(doc, freeze=True):
                self._figures = ReceptanceFigures(value)
                for key, fig in self._figures.figures.items():
                    self._panes[key].object = fig
        res = value["resonances"]["euler"]
        pp = value["resonances"]["timoshenko"].get("pinned_pinned")
        self._say(f"Track {value['track']}: " + "; ".join(
            f"{_label(k)} {v:.0f} Hz" for k, v in res.items()) +
            (f" (Timoshenko rail: pinned–pinned {pp:.0f} Hz)." if pp else "."))

    def __panel__(self):
        return pn.Column(
            "### Track receptance",
            pn.pane.Markdown(
                "How much the rail moves per unit harmonic force [m/N], against frequency, for the track "
                "on display (fastener and ground values included). Peaks are the track's resonances: the "
                "whole track bouncing on the ballast and ground, the rail bouncing on its pads, and the "
                "pinned–pinned mode, where the rail bends between sleepers as if pinned at each (highest "
                "between sleepers). The Timoshenko rail (shear and rotary inertia) lowers the high "
                "resonances. The decay rate says how fast vibration dies out along the rail."),
            pn.Row(pn.widgets.Select.from_param(self.param.position, width=240),
                   pn.widgets.FloatInput.from_param(self.param.fmin_Hz, width=110),
                   pn.widgets.FloatInput.from_param(self.param.fmax_Hz, width=110),
                   pn.widgets.IntInput.from_param(self.param.points, width=110), self._button),
            self._text,
            pn.FlexBox(*self._panes.values(), flex_wrap="wrap", sizing_mode="stretch_width"),
            sizing_mode="stretch_width")


def _label(key: str) -> str:
    from railviz.frequency_response import RESONANCE_LABELS

    return RESONANCE_LABELS.get(key, key)


def _shape(value: dict) -> tuple:
    """What the figures of a result hold: its curves and named resonances."""
    return tuple(value["curves"]), tuple((m, tuple(r)) for m, r in value["resonances"].items())


class ReceptanceFigures:
    """Bokeh figures of a :func:`railviz.app.worker.receptance_job` result, updated in place.

    :meth:`update` takes another result of the same :attr:`shape` (new data, no new figure).

    Parameters
    ----------
    value : dict
        A receptance result: ``frequency`` [Hz], per rail model the receptance magnitude [m/N]
        and phase [°] and the named resonances [Hz], and the decay rate by band [dB/m].
    """

    def __init__(self, value: dict):
        self.shape = _shape(value)
        self.figures = {}
        self._curves = []  # (key, model, data source)
        self._lines = []  # (model, resonance name, span, label or None)
        self._build_receptance(value)
        self._build_decay(value)
        self.update(value)

    def _build_receptance(self, value):
        from bokeh.models import ColumnDataSource, HoverTool, Label, Span
        from bokeh.plotting import figure

        for key, title, ylabel, ytype in (("magnitude", "Point receptance, magnitude", "Receptance [m/N]", "log"),
                                          ("phase", "Point receptance, phase", "Phase [°]", "linear")):
            p = figure(title=title, height=320, sizing_mode="stretch_width", x_axis_type="log", y_axis_type=ytype,
                       x_axis_label="Frequency [Hz]", y_axis_label=ylabel, tools="pan,wheel_zoom,box_zoom,reset")
            renderers = []
            for model in value["curves"]:
                source = ColumnDataSource({"x": [], "y": []})
                renderers.append(p.line("x", "y", source=source, color=COLORS[model], line_width=1.6,
                                        legend_label=NAMES[model], name=NAMES[model]))
                self._curves.append((key, model, source))
            for model, res in value["resonances"].items():
                for name in res:
                    if model == "timoshenko" and name != "pinned_pinned":
                        continue  # the same for both rails
                    span = Span(location=1.0, dimension="height", line_dash="dashed", line_alpha=0.6,
                                line_color=COLORS[model] if name == "pinned_pinned" else "gray")
                    p.add_layout(span)
                    label = None
                    if key == "magnitude":
                        label = Label(x=1.0, y=5, x_units="data", y_units="screen", angle=np.pi / 2,
                                      text=_label(name).split(" (")[0], text_font_size="8pt", text_color="dimgray")
                        p.add_layout(label)
                    self._lines.append((model, name, span, label))
            p.add_tools(HoverTool(renderers=renderers, mode="vline",
                                  tooltips=[("rail", "$name"), ("frequency [Hz]", "@x{0.0}"), (ylabel, "@y")]))
            p.legend.location = "bottom_left"
            p.legend.click_policy = "mute"
            self.figures[key] = p

    def _build_decay(self, value):
        from bokeh.models import ColumnDataSource, HoverTool, Span
        from bokeh.plotting import figure

        p = figure(title="Track decay rate by one-third-octave band (Euler rail)", height=320,
                   sizing_mode="stretch_width", x_axis_type="log", x_axis_label="Band centre [Hz]",
                   y_axis_label="Decay rate [dB/m]", tools="pan,wheel_zoom,box_zoom,reset")
        self._decay = ColumnDataSource({"x": [], "y": []})
        p.line("x", "y", source=self._decay, color=COLORS["euler"], line_width=1.6)
        p.scatter("x", "y", source=self._decay, color=COLORS["euler"], size=6)
        self._lower = Span(location=0.0, dimension="width", line_dash="dotted", line_color="gray")
        p.add_layout(self._lower)
        p.add_tools(HoverTool(tooltips=[("band [Hz]", "@x{0}"), ("decay rate [dB/m]", "@y{0.00}")]))
        self.figures["decay"] = p

    def update(self, value: dict) -> None:
        """Show another result of the same shape (new data, the same figures).

        Parameters
        ----------
        value : dict
            A receptance result with the same rail models and named resonances as the one the
            figures were built for (:attr:`shape`).
        """
        f = value["frequency"]
        for key, model, source in self._curves:
            magnitude, phase = value["curves"][model]
            source.data = {"x": f, "y": magnitude if key == "magnitude" else phase}
        for model, name, span, label in self._lines:
            span.location = value["resonances"][model][name]
            if label is not None:
                label.x = value["resonances"][model][name]
        centres, rate, lower = value["decay"]
        self._decay.data = {"x": np.asarray(centres), "y": np.asarray(rate)}
        self._lower.location = float(lower)


def figures_of(value: dict) -> dict:
    """Bokeh figures of a :func:`railviz.app.worker.receptance_job` result.

    Parameters
    ----------
    value : dict
        The receptance result (see :class:`ReceptanceFigures`).

    Returns
    -------
    dict of str to bokeh.plotting.figure
        ``"magnitude"``, ``"phase"`` and ``"decay"``.
    """
    return ReceptanceFigures(value).figures
