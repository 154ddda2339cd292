"""Tests of distance to a path, arc-length progress and lap time."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from mpteleop.metrics import path as Pm


def reference_distance(points, path):
    """Sequential point-to-segment reference implementation."""
    points = np.asarray(points, float)
    path = np.asarray(path, float)
    if len(path) == 1:
        path = np.concatenate([path, path])
    out = []
    for p in points:
        best = math.inf
        for a, b in zip(path[:-1], path[1:], strict=False):
            d = b - a
            L2 = float(d @ d)
            t = 0.0 if L2 == 0 else min(1.0, max(0.0, float((p - a) @ d) / L2))
            best = min(best, float(np.linalg.norm(p - (a + t * d))))
        out.append(best)
    return np.array(out)


def circle(radius, n, z=1.0):
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([radius * np.cos(th), radius * np.sin(th), np.full(n, z)], axis=1)


def test_matches_sequential_reference():
    rng = np.random.default_rng(0)
    path = rng.normal(size=(12, 3))
    path[5] = path[4]  # a zero-length segment
    pts = rng.normal(size=(200, 3)) * 2
    np.testing.assert_allclose(
        Pm.distance_to_path(pts, path), reference_distance(pts, path), atol=1e-12
    )


def test_chunked_evaluation_matches(monkeypatch):
    rng = np.random.default_rng(1)
    path = rng.normal(size=(30, 3))
    pts = rng.normal(size=(500, 3))
    whole = Pm.project_to_polyline(pts, path)
    import mpteleop.geometry as G

    monkeypatch.setattr(G, "_BLOCK", 50)  # forces many small blocks
    parts = Pm.project_to_polyline(pts, path)
    np.testing.assert_array_equal(whole.distance, parts.distance)
    np.testing.assert_array_equal(whole.segment, parts.segment)


def test_simple_geometry_and_stats():
    path = [[0, 0, 0], [10, 0, 0], [10, 10, 0]]
    pts = [[5, 3, 0], [-4, 0, 3], [12, 5, 0], [10, 0, 0]]
    d = Pm.distance_to_path(pts, path)
    np.testing.assert_allclose(d, [3, 5, 2, 0])
    s = Pm.path_distance_stats(pts, path)
    assert s.mean == pytest.approx(2.5)
    assert s.rms == pytest.approx(math.sqrt((9 + 25 + 4) / 4))
    assert s.max == 5.0
    pr = Pm.project_to_polyline(pts, path)
    np.testing.assert_allclose(pr.arc_length, [5, 0, 15, 10])
    np.testing.assert_allclose(pr.closest, [[5, 0, 0], [0, 0, 0], [10, 5, 0], [10, 0, 0]])
    assert pr.segment.tolist() == [0, 0, 1, 0]  # shared vertex: lowest segment index


def test_single_point_and_degenerate_paths_have_no_nan():
    pts = np.array([[1.0, 2.0, 2.0], [0.0, 0.0, 0.0]])
    d = Pm.distance_to_path(pts, [[0.0, 0.0, 0.0]])
    np.testing.assert_allclose(d, [3.0, 0.0])
    d2 = Pm.distance_to_path(pts, [[0.0, 0.0, 0.0]] * 4)  # all segments of zero length
    np.testing.assert_allclose(d2, [3.0, 0.0])
    pr = Pm.project_to_polyline(pts, [[0.0, 0.0, 0.0]] * 4)
    assert np.all(np.isfinite(pr.fraction)) and np.all(pr.arc_length == 0)
    assert Pm.polyline_length([[1.0, 1.0, 1.0]]) == 0.0


def test_closed_path_includes_closing_segment():
    sq = [[0, 0], [1, 0], [1, 1], [0, 1]]
    assert Pm.polyline_length(sq) == 3.0
    assert Pm.polyline_length(sq, closed=True) == 4.0
    assert Pm.polyline_length(sq + [[0, 0]], closed=True) == 4.0  # already closed
    assert Pm.distance_to_path([[0, 0.5]], sq).tolist() == [0.5]
    assert Pm.distance_to_path([[0, 0.5]], sq, closed=True).tolist() == [0.0]
    assert Pm.cumulative_arc_length(sq, closed=True).tolist() == [0, 1, 2, 3, 4]


def test_invalid_inputs():
    with pytest.raises(ValueError):
        Pm.distance_to_path(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError):
        Pm.distance_to_path(np.zeros((3, 3)), np.zeros((0, 3)))
    with pytest.raises(ValueError, match="NaN"):
        Pm.distance_to_path([[np.nan, 0, 0]], np.zeros((2, 3)))
    with pytest.raises(ValueError):
        Pm.distance_to_path(np.zeros(3), np.zeros((2, 3)))


# --- laps -------------------------------------------------------------------------------


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_lap_time_on_a_circle_starting_off_the_seam(direction):
    path = circle(20.0, 400)
    L = Pm.polyline_length(path, closed=True)
    speed = 2.0  # m/s, along the circle
    t = np.arange(0, 80, 0.1)
    th = 1.0 + direction * speed * t / 20.0
    pos = np.stack([20 * np.cos(th), 20 * np.sin(th), np.ones_like(t)], axis=1)
    r = Pm.lap_progress(path, pos, t)
    assert r.path_length == pytest.approx(L)
    assert r.lap_completed
    # the circle is a bit longer than the polygon; lap time is set by the angle travelled
    assert r.lap_time == pytest.approx(2 * np.pi * 20 / speed, rel=1e-3)
    assert np.all(np.diff(direction * r.progress) > 0)  # no jump at the seam
    assert np.all((r.arc_length >= 0) & (r.arc_length < L))
    assert r.fraction > 1.0
    np.testing.assert_allclose(r.distance, 0.0, atol=20 * (1 - np.cos(np.pi / 400)) + 1e-9)


def test_lap_time_interpolated_and_relative_to_start():
    sq = [[0, 0], [1, 0], [1, 1], [0, 1]]
    pos = [[0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5], [0.5, 0.0], [1, 0.5]]
    r = Pm.lap_progress(sq, pos, [10, 11, 12, 13, 15, 16])
    assert r.lap_time == pytest.approx(5.0)
    pos2 = [[0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5], [0.75, 0.0]]
    r2 = Pm.lap_progress(sq, pos2, [0, 1, 2, 3, 5])  # progress 3 -> 4.25, L = 4 at 80 %
    assert r2.progress[-1] == pytest.approx(4.25)
    assert r2.lap_time == pytest.approx(3 + 0.8 * 2)


def test_lap_never_completed_is_nan():
    path = circle(5.0, 100)
    th = np.linspace(0, 1.9 * np.pi, 300)
    pos = np.stack([5 * np.cos(th), 5 * np.sin(th), np.ones_like(th)], axis=1)
    r = Pm.lap_progress(path, pos, np.linspace(0, 30, 300))
    assert not r.lap_completed and math.isnan(r.lap_time)
    assert r.fraction == pytest.approx(0.95, abs=1e-3)


def test_back_and_forth_across_the_seam_is_not_a_lap():
    sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    x = np.array([0.5, -0.2, 0.3, -0.5, 0.1, 0.6, 0.0])  # along the bottom edge / left edge
    pos = np.where(x[:, None] >= 0, np.stack([x, 0 * x], 1), np.stack([0 * x, -x], 1))
    r = Pm.lap_progress(sq, pos, np.arange(7.0))
    assert not r.lap_completed
    assert np.max(np.abs(r.progress)) < 1.5


def test_lap_errors():
    with pytest.raises(ValueError, match="zero length"):
        Pm.lap_progress([[0, 0], [0, 0]], [[0, 0], [1, 1]], [0, 1])
    with pytest.raises(ValueError):
        Pm.lap_progress([[0, 0], [1, 0], [1, 1]], [[0, 0]], [0, 1])
    with pytest.raises(ValueError):
        Pm.lap_progress([[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 0]], [1, 0])


# --- properties -------------------------------------------------------------------------

coords = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
paths = hnp.arrays(np.float64, st.tuples(st.integers(1, 12), st.just(3)), elements=coords)
pointsets = hnp.arrays(np.float64, st.tuples(st.integers(1, 20), st.just(3)), elements=coords)


@settings(deadline=None, max_examples=60)
@given(path=paths, pts=pointsets)
def test_distance_nonnegative_finite_and_matches_reference(path, pts):
    d = Pm.distance_to_path(pts, path)
    assert d.shape == (len(pts),)
    assert np.all(np.isfinite(d)) and np.all(d >= 0)
    np.testing.assert_allclose(d, reference_distance(pts, path), atol=1e-9)
    # the nearest point really is that far away and is not farther than any vertex
    pr = Pm.project_to_polyline(pts, path)
    np.testing.assert_allclose(np.linalg.norm(pts - pr.closest, axis=1), d, atol=1e-12)
    vert = np.min(np.linalg.norm(pts[:, None] - path[None], axis=2), axis=1)
    assert np.all(d <= vert + 1e-9)


@settings(deadline=None, max_examples=60)
@given(path=paths, data=st.data())
def test_points_on_the_path_have_zero_distance(path, data):
    j = data.draw(st.integers(0, max(len(path) - 2, 0)))
    f = data.draw(st.floats(0.0, 1.0))
    b = path[min(j + 1, len(path) - 1)]
    p = path[j] + f * (b - path[j])
    assert Pm.distance_to_path(p[None], path)[0] <= 1e-9 * (1 + np.abs(path).max())
