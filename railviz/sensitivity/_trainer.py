"""The trainer of the ANN analysis: many small networks trained together by a numba kernel.

All networks of an analysis are packed into padded arrays (at most ``max(n_inputs, 9)`` units
per layer, four weight layers) and trained by one compiled numba kernel per batch of networks;
the batches run on a thread pool (the kernel releases the GIL), the most expensive first. Inside
a network the training cases sit in the SIMD lanes (padded to a multiple of 8 with zero-weight
cases), so the tiny matrix products vectorise; for layers at most 9 units wide the sums over
units are written out, so that their terms stay in registers.

The forward and backward passes run in float32 by default (eight cases per AVX2 instruction
instead of four): the data are normalised to [0, 1], the weights are of order one, and a sum of
58 products carries a relative error of about 1e-7, far below what the admissibility ranges
resolve. The weights and their momentum stay float64, so that small late updates are not lost to
rounding; with ``precision="float64"`` the trainer reproduces scikit-learn to round-off. The
sigmoid uses a polynomial exponential with the power of two built from the exponent bits
(absolute error < 2e-7 in float32, < 3e-15 in float64), because numba's ``math.exp`` is not
vectorised on this platform (no SVML). The networks are independent, so results do not depend
on the number of threads or the batch layout. Reductions are reassociated for SIMD
(``fastmath`` without finite-math assumptions), so the last bits may differ between CPU types;
on one machine the same seed gives identical tables.

One iteration is one full-batch epoch: the gradient of ``0.5 * mean((p - y)^2)`` over the
training cases, then one classical momentum step ``v <- mu v - lr g``, ``w <- w + v``
(scikit-learn's ``MLPRegressor`` with ``solver="sgd"``, ``nesterovs_momentum=False``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass

import numba as nb
import numpy as np
from llvmlite import ir as llvm_ir
from numba.extending import intrinsic, overload

from railviz._validation import check_integer

__all__ = ["MLP", "glorot_init", "train_mlps", "MAX_ITERATIONS", "MAX_NETWORKS", "PRECISIONS"]

#: Most iterations (epochs) per network: five times the paper's 200 000. Beyond that one
#: ensemble of 60 networks takes hours on a small machine, and the networks have long converged.
MAX_ITERATIONS = 1_000_000
#: Most networks per output: the ensemble statistics settle with a few hundred networks, and
#: 1000 networks of the paper's size take about an hour of CPU per output.
MAX_NETWORKS = 1000
#: Most networks in one call of :func:`train_mlps` (all outputs and calibration cases together).
MAX_NETWORKS_TOTAL = 20_000
#: Arithmetic of the forward and backward passes :func:`train_mlps` offers.
PRECISIONS = ("float32", "float64")
#: Widest hidden layer and most hidden layers the trainer accepts (the paper: 9 and 3).
MAX_HIDDEN_UNITS = 64
MAX_HIDDEN_LAYERS = 5


def _sigmoid_exact(z):
    return 0.5 * (1.0 + np.tanh(0.5 * z))  # = 1 / (1 + exp(-z)), without overflow warnings


@dataclass(frozen=True)
class MLP:
    """A trained fully connected network with logistic hidden units and one output unit.

    ``weights[l]`` has shape ``(fan_in, fan_out)`` and ``biases[l]`` shape ``(fan_out,)``
    (scikit-learn's ``coefs_`` / ``intercepts_`` layout).
    """

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    output_activation: str = "linear"

    @property
    def hidden_layer_sizes(self) -> tuple[int, ...]:
        return tuple(int(w.shape[1]) for w in self.weights[:-1])

    def predict(self, X) -> np.ndarray:
        """Network output for the rows of ``X`` (normalised inputs), shape ``(n,)``."""
        a = np.asarray(X, dtype=float)
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            a = _sigmoid_exact(a @ w + b)
        z = a @ self.weights[-1] + self.biases[-1]
        if self.output_activation == "sigmoid":
            z = _sigmoid_exact(z)
        return z[:, 0]


def glorot_init(layer_units: Sequence[int], rng: np.random.Generator) -> tuple[list, list]:
    """Glorot-uniform initial weights and biases for logistic units (scikit-learn's rule).

    ``layer_units`` = ``[n_inputs, hidden..., 1]``. Draws, per layer, the weight matrix then the
    bias vector from ``U(-b, b)`` with ``b = sqrt(2 / (fan_in + fan_out))``.
    """
    weights, biases = [], []
    for fan_in, fan_out in zip(layer_units[:-1], layer_units[1:]):
        bound = math.sqrt(2.0 / (fan_in + fan_out))
        weights.append(rng.uniform(-bound, bound, (fan_in, fan_out)))
        biases.append(rng.uniform(-bound, bound, fan_out))
    return weights, biases


# numba kernels --------------------------------------------------------------------------------
# No 'nnan'/'ninf': a diverging network must show up as NaN, not be optimised away.
_FASTMATH = {"reassoc", "contract", "nsz", "arcp"}
_JIT = dict(fastmath=_FASTMATH, error_model="numpy", cache=True)
_LOG2E = 1.4426950408889634
_LN2 = 0.6931471805599453
_C3, _C4, _C5, _C6, _C7 = (1.0 / math.factorial(k) for k in range(3, 8))
_C8, _C9, _C10, _C11 = (1.0 / math.factorial(k) for k in range(8, 12))
# the same in float32 (numba types module-level numpy scalars as constants of their type)
_ONE_32, _HALF_32, _CLIP_32, _LOG2E_32 = (np.float32(c) for c in (1.0, 0.5, 40.0, _LOG2E))
_LN2_HI_32, _LN2_LO_32 = np.float32(0.693359375), np.float32(_LN2 - 0.693359375)
_D3, _D4, _D5, _D6, _D7 = (np.float32(1.0 / math.factorial(k)) for k in range(3, 8))


def _bitcast(from_type, to_type, to_llvm):
    """An intrinsic that reinterprets the bits of an integer as a float (vectorises)."""

    @intrinsic
    def bits_as_float(typingctx, x):
        def codegen(context, builder, signature, args):
            return builder.bitcast(args[0], to_llvm)

        return to_type(from_type), codegen

    return bits_as_float


_int64_bits_as_float64 = _bitcast(nb.types.int64, nb.types.float64, llvm_ir.DoubleType())
_int32_bits_as_float32 = _bitcast(nb.types.int32, nb.types.float32, llvm_ir.FloatType())


@nb.njit(inline="always", **_JIT)
def _sigmoid64(z):
    # exp(x), x = -z clipped to [-40, 40] (where the logistic function is 1 - 4e-18 or 4e-18):
    # x = k ln2 + r with |r| <= ln2 / 2, exp(r) by its Taylor polynomial to r^11 (relative
    # error < 7e-15), 2^k from the exponent bits. Absolute error of the result < 3e-15.
    x = min(max(-z, -40.0), 40.0)
    k = math.floor(x * _LOG2E + 0.5)
    r = x - k * _LN2
    p = 1.0 + r * (1.0 + r * (0.5 + r * (_C3 + r * (_C4 + r * (_C5 + r * (_C6 + r * (
        _C7 + r * (_C8 + r * (_C9 + r * (_C10 + r * _C11))))))))))
    e = p * _int64_bits_as_float64((np.int64(k) + 1023) << 52)
    return 1.0 / (1.0 + e)


@nb.njit(inline="always", **_JIT)
def _sigmoid32(z):
    # As _sigmoid64 in float32 arithmetic: ln2 split in two so that k ln2 is exact, Taylor
    # polynomial to r^7 (relative error < 2e-8). Absolute error of the result < 2e-7.
    x = min(max(-z, -_CLIP_32), _CLIP_32)
    k = np.floor(x * _LOG2E_32 + _HALF_32)
    r = (x - k * _LN2_HI_32) - k * _LN2_LO_32
    p = _ONE_32 + r * (_ONE_32 + r * (_HALF_32 + r * (_D3 + r * (_D4 + r * (_D5 + r * (
        _D6 + r * _D7))))))
    e = p * _int32_bits_as_float32((np.int32(k) + np.int32(127)) << np.int32(23))
    return _ONE_32 / (_ONE_32 + e)


def _logistic(z):
    """Logistic function ``1 / (1 + exp(-z))`` [-] in the precision of ``z``.

    Plain numpy here (the tanh form, which cannot overflow); in compiled code the overload
    below picks the fast float32 or float64 kernel for the type of ``z``.
    """
    z = np.asarray(z)
    half = z.dtype.type(0.5)
    return half * (1 + np.tanh(half * z))


@overload(_logistic)
def _logistic_of(z):
    if z == nb.types.float32:
        return lambda z: _sigmoid32(z)
    return lambda z: _sigmoid64(z)


# The passes below work on one network. Layout: A, D (max_l + 1, max_w, S) activations and
# deltas (row l = units of layer l, training cases in the last axis, the SIMD lanes); Wc
# (max_l, max_w, max_w) and Bc (max_l, max_w) the weights in the arithmetic's precision; GW,
# GB their gradients. Units beyond a layer's width hold zeros throughout.

@nb.njit(inline="always", **_JIT)
def _forward_any(A, Wc, Bc, l, nin, nout):
    """Net input of the units of layer l + 1, any width."""
    for j in range(nout):
        bj = Bc[l, j]
        for s in range(A.shape[2]):
            A[l + 1, j, s] = bj
        for i in range(nin):
            w = Wc[l, i, j]
            for s in range(A.shape[2]):
                A[l + 1, j, s] += w * A[l, i, s]


@nb.njit(inline="always", **_JIT)
def _forward_w9(A, Wc, Bc, l, nout):
    """As :func:`_forward_any` for a fan-in of at most 9 units, the sum written out (the nine
    weights stay in registers; padding units add zeros)."""
    for j in range(nout):
        bj = Bc[l, j]
        w0, w1, w2, w3, w4, w5, w6, w7, w8 = (Wc[l, 0, j], Wc[l, 1, j], Wc[l, 2, j], Wc[l, 3, j],
                                              Wc[l, 4, j], Wc[l, 5, j], Wc[l, 6, j], Wc[l, 7, j],
                                              Wc[l, 8, j])
        for s in range(A.shape[2]):
            A[l + 1, j, s] = (bj + w0 * A[l, 0, s] + w1 * A[l, 1, s] + w2 * A[l, 2, s]
                              + w3 * A[l, 3, s] + w4 * A[l, 4, s] + w5 * A[l, 5, s]
                              + w6 * A[l, 6, s] + w7 * A[l, 7, s] + w8 * A[l, 8, s])


@nb.njit(inline="always", **_JIT)
def _squash(A, l, nout):
    """Logistic activation of the units of layer l, in place."""
    for j in range(nout):
        for s in range(A.shape[2]):
            A[l, j, s] = _logistic(A[l, j, s])


@nb.njit(inline="always", **_JIT)
def _output_delta(A, D, y, m, L, sigmoid_output):
    """Delta of the output unit for the loss ``0.5 * sum_s m_s (p_s - y_s)^2``, m_s = 1/n_train."""
    for s in range(A.shape[2]):
        p = A[L, 0, s]
        d = (p - y[s]) * m[s]
        if sigmoid_output:
            d *= p - p * p
        D[L, 0, s] = d


@nb.njit(inline="always", **_JIT)
def _bias_gradient(D, GB, l, nout, zero):
    for j in range(nout):
        g = zero
        for s in range(D.shape[2]):
            g += D[l + 1, j, s]
        GB[l, j] = g


@nb.njit(inline="always", **_JIT)
def _backward_any(A, D, Wc, GW, l, nin, nout, zero):
    """Weight gradients of layer l and, for l > 0, the deltas of its units; any width."""
    if l > 0:
        for i in range(nin):
            for s in range(A.shape[2]):
                D[l, i, s] = zero
    for j in range(nout):
        for i in range(nin):
            g = zero
            for s in range(A.shape[2]):
                g += A[l, i, s] * D[l + 1, j, s]
            GW[l, i, j] = g
            if l > 0:
                w = Wc[l, i, j]
                for s in range(A.shape[2]):
                    D[l, i, s] += w * D[l + 1, j, s]
    if l > 0:
        for i in range(nin):
            for s in range(A.shape[2]):
                a = A[l, i, s]
                D[l, i, s] *= a - a * a


@nb.njit(inline="always", **_JIT)
def _backward_w9(A, D, Wc, GW, l, nin, zero):
    """As :func:`_backward_any` for a fan-out of at most 9 units, the sums written out: nine
    gradient accumulators in registers over the cases, then the deltas."""
    for i in range(nin):
        g0 = g1 = g2 = g3 = g4 = g5 = g6 = g7 = g8 = zero
        for s in range(A.shape[2]):
            a = A[l, i, s]
            g0 += a * D[l + 1, 0, s]
            g1 += a * D[l + 1, 1, s]
            g2 += a * D[l + 1, 2, s]
            g3 += a * D[l + 1, 3, s]
            g4 += a * D[l + 1, 4, s]
            g5 += a * D[l + 1, 5, s]
            g6 += a * D[l + 1, 6, s]
            g7 += a * D[l + 1, 7, s]
            g8 += a * D[l + 1, 8, s]
        GW[l, i, 0], GW[l, i, 1], GW[l, i, 2], GW[l, i, 3], GW[l, i, 4] = g0, g1, g2, g3, g4
        GW[l, i, 5], GW[l, i, 6], GW[l, i, 7], GW[l, i, 8] = g5, g6, g7, g8
    if l == 0:
        return
    for i in range(nin):
        w0, w1, w2, w3, w4, w5, w6, w7, w8 = (Wc[l, i, 0], Wc[l, i, 1], Wc[l, i, 2], Wc[l, i, 3],
                                              Wc[l, i, 4], Wc[l, i, 5], Wc[l, i, 6], Wc[l, i, 7],
                                              Wc[l, i, 8])
        for s in range(A.shape[2]):
            a = A[l, i, s]
            D[l, i, s] = (w0 * D[l + 1, 0, s] + w1 * D[l + 1, 1, s] + w2 * D[l + 1, 2, s]
                          + w3 * D[l + 1, 3, s] + w4 * D[l + 1, 4, s] + w5 * D[l + 1, 5, s]
                          + w6 * D[l + 1, 6, s] + w7 * D[l + 1, 7, s]
                          + w8 * D[l + 1, 8, s]) * (a - a * a)


@nb.njit(inline="always", **_JIT)
def _momentum_step(W, B, work, sizes, n_layers, lr, momentum):
    """Classical momentum on the float64 weights, ``v <- mu v - lr g``, ``w <- w + v``; the copies
    the passes use (Wc, Bc, in the arithmetic's precision) follow."""
    _, _, Wc, Bc, GW, GB, VW, VB = work
    for l in range(n_layers):
        for i in range(sizes[l]):
            for j in range(sizes[l + 1]):
                v = momentum * VW[l, i, j] - lr * GW[l, i, j]
                VW[l, i, j] = v
                W[l, i, j] += v
                Wc[l, i, j] = W[l, i, j]
        for j in range(sizes[l + 1]):
            v = momentum * VB[l, j] - lr * GB[l, j]
            VB[l, j] = v
            B[l, j] += v
            Bc[l, j] = B[l, j]


@nb.njit(nogil=True, **_JIT)
def _train_one(X, y, m, sizes, n_layers, W, B, lr, momentum, iterations, sigmoid_output, work):
    """Full-batch gradient descent with classical momentum on one network, in place.

    X (max_w, S) transposed training inputs, y, m (S) targets and case weights (0 for padding),
    in the arithmetic's precision; W, B the float64 weights; ``work`` = (A, D, Wc, Bc, GW, GB,
    VW, VB). Padded arrays 9 units wide select the written-out passes.
    """
    A, D, Wc, Bc, GW, GB, VW, VB = work
    unrolled = A.shape[1] == 9
    zero = np.zeros(1, A.dtype)[0]  # the arithmetic's zero, so that no sum is promoted
    A[:] = zero
    D[:] = zero
    VW[:] = 0.0
    VB[:] = 0.0
    Wc[:] = W
    Bc[:] = B
    A[0, : sizes[0]] = X[: sizes[0]]
    L = n_layers
    for _ in range(iterations):
        for l in range(L):
            if unrolled:
                _forward_w9(A, Wc, Bc, l, sizes[l + 1])
            else:
                _forward_any(A, Wc, Bc, l, sizes[l], sizes[l + 1])
            if l < L - 1 or sigmoid_output:
                _squash(A, l + 1, sizes[l + 1])
        _output_delta(A, D, y, m, L, sigmoid_output)
        for l in range(L - 1, -1, -1):
            _bias_gradient(D, GB, l, sizes[l + 1], zero)
            if unrolled and sizes[l + 1] > 1:
                _backward_w9(A, D, Wc, GW, l, sizes[l], zero)
            else:
                _backward_any(A, D, Wc, GW, l, sizes[l], sizes[l + 1], zero)
        _momentum_step(W, B, work, sizes, L, lr, momentum)


@nb.njit(nogil=True, cache=True)
def _train_batch(X, Y, M, sizes, n_layers, W, B, lr, iterations, momentum, sigmoid_output):
    """Train the networks of one batch in place.

    X (n_b, max_w, S) transposed training inputs; Y, M (n_b, S) targets and case weights (0 for
    padding), all three in the arithmetic's precision (float32 or float64); sizes (n_b,
    max_l + 1) units per layer (0 beyond the output); n_layers (n_b,) weight layers; W (n_b,
    max_l, max_w, max_w), B (n_b, max_l, max_w) float64; lr, iterations (n_b,).
    ``max_w == 9`` selects the written-out passes.
    """
    n_b, max_w, S = X.shape
    max_l = W.shape[1]
    work = (np.zeros((max_l + 1, max_w, S), X.dtype), np.zeros((max_l + 1, max_w, S), X.dtype),
            np.zeros((max_l, max_w, max_w), X.dtype), np.zeros((max_l, max_w), X.dtype),
            np.zeros((max_l, max_w, max_w), X.dtype), np.zeros((max_l, max_w), X.dtype),
            np.zeros((max_l, max_w, max_w)), np.zeros((max_l, max_w)))
    for k in range(n_b):
        _train_one(X[k], Y[k], M[k], sizes[k], n_layers[k], W[k], B[k], lr[k], momentum,
                   iterations[k], sigmoid_output, work)


def _default_threads() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def train_mlps(
    X,
    y,
    hidden_layer_sizes: Sequence[Sequence[int]],
    learning_rates,
    iterations,
    *,
    momentum: float = 0.8,
    output_activation: str = "linear",
    train_indices: Sequence[np.ndarray] | None = None,
    initial: Sequence[MLP] | None = None,
    seed: int | np.random.Generator | None = 0,
    n_threads: int | None = None,
    batch_size: int = 4,
    progress=None,
    kernel: str = "auto",
    precision: str = "float32",
) -> list[MLP]:
    """Train many small networks together by full-batch gradient descent with momentum.

    Parameters
    ----------
    X : array_like, shape (n_cases, n_inputs)
        Inputs (already normalised).
    y : array_like, shape (n_cases,) or (n_networks, n_cases)
        Targets, shared or one row per network.
    hidden_layer_sizes : sequence of sequence of int
        One tuple of hidden-layer widths per network (e.g. ``[(7,), (5, 9)]``).
    learning_rates, iterations : float / int or sequences
        Per network (scalars are broadcast). One iteration = one full-batch epoch.
    momentum : float
        Momentum factor ``mu`` of ``v <- mu v - lr g``.
    output_activation : {"linear", "sigmoid"}
    train_indices : sequence of int arrays, optional
        The training cases of each network (default: all cases).
    initial : sequence of MLP, optional
        Initial weights (default: :func:`glorot_init` drawn from ``seed``, network by network).
    seed : int or Generator
        Used only when ``initial`` is None.
    n_threads : int, optional
        Worker threads (default: the CPUs available to this process).
    batch_size : int
        Networks per kernel call (load balancing and progress granularity; no effect on results).
    progress : callable, optional
        Called with the number of networks just finished.
    kernel : {"auto", "generic"}
        ``"auto"`` uses the unrolled kernel when no layer is wider than 9 units (inputs
        included); ``"generic"`` forces the general one (for testing).
    precision : {"float32", "float64"}
        Arithmetic of the forward and backward passes (activations, deltas, gradients). The
        weights and their momentum are float64 in both, so that small late updates are not
        lost to rounding. ``"float32"`` (the default) is about twice as fast: eight training
        cases per SIMD instruction instead of four. ``"float64"`` reproduces scikit-learn to
        round-off (see Notes).

    Returns
    -------
    list of MLP
        The trained networks, in input order.

    Notes
    -----
    The loss is ``0.5 * mean((p - y)^2)`` over the training cases, as in scikit-learn's
    ``MLPRegressor``; with ``output_activation="linear"`` and the same initial weights the result
    equals ``MLPRegressor(solver="sgd", momentum=mu, nesterovs_momentum=False,
    batch_size=n_train, activation="logistic", alpha=0, learning_rate_init=lr, shuffle=False)``
    trained for the same number of epochs, to round-off with ``precision="float64"``. With
    ``"float32"`` the gradients carry relative errors of about 1e-7, and on the paper's problem
    size the trained predictions stay within about 1e-7 of the float64 ones over tens of
    thousands of epochs (gradient descent contracts to the same valley); the errors and
    contributions of a whole ensemble agree statistically (``docs/sensitivity.md``).
    """
    X, Y, sizes_list, lrs, its = _check_training_input(
        X, y, hidden_layer_sizes, learning_rates, iterations, output_activation, kernel)
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {list(PRECISIONS)}, got {precision!r}")
    n_net = len(sizes_list)
    if n_net == 0:
        return []
    n_cases, n_in = X.shape
    if train_indices is None:
        train_indices = [np.arange(n_cases)] * n_net
    if len(train_indices) != n_net:
        raise ValueError("train_indices must hold one index array per network")
    if initial is None:
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        initial = []
        for hs in sizes_list:
            w, b = glorot_init([n_in, *hs, 1], rng)
            initial.append(MLP(tuple(w), tuple(b), output_activation))
    if len(initial) != n_net:
        raise ValueError("initial must hold one network per entry of hidden_layer_sizes")
    packed = _pack(X, Y, sizes_list, train_indices, initial, generic=kernel == "generic",
                   dtype=np.dtype(precision))
    Wp, Bp = packed["W"], packed["B"]

    # cost ~ iterations x (weights + units); longest batches first for good load balance
    cost = its * np.array([sum(a * b for a, b in zip([n_in, *hs], [*hs, 1])) + sum(hs)
                           for hs in sizes_list])
    order = np.argsort(-cost, kind="stable")
    batch_size = check_integer("batch_size", batch_size, 1)
    batches = [order[i : i + batch_size] for i in range(0, n_net, batch_size)]
    sig = output_activation == "sigmoid"
    mom = float(momentum)

    def run(idx):
        Wb = Wp[idx].copy()
        Bb = Bp[idx].copy()
        _train_batch(packed["X"][idx], packed["Y"][idx], packed["M"][idx], packed["sizes"][idx],
                     packed["n_layers"][idx], Wb, Bb, lrs[idx], its[idx], mom, sig)
        return idx, Wb, Bb

    n_threads = _default_threads() if n_threads is None else check_integer("n_threads", n_threads, 1)
    if n_threads == 1 or len(batches) == 1:
        for idx in batches:
            idx, Wb, Bb = run(idx)
            Wp[idx], Bp[idx] = Wb, Bb
            if progress is not None:
                progress(len(idx))
    else:
        with ThreadPoolExecutor(max_workers=n_threads) as pool:
            futures = [pool.submit(run, idx) for idx in batches]
            for fut in as_completed(futures):
                idx, Wb, Bb = fut.result()
                Wp[idx], Bp[idx] = Wb, Bb
                if progress is not None:
                    progress(len(idx))

    out = []
    for k, hs in enumerate(sizes_list):
        units = [n_in, *hs, 1]
        w = tuple(Wp[k, l, : a, : b].copy() for l, (a, b) in enumerate(zip(units[:-1], units[1:])))
        b = tuple(Bp[k, l, :bb].copy() for l, bb in enumerate(units[1:]))
        out.append(MLP(w, b, output_activation))
    return out


def _check_training_input(X, y, hidden_layer_sizes, learning_rates, iterations,
                          output_activation, kernel):
    """Validated arrays for :func:`train_mlps`; raises ValueError naming the bad argument."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise ValueError(f"X must be 2-D (n_cases, n_inputs), got shape {X.shape}")
    n_cases = X.shape[0]
    sizes_list = [tuple(int(h) for h in hs) for hs in hidden_layer_sizes]
    n_net = len(sizes_list)
    if n_net > MAX_NETWORKS_TOTAL:
        raise ValueError(f"train_mlps can train at most {MAX_NETWORKS_TOTAL} networks at once "
                         f"(memory and hours of CPU), got {n_net}")
    for hs in sizes_list:
        if any(h < 1 or h > MAX_HIDDEN_UNITS for h in hs) or len(hs) > MAX_HIDDEN_LAYERS:
            raise ValueError(f"hidden layer widths must be in [1, {MAX_HIDDEN_UNITS}] with at most "
                             f"{MAX_HIDDEN_LAYERS} hidden layers, got {hs}")
    Y = np.asarray(y, dtype=float)
    if Y.ndim == 1 and Y.shape[0] == n_cases:
        Y = np.broadcast_to(Y, (n_net, n_cases))
    if Y.shape != (n_net, n_cases):
        raise ValueError(f"y must have shape ({n_cases},) or ({n_net}, {n_cases}), got {Y.shape}")
    lrs = np.broadcast_to(np.asarray(learning_rates, dtype=float), (n_net,)).copy()
    its = np.broadcast_to(np.asarray(iterations, dtype=np.int64), (n_net,)).copy()
    if np.any(lrs <= 0) or not np.all(np.isfinite(lrs)):
        raise ValueError("learning rates must be finite and > 0")
    if np.any(its < 0) or np.any(its > MAX_ITERATIONS):
        raise ValueError(f"iterations must be in [0, {MAX_ITERATIONS}] (beyond, one ensemble "
                         f"takes hours), got {int(its.min())}-{int(its.max())}")
    if output_activation not in ("linear", "sigmoid"):
        raise ValueError(f"output_activation must be 'linear' or 'sigmoid', got {output_activation!r}")
    if kernel not in ("auto", "generic"):
        raise ValueError(f"kernel must be 'auto' or 'generic', got {kernel!r}")
    return X, Y, sizes_list, lrs, its


def _pack(X, Y, sizes_list, train_indices, initial, *, generic: bool, dtype) -> dict:
    """Padded arrays of all networks (see :func:`_train_batch` for the layout)."""
    n_cases, n_in = X.shape
    n_net = len(sizes_list)
    max_l = max(len(hs) for hs in sizes_list) + 1
    max_w = max([n_in] + [max(hs) for hs in sizes_list if hs] + [1])
    if max_w <= 9 and not generic:
        max_w = 9  # the unrolled kernel (padding units hold zeros)
    n_train_max = max(len(ix) for ix in train_indices)
    S = max(8, -(-n_train_max // 8) * 8)  # whole AVX2 vectors of 8 floats: 58 cases -> 64
    p = dict(X=np.zeros((n_net, max_w, S), dtype), Y=np.zeros((n_net, S), dtype),
             M=np.zeros((n_net, S), dtype),
             sizes=np.zeros((n_net, max_l + 1), dtype=np.int64),
             n_layers=np.zeros(n_net, dtype=np.int64),
             W=np.zeros((n_net, max_l, max_w, max_w)), B=np.zeros((n_net, max_l, max_w)))
    for k, (hs, ix, net) in enumerate(zip(sizes_list, train_indices, initial)):
        ix = np.asarray(ix, dtype=int)
        units = [n_in, *hs, 1]
        if len(net.weights) != len(units) - 1 or any(
            w.shape != (a, b) for w, a, b in zip(net.weights, units[:-1], units[1:])
        ):
            raise ValueError(f"initial network {k} does not match hidden_layer_sizes {hs}")
        p["X"][k, :n_in, : ix.size] = X[ix].T
        p["Y"][k, : ix.size] = Y[k, ix]
        p["M"][k, : ix.size] = 1.0 / ix.size
        p["sizes"][k, : len(units)] = units
        p["n_layers"][k] = len(units) - 1
        for l, (w, b) in enumerate(zip(net.weights, net.biases)):
            p["W"][k, l, : w.shape[0], : w.shape[1]] = w
            p["B"][k, l, : b.shape[0]] = b
    return p
