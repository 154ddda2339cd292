"""The safety layer over the three-axis library: accepted, pruned by pairs, never unsafe."""

from __future__ import annotations

import numpy as np
import pytest
from _exact import exact_distance

from mpteleop.actions import ActionGrid, ActionSpace
from mpteleop.assist.direct import DirectPolicy
from mpteleop.assist.safe import SafePolicy
from mpteleop.assist.selector import nearest_allowed, select_in_mask, select_in_set
from mpteleop.primitives import air_library
from mpteleop.primitives.library import ForwardArcLibrary
from mpteleop.ros2.params import build_config
from mpteleop.world import grid_from_array
from mpteleop.world.pruning import Pruner, SafetyConfig


def test_select_in_mask_is_select_in_set_of_the_mask():
    rng = np.random.default_rng(3)
    space = air_library(n=11).space
    for density in (1e-3, 0.3, 1.0):
        for _ in range(20):
            mask = rng.random(space.size) < density
            mask[rng.integers(space.size)] = True
            stick = rng.uniform(-1.2, 1.2, 3)
            stick[rng.integers(3)] = np.round(stick[0], 1)  # ties between grid values
            expect = select_in_set(space, stick, np.flatnonzero(mask))
            assert select_in_mask(space, stick, mask) == expect
            assert nearest_allowed(space, stick, mask) == (expect, None, int(mask.sum()))
    with pytest.raises(ValueError, match="empty"):
        select_in_mask(space, np.zeros(3), np.zeros(space.size, bool))


def test_the_three_axis_library_is_accepted_and_too_many_pairs_are_refused():
    grid = grid_from_array(np.zeros((40, 40), bool), 0.1)
    policy = SafePolicy(DirectPolicy(), Pruner(grid, SafetyConfig()))
    policy.reset(air_library(n=101))  # 101³ primitives, 101² (v_x, ω) pairs
    wide = ForwardArcLibrary(
        ActionSpace((ActionGrid("v_x", -0.5, 0.5, 200), ActionGrid("omega", -3, 3, 101))), "air"
    )
    with pytest.raises(ValueError, match=r"20200 distinct \(v_x, ω\) pairs exceed 20000"):
        policy.reset(wide)


def test_ros2_parameters_accept_three_axes_with_a_map():
    three = {"library.channels": ["v_x", "v_z", "omega"], "world.map_topic": "map"}
    assert build_config(three).values["library.n"] == 101
    with pytest.raises(ValueError, match=r"20164 pairs, more than 20000"):
        build_config({**three, "library.n": 142, "library.channels": ["v_x", "omega"]})


@pytest.mark.parametrize("condition", ["nearest-safe", "adaptive"])
def test_a_three_axis_session_among_obstacles_never_executes_an_unsafe_primitive(condition):
    pytest.importorskip("rotorpy", reason="needs the quadrotor extra")
    from mpteleop.app.session import THREE_AXES, SessionConfig, build_env

    cfg = SessionConfig("forest-tight", "quadrotor", condition, seed=4, axes=THREE_AXES)
    env = build_env(cfg, clock="sim")
    env.reset(seed=4)
    assert env.library.size == 101**3
    rng = np.random.default_rng(4)
    n_safe = []
    for k in range(60):  # 6 s: full speed ahead, weaving, into the trees
        stick = np.clip([1.0, 0.2 * np.sin(k / 4), 0.5 * np.sin(k / 7)], -1, 1)
        stick = np.clip(stick + 0.05 * rng.standard_normal(3), -1, 1)
        _, _, term, trunc, info = env.step(stick)
        record, last = info["record"], env.policy.last
        assert last is not None and last.safe.shape == (101**3,)
        assert record.index == -1 or last.safe[record.index]  # executed: safe now
        n_safe.append(last.n_safe)
        if term or trunc:
            break
    assert min(n_safe) < env.library.size  # the trees pruned something
    cfg_safety = env.policy.pruner.config
    ts = np.linspace(env.trajectory.start_time, env.time, 2000)
    x = env.trajectory.sample(ts, order=0)["x"][:, :2]
    envelope = cfg_safety.footprint_radius + cfg_safety.margin
    assert np.all(exact_distance(env.map, x) >= envelope - 1e-9)


def test_adaptive_draws_on_several_axes_land_on_allowed_primitives():
    """Each axis's belief scores the primitives varying that axis with the others at the
    executed one; under a safety layer its draws keep to the allowed ones among those,
    else to the axis values some allowed primitive has, else (nothing allowed) to all."""
    from mpteleop.assist import AdaptivePolicy

    lib = air_library(n=11)
    policy = AdaptivePolicy()
    policy.reset(lib, seed=0)
    shape, multi = lib.space.shape, np.array([8, 5, 5])
    rng = np.random.default_rng(0)
    for _ in range(20):
        cube = rng.random(shape) < 0.05
        drawn = policy._draw_all(cube.reshape(-1), lib.space, multi)
        for d in range(3):
            line = tuple(slice(None) if k == d else int(m) for k, m in enumerate(multi))
            keep = cube[line]
            if not keep.any():
                keep = cube.any(axis=tuple(k for k in range(3) if k != d))
            assert drawn[d].size and np.all(keep[drawn[d]]), (d, drawn[d], np.flatnonzero(keep))
    # a line with nothing allowed: the axis values of the allowed primitives elsewhere
    cube = np.zeros(shape, bool)
    cube[2, 1, 3] = cube[3, 9, 0] = True
    drawn = policy._draw_all(cube.reshape(-1), lib.space, multi)
    assert [a.tolist() for a in drawn] == [[2, 3], [1, 9], [0, 3]]
    # nothing allowed: the belief unrestricted, as without a safety layer
    drawn = policy._draw_all(np.zeros(lib.size, bool), lib.space, multi)
    assert all(a.size > 1 for a in drawn)
