"""Property-based invariants: no NaN, no exception, finite state (hypothesis)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from mpteleop.lwpr import LWPR

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def state_is_finite(model):
    for sub in model._subs:
        k = sub.nrf
        for name in ("mats", "proj", "pvec", "xvec", "scal"):
            a = getattr(sub, name)[:k]
            if not np.all(np.isfinite(a)):
                return False
    return bool(np.all(np.isfinite(model._stats)))


def reference_model(d, **kw):
    rng = np.random.default_rng(d)
    X = rng.uniform(-1, 1, size=(300, d))
    y = np.sin(2 * X).sum(axis=1)
    m = LWPR(init_D=10.0, init_alpha=100.0, **kw)
    for _ in range(3):
        m.partial_fit(X, y)
    return m


MODELS = {
    (d, diag): reference_model(d, diag_only=diag) for d in (1, 2, 3) for diag in (True, False)
}

finite_floats = st.floats(allow_nan=False, allow_infinity=False, width=64)


@SETTINGS
@given(data=st.data(), d=st.sampled_from([1, 2, 3]), diag=st.booleans())
def test_predictions_are_finite_for_any_finite_input(data, d, diag):
    model = MODELS[(d, diag)]
    X = data.draw(hnp.arrays(np.float64, (data.draw(st.integers(1, 8)), d), elements=finite_floats))
    y, conf, w = model.predict(X, return_conf=True, return_max_w=True)
    assert np.all(np.isfinite(y))
    # conf is 0 (not > 0) where the only active fields have not accumulated a
    # cross-validation error yet (sum_e_cv2 = 0): the reference formula gives 0 there too
    assert np.all(conf >= 0) and not np.any(np.isnan(conf))
    assert np.all((w >= 0) & (w <= 1))
    yj, J = model.predict_jacobian(X)
    assert np.all(np.isfinite(yj)) and np.all(np.isfinite(J))


@SETTINGS
@given(
    c=st.floats(-1e6, 1e6),
    n=st.integers(1, 400),
    d=st.sampled_from([1, 2, 4]),
    meta=st.booleans(),
    diag=st.booleans(),
)
def test_constant_targets(c, n, d, meta, diag):
    rng = np.random.default_rng(n)
    X = rng.uniform(-1, 1, size=(n, d))
    m = LWPR(meta=meta, diag_only=diag).partial_fit(X, np.full(n, c))
    assert state_is_finite(m)
    y = m.predict(X)
    assert np.all(np.isfinite(y))
    covered = m.predict(X, return_conf=True)[1] < np.inf
    np.testing.assert_allclose(y[covered], c, rtol=1e-9, atol=1e-9 * max(1.0, abs(c)))


@SETTINGS
@given(
    x=hnp.arrays(np.float64, 2, elements=st.floats(-10, 10)),
    y=st.floats(-100, 100),
    n=st.integers(1, 3000),
    meta=st.booleans(),
    diag=st.booleans(),
)
def test_repeated_identical_sample(x, y, n, meta, diag):
    m = LWPR(meta=meta, diag_only=diag, init_D=50.0, init_alpha=250.0)
    m.partial_fit(np.tile(x, (n, 1)), np.full(n, y))
    assert m.n_rfs == 1
    assert state_is_finite(m)
    p = m.predict(x)
    assert np.isfinite(p)
    # The field's n_data excludes the sample that created it and decays with lambda, and
    # the trust flag is set on the update after n_data passes 2·d = 4: from sample 7 on.
    trusted = bool(m.rf_info(0)["trustworthy"][0])
    assert trusted == (n >= 7)
    if trusted:
        assert p == pytest.approx(y, rel=1e-6, abs=1e-6)
    else:
        assert p == 0.0  # no trustworthy field: the documented 0 prediction


@pytest.mark.parametrize("lam", [0.3, 0.5, 0.7, 0.95])
@pytest.mark.parametrize("x", [(0.0, 0.0), (0.5, 0.25), (0.3, -0.2)])
def test_a_field_that_keeps_seeing_its_mean_input_stays_finite(lam, x):
    """Its projection variances forget geometrically (s = 0): they stop at MIN_S2.

    Without the floor, λ = 0.3 or 0.5 raised ZeroDivisionError after 600 or 1042 samples,
    and λ ≥ 0.6 left a subnormal variance whose reciprocal is inf (NaN in the state).
    """
    from mpteleop.lwpr._kernels import MIN_S2

    m = LWPR(init_lambda=lam, final_lambda=lam, tau_lambda=0.0)
    x = np.array(x)
    m.partial_fit(x, 0.5)
    for _ in range(3000):
        m.update_one(x, 0.5)
    assert state_is_finite(m)
    sub = m._subs[0]
    assert np.all(sub.pvec[: sub.nrf, 1, : sub.nreg[0]] >= MIN_S2)
    # (with λ < 0.75 the field never sees more than 2d = 4 samples' worth: never trusted, 0)
    assert m.predict(x) == (pytest.approx(0.5) if sub.scal[0, 3] else 0.0)


def test_forgetting_factors_below_the_smallest_normal_float_are_refused():
    for name in ("init_lambda", "final_lambda"):
        with pytest.raises(ValueError, match=name):
            LWPR(**{name: 1e-310}).partial_fit(np.zeros(2), 0.0)
    m = LWPR(init_lambda=2.3e-308, final_lambda=2.3e-308, tau_lambda=0.5)
    m.partial_fit(np.zeros((20, 2)), np.zeros(20))
    assert np.all(m.rf_info(0)["lambda"] > 0) and state_is_finite(m)


@SETTINGS
@given(
    data=st.data(), scale=st.sampled_from([1.0, 1e3, 1e6]), meta=st.booleans(), diag=st.booleans()
)
def test_large_scale_inputs_with_matching_norm_in(data, scale, meta, diag):
    n = data.draw(st.integers(1, 300))
    seed = data.draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 2)) * scale
    y = np.sin(X[:, 0] / scale) * 1e3
    m = LWPR(norm_in=scale, norm_out=1e3, meta=meta, diag_only=diag)
    m.partial_fit(X, y)
    assert state_is_finite(m)
    assert np.all(np.isfinite(m.predict(X)))
    ref = LWPR(meta=meta, diag_only=diag).partial_fit(X / scale, y / 1e3)
    np.testing.assert_allclose(m.predict(X), 1e3 * ref.predict(X / scale), rtol=1e-9, atol=1e-9)


@SETTINGS
@given(data=st.data(), diag=st.booleans(), meta=st.booleans())
def test_training_far_outside_and_arbitrary_finite_values(data, diag, meta):
    m = reference_model(2, diag_only=diag, meta=meta)
    X = data.draw(
        hnp.arrays(np.float64, (data.draw(st.integers(1, 20)), 2), elements=st.floats(-1e50, 1e50))
    )
    y = data.draw(hnp.arrays(np.float64, X.shape[0], elements=st.floats(-1e50, 1e50)))
    m.partial_fit(X, y)
    assert state_is_finite(m)
    assert np.all(np.isfinite(m.predict(X)))
    assert np.all(np.isfinite(m.predict(np.zeros((3, 2)))))


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 120))
def test_batch_equals_sequential_property(seed, n):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 2))
    y = rng.normal(size=n)
    a = LWPR(w_gen=0.3, w_prune=0.5, penalty=1.0).partial_fit(X, y)
    b = LWPR(w_gen=0.3, w_prune=0.5, penalty=1.0)
    for xi, yi in zip(X, y, strict=False):
        b.partial_fit(xi, yi)
    np.testing.assert_array_equal(a.predict(X), b.predict(X))
    assert a.n_rfs == b.n_rfs
