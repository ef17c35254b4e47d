"""The track's effective matrix ``S = a_m M + a_c C + a_k K`` and fast solves with it.

One time step of Newmark's method needs solutions of ``S a = r`` for the track (rail modes,
sleepers, ballast masses), with ``a_m = 1, a_c = gamma dt, a_k = beta dt^2``; the static start
needs the same with ``a_m = a_c = 0, a_k = 1``. This module factorises ``S`` once.

Grid solve (sleepers at ``x_i = i l / M``, ``i = 0..M``). The mass-normalised sine modes of the
pinned rail, sampled at the sleepers, are columns of the type-I discrete sine transform (DST-I):
``sin(k pi i / M)`` equals ``s sin(j pi i / M)`` with ``j = k mod 2M`` folded into ``1..M-1``
and a sign ``s`` (modes with ``k`` a multiple of ``M`` vanish at every sleeper). With uniform
supports the DST-I also diagonalises the sleeper and ballast blocks (the ballast shear chain
between interior sleepers is a symmetric Toeplitz tridiagonal matrix), so in DST coordinates
``S`` splits into independent blocks, one per ``j``: the few modes that fold onto ``j``, one
sleeper and one ballast coefficient. A solve costs four DSTs of length ``M - 1`` (``O(M log M)``)
and ``O(K)`` work on the modes. The rest of ``S`` is a low-rank correction ``U C U^T``
(Woodbury identity): the shear springs to the two end sleepers, which the DST structure leaves
out, and every sleeper whose pad, mass, ballast or subgrade differs from the common value.

Other layouts fall back to a dense inverse of ``S`` (``O(n^2)`` per solve; a size limit applies).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
import scipy.fft as _fft

from railviz.rail import RailModes

__all__ = [
    "TrackOperator",
    "SupportArrays",
    "build_track_operator",
    "dense_effective_matrix",
    "on_sleeper_grid",
    "MAX_DENSE_DOF",
    "MAX_CORRECTION_RANK",
]

#: Largest track (modes + sleepers + ballast masses) the dense fall-back solve accepts: its
#: inverse takes ``8 n^2`` bytes (72 MB) and ``n^2`` operations per solve.
MAX_DENSE_DOF = 3000
#: Most low-rank corrections (non-uniform sleepers, chain ends) before the dense solve is used.
MAX_CORRECTION_RANK = 200
#: Table points per shortest modal wavelength for the tabulated rail responses (cubic Hermite
#: interpolation is then accurate to about 1e-8 of their size).
TABLE_POINTS_PER_WAVELENGTH = 128

#: Per-sleeper support arrays of the track, SI units (the physical values, not scaled).
SupportArrays = namedtuple("SupportArrays", [
    "x", "kp", "cp", "ms", "kb", "cb", "mb", "kf", "cf", "kw", "cw", "two_layer"])
SupportArrays.__doc__ = """Per-sleeper support arrays of the track, SI units.

Attributes
----------
x : ndarray, shape (N,)
    Sleeper positions [m].
kp, cp : ndarray, shape (N,)
    Pad stiffness ``K_p`` [N/m] and damping ``C_p`` [N s/m].
ms : ndarray, shape (N,)
    Sleeper masses ``M_s`` [kg].
kb, cb : ndarray, shape (N,)
    Ballast stiffness ``K_b`` [N/m] and damping ``C_b`` [N s/m].
mb : ndarray, shape (N,)
    Ballast masses ``M_b`` [kg].
kf, cf : ndarray, shape (N,)
    Subgrade stiffness ``K_f`` [N/m] and damping ``C_f`` [N s/m].
kw, cw : ndarray, shape (N - 1,)
    Shear stiffness ``K_w`` [N/m] and damping ``C_w`` [N s/m] between neighbouring ballast
    masses.
two_layer : bool
    No ballast masses (pad, sleeper, one support layer).
"""

#: What the compiled kernel needs of the track's effective matrix (see module docstring).
#: Track vectors are stored *transformed*: modal coordinates as they are, the interior sleepers'
#: and ballast masses' values replaced by their DST-I coefficients (orthonormal, so the
#: transform is its own inverse), the two end sleepers as they are.
TrackOperator = namedtuple("TrackOperator", [
    "grid",          # True: DST grid solve; False: dense matrices
    "two_layer",     # no ballast masses
    "n_sleepers",    # N
    "m_bays",        # M = N - 1 (grid)
    "d",             # (K,) 1 / (a_m + a_k omega_n^2)
    "group",         # (K,) DST index j of each mode (0: vanishes at every sleeper)
    "coupling",      # (K,) c_n = sqrt(M/2) s_n A_n
    "h",             # (M,) pad stiffness in series with the rail, per j (index 0 unused)
    "inv11", "inv12", "inv22",  # (M,) inverse of the sleeper/ballast block per j
    "end_inv",       # (3,) inverse of the 2x2 block of an end sleeper (11, 12, 22)
    "sqrt_tau",      # (M,) sqrt of the rail-to-rail support term per j
    "run_start", "run_length", "run_j0", "run_step", "run_weight",  # modes folding onto j in
                     # runs of consecutive indices: first mode, count, first j - 1, +-1; d c
    "om2",           # (K,) modal stiffness omega_n^2
    "kp", "cp", "kb", "cb",      # common pad and ballast stiffness and damping
    "lam_k", "lam_c",            # (M,) ballast chain + subgrade per j (stiffness, damping)
    "end_k", "end_c",            # subgrade + one shear spring at an end ballast mass
    "end_l", "end_r",  # (M,) DST-I of the unit vectors at ballast masses 1 and M - 1
    "end_e",         # (4, 4) (I + C_e U_e^T W_e)^-1 C_e of the chain-end columns U_e (ballast
                     # masses 0, 1, M - 1, M; W_e = S0^-1 U_e); (0, 0) without ballast masses
    "end_ck", "end_cc",  # (4, 4) stiffness and damping of the chain-end columns
    "u_rows", "u_lo", "u_hi",  # (r, n) other low-rank columns U (transformed) as rows, span
    "ck", "cc",      # (r, r) their stiffness and damping parts
    "w_rows", "w_lo", "w_hi",  # (r, n) S1^-1 U (transformed) as rows, nonzero span; S1 = S0
                     # with the chain ends
    "e_small",       # (r, r) (I + C U^T W)^-1 C
    "flex_e",        # (p, p) the low-rank matrix of the wheel flexibility (rows of psi)
    "gravity_t",     # (n,) gravity load, transformed
    "dense_inv", "dense_k", "dense_c",  # dense fall-back (1 x 1 otherwise)
    "table_step",    # spacing of the tabulated responses [m]
    "kernel_value", "kernel_slope",  # (m+1,) c(xi) = sum_n A_n^2/2 d_n cos(k_n pi xi / l)
    "flex_table",    # (m+1, 14) on xi_i = i l / m: values then slopes of c(xi) and of the real
                     # and imaginary parts of T_00, T_01, T_11 (see _support_tables)
    "phase_scale",   # 2 pi M / l: phi = 2 pi x / l_s of a wheel at x
    "extra_tau", "extra_slot", "extra_k", "extra_part", "extra_weight",  # modes beyond 2 M
                     # in the wheel flexibility: tau_j of their groups, per mode: group slot,
                     # wavenumber, 0 (k < 2 M) / 1 (k > 2 M), d c A
    "psi_value", "psi_slope",        # (p, m+1) sum_n W_qn,l Y_n(x) on [0, l] of the chain-end
                     # columns at ballast masses 1 and M - 1 (W_e) and the other columns (W)
    "length",        # rail length l [m]
])
TrackOperator.__doc__ = """What the compiled kernel needs of the track's effective matrix ``S``.

Track vectors are stored transformed (see the module docstring); ``K`` modes, ``N = M + 1``
sleepers, ``r`` low-rank columns, ``p`` tabulated low-rank responses, ``m + 1`` table points.
The field-by-field comments in the source say the same in more detail.

Attributes
----------
grid, two_layer : bool
    DST grid solve (else dense matrices); no ballast masses.
n_sleepers, m_bays : int
    ``N`` and ``M = N - 1``.
d, group, coupling, om2 : ndarray, shape (K,)
    Per mode: ``1 / (a_m + a_k omega_n^2)``, its DST index ``j``, ``c_n``, ``omega_n^2``.
h, inv11, inv12, inv22, sqrt_tau : ndarray, shape (M,)
    Per ``j``: the pad in series with the rail, the inverse sleeper/ballast block, and the
    square root of the rail-to-rail support term.
end_inv : ndarray, shape (3,)
    Inverse of an end sleeper's 2 x 2 block.
run_start, run_length, run_j0, run_step, run_weight : ndarray
    Modes folding onto ``j`` in runs of consecutive indices.
kp, cp, kb, cb : float
    Common pad and ballast stiffness [N/m] and damping [N s/m].
lam_k, lam_c : ndarray, shape (M,)
    Ballast chain and subgrade per ``j``, stiffness and damping.
end_k, end_c : float
    Subgrade and one shear spring at an end ballast mass.
end_l, end_r : ndarray, shape (M,)
    DST-I of the unit vectors at ballast masses 1 and ``M - 1``.
end_e, end_ck, end_cc : ndarray, shape (4, 4)
    The chain-end correction and those columns' stiffness and damping.
u_rows, u_lo, u_hi, ck, cc : ndarray
    The other low-rank columns ``U`` as rows with their nonzero spans, and their stiffness
    and damping parts (r, r).
w_rows, w_lo, w_hi, e_small : ndarray
    ``S1^-1 U`` as rows with spans, and ``(I + C U^T W)^-1 C`` (r, r).
flex_e : ndarray, shape (p, p)
    The low-rank matrix of the wheel flexibility.
gravity_t : ndarray, shape (n,)
    Gravity load, transformed [N].
dense_inv, dense_k, dense_c : ndarray
    The dense fall-back (1 x 1 on the grid).
table_step : float
    Spacing of the tabulated responses [m].
kernel_value, kernel_slope, flex_table, psi_value, psi_slope : ndarray
    Tabulated rail and support responses (values then slopes).
phase_scale : float
    ``2 pi M / l`` [rad/m].
extra_tau, extra_slot, extra_k, extra_part, extra_weight : ndarray
    Modes beyond ``2 M`` in the wheel flexibility.
length : float
    Rail length ``l`` [m].
"""


def on_sleeper_grid(x_sleepers: np.ndarray, length: float) -> bool:
    """True if the sleepers sit at ``i l / M``, ``i = 0..M`` (M >= 2), within 1e-9 l.

    Parameters
    ----------
    x_sleepers : ndarray, shape (N,)
        Sleeper positions [m].
    length : float
        Rail length ``l`` [m].

    Returns
    -------
    bool
    """
    n = len(x_sleepers)
    if n < 3:
        return False
    grid = np.arange(n) * (length / (n - 1))
    return bool(np.max(np.abs(np.asarray(x_sleepers) - grid)) <= 1e-9 * length)


def _effective_supports(sup: SupportArrays, coeffs):
    """Per-sleeper effective coefficients ``a_m m + a_c c + a_k k`` of every support element."""
    am, ac, ak = coeffs
    pe = ac * sup.cp + ak * sup.kp
    me = am * sup.ms
    be = ac * sup.cb + ak * sup.kb
    if sup.two_layer:
        n = len(sup.x)
        return pe, me, be, np.zeros(n), np.zeros(max(n - 1, 0))
    fe = am * sup.mb + ac * sup.cf + ak * sup.kf
    we = ac * sup.cw + ak * sup.kw
    return pe, me, be, fe, we


def dense_effective_matrix(sup: SupportArrays, modes: RailModes, coeffs) -> np.ndarray:
    """Dense ``a_m M + a_c C + a_k K`` of the track (modes, sleepers, ballast masses).

    Parameters
    ----------
    sup : SupportArrays
    modes : RailModes
    coeffs : tuple of float
        ``(a_m, a_c, a_k)``: [-], [s], [s^2].

    Returns
    -------
    ndarray, shape (n, n)
    """
    am, _, ak = coeffs
    pe, me, be, fe, we = _effective_supports(sup, coeffs)
    phi = modes.shapes(sup.x)
    nk, ns = modes.n_modes, len(sup.x)
    n = nk + ns * (1 if sup.two_layer else 2)
    s = np.zeros((n, n))
    q, sl = slice(0, nk), slice(nk, nk + ns)
    s[q, q] = np.diag(am + ak * modes.modal_stiffness) + phi.T @ (pe[:, None] * phi)
    s[q, sl] = -phi.T * pe
    s[sl, q] = s[q, sl].T
    s[sl, sl] = np.diag(me + pe + be)
    if not sup.two_layer:
        b = slice(nk + ns, nk + 2 * ns)
        s[sl, b] = -np.diag(be)
        s[b, sl] = -np.diag(be)
        chain = np.diag(be + fe)
        for i, w in enumerate(we):
            chain[i, i] += w
            chain[i + 1, i + 1] += w
            chain[i, i + 1] -= w
            chain[i + 1, i] -= w
        s[b, b] = chain
    return s


def _cosine_table(coef_by_index: np.ndarray, length: float, m: int):
    """``sum_k a_k cos(k pi xi / l)`` and its slope on ``xi_j = j l / m``, ``j = 0..m``."""
    kmax = len(coef_by_index) - 1
    a = np.zeros(m + 1)
    a[1:kmax + 1] = coef_by_index[1:]
    value = 0.5 * _fft.dct(a, type=1)
    b = np.zeros(m - 1)
    b[:kmax] = coef_by_index[1:] * np.arange(1, kmax + 1) * np.pi / length
    slope = np.zeros(m + 1)
    slope[1:m] = -0.5 * _fft.dst(b, type=1)
    return value, slope


def _sine_table(coef_by_index: np.ndarray, length: float, m: int):
    """``sum_k a_k sin(k pi x / l)`` and its slope on ``x_j = j l / m``, ``j = 0..m``."""
    kmax = len(coef_by_index) - 1
    b = np.zeros(m - 1)
    b[:kmax] = coef_by_index[1:]
    value = np.zeros(m + 1)
    value[1:m] = 0.5 * _fft.dst(b, type=1)
    a = np.zeros(m + 1)
    a[1:kmax + 1] = coef_by_index[1:] * np.arange(1, kmax + 1) * np.pi / length
    slope = 0.5 * _fft.dct(a, type=1)
    return value, slope


def _by_index(modes: RailModes, values: np.ndarray) -> np.ndarray:
    """Sum ``values`` of the modes per wavenumber index: array indexed 0..k_max."""
    out = np.zeros(int(modes.wavenumber_index.max()) + 1)
    np.add.at(out, modes.wavenumber_index, values)
    return out


def _table_size(modes: RailModes) -> int:
    kmax = int(modes.wavenumber_index.max())
    return max(TABLE_POINTS_PER_WAVELENGTH * kmax // 2, 2 * kmax + 2)


def _reference(values: np.ndarray, interior: slice) -> float:
    """The common value of a per-sleeper array (median of the interior sleepers)."""
    v = values[interior]
    return float(np.median(v)) if len(v) else 0.0


_RAW = ("kp", "cp", "ms", "kb", "cb", "mb", "kf", "cf")


def _raw_references(sup: SupportArrays) -> dict:
    """Common (median interior) value of every support array; shear over interior pairs."""
    ns = len(sup.x)
    interior = slice(1, ns - 1)
    refs = {name: _reference(getattr(sup, name), interior) for name in _RAW}
    pairs = slice(1, max(ns - 2, 2))
    refs["kw"] = _reference(sup.kw, pairs) if not sup.two_layer else 0.0
    refs["cw"] = _reference(sup.cw, pairs) if not sup.two_layer else 0.0
    if sup.two_layer:
        for name in ("mb", "kf", "cf"):
            refs[name] = 0.0
    return refs


def _effective_refs(refs: dict, coeffs) -> tuple:
    am, ac, ak = coeffs
    return (ac * refs["cp"] + ak * refs["kp"], am * refs["ms"], ac * refs["cb"] + ak * refs["kb"],
            am * refs["mb"] + ac * refs["cf"] + ak * refs["kf"], ac * refs["cw"] + ak * refs["kw"])


def _grid_corrections(sup: SupportArrays, modes: RailModes, refs: dict):
    """Low-rank part of the track matrices: ``U`` and its mass, damping, stiffness blocks.

    Columns: every sleeper whose pad, mass, ballast or subgrade differs from the common value,
    every shear spring that differs, and the two shear springs to the end ballast masses
    (which the DST structure leaves out).
    """
    nk, ns = modes.n_modes, len(sup.x)
    two = sup.two_layer
    n = nk + ns * (1 if two else 2)
    cols, cm, cc, ck = [], [], [], []

    def unit(*pairs):
        v = np.zeros(n)
        for dof, val in pairs:
            v[dof] += val
        return v

    def add(col, dm=0.0, dc=0.0, dk=0.0):
        cols.append(col)
        cm.append(dm)
        cc.append(dc)
        ck.append(dk)

    def differs(name):
        """Per sleeper (or shear spring): does the value differ from the common one?"""
        a = np.asarray(getattr(sup, name), dtype=float)
        b = refs[name]
        return np.abs(a - b) > 1e-12 * np.maximum(np.maximum(np.abs(a), abs(b)), 1e-300)

    sd = lambda i: nk + i  # noqa: E731
    bd = lambda i: nk + ns + i  # noqa: E731
    pad = differs("kp") | differs("cp")
    mass = differs("ms")
    bal = differs("kb") | differs("cb")
    sub = np.zeros(ns, bool) if two else differs("mb") | differs("kf") | differs("cf")
    for i in np.flatnonzero(pad | mass | bal | sub):
        if pad[i]:
            col = unit((sd(i), -1.0))
            col[:nk] = modes.shapes([sup.x[i]])[0]
            add(col, dc=sup.cp[i] - refs["cp"], dk=sup.kp[i] - refs["kp"])
        if mass[i]:
            add(unit((sd(i), 1.0)), dm=sup.ms[i] - refs["ms"])
        if bal[i]:
            ballast = unit((sd(i), 1.0)) if two else unit((sd(i), 1.0), (bd(i), -1.0))
            add(ballast, dc=sup.cb[i] - refs["cb"], dk=sup.kb[i] - refs["kb"])
        if sub[i]:
            add(unit((bd(i), 1.0)), dm=sup.mb[i] - refs["mb"], dc=sup.cf[i] - refs["cf"],
                dk=sup.kf[i] - refs["kf"])
    blocks = []  # 2 x 2 blocks of the end shear pairs, appended after the rank-one columns
    if not two:
        shear = differs("kw") | differs("cw")
        for i in range(ns - 1):
            if i == 0 or i == ns - 2:
                # S0 holds the common spring on each node's diagonal, no coupling.
                blocks.append((unit((bd(i), 1.0)), unit((bd(i + 1), 1.0)), i))
            elif shear[i]:
                add(unit((bd(i), 1.0), (bd(i + 1), -1.0)), dc=sup.cw[i] - refs["cw"],
                    dk=sup.kw[i] - refs["kw"])
    r1 = len(cols)
    r = r1 + 2 * len(blocks)
    u = np.zeros((n, r))
    c_m, c_c, c_k = np.zeros((r, r)), np.zeros((r, r)), np.zeros((r, r))
    for a in range(r1):
        u[:, a] = cols[a]
        c_m[a, a], c_c[a, a], c_k[a, a] = cm[a], cc[a], ck[a]
    for b, (c0, c1, i) in enumerate(blocks):
        a = r1 + 2 * b
        u[:, a], u[:, a + 1] = c0, c1
        for mat, true, ref in ((c_c, sup.cw[i], refs["cw"]), (c_k, sup.kw[i], refs["kw"])):
            mat[a:a + 2, a:a + 2] = [[true - ref, -true], [-true, true - ref]]
    return u, c_m, c_c, c_k


def transform(op_or_layout, x: np.ndarray) -> np.ndarray:
    """Physical <-> stored track vector(s) (the DST-I is its own inverse); axis 0.

    Parameters
    ----------
    op_or_layout : TrackOperator or tuple
        The operator, or its first four fields ``(grid, two_layer, n_sleepers, m_bays)``.
    x : ndarray, shape (n, ...)
        Track vector(s): modes, sleepers, ballast masses.

    Returns
    -------
    ndarray
        A new array of the same shape.
    """
    grid, two, ns, mb = op_or_layout[:4]
    if not grid:
        return np.array(x, dtype=float, copy=True)
    y = np.array(x, dtype=float, copy=True)
    nk = y.shape[0] - ns * (1 if two else 2)
    blocks = [nk] if two else [nk, nk + ns]
    for start in blocks:
        y[start + 1:start + mb] = _fft.dst(y[start + 1:start + mb], type=1, norm="ortho", axis=0)
    return y


def _grid_blocks(sup, modes, coeffs, erefs):
    """Per-``j`` block factors of the uniform grid operator ``S0``."""
    am, _, ak = coeffs
    p0, m0, b0, f0, w0 = erefs
    ns = len(sup.x)
    mb = ns - 1
    d = 1.0 / (am + ak * modes.modal_stiffness)
    rem = np.mod(modes.wavenumber_index, 2 * mb)
    group = np.where((rem == 0) | (rem == mb), 0, np.where(rem < mb, rem, 2 * mb - rem))
    sign = np.where(rem < mb, 1.0, -1.0)
    coupling = np.where(group == 0, 0.0, math.sqrt(mb / 2.0) * sign * modes.shape_amplitude)
    g = np.zeros(mb)
    np.add.at(g, group, coupling**2 * d)
    g[0] = 0.0
    h = p0 / (1.0 + p0 * g)
    j = np.arange(mb)
    inv11, inv12, inv22 = np.zeros(mb), np.zeros(mb), np.zeros(mb)
    if sup.two_layer:
        kappa = np.full(mb, m0 + b0)
        inv11[1:] = 1.0 / (m0 + b0 + h[1:])
        end_inv = np.array([1.0 / (m0 + p0 + b0), 0.0, 0.0])
    else:
        lam = f0 + b0 + 2.0 * w0 - 2.0 * w0 * np.cos(j * np.pi / mb)
        a11 = m0 + b0 + h
        det = a11 * lam - b0**2
        inv11[1:], inv12[1:], inv22[1:] = (lam / det)[1:], (b0 / det)[1:], (a11 / det)[1:]
        kappa = m0 + b0 - b0**2 / lam
        e11, e22 = m0 + p0 + b0, f0 + b0 + w0
        det_e = e11 * e22 - b0**2
        end_inv = np.array([e22 / det_e, b0 / det_e, e11 / det_e])
    with np.errstate(invalid="ignore", divide="ignore"):
        tau = np.where(h + kappa > 0.0, h * kappa / (h + kappa), 0.0)
    tau[0] = 0.0
    return d, group.astype(np.int64), coupling, h, inv11, inv12, inv22, end_inv, np.sqrt(tau)


def _dense_operator(sup, modes, coeffs, gravity_load, step, k_value, k_slope, m):
    nk, ns = modes.n_modes, len(sup.x)
    n = nk + ns * (1 if sup.two_layer else 2)
    if n > MAX_DENSE_DOF:
        raise ValueError(
            f"track must have its sleepers at x_i = i l_s from 0 to the rail length l (l a "
            f"whole number of sleeper spacings), or at most {MAX_DENSE_DOF} degrees of freedom "
            f"for the dense solve, got {n} degrees of freedom")
    inv = np.linalg.inv(dense_effective_matrix(sup, modes, coeffs))
    z1, z2 = np.zeros(1), np.zeros((n, 0))
    return TrackOperator(
        False, sup.two_layer, ns, 0, 1.0 / (coeffs[0] + coeffs[2] * modes.modal_stiffness),
        np.zeros(nk, np.int64), np.zeros(nk), z1, z1, z1, z1, np.zeros(3), z1,
        *_fold_runs(np.zeros(nk, np.int64), np.zeros(nk)), modes.modal_stiffness,
        0.0, 0.0, 0.0, 0.0, z1, z1, 0.0, 0.0, z1, z1, *[np.zeros((0, 0))] * 3,
        *_rows(np.zeros((n, 0))), np.zeros((0, 0)), np.zeros((0, 0)), *_rows(np.zeros((n, 0))),
        np.zeros((0, 0)), np.zeros((0, 0)),
        np.asarray(gravity_load, float), np.ascontiguousarray(0.5 * (inv + inv.T)),
        dense_effective_matrix(sup, modes, (0.0, 0.0, 1.0)),
        dense_effective_matrix(sup, modes, (0.0, 1.0, 0.0)),
        step, k_value, k_slope, np.zeros((1, 14)), 0.0, *_no_extra(),
        np.zeros((0, m + 1)), np.zeros((0, m + 1)), float(modes.length))


def _no_extra():
    z = np.zeros(0)
    zi = np.zeros(0, dtype=np.int64)
    return z, zi, zi, zi, z


def build_track_operator(sup: SupportArrays, modes: RailModes, coeffs,
                         gravity_load: np.ndarray | None = None,
                         fold_chain_ends: bool = True) -> TrackOperator:
    """Factorise the track's effective matrix ``a_m M + a_c C + a_k K``.

    Parameters
    ----------
    sup : SupportArrays
        Per-sleeper supports.
    modes : RailModes
        The rail's modes.
    coeffs : tuple of float
        ``(a_m, a_c, a_k)`` [-, s, s^2].
    gravity_load : ndarray, optional
        Gravity load on the track DOFs (physical order) [N]; zeros if omitted.
    fold_chain_ends : bool, optional
        Solve the shear springs to the end ballast masses inside the block solve (``O(M)``,
        default) rather than as four more low-rank columns (``O(K + N)`` each).

    Returns
    -------
    TrackOperator
    """
    from railviz.solver import kernel  # the compiled block solve, for W = S0^-1 U

    nk, ns = modes.n_modes, len(sup.x)
    n = nk + ns * (1 if sup.two_layer else 2)
    f = np.zeros(n) if gravity_load is None else np.asarray(gravity_load, float)
    m = _table_size(modes)
    step = modes.length / m
    amp2d = modes.shape_amplitude**2 / (coeffs[0] + coeffs[2] * modes.modal_stiffness)
    k_value, k_slope = _cosine_table(_by_index(modes, 0.5 * amp2d), modes.length, m)
    if not on_sleeper_grid(sup.x, modes.length):
        return _dense_operator(sup, modes, coeffs, f, step, k_value, k_slope, m)
    refs = _raw_references(sup)
    u, c_m, c_c, c_k = _grid_corrections(sup, modes, refs)
    if u.shape[1] > MAX_CORRECTION_RANK:
        return _dense_operator(sup, modes, coeffs, f, step, k_value, k_slope, m)
    mb = ns - 1
    d, group, coupling, h, inv11, inv12, inv22, end_inv, sqrt_tau = _grid_blocks(
        sup, modes, coeffs, _effective_refs(refs, coeffs))
    cosj = np.cos(np.arange(mb) * np.pi / mb)
    lam_k = refs["kf"] + 2.0 * refs["kw"] * (1.0 - cosj)
    lam_c = refs["cf"] + 2.0 * refs["cw"] * (1.0 - cosj)
    layout = (True, sup.two_layer, ns, mb)
    # the DST-I of unit vectors at interior ballast masses 1 and M - 1
    end_l = np.zeros(mb)
    end_l[1:] = math.sqrt(2.0 / mb) * np.sin(np.arange(1, mb) * np.pi / mb)
    end_r = end_l * np.where(np.arange(mb) % 2 == 1, 1.0, -1.0)
    empty = np.zeros((0, 0))
    base = TrackOperator(
        True, sup.two_layer, ns, mb, d, group, coupling, h, inv11, inv12, inv22, end_inv,
        sqrt_tau, *_fold_runs(group, d * coupling), modes.modal_stiffness,
        refs["kp"], refs["cp"], refs["kb"], refs["cb"],
        lam_k, lam_c, refs["kf"] + refs["kw"], refs["cf"] + refs["cw"],
        end_l, end_r, empty, empty, empty,
        *_rows(np.zeros((n, 0))), empty, empty, *_rows(np.zeros((n, 0))), empty, empty,
        transform(layout, f), np.zeros((1, 1)), np.zeros((1, 1)),
        np.zeros((1, 1)), step, k_value, k_slope,
        *_support_tables(modes, group, d * coupling, sqrt_tau, k_value, k_slope, m),
        np.zeros((0, m + 1)), np.zeros((0, m + 1)), float(modes.length))
    am, ac, ak = coeffs
    c = am * c_m + ac * c_c + ak * c_k
    n_end = 0 if sup.two_layer or not fold_chain_ends else 4  # chain-end columns come last
    r = u.shape[1] - n_end
    u_t = np.ascontiguousarray(transform(layout, u))
    psi_cols, psi_blocks = [], []
    if n_end:
        # S1 = S0 + U_e C_e U_e^T, solved by the block solve with a 4 x 4 correction
        e = slice(r, r + n_end)
        w_e = np.column_stack([kernel.solve_stored(base, u_t[:, i]) for i in range(r, r + n_end)])
        c_e = c[e, e]
        e_end = np.linalg.solve(np.eye(n_end) + c_e @ (u_t[:, e].T @ w_e), c_e)
        e_end = 0.5 * (e_end + e_end.T)
        base = base._replace(end_e=e_end, end_ck=np.ascontiguousarray(c_k[e, e]),
                             end_cc=np.ascontiguousarray(c_c[e, e]))
        # only the columns at ballast masses 1 and M - 1 reach the rail
        psi_cols += [w_e[:nk, 1], w_e[:nk, 2]]
        psi_blocks.append(e_end[1:3, 1:3])
    if r:
        g = slice(0, r)
        w = np.column_stack([kernel.solve_stored(base, u_t[:, i]) for i in range(r)])
        e_small = np.linalg.solve(np.eye(r) + c[g, g] @ (u_t[:, g].T @ w), c[g, g])
        e_small = 0.5 * (e_small + e_small.T)
        u_rows, u_lo, u_hi = _rows(u_t[:, g])
        w_rows, w_lo, w_hi = _rows(w)
        base = base._replace(u_rows=u_rows, u_lo=u_lo, u_hi=u_hi,
                             ck=np.ascontiguousarray(c_k[g, g]),
                             cc=np.ascontiguousarray(c_c[g, g]), w_rows=w_rows, w_lo=w_lo,
                             w_hi=w_hi, e_small=e_small)
        psi_cols += [w[:nk, i] for i in range(r)]
        psi_blocks.append(e_small)
    if not psi_cols:
        return base
    p = len(psi_cols)
    psi_v, psi_s = np.empty((p, m + 1)), np.empty((p, m + 1))
    for i, col in enumerate(psi_cols):
        psi_v[i], psi_s[i] = _sine_table(_by_index(modes, col * modes.shape_amplitude),
                                         modes.length, m)
    flex_e = np.zeros((p, p))
    at = 0
    for blk in psi_blocks:
        flex_e[at:at + len(blk), at:at + len(blk)] = blk
        at += len(blk)
    return base._replace(flex_e=flex_e, psi_value=psi_v, psi_slope=psi_s)


def _support_tables(modes: RailModes, group, weight, sqrt_tau, k_value, k_slope, m):
    """The support part of the wheel flexibility as tables of one variable.

    The supports take ``sum_j tau_j V_j(x_a) V_j(x_b)`` off the rail's flexibility between
    wheels at ``x_a`` and ``x_b``, with ``V_j(x) = sum_n w_n sin(k_n theta)`` over the modes
    folding onto ``j`` (``theta = pi x / l``, ``w_n = d_n c_n A_n``). A mode ``k = j`` or
    ``k = 2 M - j`` has ``sin(k theta) = +-sin(j theta + q phi)`` with ``q = 0`` or ``-1`` and
    ``phi = 2 M theta = 2 pi x / l_s``, so ``V_j(x) = sum_q B_jq sin(j theta + q phi)``
    (``B_jq = sqrt(M/2) sum_n d_n A_n^2 > 0``) and by the product-to-sum identities

    ``sum_j tau_j V_j(a) V_j(b) = 1/2 sum_qq' Re[e^(i(q phi_a - q' phi_b)) T_qq'(theta_a -
    theta_b) - e^(i(q phi_a + q' phi_b)) T_qq'(theta_a + theta_b)]``,

    ``T_qq'(u) = sum_j tau_j B_jq B_jq' e^(i j u)``: three complex functions of one variable,
    tabulated (cubic Hermite) on the grid of the rail's kernel ``c``. Modes beyond ``2 M`` (more
    than ``2 l / l_s`` modes) are added as the few ``V_j V_j`` products they change.

    Returns
    -------
    tuple
        ``flex_table, phase_scale, extra_tau, extra_slot, extra_k, extra_part, extra_weight``
        (see :data:`TrackOperator`).
    """
    k = modes.wavenumber_index
    mb = len(sqrt_tau)
    length = modes.length
    signed = weight * modes.shape_amplitude  # w_n
    main = (group > 0) & (k < 2 * mb)
    b_q = np.zeros((2, mb))
    # sin(k theta) = s sin(j theta + q phi): s = +1, q = 0 for k < M; s = -1, q = -1 above
    np.add.at(b_q[0], group[main & (k < mb)], signed[main & (k < mb)])
    np.add.at(b_q[1], group[main & (k > mb)], -signed[main & (k > mb)])
    tau = sqrt_tau**2
    cols = [k_value]
    slopes = [k_slope]
    for qa, qb in ((0, 0), (0, 1), (1, 1)):
        t = tau * b_q[qa] * b_q[qb]
        re_v, re_s = _cosine_table(t, length, m)
        im_v, im_s = _sine_table(t, length, m)
        cols += [re_v, im_v]
        slopes += [re_s, im_s]
    table = np.ascontiguousarray(np.column_stack(cols + slopes))
    extra_groups = np.unique(group[(group > 0) & (k > 2 * mb)])
    if len(extra_groups) == 0:
        return (table, 2.0 * math.pi * mb / length, *_no_extra())
    slot_of = {int(j): i for i, j in enumerate(extra_groups)}
    members = np.flatnonzero(np.isin(group, extra_groups))
    return (table, 2.0 * math.pi * mb / length, tau[extra_groups],
            np.array([slot_of[int(group[n])] for n in members], dtype=np.int64),
            k[members].astype(np.int64), (k[members] > 2 * mb).astype(np.int64),
            signed[members].astype(float))


def _fold_runs(group: np.ndarray, weight: np.ndarray):
    """Runs of consecutive modes whose DST index ``j`` steps by +1 or -1 (for the kernel)."""
    starts, lengths, j0s, steps = [], [], [], []
    n = 0
    nk = len(group)
    while n < nk:
        if group[n] == 0:
            n += 1
            continue
        step = 1
        if n + 1 < nk and group[n + 1] == group[n] - 1 and group[n + 1] > 0:
            step = -1
        m = n + 1
        while m < nk and group[m] > 0 and group[m] == group[m - 1] + step:
            m += 1
        starts.append(n)
        lengths.append(m - n)
        j0s.append(group[n] - 1)
        steps.append(step)
        n = m
    as_int = lambda v: np.asarray(v, dtype=np.int64)  # noqa: E731
    return as_int(starts), as_int(lengths), as_int(j0s), as_int(steps), np.asarray(weight, float)


def _rows(cols: np.ndarray):
    """Columns (n, r) as contiguous rows (r, n) with the span ``[lo, hi)`` of their nonzeros."""
    rows = np.ascontiguousarray(cols.T)
    lo = np.zeros(rows.shape[0], dtype=np.int64)
    hi = np.zeros(rows.shape[0], dtype=np.int64)
    for i, row in enumerate(rows):
        nz = np.flatnonzero(row)
        if len(nz):
            lo[i], hi[i] = nz[0], nz[-1] + 1
    return rows, lo, hi


def solve(op: TrackOperator, x: np.ndarray) -> np.ndarray:
    """``S^-1 x`` for a physical track vector (modes, sleepers, ballast masses).

    Parameters
    ----------
    op : TrackOperator
    x : ndarray, shape (n,)

    Returns
    -------
    ndarray, shape (n,)
    """
    from railviz.solver import kernel

    return transform(op, kernel.solve_stored(op, transform(op, x)))
