import argparse
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import railviz
from railviz import presets
from railviz.cli import build_parser, main


def test_simulate_writes_csv_with_units(tmp_path, capsys):
    out = tmp_path / "result.csv"
    code = main(["simulate", "--vehicle", "C62A", "--track", "alcamo-marsala", "--speed-kmh",
                 "90", "--irregularity", "fra6", "--seed", "1", "--out", str(out), "--quiet"])
    assert code == 0
    text = capsys.readouterr().out
    for key in ("degrees of freedom", "static wheel load", "peak contact force",
                "minimum contact force", "dynamic factor", "peak rail acceleration",
                "peak sleeper acceleration", "steps with loss of contact", "run time"):
        assert key in text
    df = pd.read_csv(out)
    expected = (["time_s"] + [f"contact_force_{j}_N" for j in range(1, 5)]
                + ["rail_displacement_m", "rail_acceleration_m_s2", "sleeper_acceleration_m_s2",
                   "rail_sleeper_force_N", "wheel_displacement_1_m", "wheel_acceleration_4_m_s2"])
    assert set(expected) <= set(df.columns)
    assert np.all(np.diff(df["time_s"]) > 0)


def test_defects_and_profile_and_train(tmp_path, capsys):
    prof = tmp_path / "profile.csv"
    x = np.linspace(0, 130, 2601)
    pd.DataFrame({"chainage_m": x, "deviation_m": 1e-3 * np.sin(x)}).to_csv(prof, index=False)
    code = main(["simulate", "--vehicles", "2", "--profile", str(prof), "--dip",
                 "depth=0.001,length=0.5,position=30", "--wheel-flat",
                 "depth=0.0002,length=0.06,wheel=0", "--quiet", "--speed-kmh", "60"])
    assert code == 0
    text = capsys.readouterr().out
    assert "2 x ALn688" in text


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--speed-kmh", "-10"], "--speed-kmh must be in (0, 720] [km/h], got -10.0"),
        (["--vehicle", "TGV"], "vehicle must be one of"),
        (["--irregularity", "fra9"], "--irregularity must be one of"),
        (["--dt", "0.01"], "--dt must be in"),
        (["--dip", "depth=0.001,length=0.5"], "position"),
        # the simulation's checks, in the words of the options the user typed
        (["--end-distance", "99"], "--end-distance must be in [0, 32.175] [m], got 99.0"),
        (["--start", "nan"], "--start must be finite [m], got nan"),
        (["--vehicles", "2", "--spacing", "1"], "--spacing must be > 18.4 m"),
        (["--observe", "1e9"], "--observe must hold positions in (0, 64.35) m"),
        # a length you set is run as given: one too short for mid-track is refused, naming
        # the shortest that works (2 x (18.4 + 2 x 3.846) m) and the option that lengthens it
        (["--track", "uic60-rigid-sand", "--track-length", "40.2"],
         "--track-length must be >= 52.18 m for every wheel of ALn688 to pass mid-track"),
    ],
)
def test_bad_input_one_line_status_2_no_file(tmp_path, argv, fragment):
    out = tmp_path / "r.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "railviz.cli", "simulate", "--quiet", "--out", str(out), *argv],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("railviz: error:")
    assert fragment in err[0]
    assert not out.exists()
    assert not list(tmp_path.glob("*.part"))


def test_presets_command(capsys):
    assert main(["presets"]) == 0
    listing = capsys.readouterr().out
    assert "ALn688" in listing and "uic60-elastic-clay" in listing
    assert main(["presets", "uic60-elastic-clay"]) == 0
    detail = capsys.readouterr().out
    assert "Table 4" in detail and "rail_pad_stiffness" in detail and "N/m" in detail


def test_presets_command_shows_derived_values(capsys):
    assert main(["presets", "alcamo-marsala"]) == 0
    text = capsys.readouterr().out
    assert "None" not in text
    lines = {line.split()[0]: line.split()[1:] for line in text.splitlines()[1:] if line.strip()}
    assert lines["hertz_constant"][0] == "default"
    assert float(lines["hertz_constant[ALn688]"][0]) == pytest.approx(9.35e10, rel=1e-3)
    assert lines["n_sleepers"][0] == "100" and lines["n_modes"][0] == "200"
    assert lines["characteristic_length"][1] == "m"
    assert main(["presets", "ALn688"]) == 0
    lines = {line.split()[0]: line.split()[1:] for line in capsys.readouterr().out.splitlines()
             if line.strip()}
    assert float(lines["static_wheel_load"][0]) == pytest.approx(9.81 * (28800 / 8 + 3600 / 4
                                                                          + 500 / 2), rel=1e-5)
    assert lines["static_wheel_load"][1] == "N"


def test_presets_command_unknown_name_is_one_line(capsys):
    assert main(["presets", "TGV"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("railviz: error: preset must be one of")


def _parsers(parser, path=("railviz",)):
    """Every (command path, parser) below ``parser``, sub-commands of sub-commands too."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*path, name))


def test_every_help_shows_each_default_in_one_spelling():
    seen = 0
    for path, parser in _parsers(build_parser()):
        text = " ".join(parser.format_help().split())
        assert "[default:" not in text and "(default " not in text, path
        formatter = parser._get_formatter()
        for action in parser._actions:
            if (not action.option_strings or action.help == argparse.SUPPRESS
                    or action.default in (None, False, argparse.SUPPRESS)
                    or isinstance(action, (argparse._HelpAction, argparse._VersionAction))):
                continue
            line = formatter._expand_help(action)
            assert "default" in line, f"{' '.join(path)} {action.option_strings[0]}: {line!r}"
            seen += 1
    assert seen > 30  # simulate, study, sensitivity, receptance, decay-rate and app options


def test_one_spelling_for_each_option_across_commands():
    visible = set()
    for _, parser in _parsers(build_parser()):
        visible |= {o for a in parser._actions if a.help != argparse.SUPPRESS
                    for o in a.option_strings}
    assert "--modes" in visible and "--no-progress" in visible
    # old spellings stay accepted as hidden aliases, never shown beside the new ones
    for name in visible:
        assert name.replace("--n-", "--") == name or name.replace("--n-", "--") not in visible
    assert not visible & {"--n-modes", "--quiet", "--n-jobs", "--num-samples"}


def test_the_command_shows_each_warning_once_on_one_line_as_a_collector_keeps_it(capsys):
    from railviz import cli
    from railviz._validation import RailvizWarning
    from railviz._warnings import collecting, warn

    text = "the rail pad\n    is   stiff;\tthe\r\nrun goes on "
    with collecting() as kept:
        warn(text)  # what a study's case keeps in its record
    show = cli._OneLineWarnings()  # noqa: SLF001
    for _ in range(2):
        show(text, RailvizWarning, "railviz/x.py", 1)
    err = capsys.readouterr().err
    assert kept == ["the rail pad is stiff; the run goes on"]
    assert err == f"railviz: warning: {kept[0]}\n"


def test_a_train_with_an_end_distance_runs_on_a_section_lengthened_for_both(capsys):
    # the section must be long enough for the train, its lead-in and lead-out and the 10 m kept
    # from the rail ends: lengthened once, for all of them
    code = main(["simulate", "--vehicles", "2", "--end-distance", "10", "--quiet"])
    out = capsys.readouterr().out
    assert code == 0
    longer = float(re.search(r"lengthened from 64.35 to ([0-9.]+) m", out).group(1))
    assert longer >= railviz.simulation.shortest_section(
        presets.track("alcamo-marsala"), railviz.Train.of(presets.vehicle("ALn688"), 2), 10.0)


def test_fit_length_lengthens_a_given_track_length(capsys):
    code = main(["simulate", "--track", "uic60-rigid-sand", "--track-length", "40.2",
                 "--fit-length", "--quiet", "--speed-kmh", "108"])
    assert code == 0
    assert "(lengthened from 40.2 to 52.2 m" in capsys.readouterr().out
