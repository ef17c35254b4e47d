"""Tests of railviz.irregularity: spectra, random and measured profiles, isolated defects."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.signal import welch

import railviz.irregularity as irr
from railviz._validation import RailvizWarning
from railviz.irregularity import (
    CombinedIrregularity,
    DippedJoint,
    MeasuredProfile,
    RandomProfile,
    WheelFlat,
    default_band,
    parse_dip,
    parse_wheel_flat,
    profile_std,
    psd,
    spectrum_names,
)

from helpers import refused_file

TWO_PI = 2.0 * math.pi
FRA_CLASSES = [f"fra{c}" for c in range(1, 7)]


def _long_sample(profile: RandomProfile, length=20_000.0, dx=0.5):
    x = np.arange(0.0, length, dx)
    return x, profile.sample(x)


# --------------------------------------------------------------------------------- spectra


def test_spectrum_names():
    assert spectrum_names() == FRA_CLASSES + ["sncf", "german-low", "german-high"]


def test_fra_unit_conversion_against_hand_computation():
    # FRA class 6 at Omega = 1 rad/m, by hand in the published units:
    # k A_v Oc^2 / (O^2 (O^2 + Oc^2)) = 0.25 * 0.0339 * 0.67980 / (1 * 1.67980)
    #                                 = 3.42976e-3 cm^2/(rad/m) = 3.42976e-7 m^2/(rad/m)
    assert_allclose(psd("fra6", 1.0), 3.42976e-7, rtol=1e-5)
    # Class 1 at 0.1 rad/m: 0.25 * 1.2107 * 0.67980 / (0.01 * 0.69) cm^2/(rad/m)
    expected = 0.25 * 1.2107 * 0.8245**2 / (0.01 * (0.01 + 0.8245**2)) * 1e-4
    assert_allclose(psd("fra1", 0.1), expected, rtol=1e-12)


def test_german_against_hand_computation():
    # 4.032e-7 * 0.8246^2 / ((0.25 + 0.0206^2) (0.25 + 0.8246^2)) = 1.17724e-6 m^2/(rad/m)
    assert_allclose(psd("german-low", 0.5), 1.17724e-6, rtol=1e-5)
    ratio = psd("german-high", [0.1, 1.0, 3.0]) / psd("german-low", [0.1, 1.0, 3.0])
    assert_allclose(ratio, 1.080e-6 / 4.032e-7, rtol=1e-12)


def test_sncf_conversion_from_cycles_per_metre():
    n = np.array([0.01, 0.0489, 0.2, 1.0])  # cycle/m
    s_n = irr.SNCF_A / (1.0 + n / irr.SNCF_N0) ** 3  # m^2/(cycle/m)
    # S_Omega dOmega = S_n dn with Omega = 2 pi n
    assert_allclose(psd("sncf", TWO_PI * n) * TWO_PI, s_n, rtol=1e-12)
    # the chosen level gives ~1 mm over 1-100 m (a high-speed line)
    assert_allclose(profile_std("sncf", 1.0, 100.0), 1.0e-3, rtol=0.01)


def test_fra_class_ordering():
    omega = np.geomspace(0.02, 6.0, 25)
    levels = np.array([psd(name, omega) for name in FRA_CLASSES])
    assert np.all(np.diff(levels, axis=0) < 0.0)  # class 6 smoother than class 1
    stds = [profile_std(name) for name in FRA_CLASSES]
    assert all(a > b for a, b in zip(stds, stds[1:]))
    assert profile_std("german-high") > profile_std("german-low")


def _fra_primitive(w, a_v):
    # int k A Oc^2 / (w^2 (w^2 + Oc^2)) dw = k A (-1/w - atan(w/Oc)/Oc)
    return irr.FRA_K * a_v * 1e-4 * (-1.0 / w - math.atan(w / irr.FRA_OMEGA_C) / irr.FRA_OMEGA_C)


def _german_primitive(w, a_v):
    oc, orr = irr.GERMAN_OMEGA_C, irr.GERMAN_OMEGA_R
    f = a_v * oc**2 / (oc**2 - orr**2)
    return f * (math.atan(w / orr) / orr - math.atan(w / oc) / oc)


def _sncf_primitive(w):
    w0 = TWO_PI * irr.SNCF_N0
    return -(irr.SNCF_A / TWO_PI) * w0 / (2.0 * (1.0 + w / w0) ** 2)


@pytest.mark.parametrize("name", spectrum_names())
def test_profile_std_matches_closed_form(name):
    lo, hi = default_band(name)
    w1, w2 = TWO_PI / hi, TWO_PI / lo
    if name.startswith("fra"):
        a_v = irr.FRA_AV_CM2[int(name[-1])]
        var = _fra_primitive(w2, a_v) - _fra_primitive(w1, a_v)
    elif name.startswith("german"):
        a_v = irr.GERMAN_AV[name]
        var = _german_primitive(w2, a_v) - _german_primitive(w1, a_v)
    else:
        var = _sncf_primitive(w2) - _sncf_primitive(w1)
    assert_allclose(profile_std(name), math.sqrt(var), rtol=1e-8)


def test_default_bands():
    assert default_band("fra4") == (1.524, 304.8)
    assert default_band("sncf") == (1.0, 100.0)
    assert default_band("German-High") == (1.0, 100.0)


def test_spectrum_errors():
    with pytest.raises(ValueError, match="spectrum must be one of"):
        psd("fra7", 1.0)
    with pytest.raises(ValueError, match="omega must be > 0"):
        psd("fra6", [1.0, 0.0])
    with pytest.raises(ValueError, match="omega must be finite|entries of omega"):
        psd("fra6", [np.nan])
    with pytest.raises(ValueError, match="wavelength_max must be > wavelength_min"):
        profile_std("fra6", 10.0, 5.0)
    with pytest.raises(ValueError, match="wavelength_min"):
        profile_std("fra6", -1.0, 5.0)


# ------------------------------------------------------------------------- random profile


@pytest.mark.parametrize("name", ["fra6", "sncf", "german-high"])
def test_sample_variance_equals_psd_integral(name):
    profile = RandomProfile(name, seed=3)
    _, z = _long_sample(profile)
    target = profile_std(name, profile.wavelength_min, profile.wavelength_max)
    # discrete sum of the generator vs the integral of the spectrum (midpoint rule)
    assert_allclose(profile.std, target, rtol=0.01)
    # spatial variance of a 20 km sample vs the integral (seeds 0-19 stay within 0.4 %)
    assert_allclose(np.std(z), target, rtol=0.02)
    assert abs(np.mean(z)) < 0.05 * target


@pytest.mark.parametrize("name", ["fra6", "sncf"])
def test_welch_estimate_matches_target_psd(name):
    profile = RandomProfile(name, seed=11)
    dx = 0.25
    _, z = _long_sample(profile, dx=dx)
    n, s_n = welch(z, fs=1.0 / dx, nperseg=2048)  # one-sided, m^2/(cycle/m)
    omega, s_omega = TWO_PI * n, s_n / TWO_PI  # one-sided, m^2/(rad/m)
    w_inf, w_sup = TWO_PI / profile.wavelength_max, TWO_PI / profile.wavelength_min
    edges = np.geomspace(max(0.1, 3 * w_inf), 0.95 * w_sup, 9)  # inside the default band
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (omega >= a) & (omega < b)
        estimate = np.trapezoid(s_omega[sel], omega[sel])
        fine = np.linspace(omega[sel][0], omega[sel][-1], 2001)
        target = np.trapezoid(psd(name, fine), fine)
        # seeds 0-7 stay within 3.5 % on a 20 km sample
        assert estimate / target == pytest.approx(1.0, abs=0.10), (a, b)
    # and nothing outside the band (shorter than wavelength_min): only window leakage
    above = omega > 1.3 * w_sup
    assert np.max(s_omega[above]) < 1e-6 * psd(name, w_sup)


def test_same_seed_same_profile_different_seed_different():
    x = np.linspace(0.0, 500.0, 2001)
    a = RandomProfile("fra6", seed=5).sample(x)
    b = RandomProfile("fra6", seed=5).sample(x)
    c = RandomProfile("fra6", seed=6).sample(x)
    assert np.array_equal(a, b)
    assert RandomProfile("fra6", seed=5) == RandomProfile("fra6", seed=5)
    assert np.corrcoef(a, c)[0, 1] < 0.5
    assert not np.allclose(a, c)


def test_profile_is_pinned():
    # default_rng(1) is PCG64: these numbers are the same on every machine. A change here means
    # the generator (phases, frequencies or amplitudes) changed.
    z = RandomProfile(wavelength_min=1.0, wavelength_max=100.0).sample([0.0, 10.0, 123.456,
                                                                        1000.0])
    assert_allclose(
        z,
        [0.0010538877462381705, -0.0014007933618650267, -0.0021268769822948026,
         -0.005773351308285206],
        rtol=1e-9,
    )


def test_fast_evaluation_matches_direct_sum():
    profile = RandomProfile("sncf", seed=2, n_frequencies=300)
    x = np.concatenate([np.linspace(-50.0, 50.0, 777), [1e4, 5e4]])
    direct = np.sin(np.outer(x, profile.omega) + profile.phase) @ profile.amplitude
    assert_allclose(profile.sample(x), direct, rtol=0, atol=1e-10 * profile.std)


def test_frequencies_follow_eq28():
    profile = RandomProfile("fra6", wavelength_min=2.0, wavelength_max=50.0, n_frequencies=10)
    w_inf, w_sup = TWO_PI / 50.0, TWO_PI / 2.0
    d = (w_sup - w_inf) / 10
    assert_allclose(profile.omega, w_inf + (np.arange(1, 11) - 0.5) * d, rtol=1e-14)
    assert_allclose(profile.amplitude, np.sqrt(2.0 * psd("fra6", profile.omega) * d))
    assert np.all((profile.phase >= 0.0) & (profile.phase < TWO_PI))


def test_random_profile_deviation_contract():
    profile = RandomProfile("fra6")
    rng = np.random.default_rng(0)
    position = rng.uniform(0.0, 300.0, (20000, 4))
    z0 = profile.deviation(position, position, 0)
    assert z0.shape == (20000, 4)
    # every wheel sees the same profile at its own position; travelled does not matter
    assert np.array_equal(profile.deviation(position, position + 7.0, 3), z0)
    assert_allclose(z0[:, 2], profile.sample(position[:, 2]))
    assert isinstance(profile.sample(3.0), float)


def test_random_profile_is_frozen_and_revalidated():
    profile = RandomProfile()
    with pytest.raises(dataclasses.FrozenInstanceError):
        profile.seed = 2
    with pytest.raises(ValueError):
        profile.omega[0] = 1.0
    other = dataclasses.replace(profile, spectrum="SNCF")
    assert other.spectrum == "sncf"
    with pytest.raises(ValueError, match="n_frequencies"):
        dataclasses.replace(profile, n_frequencies=0)


# ----------------------------------------------------------------------- measured profile


def test_measured_profile_interpolates_linearly():
    profile = MeasuredProfile([0.0, 10.0, 20.0], [0.0, 0.002, -0.001])
    z = profile.deviation([0.0, 5.0, 10.0, 15.0, 20.0], np.zeros(5), 0)
    assert_allclose(z, [0.0, 0.001, 0.002, 0.0005, -0.001])
    assert "3 points" in profile.describe()


def test_measured_profile_outside_range():
    profile = MeasuredProfile([0.0, 10.0], [0.001, 0.001])
    with pytest.raises(ValueError, match=r"wheel 2 .*12\.5 m .*\[0, 10\] m"):
        profile.deviation([5.0, 12.5], [0.0, 0.0], 2)
    padded = MeasuredProfile([0.0, 10.0], [0.001, 0.001], outside="zero")
    assert_allclose(padded.deviation([-1.0, 5.0, 12.5], [0.0] * 3, 0), [0.0, 0.001, 0.0])


@pytest.mark.parametrize(
    "chainage, deviation, match",
    [
        ([0.0, 1.0, 1.0], [0.0, 0.0, 0.0], "chainage must be strictly increasing"),
        ([0.0, 2.0, 1.0], [0.0, 0.0, 0.0], "chainage must be strictly increasing"),
        ([0.0], [0.0], "chainage must have at least 2 points"),
        ([0.0, np.nan], [0.0, 0.0], "chainage"),
        ([0.0, 1.0], [0.0, np.inf], "deviation"),
        ([0.0, 1.0], [0.0, 0.0, 0.0], "deviation must have the same shape"),
        ([[0.0, 1.0]], [[0.0, 0.0]], "chainage must be one-dimensional"),
    ],
)
def test_measured_profile_rejects_bad_data(chainage, deviation, match):
    with pytest.raises(ValueError, match=match):
        MeasuredProfile(chainage, deviation)


def test_measured_profile_rejects_bad_option_and_warns_on_mm():
    with pytest.raises(ValueError, match="outside must be one of"):
        MeasuredProfile([0.0, 1.0], [0.0, 0.0], outside="extrapolate")
    with pytest.warns(RailvizWarning, match="metres"):
        MeasuredProfile([0.0, 1.0], [0.0, 2.0])  # 2 "mm" given as 2 m


def test_measured_profile_csv_round_trip(tmp_path):
    rng = np.random.default_rng(4)
    x = np.cumsum(rng.uniform(0.1, 0.5, 200))
    z = rng.normal(0.0, 1e-3, 200)
    original = MeasuredProfile(x, z)
    path = tmp_path / "profile.csv"
    original.to_csv(path)
    loaded = MeasuredProfile.from_csv(path)
    assert np.array_equal(loaded.chainage, original.chainage)
    assert np.array_equal(loaded.values, original.values)
    assert loaded.source == str(path)
    assert "profile.csv" in loaded.describe()


def test_measured_profile_csv_without_header_and_other_separators(tmp_path):
    path = tmp_path / "plain.txt"
    path.write_text("# survey 2024\n0.0; 0.001\n\n1.0;0.002\n2.0 ; -0.001\n")
    profile = MeasuredProfile.from_csv(path)
    assert_allclose(profile.values, [0.001, 0.002, -0.001])
    path.write_text("0 0.001\n1\t0.002\n")
    assert_allclose(MeasuredProfile.from_csv(path).chainage, [0.0, 1.0])


@pytest.mark.parametrize(
    "text, match",
    [
        ("x,z\n0,0\n1,abc\n", r"line 3: chainage and deviation must be numbers"),
        ("x,z\n0,0,0\n", r"line 2: expected 2 columns"),
        ("0,0\n2,0\n1,0\n", r"line 3: chainage must be strictly increasing"),
        ("0,0\n1,inf\n", r"line 2: values must be finite"),
        ("chainage,deviation\n0,0\n", r"need at least 2 data lines, found 1"),
        ("x,z\nheader,again\n", r"line 2: chainage and deviation must be numbers"),
    ],
)
def test_measured_profile_bad_csv_errors_name_file_and_line(tmp_path, text, match):
    refused_file(tmp_path, "bad.csv", text, MeasuredProfile.from_csv, ValueError, match)


# ------------------------------------------------------------------------- isolated defects


def test_dipped_joint_shape():
    dip = DippedJoint(depth=0.002, length=0.5, position=30.0)
    x = np.array([29.0, 29.75, 29.875, 30.0, 30.125, 30.25, 31.0])
    z = dip.deviation(x, x, 0)
    assert_allclose(z, [0.0, 0.0, 0.001, 0.002, 0.001, 0.0, 0.0], atol=1e-15)
    # positive (downward) everywhere inside, deepest exactly at position, same for every wheel
    fine = np.linspace(29.7, 30.3, 601)
    zf = dip.deviation(fine, fine, 3)
    assert np.all(zf >= 0.0)
    assert fine[np.argmax(zf)] == pytest.approx(30.0)
    assert_allclose(zf, zf[::-1], atol=1e-15)
    assert "2 mm deep" in dip.describe()


def test_wheel_flat_repeats_every_revolution_on_its_wheel_only():
    flat = WheelFlat(depth=0.0003, length=0.08, wheel=1, wheel_radius=0.46, phase=0.5)
    c = TWO_PI * 0.46
    assert flat.circumference == pytest.approx(c)
    travelled = np.linspace(0.0, 5 * c, 200_001)
    position = travelled + 12.0  # where the wheel is does not matter
    z = flat.deviation(position, travelled, 1)
    assert np.all(flat.deviation(position, travelled, 0) == 0.0)
    assert np.all(flat.deviation(position, travelled, 2) == 0.0)
    # impacts: the flat's centre meets the rail at phase + L/2 + m * 2 pi r
    centres = 0.5 + 0.04 + c * np.arange(5)
    assert_allclose(flat.deviation(centres + 1.0, centres, 1), 0.0003, rtol=1e-9)
    # periodic with the circumference, zero before the first impact
    t = np.array([0.51, 0.55, 0.6])
    assert_allclose(flat.deviation(t, t + 3 * c, 1), flat.deviation(t, t, 1), atol=1e-15)
    assert np.all(z[travelled < 0.5] == 0.0)
    # the wheel touches the flat over a length L per revolution
    touching = np.mean(z > 0.0)
    assert touching == pytest.approx(0.08 / c, rel=0.01)


def test_wheel_flat_depth_length_consistency():
    # depth <= L^2 / (16 r): 0.08 m on r = 0.46 m -> 0.87 mm
    limit = 0.08**2 / (16 * 0.46)
    assert WheelFlat.max_depth(0.08, 0.46) == pytest.approx(limit)
    WheelFlat(depth=limit, length=0.08, wheel_radius=0.46)
    with pytest.raises(ValueError, match=r"depth must be <= length\^2/\(16 wheel_radius\)"):
        WheelFlat(depth=1.01 * limit, length=0.08, wheel_radius=0.46)
    with pytest.raises(ValueError, match="at least 0.08579 m long"):
        WheelFlat(depth=0.001, length=0.05, wheel_radius=0.46)


# ---------------------------------------------------------------------------- combination


def test_combination_sums_and_flattens():
    rp = RandomProfile("sncf", seed=9)
    dip = DippedJoint(0.001, 1.0, 20.0)
    flat = WheelFlat(0.0002, 0.06, wheel=0, wheel_radius=0.46)
    combo = rp + dip + flat
    assert isinstance(combo, CombinedIrregularity)
    assert len(combo.components) == 3  # (rp + dip) + flat is flattened
    x = np.linspace(0.0, 40.0, 4001)
    for wheel in (0, 1):
        expected = sum(item.deviation(x, x, wheel) for item in (rp, dip, flat))
        assert_allclose(combo.deviation(x, x, wheel), expected, atol=1e-15)
    assert sum([rp, dip, flat]) == combo
    assert combo.describe().count(" + ") == 2
    with pytest.raises(TypeError):
        rp + 1.0
    with pytest.raises(ValueError, match="components must be irregularity objects"):
        CombinedIrregularity((rp, "dip"))
    with pytest.raises(ValueError, match="at least one"):
        CombinedIrregularity(())


def test_deviation_input_checks():
    dip = DippedJoint(0.001, 1.0, 20.0)
    with pytest.raises(ValueError, match="position"):
        dip.deviation([np.nan], [0.0], 0)
    with pytest.raises(ValueError, match="same shape"):
        dip.deviation([1.0, 2.0], [0.0, 0.0, 0.0], 0)
    with pytest.raises(ValueError, match="wheel_index"):
        dip.deviation([1.0], [1.0], -1)
    with pytest.raises(ValueError, match="wheel_index"):
        dip.deviation([1.0], [1.0], 1.5)


# ------------------------------------------------------------------------------- parsing


def test_parse_dip_and_wheel_flat():
    assert parse_dip("depth=0.002,length=0.5,position=30") == DippedJoint(0.002, 0.5, 30.0)
    assert parse_dip(" depth = 0.002 , length=0.5, position=30 ").position == 30.0
    flat = parse_wheel_flat("depth=0.0003,length=0.08,wheel=1,wheel_radius=0.45,phase=0.2")
    assert flat == WheelFlat(0.0003, 0.08, wheel=1, wheel_radius=0.45, phase=0.2)
    assert parse_wheel_flat("depth=0.0002,length=0.06").wheel == 0


@pytest.mark.parametrize(
    "func, text, match",
    [
        (parse_dip, "depth=0.002,length=0.5", r"missing key\(s\) \['position'\]"),
        (parse_dip, "depth=0.002,length=0.5,position=30,width=2", "unknown key 'width'"),
        (parse_dip, "depth=2mm,length=0.5,position=30", "depth must be a number"),
        (parse_dip, "depth=0.002,length=0.5,position", "expected key=value"),
        (parse_dip, "depth=0.002,depth=0.003,length=0.5,position=1", "key 'depth' given twice"),
        (parse_dip, "depth=-0.002,length=0.5,position=30", "depth must be > 0"),
        (parse_wheel_flat, "depth=0.0002,length=0.06,wheel=first", "wheel must be an integer"),
        (parse_wheel_flat, "depth=0.0002", r"missing key\(s\) \['length'\]"),
        (parse_wheel_flat, "depth=0.0002,length=x", "length must be a number"),
        (parse_wheel_flat, "depth=0.001,length=0.05,wheel=1,wheel_radius=0.46", "depth must be <="),
    ],
)
def test_parse_errors_name_the_key(func, text, match):
    with pytest.raises(ValueError, match=match):
        func(text)


# ------------------------------------------------------------------- constructor validation


@pytest.mark.parametrize(
    "factory, name",
    [
        (lambda: RandomProfile(spectrum="ballast"), "spectrum"),
        (lambda: RandomProfile(spectrum=6), "spectrum"),
        (lambda: RandomProfile(seed=-1), "seed"),
        (lambda: RandomProfile(seed=1.5), "seed"),
        (lambda: RandomProfile(seed=None), "seed"),
        (lambda: RandomProfile(wavelength_min=0.0), "wavelength_min"),
        (lambda: RandomProfile(wavelength_min=float("nan")), "wavelength_min"),
        (lambda: RandomProfile(wavelength_max=-5.0), "wavelength_max"),
        (lambda: RandomProfile(wavelength_min=50.0, wavelength_max=10.0), "wavelength_max"),
        (lambda: RandomProfile(n_frequencies=0), "n_frequencies"),
        (lambda: RandomProfile(n_frequencies=10.5), "n_frequencies"),
        (lambda: DippedJoint(0.0, 0.5, 30.0), "depth"),
        (lambda: DippedJoint(-0.001, 0.5, 30.0), "depth"),
        (lambda: DippedJoint(2.0, 0.5, 30.0), "depth"),  # mm given as m
        (lambda: DippedJoint(0.002, 0.0, 30.0), "length"),
        (lambda: DippedJoint(0.002, 0.5, float("inf")), "position"),
        (lambda: DippedJoint("2", 0.5, 30.0), "depth"),
        (lambda: WheelFlat(0.0, 0.05, wheel_radius=0.46), "depth"),
        (lambda: WheelFlat(0.0001, -0.05, wheel_radius=0.46), "length"),
        (lambda: WheelFlat(0.0001, 3.0, wheel_radius=0.46), "length"),  # longer than the circumference
        (lambda: WheelFlat(0.0001, 0.05, wheel=-1, wheel_radius=0.46), "wheel"),
        (lambda: WheelFlat(0.0001, 0.05, wheel=True, wheel_radius=0.46), "wheel"),
        (lambda: WheelFlat(0.0001, 0.05, wheel_radius=460.0), "wheel_radius"),
        (lambda: WheelFlat(0.0001, 0.05, phase=-0.1, wheel_radius=0.46), "phase"),
        (lambda: WheelFlat(0.0001, 0.05, phase=3.0, wheel_radius=0.46), "phase"),  # >= 2 pi r
        (lambda: MeasuredProfile([0.0, 1.0], [0.0, 0.0], source=3), "source"),
    ],
)
def test_constructors_reject_bad_values_naming_the_parameter(factory, name):
    with pytest.raises(ValueError, match=rf"\b{name}\b") as info:
        factory()
    assert str(info.value).startswith(name) or f" {name} " in str(info.value)


def test_objects_are_frozen():
    for obj in (
        DippedJoint(0.001, 1.0, 2.0),
        WheelFlat(0.0001, 0.05, wheel_radius=0.46),
        MeasuredProfile([0.0, 1.0], [0.0, 0.0]),
        RandomProfile() + DippedJoint(0.001, 1.0, 2.0),
    ):
        with pytest.raises(dataclasses.FrozenInstanceError):
            obj.depth = 1.0
        assert isinstance(obj.describe(), str) and obj.describe()
    assert hash(DippedJoint(0.001, 1.0, 2.0)) == hash(DippedJoint(0.001, 1.0, 2.0))


def test_replace_and_pickle_round_trip():
    measured = MeasuredProfile([0.0, 1.0, 2.0], [0.0, 0.001, 0.0])
    padded = dataclasses.replace(measured, outside="zero")
    assert padded.outside == "zero" and np.array_equal(padded.values, measured.values)
    combo = RandomProfile("fra5", seed=4) + measured + WheelFlat(0.0002, 0.06, wheel=2, wheel_radius=0.46)
    clone = pickle.loads(pickle.dumps(combo))  # studies send irregularities to workers
    assert clone == combo
    x = np.linspace(0.0, 2.0, 11)
    assert np.array_equal(clone.deviation(x, x, 2), combo.deviation(x, x, 2))
