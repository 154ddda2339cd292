"""Path geometry: arc length, projection (exact, hinted, degenerate), resampling."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mpteleop.scenarios import Path, lemniscate, racetrack

SETTINGS = settings(max_examples=40, deadline=None)

RACETRACK = racetrack()
LEMNISCATE = lemniscate()
_X = np.linspace(0, 6, 121)
OPEN_S = Path(np.column_stack([_X, np.sin(_X), np.zeros_like(_X)]))
coords = st.floats(-10, 10, allow_nan=False, width=64)


def brute_distance(path, p):
    """Reference: minimum point-to-segment distance by dense sampling of each segment."""
    a, b = path.vertices[:-1], path.vertices[1:]
    f = np.linspace(0, 1, 2001)[:, None, None]
    q = a[None] + f * (b - a)[None]
    return np.min(np.linalg.norm(q - p, axis=-1))


def test_simple_polyline():
    p = Path([[0, 0, 0], [3, 0, 0], [3, 4, 0]])
    assert p.length == 7.0
    np.testing.assert_allclose(p.point_at(5.0), [3, 2, 0])
    np.testing.assert_allclose(p.tangent_at(1.0), [1, 0, 0])
    np.testing.assert_allclose(p.tangent_at(4.0), [0, 1, 0])
    np.testing.assert_allclose(p.point_at([-1.0, 8.0]), [[0, 0, 0], [3, 4, 0]])  # clamped
    s, d = p.project(np.array([[1.0, 1.0, 0.0], [5.0, 2.0, 0.0], [-1.0, 0.0, 0.0]]))
    np.testing.assert_allclose(s, [1.0, 5.0, 0.0])
    np.testing.assert_allclose(d, [1.0, 2.0, 1.0])


def test_closed_wraps_and_closes():
    sq = Path([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], closed=True)
    assert sq.length == pytest.approx(4.0)
    np.testing.assert_allclose(sq.point_at(4.5), sq.point_at(0.5))
    np.testing.assert_allclose(sq.point_at(-0.5), [0, 0.5, 0])
    # already closed polyline: no duplicate closing segment
    sq2 = Path([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]], closed=True)
    assert sq2.length == pytest.approx(4.0)
    np.testing.assert_allclose(sq.lookahead(3.5, 1.0), [0.5, 0, 0])
    seg = sq.segment(3.5, 4.5, 3)  # walks across the seam
    np.testing.assert_allclose(seg, [[0, 0.5, 0], [0, 0, 0], [0.5, 0, 0]], atol=1e-12)


def test_racetrack_length():
    L = 40 + 10 * np.pi
    assert abs(RACETRACK.length - L) / L < 1e-3
    assert RACETRACK.closed
    np.testing.assert_allclose(np.ptp(RACETRACK.vertices, axis=0), [30, 10, 0], atol=1e-3)
    assert np.all(RACETRACK.vertices[:, 2] == 1.0)


def test_lemniscate_dimensions_and_crossing():
    L = LEMNISCATE
    ext = np.ptp(L.vertices, axis=0)
    assert ext[0] == pytest.approx(5.0, abs=1e-3)
    assert ext[1] == pytest.approx(5.0 / np.sqrt(2) / 2, abs=1e-3)
    assert L.length == pytest.approx(5.2441 * 2.5, rel=1e-3)
    np.testing.assert_allclose(L.point_at(0.0), [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(L.point_at(L.length / 2), [0, 0, 1], atol=1e-6)
    assert L.yaw_at(0.0) == pytest.approx(np.pi / 4, abs=1e-3)
    assert L.yaw_at(L.length / 2 + 1e-6) == pytest.approx(3 * np.pi / 4, abs=1e-3)


def test_lemniscate_crossing_needs_hint():
    L = LEMNISCATE
    # points passing through the crossing on the second branch
    s_true = L.length / 2 + np.linspace(-0.3, 0.3, 61)
    pts = L.point_at(s_true)
    s_h, d_h = L.project(pts, s_hint=s_true + 0.1)  # hint slightly off, within the window
    np.testing.assert_allclose(s_h, s_true, atol=1e-6)
    np.testing.assert_allclose(d_h, 0, atol=1e-9)
    # the same point slightly off the path near the crossing: hint decides the branch
    off = np.array([[0.02, 0.0, 1.0]])
    s_a, _ = L.project(off, s_hint=0.0)
    s_b, _ = L.project(off, s_hint=L.length / 2)
    assert min(s_a[0], L.length - s_a[0]) < 0.1
    assert abs(s_b[0] - L.length / 2) < 0.1
    # lap-long tracking through both crossings, two laps
    s_run = np.linspace(0, 2 * L.length, 3001)
    prog, dist = L.track(L.point_at(s_run), s0=0.0)
    np.testing.assert_allclose(prog, s_run, atol=1e-6)
    assert dist.max() < 1e-9


@SETTINGS
@given(st.floats(0, 1), st.sampled_from(["racetrack", "lemniscate"]))
def test_points_on_path_project_to_themselves(frac, which):
    path = RACETRACK if which == "racetrack" else LEMNISCATE
    s = frac * path.length
    p = path.point_at(s)
    s_g, d_g = path.project(p[None])
    assert d_g[0] < 1e-9
    np.testing.assert_allclose(path.point_at(s_g[0]), p, atol=1e-9)
    if which == "racetrack":  # no self-crossing: s itself is recovered (mod length)
        ds = (s_g[0] - s + path.length / 2) % path.length - path.length / 2
        assert abs(ds) < 1e-6
    s_h, d_h = path.project(p[None], s_hint=s + 0.3)
    assert d_h[0] < 1e-9
    assert abs((s_h[0] - s + path.length / 2) % path.length - path.length / 2) < 1e-6


@SETTINGS
@given(
    arrays(float, st.tuples(st.integers(1, 6), st.just(3)), elements=coords),
    arrays(float, st.tuples(st.integers(1, 5), st.just(3)), elements=coords),
    st.booleans(),
)
def test_projection_exact_and_finite(verts, pts, closed):
    path = Path(verts, closed=closed)
    s, d = path.project(pts)
    assert np.all(np.isfinite(s)) and np.all(np.isfinite(d))
    assert np.all((s >= 0) & (s <= path.length + 1e-12))
    np.testing.assert_allclose(np.linalg.norm(path.point_at(s) - pts, axis=1), d, atol=1e-9)
    if path.n_segments:
        for p, di in zip(pts, d, strict=False):
            assert di <= brute_distance(path, p) + 1e-9
            # dense sampling of the reference is only accurate to a fraction of the length
            assert di >= brute_distance(path, p) - 0.02 * max(path.length, 1.0)
    # hinted projection never beats the global one and stays finite
    s_h, d_h = path.project(pts, s_hint=0.5 * path.length, window=0.5)
    assert np.all(np.isfinite(d_h)) and np.all(d_h >= d - 1e-12)


@SETTINGS
@given(
    arrays(float, st.tuples(st.integers(2, 6), st.just(3)), elements=coords),
    st.booleans(),
    st.floats(-50, 50),
)
def test_point_tangent_consistency(verts, closed, s):
    path = Path(verts, closed=closed)
    p = path.point_at(s)
    tan = path.tangent_at(s)
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(tan))
    assert np.linalg.norm(tan) == pytest.approx(1.0)


def test_degenerate_paths_no_nan():
    single = Path([[1.0, 2.0, 3.0]])
    assert single.length == 0.0 and single.n_segments == 0
    np.testing.assert_allclose(single.point_at([0.0, 5.0]), [[1, 2, 3], [1, 2, 3]])
    np.testing.assert_allclose(single.tangent_at(1.0), [1, 0, 0])
    s, d = single.project(np.array([[1.0, 2.0, 4.0], [1.0, 2.0, 3.0]]))
    np.testing.assert_allclose(s, [0, 0])
    np.testing.assert_allclose(d, [1, 0])
    s, d = single.project(np.array([[0.0, 0.0, 0.0]]), s_hint=3.0)
    assert np.isfinite(d).all()
    dup = Path([[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]])
    assert dup.length == 2.0
    s, d = dup.project(np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(s, [1.0, 0.0])
    np.testing.assert_allclose(d, [1.0, 0.0])
    closed_pt = Path([[0, 0, 0], [0, 0, 0]], closed=True)
    assert closed_pt.length == 0.0
    assert np.isfinite(closed_pt.project(np.ones((2, 3)))[1]).all()
    assert np.isfinite(closed_pt.resample(0.1).length)
    two_d = Path([[0, 0], [1, 0]])
    np.testing.assert_allclose(two_d.point_at(0.5), [0.5, 0, 0])
    with pytest.raises(ValueError):
        Path(np.zeros((0, 3)))
    with pytest.raises(ValueError):
        Path([[0, 0, np.nan]])


def test_resample_and_segment():
    r = RACETRACK.resample(0.5)
    assert r.closed
    assert r.length == pytest.approx(RACETRACK.length, rel=1e-3)
    spacing = np.linalg.norm(np.diff(r.vertices, axis=0), axis=1)
    assert spacing.max() <= 0.5 + 1e-9
    seg = RACETRACK.segment(1.0, 3.0, 5)
    np.testing.assert_allclose(seg[:, 0], [1.0, 1.5, 2.0, 2.5, 3.0])
    with pytest.raises(ValueError):
        RACETRACK.resample(0.0)
    with pytest.raises(ValueError):
        RACETRACK.segment(0, 1, 0)


def test_path_is_immutable():
    p = Path([[0, 0, 0], [1, 0, 0]])
    with pytest.raises(AttributeError):
        p.length = 3.0
    with pytest.raises(ValueError):
        p.vertices[0, 0] = 5.0


def test_large_batch_projection_chunks():
    pts = RACETRACK.point_at(np.linspace(0, RACETRACK.length, 1500)) + np.array([0, 0, 0.3])
    s, d = RACETRACK.project(pts)
    np.testing.assert_allclose(d, 0.3, atol=1e-9)


@SETTINGS
@given(
    st.floats(0, 1),
    st.floats(-0.5, 0.5),
    st.floats(-0.4, 0.4),
    st.floats(0.05, 3.0),
    st.sampled_from(["racetrack", "lemniscate", "open"]),
)
def test_hinted_projection_scalar_fast_path_matches_batched(frac, offset, lateral, window, which):
    """One point with a scalar hint (fast path) agrees with the batched masked search.

    The two decide "a segment touches the window's edge" with different arithmetic, so at
    an edge within rounding of a vertex they may differ by that segment: the fast path's
    distance lies between the batched ones for windows a nanometre narrower and wider.
    """
    path = {"racetrack": RACETRACK, "lemniscate": LEMNISCATE, "open": OPEN_S}[which]
    s = frac * path.length
    p = path.point_at(s) + np.array([0.0, lateral, 0.0])
    hint = s + offset
    s1, d1 = path.project(p[None], s_hint=hint, window=window)
    both = np.vstack([p, p])
    hints = np.array([hint, hint])
    _, d_narrow = path.project(both, s_hint=hints, window=window - 1e-9)
    _, d_wide = path.project(both, s_hint=hints, window=window + 1e-9)
    assert d_wide[0] - 1e-12 <= d1[0] <= d_narrow[0] + 1e-12
    # s is where that distance is
    assert np.linalg.norm(path.point_at(s1[0]) - p) == pytest.approx(d1[0], abs=1e-9)
    assert d1[0] >= path.project(p[None])[1][0] - 1e-12


def test_hint_at_the_end_of_an_open_path_searches_the_last_segment():
    path = Path([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    for window in (0.0, 1e-9, 0.5):
        s, d = path.project([[2.5, 0.0, 0.0]], s_hint=path.length, window=window)
        assert s[0] == 2.0 and d[0] == 0.5
    s, d = path.project([[-0.5, 0.0, 0.0]], s_hint=0.0, window=0.0)
    assert s[0] == 0.0 and d[0] == 0.5


def test_zero_width_window_at_a_vertex_searches_both_segments_that_touch_it():
    corner = Path([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]])
    s, d = corner.project([[0.5, -0.1, 0.0]], s_hint=1.0, window=0.0)  # nearest: 1st segment
    assert s[0] == pytest.approx(0.5) and d[0] == pytest.approx(0.1)
    s, d = corner.project([[1.1, 0.5, 0.0]], s_hint=1.0, window=0.0)  # nearest: 2nd segment
    assert s[0] == pytest.approx(1.5) and d[0] == pytest.approx(0.1)


def test_hinted_projection_of_a_non_finite_point_is_nan_not_an_error():
    s, d = RACETRACK.project([[np.nan, 0.0, 0.0]], s_hint=1.0)
    assert np.isnan(s[0]) and np.isnan(d[0])


def test_empty_query():
    s, d = RACETRACK.project(np.zeros((0, 3)))
    assert s.shape == (0,) and d.shape == (0,)
    s, d = RACETRACK.project(np.zeros((0, 3)), s_hint=1.0)
    assert s.shape == (0,) and d.shape == (0,)
