"""Compiled parts of the solver: track solves and the Newmark time-step loop.

Everything here is numba code working on named tuples of arrays (built in
:mod:`railviz.solver.operators` and :mod:`railviz.solver.integrator`), so that a new output or a
second rail model changes what is in a tuple, never the loop's signature. The kernels release
the interpreter lock (``nogil``) and are cached on disk.

The helpers of the time-step loop are inlined into it (``inline="always"``): calls that take
the track operator's tuple of some sixty arrays cost reference-count updates and keep the
compiler from optimising across them; inlining took about a fifth off a step (the price: about
1.6 times the compile time, once, as the kernels are cached). The dense fall-back's helpers
and the contact solve's pivoted elimination stay out of line. Sums may be reordered
(``fastmath`` reassociation and fused multiply-adds, never the finite-math assumptions the
divergence check relies on): the start state is exact to rounding, so results move by about
1e-10 of their size.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

__all__ = ["Scheme", "Rail", "Vehicles", "Contact", "Probes", "State", "Records",
           "solve_stored", "advance", "newton_contact", "small_solve", "PIVOT_FLOOR",
           "N_STATS"]

Scheme = namedtuple("Scheme", ["dt", "beta", "gamma", "tol", "max_iter"])
Scheme.__doc__ = """Newmark parameters and contact iteration settings.

Attributes
----------
dt : float
    Time step [s].
beta, gamma : float
    Newmark parameters [-].
tol : float
    Contact iteration tolerance, a fraction of ``Contact.p_ref`` [-].
max_iter : int
    Contact iterations per step at most.
"""
Rail = namedtuple("Rail", ["om2", "gq", "amp", "kidx", "kmax", "length"])
Rail.__doc__ = """The rail's modes.

Attributes
----------
om2 : ndarray, shape (K,)
    Modal stiffness ``omega_n^2`` [1/s^2].
gq : ndarray, shape (K,)
    Modal gravity load [N/(kg^0.5)].
amp, kidx : ndarray, shape (K,)
    Mode ``n`` is ``amp[n] sin(kidx[n] pi x / l)`` [1/(kg^0.5)], [-].
kmax : int
    Largest wavenumber index.
length : float
    Rail length ``l`` [m].
"""
Vehicles = namedtuple("Vehicles", ["kv", "cv", "gv", "sv_inv"])
Vehicles.__doc__ = """The vehicles of the train, each of 10 DOF.

Attributes
----------
kv, cv : ndarray, shape (V, 10, 10)
    Stiffness [N/m] and damping [N s/m] (rotations in N m/rad, N m s/rad).
gv : ndarray, shape (V, 10)
    Gravity load [N].
sv_inv : ndarray, shape (V, 10, 10)
    Inverse of the effective matrix ``M + gamma dt C + beta dt^2 K`` [1/kg].
"""
Contact = namedtuple("Contact", ["hertz", "x0", "speed", "z0", "p_ref", "pairs"])
Contact.__doc__ = """The wheels' contact with the rail.

Attributes
----------
hertz : ndarray, shape (n_wheels,)
    Hertz constants ``C_H`` [N/m^1.5].
x0 : ndarray, shape (n_wheels,)
    Wheel positions at t = 0 [m].
speed : float
    [m/s].
z0 : ndarray, shape (n_steps + 1, n_wheels)
    Irregularity under the wheels at every step [m].
p_ref : float
    Force scale of the tolerance and the divergence check: the largest static load [N].
pairs : ndarray, shape (3, n_wheels, n_wheels) or (3, 0, 0)
    For a train, the flexibility's terms in the wheels' distances (:func:`_flex_pairs`);
    (3, 0, 0): evaluated every step.
"""
Probes = namedtuple("Probes", ["shapes", "sleeper_rows", "sleeper_shapes", "kp", "cp"])
Probes.__doc__ = """What the loop records at the observation points.

Attributes
----------
shapes : ndarray, shape (P, K)
    Mode shapes at the points [1/(kg^0.5)].
sleeper_rows : ndarray, shape (P, N)
    Per nearest sleeper, the row that reads its physical value from a stored vector [-].
sleeper_shapes : ndarray, shape (P, K)
    Mode shapes at the nearest sleepers [1/(kg^0.5)].
kp, cp : ndarray, shape (P,)
    Their pads' stiffness [N/m] and damping [N s/m].
"""
State = namedtuple("State", ["uv", "vv", "av", "q", "vq", "aq", "s", "vs", "a_s",
                             "b", "vb", "a_b", "p"])
State.__doc__ = """The state, modified in place (track vectors stored transformed).

Attributes
----------
uv, vv, av : ndarray, shape (V, 10)
    Vehicle DOFs [m, rad], velocities and accelerations.
q, vq, aq : ndarray, shape (K,)
    Modal coordinates [kg^0.5 m], velocities and accelerations.
s, vs, a_s : ndarray, shape (N,)
    Sleepers [m], velocities and accelerations.
b, vb, a_b : ndarray, shape (N,)
    Ballast masses [m], velocities and accelerations (zero for a two-layer track).
p : ndarray, shape (n_wheels,)
    Contact forces [N].
"""
Records = namedtuple("Records", ["p", "delta", "uv", "av", "rail_d", "rail_a",
                                 "sleeper_d", "sleeper_a", "pad_force"])
Records.__doc__ = """Time histories filled by the loop (row = step).

Attributes
----------
p, delta : ndarray, shape (n, n_wheels)
    Contact forces [N] and compressions [m].
uv, av : ndarray, shape (n, V, 10)
    Vehicle DOFs [m, rad] and accelerations.
rail_d, rail_a : ndarray, shape (n, P)
    Rail at the observation points [m], [m/s^2].
sleeper_d, sleeper_a : ndarray, shape (n, P)
    Nearest sleepers [m], [m/s^2].
pad_force : ndarray, shape (n, P)
    Their pad forces [N].
"""

#: Length of the ``stats`` array of :func:`advance`.
N_STATS = 9

#: Reassociation and fused multiply-adds only: no "nnan"/"ninf" (the loop checks finiteness).
_NB = dict(cache=True, nogil=True, fastmath={"reassoc", "contract"})


@numba.njit(inline="always", **_NB)
def _hermite_basis(u, step, n):
    """Cell ``m`` of a table of ``n`` rows holding ``u`` (in steps) and the cubic Hermite
    weights of its values and slopes at both ends (slope weights times ``step``)."""
    m = min(int(u), n - 2)
    if m < 0:
        m = 0
    t = u - m
    t2 = t * t
    t3 = t2 * t
    return (m, 2.0 * t3 - 3.0 * t2 + 1.0, (t3 - 2.0 * t2 + t) * step, 3.0 * t2 - 2.0 * t3,
            (t3 - t2) * step)


@numba.njit(inline="always", **_NB)
def _hermite(u, step, value, slope):
    m, h00, h10, h01, h11 = _hermite_basis(u, step, value.shape[0])
    return h00 * value[m] + h10 * slope[m] + h01 * value[m + 1] + h11 * slope[m + 1]


@numba.njit(inline="always", **_NB)
def _even_kernel(xi, step, value, slope, length):
    """A cosine series (even, 2 l periodic) tabulated on [0, l], at any xi in [-l, 2 l]."""
    xi = abs(xi)
    if xi > length:
        xi = 2.0 * length - xi
    return _hermite(xi / step, step, value, slope)


@numba.njit(inline="always", **_NB)
def _dot(a, i, x):
    """Row ``i`` of ``a`` times ``x``, in four interleaved partial sums (a single sum is
    bound by the latency of the additions); the order is fixed, so results are repeatable."""
    n = x.shape[0]
    s0 = s1 = s2 = s3 = 0.0
    j = 0
    while j + 4 <= n:
        s0 += a[i, j] * x[j]
        s1 += a[i, j + 1] * x[j + 1]
        s2 += a[i, j + 2] * x[j + 2]
        s3 += a[i, j + 3] * x[j + 3]
        j += 4
    while j < n:
        s0 += a[i, j] * x[j]
        j += 1
    return (s0 + s1) + (s2 + s3)


@numba.njit(inline="always", **_NB)
def _matvec(a, x, out):
    """``out = a x`` by loops: for the small products a BLAS call costs more than the work."""
    for i in range(a.shape[0]):
        out[i] = _dot(a, i, x)


# ----------------------------------------------------------------------------------------
# Track solves and forces, on stored (transformed) track vectors
# ----------------------------------------------------------------------------------------

@numba.njit(inline="always", **_NB)
def _block_solve(op, rq, rs, rb, aq, a_s, a_b, rho, force):
    """``S1^-1 r``: independent per-j blocks, the end sleepers directly, and the chain ends.

    ``S1 = S0 + U_e C_e U_e^T`` (the shear springs to the end ballast masses) by the Woodbury
    identity, with ``W_e^T r = U_e^T S0^-1 r`` read from the block solution and ``W_e``'s
    per-j structure: a 4 x 4 correction folded into the block pass, ``O(M)``.
    """
    mb = op.m_bays
    nk = rq.shape[0]
    rho[:] = 0.0
    for n in range(nk):
        j = op.group[n]
        if j > 0:
            rho[j] += op.run_weight[n] * rq[n]
    for i in (0, mb):
        if op.two_layer:
            a_s[i] = op.end_inv[0] * rs[i]
            a_b[i] = 0.0
        else:
            a_s[i] = op.end_inv[0] * rs[i] + op.end_inv[1] * rb[i]
            a_b[i] = op.end_inv[1] * rs[i] + op.end_inv[2] * rb[i]
    force[0] = 0.0
    ends = op.end_e.shape[0] > 0
    y1 = 0.0
    y2 = 0.0
    for j in range(1, mb):
        rhs1 = rs[j] + op.h[j] * rho[j]
        if op.two_layer:
            x_s = op.inv11[j] * rhs1
            a_b[j] = 0.0
        else:
            rhs2 = rb[j]
            x_s = op.inv11[j] * rhs1 + op.inv12[j] * rhs2
            x_b = op.inv12[j] * rhs1 + op.inv22[j] * rhs2
            a_b[j] = x_b
            y1 += op.end_l[j] * x_b
            y2 += op.end_r[j] * x_b
        a_s[j] = x_s
        force[j] = op.h[j] * (rho[j] - x_s)
    if ends:
        y0, y3 = a_b[0], a_b[mb]
        e = op.end_e
        z0 = e[0, 0] * y0 + e[0, 1] * y1 + e[0, 2] * y2 + e[0, 3] * y3
        z1 = e[1, 0] * y0 + e[1, 1] * y1 + e[1, 2] * y2 + e[1, 3] * y3
        z2 = e[2, 0] * y0 + e[2, 1] * y1 + e[2, 2] * y2 + e[2, 3] * y3
        z3 = e[3, 0] * y0 + e[3, 1] * y1 + e[3, 2] * y2 + e[3, 3] * y3
        for j in range(1, mb):
            gam = op.end_l[j] * z1 + op.end_r[j] * z2
            a_s[j] -= op.inv12[j] * gam
            a_b[j] -= op.inv22[j] * gam
            force[j] = op.h[j] * (rho[j] - a_s[j])
        a_s[0] -= op.end_inv[1] * z0
        a_b[0] -= op.end_inv[2] * z0
        a_s[mb] -= op.end_inv[1] * z3
        a_b[mb] -= op.end_inv[2] * z3
    for n in range(nk):
        aq[n] = op.d[n] * (rq[n] - op.coupling[n] * force[op.group[n]])


@numba.njit(inline="always", **_NB)
def _low_rank_dot(rows, lo, hi, xq, xs, xb, two_layer, out):
    """``rows x`` for low-rank rows (r, n), nonzero on ``[lo, hi)``, and a split track vector."""
    nk, ns = xq.shape[0], xs.shape[0]
    for l in range(rows.shape[0]):
        acc = 0.0
        row = rows[l]
        for n in range(lo[l], min(hi[l], nk)):
            acc += row[n] * xq[n]
        for i in range(max(lo[l], nk) - nk, min(hi[l] - nk, ns)):
            acc += row[nk + i] * xs[i]
        if not two_layer:
            for i in range(max(lo[l], nk + ns) - nk - ns, min(hi[l] - nk - ns, ns)):
                acc += row[nk + ns + i] * xb[i]
        out[l] = acc


@numba.njit(inline="always", **_NB)
def _low_rank_sub(rows, lo, hi, z, aq, a_s, a_b, two_layer, full):
    """Subtract ``rows^T z`` (the modal part only unless ``full``)."""
    nk, ns = aq.shape[0], a_s.shape[0]
    for l in range(z.shape[0]):
        zl = z[l]
        if zl == 0.0:
            continue
        row = rows[l]
        for n in range(lo[l], min(hi[l], nk)):
            aq[n] -= row[n] * zl
        if full:
            for i in range(max(lo[l], nk) - nk, min(hi[l] - nk, ns)):
                a_s[i] -= row[nk + i] * zl
            if not two_layer:
                for i in range(max(lo[l], nk + ns) - nk - ns, min(hi[l] - nk - ns, ns)):
                    a_b[i] -= row[nk + ns + i] * zl


@numba.njit(inline="always", **_NB)
def _woodbury(op, rq, rs, rb, aq, a_s, a_b, full, tmp, z):
    """Apply the low-rank correction ``- W E W^T r`` to ``a = S0^-1 r``."""
    if op.w_rows.shape[0] == 0:
        return
    _low_rank_dot(op.w_rows, op.w_lo, op.w_hi, rq, rs, rb, op.two_layer, tmp)
    _matvec(op.e_small, tmp, z)
    _low_rank_sub(op.w_rows, op.w_lo, op.w_hi, z, aq, a_s, a_b, op.two_layer, full)


@numba.njit(**_NB)
def _dense_solve(op, rq, rs, rb, aq, a_s, a_b, full):
    nk, ns = rq.shape[0], rs.shape[0]
    n = op.dense_inv.shape[0]
    x = np.empty(n)
    x[:nk] = rq
    x[nk:nk + ns] = rs
    if not op.two_layer:
        x[nk + ns:] = rb
    rows = n if full else nk
    y = np.dot(op.dense_inv[:rows], x)
    aq[:] = y[:nk]
    if full:
        a_s[:] = y[nk:nk + ns]
        if not op.two_layer:
            a_b[:] = y[nk + ns:]


@numba.njit(inline="always", **_NB)
def _solve(op, rq, rs, rb, aq, a_s, a_b, full, rho, force, tmp, z):
    """``S^-1 r`` on split stored vectors (the modal part only unless ``full``)."""
    if not op.grid:
        _dense_solve(op, rq, rs, rb, aq, a_s, a_b, full)
        return
    _block_solve(op, rq, rs, rb, aq, a_s, a_b, rho, force)
    _woodbury(op, rq, rs, rb, aq, a_s, a_b, full, tmp, z)


@numba.njit(**_NB)
def solve_stored(op, x):
    """``S^-1 x`` for a full stored track vector."""
    nk = op.d.shape[0]
    ns = op.n_sleepers
    rq = x[:nk].copy()
    rs = x[nk:nk + ns].copy()
    rb = x[nk + ns:].copy() if not op.two_layer else np.zeros(ns)
    aq, a_s, a_b = np.empty(nk), np.empty(ns), np.zeros(ns)
    mb = max(op.m_bays, 1)
    r = op.w_rows.shape[0]
    _solve(op, rq, rs, rb, aq, a_s, a_b, True, np.zeros(mb), np.zeros(mb), np.zeros(r),
           np.zeros(r))
    out = np.empty(x.shape[0])
    out[:nk] = aq
    out[nk:nk + ns] = a_s
    if not op.two_layer:
        out[nk + ns:] = a_b
    return out


@numba.njit(inline="always", **_NB)
def _chain_end_forces(op, b, vb, rb):
    """Subtract the shear springs to the end ballast masses, ``U_e (K_e U_e^T b + C_e ...)``."""
    mb = op.m_bays
    k1 = k2 = c1 = c2 = 0.0
    for j in range(1, mb):
        k1 += op.end_l[j] * b[j]
        k2 += op.end_r[j] * b[j]
        c1 += op.end_l[j] * vb[j]
        c2 += op.end_r[j] * vb[j]
    k0, k3, c0, c3 = b[0], b[mb], vb[0], vb[mb]
    ek, ec = op.end_ck, op.end_cc
    z0 = (ek[0, 0] * k0 + ek[0, 1] * k1 + ek[0, 2] * k2 + ek[0, 3] * k3
          + ec[0, 0] * c0 + ec[0, 1] * c1 + ec[0, 2] * c2 + ec[0, 3] * c3)
    z1 = (ek[1, 0] * k0 + ek[1, 1] * k1 + ek[1, 2] * k2 + ek[1, 3] * k3
          + ec[1, 0] * c0 + ec[1, 1] * c1 + ec[1, 2] * c2 + ec[1, 3] * c3)
    z2 = (ek[2, 0] * k0 + ek[2, 1] * k1 + ek[2, 2] * k2 + ek[2, 3] * k3
          + ec[2, 0] * c0 + ec[2, 1] * c1 + ec[2, 2] * c2 + ec[2, 3] * c3)
    z3 = (ek[3, 0] * k0 + ek[3, 1] * k1 + ek[3, 2] * k2 + ek[3, 3] * k3
          + ec[3, 0] * c0 + ec[3, 1] * c1 + ec[3, 2] * c2 + ec[3, 3] * c3)
    rb[0] -= z0
    rb[mb] -= z3
    for j in range(1, mb):
        rb[j] -= op.end_l[j] * z1 + op.end_r[j] * z2


@numba.njit(**_NB)
def _dense_track_rhs(op, q, vq, s, vs, b, vb, rq, rs, rb):
    """:func:`_track_rhs` of the dense fall-back (kept out of line: it is not the fast path)."""
    nk, ns = q.shape[0], s.shape[0]
    grav = op.gravity_t
    n = grav.shape[0]
    u = np.empty(n)
    v = np.empty(n)
    u[:nk], v[:nk] = q, vq
    u[nk:nk + ns], v[nk:nk + ns] = s, vs
    if not op.two_layer:
        u[nk + ns:], v[nk + ns:] = b, vb
    r = grav - np.dot(op.dense_k, u) - np.dot(op.dense_c, v)
    rq[:] = r[:nk]
    rs[:] = r[nk:nk + ns]
    if not op.two_layer:
        rb[:] = r[nk + ns:]


@numba.njit(inline="always", **_NB)
def _track_rhs(op, q, vq, s, vs, b, vb, rq, rs, rb, wr, wv, pad, tmp, tmp2):
    """``F - C v - K u`` of the track on stored vectors (no contact forces)."""
    nk, ns = q.shape[0], s.shape[0]
    grav = op.gravity_t
    if not op.grid:
        _dense_track_rhs(op, q, vq, s, vs, b, vb, rq, rs, rb)
        return
    mb = op.m_bays
    wr[:] = 0.0
    wv[:] = 0.0
    for n in range(nk):
        j = op.group[n]
        if j > 0:
            wr[j] += op.coupling[n] * q[n]
            wv[j] += op.coupling[n] * vq[n]
    for i in range(ns):
        end = i == 0 or i == mb
        if end:
            pd = -op.kp * s[i] - op.cp * vs[i]
        else:
            pd = op.kp * (wr[i] - s[i]) + op.cp * (wv[i] - vs[i])
            pad[i] = pd
        if op.two_layer:
            bal = op.kb * s[i] + op.cb * vs[i]
            rb[i] = 0.0
        else:
            bal = op.kb * (s[i] - b[i]) + op.cb * (vs[i] - vb[i])
            lk = op.end_k if end else op.lam_k[i]
            lc = op.end_c if end else op.lam_c[i]
            rb[i] = grav[nk + ns + i] + bal - lk * b[i] - lc * vb[i]
        rs[i] = grav[nk + i] + pd - bal
    pad[0] = 0.0
    for n in range(nk):
        rq[n] = grav[n] - op.om2[n] * q[n] - op.coupling[n] * pad[op.group[n]]
    if op.end_e.shape[0] > 0:
        _chain_end_forces(op, b, vb, rb)
    r = op.u_rows.shape[0]
    if r == 0:
        return
    _low_rank_dot(op.u_rows, op.u_lo, op.u_hi, q, s, b, op.two_layer, tmp)
    _low_rank_dot(op.u_rows, op.u_lo, op.u_hi, vq, vs, vb, op.two_layer, tmp2)
    zz = np.empty(r)
    for l in range(r):
        acc = 0.0
        for m in range(r):
            acc += op.ck[l, m] * tmp[m] + op.cc[l, m] * tmp2[m]
        zz[l] = acc
    _low_rank_sub(op.u_rows, op.u_lo, op.u_hi, zz, rq, rs, rb, op.two_layer, True)


@numba.njit(inline="always", **_NB)
def _fold(xi, length):
    """``xi`` in [-l, 2 l] folded onto [0, l], and the sign of an odd 2 l periodic function."""
    sign = 1.0
    if xi < 0.0:
        xi = -xi
        sign = -1.0
    if xi > length:
        xi = 2.0 * length - xi
        sign = -sign
    return xi, sign


@numba.njit(inline="always", **_NB)
def _subtract_symmetric(matrix, a, b, value):
    """Subtract ``value`` from ``matrix[a, b]`` and, off the diagonal, from ``matrix[b, a]``."""
    matrix[a, b] -= value
    if b != a:
        matrix[b, a] -= value


@numba.njit(inline="always", **_NB)
def _subtract_gram(matrix, left, right):
    """Subtract ``left^T right`` (symmetric by construction) from ``matrix``: the lower
    triangle is summed and mirrored."""
    for a in range(matrix.shape[0]):
        for b in range(a + 1):
            acc = 0.0
            for l in range(left.shape[0]):
                acc += left[l, a] * right[l, b]
            _subtract_symmetric(matrix, a, b, acc)


@numba.njit(inline="always", **_NB)
def _table_row(xi, step, table, out):
    """Cubic Hermite interpolation of every column of ``table`` (values, then slopes) at xi."""
    nc = out.shape[0]
    m, h00, h10, h01, h11 = _hermite_basis(xi / step, step, table.shape[0])
    for c in range(nc):
        out[c] = (h00 * table[m, c] + h10 * table[m, nc + c] + h01 * table[m + 1, c]
                  + h11 * table[m + 1, nc + c])


@numba.njit(**_NB)
def flexibility_work_size(op, n_wheels):
    """Length of the scratch array :func:`_track_flexibility` needs."""
    return (2 * n_wheels + 14 + 2 * op.psi_value.shape[0] * n_wheels
            + 4 * op.extra_tau.shape[0] * n_wheels)


@numba.njit(**_NB)
def _flex_pairs(op, x0, pairs):
    """What the wheel flexibility owes to the distance between two wheels, constant while the
    train runs at constant speed: the terms of :func:`_track_flexibility` in
    ``x_a - x_b``, for ``b <= a``, as ``pairs[0] + (cos phi_a + cos phi_b) pairs[1]
    + (sin phi_a - sin phi_b) pairs[2]``."""
    if not op.grid:
        return
    vd = np.empty(7)
    for a in range(x0.shape[0]):
        for b in range(a + 1):
            dist = x0[a] - x0[b]
            xd, sd = _fold(dist, op.length)
            _table_row(xd, op.table_step, op.flex_table, vd)
            ph = op.phase_scale * dist
            pairs[0, a, b] = vd[0] - 0.5 * (vd[1] + math.cos(ph) * vd[5]
                                            + math.sin(ph) * sd * vd[6])
            pairs[1, a, b] = -0.5 * vd[3]
            pairs[2, a, b] = -0.5 * sd * vd[4]


@numba.njit(inline="always", **_NB)
def _flexibility_by_pairs(op, xw, cph, sph, vs, pairs, flex):
    """The tabulated part of :func:`_track_flexibility` with the terms in the wheels'
    distances from :func:`_flex_pairs`."""
    nw = xw.shape[0]
    for a in range(nw):
        for b in range(a + 1):
            ca, sa, cb, sb = cph[a], sph[a], cph[b], sph[b]
            xs, ss = _fold(xw[a] + xw[b], op.length)
            _table_row(xs, op.table_step, op.flex_table, vs)
            c_sum = ca * cb - sa * sb  # cos(phi_a + phi_b)
            s_sum = sa * cb + ca * sb
            part_s = (vs[1] + (ca + cb) * vs[3] + (sa + sb) * ss * vs[4]
                      + c_sum * vs[5] + s_sum * ss * vs[6])
            v = (pairs[0, a, b] + (ca + cb) * pairs[1, a, b] + (sa - sb) * pairs[2, a, b]
                 + 0.5 * part_s - vs[0])
            flex[a, b] = v
            flex[b, a] = v


@numba.njit(**_NB)
def _dense_flexibility(op, rail, sk, flex):
    """:func:`_track_flexibility` of the dense fall-back (out of line, not the fast path)."""
    nk, nw = rail.amp.shape[0], flex.shape[0]
    ywt = np.empty((nk, nw))
    for n in range(nk):
        for w in range(nw):
            ywt[n, w] = rail.amp[n] * sk[rail.kidx[n], w]
    full = np.dot(np.ascontiguousarray(ywt.T),
                  np.dot(np.ascontiguousarray(op.dense_inv[:nk, :nk]), ywt))
    flex[:, :] = 0.5 * (full + full.T)  # exactly symmetric, as the grid solve's


@numba.njit(inline="always", **_NB)
def _track_flexibility(op, rail, xw, sk, flex, work, per_run, pairs):
    """``Y_w^T S^-1_qq Y_w``: rail displacement at each wheel per unit force at each wheel.

    Grid solve: the rail's modal part and the supports' part from tables of one variable
    (:func:`railviz.solver.operators._support_tables`), the low-rank corrections from
    tabulated responses. ``sk[k, w]`` is ``sin(k pi x_w / l)``; ``work`` is scratch of
    :func:`flexibility_work_size`; the terms of :func:`_flex_pairs` are in
    ``per_run``: ``pairs`` (else they are evaluated here).
    """
    nw = xw.shape[0]
    if not op.grid:
        _dense_flexibility(op, rail, sk, flex)
        return
    length = op.length
    step = op.table_step
    nx = op.extra_tau.shape[0]
    r = op.psi_value.shape[0]
    cph = work[:nw]
    sph = work[nw:2 * nw]
    vd = work[2 * nw:2 * nw + 7]
    vs = work[2 * nw + 7:2 * nw + 14]
    at = 2 * nw + 14
    psi = work[at:at + r * nw].reshape((r, nw))
    epsi = work[at + r * nw:at + 2 * r * nw].reshape((r, nw))
    at += 2 * r * nw
    # rows: the extra modes' part of each group, then the main part (the left factors of the
    # Gram update below); then its right factors
    left = work[at:at + 2 * nx * nw].reshape((2 * nx, nw))
    right = work[at + 2 * nx * nw:at + 4 * nx * nw].reshape((2 * nx, nw))
    extra, main = left[:nx], left[nx:]
    for a in range(nw):
        ph = op.phase_scale * xw[a]
        cph[a] = math.cos(ph)
        sph[a] = math.sin(ph)
    if per_run:
        _flexibility_by_pairs(op, xw, cph, sph, vs, pairs, flex)
    else:
        for a in range(nw):
            for b in range(a + 1):
                xd, sd = _fold(xw[a] - xw[b], length)
                xs, ss = _fold(xw[a] + xw[b], length)
                _table_row(xd, step, op.flex_table, vd)
                _table_row(xs, step, op.flex_table, vs)
                ca, sa, cb, sb = cph[a], sph[a], cph[b], sph[b]
                c_dif = ca * cb + sa * sb  # cos(phi_a - phi_b)
                s_dif = sa * cb - ca * sb
                c_sum = ca * cb - sa * sb
                s_sum = sa * cb + ca * sb
                part_d = (vd[1] + (ca + cb) * vd[3] + (sa - sb) * sd * vd[4]
                          + c_dif * vd[5] + s_dif * sd * vd[6])
                part_s = (vs[1] + (ca + cb) * vs[3] + (sa + sb) * ss * vs[4]
                          + c_sum * vs[5] + s_sum * ss * vs[6])
                v = (vd[0] - vs[0]) - 0.5 * (part_d - part_s)
                flex[a, b] = v
                flex[b, a] = v
    if nx > 0:
        main[:, :] = 0.0
        extra[:, :] = 0.0
        for e in range(op.extra_k.shape[0]):
            k, slot, c = op.extra_k[e], op.extra_slot[e], op.extra_weight[e]
            if op.extra_part[e]:
                for w in range(nw):
                    extra[slot, w] += c * sk[k, w]
            else:
                for w in range(nw):
                    main[slot, w] += c * sk[k, w]
        # the groups' change: tau_j (V_j(a) V_j(b) - M_j(a) M_j(b)), V_j = M_j + E_j, as
        # sum_j E_j(a) tau_j V_j(b) + M_j(a) tau_j E_j(b) (no cancellation for small E_j)
        for j in range(nx):
            for w in range(nw):
                right[j, w] = op.extra_tau[j] * (main[j, w] + extra[j, w])
                right[nx + j, w] = op.extra_tau[j] * extra[j, w]
        _subtract_gram(flex, left, right)
    if r == 0:
        return
    for l in range(r):
        for w in range(nw):
            psi[l, w] = _hermite(xw[w] / op.table_step, op.table_step, op.psi_value[l],
                                 op.psi_slope[l])
    epsi[:, :] = 0.0
    for l in range(r):
        for m in range(r):
            e = op.flex_e[l, m]
            for w in range(nw):
                epsi[l, w] += e * psi[m, w]
    _subtract_gram(flex, psi, epsi)


# ----------------------------------------------------------------------------------------
# Small dense solve for the contact Newton iteration
# ----------------------------------------------------------------------------------------

#: Smallest pivot the unpivoted elimination accepts. The contact Jacobian ``I + D F``
#: (``D >= 0`` diagonal, ``F`` the symmetric positive definite flexibility) has the pivots of
#: ``I + D^1/2 F D^1/2``, each at least 1; one below this means that assumption broke (an
#: indefinite flexibility, an overflow), and the system is solved afresh with pivoting.
PIVOT_FLOOR = 0.5

#: Outcome of :func:`_newton_contact` (``stats[6]`` of :func:`advance` on a failure).
NEWTON_CONVERGED, NEWTON_NOT_CONVERGED = 0, 1
#: The compression at a wheel, the Newton step, or (even with pivoting) the linear solve failed.
NEWTON_BAD_COMPRESSION, NEWTON_BAD_STEP, NEWTON_SINGULAR = 2, 3, 4


@numba.njit(inline="always", **_NB)
def _eliminate_column(m, x, c):
    """Subtract multiples of row ``c`` of ``m y = x`` from the rows below it, so that column
    ``c`` is zero under its pivot ``m[c, c]`` (both eliminations' inner step)."""
    n = x.shape[0]
    piv = m[c, c]
    for r in range(c + 1, n):
        f = m[r, c] / piv
        if f != 0.0:
            for k in range(c, n):
                m[r, k] -= f * m[c, k]
            x[r] -= f * x[c]


@numba.njit(**_NB)
def _eliminate_pivoted(m, x):
    """Forward elimination of ``m y = x`` with partial (row) pivoting, in place.

    Kept out of line: the normal path never calls it. Returns -1, or the column whose largest
    remaining entry is zero or not finite (``m`` singular to working precision, or holding NaN).
    """
    n = x.shape[0]
    scale = 0.0
    for r in range(n):
        for k in range(n):
            scale = max(scale, abs(m[r, k]))
    for c in range(n):
        best, at = abs(m[c, c]), c
        for r in range(c + 1, n):
            if abs(m[r, c]) > best:
                best, at = abs(m[r, c]), r
        if not (best > 1e-14 * scale and best < math.inf):  # also NaN
            return c
        if at != c:
            for k in range(c, n):
                m[c, k], m[at, k] = m[at, k], m[c, k]
            x[c], x[at] = x[at], x[c]
        _eliminate_column(m, x, c)
    return -1


@numba.njit(inline="always", **_NB)
def _eliminate_guarded(m, x):
    """Forward elimination of ``m y = x`` without pivoting, in place, while every pivot is at
    least :data:`PIVOT_FLOOR` and finite (always, for a positive definite flexibility: two
    comparisons per pivot).

    Returns -1 when done, else the column of the first other pivot: ``m`` and ``x`` are then
    part-eliminated, and the caller solves the system afresh with :func:`_eliminate_pivoted`
    (pivoting from that column on only would keep the large multipliers of the columns
    before it).
    """
    n = x.shape[0]
    for c in range(n):
        if not PIVOT_FLOOR <= m[c, c] < math.inf:  # also NaN
            return c
        _eliminate_column(m, x, c)
    return -1


@numba.njit(inline="always", **_NB)
def _back_substitute(m, x):
    """Solve the upper triangular ``m y = x`` in place: ``x`` becomes ``y``."""
    n = x.shape[0]
    for c in range(n - 1, -1, -1):
        s = x[c]
        for k in range(c + 1, n):
            s -= m[c, k] * x[k]
        x[c] = s / m[c, c]


@numba.njit(**_NB)
def small_solve(m, x):
    """The contact Newton step's linear solve on its own, for checks.

    Gaussian elimination without pivoting while every pivot is at least :data:`PIVOT_FLOOR`
    and finite; at the first other pivot, the system is solved afresh from its first column
    with partial pivoting (the Newton iteration rebuilds it; here a copy is kept).

    Parameters
    ----------
    m : ndarray, shape (n, n)
        The matrix [-]; overwritten.
    x : ndarray, shape (n,)
        The right-hand side; becomes the solution ``y`` of ``m y = x``.

    Returns
    -------
    int
        -1 (no pivoting needed), -2 (pivoted), or the column at which ``m`` is singular or not
        finite even with pivoting (``x`` is then not the solution).
    """
    m0, x0 = m.copy(), x.copy()
    status = -1
    if _eliminate_guarded(m, x) >= 0:
        m[:, :] = m0
        x[:] = x0
        col = _eliminate_pivoted(m, x)
        if col >= 0:
            return col
        status = -2
    _back_substitute(m, x)
    return status


@numba.njit(inline="always", **_NB)
def _compression(zfree, flex, z0row, p, out):
    """``out = zfree - Z0 - flex p``, the wheel-rail compressions [m] (``flex`` symmetric, read
    by rows so that the wheels vectorise)."""
    nw = p.shape[0]
    for a in range(nw):
        out[a] = zfree[a] - z0row[a]
    for b in range(nw):
        pb = p[b]
        for a in range(nw):
            out[a] -= flex[b, a] * pb


@numba.njit(inline="always", **_NB)
def _newton_system(zfree, flex, hertz, z0row, p, resid, deriv, jac):
    """The Newton system at ``p``: residual ``P - C_H d^(3/2)``, its Jacobian ``I + D F``.

    Returns the first wheel whose compression ``d`` is not finite, or -1."""
    nw = p.shape[0]
    bad = -1
    _compression(zfree, flex, z0row, p, resid)
    for a in range(nw):
        d = resid[a]
        if d > 0.0 and d < math.inf:
            sq = math.sqrt(d)
            resid[a] = p[a] - hertz[a] * d * sq
            deriv[a] = 1.5 * hertz[a] * sq
        else:
            if bad < 0 and not abs(d) < math.inf:  # NaN or +-inf
                bad = a
            resid[a] = p[a]
            deriv[a] = 0.0
    for a in range(nw):
        for b in range(nw):
            jac[a, b] = deriv[a] * flex[a, b]
        jac[a, a] += 1.0
    return bad


@numba.njit(inline="always", **_NB)
def _newton_contact(zfree, flex, hertz, z0row, p, tol, max_iter, resid, deriv, jac):
    """Contact forces ``P = C_H max(0, zfree - Z0 - flex P)^(3/2)`` by Newton.

    Returns ``(iterations, outcome, wheel, pivoted)``: the outcome one of ``NEWTON_*``, the
    wheel it concerns on a failure (else -1), and how many steps needed the pivoted solve.
    """
    nw = p.shape[0]
    pivoted = 0
    for it in range(max_iter):
        bad = _newton_system(zfree, flex, hertz, z0row, p, resid, deriv, jac)
        if bad >= 0:
            return it + 1, NEWTON_BAD_COMPRESSION, bad, pivoted
        if _eliminate_guarded(jac, resid) >= 0:
            # a pivot below the floor: rebuild the system (cheap) and solve it with pivoting
            _newton_system(zfree, flex, hertz, z0row, p, resid, deriv, jac)
            col = _eliminate_pivoted(jac, resid)
            if col >= 0:
                return it + 1, NEWTON_SINGULAR, col, pivoted
            pivoted += 1
        _back_substitute(jac, resid)  # resid becomes the Newton step
        biggest = 0.0
        for a in range(nw):
            step = resid[a]
            if not abs(step) < math.inf:  # inf or NaN: stop before it reaches the state
                return it + 1, NEWTON_BAD_STEP, a, pivoted
            p[a] -= step
            if abs(step) > biggest:
                biggest = abs(step)
        if biggest <= tol:
            return it + 1, NEWTON_CONVERGED, -1, pivoted
    return max_iter, NEWTON_NOT_CONVERGED, -1, pivoted


@numba.njit(**_NB)
def newton_contact(zfree, flex, hertz, z0, p, tol, max_iter):
    """The contact forces' Newton iteration of one step on its own, for checks.

    Solves ``P = C_H max(0, zfree - Z0 - flex P)^(3/2)`` for the wheels' forces.

    Parameters
    ----------
    zfree : ndarray, shape (n,)
        Compression at each wheel without contact forces [m].
    flex : ndarray, shape (n, n)
        Flexibility: change of compression per unit force [m/N].
    hertz : ndarray, shape (n,)
        Hertz constants ``C_H`` [N/m^1.5].
    z0 : ndarray, shape (n,)
        Irregularity under the wheels [m].
    p : ndarray, shape (n,)
        Start forces [N]; updated in place to the iterate reached.
    tol : float
        Largest change of a force at which the iteration stops [N].
    max_iter : int
        Iteration limit.

    Returns
    -------
    tuple of int
        ``(iterations, outcome, wheel, pivoted steps)``: the outcome one of ``NEWTON_*``, the
        wheel a failure concerns (else -1), the steps that needed pivoting.
    """
    nw = p.shape[0]
    return _newton_contact(zfree, flex, hertz, z0, p, tol, max_iter, np.empty(nw),
                           np.empty(nw), np.empty((nw, nw)))


# ----------------------------------------------------------------------------------------
# The time-step loop
# ----------------------------------------------------------------------------------------

@numba.njit(inline="always", **_NB)
def _predict(x, v, a, dt, pdt2, pgdt, xt, vt):
    for i in range(x.shape[0]):
        xt[i] = x[i] + dt * v[i] + pdt2 * a[i]
        vt[i] = v[i] + pgdt * a[i]


@numba.njit(inline="always", **_NB)
def _correct(xt, vt, a, bdt2, gdt, x, v):
    for i in range(x.shape[0]):
        x[i] = xt[i] + bdt2 * a[i]
        v[i] = vt[i] + gdt * a[i]


@numba.njit(inline="always", **_NB)
def _wheel_sines(rail, xw, sk, c2):
    """``sk[k, j] = sin(k pi x_j / l)`` under the wheels, by the Chebyshev recurrence.

    The recurrence runs over ``k`` with the wheels innermost, so the wheels' independent
    chains overlap in the pipeline. Mode ``n`` at wheel ``j`` is ``A_n sk[k_n, j]``; ``c2``
    scratch of ``n_w``.
    """
    nw = xw.shape[0]
    for j in range(nw):
        theta = math.pi * xw[j] / rail.length
        c2[j] = 2.0 * math.cos(theta)
        sk[0, j] = 0.0
        sk[1, j] = math.sin(theta)
    if nw == 4:  # one vehicle: the four chains in registers
        a0 = a1 = a2 = a3 = 0.0
        b0, b1, b2, b3 = sk[1, 0], sk[1, 1], sk[1, 2], sk[1, 3]
        d0, d1, d2, d3 = c2[0], c2[1], c2[2], c2[3]
        for k in range(2, rail.kmax + 1):
            t0 = d0 * b0 - a0
            t1 = d1 * b1 - a1
            t2 = d2 * b2 - a2
            t3 = d3 * b3 - a3
            sk[k, 0], sk[k, 1], sk[k, 2], sk[k, 3] = t0, t1, t2, t3
            a0, a1, a2, a3 = b0, b1, b2, b3
            b0, b1, b2, b3 = t0, t1, t2, t3
        return
    for k in range(2, rail.kmax + 1):
        for j in range(nw):
            sk[k, j] = c2[j] * sk[k - 1, j] - sk[k - 2, j]


@numba.njit(inline="always", **_NB)
def _rail_at_wheels(rail, uq, sk, by_k, zr):
    """``zr[j] = sum_n Y_n(x_j) uq[n]``, summed per wavenumber: ``O(K + k_max n_w)``."""
    by_k[:] = 0.0
    for n in range(uq.shape[0]):
        by_k[rail.kidx[n]] += rail.amp[n] * uq[n]
    zr[:] = 0.0
    for k in range(1, rail.kmax + 1):
        c = by_k[k]
        for j in range(zr.shape[0]):
            zr[j] += c * sk[k, j]


@numba.njit(inline="always", **_NB)
def _add_wheel_forces(rail, p, sk, by_k, rq):
    """``rq[n] += sum_j Y_n(x_j) p[j]``, summed per wavenumber."""
    for k in range(1, rail.kmax + 1):
        by_k[k] = _dot(sk, k, p)
    for n in range(rq.shape[0]):
        rq[n] += rail.amp[n] * by_k[rail.kidx[n]]


@numba.njit(inline="always", **_NB)
def _vehicle_free(veh, ut, vt, av0, rv):
    """Vehicle accelerations without contact forces, ``S_v^-1 (F - C v~ - K u~)``; ``rv``
    scratch of 10."""
    for iv in range(ut.shape[0]):
        for r in range(10):
            acc = veh.gv[iv, r]
            for c in range(10):
                acc -= veh.cv[iv, r, c] * vt[iv, c] + veh.kv[iv, r, c] * ut[iv, c]
            rv[r] = acc
        for r in range(10):
            acc = 0.0
            for c in range(10):
                acc += veh.sv_inv[iv, r, c] * rv[c]
            av0[iv, r] = acc


@numba.njit(inline="always", **_NB)
def _record(row, probes, st, records, flex, zfree, z0row, work):
    """Store the time histories of this step; ``work`` scratch of shape (3, n_points)."""
    nw = st.p.shape[0]
    for a in range(nw):
        records.p[row, a] = st.p[a]
    _compression(zfree, flex, z0row, st.p, records.delta[row])
    records.uv[row] = st.uv
    records.av[row] = st.av
    npt = probes.kp.shape[0]
    w, wd, vs = work[0], work[1], work[2]
    _matvec(probes.shapes, st.q, records.rail_d[row])
    _matvec(probes.shapes, st.aq, records.rail_a[row])
    _matvec(probes.sleeper_rows, st.s, records.sleeper_d[row])
    _matvec(probes.sleeper_rows, st.a_s, records.sleeper_a[row])
    _matvec(probes.sleeper_rows, st.vs, vs)
    _matvec(probes.sleeper_shapes, st.q, w)
    _matvec(probes.sleeper_shapes, st.vq, wd)
    for o in range(npt):
        records.pad_force[row, o] = probes.kp[o] * (w[o] - records.sleeper_d[row, o]) + (
            probes.cp[o] * (wd[o] - vs[o]))


@numba.njit(inline="always", **_NB)
def _finite_step(st, records, row, p_ref):
    for a in range(st.p.shape[0]):
        if not math.isfinite(st.p[a]) or st.p[a] > 1e3 * p_ref:
            return False
    for o in range(records.rail_a.shape[1]):
        if not (math.isfinite(records.rail_a[row, o]) and math.isfinite(records.rail_d[row, o])
                and math.isfinite(records.pad_force[row, o])):
            return False
    for iv in range(st.uv.shape[0]):
        for k in range(10):
            if not (math.isfinite(st.uv[iv, k]) and math.isfinite(st.av[iv, k])):
                return False
    return True


@numba.njit(inline="always", **_NB)
def _contact_setup(veh, ut_v, bdt2, av0, zr, zfree, flex):
    """Free compression at each contact and the total flexibility (track + wheel) [m/N]."""
    nw = zfree.shape[0]
    for iv in range(ut_v.shape[0]):
        for jj in range(4):
            a = 4 * iv + jj
            zfree[a] = ut_v[iv, 6 + jj] + bdt2 * av0[iv, 6 + jj] - zr[a]
            for b in range(nw):
                flex[a, b] *= bdt2
            for kk in range(4):
                flex[a, 4 * iv + kk] += bdt2 * veh.sv_inv[iv, 6 + jj, 6 + kk]


@numba.njit(**_NB)
def advance(step0, n_steps, scheme, rail, op, veh, contact, probes, st, records, stats):
    """Advance the coupled system ``n_steps`` steps from step ``step0``; fill ``records``.

    Track vectors in ``st`` are stored transformed (see :mod:`railviz.solver.operators`).
    ``stats`` (9 integers) receives: [0] contact iterations, [1] most iterations in a step,
    [2] steps with a wheel off the rail, [3] steps not converged, [4] 1 if diverged, [5] that
    step, [6] on a failed contact iteration its outcome (``NEWTON_*``, else 0), [7] the wheel it
    concerns, [8] Newton steps that needed the pivoted solve.
    """
    dt, beta, gamma = scheme.dt, scheme.beta, scheme.gamma
    bdt2, gdt = beta * dt * dt, gamma * dt
    pdt2, pgdt = (0.5 - beta) * dt * dt, (1.0 - gamma) * dt
    nveh = st.uv.shape[0]
    nw = 4 * nveh
    nk, ns = st.q.shape[0], st.s.shape[0]
    mb = max(op.m_bays, 1)
    r = op.w_rows.shape[0]
    ut_v, vt_v, av0 = np.empty((nveh, 10)), np.empty((nveh, 10)), np.empty((nveh, 10))
    qt, vqt, rq, uq = np.empty(nk), np.empty(nk), np.empty(nk), np.empty(nk)
    stt, vst, bt, vbt = np.empty(ns), np.empty(ns), np.empty(ns), np.empty(ns)
    rs, rb, scratch_s, scratch_b = np.empty(ns), np.zeros(ns), np.zeros(ns), np.zeros(ns)
    wr, wv, pad, rho, force = (np.zeros(mb), np.zeros(mb), np.zeros(mb), np.zeros(mb),
                               np.zeros(mb))
    tmp, tmp2, z = np.zeros(r), np.zeros(r), np.zeros(r)
    sk = np.empty((rail.kmax + 1, nw))
    by_k = np.zeros(rail.kmax + 1)
    xw, zfree, zr = np.empty(nw), np.empty(nw), np.empty(nw)
    flex = np.empty((nw, nw))
    resid, deriv, jac = np.empty(nw), np.empty(nw), np.empty((nw, nw))
    rv, c2 = np.empty(10), np.empty(nw)
    rec_work = np.empty((3, probes.kp.shape[0]))
    flex_work = np.zeros(flexibility_work_size(op, nw))
    # a train: the terms in the wheels' constant distances once per call (one vehicle: as
    # cheap to evaluate each step)
    per_run = contact.pairs.shape[1] == nw
    for step in range(n_steps):
        row = step0 + step + 1
        for iv in range(nveh):
            _predict(st.uv[iv], st.vv[iv], st.av[iv], dt, pdt2, pgdt, ut_v[iv], vt_v[iv])
        _predict(st.q, st.vq, st.aq, dt, pdt2, pgdt, qt, vqt)
        _predict(st.s, st.vs, st.a_s, dt, pdt2, pgdt, stt, vst)
        _predict(st.b, st.vb, st.a_b, dt, pdt2, pgdt, bt, vbt)
        for j in range(nw):
            xw[j] = contact.x0[j] + contact.speed * row * dt
        _wheel_sines(rail, xw, sk, c2)

        # Track response without contact forces, read at the wheels.
        _track_rhs(op, qt, vqt, stt, vst, bt, vbt, rq, rs, rb, wr, wv, pad, tmp, tmp2)
        _solve(op, rq, rs, rb, uq, scratch_s, scratch_b, False, rho, force, tmp, z)
        for n in range(nk):
            uq[n] = qt[n] + bdt2 * uq[n]
        _track_flexibility(op, rail, xw, sk, flex, flex_work, per_run, contact.pairs)
        _vehicle_free(veh, ut_v, vt_v, av0, rv)
        _rail_at_wheels(rail, uq, sk, by_k, zr)
        _contact_setup(veh, ut_v, bdt2, av0, zr, zfree, flex)
        z0row = contact.z0[row]
        iters, outcome, wheel, pivoted = _newton_contact(
            zfree, flex, contact.hertz, z0row, st.p, scheme.tol * contact.p_ref,
            scheme.max_iter, resid, deriv, jac)
        stats[0] += iters
        stats[1] = max(stats[1], iters)
        stats[8] += pivoted
        if outcome == NEWTON_NOT_CONVERGED:
            stats[3] += 1
        elif outcome != NEWTON_CONVERGED:
            # stop here: the step is not taken, so no NaN reaches the state
            stats[4] = 1
            stats[5] = row
            stats[6] = outcome
            stats[7] = wheel
            return
        off = False
        for a in range(nw):
            if st.p[a] <= 0.0:
                off = True
                st.p[a] = 0.0
        if off:
            stats[2] += 1

        # Accelerations with the converged contact forces.
        _add_wheel_forces(rail, st.p, sk, by_k, rq)
        _solve(op, rq, rs, rb, st.aq, st.a_s, st.a_b, True, rho, force, tmp, z)
        for iv in range(nveh):
            for k in range(10):
                acc = av0[iv, k]
                for jj in range(4):
                    acc -= veh.sv_inv[iv, k, 6 + jj] * st.p[4 * iv + jj]
                st.av[iv, k] = acc
        for iv in range(nveh):
            _correct(ut_v[iv], vt_v[iv], st.av[iv], bdt2, gdt, st.uv[iv], st.vv[iv])
        _correct(qt, vqt, st.aq, bdt2, gdt, st.q, st.vq)
        _correct(stt, vst, st.a_s, bdt2, gdt, st.s, st.vs)
        _correct(bt, vbt, st.a_b, bdt2, gdt, st.b, st.vb)

        _record(row, probes, st, records, flex, zfree, z0row, rec_work)
        if not _finite_step(st, records, row, contact.p_ref):
            stats[4] = 1
            stats[5] = row
            return
