"""Occupancy grids and laser scans to and from ROS 2 messages.

Needs ``nav_msgs`` and ``sensor_msgs`` (the ``ros2`` extra) but no running ROS graph. The
message-free parts are in :mod:`mpteleop.world` (``OccupancyGrid``, ``scan_rays``).
"""

from __future__ import annotations

import array
import math

import numpy as np
from nav_msgs.msg import OccupancyGrid as GridMsg
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Header

from mpteleop.ros2.convert import quaternion_to_yaw, seconds, time_msg, yaw_to_quaternion
from mpteleop.world.grid import MAX_CELLS, OccupancyGrid
from mpteleop.world.scan import scan_rays

__all__ = [
    "grid_from_msg",
    "grid_to_msg",
    "points_from_scan_msg",
    "rays_from_scan_msg",
    "scan_msg",
]

#: Largest tilt of a grid's origin orientation taken as planar, rad.
PLANAR_TOLERANCE = 1e-6


def _float32(value: float) -> float:
    """The shortest decimal of the float32 nearest ``value`` (what the wire carries)."""
    return float(str(np.float32(value)))


def grid_from_msg(msg: GridMsg, **options) -> OccupancyGrid:
    """``nav_msgs/OccupancyGrid`` → :class:`OccupancyGrid`.

    ``header.frame_id`` is the frame, ``header.stamp`` the stamp (s), ``info.origin`` the
    origin (x, y and the yaw of its quaternion; z is ignored). ``info.resolution`` is a
    float32: it is read as the shortest decimal of that float32 (0.05, not
    0.0500000007). ``options`` are ``occupied_threshold`` and ``unknown_is_occupied``.

    Raises ValueError naming the field for an empty frame, a zero width or height, data
    whose length is not width·height, more than ``MAX_CELLS`` cells, a resolution that is
    not positive, a non-finite origin, a zero quaternion or one that tilts the grid out
    of the xy plane (roll or pitch), or values outside [−1, 100].
    """
    where = "OccupancyGrid message"
    info = msg.info
    width, height = int(info.width), int(info.height)
    if width == 0 or height == 0:
        raise ValueError(
            f"{where}: info.width and info.height must be >= 1, got {width} x {height}"
        )
    if width * height > MAX_CELLS:
        raise ValueError(
            f"{where}: info.width x info.height = {width} x {height} cells, more than the "
            f"{MAX_CELLS:,} accepted"
        )
    data = np.asarray(msg.data)
    if data.dtype != np.int8:
        data = np.asarray(msg.data, dtype=np.int64)
    if data.size != width * height:
        raise ValueError(
            f"{where}: data has {data.size} values, info.width x info.height = "
            f"{width} x {height} = {width * height}"
        )
    if not msg.header.frame_id:
        raise ValueError(f"{where}: header.frame_id is empty")
    resolution = float(info.resolution)
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"{where}: info.resolution must be > 0 m, got {resolution!r}")
    pos, q = info.origin.position, info.origin.orientation
    if not (math.isfinite(pos.x) and math.isfinite(pos.y)):
        raise ValueError(f"{where}: info.origin.position is not finite: ({pos.x}, {pos.y})")
    try:
        yaw = quaternion_to_yaw(q)
    except ValueError as exc:
        raise ValueError(f"{where}: info.origin.orientation: {exc}") from None
    tilt = 2.0 * math.asin(min(1.0, math.sqrt((q.x * q.x + q.y * q.y) / _norm2(q))))
    if tilt > PLANAR_TOLERANCE:
        raise ValueError(
            f"{where}: info.origin.orientation tilts the grid {tilt:.3g} rad out of the xy "
            "plane (roll or pitch); an occupancy grid must lie in the plane"
        )
    values = data.reshape(height, width)
    try:
        return OccupancyGrid(
            values,
            _float32(resolution),
            (float(pos.x), float(pos.y), yaw),
            msg.header.frame_id,
            stamp=seconds(msg.header.stamp),
            **options,
        )
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _norm2(q) -> float:
    return q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w


def grid_to_msg(grid: OccupancyGrid, stamp: float | None = None) -> GridMsg:
    """:class:`OccupancyGrid` → ``nav_msgs/OccupancyGrid`` stamped ``stamp`` s.

    ``stamp`` defaults to ``grid.stamp``; it is also the map load time. Rows are written
    in order (row 0, lowest y, first), as the message wants.
    """
    t = time_msg((grid.stamp or 0.0) if stamp is None else float(stamp))
    msg = GridMsg(header=Header(stamp=t, frame_id=grid.frame))
    info = msg.info
    info.map_load_time = t
    info.resolution = grid.resolution
    info.height, info.width = grid.shape
    x, y, yaw = grid.origin
    info.origin.position.x, info.origin.position.y = x, y
    info.origin.orientation = yaw_to_quaternion(yaw)
    msg.data = array.array("b", grid.values.tobytes())
    return msg


def _check_scan(msg: LaserScan) -> None:
    n = len(msg.ranges)
    if len(msg.intensities) not in (0, n):
        raise ValueError(
            f"LaserScan message: {len(msg.intensities)} intensities for {n} ranges "
            "(need as many, or none)"
        )
    inc, a0, a1 = msg.angle_increment, msg.angle_min, msg.angle_max
    if n < 2 or not (math.isfinite(inc) and inc != 0 and math.isfinite(a0 + a1)):
        return  # scan_rays names the bad field
    steps = (a1 - a0) / inc
    if abs(steps - (n - 1)) > 1.0 + 1e-3:  # one step of slack: drivers differ on the end
        raise ValueError(
            f"LaserScan message: {n} ranges, but angle_min {a0:.6g} to angle_max {a1:.6g} "
            f"by angle_increment {inc:.6g} is {steps + 1:.6g} readings"
        )


def rays_from_scan_msg(msg: LaserScan) -> tuple[np.ndarray, np.ndarray]:
    """``sensor_msgs/LaserScan`` → hits (N, 2) and clear-ray ends (M, 2), m.

    Both in the sensor frame (``header.frame_id``); see :func:`mpteleop.world.scan_rays`.
    Raises ValueError for intensities neither empty nor one per range, a range count
    that does not match the angles (one step of slack), or bad angle or range fields.
    """
    _check_scan(msg)
    try:
        return scan_rays(
            np.asarray(msg.ranges, dtype=np.float64),
            msg.angle_min,
            msg.angle_increment,
            msg.range_min,
            msg.range_max,
        )
    except ValueError as exc:
        raise ValueError(f"LaserScan message: {exc}") from None


def points_from_scan_msg(msg: LaserScan) -> np.ndarray:
    """``sensor_msgs/LaserScan`` → its points (N, 2), m, sensor frame (``header.frame_id``).

    NaN, ±inf and out-of-range readings give no point (see :func:`rays_from_scan_msg`
    for the clear rays of +inf readings).
    """
    return rays_from_scan_msg(msg)[0]


def scan_msg(
    ranges,
    angle_min: float,
    angle_increment: float,
    range_min: float,
    range_max: float,
    *,
    frame: str,
    stamp: float,
    scan_time: float = 0.0,
) -> LaserScan:
    """A ``sensor_msgs/LaserScan`` of ``ranges`` (N,) m (+inf: no return), stamped ``stamp`` s.

    Angles in rad; ``scan_time`` s between scans (0: unknown). All readings are taken at
    once (``time_increment`` 0), as a simulated sensor takes them.
    """
    r = np.asarray(ranges, dtype=np.float32).reshape(-1)
    msg = LaserScan(header=Header(stamp=time_msg(float(stamp)), frame_id=frame))
    msg.angle_min = float(angle_min)
    msg.angle_increment = float(angle_increment)
    msg.angle_max = float(angle_min + angle_increment * (r.size - 1))
    msg.range_min, msg.range_max = float(range_min), float(range_max)
    msg.scan_time = float(scan_time)
    msg.ranges = array.array("f", r.tobytes())
    return msg
