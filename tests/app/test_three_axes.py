"""Three axes: the quadrotor's forward speed, climb and yaw from two sticks, end to end."""

import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")
pytest.importorskip("rotorpy", reason="needs the quadrotor extra")

from mpteleop.app.analyze import analyze_logs
from mpteleop.app.replay import replay_log
from mpteleop.app.session import THREE_AXES, Session, SessionConfig
from mpteleop.cli import main
from mpteleop.logs import read_session


class TwoSticks:
    def reset(self, *, seed=None):
        self.rng = np.random.default_rng(seed)

    def act(self, t, state):
        u = [0.6, 0.3 * np.sin(t), 0.4 * np.sin(1.3 * t)] + 0.05 * self.rng.standard_normal(3)
        return np.clip(u, -1, 1)


def test_three_axis_session_logs_replays_and_analyses(tmp_path):
    cfg = SessionConfig(
        "racetrack", "quadrotor", "adaptive", seed=2, max_duration=3.0, axes=THREE_AXES
    )
    path = tmp_path / "three.mcap"
    s = Session(cfg, TwoSticks(), clock="sim", log_path=path)
    s.run()
    assert s.env.library.space.names == THREE_AXES and s.env.library.size == 101**3
    assert s.latest.fan.shape == (101, 12, 2)  # the ω slice at the executing v_x, v_z
    assert s.latest.hud["speed_ms"] > 0 and np.isfinite(s.latest.hud["climb_ms"])
    log = read_session(path)
    assert log.session["n_actions"] == 3 and log.session["config"]["axes"] == list(THREE_AXES)
    readings = np.array([r for r in log.readings() if r is not None])
    assert readings.shape[1] == 3 and np.ptp(readings, axis=0).min() > 0.1
    assert len({int(i) for i in log.ticks["index"] if i >= 0}) > 3
    assert replay_log(log).ok  # identical selections
    res = analyze_logs([path], tmp_path / "an")
    row = res.rows[0]
    assert not res.skipped and np.isfinite(row["steering_entropy"])
    assert row["steering_entropy"] == row["steering_entropy_omega"]  # ω, not v_x
    assert np.isfinite(row["steering_entropy_v_z"])


def test_three_axes_are_refused_where_they_do_not_apply():
    with pytest.raises(ValueError, match="flying platform"):
        SessionConfig(platform="kinematic", axes=THREE_AXES)
    assert SessionConfig(scenario="forest", axes=THREE_AXES).axes == THREE_AXES  # pruned
    with pytest.raises(ValueError, match="axes must be one of"):
        SessionConfig(axes=("omega", "v_x"))


def test_drive_three_axes_with_two_sticks_of_the_virtual_gamepad(tmp_path, sdl, capsys):
    from mpteleop.devices import VirtualJoystick

    log = tmp_path / "pad.mcap"
    args = [
        "drive",
        "--axes",
        "v_x,v_z,omega",
        "--device",
        "gamepad",
        "--frames",
        "40",
        "--size",
        "480x270",
        "--log",
        str(log),
        "--condition",
        "none",
    ]
    with VirtualJoystick(n_axes=6, n_buttons=8) as vj:
        vj.set_axis(0, -0.5)  # left stick x: yaw
        vj.set_axis(1, -0.4)  # left stick y (up): climb
        vj.set_axis(3, -0.8)  # right stick y (up): forward speed
        assert main(args) == 0
    readings = np.array([r for r in read_session(log).readings() if r is not None])
    assert readings.shape[1] == 3
    # built-in mapping, inverted: every axis reads positive (faster, climb, turn left)
    assert (readings[-1] > 0.3).all()
    assert main(["replay", str(log)]) == 0
    assert "every logged selection was reproduced" in capsys.readouterr().out
