"""Gymnasium: registration on ``import mpteleop``, spaces, rendering and Gymnasium's checker."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from _gym_rollout import assert_same, rollout

gymnasium = pytest.importorskip("gymnasium", reason="the gym extra is not installed")

from gymnasium.error import DependencyNotInstalled  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import mpteleop  # noqa: E402
from mpteleop.teleop import LoopConfig  # noqa: E402

SRC = Path(mpteleop.__file__).resolve().parents[1]


def _fresh_python(code: str) -> subprocess.CompletedProcess:
    path = os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path}
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


def test_gym_make_in_a_fresh_interpreter_needs_only_import_mpteleop():
    out = _fresh_python(
        """
        import sys
        import gymnasium as gym
        import mpteleop

        heavy = [m for m in ("numba", "scipy", "matplotlib", "mpteleop.env", "mpteleop.app")
                 if m in sys.modules]
        assert not heavy, f"import mpteleop imported {heavy}"
        gym.register_envs(mpteleop)
        env = gym.make("mpteleop/Racetrack-v0")
        obs, info = env.reset(seed=0)
        assert set(obs) == {"position", "velocity", "yaw", "yaw_rate", "path_ahead"}
        print(type(env.unwrapped).__module__, type(env.unwrapped).__name__)
        env.close()
        """
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["mpteleop.app.gym", "TeleopGymEnv"]


def test_gym_make_module_prefix_imports_mpteleop():
    out = _fresh_python(
        """
        import gymnasium as gym

        env = gym.make("mpteleop:mpteleop/Lemniscate-v0", condition="lowpass")
        env.reset(seed=1)
        env.step(env.action_space.sample())
        print(env.spec.id)
        """
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "mpteleop/Lemniscate-v0"


def test_register_envs_and_registration_is_idempotent():
    gymnasium.register_envs(mpteleop)
    for env_id, scenario in mpteleop.GYM_ENV_IDS.items():
        spec = gymnasium.spec(env_id)
        assert spec.entry_point == "mpteleop.app.gym:TeleopGymEnv"
        assert spec.kwargs == {"scenario": scenario}
    mpteleop._register_gym_envs()  # a second registration changes nothing
    assert gymnasium.spec("mpteleop/Racetrack-v0").kwargs == {"scenario": "racetrack"}


@pytest.mark.filterwarnings("ignore:.*infinity:UserWarning")
@pytest.mark.parametrize("env_id", ["mpteleop/Racetrack-v0", "mpteleop/Lemniscate-v0"])
@pytest.mark.parametrize("condition", ["none", "lowpass", "adaptive"])
def test_check_env_passes(env_id, condition):
    env = gymnasium.make(env_id, condition=condition)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    env.close()


@pytest.mark.filterwarnings("ignore:.*infinity:UserWarning")
def test_check_env_passes_with_rendering(sdl):
    # with a spec, check_env also makes and renders the env in every declared render mode
    env = gymnasium.make("mpteleop/Racetrack-v0", condition="adaptive", render_mode="rgb_array")
    check_env(env.unwrapped)
    env.close()


def test_racetrack_observation_and_reward():
    env = gymnasium.make("mpteleop/Racetrack-v0", condition="adaptive")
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


def _rollout(env_id, seed, n=30, render_mode=None):
    return rollout(env_id, seed, "adaptive", n, render_mode)


_assert_same = assert_same


def test_same_seed_same_rollout():
    steps, _ = _rollout("mpteleop/Lemniscate-v0", 4)
    _assert_same(steps, _rollout("mpteleop/Lemniscate-v0", 4)[0])
    other, _ = _rollout("mpteleop/Lemniscate-v0", 5)
    assert not np.array_equal(steps[-1][0]["position"], other[-1][0]["position"])


def test_same_seed_same_frames(sdl):
    steps, frames = _rollout("mpteleop/Racetrack-v0", 2, n=15, render_mode="rgb_array")
    steps2, frames2 = _rollout("mpteleop/Racetrack-v0", 2, n=15, render_mode="rgb_array")
    _assert_same(steps, steps2)
    _assert_same(frames, frames2)


def test_rgb_array_frame_shape_dtype_and_motion(sdl):
    env = gymnasium.make("mpteleop/Racetrack-v0", render_mode="rgb_array", render_size=(320, 240))
    assert env.metadata["render_fps"] == 10
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.render()
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    assert first.flags.c_contiguous
    previous, changed = first, 0
    for _ in range(10):
        env.step(np.array([0.5], np.float32))
        frame = env.render()
        assert frame.shape == first.shape and frame.dtype == np.uint8
        changed += int(np.any(frame != previous))
        previous = frame
    assert changed == 10  # every tick moves the vehicle, and the view follows it
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 8  # a picture, not a blank
    env.close()
    env.close()


def test_human_mode_draws_a_window_paced_by_render_fps(sdl):
    env = gymnasium.make(
        "mpteleop/Lemniscate-v0", render_mode="human", render_size=(200, 150), max_duration=0.5
    )
    env.reset(seed=0)  # draws the first frame
    assert sdl.display.get_surface().get_size() == (200, 150)
    for _ in range(3):
        env.step(np.zeros(1, np.float32))
    assert env.render() is None
    env.close()
    env.close()
    assert not sdl.display.get_init()


def test_render_fps_is_the_input_rate():
    env = gymnasium.make("mpteleop/Lemniscate-v0", loop_config=LoopConfig(input_rate_hz=5.0))
    assert env.unwrapped.metadata["render_fps"] == 5
    assert type(env.unwrapped).metadata["render_fps"] == 10  # the class default is unchanged


def test_unknown_render_mode_and_size_are_refused():
    from mpteleop.app.gym import TeleopGymEnv

    with pytest.raises(ValueError, match="render_mode 'ansi'.*'human', 'rgb_array'"):
        TeleopGymEnv("racetrack", render_mode="ansi")
    with pytest.raises(ValueError, match="render_size"):
        TeleopGymEnv("racetrack", render_size=(10, 10))


def test_rendering_without_pygame_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pygame", None)  # import pygame raises ImportError
    with pytest.raises(DependencyNotInstalled, match=r"pip install 'mpteleop\[live\]'"):
        gymnasium.make("mpteleop/Racetrack-v0", render_mode="rgb_array")
    env = gymnasium.make("mpteleop/Racetrack-v0")  # without rendering pygame is not needed
    env.reset(seed=0)
    env.close()


@pytest.mark.parametrize(
    "action",
    [
        "0.5",
        np.array(["0.5"]),
        0.3 + 0.1j,
        np.array([True]),
        True,
        np.array([object()]),
        [[0.1, 0.2]],
    ],
    ids=["str", "str-array", "complex", "bool-array", "bool", "object-array", "two-values"],
)
def test_an_action_that_is_not_one_real_number_is_refused_and_changes_nothing(action):
    env = gymnasium.make("mpteleop/Racetrack-v0").unwrapped
    env.reset(seed=0)
    env.step(np.array([0.2]))
    before = (env.env.time, env.env.loop.index)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    assert (env.env.time, env.env.loop.index) == before
    obs, *_ = env.step(np.array([0.2]))
    assert np.all(np.isfinite(obs["position"]))
