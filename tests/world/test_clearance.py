"""The occupancy grid's clearance: a lower bound on the exact distance, never above it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _exact import exact_distance
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.world import MAX_CELLS, OccupancyGrid, grid_from_array
from mpteleop.world.grid import CLEARANCE_SLACK
from mpteleop.world.shapes import Box, Disc, ShapeWorld


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    fill=st.floats(0.0, 0.3),
    res=st.sampled_from([0.05, 0.1, 0.37]),
    yaw=st.floats(-math.pi, math.pi),
    unknown_blocked=st.booleans(),
)
def test_clearance_is_a_lower_bound_within_the_stated_slack(seed, fill, res, yaw, unknown_blocked):
    rng = np.random.default_rng(seed)
    occ = rng.random((17, 23)) < fill
    grid = grid_from_array(occ, res, (0.3, -0.2, yaw), unknown_is_occupied=unknown_blocked)
    w, h = grid.size_m
    local = rng.uniform([-0.2 * w, -0.2 * h], [1.2 * w, 1.2 * h], size=(300, 2))
    pts = grid.to_world(local)
    lb = grid.clearance(pts)
    exact = exact_distance(grid, pts)
    assert np.all(np.isfinite(lb) | np.isinf(exact))
    assert np.all(lb <= exact + 1e-9)
    inside = (local[:, 0] >= 0) & (local[:, 0] < w) & (local[:, 1] >= 0) & (local[:, 1] < h)
    keep = inside & np.isfinite(exact)
    gap = exact[keep] - lb[keep]
    assert np.all(gap <= CLEARANCE_SLACK * res + 1e-9)


def test_closed_forms():
    occ = np.zeros((40, 40), bool)
    occ[20:, :] = True  # blocked for y >= 2 m at 0.1 m
    grid = grid_from_array(occ, 0.1, unknown_is_occupied=False)
    # a point on a cell centre: D − r/√2 with D the centre distance
    c = grid.clearance(np.array([[2.05, 0.55]]))[0]
    assert c == pytest.approx(1.5 - 0.1 / math.sqrt(2), abs=1e-5)  # float32 transform
    assert grid.clearance(np.array([[1.0, 2.5]]))[0] == 0.0
    assert grid.is_blocked(np.array([[1.0, 2.5], [1.0, 1.5]])).tolist() == [True, False]
    # a rotated grid: the same answer for the rotated point
    rot = grid_from_array(occ, 0.1, (1.0, 2.0, math.pi / 2), unknown_is_occupied=False)
    p = rot.to_world(np.array([[2.05, 0.55]]))
    assert rot.clearance(p)[0] == pytest.approx(c)
    np.testing.assert_allclose(rot.to_grid(p), [[2.05, 0.55]], atol=1e-12)


def test_unknown_cells_and_the_outside():
    vals = np.zeros((10, 10), np.int8)
    vals[5, 5] = -1
    blocked = OccupancyGrid(vals, 0.1)
    free = OccupancyGrid(vals, 0.1, unknown_is_occupied=False)
    assert blocked.blocked[5, 5] and not free.blocked[5, 5]
    assert blocked.clearance(np.array([[-0.5, 0.5]]))[0] == 0.0  # outside: unknown
    assert np.isinf(free.clearance(np.array([[0.5, 0.5], [-3.0, 9.0]]))).all()  # nothing blocked
    assert free.is_blocked(np.array([[-1.0, 0.0]])).tolist() == [False]
    assert blocked.is_blocked(np.array([[-1.0, 0.0]])).tolist() == [True]


def test_non_finite_points_are_never_clear():
    grid = grid_from_array(np.zeros((5, 5), bool), 0.1, unknown_is_occupied=False)
    out = grid.clearance(np.array([[np.nan, 0.1], [np.inf, 0.0], [0.2, 0.2]]))
    assert out[0] == 0.0 and out[1] == 0.0 and np.isinf(out[2])


@pytest.mark.parametrize(
    ("values", "match"),
    [
        (np.zeros((0, 3), np.int8), "non-empty 2-D"),
        (np.zeros(5, np.int8), "non-empty 2-D"),
        (np.full((2, 2), 101), r"\[-1, 100\]"),
        (np.full((2, 2), -2), r"\[-1, 100\]"),
        (np.full((2, 2), np.nan), "integers"),
        (np.full((2, 2), 0.5), "integers"),
    ],
)
def test_bad_values_are_refused(values, match):
    with pytest.raises(ValueError, match=match):
        OccupancyGrid(values, 0.1)


@pytest.mark.parametrize("res", [0.0, -1.0, np.nan, np.inf])
def test_bad_resolution_is_refused(res):
    with pytest.raises(ValueError, match="resolution"):
        OccupancyGrid(np.zeros((2, 2), np.int8), res)


def test_a_map_too_large_is_refused_before_any_work():
    huge = np.broadcast_to(np.int8(0), (MAX_CELLS // 1000 + 1, 1000))
    with pytest.raises(ValueError, match="larger than"):
        OccupancyGrid(huge, 0.05)


def test_an_all_occupied_map_has_no_clearance_and_the_grid_is_read_only():
    grid = grid_from_array(np.ones((8, 8), bool), 0.1)
    assert np.all(grid.clearance(grid.cell_centres().reshape(-1, 2)) == 0.0)
    with pytest.raises(ValueError):
        grid.values[0, 0] = 0
    with pytest.raises(ValueError):
        grid.distance[0, 0] = 1.0


def test_stamps_and_staleness():
    static = grid_from_array(np.zeros((2, 2), bool), 0.1)
    assert not static.is_stale(1e9, 1.0)
    stamped = grid_from_array(np.zeros((2, 2), bool), 0.1, stamp=10.0)
    assert not stamped.is_stale(10.5, 1.0) and stamped.is_stale(11.5, 1.0)


def test_rasterised_shapes_cover_the_shapes():
    world = ShapeWorld((Disc(1.0, 1.0, 0.3), Box(2.0, 0.2, 2.4, 1.7)), (0.0, 0.0, 3.0, 2.0))
    grid = world.rasterise(0.05, unknown_is_occupied=False)
    rng = np.random.default_rng(1)
    pts = rng.uniform([0, 0], [3, 2], size=(4000, 2))
    # every point within a shape lies in a blocked cell; clearance never exceeds the truth
    assert np.all(grid.is_blocked(pts[world.distance(pts) == 0.0]))
    assert np.all(grid.clearance(pts) <= world.distance(pts) + 1e-9)
    assert world.distance(np.array([[1.0, 1.0], [1.0, 2.0]])).tolist() == pytest.approx([0.0, 0.7])


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="radius"):
        Disc(0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="x1 > x0"):
        Box(1.0, 0.0, 0.5, 1.0)
    with pytest.raises(ValueError, match="finite"):
        Disc(np.nan, 0.0, 1.0)
