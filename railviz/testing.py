"""Helpers for tests, benchmarks and examples (not part of the analyses).

* :func:`synthetic_study_table` -- a study table whose outputs are a known function of the
  inputs, on the paper's factorial design or on independently drawn inputs.
* :func:`glorot_init` -- the initial weights the ANN trainer draws (to start another trainer,
  e.g. scikit-learn's, from the same point).
* :func:`ishigami` -- the Ishigami function, the usual check of Sobol estimators, with its
  closed-form indices :func:`ishigami_indices` and its input ranges :data:`ISHIGAMI_PROBLEM`.

References
----------
Ishigami, T., Homma, T. (1990). An importance quantification technique in uncertainty analysis
for computer models. Proceedings of ISUMA '90, 398-403.
Sobol', I. M., Levitan, Y. L. (1999). On the use of variance reducing multipliers in Monte Carlo
computations of a global sensitivity index. Computer Physics Communications 117, 52-61.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd

from railviz._validation import check_integer
from railviz.units import kmh_to_m_s, m_s_to_kmh
from railviz.sensitivity._trainer import glorot_init
from railviz.sensitivity._vocabulary import (
    ABSOLUTE_OUTPUTS,
    DYNAMIC_OUTPUTS,
    INPUTS,
    PAPER_LEVELS,
    paper_input_ranges,
)

__all__ = ["synthetic_study_table", "glorot_init", "ishigami", "ishigami_indices",
           "ISHIGAMI_PROBLEM"]

#: Every output column a synthetic table carries (the same response in each).
SYNTHETIC_OUTPUTS = tuple(dict.fromkeys((*DYNAMIC_OUTPUTS, *ABSOLUTE_OUTPUTS, "dynamic_factor")))


def _factorial_rows() -> list[dict]:
    names = list(PAPER_LEVELS)
    rows = []
    for k, combo in enumerate(itertools.product(*(PAPER_LEVELS[f] for f in names))):
        row = dict(case_id=f"case-{k:03d}", **dict(zip(names, combo)))
        for f, level in zip(names, combo):
            row.update(PAPER_LEVELS[f][level])
        row["speed_m_s"] = kmh_to_m_s(row["speed_kmh"])
        row["track"] = f"uic60-{row['fastener']}-{row['ground']}"
        rows.append(row)
    return rows


def _independent_rows(n_cases: int, rng: np.random.Generator) -> list[dict]:
    rows = []
    for k in range(n_cases):
        row = dict(case_id=f"case-{k:03d}")
        for name, (lo, hi) in paper_input_ranges().items():
            row[name] = float(rng.uniform(lo, hi))
        row["irregularity_code"] = int(rng.integers(1, 3))
        row["speed_kmh"] = m_s_to_kmh(row["speed_m_s"])
        rows.append(row)
    return rows


def synthetic_study_table(response, *, design: str = "factorial", n_cases: int = 64,
                          n_samples: int = 1, noise: float = 0.0, seed: int = 0) -> pd.DataFrame:
    """A study table with the columns of docs/api.md whose outputs are a known function.

    Parameters
    ----------
    response : callable
        ``response(x) -> ndarray`` where ``x`` maps each input column to its values divided by
        their maximum over the design (the networks' normalisation) [-]; every output column
        (absolute and dynamic) is this response with its own noise.
    design : {"factorial", "independent"}
        ``"factorial"``: the paper's 64 cases (Tables 3-4, 54/72/108/144 km/h), inputs tied in
        pairs by their factor. ``"independent"``: ``n_cases`` cases with every input drawn
        independently and uniformly over the paper's ranges (irregularity code 1 or 2).
    n_cases : int
        Cases of the independent design.
    n_samples : int
        Rows per case (Monte Carlo samples; the noise differs between them).
    noise : float
        Relative Gaussian noise on the outputs (standard deviation / output) [-].
    seed : int
        Seed of the noise and of the independent design.

    Returns
    -------
    DataFrame
        Identity, factor and input columns and every output column.
    """
    rng = np.random.default_rng(seed)
    if design == "factorial":
        rows = _factorial_rows()
    elif design == "independent":
        rows = _independent_rows(check_integer("n_cases", n_cases, 2), rng)
    else:
        raise ValueError(f"design must be 'factorial' or 'independent', got {design!r}")
    base = pd.DataFrame(rows)
    x = {c: base[c].to_numpy(dtype=float) / base[c].abs().max() for c in INPUTS}
    y = np.asarray(response(x), dtype=float) * np.ones(len(base))
    parts = []
    for s in range(check_integer("n_samples", n_samples, 1)):
        df = base.copy()
        df.insert(1, "sample", s)
        df.insert(2, "seed", s + 1)
        df.insert(3, "status", "ok")
        df.insert(4, "error", "")
        for out in SYNTHETIC_OUTPUTS:
            df[out] = y * (1.0 + noise * rng.standard_normal(len(df)))
        parts.append(df)
    return pd.concat(parts, ignore_index=True)


#: Inputs of :func:`ishigami`: three independent uniforms on [-pi, pi] (a SALib problem).
ISHIGAMI_PROBLEM = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-math.pi, math.pi]] * 3}


def ishigami(X, a: float = 7.0, b: float = 0.1) -> np.ndarray:
    """The Ishigami function ``sin x1 + a sin^2 x2 + b x3^4 sin x1``.

    Parameters
    ----------
    X : array_like, shape (n, 3)
        Points of ``[-pi, pi]^3`` [-].
    a, b : float
        Coefficients [-] (7 and 0.1 in the literature).

    Returns
    -------
    ndarray, shape (n,)
        The function's values [-].
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != 3:
        raise ValueError(f"X must be an (n, 3) array, got shape {X.shape}")
    return np.sin(X[:, 0]) + a * np.sin(X[:, 1]) ** 2 + b * X[:, 2] ** 4 * np.sin(X[:, 0])


def ishigami_indices(a: float = 7.0, b: float = 0.1) -> dict:
    """Closed-form first-order and total Sobol indices of :func:`ishigami`.

    With ``x_i`` uniform on ``[-pi, pi]`` the variance splits into
    ``V1 = (1 + b pi^4 / 5)^2 / 2``, ``V2 = a^2 / 8`` and the interaction
    ``V13 = b^2 pi^8 (1/18 - 1/50)``; ``x2`` and ``x3`` do not interact with anything else.

    Parameters
    ----------
    a, b : float
        Coefficients of the function [-].

    Returns
    -------
    dict
        ``{"S1": array(3), "ST": array(3), "variance": float}`` (indices [-], variance [-]).
        For a = 7, b = 0.1: S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437).
    """
    v1 = 0.5 * (1.0 + b * math.pi**4 / 5.0) ** 2
    v2 = a**2 / 8.0
    v13 = b**2 * math.pi**8 * (1.0 / 18.0 - 1.0 / 50.0)
    v = v1 + v2 + v13
    return {"S1": np.array([v1, v2, 0.0]) / v, "ST": np.array([v1 + v13, v2, v13]) / v,
            "variance": v}
