"""The dashboard's sensitivity tab without a browser: tables, reruns, and the study root."""

from __future__ import annotations

import os
import warnings

import pytest

from railviz._validation import RailvizWarning
from railviz.app import sensitivity as tab
from railviz.testing import synthetic_study_table


@pytest.fixture(scope="module")
def sensitivity_table(tmp_path_factory):
    """A small precomputed table from a synthetic study (known response, few networks)."""
    from railviz import sensitivity

    table = synthetic_study_table(
        lambda x: 1 + 2 * x["speed_m_s"] + 0.5 * x["rail_pad_stiffness_N_m"], noise=0.01, seed=1)
    with warnings.catch_warnings():  # few, briefly trained networks: fallback selection is fine
        warnings.simplefilter("ignore", RailvizWarning)
        ann = sensitivity.ann_sensitivity(table, n_networks=8, iterations=(1000, 2000), seed=0, calibrate=False)
    factorial = sensitivity.factorial_sobol(table, n_bootstrap=20)
    return sensitivity.write_precomputed(tmp_path_factory.mktemp("sens") / "sens.csv", ann=ann,
                                         factorial=factorial)


def test_tab_degrades_to_a_message(monkeypatch, tmp_path):
    monkeypatch.delenv(tab.TABLE_ENV, raising=False)
    view = tab.SensitivityView(path=tmp_path / "missing.csv", root=tmp_path)
    alert = view.charts()
    assert "not available" in alert.object and tab.regenerate_command() in alert.object


def test_an_unreadable_table_is_reported_without_its_contents(tmp_path):
    secret = tmp_path / "table.csv"
    secret.write_text("password=hunter2,\x00\x01 not a table\n")
    tables, message = tab.load_tables(secret)
    assert tables is None and "hunter2" not in message and "could not be read" in message


def test_charts_show_ann_and_sobol_side_by_side(sensitivity_table, tmp_path):
    view = tab.SensitivityView(path=sensitivity_table, root=tmp_path)
    column = view.charts()
    charts = [obj for row in column.objects if hasattr(row, "objects") for obj in row.objects
              if "rv-sens-chart" in obj.css_classes]
    assert len(charts) == 3  # ANN inputs, ANN groups, Sobol factors (no simulator Sobol here)
    assert view._csv().getvalue().startswith("output,")  # noqa: SLF001


def test_study_folders_are_confined_to_the_root(tmp_path):
    root = tmp_path / "studies"
    (root / "paper").mkdir(parents=True)
    (root / "paper" / "results.csv").write_text("x\n")
    (root / "group" / "sweep").mkdir(parents=True)
    (root / "group" / "sweep" / "results.csv").write_text("x\n")
    outside = tmp_path / "private"
    outside.mkdir()
    (outside / "results.csv").write_text("x\n")
    os.symlink(outside, root / "link")  # a link out of the root is not offered
    assert tab.studies_under(root) == ["paper", "group/sweep"]
    assert tab.resolve_study(root, "paper") == (root / "paper").resolve()
    for escape in ("../private", str(outside), "link"):
        with pytest.raises(ValueError, match="under the server's study root"):
            tab.resolve_study(root, escape)
    view = tab.SensitivityView(root=root)
    assert view.param.study_dir.objects == ["paper", "group/sweep"]
    with pytest.raises(ValueError):
        view.study_dir = "../private"  # not in the list: refused


def test_a_failed_rerun_names_the_folder_not_the_file_contents(tmp_path, sensitivity_table):
    root = tmp_path / "studies"
    (root / "bad").mkdir(parents=True)
    (root / "bad" / "results.csv").write_text("secret-line-1,secret\n1,2\n")
    view = tab.SensitivityView(path=sensitivity_table, root=root)
    view.load()
    view.rerun()  # no server: runs synchronously
    text = view._progress_text.object  # noqa: SLF001
    assert "The rerun on bad failed" in text and "secret" not in text and not view.running
    assert tab.RERUNS.acquire(blocking=False)  # released after the failure
    tab.RERUNS.release()


def test_a_rerun_on_a_study_folder(tmp_path, sensitivity_table):
    from railviz import sensitivity

    root = tmp_path / "studies"
    (root / "synthetic").mkdir(parents=True)
    table = synthetic_study_table(lambda x: 1 + x["speed_m_s"], noise=0.01, seed=2)
    table.to_csv(root / "synthetic" / "results.csv", index=False)
    view = tab.SensitivityView(path=sensitivity_table, root=root)
    view.load()
    view.param.update(study_dir="synthetic", networks=4, epochs_min=200, epochs_max=400)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RailvizWarning)
        view.rerun()
    assert not view.running and view._progress.value == 100  # noqa: SLF001
    assert view.source.startswith("Rerun on synthetic") and "4 networks" in view.source


def test_a_rerun_on_a_partly_run_study_tells_the_visitor_what_the_analyses_warned(tmp_path, sensitivity_table):
    # 40 of the 64 cases ran, and the two vehicles weigh the same: the factorial indices describe
    # the cells present and the networks leave the mass out; the tab must say both, in plain text
    root = tmp_path / "studies"
    (root / "partial").mkdir(parents=True)
    table = synthetic_study_table(lambda x: 1 + x["speed_m_s"], noise=0.01, seed=3).iloc[:40]
    table = table.assign(vehicle_mass_kg=30_000.0)
    table.to_csv(root / "partial" / "results.csv", index=False)
    view = tab.SensitivityView(path=sensitivity_table, root=root)
    view.load()
    view.param.update(study_dir="partial", networks=2, epochs_min=100, epochs_max=200)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        view.rerun()  # no server: runs synchronously, in this thread
    assert not [w for w in caught if issubclass(w.category, RailvizWarning)]  # nothing on the console
    assert not view.running and view._progress.value == 100  # noqa: SLF001
    assert "inputs constant over the study are left out of the networks: ['vehicle_mass_kg']" in view.source
    assert "the table has 40 of the 64 cells of the full factorial" in view.source
    assert "\n" not in view.source and view.source.count("left out") == 1  # one line, each message once
    shown = view.charts().objects[0].object  # the source line above the charts
    assert "40 of the 64 cells" in shown and "vehicle_mass_kg" in shown


def test_inputs_are_explained_and_output_sets_offered(sensitivity_table, tmp_path):
    from railviz import sensitivity

    table = tab.symbols_table()
    assert list(table["symbol"]) == [sensitivity.INPUT_SYMBOLS[n] for n in sensitivity.INPUTS]
    speed = table[table["symbol"] == "V"].iloc[0]
    assert speed["unit"] == "m/s" and speed["range"] == "15 to 40"  # 54 to 144 km/h
    view = tab.SensitivityView(path=sensitivity_table, root=tmp_path)
    view.load()
    dynamic = list(sensitivity.OUTPUT_SETS["dynamic"])  # what the fixture analysed (the default)
    assert list(view.param.output.objects) == dynamic
    view.output_set = "absolute"  # of these only the accelerations were analysed
    assert list(view.param.output.objects) == ["wheel_acceleration_m_s2", "rail_acceleration_m_s2"]
    assert view.output == "wheel_acceleration_m_s2"
