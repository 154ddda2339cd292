"""The safety layer, the time-to-collision baseline and the obstacle conditions."""

from __future__ import annotations

import numpy as np
import pytest

from mpteleop.assist.base import STOP_INDEX, PolicyContext
from mpteleop.assist.direct import DirectPolicy
from mpteleop.assist.safe import MAX_PRUNED_PRIMITIVES, SafePolicy
from mpteleop.assist.safety_scale import SafetyScalePolicy
from mpteleop.conditions import ConditionContext, get_condition
from mpteleop.env.factory import make_env
from mpteleop.primitives import ground_library
from mpteleop.primitives.kinematics import MotionState
from mpteleop.world import grid_from_array
from mpteleop.world.pruning import Pruner, SafetyConfig

LIB = ground_library(n=21)  # ω ∈ [−3, 3] rad/s in 0.3 rad/s steps, 0.5 m/s


def wall_ahead(x_wall: float = 3.0) -> Pruner:
    occ = np.zeros((100, 100), bool)
    occ[:, int(round(x_wall / 0.05)) :] = True
    return Pruner(grid_from_array(occ, 0.05), SafetyConfig(footprint_radius=0.2, margin=0.05))


def context(x: float, index: int = 10, yaw: float = 0.0) -> PolicyContext:
    command = LIB.commands(index)[0] if index >= 0 else np.zeros(3)
    state = MotionState(0.0, np.array([x, 2.5, 0.0]), yaw, command)
    return PolicyContext(LIB, state, index)


def test_a_safe_choice_passes_and_an_unsafe_one_is_replaced_by_the_nearest_safe():
    policy = SafePolicy(DirectPolicy(), wall_ahead())
    policy.reset(LIB)
    straight = np.array([0.0])
    far = policy.select(0.0, straight, True, context(0.5))
    assert far is not None and far.index == 10 and far.info["n_safe"] == LIB.size
    near = policy.select(0.0, straight, True, context(2.2))
    assert near is not None and near.index != 10 and policy.last.safe[near.index]
    # the nearest safe one: no safe primitive is closer to the stick
    safe = np.flatnonzero(policy.last.safe)
    gap = np.abs(LIB.space.normalized(safe)[:, 0])
    assert abs(LIB.space.normalized(near.index)[0, 0]) == gap.min()


def test_a_held_stick_keeps_a_safe_primitive_and_leaves_an_unsafe_one():
    policy = SafePolicy(DirectPolicy(), wall_ahead())
    policy.reset(LIB)
    assert policy.select(0.0, np.array([0.0]), False, context(0.5)) is None  # keep: safe
    moved = policy.select(0.0, np.array([0.0]), False, context(2.2))  # no input, now unsafe
    assert moved is not None and moved.info["overridden"]


def test_nothing_safe_stops_turning_on_the_spot_then_resumes():
    policy = SafePolicy(DirectPolicy(), wall_ahead())
    policy.reset(LIB)
    stick = np.array([0.5])
    stop = policy.select(0.0, stick, True, context(2.75))
    assert stop is not None and stop.index == STOP_INDEX and stop.info["stop_reason"] == "blocked"
    assert stop.command is not None
    assert stop.command[0] == 0.0 and stop.command[1] == pytest.approx(1.5)  # ω of the stick
    # held stick, now facing away: a safe primitive exists, so it resumes
    resumed = policy.select(0.0, stick, False, context(2.6, STOP_INDEX, yaw=np.pi))
    assert resumed is not None and resumed.index >= 0


def test_too_large_a_library_is_refused():
    class Huge:
        size = MAX_PRUNED_PRIMITIVES + 1

    with pytest.raises(ValueError, match="exceed"):
        SafePolicy(DirectPolicy(), wall_ahead()).reset(Huge())  # type: ignore[arg-type]


def test_safety_scale_is_navs_rule_in_closed_form():
    policy = SafetyScalePolicy(wall_ahead(3.0))
    policy.reset(LIB)
    # straight at 0.5 m/s from x = 1.0: the envelope (0.25 m) meets the wall at x = 2.75,
    # 1.75 m ahead = 3.5 s: beyond the 1 s horizon, full speed
    full = policy.select(0.0, np.array([0.0]), True, context(1.0))
    assert full is not None and full.info["scale"] == 1.0
    assert full.command is not None and full.command[0] == pytest.approx(0.5)
    # from x = 2.4: scaled by the time of the first projected pose (every 0.1 s, straight
    # on) whose clearance bound is below the envelope
    pruner = policy.pruner
    ts = 0.1 * np.arange(1, 11)
    poses = np.column_stack((2.4 + 0.5 * ts, np.full(10, 2.5)))
    t_hit = ts[np.argmax(pruner.grid.clearance(poses) < 0.25)]
    part = policy.select(0.0, np.array([0.0]), True, context(2.4))
    assert part is not None and part.info["scale"] == pytest.approx(t_hit)
    assert 0.5 <= t_hit <= 0.8  # exact geometry: 0.8 s; the bound is at most 2.1 cells early
    assert part.command is not None and part.command[0] == pytest.approx(0.5 * t_hit)
    # from x = 2.72: already at the first step (0.1 s, x = 2.77): stop
    stop = policy.select(0.0, np.array([0.0]), True, context(2.72))
    assert stop is not None and stop.index == STOP_INDEX


def test_obstacle_conditions_need_a_map():
    for name in ("nearest-safe", "safety-scale"):
        cond = get_condition(name)
        assert cond.needs_world and cond.role == "product"
        with pytest.raises(ValueError, match="map"):
            cond.build(ConditionContext())
        with pytest.raises(ValueError, match="needs a world with obstacles"):
            make_env("racetrack", name)
    # adaptive prunes only where there is a map
    assert not isinstance(make_env("racetrack", "adaptive").policy, SafePolicy)
    assert isinstance(make_env("forest", "adaptive").policy, SafePolicy)
    assert isinstance(make_env("forest", "nearest-safe").policy, SafePolicy)


def test_the_oracle_ruler_prunes_where_there_is_a_map():
    """Among obstacles the ruler chooses among safe primitives, as adaptive does."""
    intent = np.array([0.0])  # the operator means straight on, into the wall
    free = get_condition("oracle").build(ConditionContext(intent_source=lambda: intent))
    assert not isinstance(free, SafePolicy)
    ctx = ConditionContext(intent_source=lambda: intent, pruner=wall_ahead())
    ruler = get_condition("oracle").build(ctx)
    assert isinstance(ruler, SafePolicy)
    ruler.reset(LIB)
    far = ruler.select(0.0, np.array([0.0]), True, context(0.5))
    assert far is not None and far.index == 10  # nothing pruned: the band's choice
    near = ruler.select(0.0, np.array([0.0]), True, context(2.2))
    assert near is not None and near.index != 10 and ruler.last.safe[near.index]


def test_study_defaults_fit_the_scenarios():
    from mpteleop.study import StudyConfig, StudyConfigError

    bare = StudyConfig(platform="kinematic")
    assert "nearest-safe" not in bare.conditions and "none" in bare.conditions
    worlds = StudyConfig(platform="kinematic", scenarios=("forest", "warehouse-tight"))
    assert {"nearest-safe", "safety-scale", "adaptive", "none"} <= set(worlds.conditions)
    quick = StudyConfig.quick(platform="kinematic", scenarios=("forest-tight",))
    assert quick.conditions == ("none", "safety-scale", "nearest-safe", "adaptive")
    assert StudyConfig.quick(platform="kinematic").conditions == ("none", "lowpass", "adaptive")
    with pytest.raises(StudyConfigError, match="needs obstacles"):
        StudyConfig(platform="kinematic", scenarios=("racetrack",), conditions=("nearest-safe",))


def _drive(env, ticks: int, stick: float = 0.0) -> list:
    infos = []
    for _ in range(ticks):
        infos.append(env.step(np.array([stick]))[4])
    return infos


def test_a_map_update_during_a_blend_takes_effect_at_the_next_tick():
    env = make_env("forest", "nearest-safe", max_duration=30.0)
    env.reset(seed=0)
    _drive(env, 12)  # moving at 0.5 m/s from (1, 0) heading +x
    x = env.state.position[0]
    grid = env.policy.pruner.grid
    occ = grid.blocked.copy()
    col = int((x + 0.8 - grid.origin[0]) / grid.resolution)
    occ[:, col : col + 4] = True  # a wall right across the way, 0.8 m ahead
    env.policy.pruner.update(grid_from_array(occ, grid.resolution, grid.origin))
    infos = _drive(env, 20, stick=0.0)
    first = infos[0]["record"]  # the next tick already sees the wall: it turns away or stops
    assert first.switched and (first.index == STOP_INDEX or first.info["overridden"])
    ts = np.linspace(env.trajectory.start_time, env.time, 3000)
    out = env.trajectory.sample(ts, order=2)
    assert np.all(np.isfinite(out["x_ddot"]))  # the stop blends: no jump in acceleration
    assert np.abs(np.diff(out["x_dot"][:, 0])).max() < 0.01
    assert np.all(out["x"][:, 0] < x + 0.8 - 0.2)  # the footprint never reaches the wall


def test_a_stale_map_stops_the_robot_and_never_moves_it_on_stale_data():
    env = make_env("forest", "nearest-safe", max_duration=30.0)
    env.reset(seed=0)
    grid = env.policy.pruner.grid
    stamped = grid_from_array(grid.blocked.copy(), grid.resolution, grid.origin, stamp=0.0)
    env.policy.pruner.update(stamped)  # max_age 1 s: stale from t > 1 s
    infos = _drive(env, 40, stick=0.2)
    reasons = [i["record"].info.get("stop_reason") for i in infos]
    assert "stale map" in reasons
    first = reasons.index("stale map")
    assert infos[first]["t"] > 1.0
    assert all(i["record"].index == STOP_INDEX for i in infos[first:])
    # braking: at rest one blend time (0.3 s) after the stop, and it stays there
    speeds = [np.linalg.norm(i["state"].velocity[:2]) for i in infos[first + 3 :]]
    assert max(speeds) < 1e-9
