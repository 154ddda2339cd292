"""Pruning against brute force, and the safety property in closed loop."""

from __future__ import annotations

import numpy as np
import pytest
from _exact import exact_distance
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.assist.base import STOP_INDEX
from mpteleop.assist.direct import DirectPolicy
from mpteleop.assist.safe import SafePolicy
from mpteleop.env.core import TeleopEnv
from mpteleop.primitives import ground_library
from mpteleop.primitives.kinematics import MotionState
from mpteleop.teleop import LoopConfig
from mpteleop.vehicles.kinematic import KinematicVehicle
from mpteleop.world import grid_from_array
from mpteleop.world.grid import CLEARANCE_SLACK
from mpteleop.world.pruning import Pruner, SafetyConfig
from mpteleop.world.shapes import Disc, ShapeWorld

LIB = ground_library(n=21)


def random_forest(rng: np.random.Generator, n: int) -> ShapeWorld:
    discs = tuple(
        Disc(float(x), float(y), float(r))
        for x, y, r in zip(
            rng.uniform(0, 8, n), rng.uniform(0, 8, n), rng.uniform(0.1, 0.4, n), strict=True
        )
    )
    return ShapeWorld(discs, (0.0, 0.0, 8.0, 8.0))


def moving_state(rng: np.random.Generator, grid) -> MotionState:
    """A state inside the map, moving on some command and blending towards another."""
    start = MotionState.at_rest(np.array([*rng.uniform(2.0, 6.0, 2), 0.0]), rng.uniform(-3, 3))
    from mpteleop.primitives.kinematics import advance

    s = advance(start, 0.0, LIB.transition_time, LIB.commands(int(rng.integers(LIB.size)))[0])
    s = advance(s, float(rng.uniform(0.3, 1.0)), LIB.transition_time)
    return advance(s, 0.0, LIB.transition_time, LIB.commands(int(rng.integers(LIB.size)))[0])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 25), res=st.sampled_from([0.05, 0.1]))
def test_pruning_is_sound_and_tight_against_dense_brute_force(seed, n, res):
    rng = np.random.default_rng(seed)
    grid = random_forest(rng, n).rasterise(res)
    cfg = SafetyConfig(footprint_radius=0.2, margin=0.05, latency=0.1)
    pruner = Pruner(grid, cfg)
    state = moving_state(rng, grid)
    result = pruner.check(LIB, state)
    times = pruner.times(LIB)
    # dense: 25 points per sample interval, the samples among them
    dense = np.linspace(0.0, times[-1], 25 * (times.size - 1) + 1)
    out = LIB.evaluate(state, None, dense, order=1)
    exact = exact_distance(grid, out["x"][..., :2].reshape(-1, 2)).reshape(out["x"].shape[:2])
    speed = np.hypot(out["x_dot"][..., 0], out["x_dot"][..., 1])
    envelope = cfg.footprint_radius + cfg.margin
    if not result.escape:
        # sound: a safe primitive keeps footprint + margin off every blocked cell, densely
        assert np.all(exact[result.safe] >= envelope - 1e-9)
        # and at its samples it keeps the braking and latency distance on top
        at = exact[:, ::25]
        need = pruner.required(speed[:, ::25], LIB)
        assert np.all(at[result.safe] >= need[result.safe] - 1e-9)
    # tight: whatever is clear of the requirement by the grid's slack is found safe
    dt = times[1] - times[0]
    need = pruner.required(speed[:, ::25], LIB) + speed[:, ::25].max(1, keepdims=True) * dt / 2
    clear_enough = (exact[:, ::25] - need >= CLEARANCE_SLACK * res + 1e-9).all(axis=1)
    assert np.all(result.safe[clear_enough])


def test_closed_forms_on_a_wall_ahead():
    occ = np.zeros((100, 100), bool)
    occ[:, 60:] = True  # a wall at x = 3 m (0.05 m cells)
    grid = grid_from_array(occ, 0.05)
    pruner = Pruner(grid, SafetyConfig(footprint_radius=0.2, margin=0.0, latency=0.0))
    lib = ground_library(n=3)  # ω ∈ {−3, 0, 3} rad/s at 0.5 m/s
    cruising = MotionState(0.0, np.array([1.0, 2.5, 0.0]), 0.0, lib.commands(1)[0])
    # straight on: reaches x = 1.5 m after 1 s; the wall is 1.5 m beyond
    assert pruner.check(lib, cruising).safe.all()
    close = MotionState(0.0, np.array([2.2, 2.5, 0.0]), 0.0, lib.commands(1)[0])
    res = pruner.check(lib, close)
    assert not res.safe[1] and res.safe[0] and res.safe[2]  # straight on hits; turns miss
    blocked = MotionState(0.0, np.array([2.75, 2.5, 0.0]), 0.0, lib.commands(1)[0])
    assert pruner.check(lib, blocked).reason == "blocked"


def test_stale_and_missing_maps_make_nothing_safe():
    grid = grid_from_array(np.zeros((50, 50), bool), 0.1, stamp=0.0)
    pruner = Pruner(grid, SafetyConfig(max_age=1.0))
    s = MotionState.at_rest(np.array([2.5, 2.5, 0.0]))
    assert pruner.check(LIB, s, now=0.5).safe.any()
    stale = pruner.check(LIB, s, now=1.5)
    assert not stale.safe.any() and stale.reason == "stale map"
    pruner.update(None)
    assert pruner.check(LIB, s).reason == "no map"


def test_an_empty_set_of_indices_has_nothing_safe():
    pruner = Pruner(grid_from_array(np.zeros((50, 50), bool), 0.1), SafetyConfig())
    res = pruner.check(LIB, MotionState.at_rest(np.array([2.5, 2.5, 0.0])), np.array([], int))
    assert res.safe.shape == (0,) and res.reason == "blocked" and res.clearance > 2.0


def test_escape_only_drives_away():
    occ = np.zeros((100, 100), bool)
    occ[:, 60:] = True  # wall at x = 3 m
    grid = grid_from_array(occ, 0.05)
    pruner = Pruner(grid, SafetyConfig(footprint_radius=0.2, margin=0.05))
    lib = ground_library(n=5)
    facing = MotionState(0.0, np.array([2.8, 2.5, 0.0]), 0.0, lib.commands(2)[0])
    assert not pruner.check(lib, facing).safe.any()  # heading into the wall: no escape
    away = MotionState(0.0, np.array([2.8, 2.5, 0.0]), np.pi, lib.commands(2)[0])
    res = pruner.check(lib, away)
    assert res.escape and res.safe[2]  # driving away from the wall is allowed


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("footprint_radius", -0.1),
        ("margin", np.nan),
        ("max_deceleration", 0.0),
        ("n_samples", 1),
        ("horizon", 0.0),
        ("altitude_limits", (2.0, 1.0)),
        ("max_age", 0.0),
    ],
)
def test_bad_safety_settings_are_refused(field, value):
    with pytest.raises(ValueError, match=field.split("_")[0]):
        SafetyConfig(**{field: value})


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_no_executed_trajectory_enters_an_inflated_obstacle(seed):
    """Nearest-safe in a random forest under a random stick: the executed reference keeps
    footprint + margin off every blocked cell (densely), stops included."""
    rng = np.random.default_rng(seed)
    world = random_forest(rng, 18)
    grid = world.rasterise(0.05)
    cfg = SafetyConfig(footprint_radius=0.2, margin=0.05)
    start_xy = np.array([4.0, 4.0])
    if grid.clearance(start_xy[None])[0] < 0.6:
        return  # a start inside the envelope is not what this property is about
    policy = SafePolicy(DirectPolicy(), Pruner(grid, cfg))
    env = TeleopEnv(LIB, policy, KinematicVehicle(), loop_config=LoopConfig(), max_duration=20.0)
    env.reset(seed=seed, options={"start": MotionState.at_rest(np.array([*start_xy, 0.0]))})
    stick = 0.0
    stops = 0
    while True:
        stick = float(np.clip(stick + rng.normal(0, 0.3), -1, 1))
        _, _, term, trunc, info = env.step(np.array([stick]))
        stops += info["record"].index == STOP_INDEX
        if term or trunc:
            break
    ts = np.linspace(env.trajectory.start_time, env.time, 4000)
    x = env.trajectory.sample(ts, order=0)["x"][:, :2]
    assert np.all(exact_distance(grid, x) >= cfg.footprint_radius + cfg.margin - 1e-9)
