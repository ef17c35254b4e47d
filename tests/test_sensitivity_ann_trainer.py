"""The trainer of the ANN analysis against scikit-learn and a plain numpy reference.

With ``precision="float64"`` the trainer reproduces scikit-learn's ``MLPRegressor`` to round-off.
The default ``"float32"`` arithmetic must give the float64 gradients to float32 precision and
train networks whose predictions follow the float64 reference closely.
"""

import warnings

import numba as nb
import numpy as np
import pytest
from numpy.testing import assert_allclose

from railviz.sensitivity import MAX_ITERATIONS, MLP, train_mlps
from railviz.sensitivity._trainer import _logistic
from railviz.testing import glorot_init


def _sklearn_reference(X, y, hidden, lr, iterations, weights, biases):
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPRegressor

    reg = MLPRegressor(hidden_layer_sizes=hidden, activation="logistic", solver="sgd", alpha=0.0,
                       batch_size=len(X), learning_rate="constant", learning_rate_init=lr,
                       momentum=0.8, nesterovs_momentum=False, shuffle=False, max_iter=1,
                       tol=0.0, n_iter_no_change=10**9, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        reg.fit(X, y)  # allocates everything; then start again from our initial weights
        reg.coefs_ = [w.copy() for w in weights]
        reg.intercepts_ = [b.copy() for b in biases]
        reg.set_params(warm_start=True, max_iter=iterations)
        reg.fit(X, y)
    assert reg.n_iter_ == iterations
    return reg


def _sigmoid(z):
    return 1.0 / (1.0 + np.exp(-z))


def _numpy_gradient(X, y, W, B, sigmoid_output=False):
    """Gradient of 0.5 * mean((p - y)^2) by textbook back-propagation, float64."""
    acts = [X]
    for layer, (w, b) in enumerate(zip(W, B)):
        z = acts[-1] @ w + b
        acts.append(_sigmoid(z) if layer < len(W) - 1 or sigmoid_output else z)
    p = acts[-1]
    delta = (p - y[:, None]) / len(X)
    if sigmoid_output:
        delta = delta * p * (1 - p)
    gw, gb = [None] * len(W), [None] * len(W)
    for layer in range(len(W) - 1, -1, -1):
        gw[layer] = acts[layer].T @ delta
        gb[layer] = delta.sum(axis=0)
        if layer > 0:
            a = acts[layer]
            delta = (delta @ W[layer].T) * a * (1 - a)
    return gw, gb


def _numpy_gd(X, y, weights, biases, lr, mom, iterations, sigmoid_output=False):
    """Plain full-batch gradient descent with classical momentum (reference), float64."""
    W = [w.copy() for w in weights]
    B = [b.copy() for b in biases]
    VW = [np.zeros_like(w) for w in W]
    VB = [np.zeros_like(b) for b in B]
    for _ in range(iterations):
        gw, gb = _numpy_gradient(X, y, W, B, sigmoid_output)
        for layer in range(len(W)):
            VW[layer] = mom * VW[layer] - lr * gw[layer]
            VB[layer] = mom * VB[layer] - lr * gb[layer]
            W[layer] = W[layer] + VW[layer]
            B[layer] = B[layer] + VB[layer]
    return W, B


def _predict(X, W, B, sigmoid_output=False):
    a = X
    for layer, (w, b) in enumerate(zip(W, B)):
        z = a @ w + b
        a = _sigmoid(z) if layer < len(W) - 1 or sigmoid_output else z
    return a[:, 0]


@pytest.mark.parametrize("kernel", ["auto", "generic"])
@pytest.mark.parametrize("hidden", [(4,), (5, 3), (3, 4, 2), (9, 9)])
def test_trainer_matches_sklearn_mlpregressor(hidden, kernel):
    rng = np.random.default_rng(3)
    X = rng.random((23, 3))
    y = np.sin(3 * X[:, 0]) + X[:, 1] ** 2 - 0.5 * X[:, 2]
    w, b = glorot_init([3, *hidden, 1], np.random.default_rng(1))
    mine = train_mlps(X, y, [hidden], 0.07, 400, initial=[MLP(tuple(w), tuple(b))],
                      kernel=kernel, precision="float64")[0]
    ref = _sklearn_reference(X, y, hidden, 0.07, 400, w, b)
    for a, c in zip(mine.weights, ref.coefs_):
        assert_allclose(a, c, rtol=0, atol=1e-11)
    for a, c in zip(mine.biases, ref.intercepts_):
        assert_allclose(a, c, rtol=0, atol=1e-11)
    assert_allclose(mine.predict(X), ref.predict(X), atol=1e-11)


def test_trainer_wide_layers_use_the_generic_kernel_and_match_sklearn():
    rng = np.random.default_rng(8)
    X = rng.random((17, 11))  # 11 inputs > 9: generic kernel
    y = X[:, 0] - X[:, 5] ** 2
    w, b = glorot_init([11, 12, 1], np.random.default_rng(2))
    mine = train_mlps(X, y, [(12,)], 0.05, 200, initial=[MLP(tuple(w), tuple(b))],
                      precision="float64")[0]
    ref = _sklearn_reference(X, y, (12,), 0.05, 200, w, b)
    assert_allclose(mine.weights[0], ref.coefs_[0], atol=1e-11)


def test_sigmoid_output_unit_matches_a_numpy_reference():
    rng = np.random.default_rng(11)
    X = rng.random((30, 4))
    y = 0.2 + 0.6 * X[:, 0] * X[:, 1]
    w, b = glorot_init([4, 6, 5, 1], np.random.default_rng(4))
    net = train_mlps(X, y, [(6, 5)], 0.5, 300, output_activation="sigmoid",
                     initial=[MLP(tuple(w), tuple(b), "sigmoid")], precision="float64")[0]
    W, B = _numpy_gd(X, y, w, b, 0.5, 0.8, 300, sigmoid_output=True)
    for a, c in zip(net.weights, W):
        assert_allclose(a, c, atol=1e-11)
    assert np.all((net.predict(X) > 0) & (net.predict(X) < 1))


@nb.njit
def _logistic_of_array(z):
    out = np.empty_like(z)
    for i in range(z.size):
        out[i] = _logistic(z[i])
    return out


@pytest.mark.parametrize("dtype, tolerance", [(np.float32, 2e-7), (np.float64, 3e-15)])
def test_fast_sigmoid_is_accurate_to_its_precision(dtype, tolerance):
    # float32 rounds 1 to 6e-8 (half an ulp); the polynomial and the clipping add less
    z = np.concatenate([np.linspace(-60.0, 60.0, 200_001), [-1e30, -88.0, 0.0, 88.0, 1e30]])
    exact = 0.5 * (1.0 + np.tanh(0.5 * z.astype(dtype).astype(float)))
    got = _logistic_of_array(z.astype(dtype))
    assert got.dtype == dtype
    assert np.max(np.abs(got - exact)) < tolerance
    assert np.all((got >= 0) & (got <= 1))
    # the same function called from Python (numpy), in the same precision
    plain = _logistic(z.astype(dtype))
    assert plain.dtype == dtype
    assert np.max(np.abs(plain - exact)) < tolerance


def _paper_sized_problem(hidden, seed=7):
    """58 training cases of 8 inputs in [0, 1], a smooth target, Glorot weights."""
    rng = np.random.default_rng(seed)
    X = rng.random((58, 8))
    y = 0.3 + 0.4 * X[:, 0] ** 2 + 0.2 * X[:, 3] * X[:, 5] - 0.1 * X[:, 6]
    w, b = glorot_init([8, *hidden, 1], np.random.default_rng(seed + 1))
    return X, y, w, b


@pytest.mark.parametrize("hidden", [(5,), (9, 7), (6, 9, 5)])
@pytest.mark.parametrize("precision, tolerance", [("float32", 1e-6), ("float64", 1e-13)])
def test_gradients_match_numpy_float64_backpropagation(hidden, precision, tolerance):
    # one step from rest with lr = 1 and any momentum moves the weights by -g exactly
    X, y, w, b = _paper_sized_problem(hidden)
    net = train_mlps(X, y, [hidden], 1.0, 1, initial=[MLP(tuple(w), tuple(b))],
                     precision=precision)[0]
    gw, gb = _numpy_gradient(X, y, w, b)
    g_ref = np.concatenate([g.ravel() for g in gw + gb])
    g_mine = np.concatenate([(a - c).ravel() for a, c in zip(w + b, net.weights + net.biases)])
    # float32: relative error of a sum of 58 terms of size ~|g|, about 1e-7
    assert np.max(np.abs(g_mine - g_ref)) < tolerance * np.max(np.abs(g_ref))
    assert np.linalg.norm(g_mine - g_ref) < tolerance * np.linalg.norm(g_ref)


@pytest.mark.parametrize("hidden", [(5,), (9, 7), (6, 9, 5)])
def test_float32_training_follows_the_float64_reference(hidden):
    # gradient descent contracts towards the same valley: after 300 epochs (and in practice
    # after 30 000) the float32 predictions stay within about 3e-8 of the float64 ones
    X, y, w, b = _paper_sized_problem(hidden)
    net = train_mlps(X, y, [hidden], 0.1, 300, initial=[MLP(tuple(w), tuple(b))])[0]
    W, B = _numpy_gd(X, y, w, b, 0.1, 0.8, 300)
    ref = _predict(X, W, B)
    start = _predict(X, w, b)
    assert np.max(np.abs(net.predict(X) - ref)) < 1e-6
    assert np.max(np.abs(ref - start)) > 1e-2  # the networks did move
    for a, c in zip(net.weights, W):
        assert_allclose(a, c, rtol=0, atol=1e-5)


def test_training_reduces_the_error_and_is_independent_of_threads_and_batches():
    rng = np.random.default_rng(0)
    X = rng.random((40, 8))
    y = 1.0 + 2.0 * X[:, 0] + 1.5 * X[:, 3] ** 2
    hidden = [(5,), (7, 6), (9, 5, 8), (6,), (8, 8)]
    tr = [np.sort(rng.permutation(40)[:35]) for _ in hidden]
    lrs, its = [0.05, 0.1, 0.02, 0.08, 0.03], [1500, 2000, 3000, 1000, 2500]
    a = train_mlps(X, y, hidden, lrs, its, train_indices=tr, seed=5, n_threads=1, batch_size=1)
    b = train_mlps(X, y, hidden, lrs, its, train_indices=tr, seed=5, n_threads=2, batch_size=3)
    for na, nb_ in zip(a, b):
        for wa, wb in zip(na.weights, nb_.weights):
            np.testing.assert_array_equal(wa, wb)
    init = train_mlps(X, y, hidden, 0.05, 0, train_indices=tr, seed=5)
    for n0, n1, ix in zip(init, a, tr):
        e0 = np.mean((n0.predict(X[ix]) - y[ix]) ** 2)
        e1 = np.mean((n1.predict(X[ix]) - y[ix]) ** 2)
        assert e1 < 0.2 * e0
    assert [n.hidden_layer_sizes for n in a] == hidden  # true shapes, no padding


def test_trainer_bad_input():
    X = np.zeros((5, 2))
    with pytest.raises(ValueError, match="learning rates"):
        train_mlps(X, np.zeros(5), [(3,)], -0.1, 10)
    with pytest.raises(ValueError, match="output_activation"):
        train_mlps(X, np.zeros(5), [(3,)], 0.1, 10, output_activation="tanh")
    with pytest.raises(ValueError, match="y must have shape"):
        train_mlps(X, np.zeros(4), [(3,)], 0.1, 10)
    with pytest.raises(ValueError, match="precision must be one of"):
        train_mlps(X, np.zeros(5), [(3,)], 0.1, 10, precision="float16")
    with pytest.raises(ValueError, match="iterations must be in"):
        train_mlps(X, np.zeros(5), [(3,)], 0.1, MAX_ITERATIONS + 1)
