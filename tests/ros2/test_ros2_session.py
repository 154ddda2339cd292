"""The node's session logic on the real TeleopEnv, driven by a fake clock (no ROS)."""

import numpy as np
import pytest

from mpteleop.assist.selector import select_per_axis
from mpteleop.ros2.inputs import InputSample, map_joy, to_stick
from mpteleop.ros2.params import build_config
from mpteleop.ros2.session import AssistSession
from mpteleop.ros2.vehicle import OdometryVehicle


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _session(**values):
    clock = FakeClock()
    cfg = build_config({"condition": "none", "control_rate_hz": 50.0, **values})
    vehicle = OdometryVehicle(clock, cfg["odom_timeout_s"])
    return AssistSession(cfg, vehicle), vehicle, clock, cfg


def _run(session, clock, seconds, sample=None, joy_rate=25.0, control_rate=50.0):
    """Advance the fake clock, feeding ``sample`` at joy_rate; returns the outputs.

    The outputs of the input events (what the node publishes at once) are among them.
    """
    outs = []
    n = round(seconds * control_rate)
    every = round(control_rate / joy_rate)
    for k in range(n):
        clock.t += 1.0 / control_rate
        if sample is not None and k % every == 0:
            out = session.on_input(sample, clock.t)
            if out.command is not None or out.stepped:
                outs.append((clock.t, out))
        outs.append((clock.t, session.tick(clock.t)))
    return outs


def _enabled(axes, cfg):
    return map_joy(axes, [1], cfg.joy)


def test_nothing_is_published_before_input_and_without_enable():
    s, _, clock, cfg = _session()
    assert all(o.command is None for _, o in _run(s, clock, 0.5))
    assert s.diagnostics(clock.t)[1] == "no input yet"
    outs = _run(s, clock, 0.5, map_joy([0.5, 0.5], [0], cfg.joy))
    assert all(o.command is None for _, o in outs)
    assert "enable button not pressed" in s.diagnostics(clock.t)[1]


def test_commands_converge_to_the_library_selection_through_the_env():
    s, _, clock, cfg = _session()
    sample = _enabled([0.6, 0.8], cfg)
    outs = _run(s, clock, 1.5, sample)
    cmds = np.array([o.command for _, o in outs])
    lib = s.library
    expected = lib.commands(select_per_axis(lib.space, to_stick(sample.command, lib)))[0]
    np.testing.assert_allclose(cmds[-10:], np.broadcast_to(expected, (10, 3)), atol=1e-12)
    # the env is stepped once per input tick (10 Hz), from the control ticks (50 Hz)
    assert sum(o.stepped for _, o in outs) == pytest.approx(15, abs=1)
    assert s.env.loop.counts["inputs"] == 1  # a held stick is one input
    level, message, values = s.diagnostics(clock.t)
    assert level == "ok" and message == "assisting (none)"
    assert values["message_rate_hz"] == pytest.approx(25.0, abs=1.0)
    assert values["selected_index"] == s.env.loop.index


def test_release_and_stale_each_send_one_zero_then_silence():
    s, _, clock, cfg = _session(joy_timeout_s=0.3)
    _run(s, clock, 0.5, _enabled([0.6, 0.8], cfg))
    outs = _run(s, clock, 0.5, map_joy([0.6, 0.8], [0], cfg.joy))
    published = [o.command for _, o in outs if o.command is not None]
    assert len(published) == 1 and np.all(published[0] == 0.0)
    assert "enable button released" in s.diagnostics(clock.t)[1]
    _run(s, clock, 0.5, _enabled([0.6, 0.8], cfg))
    assert s.status.engaged and s.status.engagements == 2
    outs = _run(s, clock, 1.0)  # no more Joy
    published = [(t, o.command) for t, o in outs if o.command is not None]
    zeros = [(t, c) for t, c in published if np.all(c == 0.0)]
    assert len(zeros) == 1
    t_zero = zeros[0][0]
    assert all(t < t_zero for t, c in published if np.any(c != 0.0))
    message = s.diagnostics(clock.t)[1]
    assert "stale input" in message and "zero command sent" in message


def test_invalid_input_is_reported_and_does_not_keep_the_robot_moving():
    s, _, clock, cfg = _session(joy_timeout_s=0.3)
    _run(s, clock, 0.5, _enabled([0.6, 0.8], cfg))
    bad = map_joy([0.6], [1], cfg.joy)  # axis 1 missing
    assert not bad.valid
    outs = _run(s, clock, 0.6, bad)
    assert s.status.invalid_inputs > 0
    level, message, _ = s.diagnostics(clock.t)
    assert level == "error" and "axis 1" in message
    zeros = [o for _, o in outs if o.command is not None and np.all(o.command == 0.0)]
    assert len(zeros) == 1 and not s.status.engaged  # invalid readings do not refresh


def test_episode_starts_at_the_odometry_pose_and_vehicle_reports_it():
    s, vehicle, clock, cfg = _session()
    vehicle.observe(np.array([2.0, -1.0, 0.0]), 0.5, np.array([0.0, 0.0, 0.0]), 0.0)
    _run(s, clock, 0.3, _enabled([0.0, 0.8], cfg))
    start = s.env.trajectory.segments[0].state
    np.testing.assert_allclose(start.position, [2.0, -1.0, 0.0])
    assert start.yaw == 0.5
    assert vehicle.source == "odometry"
    # the visuals are anchored at the robot
    positions, yaws, paths = s.visual(clock.t, max_primitives=7)
    np.testing.assert_allclose(positions[0], [2.0, -1.0, 0.0], atol=1e-9)
    assert paths.shape[0] == 4 and positions.shape == (20, 3) and yaws.shape == (20,)  # 2 × 2
    # odometry goes old: dead reckoning on the executed trajectory
    clock.t += 1.0
    outs = _run(s, clock, 0.3, _enabled([0.0, 0.8], cfg))
    assert outs[-1][1].command is not None
    assert vehicle.source == "dead reckoning" and vehicle.n_dead_reckoning > 0


def test_adaptive_session_reports_belief_width():
    s, _, clock, _cfg = _session(
        condition="adaptive", **{"library.channels": ["omega"], "library.n": 51}
    )
    rng = np.random.default_rng(0)
    for _ in range(20):
        _run(
            s, clock, 0.1, InputSample(np.array([0.5, 1.0 + 0.2 * rng.normal(), 0.0]), True, False)
        )
    values = s.diagnostics(clock.t)[2]
    assert 0.0 < values["belief_std.omega"] < 3.0
    assert 1 <= values["n_available"] <= 51


def test_available_set_is_sampled_over_every_axis_without_enumerating_it():
    s, _, _, _ = _session()
    sample = s.available_sample(101)  # 101 × 101 library: 10 values per axis
    multi = s.library.space.unravel(sample)
    assert sample.size == 100 and len(set(multi[:, 0])) == 10 and len(set(multi[:, 1])) == 10
    air, _, _, _ = _session(**{"library.channels": ["v_x", "v_z", "omega"]})
    assert air.n_available() == 101**3
    assert air.available_sample(101).size == 4**3


def test_a_long_engagement_keeps_bounded_memory():
    s, _, clock, cfg = _session()
    for k in range(140):  # 70 s, a new stick value every 0.5 s
        _run(s, clock, 0.5, _enabled([0.6 if k % 2 else -0.6, 0.8], cfg))
    assert s.status.engagements == 1
    traj = s.env.trajectory
    assert traj.n_forgotten > 0 and len(traj.segments) < 140
    assert len(s.env.loop.records) <= s.env.loop.config.max_records
    assert s.tick(clock.t + 0.02).command is not None  # still commanding


def test_reference_path_reaches_the_adaptive_policy_at_the_next_engagement():
    s, _, clock, cfg = _session(condition="adaptive")
    line = np.c_[np.linspace(0.0, 5.0, 51), np.zeros(51), np.zeros(51)]
    assert s.set_reference_path(line) == ""
    assert s.policy.reference_path is not None and not s.policy.reference_path.closed
    _run(s, clock, 0.5, _enabled([0.5, 0.5], cfg))  # engages: the policy's episode starts
    assert s.status.engaged and s.policy.preview is not None
    values = s.diagnostics(clock.t)[2]
    assert values["reference_path_points"] == 51 and values["preview"] is True
    assert values["reference_path_problem"] == ""
    # a loop (end on the start) is a closed path without the repeated point
    a = np.linspace(0.0, 2 * np.pi, 41)
    loop = np.c_[np.cos(a), np.sin(a), np.zeros(41)]
    assert s.set_reference_path(loop) == ""
    closed = s.policy.reference_path
    assert closed.closed and closed.n_segments == 40  # no zero-length closing segment


@pytest.mark.parametrize(
    ("points", "problem"),
    [
        (np.zeros((1, 3)), "at least 2 points"),
        (np.zeros((5, 2)), "at least 2 points"),
        (np.array([[0.0, 0, 0], [np.nan, 0, 0]]), "non-finite"),
        (np.zeros((4, 3)), "zero length"),
    ],
)
def test_bad_reference_path_is_refused_and_keeps_the_previous_one(points, problem):
    s, _, _, _ = _session(condition="adaptive")
    good = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    assert s.set_reference_path(good) == ""
    before = s.policy.reference_path
    assert problem in s.set_reference_path(points)
    assert s.policy.reference_path is before
    assert problem in s.diagnostics(0.0)[2]["reference_path_problem"]


def test_reference_path_in_another_frame_is_refused():
    s, _, _, cfg = _session(condition="adaptive")
    line = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    assert "is not world_frame" in s.set_reference_path(line, "map" + cfg["world_frame"])
    assert s.policy.reference_path is None
    assert s.set_reference_path(line, cfg["world_frame"]) == ""


def test_reference_path_with_a_policy_that_has_none_is_refused():
    s, _, _, _ = _session(condition="none")
    assert "does not use a path" in s.set_reference_path(np.array([[0.0, 0, 0], [1.0, 0, 0]]))


def test_an_input_is_decided_at_its_arrival_at_most_once_per_input_period():
    s, _, clock, cfg = _session()
    _run(s, clock, 0.5, _enabled([0.0, 0.8], cfg))
    inputs = s.env.loop.counts["inputs"]
    clock.t += 0.007  # between two control ticks
    out = s.on_input(_enabled([0.6, 0.8], cfg), clock.t)
    assert out.stepped == 1 and s.env.loop.counts["inputs"] == inputs + 1
    assert s.env.loop.last_time == pytest.approx(clock.t - s._t0)
    # the first command already leaves the old one (half a control period ahead)
    assert out.command is not None and out.command[1] != 0.0
    # a change 30 ms later waits for the input period, then is decided without a new message
    clock.t += 0.03
    assert s.on_input(_enabled([-0.6, 0.8], cfg), clock.t).command is None
    assert s.env.loop.counts["inputs"] == inputs + 1
    t_decided = clock.t - 0.03 + 0.1
    while s.env.loop.counts["inputs"] == inputs + 1:
        clock.t += 0.02
        s.tick(clock.t)
    assert t_decided <= clock.t < t_decided + 0.02 + 1e-9
    # an unchanged stick is not stepped at its arrival (the next step is a poll)
    clock.t += 0.005
    assert s.on_input(_enabled([-0.6, 0.8], cfg), clock.t).stepped == 0


def test_stale_input_keeps_one_state_key_while_its_age_grows():
    s, _, clock, cfg = _session()
    _run(s, clock, 0.5, _enabled([0.6, 0.8], cfg))
    outs = _run(s, clock, 2.0)  # no more Joy
    assert sum(o.command is not None for _, o in outs) >= 1
    keys = set()
    for _ in range(50):
        clock.t += 0.02
        s.tick(clock.t)
        keys.add(s.state_key())
    assert len(keys) == 1 and "stale input" in next(iter(keys))


def _drive_adaptive(s, clock, cfg, seconds=2.0):
    rng = np.random.default_rng(1)
    for _ in range(round(seconds / 0.1)):
        _run(s, clock, 0.1, _enabled([0.5 + 0.3 * rng.normal(), 0.8], cfg))


def test_the_belief_survives_disengagement_and_a_reset_starts_it_afresh():
    s, _, clock, cfg = _session(condition="adaptive")
    _drive_adaptive(s, clock, cfg)
    models = [d.reward for d in s.policy.dims]
    assert models[0].n_rfs > 0
    _run(s, clock, 0.3, map_joy([0.0, 0.0], [0], cfg.joy))  # released
    assert not s.status.engaged
    _drive_adaptive(s, clock, cfg, 0.3)
    assert s.status.engagements == 2
    assert [d.reward for d in s.policy.dims] == models  # the same learnt models
    values = s.diagnostics(clock.t)[2]
    assert values["belief_inputs"] > values["loop.inputs"] > 0  # learnt over two episodes
    assert s.env.trajectory.segments[0].state.t > 2.0  # episode time goes on
    s.reset_belief()  # while engaged: at once
    assert s.policy.dims[0].reward is not models[0]
    assert s.diagnostics(clock.t)[2]["belief_resets"] == 1
    assert s.diagnostics(clock.t)[2]["belief_inputs"] == 0


def test_without_keep_belief_each_engagement_starts_afresh():
    s, _, clock, cfg = _session(condition="adaptive", keep_belief=False)
    _drive_adaptive(s, clock, cfg)
    model = s.policy.dims[0].reward
    _run(s, clock, 0.3, map_joy([0.0, 0.0], [0], cfg.joy))
    _drive_adaptive(s, clock, cfg, 0.3)
    assert s.status.engagements == 2 and s.policy.dims[0].reward is not model


def test_the_adaptive_policy_learns_after_the_decisions_command():
    s, _, clock, cfg = _session(condition="adaptive")
    _run(s, clock, 0.5, _enabled([0.0, 0.8], cfg))
    s.settle()
    clock.t += 0.005
    out = s.on_input(_enabled([0.6, 0.8], cfg), clock.t)
    assert out.stepped == 1 and s.policy.pending  # selected; the learning waits
    record = s.status.last_record
    assert "belief_var" not in record.info
    s.settle()
    assert not s.policy.pending and "belief_var" in record.info
