"""Track receptance and decay rate against a dense solve, closed forms and the time domain."""

import math
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import railviz
from railviz import assembly, newmark, presets
from railviz.cli import main
from railviz.frequency_response import (
    band_frequencies,
    decay_rate_summation,
    third_octave_bands,
)
from reference import winkler_deflection
from track_reference import dense_receptance, dense_track_matrices, winkler_receptance


@pytest.fixture(scope="module")
def short_alcamo():
    """19 sleeper bays of the Alcamo-Marsala track, 40 modes: fast dense references."""
    return presets.track("alcamo-marsala").replace(length=12.35, mode_count=40)


def _two_layer(track, **changes):
    return track.replace(ballast_mass=None, ballast_shear_stiffness=0.0,
                         ballast_shear_damping=0.0, subgrade_stiffness=0.0,
                         subgrade_damping=0.0, **changes)


def _dense_sleepers(spacing=0.2, length=30.0, **changes):
    """A two-layer track whose supports, per metre, are the UIC60 elastic track's: with
    sleepers this close the rail sees an almost continuous foundation."""
    scale = spacing / 0.6
    base = dict(name="dense", rail_bending_stiffness=6.4e6, rail_mass=60.0, length=length,
                sleeper_spacing=spacing, rail_pad_stiffness=200e6 * scale,
                rail_pad_damping=30e3 * scale, sleeper_mass=150.0 * scale,
                ballast_stiffness=60e6 * scale, ballast_damping=60e3 * scale, ballast_mass=None,
                ballast_shear_stiffness=0.0, ballast_shear_damping=0.0, subgrade_stiffness=0.0,
                subgrade_damping=0.0)
    base.update(changes)
    return railviz.Track(**base)


def _foundation_per_metre(track, frequency):
    """Dynamic stiffness of one two-layer support, smeared over its bay [N/m^2]."""
    w = 2 * np.pi * np.asarray(frequency)
    kp = track.rail_pad_stiffness + 1j * w * track.rail_pad_damping
    kb = track.ballast_stiffness + 1j * w * track.ballast_damping
    ms = track.sleeper_mass
    return kp * (kb - w**2 * ms) / (kp + kb - w**2 * ms) / track.sleeper_spacing


# --- exact for the model: a dense solve of the whole track -----------------------------------

@pytest.mark.parametrize("variant", ["three-layer", "timoshenko", "offset sleepers",
                                     "two-layer", "no shear"])
def test_receptance_is_a_dense_solve_of_the_track(short_alcamo, variant):
    track = {
        "three-layer": short_alcamo,
        "timoshenko": short_alcamo.replace(rail_model="timoshenko"),
        "offset sleepers": short_alcamo.replace(first_sleeper=0.3, sleeper_count=18),
        "two-layer": _two_layer(short_alcamo),
        "no shear": short_alcamo.replace(ballast_shear_stiffness=0.0, ballast_shear_damping=0.0),
    }[variant]
    modes = railviz.rail_modes(track)
    free = modes.angular_frequency / (2 * np.pi)
    # Ordinary frequencies, exactly at and just beside free-rail frequencies (where the
    # condensed solve divides by omega_k^2 - omega^2), and 0 Hz.
    f = np.array([0.0, 7.3, 55.0, 310.0, 1033.5, 2000.0, free[10], free[10] * (1 + 1e-9),
                  free[17] * (1 + 1e-3), free[30]])
    x_force = railviz.track_position(track, "midspan")
    got = railviz.receptance(track, f, x_force, 3.1).value
    ref = dense_receptance(track, modes, f, x_force, 3.1)
    np.testing.assert_allclose(got, ref, rtol=1e-8)


def test_static_limit_is_the_static_deflection(alcamo):
    # Point receptance at 0 Hz = deflection under a unit static force from the track's
    # assembled stiffness matrix, over a sleeper and at mid-span.
    _, _, stiffness, _ = assembly.track_matrices(alcamo)
    for where in ("sleeper", "midspan"):
        x = railviz.track_position(alcamo, where)
        y = assembly.mode_shapes(alcamo, [x])[0]
        load = np.zeros(len(stiffness))
        load[:alcamo.n_modes] = y
        static = y @ np.linalg.solve(stiffness, load)[:alcamo.n_modes]
        r = railviz.receptance(alcamo, [0.0], where)
        np.testing.assert_allclose(r.value[0], static, rtol=1e-9)
        assert r.phase[0] == 0.0
    # ... and against Hetenyi's beam on an elastic foundation, the supports smeared (the
    # two-layer track's pad and ballast in series over one sleeper spacing).
    track = _two_layer(presets.track("uic60-elastic-sand"), length=60.0)
    k_support = 1.0 / (1.0 / track.rail_pad_stiffness + 1.0 / track.ballast_stiffness)
    winkler = winkler_deflection([0.0], [1.0], [0.0], k_support / track.sleeper_spacing,
                                 track.rail_bending_stiffness)[0]
    for where in ("sleeper", "midspan"):
        r = railviz.receptance(track, [0.0], where)
        np.testing.assert_allclose(r.value[0].real, winkler, rtol=0.03)


def test_beam_on_a_continuous_foundation():
    # Sleepers 0.2 m apart: the point and transfer receptances of the infinite Euler beam on a
    # continuous foundation of the same dynamic stiffness per metre (closed form).
    track = _dense_sleepers()
    f = np.geomspace(20.0, 800.0, 15)  # wavelengths of 8 bays and more
    s = _foundation_per_metre(track, f)
    x0 = railviz.track_position(track, "midspan")
    for dx in (0.0, 2.0):
        r = railviz.receptance(track, f, x0, x0 + dx)
        closed, _ = winkler_receptance(dx, f, track.rail_bending_stiffness, track.rail_mass, s)
        np.testing.assert_allclose(r.value, closed, rtol=5e-3)


def test_pinned_pinned_resonance():
    # With a node at every sleeper the rail bends between them as a pinned-pinned beam of
    # span l_s: the mid-span receptance has its peak at that beam's first frequency.
    base = presets.track("uic60-rigid-sand")
    for track in (base, base.replace(rail_model="timoshenko"),
                  base.replace(first_sleeper=0.3, sleeper_count=50)):
        kap = math.pi / track.sleeper_spacing
        if track.rail_model == "euler":
            closed = kap**2 * math.sqrt(track.rail_bending_stiffness / track.rail_mass)
        else:  # the Timoshenko frequency equation's bending root at kappa = pi / l_s
            a = track.rail_rotary_inertia * track.rail_mass / track.rail_shear_stiffness
            b = (track.rail_mass + track.rail_rotary_inertia * kap**2 + track.rail_mass
                 * track.rail_bending_stiffness * kap**2 / track.rail_shear_stiffness)
            c = track.rail_bending_stiffness * kap**4
            closed = math.sqrt((b - math.sqrt(b * b - 4 * a * c)) / (2 * a))
        f_pp = closed / (2 * math.pi)
        np.testing.assert_allclose(railviz.resonances(track)["pinned_pinned"], f_pp, rtol=1e-12)
        f = f_pp * np.linspace(0.7, 1.3, 601)
        mid = railviz.receptance(track, f, "midspan")
        assert abs(f[np.argmax(mid.magnitude)] / f_pp - 1.0) < 2e-3
        # Over a sleeper there is no such peak.
        over = railviz.receptance(track, f, "sleeper")
        assert over.magnitude[np.argmin(np.abs(f - f_pp))] < 3 * np.median(over.magnitude)
    # Shear and rotary inertia lower it by about a quarter for a 60E1 rail on 0.6 m bays.
    ratio = (railviz.resonances(base, "timoshenko")["pinned_pinned"]
             / railviz.resonances(base)["pinned_pinned"])
    assert 0.7 < ratio < 0.8


@pytest.mark.parametrize("rail_model", ["euler", "timoshenko"])
def test_receptance_is_the_fourier_transform_of_the_impulse_response(short_alcamo, rail_model):
    # Newmark's average-acceleration rule is the trapezoidal rule, whose discrete transfer
    # function is the continuous one at the warped frequency tan(pi f dt) / (pi dt). So the
    # DFT of the response to a short pulse over the DFT of the pulse is the receptance there,
    # to round-off, once the response has died out in the window.
    track = short_alcamo.replace(first_sleeper=0.2, rail_model=rail_model)
    modes = railviz.rail_modes(track)
    m, c, k = dense_track_matrices(track, modes)
    x_force = railviz.track_position(track, "midspan")
    x_resp = x_force + 1.1
    load = np.zeros(len(m))
    load[:modes.n_modes] = modes.shapes([x_force])[0]
    dt, n, width = 1e-4, 8192, 1e-3

    def pulse(t):
        return np.where(t < width, 0.5 * (1 - np.cos(2 * np.pi * t / width)), 0.0)

    t, u, _, _ = newmark.integrate_linear(m, c, k, lambda s: pulse(s) * load, np.zeros(len(m)),
                                          np.zeros(len(m)), dt, n - 1)
    response = u[:, :modes.n_modes] @ modes.shapes([x_resp])[0]
    assert np.abs(response[-100:]).max() < 1e-12 * np.abs(response).max()
    freq = np.fft.rfftfreq(n, dt)
    band = (freq > 5.0) & (freq < 1500.0)
    measured = np.fft.rfft(response)[band] / np.fft.rfft(pulse(t))[band]
    warped = np.tan(np.pi * freq[band] * dt) / (np.pi * dt)
    r = railviz.receptance(track, warped, x_force, x_resp)
    np.testing.assert_allclose(measured, r.value, rtol=1e-8)


# --- result object, positions, bad input ---------------------------------------------------------

def test_result_object_and_positions(alcamo):
    f = np.geomspace(20, 3000, 50)
    r = railviz.receptance(alcamo, f, "midspan")
    assert r.is_point and r.rail_model == "euler" and r.n_modes == 200
    np.testing.assert_allclose(r.magnitude, np.abs(r.value))
    np.testing.assert_allclose(r.accelerance, -(2 * np.pi * f) ** 2 * r.value)
    df = r.to_dataframe()
    assert list(df.columns) == ["frequency_Hz", "receptance_real_m_N", "receptance_imag_m_N",
                                "receptance_magnitude_m_N", "receptance_phase_rad",
                                "force_position_m", "response_position_m", "rail_model"]
    assert len(df) == 50
    # The validation track's middle is mid-way between two sleepers; the UIC60 track's is a
    # sleeper, its mid-span half a bay beyond.
    np.testing.assert_allclose(railviz.track_position(alcamo, "midspan"), alcamo.length / 2)
    uic = presets.track("uic60-rigid-sand")
    assert railviz.track_position(uic, "sleeper") == 15.0
    np.testing.assert_allclose(railviz.track_position(uic, "midspan"), 15.3)
    # Reciprocity: the transfer receptance is symmetric in its two positions.
    a = railviz.receptance(alcamo, f, 20.0, 31.3, rail_model="timoshenko").value
    b = railviz.receptance(alcamo, f, 31.3, 20.0, rail_model="timoshenko").value
    np.testing.assert_allclose(a, b, rtol=1e-9)
    # Below the first resonance the track is a spring: the response is in phase with the force.
    assert abs(railviz.receptance(alcamo, [1.0], "sleeper").phase[0]) < 0.05
    # Without damping the receptance is real: in phase or in antiphase, nothing between.
    undamped = alcamo.replace(rail_pad_damping=0.0, ballast_damping=0.0,
                              ballast_shear_damping=0.0, subgrade_damping=0.0)
    value = railviz.receptance(undamped, f, "midspan").value
    assert np.all(np.abs(value.imag) < 1e-9 * np.abs(value))


@pytest.mark.parametrize("kwargs, match", [
    ({"frequency": [-1.0]}, r"frequency must be in \[0, 1e5\] \[Hz\], got -1.0"),
    ({"frequency": [np.nan]}, "frequency must be finite"),
    ({"frequency": []}, "frequency must be a non-empty"),
    ({"position": "rail"}, "position must be 'midspan', 'sleeper' or a number"),
    ({"position": 80.0}, r"position must be in \(0, 64.35\)"),
    ({"response_position": 0.0}, "position must be in"),
    ({"rail_model": "rayleigh"}, "rail_model must be one of"),
    ({"n_modes": 0}, "n_modes must be an integer"),
])
def test_bad_input(alcamo, kwargs, match):
    args = {"frequency": [100.0]}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        railviz.receptance(alcamo, **args)


# --- named resonances -------------------------------------------------------------------------

def test_resonances_of_a_two_layer_track():
    # Rail mass per bay on the pad over the sleeper on the ballast: two frequencies in
    # closed form.
    track = _two_layer(presets.track("uic60-elastic-sand"))
    m1, m2 = track.rail_mass * track.sleeper_spacing, track.sleeper_mass
    k1, k2 = track.rail_pad_stiffness, track.ballast_stiffness
    a, b, c = m1 * m2, -(k1 * (m1 + m2) + k2 * m1), k1 * k2
    w2 = np.sort(np.roots([a, b, c]).real)
    res = railviz.resonances(track)
    assert list(res) == ["track_on_ballast", "rail_on_pads", "pinned_pinned"]
    np.testing.assert_allclose([res["track_on_ballast"], res["rail_on_pads"]],
                               np.sqrt(w2) / (2 * np.pi), rtol=1e-10)
    three = railviz.resonances(presets.track("alcamo-marsala"))
    assert set(three) == set(railviz.frequency_response.RESONANCE_LABELS)
    assert three["track_on_subgrade"] < three["track_on_ballast"] < three["rail_on_pads"]


# --- decay rate ---------------------------------------------------------------------------------

def test_decay_summation_of_a_single_wave():
    # |A|^2 = e^{-2 beta x} at the default positions: 20 log10(e) beta, down to the lower limit.
    d = np.asarray(railviz.frequency_response.DECAY_DISTANCES) * 0.6
    for beta in (0.1, 0.3, 1.0):
        dr = decay_rate_summation(d, np.exp(-2 * beta * d))
        np.testing.assert_allclose(dr, 20 * math.log10(math.e) * beta, rtol=0.04)
    flat = decay_rate_summation(d, np.ones_like(d))
    np.testing.assert_allclose(flat, 10 * math.log10(math.e) / d[-1])


def test_decay_rate_of_a_beam_on_a_continuous_foundation():
    # The model's decay rate (dense sleepers) is the EN 15461 summation over the closed-form
    # receptances of the beam on a continuous foundation (closed form).
    track = _dense_sleepers(spacing=0.2, length=50.0)
    distances = np.asarray(railviz.frequency_response.DECAY_DISTANCES[:18]) * 0.6  # to 16.8 m
    dr = railviz.decay_rate(track, fmin=200.0, fmax=1250.0, distances=distances,
                            points_per_band=6)
    _, exact = third_octave_bands(200.0, 1250.0)
    freq = band_frequencies(exact, 6)
    closed_a2, waves = [], []
    for row in freq:
        s = _foundation_per_metre(track, row)
        a, k = winkler_receptance(distances, row, track.rail_bending_stiffness,
                                  track.rail_mass, s)
        closed_a2.append(np.mean(np.abs(a) ** 2, axis=0))
        waves.append(-20 * math.log10(math.e) * k.imag.mean())
    closed = decay_rate_summation(distances, np.array(closed_a2))
    np.testing.assert_allclose(dr.decay_rate, closed, rtol=0.03)
    assert dr.rail_model == "euler" and dr.band_frequencies.shape == (len(exact), 6)
    # Above the cut-on (500 Hz here) the far field decays at 8.686 Im(k); normalised by the
    # point receptance, whose near field doubles |A(x_0)|^2, the summation gives between one
    # and two times that, approaching two as the near field shortens with frequency.
    ratio = (dr.decay_rate / np.array(waves))[dr.band_centre >= 500.0]
    assert np.all((ratio > 1.0) & (ratio < 2.0)) and np.all(np.diff(ratio) > 0), ratio


def test_decay_rate_of_soft_and_stiff_pads(alcamo):
    # Above the rail-on-pad resonance a stiff pad couples the rail to the sleepers and the
    # vibration decays faster along the rail than on a soft pad.
    soft = railviz.decay_rate(alcamo.replace(rail_pad_stiffness=60e6), fmin=1250, fmax=2500,
                              points_per_band=4)
    stiff = railviz.decay_rate(alcamo.replace(rail_pad_stiffness=1000e6), fmin=1250,
                               fmax=2500, points_per_band=4)
    assert np.all(stiff.decay_rate > soft.decay_rate)
    assert np.all(soft.decay_rate >= soft.lower_limit * 0.99)
    df = stiff.to_dataframe()
    assert list(df.columns) == ["band_centre_Hz", "decay_rate_dB_m", "lower_limit_dB_m",
                                "rail_model"]
    with pytest.raises(ValueError, match="distances must start at 0"):
        railviz.decay_rate(alcamo, distances=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="distances must stay on the rail"):
        railviz.decay_rate(alcamo, distances=[0.0, 1.0, 50.0])


# --- command line --------------------------------------------------------------------------------

def test_cli_receptance_and_decay_rate_write_tidy_csv(tmp_path, capsys):
    out = tmp_path / "receptance.csv"
    code = main(["receptance", "--track", "uic60-elastic-sand", "--rail-model", "timoshenko",
                 "--position", "sleeper", "--fmin", "50", "--fmax", "2000", "--points", "40",
                 "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "timoshenko rail" in text and "pinned-pinned" in text and "wrote" in text
    df = pd.read_csv(out)
    assert len(df) == 40 and df["rail_model"].eq("timoshenko").all()
    direct = railviz.receptance(presets.track("uic60-elastic-sand"), df["frequency_Hz"],
                                "sleeper", rail_model="timoshenko")
    np.testing.assert_allclose(df["receptance_magnitude_m_N"], direct.magnitude, rtol=1e-6)
    assert (out.stat().st_mode & 0o777) == 0o666 & ~_umask()

    out = tmp_path / "decay.csv"
    assert main(["decay-rate", "--track", "uic60-rigid-sand", "--fmin", "400", "--fmax", "1000",
                 "--points-per-band", "3", "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert list(df["band_centre_Hz"]) == [400, 500, 630, 800, 1000]
    assert np.all(df["decay_rate_dB_m"] > df["lower_limit_dB_m"])


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("argv, fragment", [
    (["receptance", "--fmin", "abc"], "--fmin must be a number"),
    (["receptance", "--position", "rail"], "--position must be midspan, sleeper or a position"),
    (["receptance", "--rail-model", "rayleigh"], "rail_model must be one of"),
    (["receptance", "--points", "1"], "--points must be an integer in [2, 100000]"),
    (["receptance", "--fmin", "100", "--fmax", "10"], "--fmax must be > --fmin"),
    (["receptance", "--position", "99"], "position must be in (0, 64.35)"),
    (["receptance", "--rail", "90E1"], "rail must be one of"),
    (["decay-rate", "--points-per-band", "x"], "--points-per-band must be an integer"),
    (["decay-rate", "--track", "tgv"], "track must be one of"),
])
def test_cli_bad_input_one_line_status_2_no_file(tmp_path, argv, fragment):
    out = tmp_path / "r.csv"
    proc = subprocess.run([sys.executable, "-m", "railviz.cli", *argv, "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("railviz: error:")
    assert fragment in err[0]
    assert not out.exists() and not list(tmp_path.glob("*.part"))
