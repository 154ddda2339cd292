"""Obstacle messages in: the map and scan subscriptions, converted off the control thread.

A map's clearance field costs most of a second for 4 million cells, so messages are turned into
layers on one background worker thread (numpy and scipy release the GIL: the control
timer keeps its pace meanwhile). The worker runs only the latest message of each source;
older ones still waiting are dropped. A finished layer goes to the
:class:`~mpteleop.ros2.world.WorldMonitor`, and the next control tick hands it to the
pruner.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np
from nav_msgs.msg import OccupancyGrid as GridMsg
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import LaserScan

from mpteleop.ros2.convert import seconds
from mpteleop.ros2.world import WorldMonitor, scan_grid
from mpteleop.ros2.world_msgs import grid_from_msg, rays_from_scan_msg
from mpteleop.world.grid import OccupancyGrid

__all__ = [
    "MAP_QOS",
    "SCAN_QOS",
    "LatestWorker",
    "Refused",
    "WorldInput",
    "map_layer",
    "scan_layer",
]

#: Maps: reliable, latest only, transient local (map_server's and Nav2 costmaps' latched map).
MAP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: Scans: the sensor-data profile (best effort, keep last 5, volatile).
SCAN_QOS = qos_profile_sensor_data

#: The robot's odometry pose: position (3,) m and yaw rad (``OdometryVehicle.latest_pose``).
Pose = tuple[np.ndarray, float]


class Refused(ValueError):
    """A message that cannot be used; ``level`` is its diagnostic level (warn or error)."""

    def __init__(self, message: str, level: str = "error") -> None:
        super().__init__(message)
        self.level = level


def map_layer(msg: GridMsg, monitor: WorldMonitor) -> OccupancyGrid:
    """The layer of a ``nav_msgs/OccupancyGrid``; :class:`Refused` says why it cannot be used.

    Refused: another frame than the odometry frame (checked before any conversion), a
    message :func:`~mpteleop.ros2.world_msgs.grid_from_msg` rejects (e.g. more than
    ``MAX_CELLS`` cells), or a map with no free cell.
    """
    problem = monitor.frame_problem("map", msg.header.frame_id)
    if problem:
        raise Refused(problem)
    try:
        grid = grid_from_msg(msg, **monitor.settings.grid_options)
    except ValueError as exc:
        raise Refused(f"map refused: {exc}") from None
    if grid.blocked.all():
        raise Refused(
            f"map refused: all {grid.values.size} cells are blocked (occupied, or unknown "
            "with world.unknown_is_occupied)"
        )
    return grid


def scan_layer(msg: LaserScan, monitor: WorldMonitor, pose: Pose | None) -> OccupancyGrid:
    """The local grid (odometry frame) of a ``sensor_msgs/LaserScan``.

    ``pose`` is the robot's fresh odometry pose at receipt (None: none), used for a scan
    in the base frame. Refused: another frame, a base-frame scan without fresh odometry
    (level warn), bad fields, or no valid reading.
    """
    frame = msg.header.frame_id
    problem = monitor.frame_problem("scan", frame)
    if problem:
        raise Refused(problem)
    sensor = (0.0, 0.0, 0.0)
    if monitor.needs_pose(frame):
        if pose is None:
            raise Refused(f"scan refused: no fresh odometry to place a scan in {frame!r}", "warn")
        position, yaw = pose
        sensor = (float(position[0]), float(position[1]), float(yaw))
    try:
        hits, clear = rays_from_scan_msg(msg)
        return scan_grid(hits, clear, frame, seconds(msg.header.stamp), monitor.settings, sensor)
    except ValueError as exc:
        raise Refused(f"scan refused: {exc}") from None


class LatestWorker:
    """One daemon thread that runs the latest job of each key, in the order keys came.

    Parameters
    ----------
    on_error : callable (key, exception)
        Called (on the worker thread) when a job raises.
    """

    def __init__(self, on_error: Callable[[str, Exception], None]) -> None:
        self._on_error = on_error
        self._jobs: dict[str, Callable[[], None]] = {}
        self._cv = threading.Condition()
        self._closed = False
        self._busy = False
        self._thread = threading.Thread(target=self._run, name="mpteleop-world", daemon=True)
        self._thread.start()

    def submit(self, key: str, job: Callable[[], None]) -> None:
        """Run ``job`` soon, replacing a job of ``key`` still waiting."""
        with self._cv:
            self._jobs.pop(key, None)
            self._jobs[key] = job
            self._cv.notify()

    def idle(self) -> bool:
        """Whether no job is waiting or running."""
        with self._cv:
            return not self._jobs and not self._busy

    def close(self, timeout: float = 2.0) -> None:
        """Drop waiting jobs and stop the thread (waits up to ``timeout`` s for a running one)."""
        with self._cv:
            self._closed = True
            self._jobs.clear()
            self._cv.notify()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._jobs and not self._closed:
                    self._cv.wait()
                if self._closed:
                    return
                key = next(iter(self._jobs))
                job = self._jobs.pop(key)
                self._busy = True
            try:
                job()
            except Exception as exc:  # noqa: BLE001 - reported; the worker must live on
                self._on_error(key, exc)
            finally:
                with self._cv:
                    self._busy = False


class WorldInput:
    """Subscribes to the enabled ``world.*_topic`` and feeds ``monitor`` their layers.

    Parameters
    ----------
    node : rclpy.node.Node
    monitor : WorldMonitor
    pose : callable () -> (position, yaw) or None
        The robot's fresh odometry pose (``OdometryVehicle.latest_pose``).
    clock : callable () -> float
        The node's clock, s.
    """

    def __init__(self, node, monitor: WorldMonitor, pose: Callable[[], Pose | None], clock):
        self.monitor = monitor
        self._pose = pose
        self._clock = clock
        self._log = node.get_logger()
        self._ok = dict.fromkeys(monitor.settings.topics, False)
        self.worker = LatestWorker(self._on_error)
        topics = monitor.settings.topics
        if "map" in topics:
            node.create_subscription(GridMsg, topics["map"], self._on_map, MAP_QOS)
        if "scan" in topics:
            node.create_subscription(LaserScan, topics["scan"], self._on_scan, SCAN_QOS)

    def _on_map(self, msg: GridMsg) -> None:
        receipt = self._clock()
        self.worker.submit("map", lambda: self._take("map", msg, receipt, None))

    def _on_scan(self, msg: LaserScan) -> None:
        receipt, pose = self._clock(), self._pose()  # the pose when the scan arrived
        self.worker.submit("scan", lambda: self._take("scan", msg, receipt, pose))

    def _take(self, source: str, msg, receipt: float, pose: Pose | None) -> None:
        try:
            if source == "map":
                grid = map_layer(msg, self.monitor)
            else:
                grid = scan_layer(msg, self.monitor, pose)
        except Refused as exc:
            self.monitor.refuse(source, str(exc), receipt, exc.level)
            self._ok[source] = False
            self._log.warning(str(exc), throttle_duration_sec=5.0)
            return
        self.monitor.accept(source, grid, receipt, seconds(msg.header.stamp))
        if not self._ok[source]:
            self._ok[source] = True
            h, w = grid.shape
            self._log.info(
                f"{source} taken: {w} x {h} cells of {grid.resolution:g} m in {grid.frame!r}"
            )

    def _on_error(self, source: str, exc: Exception) -> None:
        problem = f"{source} refused: internal error {type(exc).__name__}: {exc}"
        self.monitor.refuse(source, problem, self._clock())
        self._ok[source] = False
        self._log.error(problem)

    def close(self) -> None:
        """Stop the worker thread."""
        self.worker.close()
