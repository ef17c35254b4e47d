"""``railviz sensitivity STUDY_DIR --out DIR``."""

import argparse
import dataclasses
import os
import re
import shutil
import stat

import pandas as pd
import pytest

from railviz import cli
from railviz.sensitivity import (
    DYNAMIC_OUTPUTS,
    SOBOL_ESTIMATORS,
    _cli,
    load_precomputed,
    load_simulator_precomputed,
    report,
    simulator,
    simulator_sobol,
)
from railviz.sensitivity.simulator import SIMULATOR_OUTPUTS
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
                 "ann_networks.csv", "sobol_factorial.csv", "sobol_groups.csv",
                 "comparison_groups.csv", "comparison_factorial.csv",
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


class _Interrupted:
    """A table cell whose writing is interrupted, as Ctrl-C would interrupt it."""

    def __str__(self):
        raise KeyboardInterrupt

    __repr__ = __str__


def _files(folder):
    return {p.name: (p.read_bytes(), stat.S_IMODE(p.stat().st_mode))
            for p in folder.iterdir() if p.is_file()}


def test_cli_tables_are_written_whole_or_not_at_all_and_readable(study_dir, tmp_path,
                                                                  monkeypatch):
    argv = ["--no-ann", "--bootstrap", "10", "--no-plots", "--no-progress"]
    mask = os.umask(0o022)  # the usual umask: files readable by all, as open() makes them
    try:
        out = tmp_path / "o"
        assert _run(["sensitivity", str(study_dir), "--out", str(out), *argv]) == 0
        first = _files(out)
        assert "sobol_groups.csv" in first and "sobol_factorial.csv" in first
        assert {mode for _, mode in first.values()} == {0o644}, first.keys()

        real = _cli.group_sobol

        def interrupted_in_writing(*args, **kwargs):  # the groups' table, halfway through
            result = real(*args, **kwargs)
            table = result.indices.astype(object)
            table.iloc[len(table) // 2, 0] = _Interrupted()
            return dataclasses.replace(result, indices=table)

        monkeypatch.setattr(_cli, "group_sobol", interrupted_in_writing)
        for folder in (out, tmp_path / "fresh"):  # a rerun over the tables, and a first run
            with pytest.raises(KeyboardInterrupt):
                _run(["sensitivity", str(study_dir), "--out", str(folder), *argv])
        assert _files(out) == first  # the previous tables, every byte, and nothing else
        fresh = _files(tmp_path / "fresh")  # the tables before, whole; none of the groups'
        assert set(fresh) == {"sobol_factorial.csv", "sobol_factorial_summary.csv"}
        assert all(fresh[name] == first[name] for name in fresh)
    finally:
        os.umask(mask)


# --------------------------------------------------------------------------------------------
# Sobol indices on the simulator from the command line: --simulator-sobol-from, --estimator
# --------------------------------------------------------------------------------------------
def _speed_alone(case):
    """Stands in for the simulator: every output is a multiple of the speed alone."""
    speed = case.inputs()["speed_m_s"]
    return {name: speed * (k + 1) for k, name in enumerate(SIMULATOR_OUTPUTS)}


@pytest.fixture(scope="module")
def sobol_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sobol") / "runs"
    simulator_sobol(folder, 32, seed=0, n_jobs=1, progress=False, evaluate=_speed_alone,
                    num_resamples=100)
    return folder


def _tree(folder):
    return {p: p.stat().st_mtime_ns for p in folder.rglob("*")}


def _speed_rows(out):
    df = pd.read_csv(out / "sobol_simulator.csv")
    return df[df["input"] == "speed_m_s"].set_index(["output", "index"])


def test_cli_estimator_reaches_the_simulator_indices(sobol_folder, tmp_path, capsys):
    before = _tree(sobol_folder)
    common = ["sensitivity", "--no-ann", "--no-factorial", "--no-plots", "--no-progress",
              "--simulator-sobol-from", str(sobol_folder)]
    assert cli.main([*common, "--out", str(tmp_path / "ratio")]) == 0
    assert cli.main([*common, "--out", str(tmp_path / "salt"), "--estimator", "saltelli"]) == 0
    printed = capsys.readouterr()
    assert printed.err == "" and "ratio estimators, N = 32" in printed.out
    # speed drives every output alone: the ratio estimators give exactly 1 with no scatter,
    # SALib's estimators scatter about 1 (their variance comes from other runs)
    ratio, salt = _speed_rows(tmp_path / "ratio"), _speed_rows(tmp_path / "salt")
    assert (ratio["estimate"] == 1.0).all() and (ratio["half_width"] == 0.0).all()
    assert (salt.xs("S1", level="index")["half_width"] > 0.0).all()
    summary = pd.read_csv(tmp_path / "salt" / "sobol_simulator_summary.csv")
    assert set(summary["estimator"]) == {"saltelli"}
    assert set(summary["output"]) == set(DYNAMIC_OUTPUTS)  # the default --outputs
    assert _tree(sobol_folder) == before  # the folder is read, never written


def test_cli_write_package_data_writes_every_output_of_the_simulator_folder(
        sobol_folder, tmp_path, monkeypatch, capsys):
    shipped_ann = tmp_path / "pkg" / "sensitivity_paper.csv"
    shipped_sobol = tmp_path / "pkg" / "sobol_simulator_paper.csv"
    monkeypatch.setattr(report, "PRECOMPUTED_PATH", shipped_ann)
    monkeypatch.setattr(simulator, "SIMULATOR_PRECOMPUTED_PATH", shipped_sobol)
    code = cli.main(["sensitivity", "--out", str(tmp_path / "o"), "--no-ann", "--no-factorial",
                     "--no-plots", "--no-progress", "--outputs", "absolute",
                     "--simulator-sobol-from", str(sobol_folder), "--write-package-data"])
    assert code == 0
    assert f"wrote {shipped_sobol}" in capsys.readouterr().out
    table = load_simulator_precomputed(shipped_sobol)
    assert set(table["output"]) == set(SIMULATOR_OUTPUTS)  # both sets, whatever --outputs says
    assert set(table["n_base"]) == {32}
    assert not shipped_ann.exists()  # the ANN table is never written without the ANN


@pytest.mark.parametrize("argv, message", [
    (["--estimator", "jansen"], "invalid choice: 'jansen'"),
    (["--simulator-sobol", "4", "--simulator-sobol-from", "x"], "not allowed with argument"),
])
def test_cli_bad_sobol_options_are_usage_errors(study_dir, tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as info:
        cli.main(["sensitivity", str(study_dir), "--out", str(tmp_path / "x"), *argv])
    err = capsys.readouterr().err
    assert info.value.code == 2 and message in err and "Traceback" not in err
    if "jansen" in argv:
        assert all(name in err for name in SOBOL_ESTIMATORS)
    assert not (tmp_path / "x").exists()


def test_cli_help_gives_the_estimator_and_its_default(capsys):
    with pytest.raises(SystemExit):
        cli.main(["sensitivity", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--estimator {ratio,janon,martinez,saltelli}" in text
    assert "(default: ratio)" in text and "--seed S" in text and "default: 0" in text


def test_cli_help_states_each_default_once_as_the_parser_has_it(monkeypatch):
    # other defaults than today's: a help text that repeats a default by hand shows the old one
    monkeypatch.setattr(_cli, "_DEFAULT_ITERATIONS", (123, 456), raising=False)
    monkeypatch.setattr(_cli, "_DEFAULT_OUTPUTS", ("absolute",), raising=False)
    parser = cli.build_parser()
    command = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    sens = command.choices["sensitivity"]
    formatter = sens._get_formatter()
    checked = set()
    for action in sens._actions:
        if action.dest in ("networks", "seed", "bootstrap", "jobs"):
            action.default = 7
        default = action.default
        if (not action.option_strings or default in (None, False, argparse.SUPPRESS)):
            continue
        shown = " ".join(map(str, default)) if isinstance(default, (list, tuple)) else str(default)
        text = " ".join(formatter._expand_help(action).split())
        assert text.count("default") == 1, (action.dest, text)
        assert re.search(rf"(\(|; )default: {re.escape(shown)}[;)]", text), (action.dest, text)
        checked.add(action.dest)
    assert {"outputs", "iterations", "networks", "seed", "bootstrap", "reading",
            "estimator"} <= checked


@pytest.mark.parametrize("argv, message", [
    (["--write-package-data", "--no-calibration"], "needs the ANN with its calibration"),
    (["--write-package-data", "--no-factorial"], "not --no-factorial"),
    (["--simulator-sobol-from", "{tmp}"], "is not a simulator-Sobol folder"),
    (["--no-ann", "--no-factorial"], "nothing to do"),
    (["--estimator", "janon"], "--estimator applies to the Sobol indices on the simulator"),
    (["--local-cluster"], "--local-cluster applies to the Sobol indices on the simulator"),
])
def test_cli_refused_combinations_write_nothing(study_dir, tmp_path, monkeypatch, capsys, argv,
                                                message):
    monkeypatch.setattr(report, "PRECOMPUTED_PATH", tmp_path / "pkg" / "a.csv")
    monkeypatch.setattr(simulator, "SIMULATOR_PRECOMPUTED_PATH", tmp_path / "pkg" / "b.csv")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code = cli.main(["sensitivity", str(study_dir), "--out", str(tmp_path / "x"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("railviz: error:") and message in err
    assert err.count("\n") == 1
    assert not (tmp_path / "x").exists() and not (tmp_path / "pkg").exists()


def test_cli_needs_a_study_for_the_ann_and_factorial(tmp_path, capsys):
    assert cli.main(["sensitivity", "--out", str(tmp_path / "x"), "--no-ann"]) == 2
    assert "STUDY_DIR is needed" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_cli_unfinished_simulator_folder_is_refused_before_anything_is_written(
        sobol_folder, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(simulator, "SIMULATOR_PRECOMPUTED_PATH", tmp_path / "pkg" / "b.csv")
    folder = tmp_path / "runs"
    shutil.copytree(sobol_folder, folder)
    next(p for p in (folder / "cases").rglob("*") if p.is_file()).unlink()  # one run missing
    code = cli.main(["sensitivity", "--out", str(tmp_path / "x"), "--no-ann", "--no-factorial",
                     "--simulator-sobol-from", str(folder), "--write-package-data"])
    err = capsys.readouterr().err
    assert code == 2 and "1 of" in err and "runs are not done" in err and err.count("\n") == 1
    assert not (tmp_path / "x").exists() and not (tmp_path / "pkg").exists()
