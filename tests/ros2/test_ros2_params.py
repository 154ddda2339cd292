"""Node parameters and input mapping (plain Python: no ROS needed)."""

import math

import numpy as np
import pytest

from mpteleop.assist.selector import select_per_axis
from mpteleop.intent import IntentConfig
from mpteleop.ros2.inputs import map_joy, map_twist, to_stick
from mpteleop.ros2.params import NODE_PARAMETERS, SPECS, JoyMapping, build_config
from mpteleop.ros2.session import build_library, build_policy


def test_every_parameter_is_described_and_its_default_valid():
    names = [s.name for s in NODE_PARAMETERS]
    assert len(names) == len(set(names))
    for spec in NODE_PARAMETERS:
        assert spec.description.strip(), spec.name
        spec.check(spec.default)
    cfg = build_config()
    assert cfg["condition"] == "adaptive" and cfg.channels == ("v_x", "omega")


def test_teleop_twist_joy_names_are_present():
    for name in (
        "require_enable_button",
        "enable_button",
        "enable_turbo_button",
        "axis_linear.x",
        "axis_angular.yaw",
        "scale_linear.x",
        "scale_angular.yaw",
        "scale_linear_turbo.x",
        "scale_angular_turbo.yaw",
        "inverted_reverse",
        "publish_stamped_twist",
        "frame",
    ):
        assert name in SPECS


@pytest.mark.parametrize(
    "values, match",
    [
        ({"library.n": 5000}, r"library.n.*\[2, 1001\]"),
        ({"condition": "magic"}, "choices"),
        ({"enable_button": 1.5}, "type int"),
        ({"scale_angular.yaw": math.nan}, "finite"),
        ({"nonsense": 1}, "unknown"),
        ({"library.channels": ["omega", "omega"]}, "distinct"),
        ({"library.channels": ["psi"]}, "choices"),
        ({"control_rate_hz": 5.0, "input_rate_hz": 10.0}, "control_rate_hz"),
        ({"joy_timeout_s": 0.05}, "joy_timeout_s"),
        ({"intent.reward.mode": "psychic"}, "choices"),
        ({"intent.reward.sigma_r": 0.0}, "intent.reward.sigma_r"),
    ],
)
def test_bad_parameters_are_refused_with_the_name(values, match):
    with pytest.raises(ValueError, match=match):
        build_config(values)


def test_intent_and_library_parameters_reach_their_configs():
    cfg = build_config(
        {
            "intent.reward.mode": "global",
            "intent.sampling.n_samples": 0,
            "intent.sampling.held_input_steps": 0.0,
            "intent.reward.queue_length": 4,
            "intent.features.bases": ["action"],
            "library.channels": ["omega"],
            "library.n": 21,
            "library.v_x": 0.3,
            "library.transition_time_s": 0.2,
            "condition": "lowpass",
            "lowpass.alpha": 0.25,
            "enable_button": 4,
            "scale_angular.yaw": 2,  # an int where a float is declared is accepted
        }
    )
    assert cfg.intent.reward.mode == "global" and cfg.intent.sampling.n_samples is None
    assert cfg.intent.sampling.held_input_steps is None and cfg.intent.reward.queue_length == 4
    assert cfg.intent.features.bases == ("action",)
    lib = build_library(cfg)
    assert lib.size == 21 and lib.kind == "ground" and lib.fixed["v_x"] == 0.3
    assert lib.transition_time == 0.2
    policy = build_policy(cfg)
    assert policy.name == "lowpass" and policy.alpha == 0.25
    assert cfg.joy.enable_button == 4 and cfg.joy.scales["omega"] == 2.0
    air = build_library(build_config({"library.channels": ["v_x", "v_z", "omega"]}))
    assert air.kind == "air" and air.space.ndim == 3


def test_joy_mapping_scales_enable_and_turbo():
    m = JoyMapping(enable_button=0, enable_turbo_button=1)
    axes = [0.5, -0.4, 0.0]
    s = map_joy(axes, [0, 0], m)
    assert not s.enabled and s.valid
    s = map_joy(axes, [1, 0], m)
    assert s.enabled and not s.turbo
    np.testing.assert_allclose(s.command, [-0.4 * 0.25, 0.5 * 1.5, 0.0])
    s = map_joy(axes, [0, 1], m)
    assert s.enabled and s.turbo
    np.testing.assert_allclose(s.command, [-0.4 * 0.5, 0.5 * 3.0, 0.0])
    # no enable button required: always enabled
    assert map_joy(axes, [], JoyMapping(require_enable_button=False)).enabled
    # inverted_reverse negates the yaw rate while backing up
    s = map_joy(axes, [1], JoyMapping(inverted_reverse=True))
    assert s.command[1] == pytest.approx(-0.75)


def test_bad_joy_messages_are_invalid_with_a_reason():
    m = JoyMapping(axes={"v_x": 1, "omega": 5, "v_z": -1})
    s = map_joy([0.1, 0.2], [1], m)
    assert not s.valid and "axis 5" in s.problem and "2 axes" in s.problem
    assert np.all(np.isnan(s.command))
    s = map_joy([0.1, math.nan], [1], JoyMapping())
    assert not s.valid and "not finite" in s.problem
    assert not map_twist(0.1, math.inf, 0.0).valid
    # a missing button counts as released
    assert not map_joy([0.0, 0.0], [], JoyMapping(enable_button=3)).enabled


def test_to_stick_reaches_the_library_selection():
    lib = build_library(build_config())
    s = map_joy([0.6, 0.8], [1], JoyMapping())  # omega 0.9 rad/s, v_x 0.2 m/s
    stick = to_stick(s.command, lib)
    assert stick.shape == (2,)
    index = select_per_axis(lib.space, stick)
    np.testing.assert_allclose(lib.commands(index)[0], [0.2, 0.9, 0.0], atol=1e-12)
    # a fixed-v_x library ignores the linear axis
    omega_only = build_library(build_config({"library.channels": ["omega"]}))
    assert to_stick(s.command, omega_only).shape == (1,)


def test_docs_table_lists_every_parameter_with_its_default():
    import json
    from pathlib import Path

    from mpteleop.ros2.main import params_table

    doc = (Path(__file__).parents[2] / "docs" / "ros2.md").read_text()
    assert params_table() in doc  # the table is the declarations', verbatim
    for spec in NODE_PARAMETERS:
        assert f"| `{spec.name}` |" in doc, spec.name
        row = next(line for line in doc.splitlines() if line.startswith(f"| `{spec.name}` |"))
        assert f"`{json.dumps(spec.default)}`" in row, row


def test_printed_defaults_are_a_params_file_of_the_defaults():
    yaml = pytest.importorskip("yaml")
    from mpteleop.cli import main
    from mpteleop.ros2.main import defaults_yaml

    loaded = yaml.safe_load(defaults_yaml())
    values = loaded["mpteleop"]["ros__parameters"]
    assert values == {s.name: s.default for s in NODE_PARAMETERS}
    assert build_config(values).values == build_config().values
    assert main(["ros2", "--print-params"]) == 0


def test_ros_args_only_for_the_ros2_command():
    from mpteleop.cli import main

    with pytest.raises(SystemExit):
        main(["primitives", "--ros-args", "-p", "x:=1"])


def test_ros2_without_ros_installed_is_a_clear_error(monkeypatch, capsys):
    import sys

    from mpteleop.cli import main

    monkeypatch.setitem(sys.modules, "rclpy", None)  # import rclpy → ImportError
    assert main(["ros2"]) == 1  # a failure of the environment, not of the usage
    err = capsys.readouterr().err
    assert "ROS 2 is not installed" in err and "mpteleop[ros2]" in err


def test_trend_tracker_parameters_reach_the_intent_config():
    cfg = build_config(
        {
            "intent.tracker.process_noise": [0.2, 1e-4, 1e-6],
            "intent.tracker.horizon": 0.25,
            "intent.belief.prior": "executed",
            "intent.sampling.method": "iid",
            "intent.sampling.refresh_on_hold": False,
            "intent.belief.change_mass": 0.2,
            "intent.tracker.noise_window": 20,
            "intent.belief.prior_width": "gain",
        }
    )
    i = cfg.intent
    assert i.tracker.process_noise == (0.2, 1e-4, 1e-6) and i.tracker.horizon == 0.25
    assert i.belief.prior == "executed" and i.sampling.method == "iid"
    assert i.sampling.refresh_on_hold is False
    assert i.belief.change_mass == 0.2 and i.tracker.noise_window == 20
    assert i.belief.prior_width == "gain"
    assert build_config().intent == IntentConfig()  # 0 = the decision period, as the default


@pytest.mark.parametrize(
    "values, message",
    [
        ({"intent.tracker.process_noise": []}, "non-empty list"),
        ({"intent.tracker.process_noise": [0.1, float("nan")]}, "finite"),
        ({"intent.tracker.process_noise": [0.1, -1.0]}, "every value"),
        ({"intent.tracker.process_noise": ["a"]}, "numbers"),
        ({"intent.belief.change_mass": 1.5}, "belief.change_mass"),
        ({"intent.tracker.noise_window": 2}, "tracker.noise_window"),
        ({"intent.sampling.method": "lucky"}, "choices"),
        ({"intent.sampling.refresh_on_hold": 1}, "bool"),
        ({"intent.gate.reversion": [0.1]}, "intent.gate.reversion"),
        ({"intent.gate.prior_reversion": -1.5}, "intent.gate.prior_reversion"),
    ],
)
def test_bad_trend_tracker_parameters_are_refused(values, message):
    with pytest.raises(ValueError, match=message):
        build_config(values)


# ------------------------------------------------------------------ --params-file
PARAMS_FILES = {
    "no ros__parameters": b"mpteleop:\n  x: 1\n",
    "a list": b"- 1\n- 2\n",
    "a scalar": b"5\n",
    "empty": b"",
    "node without parameters": b"mpteleop:\n",
    "empty ros__parameters": b"mpteleop:\n  ros__parameters:\n",
    "a value beside ros__parameters": b"mpteleop:\n  ros__parameters:\n    a: 1\n  b: 2\n",
    "no value": b"mpteleop:\n  ros__parameters:\n    a:\n",
    "a list of lists": b"mpteleop:\n  ros__parameters:\n    a: [[1], [2]]\n",
    "a list of mappings": b"mpteleop:\n  ros__parameters:\n    a: [{x: 1}]\n",
    "malformed YAML": b"a: [1\n",
    "a tab": b"mpteleop:\n\tros__parameters: {}\n",
    "not UTF-8": b"\xff\xfe",
    "deep": b"a: " + b"[" * 50_000,
}


@pytest.mark.parametrize("content", PARAMS_FILES.values(), ids=PARAMS_FILES.keys())
def test_a_malformed_params_file_is_a_usage_error_naming_it(tmp_path, content):
    from mpteleop.ros2.params_file import check_ros_args
    from mpteleop.validators import UsageError

    path = tmp_path / "p.yaml"
    path.write_bytes(content)
    with pytest.raises(UsageError, match=f"--params-file {path}: ") as exc:
        check_ros_args(["--ros-args", "--params-file", str(path)])
    assert "\n" not in str(exc.value)


def test_a_missing_or_unreadable_params_file_is_a_usage_error(tmp_path):
    from mpteleop.ros2.params_file import check_params_file, check_ros_args, params_files
    from mpteleop.validators import UsageError

    with pytest.raises(UsageError, match="missing.yaml: no such file"):
        check_params_file(str(tmp_path / "missing.yaml"))
    with pytest.raises(UsageError, match="is a folder"):
        check_params_file(str(tmp_path))
    with pytest.raises(UsageError, match="NUL"):
        check_params_file("a\0b.yaml")
    with pytest.raises(UsageError, match="needs a file name"):
        check_ros_args(["--ros-args", "-p", "a:=1", "--params-file"])
    args = ["--ros-args", "--params-file", "a.yaml", "--", "--params-file", "x"]
    assert params_files([*args, "--ros-args", "--params-file", "b.yaml"]) == ["a.yaml", "b.yaml"]


def test_params_files_of_the_ros_2_shape_pass(tmp_path):
    from mpteleop.ros2.main import defaults_yaml
    from mpteleop.ros2.params_file import check_params_file

    good = [
        defaults_yaml(),
        "/**:\n  ros__parameters:\n    condition: none\n",
        "ns:\n  mpteleop:\n    ros__parameters:\n      library:\n        n: 21\n",
        "mpteleop:\n  ros__parameters:\n    a: [1.0, 2.0]\n    b: 1e-05\n    c: 2024-01-01\n",
    ]
    for k, text in enumerate(good):
        path = tmp_path / f"good{k}.yaml"
        path.write_text(text)
        check_params_file(str(path))


def test_unknown_names_name_the_closest_valid_ones():
    from mpteleop.ros2.params import SPECS, unknown_names

    assert unknown_names(["condition", "scale_linear.x"], SPECS) == ""
    text = unknown_names(["scale_angular.yw", "polcy", "zzz"], SPECS)
    assert "'scale_angular.yw' (did you mean 'scale_angular.yaw'" in text
    assert "'polcy' (did you mean 'condition'?)" in text  # its former name, 'policy'
    assert "'zzz'" in text and "\n" not in text


def test_read_only_parameters_say_why_and_the_others_can_change():
    from mpteleop.ros2.params import SPECS, rebuilds

    assert "timer" in SPECS["control_rate_hz"].read_only
    assert "library" in SPECS["library.n"].read_only
    assert SPECS["world.margin"].read_only and SPECS["input_source"].read_only
    for name in ("scale_angular.yaw", "enable_button", "joy_timeout_s", "condition"):
        assert SPECS[name].read_only == "", name
    assert SPECS["intent.gate.kind"].read_only == "" and rebuilds("intent.gate.kind")
    assert rebuilds("condition") and not rebuilds("scale_angular.yaw")
