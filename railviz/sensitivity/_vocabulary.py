"""Names shared by every sensitivity analysis: inputs, outputs, factors, the paper's levels.

A leaf module (it imports nothing else from :mod:`railviz.sensitivity`), so that the ANN and the
Sobol analyses can both use it without importing each other.

* :data:`INPUTS` -- the paper's eight network inputs (section 3.2) as study-table columns, with
  their symbols (:data:`INPUT_SYMBOLS`), labels and units.
* :data:`ABSOLUTE_OUTPUTS` -- the six maxima as the paper defines them; :data:`DYNAMIC_OUTPUTS`
  -- the same six with the trivial parts removed (the irregularity from the wheel displacement,
  the self-weight settlement from the rail displacement, the static loads from the forces).
  :data:`OUTPUTS` (the default of the analyses) is the dynamic set.
* :data:`FACTORS`, :data:`INPUTS_OF_FACTOR`, :data:`CONFOUNDED_PAIRS` -- the five factors of the
  paper's full factorial and the pairs of inputs each one ties together.
* :func:`paper_input_ranges` -- the span of each input over the paper's Tables 3-4 and speeds.
* :func:`prepare_table` -- the rows of a study table the analyses use, one per case.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from railviz.result import ABSOLUTE_OUTPUTS, DYNAMIC_OUTPUTS
from railviz.studies import schema
from railviz.studies.case import INPUT_COLUMNS
from railviz.studies.design import paper_factorial
from railviz.units import kmh_to_m_s

__all__ = [
    "INPUTS",
    "INPUT_SYMBOLS",
    "INPUT_LABELS",
    "INPUT_UNITS",
    "ABSOLUTE_OUTPUTS",
    "DYNAMIC_OUTPUTS",
    "OUTPUTS",
    "OUTPUT_SETS",
    "OUTPUT_SYMBOLS",
    "OUTPUT_LABELS",
    "GROUPS",
    "FACTORS",
    "INPUTS_OF_FACTOR",
    "FACTOR_LABELS",
    "CONFOUNDED_PAIRS",
    "PAPER_LEVELS",
    "paper_input_ranges",
    "resolve_outputs",
    "prepare_table",
]

#: The paper's eight network inputs (section 3.2), as study-table columns.
INPUTS: tuple[str, ...] = INPUT_COLUMNS
#: The paper's symbol of each input (from the study table's schema).
INPUT_SYMBOLS = {name: schema.symbol(name) for name in INPUTS}
INPUT_LABELS = {
    "speed_m_s": "speed V",
    "rail_pad_damping_N_s_m": "fastener damping Cp",
    "rail_pad_stiffness_N_m": "fastener stiffness Kp",
    "vehicle_mass_kg": "vehicle mass Mv",
    "secondary_stiffness_N_m": "suspension stiffness Ks2",
    "subgrade_stiffness_N_m": "ground stiffness Kf",
    "subgrade_damping_N_s_m": "ground damping Cf",
    "irregularity_code": "irregularity Irr",
}
#: The unit of each input (from the study table's schema, which reads the models' declarations).
INPUT_UNITS = {name: schema.unit(name) for name in INPUTS}

#: The default outputs of the analyses: the maxima that carry the dynamics.
OUTPUTS: tuple[str, ...] = DYNAMIC_OUTPUTS
#: Named output sets of ``railviz sensitivity --outputs``.
OUTPUT_SETS: dict[str, tuple[str, ...]] = {"absolute": ABSOLUTE_OUTPUTS, "dynamic": DYNAMIC_OUTPUTS}
OUTPUT_SYMBOLS = {
    "wheel_displacement_m": "Zw",
    "wheel_acceleration_m_s2": "Aw",
    "contact_force_N": "Pwr",
    "rail_displacement_m": "Zr",
    "rail_acceleration_m_s2": "Ar",
    "rail_sleeper_force_N": "Frs",
    "wheel_displacement_relative_m": "Zw−Z0",
    "rail_displacement_relative_m": "ΔZr",
    "contact_force_increment_N": "ΔPwr",
    "rail_sleeper_force_increment_N": "ΔFrs",
    "dynamic_factor": "Pmax/Pst",
}
OUTPUT_LABELS = {
    "wheel_displacement_m": "max. wheel displacement [m]",
    "wheel_acceleration_m_s2": "max. wheel acceleration [m/s²]",
    "contact_force_N": "max. wheel–rail force [N]",
    "rail_displacement_m": "max. rail displacement [m]",
    "rail_acceleration_m_s2": "max. rail acceleration [m/s²]",
    "rail_sleeper_force_N": "max. rail–sleeper force [N]",
    "wheel_displacement_relative_m": "max. wheel displacement relative to the profile [m]",
    "rail_displacement_relative_m": "max. rail displacement from the self-weight state [m]",
    "contact_force_increment_N": "max. wheel–rail force increment over static [N]",
    "rail_sleeper_force_increment_N": "max. rail–sleeper force increment over quasi-static [N]",
    "dynamic_factor": "max. wheel–rail force / static load [-]",
}
#: The paper's Figure 12 groups. The irregularity ("track conditions") counts as track.
GROUPS: dict[str, tuple[str, ...]] = {
    "vehicle": ("vehicle_mass_kg", "secondary_stiffness_N_m"),
    "track": ("rail_pad_stiffness_N_m", "rail_pad_damping_N_s_m", "irregularity_code"),
    "speed": ("speed_m_s",),
    "ground": ("subgrade_stiffness_N_m", "subgrade_damping_N_s_m"),
}
#: The five factors of the paper's full factorial (study-table columns).
FACTORS: tuple[str, ...] = ("vehicle", "fastener", "ground", "irregularity", "speed_kmh")
#: Which of the eight inputs each factorial factor sets (the pairs the factorial ties together).
INPUTS_OF_FACTOR: dict[str, tuple[str, ...]] = {
    "vehicle": ("vehicle_mass_kg", "secondary_stiffness_N_m"),
    "fastener": ("rail_pad_stiffness_N_m", "rail_pad_damping_N_s_m"),
    "ground": ("subgrade_stiffness_N_m", "subgrade_damping_N_s_m"),
    "irregularity": ("irregularity_code",),
    "speed_kmh": ("speed_m_s",),
}
FACTOR_LABELS = {
    "vehicle": "vehicle (Mv, Ks2)",
    "fastener": "fastener (Kp, Cp)",
    "ground": "ground (Kf, Cf)",
    "irregularity": "irregularity (Irr)",
    "speed_kmh": "speed (V)",
}
#: Inputs that the paper's factorial always changes together: no analysis of that design can
#: tell the two members of a pair apart.
CONFOUNDED_PAIRS: tuple[tuple[str, str], ...] = tuple(
    v for v in INPUTS_OF_FACTOR.values() if len(v) == 2)

def _paper_levels() -> dict:
    """Factor -> level -> the inputs it sets, read from the cases of the paper's factorial."""
    levels: dict[str, dict] = {factor: {} for factor in FACTORS}
    for case in paper_factorial(n_modes=None):
        labels, inputs = case.factor_labels(), case.inputs()
        for factor in FACTORS:
            levels[factor][labels[factor]] = {
                name: inputs[name] for name in INPUTS_OF_FACTOR[factor] if name != "speed_m_s"}
    return levels


#: The paper's factorial levels (Tables 3-4) as the study table records them [SI units],
#: from the presets and the spectrum registry (through the factorial's cases), so the values
#: are declared once.
PAPER_LEVELS = _paper_levels()


def paper_input_ranges() -> dict[str, tuple[float, float]]:
    """Span (low, high) of each of :data:`INPUTS` over the paper's factorial [SI units].

    Returns
    -------
    dict
        Input column -> (min, max) over :data:`PAPER_LEVELS` (Tables 3-4) and the speeds
        54-144 km/h; the irregularity code spans (1, 2).
    """
    ranges: dict[str, tuple[float, float]] = {}
    for levels in PAPER_LEVELS.values():
        for values in levels.values():
            for name, v in values.items():
                lo, hi = ranges.get(name, (np.inf, -np.inf))
                ranges[name] = (min(lo, float(v)), max(hi, float(v)))
    speeds = [kmh_to_m_s(float(s)) for s in PAPER_LEVELS["speed_kmh"]]
    ranges["speed_m_s"] = (min(speeds), max(speeds))
    return {name: ranges[name] for name in INPUTS}


def resolve_outputs(spec: str | Sequence[str] | None) -> tuple[str, ...]:
    """Output columns from a set name (``"absolute"``, ``"dynamic"``) or a list of names.

    Parameters
    ----------
    spec : str, sequence of str or None
        ``None`` -> :data:`OUTPUTS` (the dynamic set). A sequence may mix set names and columns.

    Returns
    -------
    tuple of str
        Output columns, duplicates removed, in the order given.
    """
    if spec is None:
        return OUTPUTS
    items = (spec,) if isinstance(spec, str) else tuple(spec)
    out: list[str] = []
    for item in items:
        out.extend(OUTPUT_SETS.get(item, (item,)))
    out = list(dict.fromkeys(out))
    if not out:
        raise ValueError("outputs must name at least one output column or set, got none")
    return tuple(out)


def prepare_table(table: pd.DataFrame, inputs: Sequence[str] = INPUTS,
                  outputs: Sequence[str] = OUTPUTS) -> pd.DataFrame:
    """The rows of a study table the analyses use, one per case.

    Keeps rows with ``status == "ok"`` (all rows if there is no ``status`` column) and finite
    inputs and outputs; averages Monte Carlo samples of the same ``case_id``.

    Parameters
    ----------
    table : DataFrame
        Study table (docs/api.md, "Study table").
    inputs, outputs : sequence of str
        Columns needed.

    Returns
    -------
    DataFrame
        ``case_id`` (if present) and the ``inputs`` and ``outputs`` columns.

    Raises
    ------
    ValueError
        If a column is missing or fewer than 8 usable cases remain.
    """
    if not isinstance(table, pd.DataFrame):
        raise ValueError(f"table must be a pandas DataFrame, got {type(table).__name__}")
    missing = [c for c in (*inputs, *outputs) if c not in table.columns]
    if missing:
        hint = ""
        if set(missing) & set(DYNAMIC_OUTPUTS):
            hint = (" (a study run before the dynamic outputs existed: run it again, or analyse "
                    "the absolute maxima with --outputs absolute)")
        raise ValueError(f"the study table lacks the column(s) {missing}{hint}; see docs/api.md, "
                         "'Study table'")
    df = table
    if "status" in df.columns:
        df = df[df["status"].astype(str) == "ok"]
    cols = [*inputs, *outputs]
    values = df[cols].apply(pd.to_numeric, errors="coerce")
    finite = np.isfinite(values.to_numpy(dtype=float)).all(axis=1)
    df = df.loc[finite]
    if "case_id" in df.columns and df["case_id"].duplicated().any():
        df = df.groupby("case_id", sort=True)[cols].mean().reset_index()
    else:
        df = df[[c for c in df.columns if c in ("case_id",)] + cols].reset_index(drop=True)
    if len(df) < 8:
        raise ValueError(f"need at least 8 usable cases (status 'ok', finite values), got {len(df)}")
    return df
