"""The ROS 2 assistance node: Joy (or Twist) in, assisted velocity commands out.

Topics (relative names, so ``--ros-args -r`` remaps them and a namespace applies):

============================ ===================================== ===============================
topic                        type                                  QoS
============================ ===================================== ===============================
``joy`` (in)                 sensor_msgs/Joy                       best effort, keep last 1
``cmd_vel_in`` (in)          geometry_msgs/Twist                   best effort, keep last 1
``odom`` (in)                nav_msgs/Odometry                     best effort, keep last 1
``world.map_topic`` (in)     nav_msgs/OccupancyGrid                reliable, transient local, 1
``world.scan_topic`` (in)    sensor_msgs/LaserScan                 sensor data (best effort, 5)
``cmd_vel`` (out)            geometry_msgs/Twist or TwistStamped   reliable, volatile, keep last 10
``~/primitive`` (out)        nav_msgs/Path                         reliable, volatile, keep last 1
``~/available`` (out)        visualization_msgs/MarkerArray        reliable, volatile, keep last 1
``/diagnostics`` (out)       diagnostic_msgs/DiagnosticArray       reliable, volatile, keep last 10
============================ ===================================== ===============================

Best-effort subscriptions match both reliable and best-effort publishers and keep only
the latest message: an old stick position is never worth delivering late. The map and
scan subscriptions exist only when their ``world.*_topic`` parameter is set
(:mod:`mpteleop.ros2.world_input`).
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Joy
from visualization_msgs.msg import MarkerArray

from mpteleop.ros2 import convert
from mpteleop.ros2.inputs import map_joy, map_twist
from mpteleop.ros2.params import NODE_PARAMETERS, ParamSpec, build_config
from mpteleop.ros2.session import AssistSession
from mpteleop.ros2.vehicle import OdometryVehicle
from mpteleop.ros2.world_input import WorldInput
from mpteleop.validators import UsageError

NODE_NAME = "mpteleop"

#: Subscriptions: the latest message only, from reliable or best-effort publishers.
INPUT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
#: Velocity commands: reliable (as teleop_twist_joy, depth 10).
COMMAND_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: Visualisation: reliable, latest only.
VIZ_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
DIAGNOSTICS_QOS = COMMAND_QOS
#: The reference path: latched (a planner publishes it once), latest only.
PATH_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ROS descriptor of a parameter: description, range or choices, read-only."""
    # a float parameter also takes an integer (``scale_angular.yaw: 2`` in YAML); the
    # value is range-checked again by build_config, whatever its type
    d = ParameterDescriptor(
        description=spec.description,
        read_only=True,
        dynamic_typing=isinstance(spec.default, float),
    )
    if isinstance(spec.default, float) and (spec.low is not None or spec.high is not None):
        d.floating_point_range = [
            FloatingPointRange(
                from_value=float(spec.low if spec.low is not None else -1e308),
                to_value=float(spec.high if spec.high is not None else 1e308),
                step=0.0,
            )
        ]
    elif (
        isinstance(spec.default, int)
        and not isinstance(spec.default, bool)
        and (spec.low is not None or spec.high is not None)
    ):
        d.integer_range = [
            IntegerRange(
                from_value=int(spec.low if spec.low is not None else -(2**63)),
                to_value=int(spec.high if spec.high is not None else 2**63 - 1),
                step=1,
            )
        ]
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    elif spec.constraint:
        d.additional_constraints = spec.constraint
    return d


class AssistNode(Node):
    """Joystick → assistance (through :class:`mpteleop.env.TeleopEnv`) → ``cmd_vel``.

    Parameters
    ----------
    cli_args : list of str, optional
        ROS arguments for this node (``--ros-args ...``).
    defaults : dict, optional
        Defaults replacing those of :data:`NODE_PARAMETERS` (ROS arguments still win),
        e.g. the world topics of ``--sim-world``.

    Raises
    ------
    UsageError
        A parameter is out of range, of the wrong type, or inconsistent (the command
        line exits with status 2).
    """

    def __init__(
        self, cli_args: list[str] | None = None, defaults: dict[str, object] | None = None
    ) -> None:
        super().__init__(NODE_NAME, cli_args=cli_args)
        self.world_input: WorldInput | None = None  # destroy_node may run before it is made
        values = {}
        defaults = defaults or {}
        for spec in NODE_PARAMETERS:
            try:
                values[spec.name] = self.declare_parameter(
                    spec.name, defaults.get(spec.name, spec.default), descriptor(spec)
                ).value
            except ParameterException as exc:  # wrong type or out of range
                raise UsageError(f"parameter {spec.name!r}: {exc}") from None
        try:
            self.config = cfg = build_config(values)
        except ValueError as exc:  # inconsistent values, or not among the choices
            raise UsageError(str(exc)) from None
        self.vehicle = OdometryVehicle(self.now, cfg["odom_timeout_s"])
        self.session = AssistSession(cfg, self.vehicle)
        self.session.warm_up()

        stamped = cfg["publish_stamped_twist"]
        self._stamped = stamped
        self.cmd_pub = self.create_publisher(
            TwistStamped if stamped else Twist, "cmd_vel", COMMAND_QOS
        )
        self.path_pub = self.create_publisher(PathMsg, "~/primitive", VIZ_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, "~/available", VIZ_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        if cfg["input_source"] == "joy":
            self.create_subscription(Joy, "joy", self._on_joy, INPUT_QOS)
        else:
            self.create_subscription(Twist, "cmd_vel_in", self._on_twist, INPUT_QOS)
        self.create_subscription(Odometry, "odom", self._on_odom, INPUT_QOS)
        self.create_subscription(PathMsg, "reference_path", self._on_reference_path, PATH_QOS)
        world = self.session.world
        self.world_input = (
            WorldInput(self, world, self.vehicle.latest_pose, self.now) if world else None
        )

        self._period = 1.0 / cfg["control_rate_hz"]
        viz = cfg["viz_rate_hz"]
        self._viz_every = max(1, round(cfg["control_rate_hz"] / viz)) if viz > 0 else 0
        self._ticks = 0
        self._stopped = False
        self._last_reason: tuple[str, str, str] | None = None
        self.create_timer(self._period, self._on_timer)
        self.create_timer(cfg["diagnostics_period_s"], self._publish_diagnostics)
        self.get_logger().info(
            f"condition {cfg['condition']!r} over {self.session.library.size} primitives "
            f"({', '.join(cfg.channels)}); input {cfg['input_source']}, "
            f"commands at {cfg['control_rate_hz']:g} Hz"
        )
        if world is not None:
            topics = ", ".join(f"{k} on {v!r}" for k, v in world.settings.topics.items())
            self.get_logger().info(f"obstacles: {topics}, in {cfg['world_frame']!r}")
            if not self.session.prunes:
                self.get_logger().warning(
                    f"condition {cfg['condition']!r} does not prune: the obstacles are only "
                    "reported (use adaptive, adaptive-paper, nearest-safe or safety-scale)"
                )

    def now(self) -> float:
        """The node clock, s."""
        return self.get_clock().now().nanoseconds * 1e-9

    # -------------------------------------------------------------- callbacks
    def _on_joy(self, msg: Joy) -> None:
        self.session.on_input(map_joy(msg.axes, msg.buttons, self.config.joy), self.now())

    def _on_twist(self, msg: Twist) -> None:
        sample = map_twist(msg.linear.x, msg.angular.z, msg.linear.z)
        self.session.on_input(sample, self.now())

    def _on_odom(self, msg: Odometry) -> None:
        try:
            position, yaw, velocity, yaw_rate = convert.odometry_pose(msg)
        except ValueError as exc:
            self.get_logger().warning(f"odometry ignored: {exc}", throttle_duration_sec=5.0)
            return
        self.vehicle.observe(position, yaw, velocity, yaw_rate)
        if self.session.world is not None:
            self.session.world.observe_odometry_frames(msg.header.frame_id, msg.child_frame_id)

    def _on_reference_path(self, msg: PathMsg) -> None:
        points, frame = convert.path_points(msg)
        problem = self.session.set_reference_path(points, frame)
        if problem:
            self.get_logger().warning(f"reference path ignored: {problem}")
        else:
            self.get_logger().info(
                f"reference path of {len(points)} poses; used from the next engagement"
            )

    def _on_timer(self) -> None:
        if self._stopped:
            return
        now = self.now()
        out = self.session.tick(now)
        if out.command is not None:
            self.publish_command(out.command, now)
        st = self.session.status
        reason = (out.reason, st.world_problem, st.stop_reason)
        if reason != self._last_reason:
            if out.reason and (self._last_reason is None or out.reason != self._last_reason[0]):
                self.get_logger().info(out.reason)
            self._last_reason = reason
            self._publish_diagnostics()
        self._ticks += 1
        if self._viz_every and self._ticks % self._viz_every == 0:
            self._publish_visual(now)

    # ------------------------------------------------------------- publishing
    def publish_command(self, command: np.ndarray, now: float) -> None:
        """Publish one body-frame command ``(v_x, omega, v_z)`` on ``cmd_vel``."""
        self.cmd_pub.publish(
            convert.twist_msg(command, stamped=self._stamped, stamp=now, frame=self.config["frame"])
        )

    def stop(self, ack_timeout_s: float = 0.5) -> None:
        """Stop commanding (called before shutdown).

        No timer callback runs after it. If the session was engaged, a zero command is
        published and reliable subscribers are given up to ``ack_timeout_s`` s to
        acknowledge it.
        """
        self._stopped = True
        for timer in self.timers:
            timer.cancel()
        if self.world_input is not None:
            self.world_input.close()
        if self.session.status.engaged:
            self.publish_command(np.zeros(3), self.now())
            self.cmd_pub.wait_for_all_acked(Duration(seconds=ack_timeout_s))

    def destroy_node(self) -> None:
        """Stop the world worker thread, then destroy the node."""
        if self.world_input is not None:
            self.world_input.close()
        super().destroy_node()

    def _publish_visual(self, now: float) -> None:
        visual = self.session.visual(now, self.config["max_markers"])
        if visual is None:
            return
        positions, yaws, paths = visual
        frame = self.config["world_frame"]
        self.path_pub.publish(convert.path_msg(positions, yaws, stamp=now, frame=frame))
        self.marker_pub.publish(convert.available_markers(paths, stamp=now, frame=frame))

    def _publish_diagnostics(self) -> None:
        now = self.now()
        level, message, values = self.session.diagnostics(now)
        self.diag_pub.publish(
            convert.diagnostics_msg(
                f"{self.get_name()}: assistance",
                level,
                message,
                values,
                stamp=now,
                hardware_id=self.config["input_source"],
            )
        )
