"""``railviz sensitivity STUDY_DIR --out DIR``."""

import argparse

import pytest

from railviz import cli
from railviz.sensitivity import DYNAMIC_OUTPUTS, _cli, load_precomputed
from railviz.testing import synthetic_study_table


def _parser():
    p = argparse.ArgumentParser(prog="railviz")
    _cli.register(p.add_subparsers(dest="command", required=True))
    return p


def _run(argv):
    args = _parser().parse_args(argv)
    return args.func(args)


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    df = synthetic_study_table(lambda x: 3 * x["speed_m_s"] + x["subgrade_stiffness_N_m"] ** 2,
                               noise=0.05, seed=0)
    df.to_csv(d / "results.csv", index=False)
    return d


def test_cli_writes_tables_report_and_plots(study_dir, tmp_path, capsys):
    out = tmp_path / "out"
    code = _run(["sensitivity", str(study_dir), "--out", str(out), "--networks", "6",
                 "--iterations", "3000", "4000", "--bootstrap", "20", "--no-progress",
                 "--outputs", "contact_force_increment_N", "--no-calibration"])
    assert code == 0
    for name in ("ann_contributions.csv", "ann_factors.csv", "ann_groups.csv", "ann_summary.csv",
                 "ann_networks.csv", "sobol_factorial.csv", "comparison_factorial.csv",
                 "agreement_factorial.csv", "paper_comparison.csv", "report.md", "sensitivity.csv"):
        assert (out / name).is_file(), name
    printed = capsys.readouterr()
    assert "admissible networks (acceptable reading of Table 6)" in printed.out
    assert printed.err == ""

    tables = load_precomputed(out / "sensitivity.csv")
    assert set(tables["ann_summary"]["output"]) == {"contact_force_increment_N"}
    plots = {p.name for p in (out / "plots").iterdir()}
    assert {"ann_contact_force_increment_N.html", "ann_contact_force_increment_N.png"} <= plots


def test_cli_defaults_to_the_dynamic_outputs_and_reports_empty_outputs_in_plain_lines(
        study_dir, tmp_path, capsys):
    # far too short training: no network passes Table 6, so no output has a hierarchy
    out = tmp_path / "out"
    code = _run(["sensitivity", str(study_dir), "--out", str(out), "--networks", "5",
                 "--iterations", "2", "4", "--no-factorial", "--no-plots", "--no-progress",
                 "--no-calibration"])
    assert code == 0
    printed = capsys.readouterr()
    lines = printed.out.splitlines()

    for name in DYNAMIC_OUTPUTS:
        msg = [ln for ln in lines if ln.startswith(f"{name}: ")]
        assert len(msg) == 1 and "no ANN hierarchy for this output" in msg[0], name
    assert "Warning" not in printed.out + printed.err and printed.err == ""
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "no network passed Table 6" in report


def test_cli_two_sided_reading(study_dir, tmp_path, capsys):
    code = _run(["sensitivity", str(study_dir), "--out", str(tmp_path / "o"), "--networks", "5",
                 "--iterations", "2", "4", "--no-factorial", "--no-plots", "--no-progress",
                 "--no-calibration", "--reading", "two-sided", "--outputs", "absolute"])
    assert code == 0
    assert "two-sided reading of Table 6" in capsys.readouterr().out


def test_cli_is_registered_in_railviz_cli(study_dir, tmp_path):
    code = cli.main(["sensitivity", str(study_dir), "--out", str(tmp_path / "o"), "--no-ann",
                     "--bootstrap", "10", "--no-plots", "--no-progress"])
    assert code == 0
    assert (tmp_path / "o" / "sobol_factorial.csv").is_file()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--iterations", "500", "100"], "MIN <= MAX"),
        (["--no-ann", "--no-factorial"], "nothing to do"),
        (["--simulator-sobol", "100"], "power of two"),
        (["--iterations", "10", "2000000"], "at most 1000000"),
        (["--networks", "5000"], "--networks must be at most 1000"),
        (["--bootstrap", "1000000"], "--bootstrap must be at most 100000"),
    ],
)
def test_cli_bad_options_exit_2_with_one_line(study_dir, tmp_path, capsys, extra, message):
    code = _run(["sensitivity", str(study_dir), "--out", str(tmp_path / "x"), "--no-progress", *extra])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("railviz: error:") and message in err and err.count("\n") == 1


def test_cli_missing_study_exit_2(tmp_path, capsys):
    assert _run(["sensitivity", str(tmp_path / "nope"), "--out", str(tmp_path / "x")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert _run(["sensitivity", str(tmp_path / "empty"), "--out", str(tmp_path / "x")]) == 2
    assert "results.csv" in capsys.readouterr().err


def test_cli_table_without_study_columns_exit_2(tmp_path, capsys):
    d = tmp_path / "bad"
    d.mkdir()
    (d / "results.csv").write_text("case_id,status\na,ok\n")
    assert _run(["sensitivity", str(d), "--out", str(tmp_path / "x"), "--no-progress"]) == 2
    assert "lacks the column" in capsys.readouterr().err
