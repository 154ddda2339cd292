"""End-to-end latency of the ROS 2 node: a Joy step, or a blocking scan → the first Twist.

Run: ``python benchmarks/bench_ros2.py [--steps N] [--scan-steps N]`` (needs the ``ros2``
extra, ``unshare`` and ``ip``, and root or unprivileged user namespaces). The script
re-executes itself in a loopback-only network namespace (DDS discovery multicasts on every
interface), starts ``mpteleop ros2`` for each configuration, and publishes Joy at 20 Hz
(joy_node's default autorepeat rate) with the yaw axis stepping between two values every
0.6 s, at a random phase against the node's ticks. For each step it records

* **latency**: from the publication of the first Joy with the new value to the receipt of
  the first Twist whose yaw rate differs from the previous Twist's (the command starts
  blending towards the new primitive);
* **settle**: to the first Twist within 1 % of the new primitive's yaw rate (adds the
  primitive transition time τ, 0.3 s by default).

Then, for obstacles, it starts ``mpteleop ros2 --sim`` with ``world.scan_topic: scan`` for
each scan configuration, holds the stick forward (v_x 0.2 m/s) and publishes a
``sensor_msgs/LaserScan`` in ``base_link`` at 10 Hz: free (every ray +inf) until, at a
random phase, a scan with a wall 0.3 m ahead blocks the primitive being driven. For each
step it records

* **scan latency**: from the publication of the first blocking scan to the receipt of the
  first Twist that differs from the previous one (the command starts to brake or turn);
* **halved**: to the first Twist with v_x at most half its value before the scan.

Between steps the scans are free again and the stick moves a little (a new input), so the
robot drives on.

The first row is a reference: a minimal rclpy node (``PASSTHROUGH``) that publishes a Twist
inside its Joy callback, as ``teleop_twist_joy`` does, measured the same way.

Prints one table row per configuration: p50, p99 and max in ms; then the cost of one
environment step on a new input (the policy's share of the latency) for the node's
default library, measured on the environment alone. ``--steps 0`` or ``--scan-steps 0``
skips a part.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NS_FLAG = "MPTELEOP_BENCH_NETNS"
CONFIGS = [
    {"condition": "passthrough", "input_rate_hz": 0.0, "control_rate_hz": 0.0},
    {"condition": "none", "input_rate_hz": 10.0, "control_rate_hz": 50.0},
    {"condition": "adaptive", "input_rate_hz": 10.0, "control_rate_hz": 50.0},
    {"condition": "none", "input_rate_hz": 50.0, "control_rate_hz": 100.0},
]
#: The reference row: a minimal rclpy node that publishes a Twist inside the Joy callback,
#: as teleop_twist_joy does (same axes and scales as the node's defaults, same QoS).
PASSTHROUGH = """
import rclpy
from geometry_msgs.msg import Twist
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Joy

rclpy.init()
node = rclpy.create_node("passthrough")
pub = node.create_publisher(Twist, "cmd_vel", 10)

def on_joy(msg):
    out = Twist()
    out.linear.x = 0.25 * msg.axes[1]
    out.angular.z = 1.5 * msg.axes[0]
    pub.publish(out)

qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
node.create_subscription(Joy, "joy", on_joy, qos)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""
#: Yaw axis values stepped between (scale 1.5 rad/s: ω = ±0.9 rad/s, grid values).
AXIS_VALUES = (0.6, -0.6)
#: Scan latency: the node runs with ``--sim`` and these parameters (and the scan topic).
SCAN_CONFIGS = [
    {"condition": "nearest-safe", "input_rate_hz": 10.0, "control_rate_hz": 50.0, "library.n": 51},
    {"condition": "adaptive", "input_rate_hz": 10.0, "control_rate_hz": 50.0, "library.n": 51},
    {"condition": "nearest-safe", "input_rate_hz": 10.0, "control_rate_hz": 50.0, "library.n": 101},
]
#: The forward stick (v_x axis, scale 0.25 m/s: 0.2 m/s) and its nudged value between steps.
FORWARD_AXIS = (0.8, 0.76)
#: Distance of the blocking wall ahead of the robot, m, over |angle| < WALL_HALF_ANGLE rad.
WALL_DISTANCE, WALL_HALF_ANGLE = 0.3, 1.2


def _reexec_in_netns() -> int:
    if not (shutil.which("unshare") and shutil.which("ip")):
        sys.exit("bench_ros2: needs unshare (util-linux) and ip (iproute2)")
    for flags in (["-n"], ["-rn"]):
        cmd = ["unshare", *flags, "sh", "-c", 'ip link set lo up && exec "$0" "$@"']
        env = {**os.environ, NS_FLAG: "1"}
        probe = subprocess.run([*cmd, "true"], capture_output=True, check=False)
        if probe.returncode == 0:
            return subprocess.run(
                [*cmd, sys.executable, *sys.argv], env=env, check=False
            ).returncode
    sys.exit("bench_ros2: cannot create a network namespace (root or user namespaces needed)")


def _percentile(values: list[float], q: float) -> float:
    import numpy as np

    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


def measure(config: dict, steps: int, tmp: Path) -> dict:
    """Start the node with ``config`` and time ``steps`` Joy steps."""
    import rclpy
    from geometry_msgs.msg import Twist
    from rclpy.node import Node
    from sensor_msgs.msg import Joy

    args = [f"{k}:={v}" for k, v in config.items()]
    ros_args = ["--ros-args"] + [a for p in args for a in ("-p", p)]
    log_path = tmp / f"node_{config['condition']}_{config['input_rate_hz']:g}.log"
    if config["condition"] == "passthrough":
        proc = _start_node([], log_path, code=PASSTHROUGH)
    else:
        proc = _start_node(ros_args, log_path)
    node = Node("mpteleop_bench")
    twists: list[tuple[float, float]] = []
    node.create_subscription(
        Twist, "cmd_vel", lambda m: twists.append((time.perf_counter(), m.angular.z)), 100
    )
    pub = node.create_publisher(Joy, "joy", 10)
    rng = random.Random(0)

    def joy(yaw_axis: float) -> float:
        pub.publish(Joy(axes=[yaw_axis, 0.8], buttons=[1]))
        return time.perf_counter()

    def spin(seconds: float, yaw_axis: float, first: float | None = None) -> float | None:
        end = time.perf_counter() + seconds
        nxt = time.perf_counter()
        sent = first
        while time.perf_counter() < end:
            if time.perf_counter() >= nxt:
                t = joy(yaw_axis)
                sent = t if sent is None else sent
                nxt += 0.05
            rclpy.spin_once(node, timeout_sec=0.001)
        return sent

    latencies, settles = [], []
    try:
        deadline = time.perf_counter() + 120
        while not twists and time.perf_counter() < deadline:  # wait for the node (warm-up)
            spin(0.2, AXIS_VALUES[0])
        if not twists:
            raise RuntimeError(f"the node sent no command; its log:\n{log_path.read_text()}")
        spin(1.0, AXIS_VALUES[0])
        for k in range(steps):
            value = AXIS_VALUES[(k + 1) % 2]
            spin(rng.uniform(0.0, 0.1), AXIS_VALUES[k % 2])  # random phase
            n0 = len(twists)
            prev = twists[-1][1]
            t_pub = joy(value)
            spin(0.6, value, first=t_pub)
            new = twists[n0:]
            changed = [t for t, w in new if abs(w - prev) > 1e-9]
            target = value * 1.5
            settled = [t for t, w in new if abs(w - target) <= 0.01 * abs(target)]
            if changed:
                latencies.append(changed[0] - t_pub)
            if settled:
                settles.append(settled[0] - t_pub)
    finally:
        _stop_node(proc)
        node.destroy_node()
    return {"config": config, "n": len(latencies), "latency": latencies, "settle": settles}


def _start_node(args: list[str], log_path: Path, code: str = "") -> subprocess.Popen:
    """``mpteleop ros2 ARGS`` (or the Python ``code``) in a child process logging to a file."""
    log = open(log_path, "w")  # noqa: SIM115 (the child writes it)
    if code:
        return subprocess.Popen([sys.executable, "-c", code], stdout=log, stderr=subprocess.STDOUT)
    return subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from mpteleop.cli import main; sys.exit(main())",
            "ros2",
            *args,
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
    )


def _stop_node(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()


def measure_scan(config: dict, steps: int, tmp: Path) -> dict:
    """Start ``--sim`` with ``config`` and a scan topic; time ``steps`` blocking scans."""
    import numpy as np
    import rclpy
    from geometry_msgs.msg import Twist
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Joy, LaserScan

    from mpteleop.ros2.world_msgs import scan_msg

    params = {**config, "world.scan_topic": "scan", "joy_timeout_s": 2.0}
    ros_args = ["--sim", "--ros-args"] + [a for k, v in params.items() for a in ("-p", f"{k}:={v}")]
    tag = f"scan_{config['condition']}_{config.get('library.n', 101)}"
    proc = _start_node(ros_args, tmp / f"node_{tag}.log")
    node = Node("mpteleop_bench_scan")
    twists: list[tuple[float, float, float]] = []
    node.create_subscription(
        Twist,
        "cmd_vel",
        lambda m: twists.append((time.perf_counter(), m.linear.x, m.angular.z)),
        100,
    )
    joy_pub = node.create_publisher(Joy, "joy", 10)
    scan_pub = node.create_publisher(LaserScan, "scan", qos_profile_sensor_data)
    n = 360
    angles = -np.pi + 2 * np.pi / n * np.arange(n)
    free = np.full(n, np.inf)
    wall = free.copy()
    ahead = np.abs(angles) < WALL_HALF_ANGLE
    wall[ahead] = WALL_DISTANCE / np.cos(angles[ahead])
    rng = random.Random(0)

    def scan(ranges) -> float:
        stamp = node.get_clock().now().nanoseconds * 1e-9
        inc = 2 * np.pi / n
        scan_pub.publish(scan_msg(ranges, -np.pi, inc, 0.05, 8.0, frame="base_link", stamp=stamp))
        return time.perf_counter()

    def spin(seconds: float, ranges, axis: float, until=None) -> float | None:
        """Joy at 20 Hz and scans at 10 Hz for ``seconds`` s (or until ``until()``)."""
        end = time.perf_counter() + seconds
        next_joy = next_scan = time.perf_counter()
        first = None
        while time.perf_counter() < end and not (until is not None and until()):
            now = time.perf_counter()
            if now >= next_joy:
                joy_pub.publish(Joy(axes=[0.0, axis], buttons=[1]))
                next_joy += 0.05
            if now >= next_scan:
                t = scan(ranges)
                first = t if first is None else first
                next_scan += 0.1
            rclpy.spin_once(node, timeout_sec=0.001)
        return first

    def driving() -> bool:
        return bool(twists) and twists[-1][1] > 0.15

    latencies, halved = [], []
    try:
        deadline = time.perf_counter() + 120
        while not twists and time.perf_counter() < deadline:  # the node warms up
            spin(0.2, free, FORWARD_AXIS[0])
        if not twists:
            raise RuntimeError("the node sent no command")
        for k in range(steps):
            axis = FORWARD_AXIS[k % 2]
            spin(3.0, free, axis, until=driving)  # a new stick value: drive on
            spin(0.5 + rng.uniform(0.0, 0.1), free, axis)  # steady, at a random phase
            n0, (_, v0, w0) = len(twists), twists[-1]
            t_pub = spin(0.8, wall, axis)
            new = twists[n0:]
            changed = [t for t, v, w in new if abs(v - v0) > 1e-9 or abs(w - w0) > 1e-9]
            slow = [t for t, v, _ in new if v <= 0.5 * v0]
            if changed and t_pub is not None:
                latencies.append(changed[0] - t_pub)
            if slow and t_pub is not None:
                halved.append(slow[0] - t_pub)
    finally:
        _stop_node(proc)
        node.destroy_node()
    return {"config": config, "n": len(latencies), "latency": latencies, "settle": halved}


def policy_cost(policy: str, n_inputs: int = 60) -> tuple[float, float]:
    """p50 and p99 (s) of the loop's policy time on new inputs, node-default library."""
    import numpy as np

    from mpteleop.env import TeleopEnv
    from mpteleop.ros2.params import build_config
    from mpteleop.ros2.session import build_library, build_policy
    from mpteleop.vehicles.kinematic import KinematicVehicle

    cfg = build_config({"condition": policy})
    env = TeleopEnv(build_library(cfg), build_policy(cfg), KinematicVehicle())
    env.reset(seed=0)
    times = []
    k = 0
    while len(times) < n_inputs + 5:
        reading = np.array([0.3, 0.3 if (k // 6) % 2 else -0.3])
        *_, info = env.step(reading)
        if info["record"].new_input:
            times.append(info["timing"]["policy_s"])
        k += 1
    return float(np.percentile(times[5:], 50)), float(np.percentile(times[5:], 99))


def _table(title: str, results: list[dict], steps: int, settle: str) -> None:
    """Print one row per configuration (ms)."""
    print(f"{title}, {steps} steps per row (ms)")
    header = (
        f"{'condition':12} {'n':>4} {'input Hz':>8} {'cmd Hz':>7} {'steps':>5} {'p50':>7} "
        f"{'p99':>7} {'max':>7} {settle + ' p50':>11} {settle + ' p99':>11}"
    )
    print(header)
    print("-" * len(header))
    for r in results:
        c, lat, st = r["config"], r["latency"], r["settle"]
        rates = [f"{c[k]:.0f}" if c[k] else "-" for k in ("input_rate_hz", "control_rate_hz")]
        print(
            f"{c['condition']:12} {c.get('library.n', 101):4d} {rates[0]:>8} "
            f"{rates[1]:>7} {r['n']:5d} {1e3 * _percentile(lat, 50):7.1f} "
            f"{1e3 * _percentile(lat, 99):7.1f} {1e3 * max(lat, default=float('nan')):7.1f} "
            f"{1e3 * _percentile(st, 50):11.1f} {1e3 * _percentile(st, 99):11.1f}"
        )
        assert r["n"] >= 0.9 * steps, f"too few steps measured: {r['n']}"
    print()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40, help="Joy steps per configuration")
    parser.add_argument(
        "--scan-steps", type=int, default=40, help="blocking scans per scan configuration"
    )
    parser.add_argument("--json", default=None, help="also write the raw figures to this file")
    parser.add_argument(
        "--only", default="", help="comma-separated conditions of the Joy rows to run (all)"
    )
    args = parser.parse_args()
    if os.environ.get(NS_FLAG) != "1":
        return _reexec_in_netns()
    import rclpy

    rclpy.init()
    results, scan_results = [], []
    with tempfile.TemporaryDirectory() as tmp:
        if args.steps > 0:
            only = set(filter(None, args.only.split(",")))
            for config in CONFIGS:
                if not only or config["condition"] in only:
                    results.append(measure(config, args.steps, Path(tmp)))
        if args.scan_steps > 0:
            for config in SCAN_CONFIGS:
                scan_results.append(measure_scan(config, args.scan_steps, Path(tmp)))
    rclpy.shutdown()
    if results:
        _table("Joy → Twist end-to-end latency", results, args.steps, "settle")
    if scan_results:
        _table("blocking scan → Twist latency", scan_results, args.scan_steps, "halved")
    print("environment step on a new input, default library (101 × 101), ms")
    for condition in ("none", "adaptive"):
        p50, p99 = policy_cost(condition)
        print(f"{condition:9} p50 {1e3 * p50:6.2f}   p99 {1e3 * p99:6.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"joy": results, "scan": scan_results}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
