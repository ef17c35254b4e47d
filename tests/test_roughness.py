"""Short-wave roughness, rail corrugation and the resolution check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import railviz.irregularity as irr
from railviz import cli
from railviz.irregularity import (
    Corrugation,
    RandomProfile,
    RoughnessProfile,
    combined_roughness,
    parse_corrugation,
    parse_roughness,
    resolution_check,
)

TWO_PI = 2.0 * math.pi
R0 = 1e-6  # m, reference roughness of the dB scale


# --------------------------------------------------------------------- roughness spectra


def test_iso3095_limit_is_figure_2():
    # ISO 3095:2013 Figure 2 (also EN 15610:2009 Annex B, "2007 TSI limit"), dB re 1 um
    published = {40: 17.1, 31.5: 15.0, 25: 13.0, 20: 11.0, 16: 9.0, 12.5: 7.0, 10: 4.9,
                 8: 2.9, 6.3: 0.9, 5: -1.1, 4: -3.2, 3.15: -5.0, 2.5: -5.6, 2: -6.2, 1.6: -6.8,
                 1.25: -7.4, 1: -8.0, 0.8: -8.6, 0.63: -9.2, 0.5: -9.8, 0.4: -10.4, 0.315: -11.0}
    spec = irr.roughness_spectrum("iso3095")
    assert dict(zip((round(w * 100, 3) for w in spec.wavelengths), spec.levels)) == published
    # the bands are the base-ten one-third octaves 10^(-k/10) m, k = 4 ... 25
    assert spec.bands == tuple(range(4, 26))
    assert irr.roughness_spectrum_names() == ["iso3095"]


def test_combined_roughness_adds_energy_band_by_band():
    rail = {"wavelengths": [0.1, 0.08, 0.063], "levels": [2.0, 0.0, -3.0]}
    wheel = {"wavelengths": [0.08, 0.063, 0.05], "levels": [0.0, 5.0, 1.0]}
    total = combined_roughness(rail, wheel)
    assert total.wavelengths == (0.1, 0.08, 0.063, 0.05)
    expected = [2.0, 10 * math.log10(2.0), 10 * math.log10(10**-0.3 + 10**0.5), 1.0]
    assert_allclose(total.levels, expected, rtol=0, atol=1e-12)
    assert combined_roughness("iso3095") is irr.roughness_spectrum("iso3095")


def _band_variances(profile):
    n = profile.harmonics_per_band
    a2 = profile.amplitude.reshape(-1, n) ** 2 / 2.0
    return a2.sum(axis=1)


def test_each_band_carries_exactly_its_level():
    profile = RoughnessProfile(wheel="iso3095", level_offset=-4.0)
    levels = np.array(irr.ISO3095_LIMIT_DB) + 10 * math.log10(2.0) - 4.0
    assert_allclose(profile.band_levels, levels, atol=1e-12)
    assert_allclose(_band_variances(profile), R0**2 * 10 ** (levels / 10.0), rtol=1e-12)
    assert profile.std == pytest.approx(R0 * math.sqrt(np.sum(10 ** (levels / 10.0))), rel=1e-12)
    # the harmonics sit inside their bands, equally spaced
    edges = profile.band_edges
    omega = profile.omega.reshape(edges.shape[0], -1)
    assert np.all((omega > edges[:, :1]) & (omega < edges[:, 1:]))
    assert_allclose(edges[:, 1] / edges[:, 0], 10 ** 0.1, rtol=1e-12)


def test_sample_band_powers_reproduce_the_levels():
    # Few harmonics per band, so that a 300 m record spans many repeats of every band's
    # pattern; then the periodogram's power in each band is the band's level.
    profile = RoughnessProfile(seed=5, harmonics_per_band=8)
    dx, length = 0.0007, 300.0
    x = np.arange(0.0, length, dx)
    z = profile.sample(x)
    window = np.hanning(z.size)
    spectrum = np.abs(np.fft.rfft(z * window)) ** 2 * 2.0 / (z.size**2 * np.mean(window**2))
    omega = TWO_PI * np.fft.rfftfreq(z.size, dx)
    for (lo, hi), level in zip(profile.band_edges, profile.band_levels):
        power = spectrum[(omega >= lo) & (omega < hi)].sum()
        assert 10 * math.log10(power / R0**2) == pytest.approx(level, abs=0.2)
    assert np.std(z) == pytest.approx(profile.std, rel=0.02)


def test_band_selection_and_seed():
    profile = RoughnessProfile(wavelength_min=0.02, wavelength_max=0.1)
    assert_allclose(profile.band_wavelengths, 10 ** (-np.arange(10, 18) / 10.0))
    assert profile.shortest_wavelength == pytest.approx(10 ** -1.7 / 10 ** 0.05)
    with pytest.raises(ValueError, match="no roughness band has its centre"):
        RoughnessProfile(wavelength_min=1.0)
    x = np.linspace(0.0, 2.0, 4001)
    a, b = RoughnessProfile(seed=3), RoughnessProfile(seed=3)
    c = RoughnessProfile(seed=4)
    assert a == b and np.array_equal(a.sample(x), b.sample(x))
    assert not np.allclose(a.sample(x), c.sample(x))
    # every wheel sees the same roughness at its own position
    assert np.array_equal(a.deviation(x, x + 3.0, 2), a.sample(x))


def test_roughness_sums_with_the_track_profile():
    track = RandomProfile("fra6", seed=1)
    rough = RoughnessProfile(seed=2)
    total = track + rough
    x = np.linspace(0.0, 10.0, 2001)
    assert_allclose(total.deviation(x, x, 0), track.sample(x) + rough.sample(x), atol=1e-18)
    assert total.shortest_wavelength == rough.shortest_wavelength


# ------------------------------------------------------------------------- corrugation


def test_periodic_corrugation_depth_and_wavelength():
    corr = Corrugation(wavelength=0.05, depth=6e-5)
    dx = 0.05 / 64
    x = np.arange(0.0, 10.0, dx)
    z = corr.deviation(x, x, 0)
    assert z.max() - z.min() == pytest.approx(6e-5, rel=1e-9)  # peak to trough
    assert z.min() == pytest.approx(0.0, abs=1e-18)  # crests at the nominal level
    spectrum = np.abs(np.fft.rfft(z - z.mean()))
    wavelength = 1.0 / np.fft.rfftfreq(z.size, dx)[np.argmax(spectrum)]
    assert wavelength == pytest.approx(0.05, rel=1e-9)
    assert corr.periodic and corr.extent == math.inf


def test_isolated_corrugation_covers_whole_waves():
    corr = Corrugation(wavelength=0.05, depth=6e-5, length=2.02, position=30.0)
    assert corr.n_waves == 40 and corr.extent == pytest.approx(2.0)
    x = np.linspace(28.0, 32.0, 400_001)
    z = corr.deviation(x, x, 1)
    inside = np.abs(x - 30.0) < 1.0
    assert np.all(z[~inside] == 0.0)
    assert z.max() == pytest.approx(6e-5, rel=1e-6)
    # one trough per wave, and value and slope vanish at both ends
    troughs = np.sum((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:]) & (z[1:-1] > 3e-5))
    assert troughs == 40
    ends = corr.deviation(np.array([29.0 + 1e-6, 31.0 - 1e-6]), np.zeros(2), 0)
    assert np.all(ends < 1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(wavelength=0.05, depth=0.05), "depth must be <="),  # mm typed as m
        (dict(wavelength=0.0, depth=1e-5), "wavelength must be > 0"),
        (dict(wavelength=0.05, depth=-1e-5), "depth must be > 0"),
        (dict(wavelength=0.05, depth=1e-5, length=0.01, position=2.0), "length must be >="),
        (dict(wavelength=0.05, depth=1e-5, length=2.0), "position of the corrugated stretch"),
    ],
)
def test_corrugation_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Corrugation(**kwargs)


# ------------------------------------------------------------------------ command line


def test_parse_roughness_and_corrugation():
    assert parse_roughness("") == RoughnessProfile()
    rough = parse_roughness("rail=iso3095,wheel=iso3095,seed=2,offset=5,wavelength_min=0.01,"
                            "harmonics=32")
    assert rough == RoughnessProfile(wheel="iso3095", seed=2, level_offset=5.0,
                                     wavelength_min=0.01, harmonics_per_band=32)
    assert parse_corrugation("wavelength=0.05,depth=5e-5") == Corrugation(0.05, 5e-5)
    assert parse_corrugation("wavelength=0.05,depth=5e-5,length=2,position=30").n_waves == 40
    with pytest.raises(ValueError, match="unknown key 'level'"):
        parse_roughness("level=3")
    with pytest.raises(ValueError, match="seed must be an integer"):
        parse_roughness("seed=two")
    with pytest.raises(ValueError, match=r"missing key\(s\) \['depth'\]"):
        parse_corrugation("wavelength=0.05")


# ------------------------------------------------------------------- resolution check


def test_resolution_check_in_words():
    corr = Corrugation(wavelength=0.05, depth=5e-5)  # 500 Hz at 25 m/s
    assert irr.excitation_frequency(corr, 25.0) == pytest.approx(500.0)
    assert resolution_check(corr, 25.0, 2e-4, highest_mode_frequency=600.0) == []
    (dt_problem,) = resolution_check(corr, 25.0, 2.5e-4)
    assert "50 mm" in dt_problem and "500 Hz" in dt_problem and "dt <= 0.0002 s" in dt_problem
    (mode_problem,) = resolution_check(corr, 25.0, 1e-4, highest_mode_frequency=400.0)
    assert "highest rail mode is at 400 Hz" in mode_problem

    class Modes:  # what the solver passes: angular frequencies [rad/s]
        angular_frequency = TWO_PI * np.array([50.0, 200.0, 400.0])

    assert resolution_check(corr, 25.0, 1e-4, rail_modes=Modes()) == [mode_problem]
    (filter_problem,) = resolution_check(corr, 25.0, 1e-4, filter_cutoff=300.0)
    assert "300 Hz low-pass filter" in filter_problem
    # the paper's case resolves its band easily; a smooth rail has nothing to resolve
    assert resolution_check(RandomProfile("fra6"), 25.0, 1e-4, filter_cutoff=500.0) == []
    assert resolution_check(None, 25.0, 1e-4) == []
    with pytest.raises(ValueError, match="dt must be > 0"):
        resolution_check(corr, 25.0, 0.0)


def test_resolution_limits_as_numbers():
    # 50 mm at 25 m/s excites 500 Hz: ten steps a period need dt <= 0.2 ms
    corr = Corrugation(wavelength=0.05, depth=5e-5)
    limits = irr.resolution_limits(corr, 25.0, 2.5e-4, highest_mode_frequency=400.0, filter_cutoff=300.0)
    assert [limit.kind for limit in limits] == ["time_step", "rail_modes", "filter"]
    dt_limit, mode_limit, filter_limit = limits
    assert dt_limit.frequency == pytest.approx(500.0) and dt_limit.wavelength == 0.05
    assert dt_limit.needed == pytest.approx(2e-4) and dt_limit.steps_given == pytest.approx(8.0)
    assert (mode_limit.value, mode_limit.needed) == (400.0, pytest.approx(500.0))
    assert (filter_limit.value, filter_limit.needed) == (300.0, pytest.approx(500.0))
    # the sentences are these limits in words, one each
    assert len(resolution_check(corr, 25.0, 2.5e-4, highest_mode_frequency=400.0, filter_cutoff=300.0)) == 3
    assert irr.resolution_limits(corr, 25.0, 2e-4, highest_mode_frequency=600.0) == []


def test_simulate_options_build_the_sum(capsys):
    args = cli.build_parser().parse_args([
        "simulate", "--irregularity", "fra6", "--roughness", "--roughness", "seed=3,offset=-5",
        "--corrugation", "wavelength=0.05,depth=5e-5,length=2,position=30"])
    total = cli._irregularity_from_args(args)
    assert total.components == (RandomProfile("fra6"), RoughnessProfile(),
                                RoughnessProfile(seed=3, level_offset=-5.0),
                                Corrugation(0.05, 5e-5, length=2.0, position=30.0))
    # bad values: one line, exit status 2, before anything runs
    assert cli.main(["simulate", "--corrugation", "wavelength=0.05,depth=0.05", "--quiet"]) == 2
    assert cli.main(["simulate", "--roughness", "rail=smooth", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("railviz: error: ") for line in err)
    assert "corrugation" in err[0] or "depth must be <=" in err[0]
    assert "roughness spectrum must be one of" in err[1]
