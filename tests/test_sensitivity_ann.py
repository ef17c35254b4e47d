"""The paper's ANN analysis end to end (the trainer itself: test_sensitivity_ann_trainer.py)."""

import warnings

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from railviz._validation import RailvizWarning
from railviz.sensitivity import (
    DYNAMIC_OUTPUTS,
    GROUPS,
    INPUTS,
    MAX_ITERATIONS,
    MAX_NETWORKS,
    METHODS,
    OUTPUTS,
    TABLE6,
    TABLE6_TWO_SIDED,
    Admissibility,
    ann_sensitivity,
    prepare_table,
    resolve_outputs,
    train_mlps,
)
from railviz.testing import synthetic_study_table


# --------------------------------------------------------------------------------------------
# The analysis
# --------------------------------------------------------------------------------------------


def _response(x):
    # depends on speed and subgrade stiffness only
    return 3.0 * x["speed_m_s"] + x["subgrade_stiffness_N_m"] ** 2


@pytest.fixture(scope="module")
def synthetic_independent():
    return synthetic_study_table(_response, design="independent", noise=0.04, seed=1)


OUTS = ("contact_force_N", "rail_acceleration_m_s2")


@pytest.fixture(scope="module")
def small_result(synthetic_independent):
    return ann_sensitivity(synthetic_independent, outputs=OUTS, n_networks=16,
                           iterations=(4000, 8000), seed=0, calibrate=False)


def test_ann_ranks_the_inputs_the_output_depends_on_first(small_result):
    for out in OUTS:
        for method in METHODS:
            top = small_result.ranking(out, method)[:2]
            assert top == ["speed_m_s", "subgrade_stiffness_N_m"], (out, method, top)


def test_ann_tables_are_consistent(small_result):
    c = small_result.contributions
    assert set(c["method"]) == set(METHODS)
    for method in ("garson", "garson_classic"):
        g = c[c["method"] == method].groupby("output")["value"].sum()
        assert_allclose(g.to_numpy(), 1.0, rtol=1e-12)  # shares averaged over a group sum to 1
    assert (c["low"] <= c["value"] + 1e-12).all() and (c["value"] <= c["high"] + 1e-12).all()
    assert (c["all_low"] <= c["all_mean"] + 1e-12).all()
    nets = small_result.networks
    assert len(nets) == 2 * 16
    kept = nets.groupby("output")["admissible"].sum()
    for (out, method), row in c.groupby(["output", "method"]).first().iterrows():
        assert row["n_admissible"] == kept[out] and row["share_kept"] == kept[out] / 16
        assert max(5, np.ceil(0.2 * kept[out])) == row["group_required"] <= row["group_size"]
        assert row["group_size"] <= row["n_admissible"]
        assert nets[nets.output == out][f"in_group_{method}"].sum() == row["group_size"]
        # only admissible networks are in a group
        assert not (nets[f"in_group_{method}"] & ~nets["admissible"]).any()
    assert small_result.share_kept == pytest.approx(nets["admissible"].mean())
    # Table 6 as acceptable values holds for every kept network
    k = nets[nets["admissible"]]
    assert (k["train_rmse"] <= 0.10).all() and (k["test_rmse"] <= 0.12).all()
    assert (k[["train_corr", "test_corr"]] >= 0.5).all().all()
    # groups: per-network sums averaged over the group = sums of the averaged shares
    gr = small_result.groups.set_index(["output", "method", "group"])["value"]
    cv = c.set_index(["output", "method", "input"])["value"]
    for name, members in GROUPS.items():
        assert gr[("contact_force_N", "garson", name)] == pytest.approx(
            sum(cv[("contact_force_N", "garson", m)] for m in members))
    # factor means: mean of the inputs' shares (vehicle = mean of Mv and Ks2)
    f = small_result.factors.set_index(["output", "method", "factor"])["value"]
    assert f[("contact_force_N", "garson", "vehicle")] == pytest.approx(
        0.5 * (cv[("contact_force_N", "garson", "vehicle_mass_kg")]
               + cv[("contact_force_N", "garson", "secondary_stiffness_N_m")]))
    # the test sets are 6 of the 64 cases
    assert nets["test_cases"].str.split().str.len().eq(6).all()


def test_olden_has_its_own_ranking_by_magnitude(small_result):
    c = small_result.contributions
    o = c[(c["output"] == "contact_force_N") & (c["method"] == "olden")].sort_values("rank")
    mags = o["value"].abs().to_numpy()
    assert np.all(np.diff(mags) <= 1e-15)


def test_same_seed_same_tables_other_seed_other_networks(synthetic_independent, small_result):
    again = ann_sensitivity(synthetic_independent, outputs=OUTS, n_networks=16,
                            iterations=(4000, 8000), seed=0, n_threads=1, calibrate=False)
    pd.testing.assert_frame_equal(again.contributions, small_result.contributions)
    pd.testing.assert_frame_equal(again.networks, small_result.networks)
    # selecting one output does not change its networks
    one = ann_sensitivity(synthetic_independent, outputs=("rail_acceleration_m_s2",),
                          n_networks=16, iterations=(4000, 8000), seed=0, calibrate=False)
    pd.testing.assert_frame_equal(
        one.networks.reset_index(drop=True),
        small_result.networks[small_result.networks.output == "rail_acceleration_m_s2"].reset_index(drop=True))
    other = ann_sensitivity(synthetic_independent, outputs=("contact_force_N",), n_networks=4,
                            iterations=(100, 200), seed=1, calibrate=False)
    assert not other.networks["learning_rate"].equals(
        small_result.networks["learning_rate"].iloc[:4].reset_index(drop=True))


def test_draws_follow_table5(small_result):
    nets = small_result.networks
    assert nets["n_hidden_layers"].between(1, 3).all()
    widths = nets["hidden_layers"].str.split("-").explode().astype(int)
    assert widths.between(5, 9).all()
    assert nets["learning_rate"].between(0.01, 0.1).all()
    assert nets["iterations"].between(4000, 8000).all()


def test_both_readings_of_table6_are_reported(small_result):
    nets = small_result.networks
    m = nets[["train_rmse", "test_rmse", "train_corr", "test_corr"]].to_numpy().T
    assert nets["admissible_acceptable"].tolist() == TABLE6.check(*m).tolist()
    assert nets["admissible_two_sided"].tolist() == TABLE6_TWO_SIDED.check(*m).tolist()
    # two-sided is the stricter: it also rejects errors below 0.02
    assert not (nets["admissible_two_sided"] & ~nets["admissible_acceptable"]).any()
    s = small_result.summary.set_index("output")
    for out, g in nets.groupby("output"):
        assert s.loc[out, "share_kept_acceptable"] == pytest.approx(g["admissible_acceptable"].mean())
        assert s.loc[out, "share_kept_two_sided"] == pytest.approx(g["admissible_two_sided"].mean())
        assert s.loc[out, "reading"] == "acceptable"


def test_two_sided_reading_keeps_only_its_networks(synthetic_independent, small_result):
    res = ann_sensitivity(synthetic_independent, outputs=OUTS, n_networks=16,
                          iterations=(4000, 8000), seed=0, calibrate=False,
                          admissibility="two-sided")
    nets = res.networks
    assert nets["admissible"].tolist() == nets["admissible_two_sided"].tolist()
    for method in METHODS:
        assert not (nets[f"in_group_{method}"] & ~nets["admissible_two_sided"]).any()


def test_no_admissible_network_means_no_hierarchy_and_no_fallback(synthetic_independent):
    impossible = Admissibility(train_rmse=(0.0, 1e-12), reading="impossible")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said in the result, not by a warning
        res = ann_sensitivity(synthetic_independent, outputs=OUTS, n_networks=6,
                              iterations=(200, 400), seed=0, admissibility=impossible,
                              calibrate=False)
    assert res.contributions.empty and res.groups.empty and res.factors.empty
    assert res.outputs_without_hierarchy == OUTS
    assert (res.summary["status"] == "no admissible network").all()
    assert len(res.messages) == 2 and all("\n" not in m for m in res.messages)
    assert "contact_force_N: no network passed Table 6" in res.messages[0]
    assert not res.networks["admissible"].any()


def test_too_few_admissible_networks_means_no_hierarchy(synthetic_independent, small_result):
    # a filter that exactly three of the same networks pass (same seed, same networks)
    nets = small_result.networks[small_result.networks.output == "contact_force_N"]
    bound = float(np.sort(nets["train_rmse"].to_numpy())[2])
    three = Admissibility(train_rmse=(0.0, bound), test_rmse=(0.0, 1.0), train_corr=(-1.0, 1.0),
                          test_corr=(-1.0, 1.0), reading="three")
    res = ann_sensitivity(synthetic_independent, outputs=("contact_force_N",), n_networks=16,
                          iterations=(4000, 8000), seed=0, admissibility=three, calibrate=False)
    row = res.summary.iloc[0]
    assert row["n_admissible"] == 3 and row["status"] == "too few admissible networks"
    assert res.contributions.empty
    assert "only 3 of 16 networks" in res.messages[0]


def test_bounds_are_checked_before_anything_else():
    with pytest.raises(ValueError, match=f"n_networks.*{MAX_NETWORKS}"):
        ann_sensitivity(None, n_networks=MAX_NETWORKS + 1)
    with pytest.raises(ValueError, match=f"iterations must not exceed {MAX_ITERATIONS}"):
        ann_sensitivity(None, iterations=(1000, MAX_ITERATIONS + 1))
    with pytest.raises(ValueError, match="iterations must be in"):
        train_mlps(np.zeros((4, 2)), np.zeros(4), [(3,)], 0.1, MAX_ITERATIONS + 1)
    with pytest.raises(ValueError, match="admissibility must be one of"):
        ann_sensitivity(None, admissibility="loose")
    with pytest.raises(ValueError, match="precision must be one of"):
        ann_sensitivity(None, precision="float16")


def test_output_sets():
    assert resolve_outputs(None) == DYNAMIC_OUTPUTS == OUTPUTS
    assert resolve_outputs("absolute")[0] == "wheel_displacement_m"
    assert resolve_outputs(["dynamic", "contact_force_N", "wheel_acceleration_m_s2"]) == (
        *DYNAMIC_OUTPUTS, "contact_force_N")
    df = synthetic_study_table(_response).drop(columns="contact_force_increment_N")
    with pytest.raises(ValueError, match="--outputs absolute"):
        prepare_table(df)


def test_factorial_ann_finds_the_factors_that_matter():
    df = synthetic_study_table(_response, design="factorial", noise=0.05, seed=2)
    res = ann_sensitivity(df, outputs=("contact_force_N",), n_networks=12, iterations=(3000, 6000),
                          seed=3, calibrate=False)
    top = res.ranking("contact_force_N", "garson")[0]
    assert top == "speed_m_s"
    g = res.groups[(res.groups.method == "garson")].set_index("group")["value"]
    assert g["speed"] == g.max()


def test_prepare_table_uses_ok_rows_and_averages_samples():
    df = synthetic_study_table(_response, design="factorial", n_samples=3, noise=0.1, seed=0)
    df.loc[5, "status"] = "failed"
    df.loc[5, "contact_force_increment_N"] = np.nan
    out = prepare_table(df)
    assert len(out) == 64
    case = df.loc[5, "case_id"]
    expected = df[(df.case_id == case) & (df.status == "ok")]["rail_displacement_relative_m"].mean()
    assert out.set_index("case_id").loc[case, "rail_displacement_relative_m"] == pytest.approx(expected)
    with pytest.raises(ValueError, match="lacks the column"):
        prepare_table(df.drop(columns="vehicle_mass_kg"))
    with pytest.raises(ValueError, match="at least 8"):
        prepare_table(df.iloc[:5])


def test_constant_input_is_dropped_with_a_warning():
    df = synthetic_study_table(_response, design="independent", noise=0.04, seed=1)
    df["irregularity_code"] = 1
    with pytest.warns(RailvizWarning, match="constant"):
        res = ann_sensitivity(df, outputs=("contact_force_N",), n_networks=3, iterations=(50, 60),
                              seed=0, admissibility=Admissibility((0, 1), (0, 1), (-1, 1), (-1, 1)),
                              min_group=3, calibrate=False)
    assert "irregularity_code" not in set(res.contributions["input"])
    assert len(set(res.contributions["input"])) == len(INPUTS) - 1


def test_synthetic_table_has_the_study_columns():
    df = synthetic_study_table(_response)
    assert len(df) == 64
    for col in (*INPUTS, *OUTPUTS, "case_id", "sample", "status", "vehicle", "fastener", "ground",
                "irregularity", "speed_kmh"):
        assert col in df.columns
    # the factorial ties the pairs: one Ks2 per vehicle mass
    assert df.groupby("vehicle_mass_kg")["secondary_stiffness_N_m"].nunique().eq(1).all()
