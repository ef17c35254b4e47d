"""What every model parameter is: its unit, symbol, meaning and valid range, declared once.

A parameter of :class:`~railviz.Vehicle` or :class:`~railviz.Track` is declared with
:func:`quantity`, which stores a :class:`FieldInfo` in the dataclass field's metadata. That one
declaration is read by

* the models' validation (:func:`check_fields`, run in ``__post_init__``), so the error message
  names the parameter, its unit and its valid range;
* :func:`railviz.presets.describe`, ``railviz presets NAME`` and :data:`railviz.presets.UNITS`;
* the command line's option converters and help texts (``--modes``, ``--track-length``);
* the dashboard and the sensitivity labels, through :func:`field_info`.

Inputs that are not model fields but have a unit and a limit of their own (the running speed)
are module-level :class:`FieldInfo` values here (:data:`SPEED`). The request-size limits
(``MAX_MODES``, ``MAX_TRACK_LENGTH``, ...) stay in :mod:`railviz._validation` with their reasons;
the declarations below refer to them.

>>> from railviz import Track
>>> info = field_info(Track, "rail_pad_stiffness")
>>> info.unit, info.symbol, info.range_text
('N/m', 'K_p', '> 0')
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from railviz._validation import (
    MAX_SPEED,
    check_in_range,
    check_integer,
    check_nonnegative,
    check_positive,
)

__all__ = ["FieldInfo", "quantity", "field_info", "fields_info", "check_fields", "SPEED"]

_METADATA_KEY = "railviz"


@dataclass(frozen=True)
class FieldInfo:
    """Unit, symbol, meaning and valid range of one parameter.

    Made by :func:`quantity` for a model's field; read with :func:`field_info`.

    Parameters
    ----------
    name : str
        Parameter (field) name.
    unit : str
        SI unit, ``"-"`` for dimensionless values and counts.
    symbol : str
        The paper's symbol (``"K_p"``), or ``""``.
    description : str
        Short meaning in the railway engineer's words ("rail pad stiffness").
    low, high : float or None
        Bounds of the valid range; ``None``: unbounded on that side.
    low_inclusive, high_inclusive : bool
        Whether the bound itself is valid.
    integer : bool
        Whether the value is a count (an integer).
    optional : bool
        Whether ``None`` is valid (the parameter then follows a default rule).
    """

    name: str
    unit: str
    symbol: str = ""
    description: str = ""
    low: float | None = None
    high: float | None = None
    low_inclusive: bool = True
    high_inclusive: bool = True
    integer: bool = False
    optional: bool = False

    @property
    def label(self) -> str:
        """Text for an axis or a form: ``"rail pad stiffness K_p [N/m]"``."""
        symbol = f" {self.symbol}" if self.symbol else ""
        return f"{self.description or self.name}{symbol} [{self.unit}]"

    @property
    def range_text(self) -> str:
        """The valid range as a user reads it: ``"> 0"``, ``"in (0, 1]"``, ``"any"``."""
        lo, hi = self.low, self.high
        if lo is not None and hi is not None:
            a = "[" if self.low_inclusive else "("
            b = "]" if self.high_inclusive else ")"
            return f"in {a}{lo:g}, {hi:g}{b}"
        if lo is not None:
            return f"{'>=' if self.low_inclusive else '>'} {lo:g}"
        if hi is not None:
            return f"{'<=' if self.high_inclusive else '<'} {hi:g}"
        return "any"

    def check(self, value, name: str | None = None):
        """``value`` validated against this declaration (``None`` passes if optional).

        Parameters
        ----------
        value : float or int or None
            The value [``unit``].
        name : str, optional
            Name to use in the error message (default the parameter's).

        Returns
        -------
        float or int or None
            The value as float (int for counts).

        Raises
        ------
        ValueError
            Naming the parameter, its unit, the valid range and the value.
        """
        name = name or self.name
        if value is None and self.optional:
            return None
        if self.integer:
            high = None if self.high is None else int(self.high)
            return check_integer(name, value, int(self.low if self.low is not None else 0), high)
        if self.high is None and self.low == 0.0:
            if self.low_inclusive:
                return check_nonnegative(name, value, self.unit)
            return check_positive(name, value, self.unit)
        low = -math.inf if self.low is None else self.low
        high = math.inf if self.high is None else self.high
        return check_in_range(name, value, low, high, self.unit,
                              low_inclusive=self.low_inclusive,
                              high_inclusive=self.high_inclusive)


def quantity(unit: str, symbol: str = "", description: str = "", *, low: float | None = None,
             high: float | None = None, low_inclusive: bool = True, high_inclusive: bool = True,
             integer: bool = False, optional: bool = False,
             default=dataclasses.MISSING) -> dataclasses.Field:
    """A dataclass field that carries its :class:`FieldInfo` in its metadata.

    The arguments are those of :class:`FieldInfo` (its ``name`` is filled in by
    :func:`field_info`) and the field's ``default``.
    """
    info = FieldInfo("", unit, symbol, description, low, high, low_inclusive, high_inclusive,
                     integer, optional)
    return dataclasses.field(default=default, metadata={_METADATA_KEY: info})


def _field_of(model, name: str) -> dataclasses.Field:
    for f in dataclasses.fields(model):
        if f.name == name:
            return f
    kind = model.__name__ if isinstance(model, type) else type(model).__name__
    raise ValueError(f"name must be a parameter of {kind}, got {name!r}")


def field_info(model, name: str) -> FieldInfo | None:
    """Unit, symbol, meaning and valid range of one parameter of a model.

    Parameters
    ----------
    model : type or instance
        A model class (:class:`~railviz.Vehicle`, :class:`~railviz.Track`) or an instance.
    name : str
        The parameter's name.

    Returns
    -------
    FieldInfo or None
        The declaration; ``None`` for a field without one (``name``, ``source``).

    Raises
    ------
    ValueError
        If the model has no such parameter.
    """
    info = _field_of(model, name).metadata.get(_METADATA_KEY)
    return None if info is None else dataclasses.replace(info, name=name)


def fields_info(model) -> dict[str, FieldInfo]:
    """Every declared parameter of a model, in field order, as ``{name: FieldInfo}``."""
    return {f.name: dataclasses.replace(f.metadata[_METADATA_KEY], name=f.name)
            for f in dataclasses.fields(model) if _METADATA_KEY in f.metadata}


def check_fields(instance) -> None:
    """Validate every declared parameter of a frozen model instance in place.

    Each value is replaced by its checked form (a float, or an int for counts), so that a
    model holds plain numbers whatever numeric type it was given.
    """
    for name, info in fields_info(instance).items():
        object.__setattr__(instance, name, info.check(getattr(instance, name)))


#: The running speed ``V`` [m/s] of :func:`railviz.simulate`; its upper limit is
#: :data:`railviz._validation.MAX_SPEED`.
SPEED = FieldInfo("speed", "m/s", "V", "running speed", low=0.0, high=MAX_SPEED,
                  low_inclusive=False)
