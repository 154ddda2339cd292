"""The simulated range sensor: rays cast against discs and boxes."""

import math

import numpy as np
import pytest

from mpteleop.world import cast_rays, grid_from_points, scan_angles, scan_rays
from mpteleop.world.shapes import Box, Disc, ShapeWorld

WORLD = ShapeWorld(
    (Disc(3.0, 0.0, 1.0), Box(-2.0, -1.0, -1.0, 1.0), Disc(0.0, 4.0, 0.5)),
    (-6.0, -6.0, 6.0, 6.0),
)


def test_ranges_along_the_axes_are_exact():
    ranges = cast_rays(WORLD, (0.0, 0.0, 0.0), [0.0, math.pi, math.pi / 2, -math.pi / 2], 10.0)
    np.testing.assert_allclose(ranges[:3], [2.0, 1.0, 3.5], atol=1e-12)
    assert ranges[3] == np.inf  # nothing below the sensor: no return


def test_every_hit_lies_on_a_shape_and_the_ray_before_it_is_free():
    angles, _ = scan_angles(720)
    pose = (0.3, -0.7, 0.4)
    ranges = cast_rays(WORLD, pose, angles, 8.0)
    hit = np.isfinite(ranges)
    assert hit.sum() > 100 and (~hit).sum() > 100
    heading = angles[hit] + pose[2]
    ends = np.array(pose[:2]) + ranges[hit, None] * np.stack((np.cos(heading), np.sin(heading)), -1)
    np.testing.assert_allclose(WORLD.distance(ends), 0.0, atol=1e-9)
    before = np.array(pose[:2]) + (ranges[hit, None] - 1e-6) * np.stack(
        (np.cos(heading), np.sin(heading)), -1
    )
    assert np.all(WORLD.distance(before) > 0.0)
    # a ray with no return stays clear of every shape up to range_max
    far = angles[~hit][::50] + pose[2]
    t = np.linspace(0.0, 8.0, 400)[:, None, None]
    samples = np.array(pose[:2]) + t * np.stack((np.cos(far), np.sin(far)), -1)
    assert np.all(WORLD.distance(samples) > 0.0)


def test_range_max_the_sensor_yaw_and_a_sensor_inside_a_shape():
    assert cast_rays(WORLD, (0.0, 0.0, 0.0), [0.0], 1.5)[0] == np.inf  # the disc is 2 m off
    # turned by π/2, the sensor's x axis points at the small disc (+y)
    assert cast_rays(WORLD, (0.0, 0.0, math.pi / 2), [0.0], 10.0)[0] == pytest.approx(3.5)
    np.testing.assert_array_equal(cast_rays(WORLD, (3.0, 0.2, 0.0), [0.0, 2.0], 10.0), 0.0)
    np.testing.assert_array_equal(cast_rays(WORLD, (-1.5, 0.0, 0.0), [0.0, 2.0], 10.0), 0.0)
    empty = ShapeWorld((), (-1.0, -1.0, 1.0, 1.0))
    assert np.all(cast_rays(empty, (0.0, 0.0, 0.0), [0.0, 1.0], 5.0) == np.inf)


def test_a_ray_cast_scan_marks_the_shapes_on_its_local_grid():
    angles, inc = scan_angles(720)
    pose = (0.5, 0.5, 0.0)
    ranges = cast_rays(WORLD, pose, angles, 4.0)
    hits, clear = scan_rays(ranges, angles[0], inc, 0.0, 4.0)
    grid = grid_from_points(hits, 0.05, 4.0, "odom", 0.0, pose=pose, clear=clear)
    centres = grid.cell_centres()
    signed = np.min([shape.distance(centres) for shape in WORLD.shapes], axis=0)
    half_diagonal = 0.05 / math.sqrt(2) + 1e-9
    # a free cell (a ray crossed it) reaches outside every shape, and an occupied one
    # (a hit in it) meets a shape
    assert np.all(signed[grid.values == 0] > -half_diagonal)
    occupied = grid.values == 100
    assert occupied.sum() > 50 and np.all(np.abs(signed[occupied]) <= half_diagonal)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: scan_angles(1), "n_rays"),
        (lambda: scan_angles(4, 1.0, 0.5), "angle_max"),
        (lambda: cast_rays(WORLD, (0.0, 0.0, 0.0), [[0.0]], 1.0), "1-D"),
        (lambda: cast_rays(WORLD, (0.0, 0.0, 0.0), [math.nan], 1.0), "finite"),
        (lambda: cast_rays(WORLD, (0.0, 0.0, 0.0), [0.0], 0.0), "range_max"),
    ],
)
def test_bad_arguments_are_refused(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_scan_angles_cover_a_turn_or_a_span():
    angles, inc = scan_angles(4)
    np.testing.assert_allclose(angles, [-math.pi, -math.pi / 2, 0.0, math.pi / 2])
    assert inc == pytest.approx(math.pi / 2)
    angles, inc = scan_angles(3, -1.0, 1.0)
    np.testing.assert_allclose(angles, [-1.0, 0.0, 1.0])
