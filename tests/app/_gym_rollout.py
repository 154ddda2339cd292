"""Seeded Gymnasium rollouts and deep equality, for the gym tests."""

from __future__ import annotations

import gymnasium
import numpy as np


def rollout(env_id, seed, condition, n=30, render_mode=None):
    """``n`` seeded random steps of ``env_id`` under ``condition``: (steps, frames)."""
    env = gymnasium.make(env_id, condition=condition, render_mode=render_mode)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    steps, frames = [(obs, info)], []
    for _ in range(n):
        steps.append(env.step(env.action_space.sample()))
        if render_mode == "rgb_array":
            frames.append(env.render())
    env.close()
    return steps, frames


def assert_same(a, b):
    """Nested dicts, tuples and arrays equal, element for element."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    else:
        np.testing.assert_array_equal(a, b)
