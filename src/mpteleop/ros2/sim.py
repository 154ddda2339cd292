"""A kinematic robot for demos and tests: velocity commands in, odometry (and TF) out.

The robot integrates the latest body-frame command ``(v_x, omega, v_z)`` exactly (a
unicycle arc plus vertical motion) at ``rate_hz``, stops when no command arrived for
``cmd_timeout_s``, and publishes ``nav_msgs/Odometry`` on ``odom``
(``odom_frame`` → ``base_frame``) and, where the ``tf2_msgs`` message package is
installed, the same transform on ``/tf``.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from mpteleop.ros2 import convert

SIM_NODE_NAME = "mpteleop_sim_robot"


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
    """

    def __init__(self, cli_args: list[str] | None = None, *, stamped: bool | None = None):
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
            self.get_logger().info("tf2_msgs is not installed: no TF, odometry only")
        else:
            self._tf_type = TFMessage
            self.tf_pub = self.create_publisher(TFMessage, "/tf", 10)
        self.create_timer(1.0 / self.rate_hz, self._on_timer)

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
