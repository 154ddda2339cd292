"""The ROS 2 examples (examples/ros2): params files the node accepts, a launch file.

No ROS needed: the launch file is read, not run (launch_ros has no PyPI wheel).
"""

import ast
from pathlib import Path

import pytest

from mpteleop.ros2.params import SPECS, build_config, unknown_names
from mpteleop.ros2.params_file import check_params_file

EXAMPLES = Path(__file__).parents[2] / "examples" / "ros2"


@pytest.mark.parametrize("name", ["params.yaml", "assist_planner.yaml"])
def test_example_params_are_accepted_by_the_node(name):
    yaml = pytest.importorskip("yaml")
    path = EXAMPLES / name
    check_params_file(str(path))
    values = yaml.safe_load(path.read_text())["mpteleop"]["ros__parameters"]
    assert unknown_names(values, SPECS) == ""
    build_config(values)


def test_twist_mux_example_has_the_topic_the_launch_file_remaps_to():
    yaml = pytest.importorskip("yaml")
    mux = yaml.safe_load((EXAMPLES / "twist_mux.yaml").read_text())
    topics = mux["twist_mux"]["ros__parameters"]["topics"]
    assert topics["joystick"]["topic"] == "cmd_vel_joy"
    assert topics["joystick"]["priority"] > topics["navigation"]["priority"]
    assert "cmd_vel_joy" in (EXAMPLES / "mpteleop.launch.py").read_text()


def test_launch_file_is_a_launch_description_naming_existing_files():
    text = (EXAMPLES / "mpteleop.launch.py").read_text()
    tree = ast.parse(text)
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    for name in ("params.yaml", "twist_mux.yaml"):
        assert f'"{name}"' in text and (EXAMPLES / name).exists()
