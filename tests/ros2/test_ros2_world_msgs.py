"""Occupancy grid and laser scan messages (the message packages are needed, no ROS graph)."""

import math

import numpy as np
import pytest

pytest.importorskip("nav_msgs.msg", reason="ROS 2 messages not installed: pip install -e '.[ros2]'")
pytest.importorskip("sensor_msgs.msg", reason="ROS 2 messages not installed")

from geometry_msgs.msg import Quaternion
from nav_msgs.msg import OccupancyGrid as GridMsg
from sensor_msgs.msg import LaserScan

from mpteleop.ros2 import world_msgs
from mpteleop.ros2.convert import seconds
from mpteleop.world import OccupancyGrid, grid_from_points, load_map, save_map


def sample_grid(yaw=0.0, res=0.05, stamp=12.25):
    values = np.random.default_rng(1).choice(np.int8([-1, 0, 37, 100]), size=(7, 11))
    return OccupancyGrid(values, res, (1.5, -2.25, yaw), "map", stamp=stamp)


def same_grid(a, b, yaw_tol=0.0):
    np.testing.assert_array_equal(a.values, b.values)
    assert a.resolution == b.resolution and a.frame == b.frame and a.stamp == b.stamp
    assert a.origin[:2] == b.origin[:2]
    assert a.origin[2] == pytest.approx(b.origin[2], abs=yaw_tol)
    assert (a.occupied_threshold, a.unknown_is_occupied) == (
        b.occupied_threshold,
        b.unknown_is_occupied,
    )


def test_grid_message_round_trip_is_identical():
    grid = sample_grid()
    msg = world_msgs.grid_to_msg(grid)
    assert (msg.info.width, msg.info.height) == (11, 7) and msg.header.frame_id == "map"
    assert seconds(msg.header.stamp) == 12.25 and seconds(msg.info.map_load_time) == 12.25
    # row-major, row 0 (lowest y) first
    assert msg.data[1] == grid.values[0, 1] and msg.data[11] == grid.values[1, 0]
    same_grid(world_msgs.grid_from_msg(msg), grid)


@pytest.mark.parametrize("yaw", [0.3, -2.0, math.pi - 1e-9])
def test_round_trip_through_the_wire(yaw):
    from rclpy.serialization import deserialize_message, serialize_message

    grid = sample_grid(yaw=yaw, res=0.05)
    wire = deserialize_message(serialize_message(world_msgs.grid_to_msg(grid)), GridMsg)
    assert wire.info.resolution != 0.05  # a float32 on the wire…
    same_grid(world_msgs.grid_from_msg(wire), grid, yaw_tol=1e-12)  # …read back as 0.05


def test_map_file_to_message_and_back(tmp_path):
    mask = np.zeros((5, 8), dtype=bool)
    mask[2, 3:] = True
    grid = OccupancyGrid(np.where(mask, 100, -1).astype(np.int8), 0.1, (0.0, 1.0, 0.0))
    save_map(grid, tmp_path / "m.yaml")
    loaded = load_map(tmp_path / "m.yaml", stamp=0.0)  # a message always carries a stamp
    same_grid(world_msgs.grid_from_msg(world_msgs.grid_to_msg(loaded)), loaded)


def test_options_and_explicit_stamp():
    msg = world_msgs.grid_to_msg(sample_grid(), stamp=3.5)
    grid = world_msgs.grid_from_msg(msg, unknown_is_occupied=False, occupied_threshold=30)
    assert grid.stamp == 3.5 and not grid.unknown_is_occupied and grid.occupied_threshold == 30


def bad(msg, *fields):
    with pytest.raises(ValueError) as info:
        world_msgs.grid_from_msg(msg)
    text = str(info.value)
    assert text.startswith("OccupancyGrid message")
    for field in fields:
        assert field in text, text


def test_bad_grid_messages_name_the_field():
    make = lambda: world_msgs.grid_to_msg(sample_grid())  # noqa: E731
    msg = make()
    msg.info.width = 0
    bad(msg, "info.width", "0 x 7")
    msg = make()
    msg.info.height = 8
    bad(msg, "data has 77 values", "88")
    msg = make()
    msg.data = msg.data[:-1]
    bad(msg, "data has 76")
    msg = make()
    msg.header.frame_id = ""
    bad(msg, "header.frame_id")
    for res in (0.0, -0.05, math.nan, math.inf):
        msg = make()
        msg.info.resolution = res
        bad(msg, "info.resolution")
    msg = make()
    msg.info.origin.position.y = math.nan
    bad(msg, "info.origin.position")
    msg = make()
    msg.info.origin.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)
    bad(msg, "info.origin.orientation", "non-zero")
    msg = make()
    msg.data[3] = -5
    bad(msg, "[-1, 100]")
    msg = make()
    msg.info.width, msg.info.height = 20_000, 10_000
    bad(msg, "100,000,000")


@pytest.mark.parametrize("axis", ["x", "y"])
def test_a_tilted_grid_is_refused(axis):
    msg = world_msgs.grid_to_msg(sample_grid())
    half = 0.05  # roll or pitch of 0.1 rad
    q = {"x": 0.0, "y": 0.0, "z": 0.0, "w": math.cos(half), axis: math.sin(half)}
    msg.info.origin.orientation = Quaternion(**q)
    bad(msg, "roll or pitch", "0.1 rad")
    q[axis] = 1e-9  # rounding noise is planar
    msg.info.origin.orientation = Quaternion(**q)
    assert world_msgs.grid_from_msg(msg).origin[2] == pytest.approx(0.0)


def scan_msg(ranges, angle_min=-math.pi / 2, increment=math.pi / 4, **fields):
    msg = LaserScan(angle_min=angle_min, angle_increment=increment, range_min=0.1, range_max=4.0)
    msg.angle_max = angle_min + increment * (len(ranges) - 1)
    msg.header.frame_id = "laser"
    msg.ranges = [float(r) for r in ranges]
    for key, value in fields.items():
        setattr(msg, key, value)
    return msg


def test_scan_message_points_and_clear_rays():
    msg = scan_msg([1.0, math.nan, math.inf, -math.inf, 5.0])
    hits = world_msgs.points_from_scan_msg(msg)
    np.testing.assert_allclose(hits, [[0.0, -1.0]], atol=1e-6)
    hits, ends = world_msgs.rays_from_scan_msg(msg)
    np.testing.assert_allclose(ends, [[4.0, 0.0]], atol=1e-6)  # the +inf reading at 0 rad
    grid = grid_from_points(hits, 0.1, 5.0, "laser", 0.0, clear=ends)
    assert grid.is_blocked(np.array([0.0, -1.0])) and not grid.is_blocked(np.array([3.0, 0.0]))


def test_empty_scan_message_gives_an_all_unknown_grid():
    msg = scan_msg([])
    msg.angle_max = msg.angle_min
    hits = world_msgs.points_from_scan_msg(msg)
    assert hits.shape == (0, 2)
    assert (grid_from_points(hits, 0.1, 1.0, "laser", 0.0).values == -1).all()


def test_driver_off_by_one_angle_max_is_accepted():
    msg = scan_msg([1.0] * 5)
    msg.angle_max = msg.angle_min + 5 * msg.angle_increment
    assert world_msgs.points_from_scan_msg(msg).shape == (5, 2)


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"intensities": [1.0, 2.0]}, "2 intensities for 5 ranges"),
        ({"angle_max": math.pi}, "5 ranges"),
        ({"angle_increment": 0.0}, "angle_increment must be non-zero"),
        ({"angle_increment": math.nan}, "angle_increment must be finite"),
        ({"range_max": 0.05}, "range_max"),
        ({"range_max": math.inf}, "range_max must be finite"),
    ],
)
def test_bad_scan_messages_are_refused(fields, match):
    msg = scan_msg([1.0] * 5)
    for key, value in fields.items():
        setattr(msg, key, value)
    with pytest.raises(ValueError, match=match) as info:
        world_msgs.points_from_scan_msg(msg)
    assert str(info.value).startswith("LaserScan message")
