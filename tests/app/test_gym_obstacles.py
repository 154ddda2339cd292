"""Gymnasium among obstacles: the ids, the clearance patch, contacts, determinism."""

import math

import numpy as np
import pytest
from _gym_rollout import assert_same, rollout

gymnasium = pytest.importorskip("gymnasium", reason="the gym extra is not installed")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import mpteleop  # noqa: E402
from mpteleop.env.patch import clearance_patch, patch_points  # noqa: E402
from mpteleop.primitives import MotionState  # noqa: E402
from mpteleop.world.shapes import Disc  # noqa: E402

IDS = {
    "mpteleop/Forest-v0": "forest",
    "mpteleop/ForestTight-v0": "forest-tight",
    "mpteleop/Warehouse-v0": "warehouse",
    "mpteleop/WarehouseTight-v0": "warehouse-tight",
}


def test_the_obstacle_ids_are_registered():
    gymnasium.register_envs(mpteleop)
    for env_id, scenario in IDS.items():
        assert mpteleop.GYM_ENV_IDS[env_id] == scenario
        assert gymnasium.spec(env_id).kwargs == {"scenario": scenario}


@pytest.mark.parametrize("env_id", list(IDS))
def test_make_reset_step_and_the_observation_is_in_its_space(env_id):
    env = gymnasium.make(env_id, condition="nearest-safe")
    space = env.observation_space
    assert space["clearance_patch"].shape == (16, 16)
    assert "path_ahead" not in space.spaces  # the path is not shown among obstacles
    obs, info = env.reset(seed=0)
    assert space.contains(obs) and info["collisions"] == 0 and not info["collided"]
    for k in range(10):
        obs, reward, terminated, truncated, info = env.step(np.array([0.3 * (k % 3 - 1)]))
        assert space.contains(obs)
        assert obs["clearance_patch"].dtype == np.float64
        assert np.all(obs["clearance_patch"] >= 0)
        assert isinstance(info["collided"], bool) and info["collisions"] >= 0
    env.close()


@pytest.mark.filterwarnings("ignore:.*infinity:UserWarning")
def test_check_env_passes_among_obstacles():
    env = gymnasium.make("mpteleop/ForestTight-v0", condition="nearest-safe")
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def _tree(env):
    world = env.unwrapped.env.scenario.world
    return next(s for s in world.shapes if isinstance(s, Disc) and abs(s.y) < 2.0)


def test_the_patch_is_zero_where_a_tree_is():
    env = gymnasium.make("mpteleop/ForestTight-v0")
    tree = _tree(env)
    # 1.5 m before the tree, heading at it: the tree is ahead on the patch's centre line
    start = MotionState.at_rest(np.array([tree.x - 1.5, tree.y, 1.0]), 0.0)
    obs, _ = env.reset(seed=0, options={"start": start})
    patch = obs["clearance_patch"]
    points = patch_points()
    at_tree = np.hypot(points[..., 0] - 1.5, points[..., 1]) < tree.radius
    assert at_tree.any() and np.all(patch[at_tree] == 0.0)
    assert patch[4, 7] > 0 and patch[4, 8] > 0  # the vehicle itself is clear
    # heading along −y from the same place, the tree is on the vehicle's left
    turned = MotionState.at_rest(np.array([tree.x - 1.5, tree.y, 1.0]), -math.pi / 2)
    obs, _ = env.reset(seed=0, options={"start": turned})
    left = np.hypot(points[..., 0], points[..., 1] - 1.5) < tree.radius
    assert np.all(obs["clearance_patch"][left] == 0.0)
    grid = env.unwrapped.env.map
    np.testing.assert_array_equal(
        obs["clearance_patch"], clearance_patch(grid, turned.position, turned.yaw, points)
    )
    env.close()


def test_patch_points_are_ahead_biased_body_frame_cell_centres():
    p = patch_points(16, 4.0)
    assert p.shape == (16, 16, 2)
    np.testing.assert_allclose(p[0, 0], [-0.875, -1.875])
    np.testing.assert_allclose(p[-1, -1], [2.875, 1.875])
    assert np.all(np.diff(p[..., 0], axis=0) > 0) and np.all(np.diff(p[..., 1], axis=1) > 0)
    with pytest.raises(ValueError, match="patch points"):
        patch_points(0)
    with pytest.raises(ValueError, match="patch size"):
        patch_points(4, -1.0)


def test_a_start_in_a_tree_is_a_collision():
    env = gymnasium.make("mpteleop/ForestTight-v0")
    tree = _tree(env)
    start = MotionState.at_rest(np.array([tree.x - tree.radius, tree.y, 1.0]), 0.0)
    _, info = env.reset(seed=0, options={"start": start})
    assert info["collided"] and info["collisions"] == 1
    _, _, _, _, info = env.step(np.zeros(1))
    assert info["collided"] and info["collisions"] == 1  # one contact, however long
    env.close()


def _rollout(env_id, seed, n=20, render_mode=None):
    return rollout(env_id, seed, "nearest-safe", n, render_mode)


_assert_same = assert_same


def test_same_seed_same_rollout_and_frames(sdl):
    steps, frames = _rollout("mpteleop/ForestTight-v0", 3, render_mode="rgb_array")
    again, frames2 = _rollout("mpteleop/ForestTight-v0", 3, render_mode="rgb_array")
    _assert_same(steps, again)
    _assert_same(frames, frames2)
    assert frames[0].shape == (480, 640, 3)
    other, _ = _rollout("mpteleop/ForestTight-v0", 4)
    assert not np.array_equal(steps[-1][0]["clearance_patch"], other[-1][0]["clearance_patch"])
