"""The fast single-sample paths (update_one, predict_one, the handle) equal the checked
paths bit for bit, and the numerics equal those recorded before the speed work."""

import copy
import os
import pickle
import sys

import numpy as np
import pytest

from mpteleop.lwpr import LWPR, NotFittedError
from mpteleop.lwpr import _kernels as K
from mpteleop.lwpr.datasets import cross_problem


def bits(a):
    """The bytes of an array (so that -0.0 != 0.0 and NaN payloads count)."""
    a = np.ascontiguousarray(a)
    return a.view(np.uint8).tobytes(), a.shape, a.dtype.str


def state(model):
    out = {"stats": model._stats}
    for o, sub in enumerate(model._subs):
        for name in sub.ARRAYS:
            out[f"{o}.{name}"] = getattr(sub, name)[: sub.nrf]
        out[f"{o}.ints"] = sub.ints
    return {k: bits(v) for k, v in out.items()}


def assert_bitwise_state(a, b):
    sa, sb = state(a), state(b)
    assert sa.keys() == sb.keys()
    for k in sa:
        assert sa[k] == sb[k], k


VARIANTS = [
    {},
    {"diag_only": False, "meta": True, "w_prune": 0.7},
    {"kernel": "bisquare", "max_rfs": 20, "w_prune": 0.5, "prune": "narrower"},
    {"norm_in": [1.0, 2.0], "w_gen": 0.3, "cutoff": 0.0},
]


@pytest.mark.parametrize("kw", VARIANTS)
def test_update_one_equals_partial_fit(kw):
    rng, X, y, G, _ = cross_problem(1, n=300)
    batch = LWPR(init_D=50.0, init_alpha=250.0, **kw)
    one = batch.clone()
    checked = batch.clone()
    for _ in range(3):
        p = rng.permutation(len(X))
        batch.partial_fit(X[p], y[p])
        for i in p:
            one.update_one(X[i], y[i])
            checked.partial_fit(X[i].tolist(), float(y[i]))  # list input: checked path only
    assert one.n_rfs > 16  # the arrays grew through the fast path
    assert_bitwise_state(batch, one)
    assert_bitwise_state(batch, checked)
    P = batch.predict(G)
    assert bits(np.array([one.predict_one(g) for g in G])) == bits(P)
    assert bits(np.array([checked.predict(g.tolist()) for g in G])) == bits(P)
    assert bits(np.array([batch.predict(g) for g in G])) == bits(P)


def test_multi_output_update_one_and_predict_one():
    _, X, y, G, _ = cross_problem(2, n=200)
    Y = np.column_stack([y, np.sin(2 * X[:, 0])])
    batch = LWPR(init_D=50.0, init_alpha=250.0, norm_out=[1.0, 2.0])
    one = batch.clone()
    batch.partial_fit(X, Y)
    for i in range(len(X)):
        one.update_one(X[i], Y[i])
    assert_bitwise_state(batch, one)
    P = batch.predict(G[:50])
    Q = np.array([one.predict_one(g) for g in G[:50]])
    assert Q.shape == (50, 2) and bits(Q) == bits(P)


def test_predict_with_max_w_and_conf_unchanged_by_the_skipping():
    # the far fields' kernels are skipped unless max_w is asked for; a brute-force
    # activation from the reported centres and metrics gives the same largest activation
    rng, X, y, G, _ = cross_problem(3, n=300)
    m = LWPR(init_D=50.0, init_alpha=250.0)
    for _ in range(5):
        p = rng.permutation(len(X))
        m.partial_fit(X[p], y[p])
    yp, conf, wmax = m.predict(G, return_conf=True, return_max_w=True)
    assert bits(m.predict(G)) == bits(yp)
    assert bits(m.predict(G, return_conf=True)[1]) == bits(conf)
    info = m.rf_info()
    xc = G[:, None, :] - info["c"][None]
    q = np.einsum("nki,kij,nkj->nk", xc, info["D"], xc)
    np.testing.assert_allclose(wmax, np.exp(-0.5 * q).max(axis=1), rtol=1e-12, atol=0)


# cross problem, seed 0, 8 epochs, odd epochs 200 single updates then the rest as a batch;
# recorded on RECORDED_STACK (tests/conftest.py numerical_stack): exact there, to 1e-9
# relative on another stack (its SIMD reductions may sum in another order)
RECORDED_STACK = {
    "numpy": "2.4.6",
    "scipy": "1.17.1",
    "numba": "0.68.1",
    "machine": "x86_64",
    "cpu_features": [
        "AVX",
        "AVX2",
        "BMI",
        "BMI2",
        "CX16",
        "F16C",
        "FMA3",
        "LAHF",
        "LZCNT",
        "MMX",
        "MOVBE",
        "POPCNT",
        "SSE",
        "SSE2",
        "SSE3",
        "SSE41",
        "SSE42",
        "SSSE3",
        "VAES",
        "VPCLMULQDQ",
        "X86_V2",
        "X86_V3",
    ],
}
RECORDED = {
    "default": (
        {},
        36,
        {
            "yp": ["0x1.987f98cf1f86cp-6", "0x1.d5dcd29d711fep-4", "0x1.199303a1818cbp+0"],
            "conf": ["0x1.ffbe02a747667p-5", "0x1.342220feb154dp-3", "0x1.48de109f8aadfp-3"],
            "wm": ["0x1.a64eb98f5380fp-1", "0x1.6c9b7db5328fbp-2", "0x1.930c19b2909e7p-2"],
            "J": ["0x1.1a2fbfe035f80p-5", "-0x1.cf2fac54c5c74p-2", "-0x1.75ef5acb7b760p-2"],
        },
    ),
    "full_meta": (
        {"diag_only": False, "meta": True, "w_prune": 0.7},
        36,
        {
            "yp": ["0x1.982773f9ce938p-6", "0x1.d89161c076e82p-4", "0x1.1a5cc252358c9p+0"],
            "conf": ["0x1.ffce8e8f023c6p-5", "0x1.34114c7c600bdp-3", "0x1.4526f526b405ap-3"],
            "wm": ["0x1.a5fab43b8399fp-1", "0x1.5e4b68e388c2cp-2", "0x1.9a1a576630be1p-2"],
            "J": ["0x1.1adea5fe21c7ap-5", "-0x1.c80ca05c23ac5p-2", "-0x1.5a46dd7727d22p-2"],
        },
    ),
}


@pytest.mark.parametrize("name", sorted(RECORDED))
def test_numerics_equal_the_recorded_values(name, stack):
    kw, n_rfs, values = RECORDED[name]
    rng, X, y, G, _ = cross_problem(0)
    Y = y if name == "default" else np.column_stack([y, np.sin(2 * X[:, 0])])
    m = LWPR(init_D=50.0, init_alpha=250.0, **kw)
    for e in range(8):
        p = rng.permutation(500)
        if e % 2:
            for i in p[:200]:
                m.partial_fit(X[i], Y[i])
            m.partial_fit(X[p[200:]], Y[p[200:]])
        else:
            m.partial_fit(X[p], Y[p])
    assert m.n_rfs_per_output[0] == n_rfs
    yp, conf, wm = m.predict(G, return_conf=True, return_max_w=True)
    _, J = m.predict_jacobian(G)
    got = {"yp": yp, "conf": conf, "wm": wm, "J": J[..., 0]}
    for key, hexes in values.items():
        v = got[key] if got[key].ndim == 1 else got[key][:, 0]
        if stack == RECORDED_STACK:
            assert [float(a).hex() for a in v[[0, 400, 800]]] == hexes, key
        else:
            want = [float.fromhex(h) for h in hexes]
            np.testing.assert_allclose(v[[0, 400, 800]], want, rtol=1e-9, atol=0, err_msg=key)


# ----------------------------------------------------------------------------- errors


@pytest.fixture()
def model():
    _, X, y, _, _ = cross_problem(4, n=200)
    return LWPR(init_D=50.0, init_alpha=250.0).partial_fit(X, y)


@pytest.mark.parametrize(
    "x, y, match",
    [
        (np.array([np.nan, 0.0]), 0.5, "NaN"),
        (np.array([0.0, np.inf]), 0.5, "NaN"),
        (np.array([0.0, 0.0]), np.nan, "NaN"),
        (np.array([2e50, 0.0]), 0.5, "within"),
        (np.array([0.0, 0.0]), -3e50, "within"),
        (np.zeros(3), 0.5, "features"),
        (np.zeros(1), 0.5, "features"),
        (np.zeros(2), np.zeros(2), "outputs"),
    ],
)
def test_update_one_rejects_bad_input_and_leaves_state(model, x, y, match):
    before = state(model)
    with pytest.raises(ValueError, match=match):
        model.update_one(x, y)
    with pytest.raises(ValueError, match=match):
        model.partial_fit(x, y)
    assert state(model) == before


def test_predict_one_errors(model):
    with pytest.raises(ValueError, match="NaN"):
        model.predict_one(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="features"):
        model.predict_one(np.zeros(3))
    with pytest.raises(NotFittedError):
        LWPR().predict_one(np.zeros(2))


def test_update_one_on_unfitted_model_fits_it():
    a, b = LWPR(), LWPR()
    a.update_one(np.array([0.1, 0.2]), 0.3)
    b.partial_fit(np.array([0.1, 0.2]), 0.3)
    assert a.n_features_in_ == 2 and a.predict_one(np.zeros(2)) == b.predict(np.zeros(2))
    assert_bitwise_state(a, b)


def test_other_dtypes_and_layouts_give_the_checked_results(model):
    x = np.array([0.25, -0.5])
    ref = model.predict(x)
    others = [
        np.array([0.25, 9.0, -0.5])[::2],  # strided
        np.array([[0.25, 1.0], [-0.5, 2.0]])[:, 0],  # column view
        x.astype(">f8"),  # big-endian
        x.astype(np.float32),
        [0.25, -0.5],
        (0.25, -0.5),
    ]
    for v in others:
        assert model.predict_one(v) == ref, v
        assert model.predict(v) == ref, v
    i = np.array([1, -1])  # int64: converted, not reinterpreted
    assert model.predict_one(i) == model.predict(i.astype(float))
    for v in others + [i]:
        a, b = model.copy(), model.copy()
        a.update_one(v, 0.4)
        b.partial_fit(np.asarray(v, dtype=float), 0.4)
        assert_bitwise_state(a, b)
    a, b = model.copy(), model.copy()
    a.update_one(x, np.float32(0.4))
    b.partial_fit(x, float(np.float32(0.4)))
    assert_bitwise_state(a, b)
    with pytest.raises(ValueError, match="one sample"):
        model.update_one(np.zeros((1, 2)), 0.4)
    with pytest.raises(ValueError, match="one point"):
        model.predict_one(np.zeros((3, 2)))


# ----------------------------------------------------------------------------- the handle


def test_copies_pickles_and_loads_do_not_share_state(model, tmp_path):
    x, y = np.array([0.05, -0.1]), 0.7
    model.update_one(x, y)  # the handle exists
    before = state(model)
    c = model.copy()
    c.update_one(x, y)
    p = pickle.loads(pickle.dumps(model))
    p.update_one(x, y)
    d = copy.deepcopy(model)
    d.update_one(x, y)
    model.save(tmp_path / "m.npz")
    loaded = LWPR.load(tmp_path / "m.npz")
    loaded.update_one(x, y)
    assert state(model) == before  # none of them wrote into the original
    assert_bitwise_state(c, p)
    assert_bitwise_state(c, d)
    assert_bitwise_state(c, loaded)
    model.update_one(x, y)
    assert_bitwise_state(model, c)


def test_parameter_changes_and_fit_rebuild_the_handle(model):
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, size=(100, 2))
    y = np.sin(3 * X[:, 0])
    a, b = model.copy(), model.copy()
    a.predict_one(X[0])
    a.set_params(cutoff=0.5, init_D=20.0)
    b.set_params(cutoff=0.5, init_D=20.0)
    for i in range(len(X)):
        a.update_one(X[i], y[i])
    b.partial_fit(X, y)
    assert_bitwise_state(a, b)
    assert a.predict_one(X[0]) == b.predict(X[0])
    a.fit(X[:50], y[:50])
    b = b.clone().partial_fit(X[:50], y[:50])
    for i in range(50, 100):
        a.update_one(X[i], y[i])
    b.partial_fit(X[50:], y[50:])
    assert_bitwise_state(a, b)


# ----------------------------------------------------------------------------- reference


@pytest.mark.skipif(
    not os.environ.get("MPTELEOP_LWPR_REFERENCE"),
    reason="set MPTELEOP_LWPR_REFERENCE to a reference C build (docs/lwpr.md)",
)
def test_agrees_with_the_reference_c_library(tmp_path):
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))
    import bench_lwpr as B

    exe, _ = B.build_driver(os.path.abspath(os.environ["MPTELEOP_LWPR_REFERENCE"]))
    rng, X, y, G, _ = cross_problem(0)
    perms = [rng.permutation(len(X)) for _ in range(B.EPOCHS + 1)]
    m = LWPR(**B.PARAMS)
    for p in perms[: B.EPOCHS]:
        m.partial_fit(X[p], y[p])
    figures, (c_pred, c_conf, c_jac) = B.run_reference(exe, X, y, perms, G, 1, "cpu")
    assert figures["n_rfs"] == m.n_rfs
    yp, conf = m.predict(G, return_conf=True)
    _, J = m.predict_jacobian(G)
    covered = np.isfinite(conf)
    np.testing.assert_allclose(c_pred, yp, rtol=0, atol=1e-13)
    np.testing.assert_allclose(c_conf[covered], conf[covered], rtol=0, atol=1e-13)
    np.testing.assert_allclose(c_jac, J, rtol=0, atol=1e-12)


def test_copy_rf_moves_one_slot_and_nothing_else():
    rng = np.random.default_rng(3)
    d, cap = 3, 5
    arrays = [
        rng.normal(size=(cap, K.N_MATS, d, d)),
        rng.normal(size=(cap, K.N_PROJ, d, d)),
        rng.normal(size=(cap, K.N_PVEC, d)),
        rng.normal(size=(cap, K.N_XVEC, d)),
        rng.normal(size=(cap, K.N_SCAL)),
        rng.integers(1, d + 1, size=cap),
    ]
    expected = [a.copy() for a in arrays]
    for a in expected:
        a[1] = a[4]
    K.copy_rf(1, 4, *arrays)
    for a, b in zip(arrays, expected, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "a", [np.zeros(3), np.zeros((4, 2)), np.zeros((2, 5, 2, 2)), np.zeros(7, dtype=np.int64)]
)
def test_data_address_is_the_arrays_data_pointer(a):
    assert K.data_address(a) == a.ctypes.data
