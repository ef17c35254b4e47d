"""The study table's schema: its columns in order, their units, symbols and types.

A leaf module: it imports only :mod:`railviz.result` and the models (an input that is a model
parameter takes its unit and meaning from the parameter's declaration), so cases, designs, the
folder store and the sensitivity layer all read one declaration of the table.

One row of the table is one (case, sample). Column groups, in table order:

- identity: ``case_id``, ``sample``, ``seed``, ``status`` (``"ok"``/``"failed"``), ``error``;
- factors (labels; extra user labels follow them): ``vehicle``, ``track``, ``fastener``,
  ``ground``, ``irregularity``, ``speed_kmh``;
- the paper's eight network inputs (section 3.2), named with their SI units;
- solver settings: ``n_vehicles``, ``dt_s``, ``n_modes``, ``initial``;
- outputs: the maxima of :meth:`railviz.Result.maxima` (the six absolute ones, then the
  dynamic ones not among them) and ``dynamic_factor``.
"""

from __future__ import annotations

from dataclasses import dataclass

from railviz.parameters import SPEED, field_info
from railviz.result import MAXIMA_KEYS
from railviz.track import Track
from railviz.vehicle import Vehicle

__all__ = [
    "Column",
    "COLUMNS",
    "IDENTITY_COLUMNS",
    "FACTOR_COLUMNS",
    "INPUT_COLUMNS",
    "SETTING_COLUMNS",
    "OUTPUT_COLUMNS",
    "EXTRA_OUTPUT_COLUMNS",
    "RESERVED_LABELS",
    "TEXT_COLUMNS",
    "INTEGER_COLUMNS",
    "FLOAT_COLUMNS",
    "table_columns",
    "unit",
    "symbol",
]


@dataclass(frozen=True)
class Column:
    """One column of the study table.

    The groups below declare every column once; :data:`COLUMNS` holds them by name.

    Parameters
    ----------
    name : str
        Column name (units in the name for physical quantities).
    unit : str
        Unit, ``"-"`` for dimensionless values and text.
    dtype : str
        ``"str"``, ``"int"`` or ``"float"``: the type every value of the column has.
    symbol : str
        The paper's symbol, or ``""``.
    description : str
        What the column holds.
    """

    name: str
    unit: str
    dtype: str
    symbol: str = ""
    description: str = ""


def _columns(text: str) -> tuple[Column, ...]:
    """Columns from a text table: name, unit, dtype, symbol (``.`` for none), description."""
    out = []
    for line in text.strip().splitlines():
        name, unit, dtype, symbol, description = line.split(maxsplit=4)
        out.append(Column(name, unit, dtype, "" if symbol == "." else symbol, description))
    return tuple(out)


# The columns as a table to read (units without spaces; the inputs below have their own).
_IDENTITY = _columns("""
case_id    -  str  .  12-digit hash of the case's resolved definition
sample     -  int  .  Monte Carlo sample number (0 for a single run)
seed       -  int  .  irregularity seed of the run (-1: no random part)
status     -  str  .  'ok' or 'failed'
error      -  str  .  'ExceptionType: message' of a failed run
""")
_FACTORS = _columns("""
vehicle       -     str    .  vehicle preset or name
track         -     str    .  track preset or name
fastener      -     str    .  'rigid' or 'elastic' (from a uic60-* preset name)
ground        -     str    .  'sand' or 'clay' (from a uic60-* preset name)
irregularity  -     str    .  spectrum or defect names, '+'-joined
speed_kmh     km/h  float  V  running speed
""")

def _parameter(name: str, model, field: str, symbol: str) -> Column:
    """An input column that is a model parameter: unit and meaning from its declaration."""
    info = field_info(model, field)
    return Column(name, info.unit, "float", symbol, info.description)


# The symbols are the compact ones of the paper's sensitivity figures (Kp, not K_p).
_INPUTS = (
    Column("speed_m_s", SPEED.unit, "float", "V", SPEED.description),
    _parameter("rail_pad_damping_N_s_m", Track, "rail_pad_damping", "Cp"),
    _parameter("rail_pad_stiffness_N_m", Track, "rail_pad_stiffness", "Kp"),
    Column("vehicle_mass_kg", "kg", "float", "Mv", "whole-vehicle mass Mc + 2 Mt + 4 Mw"),
    _parameter("secondary_stiffness_N_m", Vehicle, "secondary_stiffness", "Ks2"),
    _parameter("subgrade_stiffness_N_m", Track, "subgrade_stiffness", "Kf"),
    _parameter("subgrade_damping_N_s_m", Track, "subgrade_damping", "Cf"),
    Column("irregularity_code", "-", "int", "Irr",
           "1 SNCF, 2 FRA, 3/4 German low/high, 5 other, 0 no random irregularity"),
)
_SETTINGS = _columns("""
n_vehicles  -  int    .   vehicles in the train
dt_s        s  float  dt  time step
n_modes     -  int    K   rail modes
initial     -  str    .   initial state: 'static' or 'rest'
""")
_OUTPUTS = _columns("""
wheel_displacement_m           m     float Zw      max. |wheel displacement|
wheel_acceleration_m_s2        m/s^2 float Aw      max. |wheel acceleration|
contact_force_N                N     float Pwr     max. wheel-rail contact force
rail_displacement_m            m     float Zr      max. |rail displacement| at mid-track
rail_acceleration_m_s2         m/s^2 float Ar      max. |rail acceleration|
rail_sleeper_force_N           N     float Frs     max. |rail-sleeper force|
wheel_displacement_relative_m  m     float Zw-Z0   max. |wheel displacement - profile under it|
contact_force_increment_N      N     float dP      max. contact force - static wheel load
rail_displacement_relative_m   m     float Zr-Zr,g max. |rail displacement - self-weight value|
rail_sleeper_force_increment_N N     float dFrs    max. rail-sleeper force - max. quasi-static one
""")
_EXTRA_OUTPUTS = _columns("""
dynamic_factor  -  float  .  peak contact force / static wheel load
""")

#: Every column of the table by name.
COLUMNS: dict[str, Column] = {c.name: c for group in (
    _IDENTITY, _FACTORS, _INPUTS, _SETTINGS, _OUTPUTS, _EXTRA_OUTPUTS) for c in group}

#: Identity columns of the study table.
IDENTITY_COLUMNS = tuple(c.name for c in _IDENTITY)
#: Factor columns of the study table (labels; extra user labels follow them).
FACTOR_COLUMNS = tuple(c.name for c in _FACTORS)
#: The paper's eight network inputs (section 3.2), named with units.
INPUT_COLUMNS = tuple(c.name for c in _INPUTS)
#: Solver-setting columns of the study table.
SETTING_COLUMNS = tuple(c.name for c in _SETTINGS)
#: The outputs: the keys of :meth:`railviz.Result.maxima`.
OUTPUT_COLUMNS = MAXIMA_KEYS
#: Extra output kept beside the six maxima: peak contact force / static wheel load [-].
EXTRA_OUTPUT_COLUMNS = tuple(c.name for c in _EXTRA_OUTPUTS)
#: Column names a user label may not take (identity, inputs, settings, outputs); the factor
#: columns may be relabelled, with a value of the column's type.
RESERVED_LABELS = frozenset(("key", *IDENTITY_COLUMNS, *INPUT_COLUMNS, *SETTING_COLUMNS,
                             *OUTPUT_COLUMNS, *EXTRA_OUTPUT_COLUMNS))

TEXT_COLUMNS = tuple(n for n, c in COLUMNS.items() if c.dtype == "str")
INTEGER_COLUMNS = tuple(n for n, c in COLUMNS.items() if c.dtype == "int")
FLOAT_COLUMNS = tuple(n for n, c in COLUMNS.items() if c.dtype == "float")


def table_columns(extra_labels=()) -> list[str]:
    """Column order of the study table, with extra user labels after the factors."""
    return [*IDENTITY_COLUMNS, *FACTOR_COLUMNS, *extra_labels, *INPUT_COLUMNS,
            *SETTING_COLUMNS, *OUTPUT_COLUMNS, *EXTRA_OUTPUT_COLUMNS]


def unit(name: str) -> str:
    """Unit of a column (``"-"`` for text, dimensionless and unknown columns)."""
    column = COLUMNS.get(name)
    return column.unit if column else "-"


def symbol(name: str) -> str:
    """The paper's symbol of a column, or the name itself when it has none."""
    column = COLUMNS.get(name)
    return column.symbol if column and column.symbol else name
