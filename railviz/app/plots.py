"""The dashboard's figures: data of a run (and pinned runs) as series, drawn with Bokeh.

:func:`run_series` reduces one run's Result to its plot-ready curves (:class:`RunSeries`, in
the worker process that ran it); :func:`figure_data` arranges the curves of the run on display
and the pinned runs into the figures' series (numpy, no drawing), easy to test.
:class:`FigureSet` shows them in Bokeh figures the app builds itself: a new run with the same
series (same names) goes into the figures' own ``ColumnDataSource`` objects, so the browser
keeps its figures and receives only new data; a change of the series (another train length, a
pinned run, the x-axis) or of the style (presentation mode, legends) builds new figures and
replaces the panes' objects. (HoloViews streams, a ``DynamicMap`` with a ``Pipe`` per figure,
do the same but cost the server about 0.3 s of CPU per run for the seven figures, against 2 ms
here: see docs/dashboard.md.) Long histories are reduced to about ``2 * MAX_BUCKETS`` points at
most by keeping each bucket's minimum and maximum, so peaks survive the reduction; the CSV
download has every step.
"""

from __future__ import annotations

import io
import weakref
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from railviz.app.state import RunOutcome
from railviz.units import KN, MM

MAX_BUCKETS = 500
CURRENT = "#1f77b4"
SLEEPER = "#d62728"
PIN_COLORS = ("#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")
WHEEL_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2",
                "#bcbd22", "#7f7f7f")
MAX_PINS = 6


@dataclass(frozen=True)
class Axis:
    """A quantity on an axis: column name, label and unit.

    Attributes
    ----------
    name : str
        Name of the data column (and of the x-axis in a figure's data source).
    label : str
        The quantity's name for people, e.g. ``"Rail acceleration"``.
    unit : str
        Its display unit, e.g. ``"m/s²"``.
    """

    name: str
    label: str
    unit: str


TIME = Axis("time", label="Time", unit="s")
POSITION = Axis("position", label="Position along the track", unit="m")
FRONT = Axis("front", label="Position of the first wheel", unit="m")
FREQUENCY = Axis("frequency", label="Frequency", unit="Hz")
VALUES = {
    "rail_acceleration": Axis("rail_acceleration", label="Rail acceleration", unit="m/s²"),
    "sleeper_acceleration": Axis("sleeper_acceleration", label="Sleeper acceleration", unit="m/s²"),
    "contact_force": Axis("contact_force", label="Contact force", unit="kN"),
    "rail_sleeper_force": Axis("rail_sleeper_force", label="Rail–sleeper force", unit="kN"),
    "rail_displacement": Axis("rail_displacement", label="Rail displacement (down +)", unit="mm"),
    "irregularity": Axis("irregularity", label="Irregularity (down +)", unit="mm"),
    "spectra": Axis("psd", label="Acceleration PSD", unit="(m/s²)²/Hz"),
}
PLOT_NAMES = tuple(VALUES)
TITLES = {
    "rail_acceleration": "Rail acceleration at mid-track",
    "sleeper_acceleration": "Sleeper acceleration (central sleeper)",
    "contact_force": "Wheel–rail contact forces (dotted: static load)",
    "rail_sleeper_force": "Rail–sleeper force (central sleeper)",
    "rail_displacement": "Rail displacement at mid-track",
    "irregularity": "Irregularity profile",
    "spectra": "Spectra of the accelerations",
}
X_AXES = {"time": "time", "position of the first wheel": "position"}


@dataclass
class Series:
    """One curve: its name (legend and hover), points and style.

    Attributes
    ----------
    name : str
        The curve's name in the legend and the hover, e.g. ``"wheel 3"``.
    x, y : numpy.ndarray
        Its points, in the units of the figure's axes.
    color : str
        Line colour (CSS).
    dash : str
        ``"solid"`` (the run on display) or ``"dashed"`` (a pinned run).
    width : float
        Line width [px].
    """

    name: str
    x: np.ndarray
    y: np.ndarray
    color: str = CURRENT
    dash: str = "solid"
    width: float = 1.4


@dataclass
class FigureData:
    """The curves of one figure, horizontal reference lines and axis dimensions.

    Attributes
    ----------
    series : list of Series
        The curves.
    hlines : list of (float, str)
        Horizontal reference lines: value in the y-axis's unit and what it is (the static
        wheel loads [kN]).
    xdim : Axis
        The x-axis (time, position or frequency).
    log : bool
        Both axes logarithmic (the spectra).
    key : tuple or None
        What the curves depend on, if known.
    """

    series: list = field(default_factory=list)
    hlines: list = field(default_factory=list)  # [(value, label)]
    xdim: Axis = TIME
    log: bool = False
    #: What the curves depend on, if known: a figure whose key equals the one on display is left
    #: as it is (nothing sent, nothing redrawn).
    key: tuple | None = None

    def signature(self) -> tuple:
        return (self.xdim.name, self.log, tuple(s.name for s in self.series), len(self.hlines))


def decimation_indices(y, max_buckets: int = MAX_BUCKETS) -> np.ndarray:
    """Indices of the minimum and maximum of each of ``max_buckets`` buckets of ``y``.

    Keeping each bucket's extremes keeps the peaks a plot must show; the few samples after
    the last whole bucket are all kept.

    Parameters
    ----------
    y : array_like, shape (n,)
        Values of a curve, in any unit [-].
    max_buckets : int, optional
        Number of buckets [-]; a curve of at most ``2 * max_buckets`` points is kept whole.

    Returns
    -------
    numpy.ndarray of int
        Sorted indices into ``y``, at most ``2 * max_buckets`` plus one bucket's length.
    """
    y = np.asarray(y)
    n = y.size
    if n <= 2 * max_buckets:
        return np.arange(n)
    size = int(np.ceil(n / max_buckets))
    m = n // size * size
    blocks = y[:m].reshape(-1, size)
    offsets = np.arange(blocks.shape[0]) * size
    lo = blocks.argmin(axis=1) + offsets
    hi = blocks.argmax(axis=1) + offsets
    return np.sort(np.concatenate([lo, hi, np.arange(m, n)]))


def decimate(x, y, max_buckets: int = MAX_BUCKETS):
    """Reduce a curve to the minimum and maximum of ``max_buckets`` buckets (order kept).

    Parameters
    ----------
    x : array_like, shape (n,)
        Abscissae of the curve, in any unit (time [s], position [m]).
    y : array_like, shape (n,)
        Values of the curve, in any unit; the buckets' extremes are taken of these.
    max_buckets : int, optional
        Number of buckets [-] (:func:`decimation_indices`).

    Returns
    -------
    x, y : numpy.ndarray
        The kept points of the curve, in the units given.
    """
    idx = decimation_indices(y, max_buckets)
    return np.asarray(x)[idx], np.asarray(y)[idx]


@dataclass(frozen=True)
class RunSeries:
    """One run's curves reduced for plotting, in display units: what :func:`figure_data` needs.

    A few hundred kB instead of the Result's 8 MB, so a worker process hands this (and the key
    numbers) to the server rather than the Result. Each history is ``(time [s], position of the
    first wheel [m], value)`` at the same decimated steps (:func:`decimation_indices`).

    Attributes
    ----------
    histories : dict of str to tuple of numpy.ndarray
        ``rail_acceleration`` [m/s²], ``sleeper_acceleration`` [m/s²], ``rail_sleeper_force``
        [kN] and ``rail_displacement`` [mm].
    forces : tuple of tuple of numpy.ndarray
        Per wheel (front first): time [s], first-wheel position [m], contact force [kN].
    irregularity : dict of int to tuple of numpy.ndarray
        Wheel index (0-based) -> its position [m] and the irregularity under it [mm] (down
        positive).
    spectra : dict of str to tuple of numpy.ndarray
        ``"rail"``, ``"sleeper"`` -> frequency [Hz] and acceleration PSD [(m/s²)²/Hz].
    static_loads : tuple of float
        The distinct static wheel loads [kN].
    """

    histories: dict  # rail_acceleration [m/s²], sleeper_acceleration [m/s²], rail_sleeper_force [kN], rail_displacement [mm]
    forces: tuple  # per wheel: (time [s], first-wheel position [m], contact force [kN])
    irregularity: dict  # wheel index -> (its position [m], irregularity under it [mm])
    spectra: dict  # "rail", "sleeper" -> (frequency [Hz], acceleration PSD [(m/s²)²/Hz])
    static_loads: tuple  # the distinct static wheel loads [kN]

    @property
    def n_wheels(self) -> int:
        return len(self.forces)


def _key_wheel(settings: dict, n_wheels: int) -> int:
    """The wheel a pinned run shows: the flat wheel, else the first (0-based)."""
    if settings.get("defect") == "wheel flat" and 1 <= settings.get("flat_wheel", 1) <= n_wheels:
        return settings["flat_wheel"] - 1
    return 0


def run_series(result, settings: dict) -> RunSeries:
    """The plot-ready curves of one run, in display units.

    Parameters
    ----------
    result : railviz.Result
        The run's time histories (SI units).
    settings : dict
        The controls the run was made with (display units, as
        :meth:`~railviz.app.state.SimulationControls.settings`); the defect and the wheel with
        a flat choose which wheel's irregularity is kept beside the first wheel's.

    Returns
    -------
    RunSeries
        Rail and sleeper accelerations [m/s²], rail–sleeper force [kN] and rail displacement
        [mm] against time [s] and the first wheel's position [m], each wheel's contact force
        [kN], the irregularity under the kept wheels [mm], the acceleration spectra
        [(m/s²)²/Hz] and the distinct static wheel loads [kN], each history decimated
        (:func:`decimation_indices`).
    """
    t = np.asarray(result.time)
    front = np.asarray(result.wheel_position)[:, 0]

    def history(y, scale=1.0):
        y = np.asarray(y) / scale
        idx = decimation_indices(y)
        return t[idx], front[idx], y[idx]

    histories = {"rail_acceleration": history(result.rail_acceleration),
                 "sleeper_acceleration": history(result.sleeper_acceleration),
                 "rail_sleeper_force": history(result.rail_sleeper_force, KN),
                 "rail_displacement": history(result.rail_displacement, MM)}
    force = np.asarray(result.contact_force)
    forces = tuple(history(force[:, w], KN) for w in range(force.shape[1]))
    irregularity = {w: decimate(np.asarray(result.wheel_position)[:, w], np.asarray(result.irregularity)[:, w] / MM)
                    for w in sorted({0, _key_wheel(settings, force.shape[1])})}
    cutoff = getattr(result, "filter_cutoff", None)
    spectra = {"rail": acceleration_psd(t, result.rail_acceleration, cutoff),
               "sleeper": acceleration_psd(t, result.sleeper_acceleration, cutoff)}
    loads = tuple(float(v) for v in np.unique(np.round(np.asarray(result.static_wheel_loads) / KN, 2)))
    return RunSeries(histories, forces, irregularity, spectra, loads)


def acceleration_psd(t, acc, cutoff=None):
    """Welch PSD of a filtered acceleration, up to twice the filter cut-off (the rest is filter).

    Parameters
    ----------
    t : array_like, shape (n,)
        Time of each sample [s], evenly spaced.
    acc : array_like, shape (n,)
        Acceleration at each sample [m/s²].
    cutoff : float, optional
        Cut-off frequency of the acceleration filter [Hz]; None shows the spectrum up to the
        Nyquist frequency.

    Returns
    -------
    frequency, psd : numpy.ndarray
        Frequencies above 0 [Hz] and the power spectral density at each [(m/s²)²/Hz]; a single
        placeholder point for a history of fewer than 16 samples.
    """
    t = np.asarray(t)
    acc = np.asarray(acc, dtype=float)
    if t.size < 16:
        return np.array([1.0]), np.array([1e-12])
    fs = 1.0 / float(np.median(np.diff(t)))
    nperseg = int(min(acc.size, 2 ** int(np.floor(np.log2(max(acc.size / 4, 16))))))
    f, p = signal.welch(acc, fs=fs, nperseg=nperseg)
    f_max = 2.0 * cutoff if cutoff else fs / 2.0
    keep = (f > 0) & (f <= f_max) & (p > 0)
    if not np.any(keep):
        return np.array([1.0]), np.array([1e-12])
    f, p = f[keep], p[keep]
    floor = p.max() * 1e-9  # nine decades are enough to read; below is round-off
    return f, np.maximum(p, floor)


def _differing_labels(runs: list[RunOutcome]) -> list[str]:
    """Short labels of runs that name only the settings in which they differ."""
    if len(runs) < 2:
        return [""] * len(runs)
    keys = [k for k in runs[0].settings if len({repr(r.settings.get(k)) for r in runs}) > 1]
    names = {"speed_kmh": ("", " km/h"), "n_vehicles": ("", " cars"), "dt_us": ("dt ", " µs")}
    labels = []
    for run in runs:
        parts = []
        for k in keys[:3]:
            prefix, suffix = names.get(k, (k.split("_")[0] + " ", ""))
            value = run.settings[k]
            parts.append(f"{prefix}{value:g}{suffix}" if isinstance(value, float) else f"{prefix}{value}{suffix}")
        if len(keys) > 3:
            parts.append("…")
        labels.append(", ".join(parts) or "same settings")
    return labels


#: Settings that do not change the irregularity under the wheels along the track (only how
#: densely it is sampled, or the response to it).
_NOT_THE_PROFILE = {"speed_kmh", "dt_us", "filter_Hz", "initial", "rail_model", "n_modes",
                    "rail_pad_stiffness_MN_m", "rail_pad_damping_kNs_m", "subgrade_stiffness_MN_m",
                    "subgrade_damping_kNs_m"}


def _profile_key(settings: dict) -> tuple:
    return tuple(sorted((k, v) for k, v in settings.items() if k not in _NOT_THE_PROFILE))


def figure_data(current: RunOutcome, pins=(), x_axis: str = "time") -> dict[str, FigureData]:
    """The series of every figure for the run on display and the pinned runs.

    Parameters
    ----------
    current : RunOutcome
        The successful run on display (full or compact), drawn solid.
    pins : sequence of RunOutcome, optional
        Pinned runs, drawn dashed, one colour each, with a label naming the settings in which
        they differ from the others; failed ones and those beyond :data:`MAX_PINS` are left out.
    x_axis : str, optional
        ``"time"`` [s] or ``"position"`` of the first wheel [m] for the time histories, so that
        runs at different speeds line up along the track.

    Returns
    -------
    dict of str to FigureData
        One entry per name of :data:`PLOT_NAMES`, in display units (m/s², kN, mm, Hz).
    """
    pins = [p for p in pins if p is not None and p.ok][:MAX_PINS]
    runs = [current, *pins]
    short = _differing_labels(runs)
    data = {name: FigureData(xdim=FRONT if x_axis == "position" else TIME) for name in PLOT_NAMES}
    data["irregularity"] = FigureData(xdim=POSITION)
    data["spectra"] = FigureData(xdim=FREQUENCY, log=True)
    data["irregularity"].key = tuple(_profile_key(run.settings) for run in runs)
    position = x_axis == "position"
    for k, run in enumerate(runs):
        ser = run.series if run.series is not None else run_series(run.result, run.settings)
        pinned = k > 0
        tag = (f"pin {k}: {short[k]}" if pinned else (f"now: {short[0]}" if pins else ""))
        color = PIN_COLORS[(k - 1) % len(PIN_COLORS)] if pinned else CURRENT
        style = dict(color=color, dash="dashed" if pinned else "solid", width=1.2 if pinned else 1.4)

        def add(name, curve, label=None, **kw):
            t, front, y = curve
            data[name].series.append(Series(label or tag or name.replace("_", " "), front if position else t, y,
                                            **{**style, **kw}))

        add("rail_acceleration", ser.histories["rail_acceleration"])
        add("sleeper_acceleration", ser.histories["sleeper_acceleration"], **({} if pinned else {"color": SLEEPER}))
        add("rail_sleeper_force", ser.histories["rail_sleeper_force"])
        add("rail_displacement", ser.histories["rail_displacement"])
        key = _key_wheel(run.settings, ser.n_wheels)
        if pinned:
            add("contact_force", ser.forces[key], label=f"{tag} (wheel {key + 1})")
        else:
            for w, curve in enumerate(ser.forces):
                add("contact_force", curve, label=f"wheel {w + 1}", color=WHEEL_COLORS[w % len(WHEEL_COLORS)])
            data["contact_force"].hlines.extend((load, "static wheel load") for load in ser.static_loads)
        for w in ([0] if pinned else sorted({0, key})):
            xs, zs = ser.irregularity[w]
            label = f"{tag} (wheel {w + 1})" if pinned else f"under wheel {w + 1}"
            data["irregularity"].series.append(Series(label, xs, zs, **{
                **style, **({} if pinned or w == 0 else {"color": SLEEPER})}))
        for part, col in (("rail", CURRENT), ("sleeper", SLEEPER)):
            if pinned and part == "sleeper":
                continue
            f, p = ser.spectra[part]
            name = f"{tag} ({part})" if pinned else (f"{part} {tag}".strip() if tag else part)
            data["spectra"].series.append(Series(name, f, p, **{**style, **({} if pinned else {"color": col})}))
    return data


# --- Bokeh figures ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Style:
    """How the figures look: presentation mode (larger fonts) and legends.

    Attributes
    ----------
    presentation : bool
        Larger fonts and taller figures, for a projector.
    legends : bool
        Legends beside the figures.
    """

    presentation: bool = False
    legends: bool = True

    @property
    def height(self) -> int:
        return 400 if self.presentation else 300

    @property
    def fonts(self) -> dict:
        if self.presentation:
            return {"title": "17pt", "label": "15pt", "ticks": "13pt", "legend": "12pt"}
        return {"title": "11pt", "label": "10pt", "ticks": "9pt", "legend": "8.5pt"}


def _columns(fig: FigureData, s: Series) -> dict:
    # Single precision is far finer than a pixel and halves what goes to the browser.
    return {fig.xdim.name: np.asarray(s.x, dtype=np.float32), "y": np.asarray(s.y, dtype=np.float32)}


def _nice_step(span: float) -> float:
    """The 1-2-5 number nearest above ``span / 10``: the rounding unit of an axis's ends."""
    raw = span / 10.0
    decade = 10.0 ** np.floor(np.log10(raw))
    return float(decade * next(m for m in (1.0, 2.0, 5.0, 10.0) if m * decade >= raw * (1 - 1e-12)))


def axis_bounds(values, log: bool = False, pad: float = 0.04) -> tuple[float, float]:
    """Ends of an axis that shows every finite value of ``values``.

    Linear: the values' range widened by ``pad`` of it on each side and rounded outwards to a
    1-2-5 step of about a tenth of the range, so that the next run's axis (and its tick
    labels) usually stays the same. Logarithmic: whole decades around the positive values.

    Parameters
    ----------
    values : array_like
        The values the axis must show, in the axis's unit; NaN and infinite values (and on a
        logarithmic axis values at or below 0) are left out.
    log : bool, optional
        A logarithmic axis.
    pad : float, optional
        Margin on each side of a linear axis, as a fraction of the values' range [-].

    Returns
    -------
    low, high : float
        The axis's ends, in the unit of ``values``: (0, 1) on a linear and (1, 10) on a
        logarithmic axis when there is no value to show.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)] if log else v[np.isfinite(v)]
    if v.size == 0:
        return (1.0, 10.0) if log else (0.0, 1.0)
    lo, hi = float(v.min()), float(v.max())
    if log:
        return float(10.0 ** np.floor(np.log10(lo))), float(10.0 ** np.ceil(np.log10(hi) - 1e-12))
    span = hi - lo
    if span <= 1e-12 * max(abs(lo), abs(hi), 1e-300):
        span = abs(hi) or 1.0  # a flat line sits mid-axis
        lo, hi = lo - span / 2, hi + span / 2
    lo, hi = lo - pad * span, hi + pad * span
    step = _nice_step(hi - lo)
    # printed to 12 digits: whole multiples of the step, without binary round-off
    return float(f"{np.floor(lo / step) * step:.12g}"), float(f"{np.ceil(hi / step) * step:.12g}")


def _data_bounds(fig: FigureData) -> tuple[tuple[float, float], tuple[float, float]]:
    """(x ends, y ends) of a figure: x exactly the data's, y rounded (:func:`axis_bounds`)."""
    xs = [np.asarray(s.x, dtype=float) for s in fig.series]
    ys = [np.asarray(s.y, dtype=float) for s in fig.series] + [np.array([v for v, _ in fig.hlines])]
    x = np.concatenate(xs) if xs else np.array([])
    x = x[np.isfinite(x) & (x > 0)] if fig.log else x[np.isfinite(x)]
    x_ends = (float(x.min()), float(x.max())) if x.size and x.max() > x.min() else axis_bounds(x, fig.log)
    return x_ends, axis_bounds(np.concatenate(ys), fig.log)


def _figure(name: str, fig: FigureData, style: Style, x_range):
    """One Bokeh figure with a data source per series; returns (figure, sources, spans)."""
    from bokeh.models import ColumnDataSource, HoverTool, Legend, Range1d, Span
    from bokeh.plotting import figure

    ydim = VALUES[name]
    p = figure(title=TITLES[name], height=style.height, sizing_mode="stretch_width", min_width=320,
               x_axis_label=f"{fig.xdim.label} [{fig.xdim.unit}]", y_axis_label=f"{ydim.label} [{ydim.unit}]",
               x_axis_type="log" if fig.log else "linear", y_axis_type="log" if fig.log else "linear",
               x_range=x_range, y_range=Range1d(0.0, 1.0),
               tools="pan,wheel_zoom,box_zoom,reset", toolbar_location="above")
    sources, renderers, items = [], [], []
    for s in fig.series:
        source = ColumnDataSource(_columns(fig, s))
        r = p.line(fig.xdim.name, "y", source=source, color=s.color, line_width=s.width, line_dash=s.dash,
                   name=s.name, muted_alpha=0.12)
        sources.append(source)
        renderers.append(r)
        items.append((s.name, [r]))
    spans = []
    for value, _ in fig.hlines:
        span = Span(location=value, dimension="width", line_color="black", line_dash="dotted", line_width=1.5)
        p.add_layout(span)
        spans.append(span)
    # Hover along a vertical line: every curve's value at the pointer's abscissa, named.
    p.add_tools(HoverTool(renderers=renderers, mode="mouse" if fig.log else "vline", tooltips=[
        ("curve", "$name"), (f"{fig.xdim.label} [{fig.xdim.unit}]", f"@{{{fig.xdim.name}}}{{0.0000}}"),
        (f"{ydim.label} [{ydim.unit}]", "@y{0.000}")]))
    if style.legends and len(items) > 1:
        legend = Legend(items=items, click_policy="mute", label_text_font_size=style.fonts["legend"],
                        ncols=2 if len(items) > 12 else 1, spacing=0, padding=4, margin=4)
        p.add_layout(legend, "right")  # outside the data
    fonts = style.fonts
    p.title.text_font_size = fonts["title"]
    for axis in (p.xaxis, p.yaxis):
        axis.axis_label_text_font_size = fonts["label"]
        axis.major_label_text_font_size = fonts["ticks"]
    return p, sources, spans


class FigureSet:
    """The live figures of one session: one Panel pane per figure, updated in place.

    A figure whose series are the same as on display (same names, same style) gets the new
    data in its data sources (``ColumnDataSource.data``), so the browser keeps it and redraws
    only the lines. Only a figure whose series changed (another number of wheels, a pinned
    run, the x-axis) or whose style changed is built anew, its pane's object replaced. The
    time histories share one x-axis range: zooming one zooms all.

    The axes' ranges are set here from the data (:func:`axis_bounds`), not computed in the
    browser: the browser then sends no ranges back after each run, and rounded ends keep the
    tick labels, so the browser need not lay a figure out again. A range the visitor zoomed or
    panned is left as it is (its reset tool returns to the newest run's ends).

    Parameters
    ----------
    pane_factory : callable
        ``pane_factory(name)`` gives the Panel pane that shows the figure ``name`` (one of
        :data:`PLOT_NAMES`); the panes stay, their objects are replaced.
    """

    def __init__(self, pane_factory):
        self.panes = {name: pane_factory(name) for name in PLOT_NAMES}
        self._sources: dict = {}
        self._spans: dict = {}
        self._signatures: dict = {}
        self._figures: dict = {}
        self._keys: dict = {}  # figure -> FigureData.key of the curves on display
        # range -> the ends last set from the data (weak: a rebuilt figure's old ranges go)
        self._ends = weakref.WeakKeyDictionary()
        self._style = None
        self._shared = None
        self._shared_axis = None
        self.rebuilds = 0  # figures built anew (in-place updates do not count)

    def fits(self, data: dict[str, FigureData], style: Style) -> bool:
        """True if all of ``data`` can go into the figures on display (same series, same style).

        Parameters
        ----------
        data : dict of str to FigureData
            The figures' series (:func:`figure_data`).
        style : Style
            How they are to look.

        Returns
        -------
        bool
        """
        return style == self._style and all(self._fits(name, data[name]) for name in PLOT_NAMES)

    def _fits(self, name: str, fig: FigureData) -> bool:
        return name in self._sources and self._signatures.get(name) == fig.signature()

    def _set_range(self, rng, ends: tuple[float, float], fresh: bool = False) -> None:
        """Move ``rng`` to ``ends`` unless the visitor zoomed or panned it since it was set."""
        zoomed = not fresh and (rng.start, rng.end) != self._ends.get(rng, (rng.start, rng.end))
        changes = {"reset_start": ends[0], "reset_end": ends[1]}
        if not zoomed:
            changes.update(start=ends[0], end=ends[1])
        rng.update(**{k: v for k, v in changes.items() if getattr(rng, k) != v})
        self._ends[rng] = ends

    def show(self, data: dict[str, FigureData], style: Style) -> bool:
        """Show ``data`` in the figures, in place where the series and the style allow.

        Parameters
        ----------
        data : dict of str to FigureData
            The figures' series (:func:`figure_data`), one per name of :data:`PLOT_NAMES`.
        style : Style
            How they are to look; a change of style builds every figure anew.

        Returns
        -------
        bool
            True if it all went in place into the data sources, False if any figure was built
            anew (its pane's object replaced).
        """
        from bokeh.models import Range1d

        if style != self._style:
            self._sources.clear()
            self._style = style
        time_axis = {data[name].xdim for name in PLOT_NAMES} & {TIME, FRONT}
        fresh_shared = self._shared is None or self._shared_axis != time_axis
        if fresh_shared:
            self._shared, self._shared_axis = Range1d(0.0, 1.0), time_axis
            self._sources.clear()  # every time history joins the new shared range
        in_place = True
        shared_x = []
        for name in PLOT_NAMES:
            fig = data[name]
            x_ends, y_ends = _data_bounds(fig)
            linked = fig.xdim in (TIME, FRONT)
            if linked:
                shared_x.append(x_ends)
            if self._fits(name, fig):
                if fig.key is not None and fig.key == self._keys.get(name):
                    continue  # the same curves (e.g. the profile after a change of speed)
                self._keys[name] = fig.key
                for source, s in zip(self._sources[name], fig.series):
                    source.data = _columns(fig, s)
                for span, (value, _) in zip(self._spans[name], fig.hlines):
                    span.location = value
                p = self._figures[name]
                self._set_range(p.y_range, y_ends)
                if not linked:
                    self._set_range(p.x_range, x_ends)
                continue
            in_place = False
            self.rebuilds += 1
            p, self._sources[name], self._spans[name] = _figure(name, fig, style,
                                                                self._shared if linked else Range1d(0.0, 1.0))
            self._set_range(p.y_range, y_ends, fresh=True)
            if not linked:
                self._set_range(p.x_range, x_ends, fresh=True)
            self._figures[name] = p
            self._keys[name] = fig.key
            self._signatures[name] = fig.signature()
            self.panes[name].object = p
        if shared_x:
            ends = (min(e[0] for e in shared_x), max(e[1] for e in shared_x))
            self._set_range(self._shared, ends, fresh=fresh_shared)
        return in_place


# --- static export (matplotlib) -------------------------------------------------------------------
def png_of(data: dict[str, FigureData], caption: str, dpi: int = 110) -> bytes:
    """All figures as one PNG, with ``caption`` (the settings) under them.

    Drawn with matplotlib, so no browser is needed.

    Parameters
    ----------
    data : dict of str to FigureData
        The figures' series (:func:`figure_data`), one per name of :data:`PLOT_NAMES`.
    caption : str
        Text in the last panel, wrapped at 70 characters; line breaks kept.
    dpi : int, optional
        Resolution [dots per inch] of the 14 x 16 inch image.

    Returns
    -------
    bytes
        The PNG file's content.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14, 16), dpi=dpi, layout="constrained")
    axes = fig.subplots(4, 2).ravel()
    for ax, name in zip(axes, PLOT_NAMES):
        d = data[name]
        ydim = VALUES[name]
        for s in d.series:
            ax.plot(s.x, s.y, color=s.color, linestyle="--" if s.dash == "dashed" else "-",
                    linewidth=s.width * 0.8, label=s.name)
        for value, label in d.hlines:
            ax.axhline(value, color="black", linestyle=":", linewidth=1.0)
        if d.log:
            ax.set_xscale("log")
            ax.set_yscale("log")
        ax.set_title(TITLES[name], fontsize=11)
        ax.set_xlabel(f"{d.xdim.label} [{d.xdim.unit}]")
        ax.set_ylabel(f"{ydim.label} [{ydim.unit}]")
        ax.grid(alpha=0.3)
        if 1 < len(d.series) <= 12:
            ax.legend(fontsize=7, loc="best")
    axes[-1].axis("off")
    axes[-1].text(0.0, 1.0, _wrap(caption, 70), va="top", ha="left", fontsize=10, transform=axes[-1].transAxes)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.fill(line, width) for line in text.splitlines())
