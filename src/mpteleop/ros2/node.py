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
``~/reset_belief`` (service) std_srvs/Trigger                      start the learnt intent afresh
============================ ===================================== ===============================

An operator message is decided on when it arrives (:meth:`AssistSession.on_input`): the
first command of a decision is published from the message's callback, and the control
timer restarts there, so commands keep ``control_rate_hz``. Parameters marked read-only
in their descriptor are fixed at start; the others can be changed with ``ros2 param set``
and are validated as at start (:meth:`AssistNode.on_set_parameters`).

Best-effort subscriptions match both reliable and best-effort publishers and keep only
the latest message: an old stick position is never worth delivering late. The map and
scan subscriptions exist only when their ``world.*_topic`` parameter is set
(:mod:`mpteleop.ros2.world_input`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Joy
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from mpteleop.ros2 import convert
from mpteleop.ros2.inputs import map_joy, map_twist
from mpteleop.ros2.params import (
    NODE_PARAMETERS,
    ParamSpec,
    build_config,
    rebuilds,
    unknown_names,
)
from mpteleop.ros2.reporting import StatusReporter
from mpteleop.ros2.session import AssistSession, TickOutput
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
    """The ROS descriptor of a parameter: description, range or choices, read-only (why)."""
    # a float parameter also takes an integer (``scale_angular.yaw: 2`` in YAML); the
    # value is range-checked again by build_config, whatever its type
    text = spec.description + (f" (read-only: {spec.read_only})" if spec.read_only else "")
    d = ParameterDescriptor(
        description=text,
        read_only=bool(spec.read_only),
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
    other_names : iterable of str, optional
        Parameters of other nodes in the process (``-p`` applies to every node), which
        are not reported as unknown.

    Raises
    ------
    UsageError
        A parameter is unknown, out of range, of the wrong type, or inconsistent (the
        command line exits with status 2).
    """

    def __init__(
        self,
        cli_args: list[str] | None = None,
        defaults: dict[str, object] | None = None,
        other_names: Iterable[str] = (),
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
        # rclpy ignores overrides of undeclared names; it keeps them only here (no public API)
        declared = self.list_parameters([], 0).names
        unknown = unknown_names(self._parameter_overrides, {*declared, *other_names})
        if unknown:  # a misspelt name in a params file or a -p
            raise UsageError(unknown)
        try:
            self.config = cfg = build_config(values)
        except ValueError as exc:  # inconsistent values, or not among the choices
            raise UsageError(str(exc)) from None
        self.vehicle = OdometryVehicle(self.now, cfg["odom_timeout_s"])
        self.session = AssistSession(cfg, self.vehicle)
        self.session.warm_up()
        self._path: tuple[np.ndarray, str] | None = None  # the last accepted reference path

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
        self.create_service(Trigger, "~/reset_belief", self._on_reset_belief)
        world = self.session.world
        self.world_input = (
            WorldInput(self, world, self.vehicle.latest_pose, self.now) if world else None
        )

        self._period = 1.0 / cfg["control_rate_hz"]
        viz = cfg["viz_rate_hz"]
        self._viz_every = max(1, round(cfg["control_rate_hz"] / viz)) if viz > 0 else 0
        self._ticks = 0
        self._stopped = False
        self.reporter = StatusReporter(cfg["diagnostics_period_s"])
        self._timer = self.create_timer(self._period, self._on_timer)
        self.add_on_set_parameters_callback(self.on_set_parameters)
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
        now = self.now()
        self._handle(self.session.on_input(map_joy(msg.axes, msg.buttons, self.config.joy), now))

    def _on_twist(self, msg: Twist) -> None:
        sample = map_twist(msg.linear.x, msg.angular.z, msg.linear.z)
        self._handle(self.session.on_input(sample, self.now()))

    def _handle(self, out: TickOutput) -> None:
        """Publish what an input event produced; restart the control period at a decision."""
        if self._stopped:
            return
        now = self.now()
        if out.command is not None:
            self.publish_command(out.command, now)
            self._timer.reset()  # the next command one control period after this one
        self.session.settle()  # the policy learns once the command is out
        self._report(now)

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
            self._path = (points, frame)
            self.get_logger().info(
                f"reference path of {len(points)} poses; used from the next engagement"
            )

    def _on_reset_belief(self, request, response):
        self.session.reset_belief()
        response.success = True
        response.message = "the learnt intent starts afresh"
        self.get_logger().info("belief reset")
        return response

    def _on_timer(self) -> None:
        if self._stopped:
            return
        now = self.now()
        out = self.session.tick(now)
        if out.command is not None:
            self.publish_command(out.command, now)
        self.session.settle()
        self._report(now)
        self._ticks += 1
        if self._viz_every and self._ticks % self._viz_every == 0:
            self._publish_visual(now)

    def _report(self, now: float) -> None:
        """Diagnostics at their period and at a change of state; each change logged once."""
        publish, log = self.reporter.update(self.session.state_key(), now)
        if not (publish or log):
            return
        level, message, values = self.session.diagnostics(now)
        if publish:
            self._publish_diagnostics(now, (level, message, values))
        if log:  # one call site per severity (rclpy refuses to mix them)
            if level == "ok":
                self.get_logger().info(message)
            elif level == "warn":
                self.get_logger().warning(message)
            else:
                self.get_logger().error(message)

    # ------------------------------------------------------------- parameters
    def on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Validate and apply runtime changes (read-only ones are refused by rclpy first).

        The new values must pass :func:`build_config` together with the others. A change
        of the condition, ``lowpass.*`` or ``intent.*`` rebuilds the session (one zero
        command if the robot was moving; the next engagement starts afresh).
        """
        values = dict(self.config.values)
        for p in params:
            if p.name not in values:  # e.g. use_sim_time
                continue
            value = p.value
            if isinstance(values[p.name], list):
                value = list(value)
            values[p.name] = value
        try:
            config = build_config(values)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        changed = {k for k in values if values[k] != self.config.values[k]}
        if not changed:
            return SetParametersResult(successful=True)
        self._apply(config, changed)
        self.get_logger().info("parameters changed: " + ", ".join(sorted(changed)))
        return SetParametersResult(successful=True)

    def _apply(self, config, changed: set[str]) -> None:
        """Use ``config`` from now on (the names in ``changed`` differ)."""
        self.config = config
        self.reporter.period_s = config["diagnostics_period_s"]
        if any(rebuilds(name) for name in changed):
            if self.session.status.engaged:
                self.publish_command(np.zeros(3), self.now())
            self.session = AssistSession(config, self.vehicle, world=self.session.world)
            self.session.warm_up()
            if self._path is not None:
                self.session.set_reference_path(*self._path)
            return
        self.session.config = config
        loop = self.session.env.loop
        loop.config = dataclasses.replace(
            loop.config,
            stale_timeout_s=config["joy_timeout_s"],
            change_threshold=config["change_threshold"],
        )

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

    def _publish_diagnostics(self, now: float, diagnostics=None) -> None:
        level, message, values = diagnostics or self.session.diagnostics(now)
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
