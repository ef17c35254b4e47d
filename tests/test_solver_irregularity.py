"""The irregularity under the wheels of a run: the fast evaluation along equally spaced points
must give the direct sum's values."""

from __future__ import annotations

import numpy as np
import pytest

import railviz
from railviz import presets
from railviz.irregularity import DippedJoint, RandomProfile, RoughnessProfile, WheelFlat
from railviz.irregularity.base import sum_of_sines, sum_of_sines_along


def _direct(starts, spacing, count, omega_1, d_omega, coeff):
    rolled = spacing * np.arange(count)
    return np.column_stack([sum_of_sines(x + rolled, omega_1, d_omega, coeff) for x in starts])


@pytest.mark.parametrize("n_terms, spacing, count", [
    (1000, 2.5e-3, 17861),    # the paper's case: one frequency block, 12 point blocks
    (5000, 4e-3, 3001),       # several frequency blocks
    (300, 0.05, 777),         # coarse steps: small blocks
    (40, 2.5e-3, 500),        # few terms: summed directly
])
def test_sum_along_points_is_the_direct_sum(n_terms, spacing, count):
    rng = np.random.default_rng(n_terms)
    # amplitudes falling as omega^-2, as a track spectrum's
    omega_1, d_omega = 0.02, 4.1 / n_terms
    omega = omega_1 + d_omega * np.arange(n_terms)
    coeff = (omega[0] / omega) ** 2 * 1e-3 * np.exp(2j * np.pi * rng.random(n_terms))
    starts = np.array([0.37, 12.9, 201.25])
    fast = sum_of_sines_along(starts, spacing, count, omega_1, d_omega, coeff)
    ref = _direct(starts, spacing, count, omega_1, d_omega, coeff)
    # both are round-off away from the exact sum: ~5e-15 of the amplitude
    np.testing.assert_allclose(fast, ref, rtol=0, atol=2e-14 * np.abs(ref).max())


def test_random_profile_along_the_run_equals_its_deviation():
    profile = RandomProfile("fra6", seed=3)
    starts = np.array([1.2, 3.65, 16.1, 18.55])
    fast = profile.deviation_along(starts, 25.0 * 1e-4, 20001)
    rolled = 25.0 * 1e-4 * np.arange(20001)
    for j, x in enumerate(starts):
        ref = profile.deviation(x + rolled, rolled, j)
        np.testing.assert_allclose(fast[:, j], ref, rtol=0, atol=2e-14 * np.abs(ref).max())


def test_combined_and_other_kinds_along_the_run_equal_their_deviation():
    flat = WheelFlat(0.0002, 0.06, wheel=1, wheel_radius=0.46)
    combined = (RandomProfile("fra5", seed=2) + DippedJoint(0.001, 1.0, 20.0) + flat
                + RoughnessProfile(seed=4))
    starts = np.array([2.0, 4.5])
    spacing, count = 40.0 * 1e-4, 9000
    fast = combined.deviation_along(starts, spacing, count)
    rolled = spacing * np.arange(count)
    for j, x in enumerate(starts):
        ref = combined.deviation(x + rolled, rolled, j)
        np.testing.assert_allclose(fast[:, j], ref, rtol=0, atol=2e-14 * np.abs(ref).max())
    # the flat is on wheel 1 only: the difference between the wheels shows it
    assert np.abs(fast[:, 1] - combined.deviation(starts[1] + rolled, rolled, 0)).max() > 1e-5


def test_deviation_along_refuses_bad_input():
    profile = RandomProfile("fra6", seed=1)
    with pytest.raises(ValueError, match="count"):
        profile.deviation_along([1.0], 1e-3, 0)
    with pytest.raises(ValueError, match="spacing"):
        profile.deviation_along([1.0], float("nan"), 10)
    with pytest.raises(ValueError, match="start"):
        profile.deviation_along([[1.0, 2.0]], 1e-3, 10)


def test_run_records_the_profile_under_every_wheel():
    track = presets.track("alcamo-marsala").replace(length=32.5, mode_count=100)
    profile = RandomProfile("fra6", seed=1)
    res = railviz.simulate(presets.vehicle("ALn688"), track, 25.0, profile, filter_cutoff=None,
                           fit_length=True)
    for j in range(4):
        x = res.wheel_position[:, j]
        ref = profile.deviation(x, x - x[0], j)
        np.testing.assert_allclose(res.irregularity[:, j], ref, rtol=0,
                                   atol=1e-13 * np.abs(ref).max())
