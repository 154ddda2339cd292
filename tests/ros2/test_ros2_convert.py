"""Message conversions (the message packages are needed, no ROS graph is started)."""

import math

import numpy as np
import pytest

pytest.importorskip(
    "geometry_msgs.msg", reason="ROS 2 messages not installed: pip install -e '.[ros2]'"
)
pytest.importorskip("visualization_msgs.msg", reason="ROS 2 messages not installed")
pytest.importorskip("diagnostic_msgs.msg", reason="ROS 2 messages not installed")

from geometry_msgs.msg import Quaternion

from mpteleop.ros2 import convert
from mpteleop.ros2.sim import integrate


@pytest.mark.parametrize("yaw", [0.0, 0.3, -2.0, math.pi - 1e-9, 3.0])
def test_yaw_quaternion_round_trip(yaw):
    q = convert.yaw_to_quaternion(yaw)
    assert convert.quaternion_to_yaw(q) == pytest.approx(math.atan2(math.sin(yaw), math.cos(yaw)))
    scaled = Quaternion(x=q.x * 3, y=q.y * 3, z=q.z * 3, w=q.w * 3)  # need not be unit
    assert convert.quaternion_to_yaw(scaled) == pytest.approx(convert.quaternion_to_yaw(q))


def test_bad_quaternion_is_refused():
    with pytest.raises(ValueError, match="non-zero"):
        convert.quaternion_to_yaw(Quaternion(x=0.0, y=0.0, z=0.0, w=0.0))
    with pytest.raises(ValueError):
        convert.quaternion_to_yaw(Quaternion(x=math.nan, y=0.0, z=0.0, w=1.0))


def test_twist_and_stamped_twist():
    t = convert.twist_msg(np.array([0.2, -0.5, 0.1]))
    assert (t.linear.x, t.angular.z, t.linear.z) == (0.2, -0.5, 0.1)
    ts = convert.twist_msg([0.2, -0.5, 0.1], stamped=True, stamp=12.25, frame="base_link")
    assert ts.header.frame_id == "base_link" and ts.twist.angular.z == -0.5
    assert convert.seconds(ts.header.stamp) == pytest.approx(12.25)


def test_path_markers_diagnostics_odometry():
    pos = np.c_[np.linspace(0, 1, 5), np.zeros(5), np.zeros(5)]
    path = convert.path_msg(pos, np.full(5, 0.5), stamp=1.0, frame="odom")
    assert len(path.poses) == 5 and path.header.frame_id == "odom"
    assert convert.quaternion_to_yaw(path.poses[2].pose.orientation) == pytest.approx(0.5)
    with pytest.raises(ValueError):
        convert.path_msg(pos, np.zeros(4), stamp=1.0, frame="odom")
    paths = np.random.default_rng(0).normal(size=(7, 4, 3))
    (marker,) = convert.available_markers(paths, stamp=1.0, frame="odom").markers
    assert len(marker.points) == 7 * 3 * 2  # 3 segments per path, 2 points per segment
    assert marker.points[1].x == pytest.approx(paths[0, 1, 0])
    d = convert.diagnostics_msg("n", "warn", "why", {"a": 0.5, "b": True}, stamp=2.0)
    (status,) = d.status
    assert status.level == status.WARN and status.message == "why"
    assert {kv.key: kv.value for kv in status.values} == {"a": "0.5", "b": "True"}
    with pytest.raises(ValueError):
        convert.diagnostics_msg("n", "fine", "", {}, stamp=0.0)
    odom = convert.odometry_msg(
        np.array([1.0, 2.0, 0.0]), 0.7, np.array([0.3, 0.1, 0.0]), stamp=3.0
    )
    position, yaw, v, w = convert.odometry_pose(odom)
    np.testing.assert_allclose(position, [1, 2, 0])
    assert yaw == pytest.approx(0.7) and v[0] == 0.3 and w == 0.1
    odom.pose.pose.position.x = math.nan
    with pytest.raises(ValueError, match="non-finite"):
        convert.odometry_pose(odom)


def test_sim_integration_is_exact_on_an_arc():
    # ten small steps equal one large one on a constant-curvature arc
    p, yaw = np.zeros(3), 0.0
    for _ in range(10):
        p, yaw = integrate(p, yaw, np.array([0.5, 1.0, 0.1]), 0.1)
    q, yaw1 = integrate(np.zeros(3), 0.0, np.array([0.5, 1.0, 0.1]), 1.0)
    np.testing.assert_allclose(p, q, atol=1e-12)
    np.testing.assert_allclose(q, [0.5 * math.sin(1.0), 0.5 * (1 - math.cos(1.0)), 0.1], atol=1e-12)
    assert yaw == pytest.approx(yaw1) == pytest.approx(1.0)
    straight, _ = integrate(np.zeros(3), 0.0, np.array([0.5, 0.0, 0.0]), 2.0)
    np.testing.assert_allclose(straight, [1.0, 0.0, 0.0])


def test_path_points_reads_back_a_path_message():
    pts = np.array([[0.0, 1.0, 0.5], [2.0, -1.0, 0.0], [3.0, 0.0, 1.0]])
    msg = convert.path_msg(pts, np.zeros(3), stamp=1.0, frame="map")
    back, frame = convert.path_points(msg)
    np.testing.assert_array_equal(back, pts)
    assert frame == "map"
    empty, _ = convert.path_points(
        convert.path_msg(np.zeros((0, 3)), np.zeros(0), stamp=0.0, frame="")
    )
    assert empty.shape == (0, 3)
