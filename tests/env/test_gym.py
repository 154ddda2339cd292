"""Gymnasium registration: gym.make, spaces and Gymnasium's own env checker."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the gym extra is not installed")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import mpteleop.env.gym  # noqa: E402,F401  (registers the ids)


@pytest.mark.filterwarnings("ignore:.*infinity:UserWarning")
@pytest.mark.parametrize("env_id", ["mpteleop/Racetrack-v0", "mpteleop/Lemniscate-v0"])
@pytest.mark.parametrize("assistance", ["none", "lowpass", "adaptive"])
def test_check_env_passes(env_id, assistance):
    env = gymnasium.make(env_id, assistance=assistance)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    env.close()


def test_racetrack_observation_and_reward():
    env = gymnasium.make("mpteleop/Racetrack-v0", assistance="adaptive")
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert env.action_space.shape == (1,)
    for k in range(20):
        action = np.array([0.1 * (k % 3)], np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        assert env.observation_space.contains(obs)
        assert reward == pytest.approx(-info["distance"]) and reward <= 0.0
        assert info["new_input"] and info["n_candidates"] > 0
    assert not (terminated or truncated)
    assert info["belief_mean"].shape == (1,)


def test_same_seed_same_rollout():
    def rollout(seed):
        env = gymnasium.make("mpteleop/Lemniscate-v0", assistance="adaptive")
        env.reset(seed=seed)
        env.action_space.seed(seed)
        out = []
        for _ in range(30):
            obs, *_ = env.step(env.action_space.sample())
            out.append(obs["position"])
        return np.array(out)

    np.testing.assert_array_equal(rollout(4), rollout(4))
    assert not np.array_equal(rollout(4), rollout(5))
