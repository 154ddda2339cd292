import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.intent import bases


def test_smoothness_hand_computed():
    hist = np.array([0.0, 0.1, 0.3])  # past sum 0.3
    cand = np.array([0.3, 0.0, 1.0])
    assert np.allclose(bases.smoothness(hist, cand), [0.3, 0.6, 1.0])
    hist2 = np.array([[0.0, 0.0], [0.1, -0.2]])
    assert np.allclose(bases.smoothness(hist2, np.array([[0.1, -0.2], [0.0, 0.0]])), [0.3, 0.6])


def test_orthogonality_straight_is_zero_and_turn_positive():
    p_old, p_now = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    cand = np.array([[2.0, 0, 0], [1.0, 1.0, 0], [0.0, 0.0, 0.0] + np.array([1.5, 0.5, 0])])
    o = bases.orthogonality(p_old, p_now, cand)
    assert o[0] == pytest.approx(0.0, abs=1e-15)
    assert o[1] == pytest.approx((1 + 1) / np.sqrt(2) - 1)  # right angle
    assert o[2] > 0
    # the paper's printed minus sign would give -1 on the straight line: we use +
    assert bases.bounded(o[1]) == pytest.approx(1 - np.sqrt(2) / 2)


def test_orthogonality_circle_constant_turn():
    th = np.linspace(0, 0.6, 3)
    pts = np.stack([np.cos(th), np.sin(th), 0 * th], 1)
    o = bases.orthogonality(pts[0], pts[1], pts[2:])
    chord = 2 * np.sin(0.3)
    assert o[0] == pytest.approx(2 * (2 * np.sin(0.15)) / chord - 1)


def test_degenerate_geometry_no_nan():
    z = np.zeros(3)
    o = bases.orthogonality(z, z, np.zeros((4, 3)))
    assert np.all(o == 0)
    o = bases.orthogonality(z, np.array([1.0, 0, 0]), np.zeros((1, 3)))  # exact reversal
    assert np.isfinite(o).all() and o[0] > 1e6
    assert np.isfinite(bases.bounded(o)).all() and bases.bounded(o)[0] < 1
    assert np.all(np.isfinite(bases.time_cost(np.array([0.0, -0.0, 1e-12, 0.5]))))
    assert bases.time_cost(np.array([0.5]))[0] == pytest.approx(2.0)
    assert bases.distance_error(np.zeros((2, 1, 3)), np.zeros((1, 3))).tolist() == [0.0, 0.0]


def test_distance_error_parallel_lines():
    s = np.linspace(0, 1, 11)
    ref = np.stack([s, 0 * s, 0 * s], 1)
    cand = ref + np.array([0, 0.2, 0])
    # Eq. 14: Σ ½(|Δp| + |Δq|) |p − q| = length × offset
    assert bases.distance_error(cand[None], ref)[0] == pytest.approx(1.0 * 0.2)
    assert bases.distance_error(ref[None], ref)[0] == 0.0
    with pytest.raises(ValueError, match="agree"):
        bases.distance_error(cand[None], ref[:5])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-100, 100), min_size=9, max_size=9))
def test_bases_never_nan(xs):
    p = np.array(xs).reshape(3, 3)
    o = bases.orthogonality(p[0], p[1], p[2:])
    assert np.all(np.isfinite(o)) and np.all(o >= 0)
    assert np.all((bases.bounded(o) >= 0) & (bases.bounded(o) < 1))


def test_feature_matrix_scales_and_clips():
    from mpteleop.intent import CandidateGeometry, IntentConfig, feature_matrix

    cfg = IntentConfig().features
    acts = np.linspace(-1, 1, 5)
    geo = CandidateGeometry(acts, np.zeros((5, 3)) + [1.0, 0, 0], np.full(5, 0.5))
    x = feature_matrix(
        ("action", "change", "smoothness"),
        cfg,
        np.array([0.0, 0.5]),
        np.array([[0.0, 0, 0], [0.5, 0, 0]]),
        geo,
    )
    assert np.allclose(x[:, 0], (acts + 1) / cfg.smoothness_scale)
    assert np.allclose(x[:, 1], np.clip((acts - 0.5 + 2) / cfg.smoothness_scale, 0, 10))
    assert np.allclose(x[:, 2], np.abs(acts - 0.5) / cfg.smoothness_scale)
    assert x.max() <= cfg.clip and x.min() >= 0


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 300), st.integers(0, 40), st.integers(0, 2**32 - 1))
def test_distance_error_kernel_equals_the_numpy_formula(samples, n, seed):
    """The compiled Eq. (14) (up to 129 samples; NumPy beyond) against the array formula."""
    rng = np.random.default_rng(seed)
    paths = np.cumsum(rng.normal(0, 0.1, (n, samples, 3)), axis=1) + rng.normal(0, 5, 3)
    ref = np.cumsum(rng.normal(0, 0.1, (samples, 3)), axis=0)
    dp = np.linalg.norm(np.diff(paths, axis=1), axis=2)
    dq = np.linalg.norm(np.diff(ref, axis=0), axis=1)
    gap = np.linalg.norm(paths[:, 1:] - ref[None, 1:], axis=2)
    expected = np.sum(0.5 * (dp + dq[None]) * gap, axis=1)
    np.testing.assert_allclose(bases.distance_error(paths, ref), expected, rtol=1e-12, atol=0)


def test_distance_error_in_two_dimensions_is_the_formula_too():
    """Only 3-D points take the compiled path; other dimensions the array formula."""
    rng = np.random.default_rng(0)
    paths, ref = rng.normal(size=(3, 6, 2)), rng.normal(size=(6, 2))
    dp = np.linalg.norm(np.diff(paths, axis=1), axis=2)
    dq = np.linalg.norm(np.diff(ref, axis=0), axis=1)
    gap = np.linalg.norm(paths[:, 1:] - ref[None, 1:], axis=2)
    expected = np.sum(0.5 * (dp + dq[None]) * gap, axis=1)
    np.testing.assert_allclose(bases.distance_error(paths, ref), expected, rtol=1e-12)
