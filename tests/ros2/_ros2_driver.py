"""Scenario driver, run inside a loopback-only network namespace (see _ros2_harness).

``python _ros2_driver.py NAME OPTIONS_JSON TMPDIR`` starts ``mpteleop ros2`` as a child
process, plays a scripted operator on ``joy`` (or ``cmd_vel_in``), records what the node
publishes and prints one line ``RESULT {json}``. The assertions are in the tests.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid as GridMsg
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import Joy, LaserScan
from visualization_msgs.msg import MarkerArray

from mpteleop.ros2.convert import odometry_msg
from mpteleop.ros2.sim import integrate
from mpteleop.ros2.world_msgs import grid_to_msg, scan_msg
from mpteleop.world.grid import grid_from_array

NODE_CMD = [sys.executable, "-c", "import sys; from mpteleop.cli import main; sys.exit(main())"]


def start_node(args: list[str], tmp: Path, tag: str = "node") -> subprocess.Popen:
    out = open(tmp / f"{tag}.log", "w")  # noqa: SIM115 (the child writes it)
    return subprocess.Popen([*NODE_CMD, "ros2", *args], stdout=out, stderr=subprocess.STDOUT)


def node_log(tmp: Path, tag: str = "node") -> str:
    path = tmp / f"{tag}.log"
    return path.read_text()[-3000:] if path.exists() else ""


class Probe(Node):
    """Publishes operator input; records commands, diagnostics, odometry and visuals."""

    def __init__(self, stamped: bool = False) -> None:
        super().__init__("mpteleop_test_probe")
        self.t0 = time.monotonic()
        self.joy_pub = self.create_publisher(Joy, "joy", 10)
        self.twist_pub = self.create_publisher(Twist, "cmd_vel_in", 10)
        self.twists: list[list[float]] = []
        self.diags: list[dict] = []
        self.odom: list[list[float]] = []
        self.paths: list[list[float]] = []
        self.markers: list[int] = []
        self.stamped = stamped
        self.last_joy = -1.0
        self.create_subscription(TwistStamped if stamped else Twist, "cmd_vel", self._on_cmd, 100)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100)
        self.create_subscription(Odometry, "odom", self._on_odom, 100)
        self.create_subscription(PathMsg, "/mpteleop/primitive", self._on_path, 10)
        self.create_subscription(MarkerArray, "/mpteleop/available", self._on_markers, 10)

    def now(self) -> float:
        return time.monotonic() - self.t0

    def _on_cmd(self, msg) -> None:
        twist = msg.twist if self.stamped else msg
        frame = msg.header.frame_id if self.stamped else ""
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec if self.stamped else 0.0
        self.twists.append(
            [self.now(), twist.linear.x, twist.angular.z, twist.linear.z, frame, stamp]
        )

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if "assistance" in st.name:
                values = {kv.key: kv.value for kv in st.values}
                self.diags.append(
                    {"t": self.now(), "level": st.level[0], "message": st.message, "values": values}
                )

    def _on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        self.odom.append([self.now(), p.x, p.y, msg.child_frame_id])

    def _on_path(self, msg: PathMsg) -> None:
        if msg.poses:
            p = msg.poses[0].pose.position
            q = msg.poses[-1].pose.position
            # the robot where the driver last saw it when the path arrived (None: not yet)
            robot = self.odom[-1][1:3] if self.odom else None
            self.paths.append(
                [self.now(), p.x, p.y, q.x, q.y, len(msg.poses), msg.header.frame_id, robot]
            )

    def _on_markers(self, msg: MarkerArray) -> None:
        self.markers.append(sum(len(m.points) for m in msg.markers))

    def joy(self, axes, buttons) -> None:
        msg = Joy(axes=[float(a) for a in axes], buttons=[int(b) for b in buttons])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.joy_pub.publish(msg)
        self.last_joy = self.now()

    def play(
        self, seconds: float, axes=None, buttons=None, twist=None, rate: float = 20.0, also=None
    ):
        """Spin ``seconds`` s, publishing Joy (or Twist) at ``rate`` Hz if given.

        ``also``: ``[(rate_hz, callable), ...]`` called at their rates (maps, scans, odom).
        """
        end = self.now() + seconds
        next_pub = self.now()
        extra = [[self.now(), r, fn] for r, fn in (also or [])]
        while self.now() < end:
            if self.now() >= next_pub:
                if axes is not None:
                    self.joy(axes, buttons)
                if twist is not None:
                    msg = Twist()
                    msg.linear.x, msg.angular.z = twist
                    self.twist_pub.publish(msg)
                next_pub += 1.0 / rate
            for item in extra:
                if self.now() >= item[0]:
                    item[2]()
                    item[0] += 1.0 / item[1]
            rclpy.spin_once(self, timeout_sec=0.002)

    def wait_ready(self, timeout: float = 600.0) -> float:
        """Wait for the node's first diagnostics (it warms up before publishing: compiling
        on a cold cache can take minutes on a loaded machine)."""
        end = self.now() + timeout
        while not self.diags and self.now() < end:
            rclpy.spin_once(self, timeout_sec=0.05)
        if not self.diags:
            raise RuntimeError("the node published no diagnostics")
        return self.now()

    def wait_for_path(self, n_points: int, timeout: float = 60.0) -> None:
        """Wait until the node's diagnostics report a reference path of ``n_points`` poses:
        a path takes effect at the next engagement, so the operator must not engage first."""
        end = self.now() + timeout
        while self.now() < end:
            if any(d["values"].get("reference_path_points") == str(n_points) for d in self.diags):
                return
            rclpy.spin_once(self, timeout_sec=0.05)
        raise RuntimeError(f"the node did not report the {n_points}-pose reference path")

    def result(self) -> dict:
        return {
            "twists": self.twists,
            "diags": self.diags,
            "odom": self.odom[-5:],
            "n_odom": len(self.odom),
            "paths": self.paths[-3:],
            "markers": self.markers[-3:],
        }


def stop_node(proc: subprocess.Popen) -> int:
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        return -999


def scenario_joy(opts: dict, tmp: Path) -> dict:
    """Enable button, values, rate, release → zero once, stale → zero once, SIGINT."""
    params = tmp / "params.yaml"
    params.write_text(opts["yaml"])
    proc = start_node(["--ros-args", "--params-file", str(params)], tmp)
    probe = Probe(stamped=opts.get("stamped", False))
    try:
        probe.wait_ready()
        axes, on, off = opts["axes"], opts["buttons_on"], opts["buttons_off"]
        marks = {"start": probe.now()}
        probe.play(1.0, axes, off)  # wrong (default) button only: no motion
        marks["enable"] = probe.now()
        probe.play(2.0, axes, on)
        marks["release"] = probe.now()
        probe.play(0.6, axes, off)
        marks["re_enable"] = probe.now()
        probe.play(1.0, axes, on)
        marks["silence"] = probe.now()
        marks["last_joy"] = probe.last_joy
        probe.play(1.2)  # no Joy at all: stale
        marks["end"] = probe.now()
        probe.play(0.5, axes, on)
        marks["bad"] = probe.now()
        marks["last_valid"] = probe.last_joy
        probe.play(1.0, opts["bad_axes"], on)  # too few axes: invalid readings
        marks["bad_end"] = probe.now()
        code = stop_node(proc)
        probe.play(0.3)
    finally:
        if proc.poll() is None:
            proc.kill()
    return {**probe.result(), "marks": marks, "exit_code": code, "log": node_log(tmp)}


def scenario_sim(opts: dict, tmp: Path) -> dict:
    """``--sim``: the robot follows the assisted commands; odometry, path and markers."""
    args = ["--sim", "--ros-args", *opts.get("ros_args", [])]
    proc = start_node(args, tmp)
    probe = Probe(stamped=opts.get("stamped", False))
    latched = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    path_pub = probe.create_publisher(PathMsg, "reference_path", latched)
    if opts.get("reference_path"):
        msg = PathMsg()
        msg.header.frame_id = "odom"
        for x, y in opts["reference_path"]:
            pose = PoseStamped()
            pose.header.frame_id = "odom"
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = x, y, 0.0
            msg.poses.append(pose)
        path_pub.publish(msg)  # latched: delivered to the node whenever it subscribes
    try:
        probe.wait_ready()
        if opts.get("reference_path"):
            probe.wait_for_path(len(opts["reference_path"]))
        marks = {"start": probe.now()}
        if opts.get("twist"):
            probe.play(opts.get("seconds", 2.0), twist=opts["twist"])
        else:
            probe.play(opts.get("seconds", 2.0), opts["axes"], opts["buttons"])
        marks["end"] = probe.now()
        probe.play(0.3, opts.get("axes"), opts.get("buttons"), twist=opts.get("twist"))
        code = stop_node(proc)
        probe.play(0.3)
    finally:
        if proc.poll() is None:
            proc.kill()
    return {**probe.result(), "marks": marks, "exit_code": code, "log": node_log(tmp)}


def scenario_bad_param(opts: dict, tmp: Path) -> dict:
    """A parameter out of its declared range: the node must refuse to start."""
    proc = start_node(["--ros-args", *opts["ros_args"]], tmp)
    try:
        code = proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        code = -999
    return {"exit_code": code, "log": node_log(tmp)}


LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
FORWARD = ([0.0, 0.8], [1])  # v_x 0.2 m/s, omega 0 with the default mapping


class Robot:
    """The probe as the robot: odometry (odom → base_link) integrating the commands it got."""

    def __init__(self, probe: Probe, pose) -> None:
        self.probe = probe
        self.position = np.array([pose[0], pose[1], 0.0])
        self.yaw = float(pose[2])
        self.t = None
        self.pub = probe.create_publisher(Odometry, "odom", 10)

    def stamp(self) -> float:
        return self.probe.get_clock().now().nanoseconds * 1e-9

    def __call__(self) -> None:
        t = self.probe.now()
        twists = self.probe.twists
        command = np.array(twists[-1][1:4], dtype=float) if twists else np.zeros(3)
        if self.t is not None:
            self.position, self.yaw = integrate(self.position, self.yaw, command, t - self.t)
        self.t = t
        velocity = np.array([command[0], 0.0, command[2]])
        self.pub.publish(
            odometry_msg(
                self.position,
                self.yaw,
                velocity,
                stamp=self.stamp(),
                frame="odom",
                child_frame="base_link",
            )
        )

    def pose(self) -> list[float]:
        return [float(self.position[0]), float(self.position[1]), self.yaw]


def _world_node(params: dict, tmp: Path) -> subprocess.Popen:
    args = [a for k, v in params.items() for a in ("-p", f"{k}:={v}")]
    return start_node(["--ros-args", *args], tmp)


def _marks_result(probe, proc, marks, tmp, **extra) -> dict:
    code = stop_node(proc)
    probe.play(0.3)
    return {**probe.result(), "marks": marks, "exit_code": code, "log": node_log(tmp), **extra}


def scenario_world_map(opts: dict, tmp: Path) -> dict:
    """A costmap-like map: no odometry → no engagement; no map yet, odometry lost, a stale
    map or one in another frame → stop; a fresh map → drive."""
    proc = _world_node(opts["params"], tmp)
    probe = Probe()
    map_pub = probe.create_publisher(GridMsg, "map", LATCHED)
    free = grid_from_array(np.zeros((200, 200), bool), 0.05, (-5.0, -5.0, 0.0), frame="odom")

    robot = Robot(probe, (0.0, 0.0, 0.0))

    def publish(frame="odom"):
        msg = grid_to_msg(free, stamp=robot.stamp())
        msg.header.frame_id = frame
        map_pub.publish(msg)

    marks = {}
    try:
        probe.wait_ready()
        phases = [
            ("start", 1.0, []),  # no odometry: the node does not engage
            ("no_map", 1.5, [(50.0, robot)]),
            ("fresh", 2.0, [(50.0, robot), (5.0, publish)]),
            ("odom_lost", 2.0, [(5.0, publish)]),
            ("stale", 2.5, [(50.0, robot)]),  # no map for longer than world.map_max_age
            ("frame", 1.5, [(50.0, robot), (5.0, lambda: publish("map"))]),
        ]
        for name, seconds, also in phases:
            marks[name] = probe.now()
            probe.play(seconds, *FORWARD, also=also)
        marks["end"] = probe.now()
        return _marks_result(probe, proc, marks, tmp)
    finally:
        if proc.poll() is None:
            proc.kill()


def scenario_world_scan(opts: dict, tmp: Path) -> dict:
    """Scans in base_link placed with the odometry pose (the robot starts at (2, 1) facing +y).

    The probe is the robot: its odometry integrates the commands it receives.
    """
    proc = _world_node(opts["params"], tmp)
    probe = Probe()
    scan_pub = probe.create_publisher(LaserScan, "scan", qos_profile_sensor_data)
    n = 360
    angles = -np.pi + 2 * np.pi / n * np.arange(n)
    robot = Robot(probe, opts["pose"])

    def scan(kind, frame="base_link"):
        def publish():
            ranges = np.full(n, np.inf)
            ahead = np.abs(angles) < 0.6
            behind = np.abs(np.abs(angles) - np.pi) < 0.6
            if kind == "ahead":
                ranges[ahead] = 0.45 / np.cos(angles[ahead])
            elif kind == "behind":
                ranges[behind] = 0.45 / np.abs(np.cos(angles[behind]))
            elif kind == "nan":
                ranges[:] = np.nan
            msg = scan_msg(
                ranges,
                angles[0],
                angles[1] - angles[0],
                0.05,
                8.0,
                frame=frame,
                stamp=robot.stamp(),
            )
            scan_pub.publish(msg)

        return publish

    marks = {}
    try:
        probe.wait_ready()
        probe.play(0.5, also=[(50.0, robot)])
        phases = [
            ("behind", 2.0, [(10.0, scan("behind"))]),
            ("ahead", 2.0, [(10.0, scan("ahead"))]),
            ("stale", 1.5, []),
            ("nan", 1.5, [(10.0, scan("nan"))]),
            ("laser_frame", 1.5, [(10.0, scan("behind", "laser"))]),
        ]
        for name, seconds, also in phases:
            marks[name] = probe.now()
            probe.play(seconds, *FORWARD, also=[(50.0, robot), *also])
        marks["end"] = probe.now()
        return _marks_result(probe, proc, marks, tmp, pose=robot.pose())
    finally:
        if proc.poll() is None:
            proc.kill()


def scenario_sim_world(opts: dict, tmp: Path) -> dict:
    """``--sim-world``: the simulated robot publishes its world's map and a scan."""
    proc = start_node(["--sim-world", opts["world"], "--ros-args", *opts.get("ros_args", [])], tmp)
    probe = Probe()
    maps, scans = [], []

    def on_map(msg):
        maps.append([msg.info.width, msg.info.height, msg.info.resolution, msg.header.frame_id])

    def on_scan(msg):
        r = np.asarray(msg.ranges)
        scans.append([msg.header.frame_id, len(r), float(np.min(r)), int(np.isinf(r).sum())])

    probe.create_subscription(GridMsg, "map", on_map, LATCHED)
    probe.create_subscription(LaserScan, "scan", on_scan, qos_profile_sensor_data)
    marks = {}
    try:
        probe.wait_ready()
        marks["start"] = probe.now()
        probe.play(opts.get("seconds", 3.0), *FORWARD)
        marks["end"] = probe.now()
        return _marks_result(
            probe, proc, marks, tmp, maps=maps, scans=scans[-3:], n_scans=len(scans)
        )
    finally:
        if proc.poll() is None:
            proc.kill()


def _call(probe: Probe, client, request, timeout: float = 10.0):
    """Call a service from the probe and wait for its answer (None on a time-out)."""
    if not client.wait_for_service(timeout_sec=timeout):
        return None
    future = client.call_async(request)
    end = probe.now() + timeout
    while not future.done() and probe.now() < end:
        rclpy.spin_once(probe, timeout_sec=0.01)
    return future.result() if future.done() else None


def scenario_live(opts: dict, tmp: Path) -> dict:
    """Joy steps timed to the first changed Twist; stale input; parameters set at runtime;
    the belief reset service."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from std_srvs.srv import Trigger

    params = [a for k, v in opts["params"].items() for a in ("-p", f"{k}:={v}")]
    proc = start_node(["--ros-args", *params], tmp)
    probe = Probe()
    set_client = probe.create_client(SetParameters, "/mpteleop/set_parameters")
    reset_client = probe.create_client(Trigger, "/mpteleop/reset_belief")

    def set_param(name, value) -> list:
        p = Parameter(name=name)
        if isinstance(value, bool):
            p.value = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
        elif isinstance(value, int):
            p.value = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
        else:
            p.value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
        answer = _call(probe, set_client, SetParameters.Request(parameters=[p]))
        if answer is None:
            return [False, "no answer"]
        return [answer.results[0].successful, answer.results[0].reason]

    latencies = []
    marks: dict = {}
    try:
        probe.wait_ready()
        probe.play(1.5, [0.3, 0.8], [1])  # engaged, settled
        for k in range(opts["steps"]):
            probe.play(0.1 + 0.05 * (k % 3) / 3, [0.3 if k % 2 else -0.3, 0.8], [1])
            n0 = len(probe.twists)
            prev = probe.twists[-1][2] if probe.twists else 0.0
            t_pub = probe.now()
            probe.joy([-0.3 if k % 2 else 0.3, 0.8], [1])
            probe.play(0.5, [-0.3 if k % 2 else 0.3, 0.8], [1])
            changed = [t for t, _, w, *_ in probe.twists[n0:] if abs(w - prev) > 1e-9]
            latencies.append(changed[0] - t_pub if changed else None)
        marks["stale"] = probe.now()
        probe.play(3.0)  # no Joy: stale
        marks["stale_end"] = probe.now()
        marks["set"] = [
            set_param("scale_angular.yaw", 0.75),  # applied
            set_param("control_rate_hz", 20.0),  # read-only
            set_param("joy_timeout_s", 0.05),  # below one input period: refused
            set_param("no_such", 1),  # unknown
        ]
        marks["scaled"] = probe.now()
        probe.play(1.5, [0.6, 0.8], [1])  # omega 0.45 rad/s with the new scale
        marks["scaled_end"] = probe.now()
        answer = _call(probe, reset_client, Trigger.Request())
        marks["reset"] = None if answer is None else [answer.success, answer.message]
        probe.play(0.5, [0.6, 0.8], [1])
        marks["end"] = probe.now()
        return _marks_result(probe, proc, marks, tmp, latencies=latencies)
    finally:
        if proc.poll() is None:
            proc.kill()


SCENARIOS = {
    "live": scenario_live,
    "joy": scenario_joy,
    "sim": scenario_sim,
    "bad_param": scenario_bad_param,
    "world_map": scenario_world_map,
    "world_scan": scenario_world_scan,
    "sim_world": scenario_sim_world,
}


def main() -> None:
    name, opts, tmp = sys.argv[1], json.loads(sys.argv[2]), Path(sys.argv[3])
    rclpy.init()
    try:
        result = SCENARIOS[name](opts, tmp)
    finally:
        rclpy.try_shutdown()
    print("RESULT " + json.dumps(result), flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
