"""API contracts of mpteleop.lwpr.LWPR: parameters, shapes, batch = sequential, I/O, errors."""

import copy
import pickle

import numpy as np
import pytest

from mpteleop.lwpr import LWPR, NotFittedError, load, save
from mpteleop.lwpr.datasets import cross


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(600, 2))
    y = cross(X) + rng.normal(0, 0.1, size=600)
    return X, y


@pytest.fixture(scope="module")
def trained(data):
    X, y = data
    m = LWPR(init_D=50.0, init_alpha=250.0)
    for _ in range(4):
        m.partial_fit(X, y)
    return m


def state(model):
    """Everything the model has learned, as a dict of arrays (for exact comparisons)."""
    out = {"stats": model._stats.copy()}
    for o, sub in enumerate(model._subs):
        k = sub.nrf
        for name in ("mats", "proj", "pvec", "xvec", "scal", "nreg"):
            out[f"{o}.{name}"] = getattr(sub, name)[:k].copy()
        out[f"{o}.counters"] = sub.counters.copy()
    return out


def assert_same_state(a, b):
    sa, sb = state(a), state(b)
    assert sa.keys() == sb.keys()
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)


# ----------------------------------------------------------------------------- parameters
def test_defaults_match_design_notes():
    p = LWPR().get_params()
    assert p == {
        "init_D": 25.0,
        "init_alpha": 50.0,
        "w_gen": 0.1,
        "w_prune": 1.0,
        "penalty": 1e-6,
        "diag_only": True,
        "update_D": True,
        "meta": False,
        "meta_rate": 250.0,
        "init_lambda": 0.999,
        "tau_lambda": 0.9999,
        "final_lambda": 0.99999,
        "init_S2": 1e-10,
        "add_threshold": 0.5,
        "kernel": "gaussian",
        "norm_in": 1.0,
        "norm_out": 1.0,
        "cutoff": 0.001,
        "max_rfs": None,
        "prune": "wider",
    }


def test_parameters_are_stored_as_given_and_checked_when_set():
    with pytest.raises(ValueError, match="w_gen"):  # refused at once, naming it
        LWPR(w_gen=-5)
    init_D = [50.0, 20.0]
    m = LWPR(init_D=init_D)
    assert m.get_params()["init_D"] is init_D  # stored as given (scikit-learn)
    with pytest.raises(ValueError, match="init_D"):  # a call that raises sets nothing
        m.set_params(w_gen=0.2, init_D="x")
    assert m.w_gen == 0.1 and m.init_D is init_D
    with pytest.raises(ValueError, match="kernel"):
        m.kernel = "box"
    assert m.kernel == "gaussian"
    m.set_params(w_gen=0.2)
    m.partial_fit([0.0, 0.0], 1.0)
    assert m.get_params()["w_gen"] == 0.2
    with pytest.raises(ValueError, match="unknown parameter"):
        m.set_params(nonsense=1)
    assert "w_gen=0.2" in repr(m)


def test_clone_and_get_params_construct_fresh_models(trained):
    c = trained.clone()
    assert c.get_params() == trained.get_params()
    assert c.n_rfs == 0 and not hasattr(c, "n_features_in_")
    d = LWPR(**trained.get_params())
    assert d.get_params() == c.get_params()
    # array parameters are copied, and the clone's own changes are validated again
    arr = LWPR(init_D=np.array([50.0, 20.0])).partial_fit(np.zeros((1, 2)), [0.0])
    twin = arr.clone()
    assert twin.init_D is not arr.init_D
    np.testing.assert_array_equal(twin.init_D, arr.init_D)
    twin.set_params(init_D=[1.0, 2.0, 3.0])  # of another length than d: refused at the fit
    with pytest.raises(ValueError, match="init_D"):
        twin.partial_fit(np.zeros((1, 2)), [0.0])
    arr.partial_fit(np.zeros((1, 2)), [0.0])


def test_copy_shares_validated_parameters_until_its_own_change(data):
    X, y = data
    m = LWPR(init_D=50.0, init_alpha=250.0).partial_fit(X[:50], y[:50])
    c = m.copy()
    assert c._cfg_cache is m._cfg_cache  # no validation on the copy's first call
    c.partial_fit(X[50:], y[50:])
    m.partial_fit(X[50:], y[50:])
    assert_same_state(m, c)
    c.set_params(norm_in=[1.0, 1.0, 1.0])  # the copy's own change is validated again
    with pytest.raises(ValueError, match="norm_in"):
        c.partial_fit(X[:1], y[:1])
    assert "_cfg_cache" in m.__dict__
    m.partial_fit(X[:1], y[:1])


@pytest.mark.parametrize("init_D", [50.0, [50.0, 50.0], 50.0 * np.eye(2)])
def test_init_D_forms_are_equivalent(data, init_D):
    X, y = data
    ref = LWPR(init_D=50.0, init_alpha=250.0).partial_fit(X, y)
    m = LWPR(init_D=init_D, init_alpha=250.0 * np.ones((2, 2))).partial_fit(X, y)
    assert_same_state(ref, m)


def test_full_init_D_matrix_needs_full_metric(data):
    X, y = data
    D0 = np.array([[40.0, 10.0], [10.0, 30.0]])
    with pytest.raises(ValueError, match="diagonal"):
        LWPR(init_D=D0).partial_fit(X, y)
    m = LWPR(init_D=D0, diag_only=False).partial_fit(X[:1], y[:1])
    np.testing.assert_allclose(m.metrics_[0], D0)


#: Parameters refused when set (they do not depend on the data's dimensions).
BAD_WHEN_SET = [
    ({"init_D": -1.0}, "init_D"),
    ({"init_D": np.nan}, "init_D"),
    ({"init_D": [1.0, -2.0]}, "init_D"),
    ({"init_D": np.zeros((2, 3))}, "init_D"),
    ({"init_alpha": 0.0}, "init_alpha"),
    ({"init_alpha": [1.0, 2.0]}, "init_alpha"),
    ({"w_gen": 1.5}, "w_gen"),
    ({"w_prune": 0.0}, "w_prune"),
    ({"penalty": -1e-3}, "penalty"),
    ({"meta_rate": 0.0}, "meta_rate"),
    ({"init_lambda": 1.1}, "init_lambda"),
    ({"tau_lambda": -0.1}, "tau_lambda"),
    ({"final_lambda": 0.0}, "final_lambda"),
    ({"init_S2": 0.0}, "init_S2"),
    ({"add_threshold": 0.0}, "add_threshold"),
    ({"kernel": "cauchy"}, "kernel"),
    ({"norm_in": [1.0, 0.0]}, "norm_in"),
    ({"norm_out": -2.0}, "norm_out"),
    ({"cutoff": 1.0}, "cutoff"),
    ({"max_rfs": 0}, "max_rfs"),
    ({"max_rfs": 2.5}, "max_rfs"),
    ({"max_rfs": 2**63}, "max_rfs"),  # beyond int64: OverflowError at the fit before
    ({"init_D": 10**400}, "init_D"),  # beyond the float range: OverflowError before
    ({"w_prune": 10**400}, "w_prune"),
    ({"prune": "random"}, "prune"),
    ({"diag_only": "yes"}, "diag_only"),
    ({"meta": 1}, "meta"),
    ({"w_gen": True}, "w_gen"),
]
#: Parameters refused at the first fit (they need d or the number of outputs).
BAD_AT_FIT = [
    ({"init_D": [[1.0, 2.0], [2.0, 1.0]], "diag_only": False}, "positive definite"),
    ({"init_D": [[1.0, 0.5], [0.0, 1.0]], "diag_only": False}, "symmetric"),
    ({"init_D": [1.0, 2.0, 3.0]}, "init_D"),
    ({"norm_in": [1.0, 1.0, 1.0]}, "norm_in"),
    ({"norm_out": [1.0, 1.0]}, "norm_out"),
]


@pytest.mark.parametrize("params,match", BAD_WHEN_SET)
def test_invalid_parameters_are_refused_when_set_and_change_nothing(trained, params, match):
    with pytest.raises(ValueError, match=match):
        LWPR(**params)
    m = trained.copy()
    before, params_before = state(m), m.get_params()
    with pytest.raises(ValueError, match=match):
        m.set_params(**params)
    assert m.get_params() == params_before
    after = state(m)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])


@pytest.mark.parametrize("params,match", BAD_AT_FIT)
def test_invalid_parameters_raise_at_fit_and_leave_state_unchanged(trained, data, params, match):
    X, y = data
    m = trained.copy()
    before = state(m)
    m.set_params(**params)
    with pytest.raises(ValueError, match=match):
        m.partial_fit(X[:5], y[:5])
    after = state(m)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])


@pytest.mark.parametrize(
    "X,y,match",
    [
        (np.zeros((3, 3)), np.zeros(3), "features"),
        (np.zeros((3, 2)), np.zeros(4), "numbers of samples"),
        (np.zeros((3, 2)), np.zeros((3, 2)), "outputs"),
        (np.zeros((3, 2, 1)), np.zeros(3), "shape"),
        (np.array([[0.0, np.nan]]), np.zeros(1), "NaN"),
        (np.array([[0.0, np.inf]]), np.zeros(1), "NaN or infinity"),
        (np.zeros((2, 2)), np.array([0.0, np.nan]), "y contains NaN"),
        (np.zeros((2, 2)), np.array([0.0, -np.inf]), "y contains NaN"),
        ([["a", "b"]], [1.0], "numeric"),
        (np.zeros(2), np.zeros((2, 2)), "single sample"),
        (np.array([[0.0, 2e50]]), np.zeros(1), "X / norm_in"),
        (np.zeros((1, 2)), np.array([-2e50]), "y / norm_out"),
    ],
)
def test_bad_training_input_raises_and_leaves_state_unchanged(trained, X, y, match):
    m = trained.copy()
    before = state(m)
    with pytest.raises(ValueError, match=match):
        m.partial_fit(X, y)
    after = state(m)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])


def test_nan_late_in_batch_rejects_whole_batch(trained, data):
    X, y = data
    m = trained.copy()
    before = state(m)
    Xb = X[:50].copy()
    Xb[-1, 0] = np.nan
    with pytest.raises(ValueError):
        m.partial_fit(Xb, y[:50])
    after = state(m)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])


def test_bad_prediction_input(trained):
    with pytest.raises(ValueError, match="features"):
        trained.predict(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="NaN"):
        trained.predict(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="cutoff"):
        trained.predict(np.zeros((2, 2)), cutoff=-0.5)
    with pytest.raises(NotFittedError):
        LWPR().predict(np.zeros((1, 2)))
    with pytest.raises(ValueError):  # NotFittedError is a ValueError
        LWPR().predict_jacobian(np.zeros((1, 2)))


# ------------------------------------------------------------------ batch == sequential
def test_batch_equals_sequence_of_single_updates(data):
    X, y = data
    batch = LWPR(init_D=50.0, init_alpha=250.0).partial_fit(X, y)
    seq = LWPR(init_D=50.0, init_alpha=250.0)
    for xi, yi in zip(X, y, strict=False):
        seq.partial_fit(xi, yi)
    assert_same_state(batch, seq)
    # split batches, including the growth of the receptive-field storage in the middle
    split = LWPR(init_D=50.0, init_alpha=250.0)
    for a, b in [(0, 7), (7, 300), (300, 301), (301, 600)]:
        split.partial_fit(X[a:b], y[a:b])
    assert_same_state(batch, split)
    np.testing.assert_array_equal(batch.predict(X), seq.predict(X))


def test_fit_equals_partial_fit_on_fresh_model(trained, data):
    X, y = data
    m = trained.copy()
    m.fit(X, y)
    ref = LWPR(init_D=50.0, init_alpha=250.0).partial_fit(X, y)
    assert_same_state(m, ref)


def test_readonly_and_strided_inputs(trained, data):
    X, y = data
    Xr = X.copy()
    Xr.flags.writeable = False
    np.testing.assert_array_equal(trained.predict(Xr), trained.predict(X))
    Xf = np.asfortranarray(X)
    np.testing.assert_array_equal(trained.predict(Xf[::2]), trained.predict(X[::2]))
    a = trained.copy().partial_fit(Xr[:30], np.broadcast_to(1.0, (30,)))
    b = trained.copy().partial_fit(X[:30], np.ones(30))
    np.testing.assert_array_equal(a.predict(X[:5]), b.predict(X[:5]))
    assert trained.predict(X[:3], return_conf=1)[1].shape == (3,)


def test_empty_batch_is_a_no_op(trained):
    m = trained.copy()
    m.partial_fit(np.zeros((0, 2)), np.zeros(0))
    assert_same_state(m, trained)


def test_copy_is_independent(trained, data):
    X, y = data
    c = trained.copy()
    c.partial_fit(X[:100], 2 * y[:100])
    assert not np.array_equal(c.predict(X[:20]), trained.predict(X[:20]))
    d = copy.deepcopy(trained)
    assert_same_state(d, trained)
    e = pickle.loads(pickle.dumps(trained))
    assert_same_state(e, trained)


# ----------------------------------------------------------------------------- prediction
def test_prediction_shapes(trained, data):
    X, _ = data
    y = trained.predict(X[:7])
    assert y.shape == (7,)
    y, c, w = trained.predict(X[:7], return_conf=True, return_max_w=True)
    assert y.shape == c.shape == w.shape == (7,)
    assert np.all(c > 0) and np.all((w >= 0) & (w <= 1))
    y1 = trained.predict(X[0])
    assert isinstance(y1, float) and y1 == y[0]
    y1, c1 = trained.predict(X[0], return_conf=True)
    assert c1 == c[0]
    yj, J = trained.predict_jacobian(X[:7])
    assert J.shape == (7, 2)
    np.testing.assert_allclose(yj, y, rtol=1e-12, atol=1e-12)
    yj1, J1 = trained.predict_jacobian(X[0])
    assert J1.shape == (2,)


def test_multi_output_shapes(data):
    X, y = data
    Y = np.column_stack([y, -y, 0.5 * y])
    m = LWPR(init_D=50.0, init_alpha=250.0).partial_fit(X, Y)
    assert m.n_outputs_ == 3 and len(m.n_rfs_per_output) == 3
    assert m.predict(X[:4]).shape == (4, 3)
    y_, c_, w_ = m.predict(X[:4], return_conf=True, return_max_w=True)
    assert c_.shape == w_.shape == (4, 3)
    assert m.predict(X[0]).shape == (3,)
    _, J = m.predict_jacobian(X[:4])
    assert J.shape == (4, 3, 2)
    m.partial_fit(X[0], Y[0])  # a single multi-output sample
    with pytest.raises(ValueError, match="outputs"):
        m.partial_fit(X[0], 1.0)
    # 2-D targets with one column keep the output axis
    m1 = LWPR().partial_fit(X[:50], y[:50, None])
    assert m1.predict(X[:3]).shape == (3, 1)


def test_jacobian_matches_finite_differences(trained, data):
    X, _ = data
    h = 1e-6
    for x in X[:20]:
        _, J = trained.predict_jacobian(x, cutoff=0.0)
        num = np.array(
            [
                (trained.predict(x + h * e, cutoff=0.0) - trained.predict(x - h * e, cutoff=0.0))
                / (2 * h)
                for e in np.eye(2)
            ]
        )
        np.testing.assert_allclose(J, num, rtol=1e-4, atol=1e-5)


def test_jacobian_full_metric_with_normalisation():
    rng = np.random.default_rng(3)
    X = rng.uniform(-3, 3, size=(800, 3)) * np.array([1.0, 10.0, 0.1])
    y = 100.0 * np.sin(X[:, 0]) + X[:, 1] * X[:, 2]
    m = LWPR(init_D=5.0, diag_only=False, norm_in=[1.0, 10.0, 0.1], norm_out=100.0)
    for _ in range(3):
        m.partial_fit(X, y)
    h = 1e-6 * np.array([1.0, 10.0, 0.1])
    for x in X[:10]:
        _, J = m.predict_jacobian(x, cutoff=0.0)
        num = np.array(
            [
                (m.predict(x + hi * e, cutoff=0.0) - m.predict(x - hi * e, cutoff=0.0)) / (2 * hi)
                for hi, e in zip(h, np.eye(3), strict=False)
            ]
        )
        np.testing.assert_allclose(J, num, rtol=1e-4, atol=1e-4 * np.abs(num).max())


def test_uncovered_points_return_zero_and_infinite_bound(trained):
    far = np.array([[50.0, 50.0], [-1e6, 3.0]])
    y, c, w = trained.predict(far, return_conf=True, return_max_w=True)
    np.testing.assert_array_equal(y, 0.0)
    assert np.all(np.isinf(c))
    assert np.all(w < 1e-10)
    _, J = trained.predict_jacobian(far)
    np.testing.assert_array_equal(J, 0.0)


def test_cutoff_controls_contributing_fields(trained, data):
    X, _ = data
    y_all = trained.predict(X[:50], cutoff=0.0)
    y_high, c_high = trained.predict(X[:50], cutoff=0.999999, return_conf=True)
    assert np.all(np.isfinite(y_all))
    assert np.any(np.isinf(c_high))
    np.testing.assert_array_equal(y_high[np.isinf(c_high)], 0.0)


def test_confidence_grows_away_from_data(data):
    X, y = data
    m = LWPR(init_D=50.0, init_alpha=250.0)
    for _ in range(3):
        m.partial_fit(X[X[:, 0] < 0.3], y[X[:, 0] < 0.3])
    _, c = m.predict(np.array([[-0.5, 0.0], [0.45, 0.0]]), return_conf=True, cutoff=1e-6)
    assert c[0] < c[1]


def test_properties(trained):
    n = trained.n_rfs
    assert n == trained.n_rfs_per_output[0]
    assert trained.centers_.shape == (n, 2)
    assert trained.metrics_.shape == (n, 2, 2)
    assert np.all(np.abs(trained.centers_) <= 1.0)
    info = trained.rf_info()
    assert info["trustworthy"].dtype == bool and info["c"].shape == (n, 2)
    np.testing.assert_allclose(trained.metrics_, info["M"].transpose(0, 2, 1) @ info["M"])
    assert trained.n_data_ == 2400
    assert trained.mean_x_.shape == (2,) and trained.var_x_.shape == (2,)
    with pytest.raises(ValueError):
        trained.rf_centers(1)


def test_metrics_are_reported_in_input_units(data):
    X, y = data
    m = LWPR(init_D=50.0, norm_in=[2.0, 0.5]).partial_fit(X[:1], y[:1])
    np.testing.assert_allclose(m.rf_metrics(0, normalised=True)[0], 50.0 * np.eye(2))
    np.testing.assert_allclose(m.metrics_[0], np.diag([50.0 / 4.0, 50.0 / 0.25]))
    np.testing.assert_allclose(m.centers_[0], X[0])


# ------------------------------------------------------------------ structure and limits
def test_max_rfs_bounds_the_number_of_fields(data):
    X, y = data
    m = LWPR(init_D=50.0, max_rfs=5).partial_fit(X, y)
    assert m.n_rfs == 5
    assert m.n_refused_rfs_[0] > 0
    assert np.all(np.isfinite(m.predict(X)))
    drift = LWPR(init_D=400.0, max_rfs=20)
    for t in range(300):  # a drifting feature: every sample is new territory
        drift.partial_fit([t * 1.0, 0.0], 1.0)
    assert drift.n_rfs == 20


def test_pruning_policies_remove_the_documented_field():
    # two fields forced to overlap: the one with the smaller (wider) or larger trace goes
    for policy, keep in [("wider", 100.0), ("narrower", 10.0)]:
        m = LWPR(init_D=10.0, w_gen=0.5, w_prune=0.6, update_D=False, prune=policy)
        m.partial_fit([0.0], 0.0)  # field 1 at 0 with D=10
        m.set_params(init_D=100.0)
        m.partial_fit([0.5], 0.0)  # w = exp(-1.25) ≈ 0.29 < w_gen → field 2, D=100
        assert m.n_rfs == 2
        m.partial_fit([0.49], 0.0)  # activations ≈ 0.30 and ≈ 0.99: below w_prune for 1
        assert m.n_rfs == 2
        m.set_params(w_prune=0.2)
        m.partial_fit([0.45], 0.0)  # activations ≈ 0.36 and ≈ 0.88 → prune
        assert m.n_rfs == 1 and m.n_pruned_ == (1,)
        np.testing.assert_allclose(m.metrics_[0], [[keep]])


def test_new_field_copies_metric_of_trustworthy_neighbour():
    m = LWPR(init_D=10.0, w_gen=0.5, update_D=False)
    for _ in range(10):
        m.partial_fit([0.0], 1.0)  # one trustworthy field (n_data > 2d)
    assert m.rf_info()["trustworthy"][0]
    m.set_params(init_D=1000.0)
    m.partial_fit([0.6], 1.0)  # w = exp(-1.8) ≈ 0.165 in (0.1 w_gen, w_gen] → copy D=10
    np.testing.assert_allclose(m.metrics_[1], [[10.0]])
    m.partial_fit([5.0], 1.0)  # far away: uses init_D
    np.testing.assert_allclose(m.metrics_[2], [[1000.0]])


def test_projections_grow_when_residual_error_drops():
    # anisotropic inputs: one PLS direction is not enough, so directions are added
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, size=(20000, 4)) * np.array([1.0, 0.5, 0.25, 0.125])
    y = X @ np.array([1.0, -1.0, 1.0, 1.0]) + 0.3 * X[:, 0] ** 2
    m = LWPR(init_D=0.01, update_D=False)
    m.partial_fit(X[:200], y[:200])
    assert m.rf_info()["n_reg"][0] == 2  # every field starts with two directions
    m.partial_fit(X[200:], y[200:])
    assert m.n_rfs == 1 and 3 <= m.rf_info()["n_reg"][0] <= 4
    # isotropic inputs and a linear target: the first direction explains everything
    iso = LWPR(init_D=0.01, update_D=False).partial_fit(X / [1.0, 0.5, 0.25, 0.125], y)
    assert iso.rf_info()["n_reg"][0] == 2


# ----------------------------------------------------------------------------- persistence
@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"diag_only": False, "meta": True},
        {
            "init_D": np.diag([30.0, 60.0]),
            "norm_in": np.array([1.0, 2.0]),
            "max_rfs": 40,
            "kernel": "bisquare",
            "prune": "narrower",
        },
    ],
)
def test_save_load_roundtrip_is_exact(tmp_path, data, kw):
    X, y = data
    Y = np.column_stack([y, np.sin(X[:, 0])])
    m = LWPR(init_alpha=250.0, **kw)
    m.partial_fit(X, Y)
    path = tmp_path / "model.npz"
    m.save(path)
    r = LWPR.load(path)
    assert_same_state(m, r)
    assert r.n_outputs_ == 2 and r.n_features_in_ == 2
    for name, v in m.get_params().items():
        np.testing.assert_array_equal(
            np.asarray(v, dtype=object if v is None or isinstance(v, str) else float),
            np.asarray(
                r.get_params()[name], dtype=object if v is None or isinstance(v, str) else float
            ),
            err_msg=name,
        )
    np.testing.assert_array_equal(m.predict(X[:50]), r.predict(X[:50]))
    # both continue to learn identically
    m.partial_fit(X[::-1], Y[::-1])
    r.partial_fit(X[::-1], Y[::-1])
    assert_same_state(m, r)
    # module-level functions
    save(r, tmp_path / "again.npz")
    assert_same_state(load(tmp_path / "again.npz"), r)


def test_save_load_unfitted_and_wrong_file(tmp_path):
    m = LWPR(w_gen=0.3)
    m.save(tmp_path / "m.npz")
    r = LWPR.load(tmp_path / "m.npz")
    assert r.get_params() == m.get_params() and r.n_rfs == 0
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(ValueError, match="not an mpteleop.lwpr"):
        LWPR.load(tmp_path / "other.npz")


def test_every_parameter_is_documented():
    doc = LWPR.__doc__
    for name in LWPR().get_params():
        assert f"{name} :" in doc or f"{name}," in doc, name
