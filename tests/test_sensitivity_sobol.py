"""Sobol indices: Ishigami against its analytic values, exact factorial ANOVA by hand."""

import itertools
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from railviz._validation import RailvizWarning
from railviz.sensitivity import (
    FACTORS,
    GROUPS,
    INPUTS,
    OUTPUTS,
    SaltelliDesign,
    analyze_saltelli,
    check_sobol_sizes,
    factorial_sobol,
    group_sobol,
    saltelli_design,
    input_bounds_from_table,
    paper_input_bounds,
    sobol_on_simulator,
)
from railviz.testing import synthetic_study_table
from railviz.sensitivity.sobol import SOBOL_ESTIMATORS, _case_terms, _weighted_indices
from railviz.testing import ISHIGAMI_PROBLEM as ISHIGAMI
from railviz.testing import ishigami, ishigami_indices

S1_EXACT = ishigami_indices()["S1"]
ST_EXACT = ishigami_indices()["ST"]


@pytest.fixture(scope="module", params=SOBOL_ESTIMATORS)
def ishigami_result(request):
    return sobol_on_simulator(ishigami, ISHIGAMI, n_base=2048, seed=1, outputs=("y",),
                              num_resamples=500, estimator=request.param)


def test_ishigami_indices_within_their_confidence_interval(ishigami_result):
    assert ishigami_result.settings["estimator"] in SOBOL_ESTIMATORS
    d = ishigami_result.indices
    for name, exact in (("S1", S1_EXACT), ("ST", ST_EXACT)):
        row = d[d["index"] == name].set_index("input").loc[["x1", "x2", "x3"]]
        assert np.all(row["low"].to_numpy() <= exact), (name, row)
        assert np.all(exact <= row["high"].to_numpy()), (name, row)
        assert np.all(row["high"] - row["low"] < 0.15)  # the intervals are informative
    assert ishigami_result.ranking("y") == ["x1", "x2", "x3"]
    assert len(ishigami_result.samples) == 2048 * 5


def test_analytic_ishigami_values():
    # the published values for a = 7, b = 0.1 (Sobol' and Levitan 1999)
    assert_allclose(S1_EXACT, [0.3139, 0.4424, 0.0], atol=1e-4)
    assert_allclose(ST_EXACT, [0.5576, 0.4424, 0.2437], atol=1e-4)
    # the variance by brute force on a fine grid: E[y^2] - E[y]^2, y = sin x1 (1 + b x3^4) + a sin^2 x2
    x = np.linspace(-np.pi, np.pi, 2001)
    m1 = np.trapezoid(np.sin(x) ** 2, x) / (2 * np.pi)             # E[sin^2] = 1/2
    m4 = np.trapezoid(np.sin(x) ** 4, x) / (2 * np.pi)             # E[sin^4] = 3/8
    e_q = np.trapezoid((1 + 0.1 * x**4) ** 2, x) / (2 * np.pi)     # E[(1 + b x3^4)^2]
    var = m1 * e_q + 49 * (m4 - m1**2)
    assert_allclose(ishigami_indices()["variance"], var, rtol=1e-5)


def test_ishigami_groups_against_closed_form():
    # {x1, x3} as one group: S = (V1 + V13) / V, ST the same; x2 alone: V2 / V both
    res = sobol_on_simulator(ishigami, ISHIGAMI, n_base=2048, seed=3, outputs=("y",),
                             num_resamples=300, groups={"x13": ("x1", "x3")})
    d = res.indices.set_index(["index", "input"])
    assert set(res.indices["input"]) == {"x13", "x2"}
    assert len(res.samples) == 2048 * 4  # two groups: N (2 + 2) runs
    exact = {"x13": ST_EXACT[0], "x2": ST_EXACT[1]}
    for index in ("S1", "ST"):
        for item, value in exact.items():
            row = d.loc[(index, item)]
            assert row["low"] <= value <= row["high"], (index, item, row)


def test_same_seed_same_indices_and_parallel_map_is_identical():
    r1 = sobol_on_simulator(ishigami, ISHIGAMI, n_base=256, seed=4, outputs=("y",), num_resamples=100)
    r2 = sobol_on_simulator(ishigami, ISHIGAMI, n_base=256, seed=4, outputs=("y",), num_resamples=100)
    with ThreadPoolExecutor(2) as pool:
        r3 = sobol_on_simulator(ishigami, ISHIGAMI, n_base=256, seed=4, outputs=("y",),
                                num_resamples=100, map=pool.map, chunk_size=50)
    pd.testing.assert_frame_equal(r1.indices, r2.indices)
    pd.testing.assert_frame_equal(r1.indices, r3.indices)
    r4 = sobol_on_simulator(ishigami, ISHIGAMI, n_base=256, seed=5, outputs=("y",), num_resamples=100)
    assert not r4.indices["value"].equals(r1.indices["value"])


def _model_known(X):
    """Outputs depend on speed (strongly) and subgrade stiffness only."""
    v = X[:, INPUTS.index("speed_m_s")] / 40.0
    kf = X[:, INPUTS.index("subgrade_stiffness_N_m")] / 230e6
    y = 3.0 * v + kf**2
    return {o: y * (k + 1) for k, o in enumerate(OUTPUTS)}


def test_simulator_sobol_ranks_the_inputs_that_matter_and_zeroes_the_others():
    calls = []

    def model(X):
        calls.append(len(X))
        assert X.shape[1] == 8
        assert set(np.unique(X[:, INPUTS.index("irregularity_code")])) <= {1.0, 2.0}
        return _model_known(X)

    res = sobol_on_simulator(model, paper_input_bounds(), n_base=256, seed=0, num_resamples=200)
    assert sum(calls) == 256 * 10
    for out in OUTPUTS:
        assert res.ranking(out)[:2] == ["speed_m_s", "subgrade_stiffness_N_m"]
        st = res.indices[(res.indices.output == out) & (res.indices["index"] == "ST")].set_index("input")
        others = st.drop(["speed_m_s", "subgrade_stiffness_N_m"])
        assert (others["value"].abs() < 1e-12).all()  # no effect, no index
        assert st.loc["speed_m_s", "value"] > 0.7
    # the design covers the paper's ranges, log-uniform for Kp, Cp, Ks2
    X = res.samples
    prob = paper_input_bounds()
    for name, (lo, hi), scale in zip(prob["names"], prob["bounds"], prob["scales"]):
        assert X[name].min() >= lo and X[name].max() <= hi
        if scale == "log":
            assert np.median(np.log10(X[name])) == pytest.approx(np.log10(np.sqrt(lo * hi)), abs=0.1)


def test_failed_runs_drop_their_base_sample():
    def model(X):
        out = _model_known(X)
        bad = X[:, 0] > 39.0  # some runs "fail"
        return {k: np.where(bad, np.nan, v) for k, v in out.items()}

    res = sobol_on_simulator(model, paper_input_bounds(), n_base=128, seed=0, num_resamples=50,
                             outputs=(OUTPUTS[2],))
    s = res.summary.iloc[0]
    assert 0 < s["n_failed_runs"] and s["n_base_used"] < 128
    assert np.all(np.isfinite(res.indices["value"]))


def test_model_output_shapes_and_problem_checks():
    arr_model = lambda X: np.column_stack([X[:, 0], X[:, 1] ** 2])  # noqa: E731
    prob = {"names": ["a", "b"], "bounds": [[0, 1], [0, 1]]}
    res = sobol_on_simulator(arr_model, prob, n_base=64, seed=0, outputs=("p", "q"), num_resamples=20)
    assert set(res.indices["output"]) == {"p", "q"}
    with pytest.raises(ValueError, match="power of two"):
        sobol_on_simulator(arr_model, prob, n_base=100, outputs=("p", "q"))
    with pytest.raises(ValueError, match="shape"):
        sobol_on_simulator(arr_model, prob, n_base=64, outputs=("p",))
    with pytest.raises(ValueError, match="high > low"):
        sobol_on_simulator(arr_model, {"names": ["a"], "bounds": [[1, 1]]}, n_base=64, outputs=("p",))


def test_paper_input_bounds():
    p = paper_input_bounds()
    b = dict(zip(p["names"], p["bounds"]))
    assert p["names"] == list(INPUTS)
    assert_allclose(b["speed_m_s"], [15.0, 40.0])
    assert_allclose(b["vehicle_mass_kg"], [29670 + 12500 + 6320, 77000 + 2200 + 4800])
    assert_allclose(b["rail_pad_stiffness_N_m"], [100.42e6, 1000e6])
    assert_allclose(b["subgrade_damping_N_s_m"], [48.52e3, 64.6e3])
    assert dict(zip(p["names"], p["scales"]))["irregularity_code"] == "switch"
    assert all(s != "log" for s in paper_input_bounds(log_scale=())["scales"])
    table = synthetic_study_table(lambda x: x["speed_m_s"])
    t = input_bounds_from_table(table)
    assert_allclose(dict(zip(t["names"], t["bounds"]))["speed_m_s"], [15.0, 40.0])


def test_paper_input_bounds_are_the_tables_values_in_si_units():
    # Tables 3-4 by hand: C62A / ETR500 masses Mc + 2 Mt + 4 Mw and Ks2; rigid / elastic
    # fasteners Kp, Cp (the elastic damping read as 120e3 N s/m); sand / clay Kf, Cf;
    # speeds 54 and 144 km/h divided by 3.6; the irregularity codes SNCF 1, FRA 2.
    expected = {
        "speed_m_s": ([54.0 / 3.6, 144.0 / 3.6], "m/s", "linear"),
        "rail_pad_damping_N_s_m": ([100e3, 120e3], "N s/m", "log"),
        "rail_pad_stiffness_N_m": ([100.42e6, 1000e6], "N/m", "log"),
        "vehicle_mass_kg": ([29670 + 2 * 6250 + 4 * 1580, 77000 + 2 * 1100 + 4 * 1200], "kg",
                            "linear"),
        "secondary_stiffness_N_m": ([0.7222e6, 5.32e6], "N/m", "log"),
        "subgrade_stiffness_N_m": ([76.85e6, 230e6], "N/m", "linear"),
        "subgrade_damping_N_s_m": ([48.52e3, 64.6e3], "N s/m", "linear"),
        "irregularity_code": ([1.0, 2.0], "-", "switch"),
    }
    p = paper_input_bounds()
    assert p["names"] == list(expected) and p["num_vars"] == 8
    for name, bounds, unit, scale in zip(p["names"], p["bounds"], p["units"], p["scales"]):
        assert_allclose(bounds, expected[name][0], rtol=1e-12, err_msg=name)
        assert (unit, scale) == expected[name][1:], name
    assert p["bounds"][0] == [15.0, 40.0]  # exactly: the factorial's speeds to the bit
    assert p["source"] == "paper Tables 3-4, speeds 54-144 km/h"


# --------------------------------------------------------------------------------------------
# Factorial
# --------------------------------------------------------------------------------------------


def _abc_table(n_samples=1, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for a, b, c in itertools.product([0, 1], [0, 1, 2], [0, 1]):
        for s in range(n_samples):
            rows.append(dict(A=a, B=b, C=c, sample=s, status="ok",
                             y=a + 2 * b + a * c + noise * rng.standard_normal()))
    return pd.DataFrame(rows)


def test_factorial_indices_by_hand():
    # y = a + 2b + ac, a, c in {0, 1}, b in {0, 1, 2}, levels equally likely.
    # Var(E[y|a]) = 0.5625, Var(2b) = 8/3, Var(E[y|c]) = 0.0625, interaction a x c: 0.0625.
    v = 0.5625 + 8 / 3 + 0.0625 + 0.0625
    res = factorial_sobol(_abc_table(), factors=("A", "B", "C"), outputs=("y",), n_bootstrap=0)
    d = res.indices.set_index(["index", "input"])["value"]
    assert_allclose([d[("S1", f)] for f in "ABC"], [0.5625 / v, (8 / 3) / v, 0.0625 / v], rtol=1e-12)
    assert_allclose([d[("ST", f)] for f in "ABC"], [0.625 / v, (8 / 3) / v, 0.125 / v], rtol=1e-12)
    assert res.summary.iloc[0]["variance"] == pytest.approx(v)
    assert res.summary.iloc[0]["interaction_share"] == pytest.approx(0.0625 / v)


def test_factorial_bootstrap_over_cases_contains_the_exact_values():
    res = factorial_sobol(_abc_table(), factors=("A", "B", "C"), outputs=("y",), n_bootstrap=400, seed=1)
    d = res.indices
    assert (d["low"] <= d["value"] + 1e-12).all() and (d["value"] <= d["high"] + 1e-12).all()
    assert res.summary.iloc[0]["bootstrap"].startswith("cases")


def test_case_terms_reproduce_the_exact_indices():
    rng = np.random.default_rng(2)
    F = rng.normal(size=(2, 3, 4)) + np.arange(4)
    S1, ST, var = _weighted_indices(F, np.ones_like(F))
    V, R, T = _case_terms(F)
    assert_allclose(V.mean(), var, rtol=1e-12)
    assert_allclose(1 - R.mean(axis=1) / V.mean(), S1, rtol=1e-12)
    assert_allclose(T.mean(axis=1) / V.mean(), ST, rtol=1e-12)


def test_factorial_with_monte_carlo_samples_bootstraps_within_cells():
    res = factorial_sobol(_abc_table(n_samples=5, noise=0.3, seed=3), factors=("A", "B", "C"),
                          outputs=("y",), n_bootstrap=300, seed=0)
    s = res.summary.iloc[0]
    assert s["bootstrap"] == "samples within cells" and s["samples_per_cell"] == 5
    assert 0 < s["noise_share"] < 0.1
    st = res.indices[res.indices["index"] == "ST"].set_index("input")
    assert st.loc["B", "low"] < st.loc["B", "value"] < st.loc["B", "high"]


def test_factorial_on_a_study_table_separates_factors_not_their_inputs():
    df = synthetic_study_table(lambda x: 3 * x["speed_m_s"] + x["subgrade_stiffness_N_m"] ** 2,
                               noise=0.0)
    res = factorial_sobol(df, n_bootstrap=100)
    for out in OUTPUTS:
        assert res.ranking(out)[:2] == ["speed_kmh", "ground"]
        st = res.indices[(res.indices.output == out) & (res.indices["index"] == "ST")].set_index("input")
        assert_allclose(st.loc[["vehicle", "fastener", "irregularity"], "value"], 0.0, atol=1e-12)
    assert set(res.indices["input"]) == set(FACTORS)
    pd.testing.assert_frame_equal(res.indices, factorial_sobol(df, n_bootstrap=100).indices)


def test_factorial_incomplete_table_warns_and_failed_rows_are_ignored():
    df = _abc_table()
    df.loc[0, "status"] = "failed"
    with pytest.warns(RailvizWarning, match="11 of the 12 cells"):
        factorial_sobol(df, factors=("A", "B", "C"), outputs=("y",), n_bootstrap=0)
    with pytest.raises(ValueError, match="lacks the column"):
        factorial_sobol(df, factors=("A", "Z"), outputs=("y",))


def test_group_sobol_by_hand():
    # y = speed + (fastener x irregularity interaction); fastener and irregularity make "track"
    df = synthetic_study_table(lambda x: x["speed_m_s"] + 2.0 * x["rail_pad_stiffness_N_m"]
                               * (x["irregularity_code"] - 0.75), noise=0.0)
    fac = factorial_sobol(df, n_bootstrap=0)
    grp = group_sobol(df, n_bootstrap=0)
    assert set(grp.indices["input"]) == set(GROUPS)
    for out in OUTPUTS:
        f = fac.indices[fac.indices.output == out].set_index(["index", "input"])["value"]
        g = grp.indices[grp.indices.output == out].set_index(["index", "input"])["value"]
        # an additive term: the group "speed" is the factor speed
        assert g[("S1", "speed")] == pytest.approx(f[("S1", "speed_kmh")], abs=1e-12)
        # no interaction between speed and the track factors: S_track + S_speed = 1 = ST_track + ST_speed
        assert g[("S1", "track")] + g[("S1", "speed")] == pytest.approx(1.0, abs=1e-12)
        assert g[("ST", "track")] + g[("ST", "speed")] == pytest.approx(1.0, abs=1e-12)
        # the interaction inside "track" counts in S_track, beyond the two factors' first orders
        assert g[("S1", "track")] > f[("S1", "fastener")] + f[("S1", "irregularity")] + 1e-3
        assert g[("ST", "vehicle")] == pytest.approx(0.0, abs=1e-12)
        assert grp.indices.set_index("input").loc["track", "symbol"].iloc[0] == "Kp+Cp+Irr"


def test_group_sobol_complement_identity_and_bootstrap():
    # S_g + ST_(not g) = 1 for any group and its complement (exact decomposition)
    df = synthetic_study_table(lambda x: x["speed_m_s"] * x["vehicle_mass_kg"]
                               + x["subgrade_stiffness_N_m"] ** 2, noise=0.0)
    groups = {"vehicle": ("vehicle",), "rest": ("fastener", "ground", "irregularity", "speed_kmh")}
    res = group_sobol(df, groups=groups, n_bootstrap=200, seed=1)
    for out in OUTPUTS:
        g = res.indices[res.indices.output == out].set_index(["index", "input"])["value"]
        assert g[("S1", "vehicle")] + g[("ST", "rest")] == pytest.approx(1.0, abs=1e-12)
        assert g[("S1", "rest")] + g[("ST", "vehicle")] == pytest.approx(1.0, abs=1e-12)
    d = res.indices
    assert ((d["low"] >= 0) & (d["high"] <= 1) & (d["low"] <= d["value"] + 1e-12)
            & (d["value"] <= d["high"] + 1e-12)).all()


def test_group_sobol_refuses_split_pairs_and_unknown_members():
    df = synthetic_study_table(lambda x: x["speed_m_s"], noise=0.0)
    with pytest.raises(ValueError, match="holds vehicle_mass_kg but not secondary_stiffness_N_m"):
        group_sobol(df, groups={"mass": ("vehicle_mass_kg",)})
    with pytest.raises(ValueError, match="'colour' is neither an input"):
        group_sobol(df, groups={"x": ("colour",)})


@pytest.mark.parametrize("estimator", SOBOL_ESTIMATORS)
def test_intervals_are_clipped_to_the_unit_interval(estimator):
    # outputs that depend on x1 only, plus noise: the others' estimates scatter around 0 (some
    # below), x1's around 1; the reported values and bounds stay in [0, 1]
    prob = {"names": ["a", "b", "c"], "bounds": [[0, 1]] * 3}
    design = saltelli_design(prob, 64, seed=0)
    rng = np.random.default_rng(0)
    ys = {f"y{j}": design.inputs[:, 0] + 0.3 * rng.standard_normal(design.n_runs)
          for j in range(6)}  # noise: estimator scatter
    res = analyze_saltelli(design, ys, num_resamples=200, seed=1, estimator=estimator)
    d = res.indices
    assert (d["estimate"] < 0).any()  # the raw estimates do leave [0, 1] ...
    assert ((d["value"] >= 0) & (d["value"] <= 1) & (d["low"] >= 0) & (d["high"] <= 1)).all()
    raw = d["estimate"].clip(0, 1)
    assert_allclose(d["value"], raw)
    assert_allclose(d["low"], (d["estimate"] - d["half_width"]).clip(0, 1))
    assert_allclose(d["high"], (d["estimate"] + d["half_width"]).clip(0, 1))


@pytest.mark.parametrize("n_base, resamples, message", [
    (0, 100, r"n_base must be an integer in \[2, 262144\], got 0"),
    (6, 100, r"n_base must be a power of two in \[2, 262144\] for the Sobol sequence, got 6"),
    (2.5, 100, r"n_base must be an integer, got 2.5"),
    (1024, 0, r"num_resamples must be an integer in \[1, 100000\], got 0"),
    (2**17, 500, r"num_resamples must be in \[1, 128\] with n_base = 131072"),
])
def test_sizes_checked_before_allocating(n_base, resamples, message):
    with pytest.raises(ValueError, match=message):
        check_sobol_sizes(n_base, resamples)
    with pytest.raises(ValueError, match=message):
        sobol_on_simulator(ishigami, ISHIGAMI, n_base=n_base, num_resamples=resamples,
                           outputs=("y",))


def test_factorial_bootstrap_replicates_bounded():
    with pytest.raises(ValueError, match=r"n_bootstrap must be an integer in \[0, 100000\], got 200000"):
        factorial_sobol(_abc_table(), factors=("A", "B", "C"), outputs=("y",), n_bootstrap=200_000)


# --------------------------------------------------------------------------------------------
# the estimators: an index of exactly 1, a dominant index, honest bootstrap intervals
# --------------------------------------------------------------------------------------------
UNIT3 = {"names": ["a", "b", "c"], "bounds": [[-1.0, 1.0]] * 3}


def _dominant(X, eps=0.05):
    """a + eps b on uniforms: S1_a = ST_a = 1 / (1 + eps^2), S1_b = ST_b = eps^2 / (1 + eps^2)."""
    return X[:, 0] + eps * X[:, 1]


def test_index_of_exactly_one_has_an_interval_of_zero_width():
    # y depends on a alone: f(AB_a) = f(B) and f(AB_b) = f(A) on every base sample, so the
    # default estimators give S1 = ST = 1 for a, ST = 0 for the others, with no scatter at all
    res = sobol_on_simulator(lambda X: np.sin(3 * X[:, 0]) + X[:, 0] ** 3, UNIT3, n_base=256,
                             seed=0, outputs=("y",), num_resamples=200)
    d = res.indices.set_index(["index", "input"])
    for index in ("S1", "ST"):
        assert d.loc[(index, "a"), "estimate"] == pytest.approx(1.0, abs=1e-12)
        assert d.loc[(index, "a"), "half_width"] < 1e-10
        assert d.loc[(index, "a"), "low"] == pytest.approx(1.0, abs=1e-10)
    for index in ("S1", "ST"):
        for item in ("b", "c"):
            assert d.loc[(index, item), "estimate"] == pytest.approx(0.0, abs=1e-12)
            assert d.loc[(index, item), "half_width"] < 1e-10
    # Janon's first-order estimator is exact at 1 too (not at 0: its variance is largest there)
    janon = sobol_on_simulator(lambda X: np.sin(3 * X[:, 0]) + X[:, 0] ** 3, UNIT3, n_base=256,
                               seed=0, outputs=("y",), num_resamples=200, estimator="janon")
    assert janon.indices.set_index(["index", "input"]).loc[("S1", "a"), "half_width"] < 1e-10
    # SALib's estimators of the same runs keep a scatter of order 1 / sqrt(N) there
    salib = sobol_on_simulator(lambda X: np.sin(3 * X[:, 0]) + X[:, 0] ** 3, UNIT3, n_base=256,
                               seed=0, outputs=("y",), num_resamples=200, estimator="saltelli")
    s = salib.indices.set_index(["index", "input"])
    assert s.loc[("S1", "a"), "half_width"] > 0.02


def test_dominant_index_interval_narrower_than_salibs_at_the_same_runs():
    exact = 1.0 / (1.0 + 0.05**2)
    design = saltelli_design(UNIT3, 1024, seed=3)
    y = {"y": _dominant(design.inputs)}
    new = analyze_saltelli(design, y, num_resamples=500, seed=0).indices.set_index(["index", "input"])
    old = analyze_saltelli(design, y, num_resamples=500, seed=0,
                           estimator="saltelli").indices.set_index(["index", "input"])
    janon = analyze_saltelli(design, y, num_resamples=500, seed=0,
                             estimator="janon").indices.set_index(["index", "input"])
    for index in ("S1", "ST"):
        n, o = new.loc[(index, "a")], old.loc[(index, "a")]
        assert n["low"] <= exact <= n["high"] and o["low"] <= exact <= o["high"]
        assert n["half_width"] < 0.2 * o["half_width"], (index, n["half_width"], o["half_width"])
        assert n["half_width"] < 0.05 < o["half_width"]  # 2 / sqrt(N) for SALib's
    # Janon's first order is as sharp; its total (1 - an index near 0) is not
    assert janon.loc[("S1", "a"), "half_width"] < 0.2 * old.loc[("S1", "a"), "half_width"]
    assert janon.loc[("ST", "a"), "half_width"] > 0.5 * old.loc[("ST", "a"), "half_width"]
    # the small index b (eps^2 / (1 + eps^2) = 0.0025) is sharp with the ratio too
    exact_b = 0.05**2 / (1.0 + 0.05**2)
    for index in ("S1", "ST"):
        b = new.loc[(index, "b")]
        assert b["low"] <= exact_b <= b["high"] and b["half_width"] < 0.01


def _random_design(n_base, seed):
    """A pick-freeze design on independent uniform draws (not a Sobol sequence)."""
    rng = np.random.default_rng(seed)
    A, B = rng.uniform(-1, 1, (2, n_base, 3))
    blocks = [A]
    for i in range(3):
        AB = A.copy()
        AB[:, i] = B[:, i]
        blocks.append(AB)
    blocks.append(B)
    rows = np.stack(blocks, axis=1).reshape(-1, 3)  # A, AB_1 .. AB_k, B per base sample
    return SaltelliDesign(problem=UNIT3, n_base=n_base, seed=seed, items=("a", "b", "c"),
                          inputs=rows)


def test_bootstrap_half_width_matches_the_scatter_over_independent_designs():
    # the bootstrap over base samples assumes independent draws: on such designs its half-width
    # must match the real spread of the estimates over 40 designs (an interaction, mid-range
    # indices). A scrambled Sobol sequence scatters less than that: there it is conservative.
    def model(X):
        return X[:, 0] * (1.0 + 0.5 * X[:, 1]) + 0.4 * X[:, 2] ** 2

    for estimator in ("ratio", "janon", "martinez"):
        est, hw = [], []
        for seed in range(40):
            design = _random_design(256, seed)
            d = analyze_saltelli(design, {"y": model(design.inputs)}, estimator=estimator,
                                 num_resamples=300, seed=seed).indices
            est.append(d["estimate"].to_numpy())
            hw.append(d["half_width"].to_numpy())
        spread = 1.96 * np.std(est, axis=0, ddof=1)
        ratio = np.mean(hw, axis=0) / spread
        assert np.all((ratio > 0.6) & (ratio < 1.6)), (estimator, ratio)


def test_bootstrap_in_batches_is_the_batchless_bootstrap(monkeypatch):
    import railviz.sensitivity.sobol as sobol_module

    design = saltelli_design(UNIT3, 128, seed=0)
    y = {"y": _dominant(design.inputs, 0.5) + design.inputs[:, 2] ** 2}
    whole = analyze_saltelli(design, y, num_resamples=100, seed=2).indices
    monkeypatch.setattr(sobol_module, "_BOOTSTRAP_CHUNK", 128 * 7)  # 7 replicates per batch
    batched = analyze_saltelli(design, y, num_resamples=100, seed=2).indices
    pd.testing.assert_frame_equal(whole, batched)
    again = analyze_saltelli(design, y, num_resamples=100, seed=3).indices
    assert not np.allclose(again["half_width"], whole["half_width"])  # the seed draws them


def test_martinez_and_janon_agree_with_the_pearson_formula():
    # the correlation estimator by hand on one design: S1_i = corr(f(B), f(AB_i))
    design = saltelli_design(UNIT3, 64, seed=5)
    y = _dominant(design.inputs, 0.7) + 0.3 * design.inputs[:, 2] ** 2
    res = analyze_saltelli(design, {"y": y}, estimator="martinez", num_resamples=10).indices
    Yb = y.reshape(64, 5)
    d = res.set_index(["index", "input"])
    for j, item in enumerate("abc"):
        assert d.loc[("S1", item), "estimate"] == pytest.approx(
            np.corrcoef(Yb[:, -1], Yb[:, 1 + j])[0, 1], rel=1e-10)
        assert d.loc[("ST", item), "estimate"] == pytest.approx(
            1 - np.corrcoef(Yb[:, 0], Yb[:, 1 + j])[0, 1], rel=1e-10)


def test_unknown_estimator_refused_before_the_model_runs():
    calls = []
    with pytest.raises(ValueError, match=r"estimator must be one of ratio, janon, martinez, saltelli, "
                                         r"got 'sobol'"):
        sobol_on_simulator(lambda X: calls.append(X) or X[:, 0], UNIT3, n_base=8,
                           outputs=("y",), estimator="sobol")
    assert not calls
