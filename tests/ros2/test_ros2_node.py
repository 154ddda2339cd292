"""The ROS 2 node end to end, each scenario in its own loopback-only network namespace.

A driver process (``_ros2_driver.py``) starts ``mpteleop ros2``, publishes Joy (or Twist)
and records what comes back; these tests check the records.
"""

from __future__ import annotations

import numpy as np
import pytest
from _ros2_harness import run_scenario, skip_reason

from mpteleop.assist.selector import select_per_axis
from mpteleop.ros2.inputs import map_joy, map_twist, to_stick
from mpteleop.ros2.params import build_config
from mpteleop.ros2.session import build_library

pytestmark = pytest.mark.skipif(skip_reason() is not None, reason=str(skip_reason()))

YAML_PARAMS = {
    "condition": "none",
    "enable_button": 3,
    "axis_angular.yaw": 2,
    "axis_linear.x": 4,
    "scale_angular.yaw": 2,  # an integer for a float parameter is accepted
    "scale_linear.x": 0.4,
    "control_rate_hz": 40.0,
    "joy_timeout_s": 0.4,
    "library.transition_time_s": 0.1,
    "publish_stamped_twist": True,
    "frame": "test_base",
}
AXES = [0.0, 0.0, 0.45, 0.0, 0.5]  # omega 0.9 rad/s, v_x 0.2 m/s with the YAML scales


def _yaml(values: dict) -> str:
    lines = ["mpteleop:", "  ros__parameters:"]
    for k, v in values.items():
        text = ("true" if v else "false") if isinstance(v, bool) else repr(v)
        lines.append(f"    {k}: {text}")
    return "\n".join(lines) + "\n"


def _expected(command: np.ndarray, values: dict) -> np.ndarray:
    """The library's selection for a physical command: (v_x, omega, v_z)."""
    lib = build_library(build_config(values))
    return lib.commands(select_per_axis(lib.space, to_stick(command, lib)))[0]


def _between(twists, t0, t1):
    return [tw for tw in twists if t0 <= tw[0] < t1]


@pytest.fixture(scope="module")
def joy_run(tmp_path_factory, warm_jit):
    tmp = tmp_path_factory.mktemp("ros2_joy")
    return run_scenario(
        "joy",
        tmp,
        yaml=_yaml(YAML_PARAMS),
        axes=AXES,
        buttons_on=[0, 0, 0, 1],
        buttons_off=[1, 0, 0, 0],
        stamped=True,
        bad_axes=[0.0, 0.0, 0.45],  # the v_x axis (4) is missing
    )


def test_yaml_enable_button_takes_effect(joy_run):
    m = joy_run["marks"]
    # button 0 (the default enable button) is pressed, but the YAML made it button 3
    assert _between(joy_run["twists"], m["start"], m["enable"]) == []
    reasons = [d["message"] for d in joy_run["diags"] if m["start"] < d["t"] < m["enable"]]
    assert any("enable button not pressed" in r for r in reasons), reasons


def test_twist_stream_rate_and_values_equal_the_library_selection(joy_run):
    m, twists = joy_run["marks"], joy_run["twists"]
    held = _between(twists, m["enable"] + 0.5, m["release"])
    # control_rate_hz: 40 from the YAML file (the default is 50). The publication stamps'
    # median interval is robust to ticks a loaded machine skips; the mean rate bounds it.
    median = float(np.median(np.diff([tw[5] for tw in held])))
    assert 0.8 / 40 < median < 1.2 / 40, median
    rate = (len(held) - 1) / (held[-1][0] - held[0][0])
    assert 24.0 < rate < 48.0, rate
    expected = _expected(
        map_joy(AXES, [0, 0, 0, 1], build_config(YAML_PARAMS).joy).command, YAML_PARAMS
    )
    np.testing.assert_allclose(expected, [0.2, 0.9, 0.0], atol=1e-12)
    got = np.array([tw[1:4] for tw in held], dtype=float)
    np.testing.assert_allclose(got, np.broadcast_to(expected, got.shape), atol=1e-9)
    assert {tw[4] for tw in held} == {"test_base"}  # stamped, with the YAML frame


def test_releasing_the_enable_button_sends_one_zero(joy_run):
    m, twists = joy_run["marks"], joy_run["twists"]
    after = _between(twists, m["release"], m["re_enable"])
    zeros = [tw for tw in after if tw[1:4] == [0.0, 0.0, 0.0]]
    # commands already in flight may still arrive; then one zero, and nothing after it
    assert len(zeros) == 1 and after[-1] is zeros[0], after
    assert zeros[0][0] - m["release"] < 0.3  # one Joy period and one control period
    reasons = [d["message"] for d in joy_run["diags"] if m["release"] < d["t"] < m["re_enable"]]
    assert any("enable button released" in r and "zero command sent" in r for r in reasons)
    # pressing it again resumes the stream
    assert len(_between(twists, m["re_enable"] + 0.2, m["silence"])) > 20


def test_stale_joy_sends_one_zero_and_says_why(joy_run):
    m, twists = joy_run["marks"], joy_run["twists"]
    after = _between(twists, m["silence"], m["end"])
    zeros = [tw for tw in after if tw[1:4] == [0.0, 0.0, 0.0]]
    assert len(zeros) == 1 and after[-1] is zeros[0], after  # commands until the timeout
    delay = zeros[0][0] - m["last_joy"]
    assert 0.4 < delay < 0.8, delay  # joy_timeout_s 0.4 after the last Joy
    # reported at once when it happens (joy_timeout_s 0.4 after the last Joy)
    last = [d for d in joy_run["diags"] if m["last_joy"] + 0.35 < d["t"] < m["end"]]
    assert last and "stale input" in last[-1]["message"], last[-1:]
    assert last[-1]["level"] == 1  # WARN
    assert last[-1]["values"]["stale"] == "True"


def test_joy_with_too_few_axes_stops_the_robot_and_says_why(joy_run):
    m, twists = joy_run["marks"], joy_run["twists"]
    after = _between(twists, m["bad"], m["bad_end"] + 0.3)
    zeros = [tw for tw in after if tw[1:4] == [0.0, 0.0, 0.0]]
    assert len(zeros) == 1 and after[-1] is zeros[0], after
    # invalid readings do not refresh the timeout: the stop comes after the last valid Joy
    assert 0.4 < zeros[0][0] - m["last_valid"] < 0.8
    errors = [d for d in joy_run["diags"] if m["bad"] < d["t"] < m["bad_end"] + 0.3]
    assert any(d["level"] == 2 and "axis 4 (v_x) missing" in d["message"] for d in errors)


def test_sigint_shuts_down_cleanly(joy_run):
    assert joy_run["exit_code"] == 0, joy_run["log"]


@pytest.fixture(scope="module")
def sim_run(tmp_path_factory, warm_jit):
    tmp = tmp_path_factory.mktemp("ros2_sim")
    # a long timeout: a loaded machine may delay the test's own Joy messages
    args = ["-p", "joy_timeout_s:=2.0"]
    # a reference path (a 4 m line ahead, latched) reaches the adaptive policy
    line = [[0.1 * k, 0.0] for k in range(41)]
    return run_scenario(
        "sim",
        tmp,
        ros_args=args,
        axes=[0.2, 0.8],
        buttons=[1],
        seconds=2.5,
        reference_path=line,
    )


def test_sim_robot_follows_the_adaptive_assistance(sim_run):
    assert sim_run["n_odom"] > 60  # 50 Hz odometry
    _t, x, y, child = sim_run["odom"][-1]
    assert child == "base_link"
    assert x > 0.25, sim_run["odom"]  # v_x 0.2 m/s for ≈2 s
    held = _between(sim_run["twists"], sim_run["marks"]["start"] + 1.0, sim_run["marks"]["end"])
    cmd = np.array([tw[1:4] for tw in held], dtype=float)
    assert np.all(np.abs(cmd[:, 0] - 0.2) < 0.05) and np.all(np.abs(cmd[:, 1] - 0.3) < 0.3)
    last = sim_run["diags"][-1]["values"]
    assert last["odometry"] == "odometry" and last["condition"] == "adaptive"
    assert float(last["belief_std.omega"]) >= 0.0
    # the latched reference path was taken and used from the engagement on
    assert last["reference_path_points"] == "41" and last["reference_path_problem"] == ""
    assert last["preview"] == "True"
    # the selected primitive starts at the robot (odometry) and the available set is drawn
    # (compared with the odometry the driver had when the path arrived, not the last one:
    # under load the two can be a few tenths of a second apart)
    _, px, py, _, _, n_poses, frame, robot = sim_run["paths"][-1]
    assert frame == "odom" and n_poses == 20
    assert robot is not None and np.hypot(px - robot[0], py - robot[1]) < 0.1
    assert sim_run["markers"][-1] > 0


def test_sigint_while_driving_sends_a_zero_and_exits_0(sim_run):
    assert sim_run["exit_code"] == 0, sim_run["log"]
    assert sim_run["twists"][-1][1:4] == [0.0, 0.0, 0.0]


def test_twist_input_source_with_lowpass_and_stamped_commands_to_the_sim(tmp_path, warm_jit):
    values = {"input_source": "twist", "condition": "lowpass", "joy_timeout_s": 2.0}
    args = [a for k, v in values.items() for a in ("-p", f"{k}:={v}")]
    args += ["-p", "publish_stamped_twist:=true"]
    run = run_scenario("sim", tmp_path, ros_args=args, twist=[0.2, 0.6], seconds=1.5, stamped=True)
    assert run["odom"][-1][1] > 0.1  # the sim robot follows TwistStamped commands too
    held = _between(run["twists"], run["marks"]["start"] + 0.8, run["marks"]["end"])
    assert len(held) > 20
    expected = _expected(map_twist(0.2, 0.6, 0.0).command, values)
    got = np.array([tw[1:4] for tw in held], dtype=float)
    np.testing.assert_allclose(got, np.broadcast_to(expected, got.shape), atol=1e-9)


def test_out_of_range_parameter_refuses_to_start(tmp_path):
    run = run_scenario("bad_param", tmp_path, ros_args=["-p", "library.n:=5000"])
    assert run["exit_code"] == 2  # a usage error
    assert "library.n" in run["log"], run["log"]
    assert "Traceback" not in run["log"]
    run = run_scenario("bad_param", tmp_path, ros_args=["-p", "condition:=magic"])
    assert run["exit_code"] == 2 and "condition" in run["log"] and "choices" in run["log"]


@pytest.mark.parametrize(
    "content",
    [None, b"a: [1\n", b"- 1\n", b"mpteleop:\n  x: 1\n"],
    ids=["missing", "malformed", "list", "shape"],
)
def test_a_bad_params_file_is_one_line_naming_it_exit_2(tmp_path, content):
    """Checked before rclpy: no rcl [ERROR] line, no RCLError over two lines."""
    path = tmp_path / "params.yaml"
    if content is not None:
        path.write_bytes(content)
    run = run_scenario("bad_param", tmp_path, ros_args=["--params-file", str(path)])
    assert run["exit_code"] == 2, run["log"]
    errors = [line for line in run["log"].splitlines() if "error" in line.lower()]
    assert len(errors) == 1 and str(path) in errors[0], run["log"]
    assert errors[0].startswith("mpteleop ros2: error: --params-file ")
    for text in ("[ERROR]", "RCLError", "internal error", "Traceback"):
        assert text not in run["log"], run["log"]
