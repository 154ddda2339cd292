"""Laser scans: points, clear rays and the local grid built from them."""

import math

import numpy as np
import pytest

from mpteleop.world import scan as scan_module
from mpteleop.world.scan import grid_from_points, scan_points, scan_rays

R2 = math.sqrt(2.0)


def test_scan_points_drop_invalid_readings():
    inf, nan = math.inf, math.nan
    ranges = [1.0, nan, inf, -inf, 0.05, 11.0, 2.0, 10.0, 0.1]
    hits, ends = scan_rays(ranges, 0.0, math.pi / 2, 0.1, 10.0)
    angles = np.pi / 2 * np.array([0, 6, 7, 8])
    r = np.array([1.0, 2.0, 10.0, 0.1])  # range_min and range_max themselves are kept
    np.testing.assert_allclose(hits, np.c_[r * np.cos(angles), r * np.sin(angles)], atol=1e-12)
    np.testing.assert_allclose(ends, [[-10.0, 0.0]], atol=1e-12)  # the +inf reading at π
    np.testing.assert_array_equal(scan_points(ranges, 0.0, math.pi / 2, 0.1, 10.0), hits)


def test_clockwise_scan_and_float32_ranges():
    hits = scan_points(np.float32([1.0, 1.0]), 0.0, -math.pi / 2, 0.0, 5.0)
    np.testing.assert_allclose(hits, [[1.0, 0.0], [0.0, -1.0]], atol=1e-7)


def test_empty_scan_has_no_points():
    hits, ends = scan_rays([], 0.0, 0.01, 0.0, 1.0)
    assert hits.shape == ends.shape == (0, 2)
    assert scan_points([math.nan] * 5, 0.0, 0.01, 0.0, 1.0).shape == (0, 2)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (([1.0], 0.0, 0.0, 0.0, 1.0), "angle_increment must be non-zero"),
        (([1.0], 0.0, math.nan, 0.0, 1.0), "angle_increment must be finite"),
        (([1.0], 0.0, math.inf, 0.0, 1.0), "angle_increment must be finite"),
        (([1.0], math.nan, 0.1, 0.0, 1.0), "angle_min must be finite"),
        (([1.0], 0.0, 0.1, -0.1, 1.0), "range_min"),
        (([1.0], 0.0, 0.1, 1.0, 1.0), "range_max"),
        (([1.0], 0.0, 0.1, 0.0, math.inf), "range_max must be finite"),
        (([[1.0, 2.0]], 0.0, 0.1, 0.0, 1.0), "1-D"),
        ((["a"], 0.0, 0.1, 0.0, 1.0), "ranges"),
        (([True], 0.0, 0.1, 0.0, 1.0), "ranges"),
        (([1.0], 0.0, True, 0.0, 1.0), "angle_increment"),
    ],
)
def test_bad_scans_are_refused(args, match):
    with pytest.raises(ValueError, match=match):
        scan_rays(*args)


def circle_scan(radius, n=3600, range_max=5.0):
    angles = -math.pi + 2 * math.pi / n * np.arange(n)
    return scan_rays(np.full(n, radius), -math.pi, 2 * math.pi / n, 0.1, range_max), angles


@pytest.mark.parametrize("pose", [(0.0, 0.0, 0.0), (1.0, -2.0, 0.7)])
def test_circular_wall_is_occupied_at_its_radius_and_free_inside(pose):
    radius, res = 2.0, 0.05
    (hits, _), _ = circle_scan(radius)
    grid = grid_from_points(hits, res, 3.0, "odom", 4.5, pose=pose)
    assert grid.shape == (120, 120) and grid.frame == "odom" and grid.stamp == 4.5
    d = np.hypot(*(grid.cell_centres() - np.array(pose[:2])).transpose(2, 0, 1))
    v = grid.values
    half_diag = res / R2
    assert np.all(np.abs(d[v == 100] - radius) <= half_diag + 1e-9)
    assert np.all(v[d < radius - R2 * res] == 0)  # inside: free
    assert np.all(v[d > radius + R2 * res] == -1)  # behind the wall: unknown
    # the wall is closed: every cell the circle passes through near its centre is hit
    assert np.all(v[np.abs(d - radius) < 0.2 * res] == 100)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    world = np.c_[
        pose[0] + c * hits[:, 0] - s * hits[:, 1], pose[1] + s * hits[:, 0] + c * hits[:, 1]
    ]
    assert grid.is_blocked(world).all()
    assert not grid.is_blocked(np.array(pose[:2])) and grid.clearance(pose[:2]) > 1.8


def test_grid_geometry_is_centred_on_the_sensor():
    grid = grid_from_points(np.zeros((0, 2)), 0.1, 1.0, "map", 0.0, pose=(5.0, 3.0, math.pi / 2))
    assert grid.shape == (20, 20)
    np.testing.assert_allclose(grid.to_grid([5.0, 3.0]), [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(grid.origin, (6.0, 2.0, math.pi / 2), atol=1e-12)
    # half_width not a multiple of the resolution rounds up
    assert grid_from_points(np.zeros((0, 2)), 0.3, 1.0, "map", 0.0).shape == (8, 8)


def test_clear_rays_are_free_to_range_max_and_clipped_at_the_edge():
    (hits, ends), _ = circle_scan(math.inf, n=720, range_max=1.0)
    assert hits.shape == (0, 2) and ends.shape == (720, 2)
    grid = grid_from_points(hits, 0.05, 2.0, "base", 0.0, clear=ends)
    d = np.hypot(*grid.cell_centres().transpose(2, 0, 1))
    assert np.all(grid.values[d < 1.0 - 0.05] == 0)
    assert np.all(grid.values[d > 1.0 + 0.05] == -1)
    assert not (grid.values == 100).any()
    far = grid_from_points(hits, 0.05, 0.5, "base", 0.0, clear=ends)  # range_max beyond the grid
    assert np.all(far.values == 0)


def test_hits_outside_the_grid_clear_the_ray_to_the_edge():
    grid = grid_from_points([[5.0, 0.0]], 0.1, 1.0, "base", 0.0)
    assert not (grid.values == 100).any()
    np.testing.assert_array_equal(grid.values[10, 10:], 0)  # the row along +x from the sensor
    assert (grid.values == 0).sum() == 10


def test_occupied_wins_and_hit_cells_are_not_cleared():
    grid = grid_from_points([[2.0, 0.0], [1.02, 0.0]], 0.1, 3.0, "base", 0.0)
    row = grid.values[30]
    assert row[40] == 100 and row[50] == 100  # both hits, the near one on the far ray
    np.testing.assert_array_equal(row[30:40], 0)
    np.testing.assert_array_equal(row[41:50], 0)
    assert row[51] == -1


def test_without_free_rays_only_hits_are_known():
    (hits, ends), _ = circle_scan(1.0, n=360)
    grid = grid_from_points(hits, 0.1, 2.0, "base", 0.0, free_rays=False, clear=ends)
    assert set(np.unique(grid.values)) == {-1, 100}
    obstacles_only = grid_from_points(
        hits, 0.1, 2.0, "base", 0.0, free_rays=False, unknown_is_occupied=False
    )
    assert (
        not obstacles_only.is_blocked(np.zeros(2)) and obstacles_only.clearance(np.zeros(2)) > 0.7
    )


def test_no_points_gives_an_all_unknown_grid_that_blocks_everything():
    grid = grid_from_points(np.zeros((0, 2)), 0.1, 1.0, "base", 0.0)
    assert (grid.values == -1).all() and grid.blocked.all()
    assert grid.clearance(np.zeros(2)) == 0.0


def test_batched_tracing_gives_the_same_grid(monkeypatch):
    (hits, ends), _ = circle_scan(1.5, n=500, range_max=2.0)
    ends = ends[::3]
    reference = grid_from_points(hits, 0.05, 2.5, "b", 0.0, clear=ends).values
    monkeypatch.setattr(scan_module, "RAY_BATCH", 7)
    np.testing.assert_array_equal(
        grid_from_points(hits, 0.05, 2.5, "b", 0.0, clear=ends).values, reference
    )


def test_a_hit_at_the_sensor_is_its_cell():
    grid = grid_from_points([[0.0, 0.0]], 0.1, 0.5, "b", 0.0)
    assert grid.values[5, 5] == 100 and (grid.values == 100).sum() == 1


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"points": [[1.0, 2.0, 3.0]]}, "shape"),
        ({"points": [1.0, 2.0]}, "shape"),
        ({"points": [[math.nan, 0.0]]}, "finite"),
        ({"points": [["a", "b"]]}, "real numbers"),
        ({"clear": [[math.inf, 0.0]]}, "clear must be finite"),
        ({"resolution": 0.0}, "> 0"),
        ({"resolution": math.nan}, "resolution must be finite"),
        ({"half_width": -1.0}, "> 0"),
        ({"pose": (0.0, 0.0)}, "pose"),
        ({"pose": (0.0, math.nan, 0.0)}, "pose must be finite"),
        ({"frame": ""}, "frame"),
        ({"stamp": math.inf}, "stamp"),
        ({"half_width": 1e4, "resolution": 1e-3}, "100,000,000"),
    ],
)
def test_bad_grid_arguments_are_refused(kwargs, match):
    args = {
        "points": [[1.0, 0.0]],
        "resolution": 0.1,
        "half_width": 1.0,
        "frame": "b",
        "stamp": 0.0,
    }
    with pytest.raises(ValueError, match=match):
        grid_from_points(**{**args, **kwargs})
