"""Files the command line writes are complete and readable by colleagues."""

import os
import stat

import pandas as pd

from railviz.cli import main


def test_simulate_csv_is_readable_by_others(tmp_path):
    old = os.umask(0o022)
    try:
        out = tmp_path / "run.csv"
        status = main(["simulate", "--track-length", "30", "--fit-length", "--speed-kmh", "120",
                       "--quiet",
                       "--out", str(out)])
    finally:
        os.umask(old)
    assert status == 0
    assert stat.S_IMODE(out.stat().st_mode) == 0o644
    table = pd.read_csv(out)
    assert table["time_s"].is_monotonic_increasing and len(table) > 100
    assert [p.name for p in tmp_path.iterdir()] == ["run.csv"]  # no temporary left behind
