"""Slow, plainly written reference implementations used to check the fast code.

Nothing here is used by railviz itself: these are the textbook forms (dense matrices, a fresh
solve every step) that the structured kernel must reproduce.
"""

from __future__ import annotations

import math

import numpy as np

from railviz import assembly


class SineProfile:
    """A test irregularity ``Z0 = amplitude sin(2 pi x / wavelength)`` [m], the same for all wheels."""

    def __init__(self, amplitude, wavelength):
        self.amplitude = amplitude
        self.wavelength = wavelength

    def deviation(self, position, travelled, wheel_index):
        return self.amplitude * np.sin(2 * np.pi * np.asarray(position) / self.wavelength)


class CosineDip:
    """A test dip ``d/2 (1 - cos(2 pi (x - x0)/L))`` on ``[x0, x0 + L]`` [m]."""

    def __init__(self, depth, length, start):
        self.depth, self.length, self.start = depth, length, start

    def deviation(self, position, travelled, wheel_index):
        x = np.asarray(position) - self.start
        inside = (x > 0) & (x < self.length)
        return np.where(inside, 0.5 * self.depth * (1 - np.cos(2 * np.pi * x / self.length)), 0.0)


def coupling_matrix(n_dof, wheel_dofs, n_vehicle_dofs, shapes):
    """Wheel-rail coupling ``B`` (n_dof, n_wheels): -1 at each wheel DOF, the rail mode shapes
    under that wheel on the modal DOFs, so that the compression is ``-B^T u``."""
    b = np.zeros((n_dof, len(wheel_dofs)))
    for j, dof in enumerate(wheel_dofs):
        b[dof, j] = -1.0
        b[n_vehicle_dofs:n_vehicle_dofs + shapes.shape[1], j] = shapes[j]
    return b


def newmark_with_contact(m, c, k, f, coupling, hertz, z0, dt, n_steps, u0, v0, a0, p0,
                         beta=0.25, gamma=0.5):
    """Newmark with Hertz contact on dense matrices, solving the full system every step.

    ``coupling(t)`` gives the coupling matrix at time ``t`` (:func:`coupling_matrix`); the
    contact forces of each step come from a Newton iteration on the wheels' compressions.
    Returns the contact forces, shape (n_steps + 1, n_wheels), and the displacements of all
    DOFs, shape (n_steps + 1, n_dof).
    """
    s_inv = np.linalg.inv(m + gamma * dt * c + beta * dt**2 * k)
    u, v, a, p = u0.copy(), v0.copy(), a0.copy(), p0.copy()
    nw = len(p)
    forces = [p.copy()]
    states = [u.copy()]
    for step in range(n_steps):
        ut = u + dt * v + (0.5 - beta) * dt**2 * a
        vt = v + (1 - gamma) * dt * a
        b = coupling((step + 1) * dt)
        a_free = s_inv @ (f - c @ vt - k @ ut)
        h = s_inv @ b
        # compression_j = (u_w - y_j . u_q) at the end of the step, minus Z0
        free = -b.T @ (ut + beta * dt**2 * a_free) - z0[step + 1]
        flex = b.T @ h * beta * dt**2  # compression decreases with P
        for _ in range(100):
            dpos = np.maximum(free - flex @ p, 0.0)
            r = p - hertz * dpos**1.5
            jac = np.eye(nw) + (1.5 * hertz * np.sqrt(dpos))[:, None] * flex
            dp = np.linalg.solve(jac, r)
            p = p - dp
            if np.max(np.abs(dp)) < 1e-9:
                break
        p = np.maximum(p, 0.0)
        a = a_free + h @ p
        u = ut + beta * dt**2 * a
        v = vt + gamma * dt * a
        forces.append(p.copy())
        states.append(u.copy())
    return np.array(forces), np.array(states)


def dense_newmark(system, track, hertz, x0, speed, z0, dt, n_steps, u0, v0, a0, p0,
                  beta=0.25, gamma=0.5):
    """Newmark with contact on the dense matrices of eq. 22 (:func:`newmark_with_contact`).

    Returns the contact forces, shape (n_steps + 1, n_wheels), and the displacements of all
    DOFs, shape (n_steps + 1, n_dof).
    """
    m, c, k, f = system.mass, system.damping, system.stiffness, system.gravity_load

    def coupling(t):
        shapes = assembly.mode_shapes(track, x0 + speed * t, track.n_modes)  # (nw, K)
        return coupling_matrix(len(f), system.wheel_dofs, system.n_vehicle_dofs, shapes)

    return newmark_with_contact(m, c, k, f, coupling, hertz, z0, dt, n_steps, u0, v0, a0, p0,
                                beta, gamma)


def winkler_deflection(x, loads, positions, stiffness_per_length, bending_stiffness):
    """Deflection of an infinite Winkler beam under point loads (Hetenyi) [m]."""
    beta = (stiffness_per_length / (4 * bending_stiffness)) ** 0.25
    w = np.zeros_like(np.asarray(x, dtype=float))
    for load, xp in zip(loads, positions):
        r = beta * np.abs(np.asarray(x) - xp)
        w += load * beta / (2 * stiffness_per_length) * np.exp(-r) * (np.cos(r) + np.sin(r))
    return w


def sdof_exact(omega, zeta, u0, v0, t):
    """Free vibration of a damped single oscillator (zeta < 1)."""
    wd = omega * math.sqrt(1 - zeta**2)
    return np.exp(-zeta * omega * t) * (
        u0 * np.cos(wd * t) + (v0 + zeta * omega * u0) / wd * np.sin(wd * t)
    )
