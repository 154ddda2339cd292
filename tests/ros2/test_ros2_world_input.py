"""Map and scan messages into layers, and the worker that converts them (no ROS graph)."""

import math
import threading
import time

import numpy as np
import pytest

pytest.importorskip("nav_msgs.msg", reason="ROS 2 messages not installed: pip install -e '.[ros2]'")
pytest.importorskip("rclpy", reason="ROS 2 not installed")

from nav_msgs.msg import OccupancyGrid as GridMsg

from mpteleop.ros2.params import build_config
from mpteleop.ros2.world import WorldMonitor, WorldSettings
from mpteleop.ros2.world_input import LatestWorker, Refused, map_layer, scan_layer
from mpteleop.ros2.world_msgs import grid_to_msg, rays_from_scan_msg, scan_msg
from mpteleop.world.grid import MAX_CELLS, OccupancyGrid


def _monitor(**values):
    cfg = build_config({"world.map_topic": "map", "world.scan_topic": "scan", **values})
    return WorldMonitor(WorldSettings.from_config(cfg))


def _map_msg(values, frame="odom", stamp=3.0):
    return grid_to_msg(
        OccupancyGrid(np.asarray(values, np.int8), 0.1, (-1.0, -1.0, 0.0), frame), stamp
    )


def _scan(ranges, frame="base_link", stamp=7.0, n=None):
    ranges = np.asarray(ranges, dtype=float)
    n = ranges.size if n is None else n
    inc = 2 * math.pi / max(n, 1)
    return scan_msg(ranges, -math.pi, inc, 0.05, 5.0, frame=frame, stamp=stamp)


def test_a_map_in_the_odometry_frame_becomes_a_layer_with_the_parameters_options():
    values = np.zeros((20, 20), np.int8)
    values[5, 5], values[6, 6], values[7, 7] = 100, 70, -1
    grid = map_layer(_map_msg(values), _monitor(**{"world.occupied_threshold": 80}))
    assert grid.frame == "odom" and grid.shape == (20, 20) and grid.stamp == 3.0
    assert grid.blocked[5, 5] and not grid.blocked[6, 6] and grid.blocked[7, 7]
    lax = map_layer(_map_msg(values), _monitor(**{"world.unknown_is_occupied": False}))
    assert not lax.blocked[7, 7] and lax.blocked[6, 6]


def test_a_map_in_another_frame_is_refused_before_it_is_converted():
    msg = GridMsg()
    msg.header.frame_id = "map"
    msg.info.width = msg.info.height = 10**6  # never converted: the frame is checked first
    with pytest.raises(Refused, match="frame 'map' is not the odometry frame 'odom'") as exc:
        map_layer(msg, _monitor())
    assert exc.value.level == "error"


def test_a_map_too_large_or_all_blocked_is_refused():
    msg = GridMsg()
    msg.header.frame_id = "odom"
    msg.info.resolution = 0.05
    msg.info.width, msg.info.height = 20_000, 20_000
    assert 20_000**2 > MAX_CELLS
    with pytest.raises(Refused, match="more than the"):
        map_layer(msg, _monitor())
    with pytest.raises(Refused, match="all 100 cells are blocked"):
        map_layer(_map_msg(np.full((10, 10), 100)), _monitor())
    with pytest.raises(Refused, match="all 100 cells are blocked"):  # unknown counts
        map_layer(_map_msg(np.full((10, 10), -1)), _monitor())


def test_a_base_frame_scan_is_turned_and_moved_with_the_odometry_pose():
    ranges = np.full(8, np.inf)
    ranges[4] = 1.0  # angle 0: 1 m ahead of the sensor
    pose = (np.array([2.0, 1.0, 0.0]), math.pi / 2)
    grid = scan_layer(_scan(ranges), _monitor(), pose)
    assert grid.frame == "odom" and grid.stamp == 7.0
    assert grid.is_blocked(np.array([[2.0, 2.0]]))[0]
    assert not grid.is_blocked(np.array([[2.0, 1.5]]))[0]
    # in the odometry frame the sensor is at the origin, whatever the robot's pose
    at_origin = scan_layer(_scan(ranges, frame="odom"), _monitor(), pose)
    assert at_origin.is_blocked(np.array([[1.0, 0.0]]))[0]
    assert not at_origin.is_blocked(np.array([[0.5, 0.0]]))[0]


def test_a_base_frame_scan_without_fresh_odometry_is_refused_as_a_warning():
    with pytest.raises(Refused, match="no fresh odometry") as exc:
        scan_layer(_scan(np.ones(8)), _monitor(), None)
    assert exc.value.level == "warn"


def test_nan_and_inf_ranges_give_no_hit_and_clear_rays():
    ranges = np.full(8, np.nan)
    ranges[4] = np.inf  # no return ahead: free to range_max
    ranges[0] = -np.inf  # too close to measure: nothing known
    grid = scan_layer(_scan(ranges, frame="odom"), _monitor(), None)
    assert not grid.is_blocked(np.array([[3.0, 0.0]]))[0]  # along the clear ray
    assert grid.is_blocked(np.array([[-3.0, 0.0]]))[0]  # behind: unknown, blocked
    assert not grid.blocked[grid.values == 0].any() and (grid.values == 100).sum() == 0


@pytest.mark.parametrize(
    "ranges", [np.full(16, np.nan), np.full(16, -np.inf), np.array([]), np.full(16, 9.0)]
)
def test_a_scan_with_no_valid_reading_is_refused(ranges):
    with pytest.raises(Refused, match="no valid reading"):
        scan_layer(_scan(ranges, frame="odom", n=16), _monitor(), None)


def test_bad_scan_fields_and_frames_are_refused():
    msg = _scan(np.ones(8), frame="odom")
    msg.angle_increment = 0.0
    with pytest.raises(Refused, match="scan refused: .*angle_increment"):
        scan_layer(msg, _monitor(), None)
    with pytest.raises(Refused, match="frame 'laser' is neither"):
        scan_layer(_scan(np.ones(8), frame="laser"), _monitor(), None)


def test_scan_msg_round_trips_through_the_ray_reader():
    ranges = np.array([1.0, np.inf, 2.5, np.nan])
    msg = scan_msg(ranges, -1.0, 0.5, 0.1, 4.0, frame="base_link", stamp=2.5, scan_time=0.1)
    assert msg.angle_max == pytest.approx(0.5) and msg.header.frame_id == "base_link"
    hits, clear = rays_from_scan_msg(msg)
    np.testing.assert_allclose(hits, [[math.cos(-1.0), math.sin(-1.0)], [2.5, 0.0]], atol=1e-6)
    np.testing.assert_allclose(clear, [[4.0 * math.cos(-0.5), 4.0 * math.sin(-0.5)]], atol=1e-6)


def test_the_worker_runs_the_latest_job_of_each_key():
    errors, done = [], []
    gate = threading.Event()
    worker = LatestWorker(lambda key, exc: errors.append((key, str(exc))))
    try:
        worker.submit("map", lambda: (gate.wait(5.0), done.append("map 1")))  # blocks it
        time.sleep(0.05)
        for k in range(5):  # only the last scan and the last map still waiting run
            worker.submit("scan", lambda k=k: done.append(f"scan {k}"))
            worker.submit("map", lambda k=k: done.append(f"map {k + 2}"))
        gate.set()
        end = time.monotonic() + 5.0
        while not worker.idle() and time.monotonic() < end:
            time.sleep(0.01)
        assert done == ["map 1", "scan 4", "map 6"]
        worker.submit("scan", lambda: 1 / 0)
        end = time.monotonic() + 5.0
        while not errors and time.monotonic() < end:
            time.sleep(0.01)
        assert errors == [("scan", "division by zero")]
        worker.submit("scan", lambda: done.append("after the error"))  # it lives on
        end = time.monotonic() + 5.0
        while done[-1] != "after the error" and time.monotonic() < end:
            time.sleep(0.01)
        assert done[-1] == "after the error"
    finally:
        worker.close()
    assert not worker._thread.is_alive()
