"""Launch the assistance between ``joy_node`` and a robot: ``ros2 launch mpteleop.launch.py``.

Needs a ROS 2 install with ``launch``, ``launch_ros`` and the ``joy`` package (and
``twist_mux`` with ``use_twist_mux:=true``), and ``mpteleop`` on the PATH
(``pip install 'mpteleop[ros2]'`` in the Python that ROS uses). Arguments:

* ``params_file``: the node's parameters (default: ``params.yaml`` beside this file);
* ``cmd_vel``: where the assisted commands go (default ``cmd_vel``);
* ``use_twist_mux``: put ``twist_mux`` after the node (``twist_mux.yaml``): the
  assisted joystick commands on ``cmd_vel_joy`` win over a planner's ``cmd_vel_nav``
  while the enable button is held;
* ``sim``: add mpteleop's kinematic robot (``--sim``) instead of a real one.
"""

from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

HERE = Path(__file__).resolve().parent


def generate_launch_description() -> LaunchDescription:
    """joy_node → mpteleop (→ twist_mux) → the robot, per the launch arguments."""
    params = LaunchConfiguration("params_file")
    cmd_vel = LaunchConfiguration("cmd_vel")
    mux = LaunchConfiguration("use_twist_mux")
    sim = LaunchConfiguration("sim")
    # mpteleop is a pip-installed command, not a ROS package: it runs as a process
    assist = ["mpteleop", "ros2", "--ros-args", "--params-file", params]
    out = PythonExpression(["'cmd_vel_joy' if '", mux, "' == 'true' else '", cmd_vel, "'"])
    return LaunchDescription(
        [
            DeclareLaunchArgument("params_file", default_value=str(HERE / "params.yaml")),
            DeclareLaunchArgument("cmd_vel", default_value="cmd_vel"),
            DeclareLaunchArgument("use_twist_mux", default_value="false"),
            DeclareLaunchArgument("sim", default_value="false"),
            Node(package="joy", executable="joy_node", name="joy_node", parameters=[params]),
            ExecuteProcess(
                cmd=[*assist, "-r", ["cmd_vel:=", out]],
                output="screen",
                condition=UnlessCondition(sim),
            ),
            ExecuteProcess(
                cmd=["mpteleop", "ros2", "--sim", *assist[2:], "-r", ["cmd_vel:=", out]],
                output="screen",
                condition=IfCondition(sim),
            ),
            Node(
                package="twist_mux",
                executable="twist_mux",
                parameters=[str(HERE / "twist_mux.yaml")],
                remappings=[("cmd_vel_out", cmd_vel)],
                condition=IfCondition(mux),
            ),
        ]
    )
