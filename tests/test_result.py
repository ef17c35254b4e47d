"""The result objects print as one short line, whatever the length of their histories."""

import numpy as np

from railviz.result import PointResponse


def test_a_point_prints_as_one_short_line():
    n = 100_000
    history = np.linspace(0.0, 1.0, n)
    point = PointResponse(
        position=32.175, sleeper=49, sleeper_position=31.85, rail_displacement=history,
        rail_acceleration=history, rail_acceleration_raw=history, sleeper_displacement=history,
        sleeper_acceleration=history, sleeper_acceleration_raw=history,
        rail_sleeper_force=history, rail_sleeper_force_quasi_static=history,
        rail_displacement_self_weight=1e-4, sleeper_displacement_self_weight=1e-4,
        rail_sleeper_force_self_weight=400.0)
    text = repr(point)
    assert text == "PointResponse(at 32.175 m, sleeper 49 at 31.85 m, 100000 samples)"
    assert str(point) == text
