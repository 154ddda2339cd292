"""``mpteleop ros2``: the assistance as a ROS 2 node."""

from __future__ import annotations

import argparse

from mpteleop.cli.options import add_command
from mpteleop.platforms import get_platform


def add_parser(sub) -> None:
    """Register ``ros2`` on ``sub`` (``main`` hands it what follows ``--ros-args``)."""
    p = add_command(
        sub,
        "ros2",
        run,
        help="run the assistance as a ROS 2 node between a joystick and a robot",
        description="Subscribe to sensor_msgs/Joy (or geometry_msgs/Twist), run the chosen "
        "assistance and publish velocity commands on cmd_vel, the selected primitive, the "
        "available set and diagnostics. ROS arguments follow --ros-args (e.g. "
        "--ros-args --params-file params.yaml). Needs the ros2 extra.",
    )
    p.add_argument(
        "--sim",
        action="store_true",
        help="also run a kinematic robot that follows cmd_vel and publishes odom (a demo)",
    )
    p.add_argument(
        "--sim-world",
        metavar="NAME",
        choices=get_platform("kinematic").obstacle_scenarios,
        default="",
        help="run --sim in an obstacle scenario's world ("
        + ", ".join(get_platform("kinematic").obstacle_scenarios)
        + "): the robot starts at its start, publishes its map on map and a simulated "
        "LaserScan on scan, and the node prunes against both",
    )
    p.add_argument(
        "--print-params",
        action="store_true",
        help="print every node parameter with its default as a --params-file YAML and exit",
    )
    p.set_defaults(ros_args=[])


def run(args: argparse.Namespace) -> int:
    """Print the parameters, or run the node until it is stopped."""
    from mpteleop.ros2.main import defaults_yaml
    from mpteleop.ros2.main import run as run_node

    if args.print_params:
        print(defaults_yaml(), end="")
        return 0
    return run_node(args.ros_args, sim=args.sim, sim_world=args.sim_world)
