"""Plain dense forms of the track model built from a RailModes object, for checking the fast
frequency-domain solve and the Timoshenko rail in the time domain.

Nothing here is used by railviz itself: the matrices are written out entry by entry from the
track's parameters and the rail modes, in the DOF order modes, sleepers, ballast masses.
"""

from __future__ import annotations

import math

import numpy as np

from railviz import assembly
from railviz.vehicle import STANDARD_GRAVITY
from reference import coupling_matrix, newmark_with_contact


def dense_track_matrices(track, modes):
    """Mass, damping and stiffness of the track (modal rail on discrete supports)."""
    nk, ns = modes.n_modes, track.n_sleepers
    layers = 1 if track.two_layer else 2
    n = nk + layers * ns
    m, c, k = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    m[:nk, :nk] = np.eye(nk)
    k[:nk, :nk] = np.diag(modes.angular_frequency ** 2)
    for i, x in enumerate(track.sleeper_positions):
        y = modes.shapes([x])[0]
        s = nk + i
        # Pad between the rail at x (modal coordinates, shapes y) and sleeper i.
        b = np.zeros(n)
        b[:nk], b[s] = y, -1.0
        k += track.rail_pad_stiffness * np.outer(b, b)
        c += track.rail_pad_damping * np.outer(b, b)
        m[s, s] = track.sleeper_mass
        if track.two_layer:
            k[s, s] += track.ballast_stiffness
            c[s, s] += track.ballast_damping
            continue
        bb = nk + ns + i
        e = np.zeros(n)
        e[s], e[bb] = 1.0, -1.0
        k += track.ballast_stiffness * np.outer(e, e)
        c += track.ballast_damping * np.outer(e, e)
        m[bb, bb] = track.ballast_mass
        k[bb, bb] += track.subgrade_stiffness
        c[bb, bb] += track.subgrade_damping
        if i + 1 < ns:  # shear spring to the next ballast mass
            e = np.zeros(n)
            e[bb], e[bb + 1] = 1.0, -1.0
            k += track.ballast_shear_stiffness * np.outer(e, e)
            c += track.ballast_shear_damping * np.outer(e, e)
    return m, c, k


def dense_receptance(track, modes, frequency, x_force, x_response):
    """Receptance [m/N] by a dense solve of the whole track at each frequency."""
    m, c, k = dense_track_matrices(track, modes)
    nk = modes.n_modes
    load = np.zeros(m.shape[0])
    load[:nk] = modes.shapes([x_force])[0]
    read = modes.shapes([x_response])[0]
    out = []
    for f in np.atleast_1d(frequency):
        w = 2 * math.pi * f
        u = np.linalg.solve(k - w * w * m + 1j * w * c, load)
        out.append(read @ u[:nk])
    return np.array(out)


def winkler_receptance(x, frequency, bending_stiffness, mass_per_length, foundation):
    """Receptance [m/N] of an infinite Euler beam on a continuous (complex) foundation.

    ``EI w'''' - m omega^2 w + s w = F delta(x)`` with ``s`` [N/m^2] (complex, one per
    frequency): ``w = -(F / (4 EI k^3)) (i e^{-ik|x|} + e^{-k|x|})`` with ``k^4 = (m omega^2 - s)
    / EI``, the root with Re k > 0 and Im k < 0 (waves decaying away from the load).
    Returns the receptance and the wavenumber k.
    """
    out, ks = [], []
    for f, s in zip(np.atleast_1d(frequency), np.atleast_1d(foundation)):
        w = 2 * math.pi * f
        k4 = (mass_per_length * w * w - s) / bending_stiffness
        roots = k4 ** 0.25 * np.array([1, 1j, -1, -1j])
        k = next(r for r in roots if r.real > 0 and r.imag < 0)
        ax = np.abs(np.asarray(x, dtype=float))
        out.append(-(1.0 / (4 * bending_stiffness * k**3))
                   * (1j * np.exp(-1j * k * ax) + np.exp(-k * ax)))
        ks.append(k)
    return np.array(out), np.array(ks)


def rail_weight_modal_force(track, modes, gravity=STANDARD_GRAVITY):
    """``m_r g int_0^l Y_n dx`` for sine shapes [sqrt(kg) m/s^2]."""
    k = modes.wavenumber_index
    integral = track.length / (k * math.pi) * (1.0 - np.cos(k * math.pi))
    return track.rail_mass * gravity * modes.shape_amplitude * integral


def dense_system(train, track, modes, gravity=STANDARD_GRAVITY):
    """Vehicles and track in one set of dense matrices (eq. 22) for the given rail modes.

    Returns mass, damping, stiffness, gravity load and the wheel DOF indices; the track DOFs
    follow the vehicles' in the order modes, sleepers, ballast masses.
    """
    blocks = [assembly.vehicle_matrices(v, gravity) for v in train.vehicles]
    mt, ct, kt = dense_track_matrices(track, modes)
    ft = np.concatenate([rail_weight_modal_force(track, modes, gravity),
                         np.full(track.n_sleepers, gravity * track.sleeper_mass)]
                        + ([] if track.two_layer
                           else [np.full(track.n_sleepers, gravity * track.ballast_mass)]))
    nv = 10 * len(blocks)
    n = nv + len(ft)
    m, c, k, f = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
    for i, vm in enumerate(blocks):
        sl = slice(10 * i, 10 * i + 10)
        m[sl, sl], c[sl, sl], k[sl, sl], f[sl] = np.diag(vm.mass), vm.damping, vm.stiffness, \
            vm.gravity_load
    m[nv:, nv:], c[nv:, nv:], k[nv:, nv:], f[nv:] = mt, ct, kt, ft
    wheels = np.array([10 * i + j for i in range(len(blocks)) for j in (6, 7, 8, 9)])
    return m, c, k, f, wheels


def dense_newmark_modes(train, track, modes, hertz, x0, speed, z0, dt, n_steps, u0, v0,
                        beta=0.25, gamma=0.5):
    """Newmark with Hertz contact on the dense system, solving everything each step.

    The wheel–rail coupling uses the given rail modes' shapes at the wheels. Returns the
    contact forces, shape (n_steps + 1, n_wheels).
    """
    m, c, k, f, wd = dense_system(train, track, modes)
    nv = 10 * train.n_vehicles

    def coupling(t):
        return coupling_matrix(len(f), wd, nv, modes.shapes(x0 + speed * t))

    b0 = coupling(0.0)
    p0 = hertz * np.maximum(-b0.T @ u0 - z0[0], 0.0) ** 1.5
    a0 = np.linalg.solve(m, f + b0 @ p0 - c @ v0 - k @ u0)
    forces, _ = newmark_with_contact(m, c, k, f, coupling, hertz, z0, dt, n_steps, u0, v0, a0,
                                     p0, beta, gamma)
    return forces
