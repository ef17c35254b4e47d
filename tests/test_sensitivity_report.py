"""Comparison of the methods, the markdown report, the tidy file and the HoloViews charts."""

import os
import subprocess
import sys

import holoviews as hv
import numpy as np
import pandas as pd
import pytest

from railviz.sensitivity import (
    PAPER_HIERARCHY,
    REGENERATE_COMMAND,
    ann_sensitivity,
    compare,
    compare_groups,
    factorial_sobol,
    group_sobol,
    load_precomputed,
    paper_comparison,
    plots,
    ranking_agreement,
    sobol_on_simulator,
    to_tidy,
    write_precomputed,
    write_report,
)
from railviz.sensitivity.figures import save_chart, write_figures
from railviz.sensitivity.report import ANALYSES, _reason
from railviz.sensitivity.sobol import paper_input_bounds
from railviz.testing import synthetic_study_table

OUTS = ("contact_force_increment_N", "rail_displacement_m")


def _response(x):
    return 3.0 * x["speed_m_s"] + x["subgrade_stiffness_N_m"] ** 2


@pytest.fixture(scope="module")
def results():
    df = synthetic_study_table(_response, noise=0.05, seed=2)
    ann = ann_sensitivity(df, outputs=OUTS, n_networks=10, iterations=(4000, 6000),
                          learning_rate=(0.08, 0.1), seed=0)
    fac = factorial_sobol(df, outputs=OUTS, n_bootstrap=100)

    def model(X):
        v = X[:, 0] / 40.0
        kf = X[:, 5] / 230e6
        y = 3 * v + kf**2 + 0.1 * X[:, 2] / 1e9
        return {o: y for o in OUTS}

    sim = sobol_on_simulator(model, paper_input_bounds(), n_base=64, seed=0, num_resamples=50,
                             outputs=OUTS)
    return ann, fac, sim


def test_compare_with_factorial_uses_factor_means(results):
    ann, fac, _ = results
    cmp_ = compare(ann, fac)
    assert cmp_.attrs["against"] == "factorial"
    c = ann.contributions[ann.contributions.method == "garson"].set_index(["output", "input"])["value"]
    out = "contact_force_increment_N"
    row = cmp_[(cmp_.output == out) & (cmp_.item == "ground")].iloc[0]
    assert row["ann_value"] == pytest.approx(0.5 * (c[(out, "subgrade_stiffness_N_m")]
                                                    + c[(out, "subgrade_damping_N_s_m")]))
    row = cmp_[(cmp_.output == out) & (cmp_.item == "speed_kmh")].iloc[0]
    assert row["ann_value"] == pytest.approx(c[(out, "speed_m_s")])
    agr = ranking_agreement(cmp_)
    assert list(agr["output"]) == list(OUTS)
    assert (agr["top_sobol"] == "speed_kmh").all()


def test_groups_against_group_sobol(results, tmp_path):
    ann, fac, sim = results
    df = synthetic_study_table(_response, noise=0.05, seed=2)  # the fixture's table
    grp = group_sobol(df, outputs=OUTS, n_bootstrap=50)
    cmp_ = compare_groups(ann, grp)
    assert set(cmp_["output"]) == set(OUTS) and len(cmp_) == 2 * 4
    for row in cmp_.itertuples():
        # the ANN side is the Figure 12 group of the ANN result, the floor its null ensemble's
        g = ann.groups[(ann.groups.output == row.output) & (ann.groups.group == row.group)
                       & (ann.groups.method == "garson")].iloc[0]
        assert row.ann_value == g["value"] and row.ann_low == g["low"]
        floor = ann.calibration.floor("garson", row.group)
        assert row.ann_null_floor == pytest.approx(floor)
    # 3 V + Kf^2: the response is additive in speed and ground, nothing else acts (but noise)
    by = cmp_.set_index(["output", "group"])
    for out in OUTS:
        assert by.loc[(out, "speed"), "sobol_rank"] == 1 and by.loc[(out, "ground"), "sobol_rank"] == 2
        assert by.loc[(out, "speed"), "sobol_value"] + by.loc[(out, "ground"), "sobol_value"] > 0.95
        assert max(by.loc[(out, "vehicle"), "sobol_value"], by.loc[(out, "track"), "sobol_value"]) < 0.05
    with pytest.raises(ValueError, match="group_sobol result"):
        compare_groups(ann, fac)
    text = write_report(None, ann, fac, sim, groups=grp)
    assert "## Groups (Figure 12) against group Sobol indices" in text
    assert "track = Kp, Cp, Irr" in text


def test_ranking_agreement_on_constructed_tables():
    ann = pd.DataFrame({"output": "y", "input": ["a", "b", "c", "d"], "method": "garson",
                        "value": [0.4, 0.3, 0.2, 0.1]})
    same = pd.DataFrame({"output": "y", "input": ["a", "b", "c", "d"], "index": "ST",
                         "value": [0.9, 0.5, 0.2, 0.0], "low": 0.0, "high": 1.0})
    agr = ranking_agreement(compare(ann, same))
    assert agr.iloc[0]["spearman"] == pytest.approx(1.0)
    assert agr.iloc[0]["top_agree"] and agr.iloc[0]["disagreements"] == ""
    reverse = same.assign(value=[0.0, 0.2, 0.5, 0.9])
    agr = ranking_agreement(compare(ann, reverse))
    assert agr.iloc[0]["spearman"] == pytest.approx(-1.0)
    assert agr.iloc[0]["top_ann"] == "a" and agr.iloc[0]["top_sobol"] == "d"
    assert "a: ANN 1 / Sobol 4" in agr.iloc[0]["disagreements"]


def test_report_shows_every_part(results, tmp_path):
    ann, fac, sim = results
    text = write_report(tmp_path / "report.md", ann, fac, sim)
    assert (tmp_path / "report.md").read_text(encoding="utf-8") == text
    assert oct((tmp_path / "report.md").stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    for part in ("kept % (acceptable)", "kept % (two-sided)", "Calibration", "Null floor",
                 "Mv with Ks2, Kp with Cp, Kf with Cf", "garson_classic %", "olden %",
                 "required 5", "all admissible range %", "factorial's five factors",
                 "eight inputs on the simulator", "factor means of the ANN shares",
                 "ANN against the simulator", "Groups (Figure 12)", "clipped to [0, 1]",
                 "The paper's hierarchies beside railviz's", "Kp > Kf > Cf"):
        assert part in text, part
    assert "spearman" in text and "paper kept 42 %" in text


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


def test_paper_comparison_gives_a_reason_for_every_disagreement(results):
    ann, fac, _ = results
    t = paper_comparison(ann, fac)
    assert list(t["output"]) == list(OUTS)
    assert list(t["paper_output"]) == ["Pwr", "Zr"]
    assert t.iloc[1]["paper_order"] == " > ".join(PAPER_HIERARCHY["Zr"]["order"])
    # the synthetic response is driven by speed: railviz disagrees with the paper's Kp for Zr
    zr = t.iloc[1]
    assert zr["railviz_top"] == "V" and not zr["top_agree"]
    assert "absolute maximum" in zr["reason"] and "factorial Sobol indices" in zr["reason"]
    assert (t["reason"] != "").all()


def test_disagreement_reasons_by_rule():
    vals = pd.Series({"Mv": 0.3, "Ks2": 0.1, "V": 0.05})
    assert _reason("contact_force_increment_N", "V", "V", vals, 0.14, None) == "agrees"
    r = _reason("contact_force_increment_N", "Ks2", "Mv", vals, 0.14, None)
    assert "tied by the factorial" in r
    r = _reason("rail_acceleration_m_s2", "Mv", "V", vals, 0.14, "vehicle")
    assert "at or below the null floor (14.0 %," in r
    assert "also put vehicle (Mv, Ks2) first" in r
    r = _reason("contact_force_N", "Mv", "V", vals, 0.01, "speed_kmh")
    assert "ranks V lower" in r and "static wheel load" in r


def test_tidy_file_round_trip(results, tmp_path):
    ann, fac, sim = results
    path = write_precomputed(tmp_path / "sens.csv", ann, fac, sim)
    tables = load_precomputed(path)
    assert set(tables) == set(ANALYSES)
    pd.testing.assert_frame_equal(
        tables["ann"][["output", "input", "method"]], ann.contributions[["output", "input", "method"]])
    np.testing.assert_allclose(tables["ann"]["value"], ann.contributions["value"])
    np.testing.assert_allclose(tables["sobol_factorial"]["value"], fac.indices["value"])
    assert list(tables["ann_summary"]["status"]) == list(ann.summary["status"])
    np.testing.assert_allclose(tables["null_floor"]["value"], ann.calibration.null_floor["value"])
    assert list(tables["calibration"]["drivers_first"]) == list(ann.calibration.summary["drivers_first"])
    n = sum(len(t) for t in (ann.contributions, ann.groups, ann.factors, ann.summary,
                              ann.calibration.summary, ann.calibration.factors,
                              ann.calibration.null_floor))
    assert len(to_tidy(ann)) == n


def test_load_precomputed_names_the_regeneration_command(tmp_path):
    with pytest.raises(FileNotFoundError, match="railviz sensitivity") as exc:
        load_precomputed(tmp_path / "missing.csv")
    assert REGENERATE_COMMAND in str(exc.value)


def test_bar_charts(results):
    ann, fac, sim = results
    out = "contact_force_increment_N"
    floor = ann.calibration.null_floor
    one = plots.contribution_bars(ann, out, null_floor=floor)
    assert isinstance(one, hv.Overlay)
    bars, errs, line = one.values()  # error bars are drawn over the bars, then the floor
    assert isinstance(errs, hv.ErrorBars) and isinstance(line, hv.HLine)
    assert line.data == pytest.approx(100 * ann.calibration.floor("garson"))
    assert bars.vdims[0].unit == "%"
    d = bars.dframe()
    assert d.iloc[:, 1].max() == pytest.approx(100 * ann.contributions.query(
        f"output == '{out}' and method == 'garson'")["value"].max())
    assert list(errs.dframe().iloc[:, 0]) == list(d.iloc[:, 0])  # same order as the bars
    three = plots.contribution_bars(ann, out, ("garson", "garson_classic", "olden"), null_floor=floor)
    assert isinstance(three, hv.Layout) and len(three) == 3
    # Olden has its own order (by magnitude) and a floor on both sides of zero
    olden = three.values()[2]
    o = olden.values()[0].dframe().iloc[:, 1].abs().to_numpy()
    assert np.all(np.diff(o) <= 1e-9)
    assert sum(isinstance(e, hv.HLine) for e in olden.values()) == 2
    groups = plots.group_bars(ann, null_floor=floor)
    assert len(groups) == 2
    sob = plots.sobol_bars(fac, out)
    assert len(sob) == 2
    cal = plots.calibration_bars(ann.calibration)
    assert len(cal) == len(ann.calibration.summary.query("method == 'garson'"))
    cmp_ = plots.factor_comparison(ann, fac, out, null_floor=floor)
    assert len(cmp_) == 2
    for obj in (one, three, groups, sob, cal, cmp_, plots.factor_bars(ann, out, null_floor=floor),
                plots.sobol_bars(sim, "rail_displacement_m", "ST")):
        fig = hv.render(obj, backend="bokeh")  # renders without error
        if hasattr(fig, "children"):  # a grid of panels: no axis shared between them
            ranges = [p.y_range for p, *_ in fig.children]
            assert len({id(r) for r in ranges}) == len(ranges)
    with pytest.raises(ValueError, match="no contributions"):
        plots.contribution_bars(ann, "wheel_acceleration_m_s2")


def test_charts_are_written_offline_as_html_and_png(results, tmp_path):
    ann, _, _ = results
    chart = plots.contribution_bars(ann, "rail_displacement_m", ("garson", "olden"),
                                    null_floor=ann.calibration.null_floor)
    html = save_chart(chart, tmp_path / "c.html")
    png = save_chart(chart, tmp_path / "c.png")
    text = html.read_text(encoding="utf-8")
    assert "cdn.bokeh.org" not in text and "Bokeh.embed" in text  # BokehJS inlined
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for p in (html, png):
        assert oct(p.stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    assert sorted(f.name for f in tmp_path.iterdir()) == ["c.html", "c.png"]  # no temporaries
    with pytest.raises(ValueError, match="html, png or svg"):
        save_chart(chart, tmp_path / "c.jpg")
    with pytest.raises(Exception):  # an error is raised, never swallowed
        save_chart(object(), tmp_path / "bad.html")
    assert not (tmp_path / "bad.html").exists()


@pytest.mark.slow
def test_write_figures_writes_every_chart(results, tmp_path):
    ann, fac, sim = results
    written = write_figures(tmp_path, ann, fac, sim)
    names = {p.name for p in written}
    for stem in ("ann_contact_force_increment_N", "ann_factors_rail_displacement_m", "ann_groups",
                 "ann_calibration", "sobol_factorial_rail_displacement_m",
                 "sobol_simulator_contact_force_increment_N"):
        assert {f"{stem}.html", f"{stem}.png"} <= names, stem


def test_import_does_not_pull_in_plotting_libraries():
    code = ("import sys, railviz.sensitivity, railviz.sensitivity.plots; "
            "print(any(m in sys.modules for m in ('holoviews', 'panel', 'bokeh')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
