"""TeleopEnv: the Gymnasium-shaped contract, seeding, clocks, termination and failure."""

import math

import numpy as np
import pytest

from mpteleop.assist import AdaptivePolicy, DirectPolicy
from mpteleop.env import (
    EpisodeRecorder,
    ScriptedOperator,
    SimClock,
    TeleopEnv,
    WallClock,
    child_seeds,
    run_episode,
)
from mpteleop.metrics import TrialStatus
from mpteleop.primitives import MotionState, ground_library
from mpteleop.scenarios import get_scenario
from mpteleop.vehicles import KinematicVehicle


def _env(scenario="lemniscate", policy=None, **kw):
    sc = get_scenario(scenario) if scenario else None
    lib = ground_library(v_x=0.5)
    return TeleopEnv(lib, policy or DirectPolicy(), KinematicVehicle(), sc, **kw)


def test_reset_and_step_shapes_and_info():
    env = _env("racetrack")
    obs, info = env.reset(seed=3)
    assert set(obs) == {"position", "velocity", "yaw", "yaw_rate", "path_ahead"}
    assert obs["path_ahead"].shape == (8, 2) and obs["yaw"].shape == (1,)
    assert info["seeds"] == child_seeds(3) == env.seeds
    assert env.time == 0.0 and env.n_ticks == 0
    obs, reward, terminated, truncated, info = env.step(np.array([0.2]))
    assert not (terminated or truncated) and env.time == pytest.approx(0.1)
    assert info["record"].new_input and info["record"].index >= 0
    assert reward == pytest.approx(-info["distance"]) and reward <= 0
    assert set(info["timing"]) == {"policy_s", "vehicle_s", "overrun_s"}
    # the path ahead lies in front of the vehicle on the straight start of the racetrack
    assert np.all(obs["path_ahead"][:, 0] > 0)


def test_lemniscate_hides_its_path_and_free_driving_has_no_reward():
    obs, _ = _env("lemniscate").reset(seed=0)
    assert "path_ahead" not in obs
    env = _env(None, max_duration=1.0)
    env.reset(seed=0)
    for _ in range(10):
        _, reward, terminated, truncated, info = env.step(np.array([0.0]))
        assert reward == 0.0 and math.isnan(info["distance"]) and not terminated
    assert truncated and env.status is TrialStatus.TIMEOUT


def test_same_seed_same_episode_different_seed_different_policy_draws():
    def run(seed):
        env = _env("lemniscate", AdaptivePolicy())
        op = env.scenario.make_operator("B")
        ep = run_episode(env, op, seed=seed, max_ticks=60)
        return ep.arrays(1)

    a, b, c = run(5), run(5), run(6)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert any(not np.array_equal(a[k], c[k]) for k in ("stick", "index"))


def test_lap_terminates_and_stepping_after_the_end_raises():
    sc = get_scenario("lemniscate").replace(max_duration=0.5)
    env = TeleopEnv(ground_library(), DirectPolicy(), KinematicVehicle(), sc)
    ep = run_episode(env, ScriptedOperator(np.zeros(100)), seed=0)
    assert len(ep) == 5 and env.status is TrialStatus.TIMEOUT
    with pytest.raises(RuntimeError, match="ended"):
        env.step(np.array([0.0]))
    env.reset(seed=0)  # a new episode may start
    env.step(np.array([0.0]))


def test_step_before_reset_and_bad_options():
    env = _env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0.0]))
    with pytest.raises(RuntimeError, match="reset"):
        _ = env.time
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"begin": 1})
    with pytest.raises(ValueError, match="MotionState"):
        env.reset(options={"start": (0, 0, 0)})
    with pytest.raises(ValueError, match="max_duration"):
        _env(max_duration=0.0)


def test_diverging_vehicle_ends_the_episode_as_failed():
    class Diverges(KinematicVehicle):
        def step(self, t, dt, reference):
            if t > 0.25:
                raise FloatingPointError("diverged")
            return super().step(t, dt, reference)

    env = TeleopEnv(ground_library(), DirectPolicy(), Diverges(), get_scenario("lemniscate"))
    ep = run_episode(env, ScriptedOperator(np.zeros(50)), seed=0)
    assert env.status is TrialStatus.FAILED and env.failure == "diverged"
    assert len(ep) == 4 and ep.final["status"] is TrialStatus.FAILED


def test_wall_clock_sleeps_to_each_tick_and_reports_overruns():
    now = [100.0]
    slept = []

    def sleep(dt):
        slept.append(dt)
        now[0] += dt

    clock = WallClock(sleep=sleep, now=lambda: now[0])
    env = _env(None, clock=clock)
    env.reset(seed=0, options={"start": MotionState.steady([0.5, 0, 0])})
    env.step(np.array([0.0]))  # tick 0 is due at once
    assert slept == []
    env.step(np.array([0.0]))  # tick 1 is due 0.1 s after the start
    assert slept == [pytest.approx(0.1)]
    now[0] += 0.35  # a slow driver: tick 2 (due at +0.2 s) runs at +0.45 s
    _, _, _, _, info = env.step(np.array([0.0]))
    assert info["timing"]["overrun_s"] == pytest.approx(0.25)
    assert isinstance(_env().clock, SimClock)
    with pytest.raises(ValueError, match="clock"):
        _env(clock="fast")


def test_recorder_arrays_line_up_with_the_ticks():
    env = _env("lemniscate")
    rec = run_episode(env, ScriptedOperator(np.linspace(-1, 1, 30)), seed=1, max_ticks=30)
    assert isinstance(rec, EpisodeRecorder) and len(rec) == 30
    arr = rec.arrays(1)
    np.testing.assert_allclose(arr["t"], 0.1 * np.arange(30), atol=1e-12)
    assert arr["position"].shape == (30, 3) and arr["reference"].shape == (30, 3)
    # the kinematic vehicle observed at each tick is at that tick's reference
    np.testing.assert_allclose(arr["position"][1:], arr["reference"][1:], atol=1e-12)


def test_an_event_tick_runs_at_its_time_and_restarts_the_grid():
    env = _env(None)
    env.reset(seed=0)
    env.step(None)  # t = 0; the vehicle runs to 0.1
    *_, info = env.step(np.array([0.4]), t=0.03)  # an input arriving before the next tick
    assert info["t"] == 0.03 and info["record"].new_input
    assert env.time == pytest.approx(0.13) and info["state"].t == pytest.approx(0.13)
    *_, info = env.step(None)
    assert info["t"] == pytest.approx(0.13) and env.time == pytest.approx(0.23)
    *_, info = env.step(None, t=0.5)  # late: the vehicle runs from 0.23 on to 0.6
    assert info["state"].t == pytest.approx(0.6) and env.time == pytest.approx(0.6)
    with pytest.raises(ValueError, match="not before the previous tick"):
        env.step(None, t=0.4)
    with pytest.raises(ValueError, match="finite"):
        env.step(None, t=math.nan)


def test_event_ticks_keep_the_loops_rate_bound():
    env = _env(None)
    env.reset(seed=0)
    assert env.loop.accepts(0.0, np.array([0.2]))
    env.step(np.array([0.2]), t=0.0)
    assert not env.loop.accepts(0.05, np.array([0.6]))  # within the input period
    assert not env.loop.accepts(0.2, np.array([0.2]))  # unchanged: not a new input
    assert not env.loop.accepts(0.2, np.array([np.nan]))  # invalid
    assert env.loop.accepts(0.1, np.array([0.6]))
    *_, info = env.step(np.array([0.6]), t=0.05)
    assert info["record"].rate_limited and not info["record"].new_input
    *_, info = env.step(np.array([0.6]), t=0.1)
    assert info["record"].new_input


def test_keep_policy_resumes_the_adaptive_belief_and_otherwise_resets_it():
    env = _env(None, policy=AdaptivePolicy())
    env.reset(seed=0)
    for k in range(30):
        env.step(np.array([0.6 * math.sin(0.3 * k)]))
    learnt = [d.w.copy() for d in env.policy.dims]
    models = [d.reward for d in env.policy.dims]
    assert env.policy.dims[0].tracker.started and models[0].n_rfs > 0
    start = MotionState.at_rest((1.0, 2.0, 0.0), 0.3, t=env.time + 5.0)
    env.reset(seed=0, options={"start": start, "keep_policy": True})
    for d, w, m in zip(env.policy.dims, learnt, models, strict=True):
        np.testing.assert_array_equal(d.w, w)
        assert d.reward is m
    assert len(env.policy._actions) == 0  # the executed history starts empty
    env.reset(seed=0, options={"start": start})
    assert not env.policy.dims[0].tracker.started  # reset: a fresh model
    assert env.policy.dims[0].reward is not models[0]
    with pytest.raises(ValueError, match="keep_policy"):
        env.reset(options={"keep_policy": 1})


@pytest.mark.parametrize("finish_after_step", [True, False])
def test_a_deferred_adaptive_update_gives_the_same_episode(finish_after_step):
    envs = [_env(None, policy=AdaptivePolicy()) for _ in range(2)]
    envs[1].policy.defer_update = True
    records = [[], []]
    for env, out in zip(envs, records, strict=True):
        env.reset(seed=4)
        for k in range(40):
            *_, info = env.step(np.array([0.7 * math.sin(0.25 * k)]))
            if env.policy.defer_update and finish_after_step:
                env.policy.finish()
            out.append(info["record"])
    envs[1].policy.finish()
    for a, b in zip(*records, strict=True):
        assert a.index == b.index
        np.testing.assert_array_equal(a.info.get("belief_var"), b.info.get("belief_var"))
    np.testing.assert_array_equal(envs[0].policy.available[0], envs[1].policy.available[0])
