"""Accuracy of the LWPR estimator on the reference problems (fixed seeds)."""

import numpy as np
import pytest

from mpteleop.lwpr import LWPR
from mpteleop.lwpr.datasets import cross_problem as cross_data


def nmse(pred, target):
    return float(np.mean((pred - target) ** 2) / np.var(target))


def train_epochs(model, rng, X, y, epochs):
    for _ in range(epochs):
        p = rng.permutation(len(X))
        model.partial_fit(X[p], y[p])
    return model


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cross_function_reference_accuracy(seed):
    rng, X, y, G, yt = cross_data(seed)
    model = train_epochs(LWPR(init_D=50.0, init_alpha=250.0), rng, X, y, 20)
    err = nmse(model.predict(G), yt)
    assert err <= 0.06, err
    assert 20 <= model.n_rfs <= 60, model.n_rfs


def test_cross_function_improves_with_epochs():
    rng, X, y, G, yt = cross_data(3)
    model = LWPR(init_D=50.0, init_alpha=250.0)
    errs = [nmse(train_epochs(model, rng, X, y, 1).predict(G), yt)]
    train_epochs(model, rng, X, y, 19)
    errs.append(nmse(model.predict(G), yt))
    assert errs[1] < 0.5 * errs[0]


def test_cross_both_prune_policies():
    """With w_prune = 0.4 neighbouring fields overlap enough to be pruned: both policies
    prune, they prune different fields, and both still fit the cross function."""
    fits = {}
    for prune in ("wider", "narrower"):
        rng, X, y, G, yt = cross_data(4)
        fits[prune] = train_epochs(
            LWPR(init_D=50.0, init_alpha=250.0, prune=prune, w_prune=0.4), rng, X, y, 10
        )
        assert sum(fits[prune].n_pruned_) > 10
        assert nmse(fits[prune].predict(G), yt) < 0.15
    assert sum(fits["wider"].n_pruned_) != sum(fits["narrower"].n_pruned_)


@pytest.mark.parametrize("kernel", ["gaussian", "bisquare"])
def test_1d_sine(kernel):
    rng = np.random.default_rng(10)
    X = rng.uniform(-1, 1, size=(400, 1))
    y = np.sin(3 * X[:, 0]) + rng.normal(0, 0.05, 400)
    model = train_epochs(LWPR(init_D=20.0, init_alpha=100.0, kernel=kernel), rng, X, y, 15)
    g = np.linspace(-0.9, 0.9, 101)[:, None]
    assert nmse(model.predict(g), np.sin(3 * g[:, 0])) < 0.02


def smooth3(X):
    return np.sin(2 * X[:, 0]) * np.cos(1.5 * X[:, 1]) + 0.5 * X[:, 2] ** 2


@pytest.mark.parametrize(
    "diag_only,meta", [(True, False), (False, False), (True, True), (False, True)]
)
def test_3d_smooth(diag_only, meta):
    rng = np.random.default_rng(11)
    X = rng.uniform(-1, 1, size=(1500, 3))
    y = smooth3(X) + rng.normal(0, 0.05, 1500)
    model = LWPR(init_D=4.0, init_alpha=100.0, diag_only=diag_only, meta=meta, w_gen=0.2)
    train_epochs(model, rng, X, y, 6)
    T = rng.uniform(-0.8, 0.8, size=(500, 3))
    err = nmse(model.predict(T), smooth3(T))
    assert err < 0.1, err
    D = model.metrics_
    assert np.all(np.isfinite(D))
    if diag_only:
        off = D[:, ~np.eye(3, dtype=bool)]
        assert np.all(off == 0)
    else:
        assert np.any(np.abs(D[:, ~np.eye(3, dtype=bool)]) > 0)
        assert np.all(np.linalg.eigvalsh(D) > -1e-9)


def test_full_metric_and_meta_on_cross():
    rng, X, y, G, yt = cross_data(5)
    model = train_epochs(
        LWPR(init_D=50.0, init_alpha=250.0, diag_only=False, meta=True, meta_rate=100.0),
        rng,
        X,
        y,
        10,
    )
    assert nmse(model.predict(G), yt) < 0.12
    alpha = model.rf_info()["alpha"]
    assert np.all(np.isfinite(alpha)) and np.any(alpha != 250.0)  # rates were adapted


def test_multi_output_matches_independent_models():
    rng, X, y, G, yt = cross_data(6)
    Y = np.column_stack([y, 2.0 * np.sin(2 * X[:, 0]) + 1.0])
    multi = LWPR(init_D=50.0, init_alpha=250.0, norm_out=[1.0, 2.0])
    a = LWPR(init_D=50.0, init_alpha=250.0)
    b = LWPR(init_D=50.0, init_alpha=250.0, norm_out=2.0)
    for _ in range(5):
        p = rng.permutation(500)
        multi.partial_fit(X[p], Y[p])
        a.partial_fit(X[p], Y[p, 0])
        b.partial_fit(X[p], Y[p, 1])
    P = multi.predict(G)
    assert P.shape == (len(G), 2)
    np.testing.assert_array_equal(P[:, 0], a.predict(G))
    np.testing.assert_array_equal(P[:, 1], b.predict(G))
    assert multi.n_rfs_per_output == (a.n_rfs, b.n_rfs)
    assert nmse(P[:, 1], 2.0 * np.sin(2 * G[:, 0]) + 1.0) < 0.05


def test_linear_function_one_field_adds_projections():
    # one wide field, no metric learning: incremental PLS converges to the linear map and
    # adds the third projection once the residual error ratio is below add_threshold
    rng = np.random.default_rng(12)
    X = rng.uniform(-1, 1, size=(3000, 3))
    beta = np.array([0.5, -2.0, 0.25])
    y = 1.0 + X @ beta
    model = LWPR(
        init_D=1e-3,
        update_D=False,
        add_threshold=0.99,
        init_lambda=0.999,
        final_lambda=0.999,
        tau_lambda=1.0,
    )
    T = rng.uniform(-1, 1, size=(50, 3))
    errs = []
    for _ in range(5):
        model.partial_fit(X, y)
        errs.append(np.abs(model.predict(T) - 1.0 - T @ beta).max())
    assert model.n_rfs == 1
    assert model.rf_info()["n_reg"][0] == 3
    assert errs[-1] < 0.6 * errs[0] and errs[-1] < 0.01
    _, J = model.predict_jacobian(T)
    np.testing.assert_allclose(J, np.broadcast_to(beta, J.shape), atol=0.05)
