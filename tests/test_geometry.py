"""The shared point-to-segment kernel: exact distances, degenerate segments, ties, masks."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mpteleop.geometry import degenerate_segments, nearest_on_segments

coords = st.floats(-100, 100, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    arrays(float, (4, 3), elements=coords),
    arrays(float, (3, 3), elements=coords),
    arrays(float, (3, 3), elements=coords),
)
def test_distance_is_the_minimum_over_dense_samples_and_never_nan(pts, a, d):
    seg, frac, dist = nearest_on_segments(pts, a, d)
    assert np.all(np.isfinite(dist)) and np.all((frac >= 0) & (frac <= 1))
    # the reported point is at the reported distance
    closest = a[seg] + frac[:, None] * d[seg]
    np.testing.assert_allclose(np.linalg.norm(pts - closest, axis=1), dist, atol=1e-9)
    # no sample of any segment is nearer (up to the sampling resolution)
    t = np.linspace(0, 1, 201)
    samples = a[:, None, :] + t[None, :, None] * d[:, None, :]  # (M, S, 3)
    brute = np.linalg.norm(pts[:, None, None, :] - samples[None], axis=-1).min(axis=(1, 2))
    assert np.all(dist <= brute + 1e-9)


def test_zero_length_segments_are_points_and_ties_go_to_the_lowest_index():
    a = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]])
    d = np.array([[1.0, 0, 0], [0.0, 0, 0], [0.0, 1, 0]])
    assert degenerate_segments(a, d).tolist() == [False, True, False]
    seg, frac, dist = nearest_on_segments(np.array([[1.0, -1.0, 0.0]]), a, d)
    # the shared end point (1, 0, 0) is nearest on all three segments: lowest index wins
    assert seg.tolist() == [0] and frac.tolist() == [1.0] and dist.tolist() == [1.0]
    seg, frac, _ = nearest_on_segments(np.array([[1.0, 0.0, 5.0]]), a[1:2], d[1:2])
    assert seg.tolist() == [0] and frac.tolist() == [0.0]


def test_mask_restricts_the_segments():
    a = np.array([[0.0, 0, 0], [0.0, 10, 0]])
    d = np.array([[1.0, 0, 0], [1.0, 0, 0]])
    p = np.array([[0.5, 1.0, 0.0]])
    assert nearest_on_segments(p, a, d)[0].tolist() == [0]
    seg, _, dist = nearest_on_segments(p, a, d, mask=np.array([[False, True]]))
    assert seg.tolist() == [1] and dist.tolist() == [9.0]
