"""Tests of mpteleop.metrics.entropy (joystick steering entropy, Eq. 17-18)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from mpteleop.metrics import entropy as E

EPS = E.DEFAULT_EPSILON


def signal_with_errors(errors, start=(0.0, 0.0, 0.0)):
    """A signal whose Taylor prediction errors are exactly ``errors`` (dyadic values)."""
    u = list(start)
    for e in errors:
        u.append(2.5 * u[-1] - 2.0 * u[-2] + 0.5 * u[-3] + e)
    return np.array(u)


def padded_entropy(props):
    p = np.asarray(props, dtype=float) + EPS
    return float(-np.sum(p * np.log(p)) / np.log(9))


# --- prediction error -------------------------------------------------------------------


def test_constant_and_linear_inputs_have_zero_error():
    assert np.array_equal(E.prediction_error(np.full(20, 0.7)), np.zeros(17))
    assert np.array_equal(E.prediction_error(3.0 * np.arange(20) - 4.0), np.zeros(17))
    lin = 0.1 * np.arange(50) + 0.3
    np.testing.assert_allclose(E.prediction_error(lin), 0.0, atol=1e-12)
    two_d = np.stack([np.full(10, -0.2), 0.05 * np.arange(10)], axis=1)
    assert E.prediction_error(two_d).shape == (7, 2)
    np.testing.assert_allclose(E.prediction_error(two_d), 0.0, atol=1e-12)


def test_first_three_samples_have_no_error_and_predictor_is_second_order():
    assert E.prediction_error([1.0, 2.0, 3.0]).shape == (0,)
    assert E.prediction_error(np.zeros((2, 3))).shape == (0, 3)
    # u = t^2: û_t = t^2 - 1, so every error is exactly 1.
    t = np.arange(8.0)
    assert np.array_equal(E.prediction_error(t**2), np.ones(5))
    # matches the paper's form u1 + (u1-u2) + ((u1-u2) - (u2-u3))/2
    rng = np.random.default_rng(0)
    u = rng.uniform(-1, 1, 30)
    u1, u2, u3 = u[2:-1], u[1:-2], u[:-3]
    paper = u[3:] - (u1 + (u1 - u2) + 0.5 * ((u1 - u2) - (u2 - u3)))
    np.testing.assert_allclose(E.prediction_error(u), paper, atol=1e-14)


def test_signal_helper_reproduces_errors_exactly():
    errs = [-20.0, -7.0, -3.0, -1.5, 0.0, 1.5, 3.0, 7.0, 20.0]
    assert np.array_equal(E.prediction_error(signal_with_errors(errs)), errs)


# --- entropy values ---------------------------------------------------------------------


def test_one_error_in_each_bin_gives_entropy_one():
    alpha = 2.0  # edges ±1, ±2, ±5, ±10
    errs = [-20.0, -7.0, -3.0, -1.5, 0.0, 1.5, 3.0, 7.0, 20.0]
    u = signal_with_errors(errs)
    res = E.steering_entropy_histogram(u, alpha)
    assert np.array_equal(res.counts, np.ones(9))
    assert E.steering_entropy(u, alpha, epsilon=0.0) == pytest.approx(1.0, abs=1e-12)
    expected = -9 * (1 / 9 + EPS) * math.log(1 / 9 + EPS, 9)
    assert res.entropy == pytest.approx(expected, abs=1e-9)
    assert abs(res.entropy - padded_entropy(np.full(9, 1 / 9))) < 1e-12
    assert res.entropy > 1.0  # padding pushes it just above 1


def test_two_equally_filled_bins():
    alpha = 2.0
    errs = [0.0, 3.0, 0.5, 4.0, -1.0, 2.5]  # bins 4, 6, 4, 6, 4, 6
    u = signal_with_errors(errs)
    res = E.steering_entropy_histogram(u, alpha)
    assert res.counts.tolist() == [0, 0, 0, 0, 3, 0, 3, 0, 0]
    assert E.steering_entropy(u, alpha, epsilon=0.0) == pytest.approx(
        math.log(2) / math.log(9), abs=1e-12
    )
    props = np.array([0, 0, 0, 0, 0.5, 0, 0.5, 0, 0])
    assert res.entropy == pytest.approx(padded_entropy(props), abs=1e-12)
    assert res.entropy == pytest.approx(math.log(2) / math.log(9), abs=1e-4)


def test_single_bin_is_near_zero():
    u = np.full(30, 0.4)
    assert E.steering_entropy(u, 0.1, epsilon=0.0) == 0.0
    h = E.steering_entropy(u, 0.1)
    assert 0.0 < h < 1e-4
    assert h == pytest.approx(padded_entropy(np.eye(9)[4]), abs=1e-12)


def test_histogram_fields():
    rng = np.random.default_rng(1)
    u = rng.normal(size=(40, 2))
    res = E.steering_entropy_histogram(u, [0.5, 2.0])
    assert res.counts.shape == (2, 9) and res.proportions.shape == (2, 9)
    assert res.edges.shape == (2, 8) and res.errors.shape == (37, 2)
    assert res.n_errors == 37
    assert np.array_equal(res.counts.sum(axis=1), [37, 37])
    np.testing.assert_allclose(res.proportions.sum(axis=1), 1 + 9 * EPS)
    np.testing.assert_allclose(res.edges[1], [-10, -5, -2, -1, 1, 2, 5, 10])
    assert len(E.BIN_LABELS) == 9


# --- edge convention --------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [2.0, 0.3, 1e-3, 7.1])
def test_errors_on_edges_go_to_the_bin_nearer_zero(alpha):
    f = np.array([0.5, 1.0, 2.5, 5.0])
    on_pos = f * alpha
    assert E.error_bins(on_pos, alpha).tolist() == [4, 5, 6, 7]
    assert E.error_bins(-on_pos, alpha).tolist() == [4, 3, 2, 1]
    above = np.nextafter(on_pos, np.inf)
    assert E.error_bins(above, alpha).tolist() == [5, 6, 7, 8]
    assert E.error_bins(-above, alpha).tolist() == [3, 2, 1, 0]
    below = np.nextafter(on_pos, 0.0)
    assert E.error_bins(below, alpha).tolist() == [4, 5, 6, 7]
    assert E.error_bins([0.0, -0.0], alpha).tolist() == [4, 4]


def test_edge_convention_through_a_signal():
    alpha = 2.0  # edges 1, 2, 5, 10 are exactly representable prediction errors
    errs = [1.0, -1.0, 2.0, -2.0, 5.0, -5.0, 10.0, -10.0]
    res = E.steering_entropy_histogram(signal_with_errors(errs), alpha)
    assert res.counts.tolist() == [0, 1, 1, 1, 2, 1, 1, 1, 0]


def test_mirror_symmetry():
    rng = np.random.default_rng(2)
    u = rng.normal(size=50)
    assert E.steering_entropy(-u, 0.7) == E.steering_entropy(u, 0.7)
    assert np.array_equal(
        E.bin_counts(E.prediction_error(-u), 0.7), E.bin_counts(E.prediction_error(u), 0.7)[::-1]
    )


# --- alpha ------------------------------------------------------------------------------


def test_alpha_is_90th_percentile_of_pooled_errors():
    rng = np.random.default_rng(3)
    trials = [rng.normal(size=n) for n in (20, 35, 3, 50)]  # the 3-sample one adds nothing
    pooled = np.concatenate([np.abs(E.prediction_error(s)) for s in trials])
    assert E.steering_alpha(trials) == pytest.approx(np.percentile(pooled, 90))
    assert isinstance(E.steering_alpha(trials), float)
    assert E.steering_alpha([[0, 0, 0, 1, 0, 0, 0]], percentile=100) == 2.5


def test_alpha_per_dimension():
    rng = np.random.default_rng(4)
    trials = [rng.normal(size=(30, 3)) * [1, 10, 0.1] for _ in range(3)]
    a = E.steering_alpha(trials)
    assert a.shape == (3,)
    for d in range(3):
        assert a[d] == pytest.approx(E.steering_alpha([t[:, d] for t in trials]))


def test_alpha_errors():
    with pytest.raises(ValueError, match="alpha is 0"):
        E.steering_alpha([np.full(10, 0.3), np.arange(10.0)])
    with pytest.raises(ValueError, match="alpha is 0"):  # rounding noise only
        E.steering_alpha([0.1 * np.arange(40) + 0.3])
    with pytest.raises(ValueError, match=r"dimension\(s\) \[1\]"):
        E.steering_alpha([np.stack([np.arange(10.0) ** 2, np.ones(10)], axis=1)])
    with pytest.raises(ValueError, match="too short"):
        E.steering_alpha([[1.0, 2.0, 3.0], [0.0]])
    with pytest.raises(ValueError, match="no baseline"):
        E.steering_alpha([])
    with pytest.raises(TypeError):
        E.steering_alpha(np.zeros(10))
    with pytest.raises(ValueError, match="NaN"):
        E.steering_alpha([[0.0, 1.0, np.nan, 2.0, 3.0]])
    with pytest.raises(ValueError, match="dimensions"):
        E.steering_alpha([np.ones((5, 2)), np.ones((5, 3))])
    with pytest.raises(ValueError, match="percentile"):
        E.steering_alpha([np.arange(5.0)], percentile=120)


# --- invalid input ----------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [0.0, -1.0, np.nan, np.inf])
def test_invalid_alpha_raises(alpha):
    with pytest.raises(ValueError, match="alpha"):
        E.steering_entropy(np.arange(10.0) ** 2, alpha)


def test_alpha_zero_in_one_dimension_raises():
    with pytest.raises(ValueError, match="alpha"):
        E.steering_entropy(np.ones((10, 2)), [1.0, 0.0])
    with pytest.raises(ValueError, match="alpha"):
        E.steering_entropy(np.ones((10, 2)), [1.0, 1.0, 1.0])


@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_too_short_signal_raises(n):
    with pytest.raises(ValueError, match="at least 4 samples"):
        E.steering_entropy(np.zeros(n), 1.0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_in_signal_raises(bad):
    u = np.arange(10.0)
    u[5] = bad
    with pytest.raises(ValueError, match="NaN"):
        E.steering_entropy(u, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        E.prediction_error(u)


def test_overflowing_error_raises():
    with pytest.raises(ValueError, match="overflow"):
        E.prediction_error([0.0, 1e308, -1e308, 1e308])


def test_bad_shapes_and_counts():
    with pytest.raises(ValueError):
        E.steering_entropy(np.zeros((5, 2, 2)), 1.0)
    with pytest.raises(ValueError):
        E.entropy_from_counts(np.zeros(9))
    with pytest.raises(ValueError):
        E.entropy_from_counts([1] * 8)
    with pytest.raises(ValueError):
        E.entropy_from_counts([-1] + [1] * 8)
    with pytest.raises(ValueError):
        E.entropy_from_counts([1] * 9, epsilon=-1e-6)


# --- multi-dimensional ------------------------------------------------------------------


def test_multi_dimensional_is_per_dimension():
    rng = np.random.default_rng(5)
    u = rng.normal(size=(60, 3))
    alpha = np.array([0.3, 1.0, 3.0])
    h = E.steering_entropy(u, alpha)
    assert h.shape == (3,)
    for d in range(3):
        assert h[d] == E.steering_entropy(u[:, d], alpha[d])
    # a scalar alpha is broadcast to every dimension
    np.testing.assert_array_equal(
        E.steering_entropy(u, 1.0), [E.steering_entropy(u[:, d], 1.0) for d in range(3)]
    )


# --- sampling at the input rate ---------------------------------------------------------


def test_sample_at_rate_zero_order_hold():
    t = np.arange(0, 501) * 0.01  # 100 Hz for 5 s, with rounding in the stamps
    x = np.floor(t * 10 + 1e-9)  # a value that changes every 0.1 s
    ts, xs = E.sample_at_rate(t, x, 10.0)
    assert ts.shape == (51,)
    np.testing.assert_array_equal(xs, np.arange(51.0))
    ts2, xs2 = E.sample_at_rate(t, np.stack([x, -x], 1), 10.0, t0=0.05)
    assert xs2.shape == (50, 2) and ts2[0] == 0.05
    np.testing.assert_array_equal(xs2[:, 0], np.arange(50.0))
    with pytest.raises(ValueError):
        E.sample_at_rate(t, x, 0.0)
    with pytest.raises(ValueError):
        E.sample_at_rate(t[::-1], x, 10.0)


# --- properties -------------------------------------------------------------------------

signals = hnp.arrays(
    np.float64,
    st.integers(4, 80),
    elements=st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False),
)
alphas = st.floats(1e-3, 10.0, allow_nan=False)


@settings(deadline=None, max_examples=60)
@given(u=signals, alpha=alphas)
def test_entropy_is_bounded_and_finite(u, alpha):
    res = E.steering_entropy_histogram(u, alpha)
    assert np.isfinite(res.entropy)
    assert 0.0 <= res.entropy <= 1.0 + 1e-5
    assert 0.0 <= E.steering_entropy(u, alpha, epsilon=0.0) <= 1.0 + 1e-12
    assert res.counts.sum() == len(u) - 3


@settings(deadline=None, max_examples=60)
@given(u=signals, alpha=alphas, k=st.integers(-20, 20), sign=st.sampled_from([1.0, -1.0]))
def test_entropy_invariant_to_scaling_signal_and_alpha(u, alpha, k, sign):
    # powers of two scale every floating-point operation exactly; a sign flip mirrors bins
    c = 2.0**k
    h = E.steering_entropy(u, alpha)
    assert E.steering_entropy(c * u, c * alpha) == h
    # mirrored bins sum in the other order: equal up to the last bits
    assert E.steering_entropy(sign * c * u, c * alpha) == pytest.approx(h, abs=1e-14)


@settings(deadline=None, max_examples=40)
@given(u=signals, c=st.floats(0.01, 100.0))
def test_alpha_scales_with_the_signal(u, c):
    if np.percentile(np.abs(E.prediction_error(u)), 90) <= 1e-9:
        return
    assert E.steering_alpha([c * u]) == pytest.approx(c * E.steering_alpha([u]), rel=1e-9)
