"""Widgets of the dashboard's controls: a field that refuses a bad typed value next to itself.

A :class:`Field` shows one parameter of :class:`~railviz.app.state.SimulationControls` with a
tooltip (the parameter's ``doc``). A typed value goes through
:meth:`~railviz.app.state.SimulationControls.try_set`: if refused, the field shows why (with
the allowed range in the field's unit) and returns to the value in force; nothing else changes.
"""

from __future__ import annotations

import html

import panel as pn
import param

__all__ = ["Field", "button", "param_row", "PRIMARY", "SLIDER_CLASS", "slider_parameter"]

# Panel 1.9 renamed Button.button_type to color and name to label; support both.
_NEW_BUTTONS = "color" in pn.widgets.Button.param and "label" in pn.widgets.Button.param
PRIMARY = {"color": "primary"} if _NEW_BUTTONS else {"button_type": "primary"}


def button(text: str, primary: bool = False, **kw) -> pn.widgets.Button:
    """A button labelled ``text``, for either Panel's names of a button's label and colour.

    Parameters
    ----------
    text : str
        The label.
    primary : bool, optional
        The emphasised colour.
    **kw
        Any other argument of :class:`panel.widgets.Button` (``css_classes``, ``disabled``, ...).

    Returns
    -------
    panel.widgets.Button
    """
    kw.update(PRIMARY if primary else {})
    kw["label" if _NEW_BUTTONS else "name"] = text
    return pn.widgets.Button(**kw)


def param_row(parameterized: param.Parameterized, widths: dict[str, int]) -> pn.Row:
    """A row of plain input widgets, one per parameter named in ``widths``.

    A choice becomes a menu, a whole number an integer box, any other number a number box;
    each widget is linked to its parameter both ways.

    Parameters
    ----------
    parameterized : param.Parameterized
        The object whose parameters the widgets show and set.
    widths : dict of str to int
        Parameter name -> width of its widget [px], in the order of the row.

    Returns
    -------
    panel.Row
        The widgets, left to right.

    Raises
    ------
    KeyError
        If a name in ``widths`` is not a parameter of ``parameterized``.
    """
    widgets = []
    for name, width in widths.items():
        p = parameterized.param[name]
        kind = (pn.widgets.Select if isinstance(p, param.Selector) else
                pn.widgets.IntInput if isinstance(p, param.Integer) else pn.widgets.FloatInput)
        widgets.append(kind.from_param(p, width=width))
    return pn.Row(*widgets)


# A long label wraps above its slider rather than run under the number box (large fonts).
_WRAP_TITLE = ".bk-slider-title { white-space: normal; overflow-wrap: anywhere; }"
#: Form controls do not inherit the page's font size: in large mode each widget is told.
LARGE_INPUT_CSS = "input, select, .bk-input { font-size: 16px; }"


#: CSS class of a field's slider, followed by the parameter's name (see :func:`slider_parameter`).
SLIDER_CLASS = "rv-slider-"


def slider_parameter(css_classes) -> str | None:
    """The parameter whose slider carries ``css_classes``, or None.

    A :class:`Field`'s slider carries the class :data:`SLIDER_CLASS` followed by its
    parameter's name, so that a Bokeh model found in a document can be traced to its control.

    Parameters
    ----------
    css_classes : iterable of str or None
        The CSS classes of a Bokeh model (``model.css_classes``).

    Returns
    -------
    str or None
        The parameter's name, or None if no class marks a field's slider.
    """
    return next((c[len(SLIDER_CLASS):] for c in css_classes or () if c.startswith(SLIDER_CLASS)), None)


def _label_kw(text: str) -> dict:
    return {"label" if _NEW_BUTTONS else "name": text}


class Field(pn.viewable.Viewer):
    """One control: widget(s), tooltip and the message of a refused value.

    A number is a slider with a number box beside it, kept in step on the server (no
    JavaScript link between them: a page with many links is slow to build). ``widget`` is the
    number box (or the menu of a choice), ``slider`` the slider (None for a choice or a plain
    number box).

    Parameters
    ----------
    controls : param.Parameterized
        The controls (:class:`~railviz.app.state.SimulationControls`); a typed value goes
        through their ``try_set``.
    name : str
        The parameter the field shows; its ``softbounds`` give the slider's span (none: a
        number box alone).
    css_class : str, optional
        A further CSS class of the field's row (tests and style sheets find it by it).
    """

    def __init__(self, controls: param.Parameterized, name: str, css_class: str | None = None):
        super().__init__()
        self._controls = controls
        self.name_ = name
        p = controls.param[name]
        classes = [f"rv-field-{name}"] + ([css_class] if css_class else [])
        value = getattr(controls, name)
        self.slider = None
        self._classes = classes
        if isinstance(p, param.Selector):
            self.widget = pn.widgets.Select.from_param(p, sizing_mode="stretch_width", css_classes=classes,
                                                       **_label_kw(p.label))
        else:
            integer = isinstance(p, param.Integer)
            box = pn.widgets.IntInput if integer else pn.widgets.FloatInput
            if p.softbounds is None:
                self.widget = box(value=value, sizing_mode="stretch_width", **_label_kw(p.label))
            else:
                low, high = p.softbounds
                step = p.step or (1 if integer else (high - low) / 100)
                kind = pn.widgets.IntSlider if integer else pn.widgets.FloatSlider
                self.slider = kind(value=value, start=min(low, value), end=max(high, value), step=step,
                                   show_value=False, sizing_mode="stretch_width", margin=(5, 4, 5, 10),
                                   stylesheets=[_WRAP_TITLE], css_classes=[SLIDER_CLASS + name],
                                   **_label_kw(p.label))
                self.widget = box(value=value, width=88, step=step, margin=(5, 4, 5, 4), align="end")
                self.slider.param.watch(self._typed, "value")
            self.widget.param.watch(self._typed, "value")
            controls.param.watch(self._from_controls, name)
            controls.param.watch(self._bounds_changed, name, what="softbounds")
        self.message = pn.pane.HTML("", visible=False, css_classes=["rv-field-error", f"rv-field-error-{name}"],
                                    margin=(0, 10, 4, 10),
                                    sizing_mode="stretch_width")
        self._tooltip = pn.widgets.TooltipIcon(value=p.doc or "", margin=(22, 0, 0, 0))
        self._syncing = False
        self._layout = None

    def set_large(self, large: bool) -> None:
        """Large fonts in the number box or menu (presentation mode).

        Parameters
        ----------
        large : bool
            Large (16 px) or the page's own size.
        """
        self.widget.stylesheets = [LARGE_INPUT_CSS] if large else []

    def _typed(self, event):
        if not self._syncing:
            self.submit(event.new)

    def submit(self, value) -> None:
        """Take ``value`` as typed or slid: set the control, or refuse it next to the field.

        Parameters
        ----------
        value : object
            The value, in the control's unit; a refused one leaves the control as it was and
            the field shows why.
        """
        problem = self._controls.try_set(self.name_, value)
        if problem:
            self._show_message(f"<span class='rv-field-message' style='color:#b00020'>{html.escape(problem)}</span>")
            self._set_widget(getattr(self._controls, self.name_))  # back to the value in force
        else:
            self._show_message("")
            self._set_widget(getattr(self._controls, self.name_))  # the other widget follows

    def _set_widget(self, value):
        self._syncing = True
        try:
            if self.slider is not None and value is not None:
                self.slider.param.update(start=min(self.slider.start, value), end=max(self.slider.end, value),
                                         value=value)
            self.widget.value = value
        finally:
            self._syncing = False

    def _from_controls(self, event):
        if self.message.visible:
            self._show_message("")
        self._set_widget(event.new)

    def _bounds_changed(self, event):
        if event.new is not None and self.slider is not None:
            value = getattr(self._controls, self.name_)
            self.slider.param.update(start=min(event.new[0], value), end=max(event.new[1], value))

    def __panel__(self):
        if self._layout is None:
            # A Select from the parameter shows the doc as its own tooltip; the others get an icon.
            if isinstance(self.widget, pn.widgets.Select):
                row = self.widget
            else:
                parts = [self.slider] if self.slider is not None else []
                row = pn.Row(*parts, self.widget, self._tooltip, sizing_mode="stretch_width", margin=0,
                             css_classes=self._classes)
            self._layout = pn.Column(row, sizing_mode="stretch_width", margin=0)
        return self._layout

    def _show_message(self, text: str):
        self.message.object = text
        self.message.visible = bool(text)
        # The message pane joins the page the first time it is needed (fewer models per page).
        if text and self._layout is not None and self.message not in self._layout.objects:
            self._layout.append(self.message)
