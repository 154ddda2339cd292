"""Conversions between mpteleop's arrays and ROS 2 messages.

Needs the message packages (``geometry_msgs``, ``nav_msgs``, ``visualization_msgs``,
``diagnostic_msgs``, ``std_msgs``; the ``ros2`` extra) but no running ROS graph.
Conventions: ROS REP 103 (x forward, y left, z up; yaw counter-clockwise about z), times in
seconds as float here and ``builtin_interfaces/Time`` in messages.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (
    Point,
    PoseStamped,
    Quaternion,
    TransformStamped,
    Twist,
    TwistStamped,
)
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN, "error": DiagnosticStatus.ERROR}


def path_points(msg: PathMsg) -> tuple[np.ndarray, str]:
    """``nav_msgs/Path`` → its positions (N, 3), m, and its frame (header.frame_id)."""
    pts = np.array(
        [[ps.pose.position.x, ps.pose.position.y, ps.pose.position.z] for ps in msg.poses],
        dtype=float,
    ).reshape(-1, 3)
    return pts, msg.header.frame_id


def time_msg(t: float) -> Time:
    """Seconds (float, ≥ 0) → ``builtin_interfaces/Time``."""
    sec = math.floor(t)
    return Time(sec=int(sec), nanosec=min(round((t - sec) * 1e9), 999_999_999))


def seconds(stamp: Time) -> float:
    """``builtin_interfaces/Time`` → seconds."""
    return stamp.sec + 1e-9 * stamp.nanosec


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """Rotation by ``yaw`` rad about z as a unit quaternion."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Yaw (rad, in (−π, π]) of a quaternion (the z-y-x Euler angle about z).

    Raises ValueError for a non-finite or zero quaternion.
    """
    x, y, z, w = q.x, q.y, q.z, q.w
    n2 = x * x + y * y + z * z + w * w
    if not (math.isfinite(n2) and n2 > 0):
        raise ValueError(f"quaternion must be finite and non-zero, got {(x, y, z, w)}")
    # atan2 of the rotated x axis; both terms scale with |q|², so q need not be unit
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def twist_msg(
    command: np.ndarray, *, stamped: bool = False, stamp: float = 0.0, frame: str = ""
) -> Twist | TwistStamped:
    """Body-frame command ``(v_x, omega, v_z)`` (m/s, rad/s, m/s) → Twist (or TwistStamped)."""
    v_x, omega, v_z = (float(c) for c in np.asarray(command, dtype=float).reshape(3))
    twist = Twist()
    twist.linear.x, twist.linear.z, twist.angular.z = v_x, v_z, omega
    if not stamped:
        return twist
    return TwistStamped(header=Header(stamp=time_msg(stamp), frame_id=frame), twist=twist)


def path_msg(positions: np.ndarray, yaws: np.ndarray, *, stamp: float, frame: str) -> PathMsg:
    """Poses along a primitive: ``positions`` (M, 3) m, ``yaws`` (M,) rad → nav_msgs/Path."""
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    yaws = np.asarray(yaws, dtype=float).reshape(-1)
    if yaws.shape[0] != positions.shape[0]:
        raise ValueError(f"need one yaw per position, got {yaws.shape} and {positions.shape}")
    header = Header(stamp=time_msg(stamp), frame_id=frame)
    msg = PathMsg(header=header)
    for p, yaw in zip(positions, yaws, strict=True):
        pose = PoseStamped(header=header)
        pose.pose.position = Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
        pose.pose.orientation = yaw_to_quaternion(float(yaw))
        msg.poses.append(pose)
    return msg


def available_markers(
    paths: np.ndarray, *, stamp: float, frame: str, ns: str = "available"
) -> MarkerArray:
    """Candidate primitives ``paths`` (K, M, 3) m → one LINE_LIST marker (id 0 of ``ns``).

    K may be 0 (the marker then has no points: RViz clears it).
    """
    paths = np.asarray(paths, dtype=float).reshape(-1, *np.shape(paths)[-2:])
    marker = Marker(header=Header(stamp=time_msg(stamp), frame_id=frame), ns=ns, id=0)
    marker.type, marker.action = Marker.LINE_LIST, Marker.ADD
    marker.pose.orientation.w = 1.0
    marker.scale.x = 0.01  # line width, m
    marker.color = ColorRGBA(r=0.2, g=0.6, b=1.0, a=0.6)
    seg = np.stack([paths[:, :-1], paths[:, 1:]], axis=2).reshape(-1, 3)
    marker.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in seg]
    return MarkerArray(markers=[marker])


def diagnostics_msg(
    name: str,
    level: str,
    message: str,
    values: Mapping[str, object],
    *,
    stamp: float,
    hardware_id: str = "",
) -> DiagnosticArray:
    """One DiagnosticStatus (``level`` "ok", "warn" or "error") with key/value pairs.

    Floats are written with 6 significant digits, others with ``str``.
    """
    if level not in LEVELS:
        raise ValueError(f"level must be one of {tuple(LEVELS)}, got {level!r}")
    kvs = [
        KeyValue(key=k, value=f"{v:.6g}" if isinstance(v, float) else str(v))
        for k, v in values.items()
    ]
    status = DiagnosticStatus(
        level=LEVELS[level], name=name, message=message, hardware_id=hardware_id, values=kvs
    )
    return DiagnosticArray(header=Header(stamp=time_msg(stamp)), status=[status])


def odometry_pose(msg: Odometry) -> tuple[np.ndarray, float, np.ndarray, float]:
    """Odometry → position (3,) m, yaw rad, body-frame linear velocity (3,) m/s, yaw rate rad/s.

    Raises ValueError for non-finite values (the caller then ignores the message).
    """
    p = msg.pose.pose.position
    position = np.array([p.x, p.y, p.z], dtype=float)
    yaw = quaternion_to_yaw(msg.pose.pose.orientation)
    v = msg.twist.twist.linear
    velocity = np.array([v.x, v.y, v.z], dtype=float)
    yaw_rate = float(msg.twist.twist.angular.z)
    if not (np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))):
        raise ValueError("odometry has non-finite position or velocity")
    if not math.isfinite(yaw_rate):
        raise ValueError("odometry has a non-finite yaw rate")
    return position, yaw, velocity, yaw_rate


def odometry_msg(
    position: np.ndarray,
    yaw: float,
    command: np.ndarray,
    *,
    stamp: float,
    frame: str = "odom",
    child_frame: str = "base_link",
) -> Odometry:
    """Pose and body-frame twist ``command`` = (v_x, omega, v_z) → nav_msgs/Odometry."""
    msg = Odometry(header=Header(stamp=time_msg(stamp), frame_id=frame), child_frame_id=child_frame)
    msg.pose.pose.position = Point(x=float(position[0]), y=float(position[1]), z=float(position[2]))
    msg.pose.pose.orientation = yaw_to_quaternion(float(yaw))
    msg.twist.twist = twist_msg(command)
    return msg


def transform_msg(
    position: np.ndarray, yaw: float, *, stamp: float, frame: str, child_frame: str
) -> TransformStamped:
    """Pose → geometry_msgs/TransformStamped ``frame`` → ``child_frame`` (for TF)."""
    msg = TransformStamped(header=Header(stamp=time_msg(stamp), frame_id=frame))
    msg.child_frame_id = child_frame
    tr = msg.transform.translation
    tr.x, tr.y, tr.z = (float(v) for v in position)
    msg.transform.rotation = yaw_to_quaternion(float(yaw))
    return msg
