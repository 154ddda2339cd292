"""The worlds with obstacles: their construction, the operators' plans and the metrics."""

from __future__ import annotations

import numpy as np
import pytest

from mpteleop.metrics.obstacles import collision_metrics, rest_metrics, stop_metrics
from mpteleop.scenarios import get_scenario
from mpteleop.scenarios.obstacles import forest_world, operator_route
from mpteleop.study.trial import TrialSpec, run_trial, trial_seed
from mpteleop.world.shapes import Box, Disc, ShapeWorld

WORLDS = ("forest", "forest-tight", "warehouse", "warehouse-tight")


@pytest.mark.parametrize("name", WORLDS)
def test_each_world_is_a_task_the_operator_can_plan(name):
    sc = get_scenario(name)
    assert sc.world is not None and sc.map is not None and not sc.path_known
    start = sc.start_position[None]
    assert sc.world.distance(start)[0] > 0.5  # the robot starts clear
    plan = sc.operator_plan
    # the plan starts at the start and ends at the task's end
    np.testing.assert_allclose(plan.point_at(0.0)[:2], sc.start_position[:2], atol=1e-9)
    end = sc.path.point_at(sc.path.length)[:2]
    np.testing.assert_allclose(plan.point_at(plan.length)[:2], end, atol=1e-9)
    keep = sc.world.distance(plan.vertices).min()
    assert keep > (0.15 if name.endswith("tight") else 0.4)
    # the map the assistance sees covers every shape
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = sc.world.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(5000, 2))
    assert np.all(sc.map.is_blocked(pts[sc.world.distance(pts) == 0.0]))


def test_the_forest_is_seeded_and_keeps_its_gaps():
    a, _, _ = forest_world(0.2, 1.0, seed=3)
    b, _, _ = forest_world(0.2, 1.0, seed=3)
    c, _, _ = forest_world(0.2, 1.0, seed=4)
    assert a.shapes == b.shapes and a.shapes != c.shapes
    trees = [s for s in a.shapes if isinstance(s, Disc)]
    assert len(trees) > 20
    for i, t in enumerate(trees):
        for u in trees[i + 1 :]:
            assert np.hypot(t.x - u.x, t.y - u.y) - t.radius - u.radius >= 1.0 - 1e-9


def test_the_operator_plan_comes_from_the_shapes_not_the_map():
    sc = get_scenario("forest")
    # another map resolution: the same plan (the operator never looks at the grid)
    coarse = sc.replace(map_resolution=0.2)
    assert coarse.map.resolution == 0.2
    assert coarse.operator_plan is sc.operator_plan
    # a walled box with one pillar: the plan goes round it
    world = ShapeWorld(
        (Disc(2.0, 0.0, 0.3), Box(0, -1.5, 4, -1.3), Box(0, 1.3, 4, 1.5)), (0, -1.5, 4, 1.5)
    )
    plan = operator_route(world, np.array([0.3, 0.0]), np.array([3.7, 0.0]))
    assert world.distance(plan.vertices).min() > 0.25
    with pytest.raises(ValueError, match="no way"):
        blocked = ShapeWorld((Box(1.8, -1.5, 2.2, 1.5),), (0, -1.5, 4, 1.5))
        operator_route(blocked, np.array([0.3, 0.0]), np.array([3.7, 0.0]))


def test_collision_metrics_in_closed_form():
    world = ShapeWorld((Disc(0.0, 0.0, 1.0),), (-3, -3, 3, 3))
    x = np.linspace(-2.0, 2.0, 41)
    # passing at y = 1.1 with a 0.2 m footprint: in contact where |x| < sqrt(1.2² − 1.1²)
    pos = np.column_stack((x, np.full_like(x, 1.1), np.zeros_like(x)))
    m = collision_metrics(pos, 0.1, world, 0.2)
    inside = np.hypot(x, 1.1) - 1.0 < 0.2
    assert m["collisions"] == 1 and m["contact_time_s"] == pytest.approx(0.1 * inside.sum())
    assert m["min_clearance_m"] == pytest.approx(0.1 - 0.2)
    clear = collision_metrics(pos + [0, 1.0, 0], 0.1, world, 0.2)
    assert clear["collisions"] == 0 and clear["min_clearance_m"] == pytest.approx(0.9)
    empty = collision_metrics(np.zeros((0, 3)), 0.1, world, 0.2)
    assert empty["collisions"] == 0 and np.isnan(empty["min_clearance_m"])
    index = np.array([3, 3, -1, -1, 4, -1])
    stale = np.array([0, 0, 0, 0, 0, 1], bool)
    switched = np.array([1, 0, 1, 0, 1, 1], bool)
    s = stop_metrics(index, stale, switched, 0.1)
    assert s["stops"] == 1 and s["stopped_time_s"] == pytest.approx(0.3)


def test_halts_count_the_robot_coming_to_rest_after_it_first_moved():
    tick, cruise = 0.1, 0.5
    # at rest for 3 ticks at the start (not counted), 0.5 m/s, at rest for 4 ticks, moving,
    # then a slow crawl just below 10 % of the cruise speed for 2 ticks
    steps = [0.0] * 3 + [0.05] * 5 + [0.0] * 4 + [0.05] * 3 + [0.0049] * 2 + [0.05]
    x = np.concatenate([[0.0], np.cumsum(steps)])
    pos = np.column_stack((x, np.zeros_like(x), np.zeros_like(x)))
    m = rest_metrics(pos, tick, cruise)
    assert m["halts"] == 2 and m["rest_time_s"] == pytest.approx(0.6)
    # the same path turned and offset: planar speed only; z is ignored
    turned = np.column_stack((x * 0.6 + 2.0, x * 0.8 - 1.0, np.linspace(0.0, 3.0, x.size)))
    assert rest_metrics(turned, tick, cruise) == m
    # never moving, a single position, or nothing: no halt
    for still in (np.zeros((5, 3)), np.zeros((1, 3)), np.zeros((0, 3))):
        assert rest_metrics(still, tick, cruise) == {"halts": 0, "rest_time_s": 0.0}
    # steady motion: no halt
    moving = np.column_stack((np.arange(10) * 0.05, np.zeros(10), np.zeros(10)))
    assert rest_metrics(moving, tick, cruise)["halts"] == 0


def test_a_tight_trial_collides_without_assistance_and_not_with_it():
    sc = "forest-tight"
    seed = trial_seed(0, sc, "N2", 0)
    rows = {
        c: run_trial(TrialSpec(sc, "N2", c, 0, seed, platform="kinematic", max_duration=40.0))
        for c in ("none", "nearest-safe")
    }
    assert rows["none"].metrics["collisions"] > 0
    assert rows["nearest-safe"].metrics["collisions"] == 0
    assert rows["nearest-safe"].metrics["min_clearance_m"] > 0.0
    # the forward-arc library keeps its speed: only a stop command brings the robot to rest
    assert rows["none"].metrics["halts"] == 0 and rows["none"].metrics["stops"] == 0
    assert rows["nearest-safe"].metrics["halts"] <= rows["nearest-safe"].metrics["stops"]
