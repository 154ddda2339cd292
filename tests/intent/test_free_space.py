"""The free-space path hypothesis and the clearance basis (intent from a map)."""

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.assist import AdaptivePolicy
from mpteleop.intent import IntentConfig
from mpteleop.intent.config import FreeSpaceConfig
from mpteleop.intent.features import CandidateGeometry, active_bases, feature_matrix
from mpteleop.intent.free_space import FreeSpacePreview, trace_free_space
from mpteleop.primitives import MotionState, ground_library
from mpteleop.settings import update
from mpteleop.teleop import LoopConfig, TeleopLoop
from mpteleop.world import grid_from_array


def open_space(points):
    return np.full(np.asarray(points).shape[:-1], np.inf)


def corridor(points, half_width=1.0):
    """Clearance between two walls y = ±half_width (exact)."""
    y = np.asarray(points)[..., 1]
    return np.maximum(half_width - np.abs(y), 0.0)


def corridor_grid(width_m=1.6, length_m=8.0, res=0.025):
    """A corridor along +x, walls above and below, centre line y = 0."""
    h = int(round((width_m + 0.5) / res))
    w = int(round(length_m / res))
    occ = np.zeros((h, w), bool)
    wall = int(round(0.25 / res))
    occ[:wall] = True
    occ[-wall:] = True
    return grid_from_array(occ, res, origin=(0.0, -(width_m + 0.5) / 2, 0.0))


@given(x=st.floats(-5, 5), y=st.floats(-5, 5), yaw=st.floats(-np.pi, np.pi), n=st.integers(1, 30))
@settings(max_examples=50, deadline=None)
def test_open_space_traces_a_straight_line(x, y, yaw, n):
    line = trace_free_space(open_space, np.array([x, y]), yaw, n, step=0.1)
    expected = np.array([x, y]) + 0.1 * np.arange(n + 1)[:, None] * [np.cos(yaw), np.sin(yaw)]
    assert np.allclose(line, expected)


def test_trace_climbs_to_a_corridor_centreline_and_follows_it():
    line = trace_free_space(corridor, np.array([0.0, 0.6]), 0.0, 40, clearance_cap=2.0)
    assert abs(line[-1, 1]) < 0.06  # on the centre line
    assert np.all(np.diff(line[:, 0]) > 0)  # still heading along the corridor
    steps = np.linalg.norm(np.diff(line, axis=0), axis=1)
    assert np.allclose(steps, 0.1)


def test_trace_never_turns_more_than_its_limit_per_step():
    rng = np.random.default_rng(0)
    centres = rng.uniform(-3, 3, (30, 2))

    def trees(points):
        p = np.asarray(points)[..., None, :]
        return np.maximum(np.min(np.linalg.norm(p - centres, axis=-1), axis=-1) - 0.3, 0.0)

    line = trace_free_space(trees, np.array([-4.0, 0.0]), 0.0, 60, turn_limit=0.35)
    d = np.diff(line, axis=0)
    headings = np.arctan2(d[:, 1], d[:, 0])
    turns = np.diff(np.concatenate([[0.0], headings]))
    turns = (turns + np.pi) % (2 * np.pi) - np.pi
    moving = np.linalg.norm(d, axis=1) > 0
    assert np.all(np.abs(turns[moving]) <= 0.35 + 1e-9)


def test_a_blocked_trace_stops_where_it_is():
    line = trace_free_space(lambda p: np.zeros(np.asarray(p).shape[:-1]), [1.0, 2.0], 0.3, 5)
    assert np.array_equal(line, np.tile([1.0, 2.0], (6, 1)))


def test_a_non_finite_pose_is_refused():
    with pytest.raises(ValueError, match="finite"):
        trace_free_space(open_space, [np.nan, 0.0], 0.0, 5)


def test_features_point_towards_the_centre_line():
    grid = corridor_grid()
    fs = FreeSpacePreview(SimpleNamespace(grid=grid), (0.4, 0.8, 1.2), FreeSpaceConfig())
    centred = fs.features(np.array([1.0, 0.0, 1.0]), 0.0, 0.5, 3.0)
    above = fs.features(np.array([1.0, 0.4, 1.0]), 0.0, 0.5, 3.0)
    below = fs.features(np.array([1.0, -0.4, 1.0]), 0.0, 0.5, 3.0)
    # the grid's clearance is a lower bound quantised to its cells: the centre line is
    # found within about a cell, so "straight on" is a few hundredths of full stick
    assert np.allclose(centred, 0.0, atol=0.05)
    assert np.all(above < -0.05) and np.all(below > 0.05)  # turn right / left, to the middle
    assert np.allclose(above, -below, atol=0.05)
    # bounded like the path preview's features: |2 v sin α / d| / ω_max ≤ 4 v / (L ω_max)
    assert np.all(np.abs(above) <= 4 * 0.5 / (np.array([0.4, 0.8, 1.2]) * 3.0) + 1e-12)


def test_features_are_none_without_a_map_or_a_finite_pose():
    world = SimpleNamespace(grid=None)
    fs = FreeSpacePreview(world, (0.4, 0.8), FreeSpaceConfig())
    assert fs.features(np.zeros(3), 0.0, 0.5, 3.0) is None
    world.grid = corridor_grid()  # a map that arrives later is used at the next reading
    assert fs.features(np.array([1.0, 0.0, 1.0]), 0.0, 0.5, 3.0) is not None
    assert fs.features(np.array([np.nan, 0.0, 1.0]), 0.0, 0.5, 3.0) is None
    assert fs.features(np.array([1.0, 0.0, 1.0]), 0.0, np.inf, 3.0) is None


def test_one_heading_per_side_is_straight_or_the_limit():
    line = trace_free_space(corridor, np.array([0.0, 0.6]), 0.0, 30, headings_per_side=1)
    d = np.diff(line, axis=0)
    turns = np.diff(np.concatenate([[0.0], np.arctan2(d[:, 1], d[:, 0])]))
    assert np.all(np.isclose(np.abs(turns), 0.0) | np.isclose(np.abs(turns), 0.35))
    with pytest.raises(ValueError, match="headings_per_side"):
        FreeSpaceConfig(headings_per_side=-1)


def test_clearance_basis_applies_only_with_a_map():
    assert "clearance" not in active_bases(("forecast", "clearance"), False, False)
    assert "clearance" in active_bases(("forecast", "clearance"), False, False, True)
    with pytest.raises(ValueError, match="none of the bases"):
        active_bases(("clearance",), False, False, False)


def test_clearance_basis_is_the_scaled_clipped_clearance():
    cfg = IntentConfig().features
    clearance = np.array([0.0, 0.1, 0.5, 5.0])
    geometry = CandidateGeometry(
        actions=np.linspace(-1, 1, 4), end_points=None, v_x=np.zeros(4), clearance=clearance
    )
    x = feature_matrix(("clearance",), cfg, np.zeros(1), np.zeros((1, 3)), geometry)
    assert np.allclose(x[:, 0], np.minimum(clearance / cfg.clearance_scale, cfg.clip))
    with pytest.raises(ValueError, match="clearance"):
        feature_matrix(
            ("clearance",),
            cfg,
            np.zeros(1),
            np.zeros((1, 3)),
            CandidateGeometry(actions=np.zeros(4), end_points=None, v_x=np.zeros(4)),
        )


def _corridor_run(cfg, world, n=120):
    """An operator steering back to the corridor's centre line (y = 0), fed to the policy."""
    lib = ground_library()
    pol = AdaptivePolicy(cfg, world=world)
    loop = TeleopLoop(lib, pol, LoopConfig(change_threshold=0.0))
    loop.reset(MotionState.steady(lib.commands(50)[0], [0.5, 0.3, 1.0], 0.0), seed=0)
    rng = np.random.default_rng(0)
    for k in range(n):
        y = float(loop.trajectory.state_at(0.1 * k).position[1])
        loop.step(0.1 * k, np.array([np.clip(-0.3 * y + rng.normal(0, 0.02), -1, 1)]))
    return pol, loop


def test_the_policy_forecasts_from_free_space_once_it_has_learnt():
    cfg = update(
        IntentConfig(),
        {"free_space.enabled": True, "preview.min_readings": 20, "features.bases": ("forecast",)},
    )
    world = SimpleNamespace(grid=corridor_grid(length_m=40.0))
    pol, loop = _corridor_run(cfg, world)
    sources = [r.info.get("forecast_source") for r in loop.records if r.info]
    assert sources[0] == "trend" and sources[-1] == "free_space"
    assert pol.preview is not None and pol.preview.lag is not None
    # without a map (or with free_space off) the trend tracker forecasts throughout
    pol, loop = _corridor_run(cfg, SimpleNamespace(grid=None), n=60)
    assert {r.info.get("forecast_source") for r in loop.records if r.info} <= {"trend"}
    off = update(cfg, {"free_space.enabled": False})
    pol, loop = _corridor_run(off, world, n=60)
    assert pol.preview is None


def test_the_clearance_basis_goes_into_the_reward_features():
    cfg = update(IntentConfig(), {"features.bases": ("forecast", "clearance")})
    world = SimpleNamespace(grid=corridor_grid(length_m=40.0))
    pol, loop = _corridor_run(cfg, world, n=30)
    assert pol._names[0] == ("forecast", "clearance")
    assert pol.dims[0].reward.global_model.n_features_in_ == 2
    assert all(np.all(np.isfinite(r.info["belief"][0])) for r in loop.records if "belief" in r.info)


def test_map_streams_measure_the_forecasts_against_the_raw_stick():
    from mpteleop.diagnostics.probe import ProbeConfig, format_map, map_streams

    cfg = ProbeConfig(map_scenarios=("forest",), preview_operators=("A",))
    rows = map_streams(cfg, IntentConfig())["forest"]
    a = rows["A"]
    assert all(np.isfinite(a[k]) for k in ("free_space", "plan", "raw"))
    # the operator's own plan is the ceiling: practised A's stick is forecast from it
    # better than its raw stick (seed 0: 0.68)
    assert a["plan_ratio"] < 0.9
    assert rows["mean_plan_ratio"] == a["plan_ratio"]
    lines = format_map({"forest": rows})
    assert lines[0].startswith("map streams (forest") and lines[1].lstrip().startswith("A ")


def test_map_streams_need_obstacle_scenarios():
    from mpteleop.diagnostics.probe import ProbeConfig

    with pytest.raises(ValueError, match="obstacle scenarios"):
        ProbeConfig(map_scenarios=("racetrack",))
