"""End-to-end latency of the ROS 2 node: a Joy step → the first Twist that reflects it.

Run: ``python benchmarks/bench_ros2.py [--steps N]`` (needs the ``ros2`` extra, ``unshare``
and ``ip``, and root or unprivileged user namespaces). The script re-executes itself in a
loopback-only network namespace (DDS discovery multicasts on every interface), starts
``mpteleop ros2`` for each configuration, and publishes Joy at 20 Hz (joy_node's default
autorepeat rate) with the yaw axis stepping between two values every 0.6 s, at a random
phase against the node's ticks. For each step it records

* **latency**: from the publication of the first Joy with the new value to the receipt of
  the first Twist whose yaw rate differs from the previous Twist's (the command starts
  blending towards the new primitive);
* **settle**: to the first Twist within 1 % of the new primitive's yaw rate (adds the
  primitive transition time τ, 0.3 s by default).

Prints one table row per configuration: p50, p99 and max in ms; then the cost of one
environment step on a new input (the policy's share of the latency) for the node's
default library, measured on the environment alone.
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
    {"condition": "none", "input_rate_hz": 10.0, "control_rate_hz": 50.0},
    {"condition": "adaptive", "input_rate_hz": 10.0, "control_rate_hz": 50.0},
    {"condition": "none", "input_rate_hz": 50.0, "control_rate_hz": 100.0},
]
#: Yaw axis values stepped between (scale 1.5 rad/s: ω = ±0.9 rad/s, grid values).
AXIS_VALUES = (0.6, -0.6)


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
    log = open(tmp / f"node_{config['policy']}_{config['input_rate_hz']:g}.log", "w")  # noqa: SIM115
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from mpteleop.cli import main; sys.exit(main())",
            "ros2",
            *ros_args,
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
    )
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
            raise RuntimeError("the node sent no command")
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
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
        node.destroy_node()
    return {"config": config, "n": len(latencies), "latency": latencies, "settle": settles}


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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40, help="Joy steps per configuration")
    parser.add_argument("--json", default=None, help="also write the raw figures to this file")
    args = parser.parse_args()
    if os.environ.get(NS_FLAG) != "1":
        return _reexec_in_netns()
    import rclpy

    rclpy.init()
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for config in CONFIGS:
            results.append(measure(config, args.steps, Path(tmp)))
    rclpy.shutdown()
    print(f"Joy → Twist end-to-end latency, {args.steps} steps per row (ms)")
    header = (
        f"{'policy':9} {'input Hz':>8} {'cmd Hz':>7} {'n':>4} {'p50':>7} {'p99':>7} "
        f"{'max':>7} {'settle p50':>11} {'settle p99':>11}"
    )
    print(header)
    print("-" * len(header))
    for r in results:
        c, lat, st = r["config"], r["latency"], r["settle"]
        print(
            f"{c['policy']:9} {c['input_rate_hz']:8.0f} {c['control_rate_hz']:7.0f} "
            f"{r['n']:4d} {1e3 * _percentile(lat, 50):7.1f} {1e3 * _percentile(lat, 99):7.1f} "
            f"{1e3 * max(lat, default=float('nan')):7.1f} {1e3 * _percentile(st, 50):11.1f} "
            f"{1e3 * _percentile(st, 99):11.1f}"
        )
        assert r["n"] >= 0.9 * args.steps, f"too few steps measured: {r['n']}"
    print()
    print("environment step on a new input, default library (101 × 101), ms")
    for policy in ("direct", "adaptive"):
        p50, p99 = policy_cost(policy)
        print(f"{policy:9} p50 {1e3 * p50:6.2f}   p99 {1e3 * p99:6.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
