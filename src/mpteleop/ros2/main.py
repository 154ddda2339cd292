"""``mpteleop ros2``: start the assistance node (and, with ``--sim``, a kinematic robot).

With ``--sim-world NAME`` the robot runs in an obstacle scenario's world and publishes its
map and a simulated scan; the node's ``world.map_topic`` and ``world.scan_topic`` then
default to ``map`` and ``scan`` (ROS arguments still override them).

SIGINT and SIGTERM end the spin loop; the node then publishes a zero command if it was
commanding the robot, and the nodes and the ROS context are shut down in order (exit
status 0).
"""

from __future__ import annotations

import contextlib
import json
import signal
import sys

from mpteleop.ros2.params import NODE_PARAMETERS
from mpteleop.ros2.params_file import check_ros_args
from mpteleop.validators import UsageError


def defaults_yaml(node_name: str = "mpteleop") -> str:
    """Every parameter with its default, as a ``--params-file`` YAML (with descriptions)."""

    def literal(v) -> str:
        # YAML 1.1 (ROS, PyYAML) reads 1e-05 as a string: floats need a point in the mantissa
        if isinstance(v, float):
            text = repr(v)
            mantissa, e, exponent = text.partition("e")
            return f"{mantissa}.0e{exponent}" if e and "." not in mantissa else text
        if isinstance(v, list):
            return "[" + ", ".join(literal(x) for x in v) + "]"
        return json.dumps(v)

    lines = [f"{node_name}:", "  ros__parameters:"]
    for spec in NODE_PARAMETERS:
        value = literal(spec.default)
        rng = ""
        if spec.low is not None and spec.high is not None:
            rng = f" [{spec.low}, {spec.high}]"
        elif spec.low is not None:
            rng = f" (>= {spec.low})"
        elif spec.high is not None:
            rng = f" (<= {spec.high})"
        if spec.constraint:
            rng = f" ({spec.constraint})"
        if spec.choices:
            rng = f" (one of {', '.join(spec.choices)})"
        lines.append(f"    # {spec.description}{rng}")
        lines.append(f"    {spec.name}: {value}")
    return "\n".join(lines) + "\n"


def _ros_type(default) -> str:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, float):
        return "double"
    if isinstance(default, str):
        return "string"
    return "double[]" if default and isinstance(default[0], float) else "string[]"


def _range_text(spec) -> str:
    if spec.choices:
        return ", ".join(spec.choices)
    if spec.constraint:
        return spec.constraint
    if spec.low is not None and spec.high is not None:
        return f"[{spec.low:g}, {spec.high:g}]"
    if spec.low is not None:
        return f">= {spec.low:g}"
    return "" if spec.high is None else f"<= {spec.high:g}"


def params_table() -> str:
    """The Markdown table of every parameter (docs/ros2.md holds it verbatim).

    ``at runtime``: ``yes`` (``ros2 param set`` applies it), ``rebuilds`` (applied by
    rebuilding the policy) or ``no`` (read-only; the reason is in its descriptor).
    """
    from mpteleop.ros2.params import rebuilds

    lines = [
        "| parameter | type | default | range / choices | at runtime | meaning |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for spec in NODE_PARAMETERS:
        runtime = "no" if spec.read_only else ("rebuilds" if rebuilds(spec.name) else "yes")
        lines.append(
            f"| `{spec.name}` | {_ros_type(spec.default)} | `{json.dumps(spec.default)}` | "
            f"{_range_text(spec)} | {runtime} | {spec.description} |"
        )
    return "\n".join(lines) + "\n"


#: Parameter defaults of the assistance node in a simulated world.
SIM_WORLD_DEFAULTS: dict[str, object] = {
    "world.map_topic": "map",
    "world.scan_topic": "scan",
    # chosen when pruning 101 x 101 primitives cost ~70 ms a decision on a small machine
    # (pruned by pairs it now takes about 1 ms)
    "library.n": 51,
}


def _rcl_message(exc: Exception) -> str:
    """An ``RCLError``'s message on one line, without rcl's source locations."""
    text = " ".join(str(exc).split())
    text = text.split(", at /")[0]
    return text.removeprefix("failed to initialize rcl: ")


def run(ros_args: list[str] | None = None, *, sim: bool = False, sim_world: str = "") -> int:
    """Spin the assistance node (and the simulated robot) until SIGINT/SIGTERM.

    Parameters
    ----------
    ros_args : list of str, optional
        ``["--ros-args", ...]`` (parameters, remappings, ``--params-file``).
    sim : bool, default=False
        Also run :class:`~mpteleop.ros2.sim.SimRobotNode` in this process.
    sim_world : str, default=""
        An obstacle scenario for the simulated robot (implies ``sim``; "" : none).

    Returns
    -------
    int
        0 after a clean shutdown.

    Raises
    ------
    UsageError
        A ``--params-file`` that is missing, unreadable or not a ROS 2 parameters file
        (:func:`~mpteleop.ros2.params_file.check_ros_args`, before rclpy sees it), or ROS
        arguments that rcl refuses.
    """
    try:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise OSError(
            f"ROS 2 is not installed ({exc}); install the extra: pip install 'mpteleop[ros2]'"
        ) from None
    from mpteleop.ros2.node import AssistNode
    from mpteleop.ros2.sim import SIM_PARAMETERS, SimRobotNode, world_scenario

    scenario = world_scenario(sim_world) if sim_world else None
    sim = sim or scenario is not None

    check_ros_args(list(ros_args or []))  # a bad --params-file: one line naming it (exit 2)
    args = ["mpteleop", *(ros_args or [])]
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # rclpy's RCLError: arguments rcl refuses (after its log line)
        raise UsageError(f"ROS arguments refused: {_rcl_message(exc)}") from None
    stop = []

    def request_stop(signum, frame):
        stop.append(signum)

    previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    nodes = []
    executor = SingleThreadedExecutor()
    try:
        nodes.append(
            AssistNode(
                defaults=SIM_WORLD_DEFAULTS if scenario else None,
                other_names=SIM_PARAMETERS if sim else (),
            )
        )
        if sim:
            stamped = nodes[0].config["publish_stamped_twist"]
            nodes.append(SimRobotNode(stamped=stamped, world=scenario))
        for node in nodes:
            executor.add_node(node)
        while not stop:
            executor.spin_once(timeout_sec=0.05)
        nodes[0].get_logger().info("shutting down")
        return 0
    finally:
        if nodes:  # also when a callback raised: the robot must not keep the last command
            with contextlib.suppress(Exception):  # best effort: we are already failing
                nodes[0].stop()
                executor.spin_once(timeout_sec=0.05)  # let the zero command go out
        for s, handler in previous.items():
            signal.signal(s, handler)
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run(sys.argv[1:]))
