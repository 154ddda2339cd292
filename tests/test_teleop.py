import numpy as np
import pytest

from mpteleop.assist import DirectPolicy
from mpteleop.primitives import MotionState, air_library, ground_library
from mpteleop.teleop import STOP_INDEX, LoopConfig, TeleopLoop
from mpteleop.vehicles import KinematicVehicle


def make_loop(**cfg):
    lib = ground_library()
    loop = TeleopLoop(lib, DirectPolicy(), LoopConfig(**cfg))
    loop.reset(MotionState.steady([0.5, 0, 0], [0, 0, 1]))
    return lib, loop


def test_new_input_switches_and_held_input_keeps_action():
    lib, loop = make_loop()
    r = loop.step(0.0, np.array([0.5]))
    assert r.new_input and r.switched and r.index == 75
    r = loop.step(0.1, np.array([0.5]))
    assert not r.new_input and not r.switched and r.index == 75
    r = loop.step(0.2, np.array([0.505]))  # below the change threshold
    assert not r.new_input and r.index == 75
    r = loop.step(0.3, np.array([-1.0]))
    assert r.new_input and r.index == 0


def test_nan_and_inf_are_no_input_and_counted():
    lib, loop = make_loop()
    loop.step(0.0, np.array([0.2]))
    for k, bad in enumerate([np.nan, np.inf, -np.inf]):
        r = loop.step(0.1 * (k + 1), np.array([bad]))
        assert r.invalid and not r.new_input and r.index == 60
    assert loop.counts["invalid"] == 3


def test_out_of_range_is_clamped_and_counted():
    lib, loop = make_loop()
    r = loop.step(0.0, np.array([7.0]))
    assert r.clamped and r.index == 100 and r.stick[0] == 1.0
    assert loop.counts["clamped"] == 1


def test_wrong_shape_raises_and_state_unchanged():
    lib, loop = make_loop()
    loop.step(0.0, np.array([0.2]))
    with pytest.raises(ValueError, match=r"shape \(1,\)"):
        loop.step(0.1, np.array([0.1, 0.2]))
    assert loop.index == 60 and len(loop.records) == 1


def test_rate_bound_defers_fast_inputs():
    lib, loop = make_loop(input_rate_hz=10.0)
    loop.step(0.00, np.array([0.0]))
    r = loop.step(0.03, np.array([0.5]))
    assert r.rate_limited and not r.new_input and r.index == 50
    r = loop.step(0.06, np.array([0.6]))
    assert r.rate_limited
    r = loop.step(0.10, None)  # no fresh reading: the deferred one is used
    assert r.new_input and r.index == 80
    assert loop.counts["inputs"] == 2


def test_stale_input_commands_stop_then_resumes():
    lib, loop = make_loop(stale_timeout_s=0.5)
    loop.step(0.0, np.array([0.3]))
    for k in range(1, 6):
        r = loop.step(0.1 * k, None)
        assert not r.stale
    r = loop.step(0.6, None)
    assert r.stale and r.switched and r.index == STOP_INDEX
    assert np.allclose(loop.trajectory.state.command, 0.0)
    r = loop.step(0.7, np.array([0.3]))  # same value as before: still resumes
    assert r.new_input and r.index == 65
    # the stop primitive decelerates smoothly: speed never jumps
    out = loop.trajectory.sample(np.linspace(0.55, 1.5, 200))
    assert np.all(np.abs(np.diff(np.linalg.norm(out["x_dot"], axis=1))) < 0.05)


def test_stale_on_air_library_is_hover():
    lib = air_library(("v_x", "v_z", "omega"), n=11)
    loop = TeleopLoop(lib, DirectPolicy(), LoopConfig(stale_timeout_s=0.3))
    loop.reset(MotionState.at_rest([0, 0, 1]))
    loop.step(0.0, np.array([1.0, 1.0, 0.0]))
    for k in range(1, 10):
        loop.step(0.1 * k, None)
    out = loop.trajectory.sample(np.array([3.0]))
    assert np.allclose(out["x_dot"], 0.0, atol=1e-12)


def test_loop_config_validation():
    with pytest.raises(ValueError, match="input_rate_hz"):
        LoopConfig(input_rate_hz=0.0)
    with pytest.raises(ValueError, match="stale_timeout_s"):
        LoopConfig(stale_timeout_s=-1.0)


def test_closed_loop_kinematic_vehicle_follows_reference_exactly():
    from mpteleop.env import ScriptedOperator, TeleopEnv, run_episode

    lib = ground_library()
    env = TeleopEnv(lib, DirectPolicy(), KinematicVehicle())
    sticks = np.sin(np.linspace(0, 6, 60))
    episode = run_episode(
        env,
        ScriptedOperator(sticks),
        options={"start": MotionState.steady([0.5, 0, 0])},
        max_ticks=60,
    )
    log = episode.arrays(1)
    assert np.allclose(log["position"], log["reference"], atol=1e-12)
    assert log["new_input"].sum() > 40
    assert np.all(np.isfinite(log["position"]))
