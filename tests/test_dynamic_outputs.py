"""Dynamic outputs: the self-weight state, the quasi-static passage and the increments over them."""

import numpy as np
import pytest

import railviz
from railviz import assembly
from railviz.irregularity import RandomProfile
from railviz.result import ABSOLUTE_OUTPUTS, DYNAMIC_OUTPUTS, MAXIMA_KEYS
from railviz import solver
from railviz.units import kmh_to_m_s

G = 9.81


def _static_solve(track, positions, loads):
    """Track DOFs under self-weight plus point loads at ``positions`` (dense, direct)."""
    _, _, k, f = assembly.track_matrices(track, None, G)
    nk = track.n_modes
    f = f.copy()
    f[:nk] += assembly.mode_shapes(track, positions, nk).T @ np.asarray(loads, float)
    return np.linalg.solve(k, f)


def track_reference(track, position=None):
    """The reference states simulate uses, for one ALn 688 on ``track``."""
    problem = solver.assemble(railviz.Train.of(railviz.presets.vehicle("ALn688"), 1), track)
    x = 0.5 * track.length if position is None else float(position)
    sleeper = int(np.argmin(np.abs(track.sleeper_positions - x)
                            + 1e-12 * np.arange(track.n_sleepers)))
    return solver.track_reference(problem, x, sleeper)


def _pad_force(track, u, sleeper):
    nk = track.n_modes
    phi = assembly.mode_shapes(track, [track.sleeper_positions[sleeper]], nk)[0]
    return track.rail_pad_stiffness * (phi @ u[:nk] - u[nk + sleeper])


def test_output_sets_are_named_with_units_and_all_in_maxima():
    assert len(ABSOLUTE_OUTPUTS) == len(DYNAMIC_OUTPUTS) == 6
    assert set(ABSOLUTE_OUTPUTS) | set(DYNAMIC_OUTPUTS) == set(MAXIMA_KEYS)
    assert all(k.endswith(("_m", "_N", "_m_s2")) for k in MAXIMA_KEYS)


def test_self_weight_pad_force_carries_one_bay_of_rail(alcamo):
    # Far from the pinned ends every sleeper carries the weight of one bay of rail.
    ref = track_reference(alcamo)
    expected = alcamo.rail_mass * G * alcamo.sleeper_spacing
    assert ref.rail_sleeper_force == pytest.approx(expected, rel=0.01)
    # Settlement: over the sleeper the rail sits lower than it by the pad compression.
    over = track_reference(alcamo, alcamo.sleeper_positions[ref.sleeper])
    pad = over.rail_sleeper_force / alcamo.rail_pad_stiffness
    assert over.rail_displacement - over.sleeper_displacement == pytest.approx(pad, rel=1e-6)


def test_quasi_static_pad_force_matches_a_direct_static_solve(alcamo):
    ref = track_reference(alcamo)
    ic = ref.sleeper
    x_ic = alcamo.sleeper_positions[ic]
    loads = np.array([40e3, 45e3])
    for offset in (0.0, 0.21, -0.47, 1.3):
        pos = np.array([x_ic + offset, x_ic + offset + 2.4])
        direct = _pad_force(alcamo, _static_solve(alcamo, pos, loads), ic)
        approx = ref.quasi_static_rail_sleeper_force(pos[None, :], loads)[0]
        assert approx == pytest.approx(direct, rel=1e-4)


@pytest.fixture(scope="module")
def section(alcamo):
    """The Alcamo–Marsala section (every wheel of an ALn 688 passes its mid-point)."""
    return alcamo


@pytest.fixture(scope="module")
def crawl(aln688, section):
    """A smooth rail passed at 15 km/h: the response is the quasi-static one."""
    return railviz.simulate(aln688, section, kmh_to_m_s(15), None, dt=1.5e-4)


def test_increments_vanish_at_crawling_speed(crawl):
    m = crawl.maxima()
    static = crawl.static_wheel_loads.max()
    assert abs(m["contact_force_increment_N"]) < 0.01 * static
    assert abs(m["rail_sleeper_force_increment_N"]) < 0.01 * m["rail_sleeper_force_N"]
    assert crawl.dynamic_factor == pytest.approx(1.0, abs=0.01)


def test_relative_displacements_are_the_static_deflection(crawl, aln688, section):
    # On a smooth rail the wheel's displacement is the rail's static deflection under it
    # plus the Hertz compression; relative to the unloaded track, the rail's peak is the
    # deflection under the static wheel loads alone.
    m = crawl.maxima()
    loads = aln688.static_wheel_loads(G)
    x_mid = 0.5 * section.length
    nk = section.n_modes
    y_mid = assembly.mode_shapes(section, [x_mid], nk)[0]
    # The peak comes with a wheel near mid-track; try each wheel there.
    loaded = max(
        y_mid @ _static_solve(section, x_mid + aln688.wheel_offsets - aln688.wheel_offsets[j],
                              loads)[:nk]
        for j in range(4))
    unloaded = y_mid @ _static_solve(section, [x_mid], [0.0])[:nk]
    assert m["rail_displacement_relative_m"] == pytest.approx(loaded - unloaded, rel=0.02)
    assert m["rail_displacement_m"] - m["rail_displacement_relative_m"] == pytest.approx(
        unloaded, rel=1e-6)
    hertz = (loads[0] / section.contact_constant(aln688.wheel_radius)) ** (2 / 3)
    assert m["wheel_displacement_relative_m"] == pytest.approx(loaded + hertz, rel=0.03)


def test_relative_wheel_displacement_removes_the_profile(aln688, alcamo):
    res = railviz.simulate(aln688, alcamo, kmh_to_m_s(90), RandomProfile("fra5", seed=3))
    m = res.maxima()
    # The profile itself is millimetres; the wheel relative to it moves by about the track's
    # static deflection.
    assert m["wheel_displacement_m"] > 3 * m["wheel_displacement_relative_m"]
    np.testing.assert_allclose(res.wheel_displacement_relative,
                               res.wheel_displacement - res.irregularity)
    assert m["contact_force_increment_N"] == pytest.approx(
        m["contact_force_N"] - res.static_wheel_loads.max(), rel=1e-9)
