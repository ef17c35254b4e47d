"""Ensembles of networks: Table 6's filter, the draws, training, contributions, recurrence.

The shared machinery of :func:`railviz.sensitivity.ann_sensitivity` and of the calibration
cases (:mod:`railviz.sensitivity.calibration`): both train ensembles on the same normalised
inputs and condense them the same way.
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from railviz._validation import check_integer, check_positive

from ._trainer import MAX_ITERATIONS, MAX_NETWORKS, MLP, glorot_init, train_mlps
from ._vocabulary import GROUPS, INPUT_SYMBOLS, INPUTS_OF_FACTOR
from .importance import garson, olden_ranking, olden_share
from .recurrence import rank_inputs, recurrence

__all__ = [
    "METHODS",
    "DEFAULT_METHOD",
    "Admissibility",
    "TABLE6",
    "TABLE6_TWO_SIDED",
    "READINGS",
    "EnsembleTarget",
    "ensemble_settings",
    "run_ensembles",
    "condense",
]

#: Contribution measures computed for every network: Garson in Goh's form (the default),
#: Garson in the classic NeuralNetTools form, and Olden's signed connection weights.
METHODS: tuple[str, ...] = ("garson", "garson_classic", "olden")
#: The measure the hierarchies, groups and comparisons use unless told otherwise.
DEFAULT_METHOD = "garson"
_SIGNED = {"olden"}


@dataclass(frozen=True)
class Admissibility:
    """Admissibility ranges of a trained network (the paper's Table 6).

    RMS errors are on the normalised output [-]; correlations are Pearson's coefficient between
    prediction and target [-]. A network is kept when all four values lie in their closed ranges.

    Attributes
    ----------
    train_rmse, test_rmse, train_corr, test_corr : (float, float)
        Closed ranges (low, high).
    reading : str
        Name of the reading, reported with the result.
    """

    train_rmse: tuple[float, float] = (0.0, 0.10)
    test_rmse: tuple[float, float] = (0.0, 0.12)
    train_corr: tuple[float, float] = (0.5, 1.0)
    test_corr: tuple[float, float] = (0.5, 1.0)
    reading: str = "acceptable"

    def check(self, train_rmse, test_rmse, train_corr, test_corr) -> np.ndarray:
        """Boolean array: which networks are admissible (NaN is never admissible)."""
        ok = np.ones(np.shape(train_rmse), dtype=bool)
        for vals, (lo, hi) in (
            (train_rmse, self.train_rmse),
            (test_rmse, self.test_rmse),
            (train_corr, self.train_corr),
            (test_corr, self.test_corr),
        ):
            v = np.asarray(vals, dtype=float)
            ok &= np.isfinite(v) & (v >= lo) & (v <= hi)
        return ok


#: Table 6 read as acceptable values (the default): upper bounds on the RMS errors, lower
#: bounds on the correlations.
TABLE6 = Admissibility()
#: Table 6 read literally as two-sided ranges: also rejects RMS errors below 0.02.
TABLE6_TWO_SIDED = Admissibility((0.02, 0.10), (0.02, 0.12), (0.5, 1.0), (0.5, 1.0), "two-sided")
#: The readings of Table 6 by name.
READINGS = {"acceptable": TABLE6, "two-sided": TABLE6_TWO_SIDED}


@dataclass(frozen=True)
class EnsembleTarget:
    """One response an ensemble of networks is trained on.

    Attributes
    ----------
    name : str
        Output column or calibration case.
    y : ndarray, shape (n_cases,) or (n_networks, n_cases)
        Targets, already normalised [-]; one row per network when each network has its own
        (the permuted null).
    """

    name: str
    y: np.ndarray


@dataclass(frozen=True)
class _Ensemble:
    """Networks of one target with their metrics and contributions (internal)."""

    name: str
    plans: list
    models: list
    metrics: np.ndarray  # (n, 4): train/test RMSE, train/test correlation
    contributions: dict  # method -> (n, n_inputs)
    finite: np.ndarray


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    if a.size < 2 or np.std(a) == 0.0 or np.std(b) == 0.0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def _as_range(name: str, value, integer: bool = False, high: float | None = None):
    if np.isscalar(value):
        value = (value, value)
    lo, hi = value
    if integer:
        lo, hi = check_integer(f"{name}[0]", lo, 0), check_integer(f"{name}[1]", hi, 0)
    else:
        lo, hi = check_positive(f"{name}[0]", lo), check_positive(f"{name}[1]", hi)
    if hi < lo:
        raise ValueError(f"{name} must be (low, high) with low <= high, got {value!r}")
    if high is not None and hi > high:
        raise ValueError(f"{name} must not exceed {high}, got {value!r}")
    return lo, hi


def ensemble_settings(n_networks, iterations, hidden_layers, hidden_units, learning_rate,
                       momentum, output_activation, min_group, min_share, percentiles) -> dict:
    """Validated ensemble settings; every bound is checked before anything is allocated."""
    n_networks = check_integer("n_networks", n_networks, 1, MAX_NETWORKS)
    it = _as_range("iterations", iterations, integer=True, high=MAX_ITERATIONS)
    hl = _as_range("hidden_layers", hidden_layers, integer=True, high=5)
    hu = _as_range("hidden_units", hidden_units, integer=True, high=64)
    if hl[0] < 1 or hu[0] < 1:
        raise ValueError(f"hidden_layers and hidden_units must be at least 1, got {hidden_layers!r}"
                         f" and {hidden_units!r}")
    lr = _as_range("learning_rate", learning_rate)
    if not 0.0 <= momentum < 1.0:
        raise ValueError(f"momentum must be in [0, 1), got {momentum!r}")
    if output_activation not in ("linear", "sigmoid"):
        raise ValueError(f"output_activation must be 'linear' or 'sigmoid', got {output_activation!r}")
    min_group = check_integer("min_group", min_group, 1)
    if not 0.0 <= min_share <= 1.0:
        raise ValueError(f"min_share must be in [0, 1], got {min_share!r}")
    p_lo, p_hi = percentiles
    if not 0.0 <= p_lo < p_hi <= 100.0:
        raise ValueError(f"percentiles must be (low, high) in [0, 100] with low < high, got {percentiles!r}")
    return dict(n_networks=n_networks, iterations=it, hidden_layers=hl, hidden_units=hu,
                learning_rate=lr, momentum=float(momentum), output_activation=output_activation,
                min_group=min_group, min_share=float(min_share), percentiles=(p_lo, p_hi))


def _plan(target: EnsembleTarget, n_cases: int, n_inputs: int, n_test: int, st: dict,
          seed: int) -> list[dict]:
    """Architectures, learning rates, iterations, splits and initial weights of one ensemble."""
    from sklearn.model_selection import train_test_split

    rng = np.random.default_rng([seed, zlib.crc32(target.name.encode())])
    Y = np.atleast_2d(target.y)
    plans = []
    for k in range(st["n_networks"]):
        n_hidden = int(rng.integers(st["hidden_layers"][0], st["hidden_layers"][1] + 1))
        widths = tuple(int(v) for v in rng.integers(st["hidden_units"][0], st["hidden_units"][1] + 1,
                                                    size=n_hidden))
        lr = float(rng.uniform(*st["learning_rate"]))
        its = int(rng.integers(st["iterations"][0], st["iterations"][1] + 1))
        split_seed = int(rng.integers(2**32))
        tr, te = train_test_split(np.arange(n_cases), test_size=n_test, random_state=split_seed)
        w, b = glorot_init([n_inputs, *widths, 1], rng)
        plans.append(dict(target=target.name, network=k, y=Y[k % Y.shape[0]], hidden=widths,
                          lr=lr, its=its, train=np.sort(tr), test=np.sort(te),
                          init=MLP(tuple(w), tuple(b), st["output_activation"])))
    return plans


def _evaluate(name: str, plans: list, models: list, X: np.ndarray) -> _Ensemble:
    from sklearn.metrics import root_mean_squared_error

    metrics, finite = [], []
    for p, net in zip(plans, models):
        pred = net.predict(X)
        ok = bool(np.all(np.isfinite(pred))) and all(np.all(np.isfinite(w)) for w in net.weights)
        finite.append(ok)
        ytr, yte = p["y"][p["train"]], p["y"][p["test"]]
        ptr, pte = pred[p["train"]], pred[p["test"]]
        metrics.append((
            root_mean_squared_error(ytr, ptr) if ok else np.nan,
            root_mean_squared_error(yte, pte) if ok else np.nan,
            _corr(ptr, ytr) if ok else np.nan,
            _corr(pte, yte) if ok else np.nan,
        ))
    n_in = X.shape[1]
    nan = np.full(n_in, np.nan)
    contributions = {
        "garson": np.array([garson(n.weights) if ok else nan for n, ok in zip(models, finite)]),
        "garson_classic": np.array([garson(n.weights, form="classic") if ok else nan
                                    for n, ok in zip(models, finite)]),
        "olden": np.array([olden_share(n.weights) if ok else nan for n, ok in zip(models, finite)]),
    }
    return _Ensemble(name, plans, models, np.array(metrics, dtype=float).reshape(-1, 4),
                     contributions, np.array(finite, dtype=bool))


def run_ensembles(X: np.ndarray, targets: Sequence[EnsembleTarget], *, seed: int = 0,
                  n_test: int | None = None, progress: bool = False, n_threads: int | None = None,
                  settings: Mapping | None = None, precision: str = "float32") -> list:
    """Train one ensemble per target on the same normalised inputs, all in one trainer call.

    Parameters
    ----------
    X : ndarray, shape (n_cases, n_inputs)
        Normalised inputs [-].
    targets : sequence of EnsembleTarget
        The responses; each draws its networks from a stream seeded by ``seed`` and its name.
    seed : int
        Seed of every draw.
    n_test : int, optional
        Test cases per network (default ``round(6/64 * n_cases)``, at least 3).
    progress : bool
        tqdm progress bar over the networks.
    n_threads : int, optional
        Training threads (default: the CPUs available).
    settings : mapping, optional
        Ensemble settings as returned by the internal validator (from :func:`ann_sensitivity`).
    precision : {"float32", "float64"}
        Arithmetic of the training passes (:func:`railviz.sensitivity.train_mlps`).

    Returns
    -------
    list
        One internal ensemble record per target (networks, metrics, contributions).
    """
    st = dict(settings) if settings is not None else ensemble_settings(
        60, (100_000, 200_000), (1, 3), (5, 9), (0.01, 0.1), 0.8, "linear", 5, 0.2, (5.0, 95.0))
    n_cases, n_in = X.shape
    if n_test is None:
        n_test = max(3, int(round(n_cases * 6 / 64)))
    n_test = check_integer("n_test", n_test, 1, n_cases - 2)
    plans = [p for t in targets for p in _plan(t, n_cases, n_in, n_test, st, seed)]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(plans), desc="training networks", unit="net")
    try:
        models = train_mlps(
            X, np.stack([p["y"] for p in plans]), [p["hidden"] for p in plans],
            [p["lr"] for p in plans], [p["its"] for p in plans], momentum=st["momentum"],
            output_activation=st["output_activation"], train_indices=[p["train"] for p in plans],
            initial=[p["init"] for p in plans], n_threads=n_threads,
            progress=bar.update if bar is not None else None, precision=precision,
        )
    finally:
        if bar is not None:
            bar.close()
    out = []
    for t in targets:
        idx = [i for i, p in enumerate(plans) if p["target"] == t.name]
        out.append(_evaluate(t.name, [plans[i] for i in idx], [models[i] for i in idx], X))
    return out


def _summary_row(ens: _Ensemble, reading: Admissibility,
                 min_group: int) -> tuple[dict, np.ndarray]:
    acc = TABLE6.check(*ens.metrics.T) & ens.finite
    two = TABLE6_TWO_SIDED.check(*ens.metrics.T) & ens.finite
    chosen = reading.check(*ens.metrics.T) & ens.finite
    n, k = len(chosen), int(chosen.sum())
    status, message = "ok", ""
    if k == 0:
        status = "no admissible network"
        message = (f"{ens.name}: no network passed Table 6 ({reading.reading} reading); "
                   "no ANN hierarchy for this output")
    elif k < min_group:
        status = "too few admissible networks"
        message = (f"{ens.name}: only {k} of {n} networks passed Table 6 ({reading.reading} "
                   f"reading), fewer than the {min_group} a hierarchy needs; no ANN hierarchy "
                   "for this output")
    return dict(output=ens.name, n_networks=n, n_admissible=k, share_kept=k / n,
                share_kept_acceptable=float(acc.mean()), share_kept_two_sided=float(two.mean()),
                reading=reading.reading, status=status, message=message), chosen


def _hierarchy(ens: _Ensemble, kept: np.ndarray, used: Sequence[str], st: dict, base: dict):
    """Tidy rows of one output: contributions, groups, factor means; and the group members."""
    rows, group_rows, factor_rows, members = [], [], [], {}
    for method in METHODS:
        C = ens.contributions[method][kept]
        signed = method in _SIGNED
        ranks = olden_ranking(C) if signed else rank_inputs(C)
        rec = recurrence(ranks, C, min_group=st["min_group"], min_share=st["min_share"],
                         percentiles=st["percentiles"])
        members[method] = set(kept[rec.members].tolist())
        order = np.argsort(-np.abs(rec.mean), kind="stable")
        rank = np.empty(len(used), dtype=int)
        rank[order] = np.arange(1, len(used) + 1)
        extra = dict(group_size=rec.count, group_required=rec.required,
                     ranking_depth=rec.depth, recurrence_rule=rec.rule)
        for j, name in enumerate(used):
            rows.append(dict(base, input=name, symbol=INPUT_SYMBOLS.get(name, name), method=method,
                             value=rec.mean[j], low=rec.low[j], high=rec.high[j], rank=int(rank[j]),
                             all_mean=rec.all_mean[j], all_low=rec.all_low[j],
                             all_high=rec.all_high[j], **extra))
        G = np.abs(C[rec.members]) if signed else C[rec.members]
        for kind, mapping, agg, sink in (("group", GROUPS, np.sum, group_rows),
                                         ("factor", INPUTS_OF_FACTOR, np.mean, factor_rows)):
            for gname, gcols in mapping.items():
                cols = [used.index(c) for c in gcols if c in used]
                if not cols:
                    continue
                vals = agg(G[:, cols], axis=1)
                lo, hi = np.percentile(vals, st["percentiles"])
                sink.append({"output": base["output"], kind: gname, "method": method,
                             "value": float(vals.mean()), "low": float(lo), "high": float(hi),
                             "group_size": rec.count})
    factors = pd.DataFrame(factor_rows)
    if not factors.empty:
        factors["rank"] = factors.groupby("method")["value"].rank(ascending=False, method="min").astype(int)
    return rows, group_rows, factors, members


def _network_rows(ens: _Ensemble, chosen, acc, two, members, used) -> tuple[list, list]:
    net_rows, contrib_rows = [], []
    for local, p in enumerate(ens.plans):
        m = ens.metrics[local]
        net_rows.append(dict(
            output=ens.name, network=p["network"],
            hidden_layers="-".join(str(h) for h in p["hidden"]), n_hidden_layers=len(p["hidden"]),
            learning_rate=p["lr"], iterations=p["its"], train_rmse=m[0], test_rmse=m[1],
            train_corr=m[2], test_corr=m[3], admissible=bool(chosen[local]),
            admissible_acceptable=bool(acc[local]), admissible_two_sided=bool(two[local]),
            **{f"in_group_{meth}": local in members.get(meth, ()) for meth in METHODS},
            test_cases=" ".join(str(int(t)) for t in p["test"]),
        ))
        for method in METHODS:
            for j, name in enumerate(used):
                contrib_rows.append(dict(output=ens.name, network=p["network"], method=method,
                                         input=name, value=ens.contributions[method][local, j]))
    return net_rows, contrib_rows


def condense(ensembles, used, st, reading: Admissibility) -> dict:
    """All tables of the result from the trained ensembles of the outputs."""
    tables = {k: [] for k in ("contributions", "groups", "factors", "summary", "networks",
                              "network_contributions")}
    for ens in ensembles:
        srow, chosen = _summary_row(ens, reading, st["min_group"])
        tables["summary"].append(srow)
        acc = TABLE6.check(*ens.metrics.T) & ens.finite
        two = TABLE6_TWO_SIDED.check(*ens.metrics.T) & ens.finite
        members = {}
        if srow["status"] == "ok":
            kept = np.flatnonzero(chosen)
            base = dict(output=ens.name, n_networks=srow["n_networks"],
                        n_admissible=srow["n_admissible"], share_kept=srow["share_kept"])
            rows, grows, factors, members = _hierarchy(ens, kept, used, st, base)
            tables["contributions"] += rows
            tables["groups"] += grows
            tables["factors"].append(factors)
        nets, contribs = _network_rows(ens, chosen, acc, two, members, used)
        tables["networks"] += nets
        tables["network_contributions"] += contribs
    out = {k: pd.DataFrame(v, columns=_COLUMNS.get(k)) if not v else pd.DataFrame(v)
           for k, v in tables.items() if k != "factors"}
    factors = [f for f in tables["factors"] if not f.empty]
    out["factors"] = (pd.concat(factors, ignore_index=True) if factors
                      else pd.DataFrame(columns=_COLUMNS["factors"]))
    return out


#: Columns of the tables, so that an empty table (no output with a hierarchy) still has them.
_COLUMNS = {
    "contributions": ["output", "n_networks", "n_admissible", "share_kept", "input", "symbol",
                      "method", "value", "low", "high", "rank", "all_mean", "all_low",
                      "all_high", "group_size", "group_required", "ranking_depth",
                      "recurrence_rule"],
    "groups": ["output", "group", "method", "value", "low", "high", "group_size"],
    "factors": ["output", "factor", "method", "value", "low", "high", "group_size", "rank"],
}


