"""Calibration of the ANN method against the truth, on the study's own design.

Before the hierarchies of the real outputs are read, the same ensemble (same draws, same
filter, same recurrence) is trained on synthetic responses of the same cases whose drivers are
known, and on permuted outputs that no input explains:

* ``one driver`` -- the response is the speed alone, ``y = x_V^2``;
* ``one driver in a tied pair`` -- the vehicle mass alone, ``y = x_Mv``. In the paper's factorial
  the vehicle sets Mv *and* Ks2, so no method can tell them apart: the result is read for the
  pair (the factor "vehicle");
* ``two drivers`` -- ``y = x_V + x_Kf`` (speed and ground);
* ``interaction`` -- ``y = x_V x_Kp`` (speed and fastener, multiplied);
* ``null`` -- each network is trained on its own random permutation of the first output.

``x`` is each input divided by its maximum over the study (the networks' normalisation); 1 %
Gaussian noise (seeded) is added to the synthetic responses. The verdict of a case is read on
the factorial's factors (:data:`~railviz.sensitivity.FACTORS`), a tied pair being one item:
does the ANN put the true driver(s) first?

The **null floor** of a measure is the largest mean share any input (or factor, or Figure 12
group) receives from the null ensemble: what networks that learned nothing give an input. A
share at or below that line cannot be told from no effect. The null networks are not filtered
(most fail Table 6 by construction).
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ._ensemble import METHODS, Admissibility, EnsembleTarget, condense
from ._vocabulary import FACTORS, GROUPS, INPUT_SYMBOLS, INPUTS_OF_FACTOR

__all__ = ["CalibrationCase", "CALIBRATION_CASES", "CalibrationResult", "calibration_targets",
           "condense_calibration"]

_PREFIX = "calibration: "
_NOISE = 0.01


@dataclass(frozen=True)
class CalibrationCase:
    """A synthetic response with known drivers.

    One of :data:`CALIBRATION_CASES`: does the ANN put the true driver(s) first?

    Attributes
    ----------
    name : str
    description : str
        The formula, in the inputs' symbols.
    response : callable
        ``response(x) -> ndarray`` with ``x`` mapping input columns to normalised values [-].
    drivers : tuple of str
        The factorial factors the response depends on.
    """

    name: str
    description: str
    response: Callable
    drivers: tuple[str, ...]


CALIBRATION_CASES: tuple[CalibrationCase, ...] = (
    CalibrationCase("one driver", "y = V²", lambda x: x["speed_m_s"] ** 2, ("speed_kmh",)),
    CalibrationCase("one driver in a tied pair", "y = Mv (Mv and Ks2 tied by the vehicle)",
                    lambda x: x["vehicle_mass_kg"], ("vehicle",)),
    CalibrationCase("two drivers", "y = V + Kf",
                    lambda x: x["speed_m_s"] + x["subgrade_stiffness_N_m"], ("speed_kmh", "ground")),
    CalibrationCase("interaction", "y = V · Kp",
                    lambda x: x["speed_m_s"] * x["rail_pad_stiffness_N_m"], ("speed_kmh", "fastener")),
)
_NULL = "null"


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of the calibration ensembles.

    The verdict of every case and the null floor of every measure (module description).

    Attributes
    ----------
    summary : DataFrame
        Per case and method: ``case, description, truth, method, top_factor, top_input,
        drivers_first`` (the true driver factors are the top ones), ``n_admissible,
        share_kept, status``.
    factors : DataFrame
        ``case, factor, method, value, low, high, rank, group_size`` (factor means).
    contributions : DataFrame
        ``case, input, symbol, method, value, low, high, rank, group_size`` (inputs).
    null_floor : DataFrame
        ``method, item, value``: ``item`` is ``"input"``, ``"factor"`` or a Figure 12 group.
    """

    summary: pd.DataFrame
    factors: pd.DataFrame
    contributions: pd.DataFrame
    null_floor: pd.DataFrame

    def floor(self, method: str, item: str = "input") -> float:
        """The null floor of ``method`` for inputs, factors or one group [-] (NaN if absent)."""
        f = self.null_floor
        v = f[(f["method"] == method) & (f["item"] == item)]["value"]
        return float(v.iloc[0]) if len(v) else float("nan")


def calibration_targets(df: pd.DataFrame, used: Sequence[str], null_output: str,
                        n_networks: int, seed: int) -> list[EnsembleTarget]:
    """The synthetic and null targets on the cases of ``df`` (a prepared study table).

    Parameters
    ----------
    df : DataFrame
        One row per case (:func:`railviz.sensitivity.prepare_table`).
    used : sequence of str
        Input columns of the networks.
    null_output : str
        Output column permuted for the null.
    n_networks : int
        Networks per ensemble (one permutation each for the null).
    seed : int
        Seed of the noise and the permutations.

    Returns
    -------
    list of EnsembleTarget
    """
    x = {c: df[c].to_numpy(dtype=float) / np.max(np.abs(df[c].to_numpy(dtype=float)))
         for c in df.columns if c in set(INPUT_SYMBOLS)}
    rng = np.random.default_rng([seed, zlib.crc32(b"calibration")])
    targets = []
    for case in CALIBRATION_CASES:
        if not all(c in used for f in case.drivers for c in INPUTS_OF_FACTOR[f]):
            continue
        y = np.asarray(case.response(x), dtype=float)
        y = y * (1.0 + _NOISE * rng.standard_normal(y.size))
        targets.append(EnsembleTarget(_PREFIX + case.name, y / np.max(np.abs(y))))
    y0 = df[null_output].to_numpy(dtype=float)
    y0 = y0 / np.max(np.abs(y0)) if np.max(np.abs(y0)) > 0 else y0
    perms = np.stack([rng.permutation(y0) for _ in range(n_networks)])
    targets.append(EnsembleTarget(_PREFIX + _NULL, perms))
    return targets


def _null_floor(ens, used: Sequence[str]) -> pd.DataFrame:
    rows = []
    for method in METHODS:
        C = np.abs(ens.contributions[method][ens.finite])
        rows.append(dict(method=method, item="input", value=float(C.mean(axis=0).max())))
        fac = [C[:, [used.index(c) for c in cols if c in used]].mean(axis=1)
               for cols in INPUTS_OF_FACTOR.values() if any(c in used for c in cols)]
        rows.append(dict(method=method, item="factor", value=float(np.mean(fac, axis=1).max())))
        for g, cols in GROUPS.items():
            idx = [used.index(c) for c in cols if c in used]
            if idx:
                rows.append(dict(method=method, item=g, value=float(C[:, idx].sum(axis=1).mean())))
    return pd.DataFrame(rows)


def _verdicts(tables: dict, cases: dict) -> pd.DataFrame:
    rows = []
    for s in tables["summary"].itertuples():
        case = cases[s.output]
        for method in METHODS:
            top_f = top_i = ""
            first = False
            if s.status == "ok":
                f = tables["factors"]
                f = f[(f["output"] == s.output) & (f["method"] == method)].sort_values(
                    ["rank", "factor"])
                c = tables["contributions"]
                c = c[(c["output"] == s.output) & (c["method"] == method)].sort_values("rank")
                top_f, top_i = f["factor"].iloc[0], c["symbol"].iloc[0]
                first = set(f["factor"].iloc[: len(case.drivers)]) == set(case.drivers)
            rows.append(dict(case=case.name, description=case.description,
                             truth=" + ".join(case.drivers), method=method, top_factor=top_f,
                             top_input=top_i, drivers_first=bool(first),
                             n_admissible=s.n_admissible, share_kept=s.share_kept,
                             status=s.status))
    return pd.DataFrame(rows)


def condense_calibration(ensembles, used: Sequence[str], st: dict,
                         reading: Admissibility) -> CalibrationResult:
    """Condense the calibration ensembles (same filter and recurrence as the real outputs)."""
    by_name = {e.name: e for e in ensembles}
    null = by_name.pop(_PREFIX + _NULL)
    cases = {_PREFIX + c.name: c for c in CALIBRATION_CASES if _PREFIX + c.name in by_name}
    tables = condense(list(by_name.values()), used, st, reading)
    strip = {k: c.name for k, c in cases.items()}
    factors = tables["factors"].rename(columns={"output": "case"})
    factors["case"] = factors["case"].map(strip)
    contrib = tables["contributions"].rename(columns={"output": "case"})
    if not contrib.empty:
        contrib["case"] = contrib["case"].map(strip)
        contrib = contrib[["case", "input", "symbol", "method", "value", "low", "high", "rank",
                           "group_size"]]
    factors = factors[factors["factor"].isin(FACTORS)] if not factors.empty else factors
    return CalibrationResult(summary=_verdicts(tables, cases), factors=factors,
                             contributions=contrib, null_floor=_null_floor(null, used))
