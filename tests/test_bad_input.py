import numpy as np
import pytest

import railviz
from railviz import newmark, presets
from railviz._validation import RailvizWarning
from railviz.irregularity import MeasuredProfile, WheelFlat
from railviz.simulation import check_run


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(speed=-5.0), r"speed must be in \(0, 200\] \[m/s\], got -5.0"),
        (dict(speed=float("inf")), r"speed must be finite"),
        (dict(dt=0.0), r"dt must be > 0 \[s\]"),
        (dict(dt=1e-3), r"dt must be in \(0, .*\] \[s\] to resolve the pinned-pinned"),
        (dict(n_modes=0), r"n_modes must be an integer in \[1, 5000\]"),
        (dict(initial="moving"), r"initial must be 'static' or 'rest', got 'moving'"),
        (dict(filter_cutoff=6000.0), r"filter_cutoff must be in \[1, 5000\) \[Hz\]"),
        # far below 1 Hz the filter's design is singular: refused before the run
        (dict(filter_cutoff=1e-9), r"filter_cutoff must be in \[1, 5000\) \[Hz\], got 1e-09"),
        (dict(n_modes=100_000), r"n_modes must be an integer in \[1, 5000\]"),
        (dict(irregularity="fra6"), r"irregularity must be None or an object with a deviation"),
    ],
)
def test_simulate_rejects_bad_arguments(aln688, alcamo, kwargs, pattern):
    args = dict(speed=25.0)
    args.update(kwargs)
    speed = args.pop("speed")
    with pytest.raises(ValueError, match=pattern):
        railviz.simulate(aln688, alcamo, speed, **args)


def test_check_run_refuses_what_simulate_refuses_without_running(aln688, alcamo):
    plan = check_run(aln688, alcamo, 25.0)
    assert plan.n_steps == int((alcamo.length - 2 * alcamo.sleeper_spacing
                                - aln688.wheel_span) / (25.0 * 1e-4) + 1e-9)
    assert plan.memory > 8 * 3 * (alcamo.n_modes + 2 * alcamo.n_sleepers) ** 2
    short = MeasuredProfile([0.0, 10.0], [0.0, 0.001])
    with pytest.raises(ValueError, match="leaves the measured profile"):
        check_run(aln688, alcamo, 25.0, short)
    with pytest.raises(ValueError, match="leaves the measured profile"):
        railviz.simulate(aln688, alcamo, 25.0, short)


def test_vehicle_must_fit_on_track(aln688, alcamo):
    short = alcamo.replace(length=15.0, mode_count=None)
    with pytest.raises(ValueError, match=r"track length must be > 19.7 m to hold the train"):
        railviz.simulate(aln688, short, 25.0)


def test_not_a_vehicle_or_track(aln688, alcamo):
    with pytest.raises(ValueError, match="vehicle must be a Vehicle or a Train"):
        railviz.simulate("ALn688", alcamo, 25.0)
    with pytest.raises(ValueError, match="track must be a Track"):
        railviz.simulate(aln688, "alcamo-marsala", 25.0)


def test_blow_up_stops_with_clear_error(aln688, alcamo):
    # The explicit member of the Newmark family (beta = 0) is unstable at this dt for the
    # kHz rail modes: the run must stop with a message suggesting a smaller step.
    explicit = newmark.NewmarkSettings(beta=0.0, gamma=0.5)
    with pytest.raises(railviz.SimulationDivergedError, match="try a smaller time step"):
        railviz.simulate(aln688, alcamo, 25.0, dt=1e-4, settings=explicit)


def test_wheel_flat_hits_once_per_revolution_on_its_wheel(aln688, alcamo):
    r = aln688.wheel_radius
    flat = WheelFlat(depth=0.3e-3, length=0.08, wheel=1, wheel_radius=r, phase=1.0)
    res = railviz.simulate(aln688, alcamo, 20.0, flat)
    p = res.contact_force
    rise = p[:, 1] - res.static_wheel_loads[1]
    # impacts: local maxima above 20 % of the static load
    peaks = np.flatnonzero((rise[1:-1] > 0.2 * res.static_wheel_loads[1])
                           & (rise[1:-1] >= rise[:-2]) & (rise[1:-1] > rise[2:])) + 1
    times = res.time[peaks]
    # group peaks closer than 10 ms into one impact
    impacts = times[np.concatenate([[True], np.diff(times) > 0.01])]
    period = 2 * np.pi * r / 20.0
    np.testing.assert_allclose(np.diff(impacts), period, rtol=0.02)
    # the other wheels feel it only through the track: far smaller
    others = np.delete(p - res.static_wheel_loads, 1, axis=1)
    assert np.abs(others).max() < 0.3 * rise.max()


def test_wheel_flat_takes_the_vehicles_radius(aln688, alcamo):
    flat = WheelFlat(depth=2e-4, length=0.06, wheel=2)
    with pytest.raises(ValueError, match="wheel_radius of the wheel flat is not set"):
        flat.deviation([1.0], [1.0], 2)
    res = railviz.simulate(aln688, alcamo.replace(length=30.0, mode_count=None), 25.0, flat,
                           fit_length=True)
    assert f"radius {aln688.wheel_radius:g} m" in res.description["irregularity"]
    # a flat deeper than its length allows on this wheel is caught once the radius is known
    with pytest.raises(ValueError, match="depth must be <="):
        railviz.simulate(aln688, alcamo, 25.0, WheelFlat(depth=1e-3, length=0.05))


def test_wheel_flat_on_missing_wheel_or_wrong_radius(aln688, alcamo):
    with pytest.raises(ValueError, match=r"wheel of the wheel flat must be in \[0, 3\]"):
        railviz.simulate(aln688, alcamo, 25.0, WheelFlat(depth=2e-4, length=0.06, wheel=4,
                                                         wheel_radius=aln688.wheel_radius))

    with pytest.warns(RailvizWarning, match="differs from wheel 0's rolling radius"):
        railviz.simulate(aln688, alcamo.replace(length=30.0, mode_count=None), 25.0,
                         WheelFlat(depth=2e-4, length=0.06, wheel=0, wheel_radius=0.6),
                         fit_length=True)
