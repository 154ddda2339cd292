"""A kinematic robot for demos and tests: velocity commands in, odometry (and TF) out.

The robot integrates the latest body-frame command ``(v_x, omega, v_z)`` exactly (a
unicycle arc plus vertical motion) at ``rate_hz``, stops when no command arrived for
``cmd_timeout_s``, and publishes ``nav_msgs/Odometry`` on ``odom``
(``odom_frame`` → ``base_frame``) and, where the ``tf2_msgs`` message package is
installed, the same transform on ``/tf``.

In an obstacle scenario's world (``mpteleop ros2 --sim-world forest``) the robot starts at
the scenario's start pose, publishes the scenario's map as a ``nav_msgs/OccupancyGrid`` on
``map`` (in ``odom_frame``, transient local: published once), and a simulated
``sensor_msgs/LaserScan`` on ``scan`` (in ``base_frame``) cast against the true shapes
(:func:`mpteleop.world.cast_rays`). It does not stop at an obstacle: a robot within
``footprint_radius`` of a shape is reported (a throttled warning and a counter).
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid as GridMsg
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan

from mpteleop.ros2 import convert
from mpteleop.ros2.world_input import MAP_QOS
from mpteleop.ros2.world_msgs import grid_to_msg, scan_msg
from mpteleop.scenarios.scenario import Scenario, get_scenario
from mpteleop.validators import UsageError
from mpteleop.world.raycast import cast_rays, scan_angles

SIM_NODE_NAME = "mpteleop_sim_robot"
#: The simulated robot's parameters (``-p`` gives a value to every node in the process).
SIM_PARAMETERS = (
    "rate_hz",
    "cmd_timeout_s",
    "stamped",
    "odom_frame",
    "base_frame",
    "scan_rate_hz",
    "scan_rays",
    "scan_range_max",
    "footprint_radius",
)


def world_scenario(name: str) -> Scenario:
    """The obstacle scenario ``name`` (UsageError for an unknown one or one without a world)."""
    from mpteleop.platforms import get_platform

    worlds = get_platform("kinematic").obstacle_scenarios
    if name not in worlds:
        raise UsageError(f"--sim-world: no world {name!r}; valid: {', '.join(worlds)}")
    scenario = get_scenario(name)
    assert scenario.world is not None, name
    return scenario


def integrate(
    position: np.ndarray, yaw: float, command: np.ndarray, dt: float
) -> tuple[np.ndarray, float]:
    """Exact motion over ``dt`` s at constant body command ``(v_x, omega, v_z)``.

    Returns the new position (3,) m and yaw rad.
    """
    v, omega, v_z = (float(c) for c in command)
    dtheta = omega * dt
    # chord of the arc: v dt · sinc(dθ/2) along the mid-heading
    half = 0.5 * dtheta
    chord = v * dt * (math.sin(half) / half if abs(half) > 1e-9 else 1.0 - half * half / 6.0)
    heading = yaw + half
    new = np.asarray(position, dtype=float) + np.array(
        [chord * math.cos(heading), chord * math.sin(heading), v_z * dt]
    )
    return new, yaw + dtheta


class SimRobotNode(Node):
    """Kinematic robot node.

    Parameters (ROS)
    ----------------
    rate_hz : float, default=50.0
        Integration and odometry rate, Hz.
    cmd_timeout_s : float, default=0.5
        The robot stops when the last command is older, s.
    stamped : bool, default=False
        Subscribe to TwistStamped instead of Twist on ``cmd_vel``.
    odom_frame, base_frame : str
        Frames of the odometry and TF (``odom``, ``base_link``).
    scan_rate_hz, scan_rays, scan_range_max : float, int, float
        In a world: scan rate (10 Hz), rays over a full turn (720) and range (8 m).
    footprint_radius : float
        In a world: a robot this close to a shape is reported as colliding (0.2 m).

    Parameters
    ----------
    world : Scenario, optional
        An obstacle scenario: its world, map and start pose.
    """

    def __init__(
        self,
        cli_args: list[str] | None = None,
        *,
        stamped: bool | None = None,
        world: Scenario | None = None,
    ):
        super().__init__(SIM_NODE_NAME, cli_args=cli_args)

        def param(name, default, text):
            return self.declare_parameter(
                name, default, ParameterDescriptor(description=text, read_only=True)
            ).value

        self.rate_hz = float(param("rate_hz", 50.0, "integration and odometry rate, Hz"))
        self.cmd_timeout_s = float(
            param("cmd_timeout_s", 0.5, "stop after this long without a command, s")
        )
        default_stamped = False if stamped is None else stamped
        self.stamped = bool(param("stamped", default_stamped, "subscribe to TwistStamped"))
        self.odom_frame = param("odom_frame", "odom", "odometry frame")
        self.base_frame = param("base_frame", "base_link", "robot frame")
        if not (self.rate_hz > 0 and self.cmd_timeout_s > 0):
            raise ValueError("rate_hz and cmd_timeout_s must be > 0")
        self.position = np.zeros(3)
        self.yaw = 0.0
        self.scenario = world
        self.collisions = 0
        if world is not None:
            self._init_world(world, param)
        self.command = np.zeros(3)
        self._command_time = -math.inf
        self._last = None
        self.create_subscription(
            TwistStamped if self.stamped else Twist, "cmd_vel", self._on_cmd, 10
        )
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        try:  # TF needs tf2_msgs, which is not among the PyPI message wheels
            from tf2_msgs.msg import TFMessage
        except ImportError:
            self._tf_type = None
            self.get_logger().info(
                "tf2_msgs cannot be imported: no TF on /tf, odometry only (docs/ros2.md, TF)"
            )
        else:
            self._tf_type = TFMessage
            self.tf_pub = self.create_publisher(TFMessage, "/tf", 10)
        self.create_timer(1.0 / self.rate_hz, self._on_timer)

    def _init_world(self, scenario: Scenario, param) -> None:
        """Start pose, map (published once, latched) and scan timer of ``scenario``."""
        rate = float(param("scan_rate_hz", 10.0, "simulated scan rate, Hz"))
        n_rays = int(param("scan_rays", 720, "rays of the simulated scan over a full turn"))
        self.scan_range_max = float(param("scan_range_max", 8.0, "simulated scan range, m"))
        self.footprint_radius = float(
            param("footprint_radius", 0.2, "closer to a shape than this is a collision, m")
        )
        if not (rate > 0 and n_rays >= 2 and self.scan_range_max > 0):
            raise ValueError("scan_rate_hz and scan_range_max must be > 0, scan_rays >= 2")
        x, y, _ = scenario.start_position
        self.position = np.array([x, y, 0.0])
        self.yaw = float(scenario.start_yaw)
        self._angles, self._increment = scan_angles(n_rays)
        self.map_pub = self.create_publisher(GridMsg, "map", MAP_QOS)
        self.scan_pub = self.create_publisher(LaserScan, "scan", qos_profile_sensor_data)
        grid = scenario.map
        assert grid is not None
        msg = grid_to_msg(grid, stamp=self._now())  # the scenario's world is the odometry's
        msg.header.frame_id = self.odom_frame
        self.map_pub.publish(msg)
        self.create_timer(1.0 / rate, self._on_scan_timer)

    def _on_scan_timer(self) -> None:
        assert self.scenario is not None and self.scenario.world is not None
        pose = (float(self.position[0]), float(self.position[1]), self.yaw)
        ranges = cast_rays(self.scenario.world, pose, self._angles, self.scan_range_max)
        self.scan_pub.publish(
            scan_msg(
                ranges,
                float(self._angles[0]),
                self._increment,
                0.0,
                self.scan_range_max,
                frame=self.base_frame,
                stamp=self._now(),
            )
        )
        if float(self.scenario.world.distance(self.position[None, :2])[0]) < self.footprint_radius:
            self.collisions += 1
            self.get_logger().warning(
                f"the simulated robot touches an obstacle at ({pose[0]:.2f}, {pose[1]:.2f}) "
                f"({self.collisions} scans so far)",
                throttle_duration_sec=2.0,
            )

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_cmd(self, msg) -> None:
        twist = msg.twist if self.stamped else msg
        command = np.array([twist.linear.x, twist.angular.z, twist.linear.z], dtype=float)
        if np.all(np.isfinite(command)):
            self.command = command
            self._command_time = self._now()

    def _on_timer(self) -> None:
        now = self._now()
        if self._last is not None:
            if now - self._command_time > self.cmd_timeout_s:
                self.command = np.zeros(3)
            self.position, self.yaw = integrate(
                self.position, self.yaw, self.command, now - self._last
            )
        self._last = now
        self.odom_pub.publish(
            convert.odometry_msg(
                self.position,
                self.yaw,
                self.command,
                stamp=now,
                frame=self.odom_frame,
                child_frame=self.base_frame,
            )
        )
        if self._tf_type is not None:
            tf = convert.transform_msg(
                self.position,
                self.yaw,
                stamp=now,
                frame=self.odom_frame,
                child_frame=self.base_frame,
            )
            self.tf_pub.publish(self._tf_type(transforms=[tf]))
