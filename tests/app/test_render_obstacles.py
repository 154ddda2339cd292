"""The live window among obstacles: the map drawn, contacts red, pruned primitives dimmed."""

import numpy as np
import pytest

from mpteleop.app.obstacle_draw import BLOCKED, SHAPE
from mpteleop.app.obstacles import SafetyView
from mpteleop.app.render import CONTACT, PRUNED, SAFE, Renderer
from mpteleop.app.session import Session, SessionConfig, build_env, scene_of
from mpteleop.app.snapshot import take_snapshot
from mpteleop.env.episode import ScriptedOperator
from mpteleop.platforms import get_platform
from mpteleop.primitives import MotionState
from mpteleop.world.shapes import Disc

SIZE = (640, 360)
CONFIG = SessionConfig(scenario="forest-tight", platform="kinematic", condition="nearest-safe")


@pytest.fixture(scope="module")
def env():
    return build_env(CONFIG, clock="sim")


@pytest.fixture(scope="module")
def tree(env):
    """A tree of the forest away from the walls (x, y, radius)."""
    trees = [s for s in env.scenario.world.shapes if isinstance(s, Disc) and abs(s.y) < 2.0]
    t = trees[0]
    return t.x, t.y, t.radius


def _frame(sdl, env, start, steps=1):
    """Reset at ``start``, run ``steps`` ticks straight on; (pixels (W, H, 3), snapshot, info)."""
    env.reset(seed=0, options={"start": start})
    view = SafetyView(env, get_platform("kinematic").safety_config())
    for _ in range(steps):
        _, _, _, _, info = env.step(np.zeros(1))
    safe, hud = view.update(info)
    state = info["state"]
    snap = take_snapshot(
        env.library,
        env.trajectory,
        env.time,
        state.position,
        state.yaw,
        info["record"],
        hud=hud,
        safe=safe,
        contact=info["collided"],
    )
    surf = sdl.Surface(SIZE)
    Renderer(scene_of(env, "kinematic"), SIZE).draw(surf, snap, fps=60.0)
    return sdl.surfarray.array3d(surf), snap, info


def _count(px, color):
    return int(np.all(px == np.array(color, dtype=np.uint8), axis=-1).sum())


def _before(tree, distance):
    """At rest ``distance`` m before the tree's centre, heading at it (+x)."""
    x, y, _ = tree
    return MotionState.at_rest(np.array([x - distance, y, 1.0]), 0.0)


def test_the_scene_holds_the_map_and_the_shapes(env):
    scene = scene_of(env, "kinematic")
    layer = scene.obstacles
    assert layer is not None and scene.footprint_radius == pytest.approx(0.2)
    assert layer.blocked.shape == env.map.shape and layer.blocked.any()
    assert len(layer.discs) + len(layer.boxes) == len(env.scenario.world.shapes)
    x0, x1, y0, y1 = scene.bounds  # the map with a margin, not just the start-to-goal line
    assert (x0, x1, y0, y1) == pytest.approx((-1.5, 31.5, -5.5, 5.5))


def test_obstacles_are_drawn_where_the_tree_is(sdl, env, tree):
    px, snap, info = _frame(sdl, env, _before(tree, 0.9))
    assert not info["collided"]
    assert _count(px, BLOCKED) > 2000  # the tree's cells (and its neighbours')
    assert _count(px, SHAPE) > 100  # its true outline
    # the view follows the vehicle: the tree's centre is 0.85 m ahead at 300 px/m
    r = Renderer(scene_of(env, "kinematic"), SIZE)
    r._set_view(snap.position)
    cx, cy = np.round(r.to_screen(np.array(tree[:2]))).astype(int)
    assert tuple(px[cx, cy]) == BLOCKED
    assert _count(px, CONTACT) == 0


def test_the_footprint_turns_red_in_contact(sdl, env, tree):
    x, y, radius = tree
    inside = MotionState.at_rest(np.array([x - radius - 0.1, y, 1.0]), 0.0)
    px, snap, info = _frame(sdl, env, inside)
    assert info["collided"] and info["collisions"] == 1 and snap.contact
    assert _count(px, CONTACT) > 200  # its outline, 3 px wide
    assert snap.hud["contacts"] == 1 and snap.hud["clearance_m"] < 0


def test_pruned_primitives_are_dimmed(sdl, env, tree):
    px, snap, _ = _frame(sdl, env, _before(tree, 1.0))
    assert snap.safe is not None and 0 < snap.safe.sum() < snap.safe.size
    assert _count(px, PRUNED) > 100 and _count(px, SAFE) > 100
    assert snap.hud["n_safe"] == snap.safe.sum()
    # nothing dimmed without a safe set
    surf = sdl.Surface(SIZE)
    bare = take_snapshot(
        env.library, env.trajectory, env.time, snap.position, snap.yaw, env.loop.records[-1]
    )
    Renderer(scene_of(env, "kinematic"), SIZE).draw(surf, bare)
    assert _count(sdl.surfarray.array3d(surf), PRUNED) == 0


def _session(condition, blind, ticks=12):
    config = SessionConfig(scenario="forest-tight", platform="kinematic", condition=condition)
    device = ScriptedOperator(np.tile([[0.6], [-0.6]], (ticks, 1)))
    session = Session(config, device, clock="sim", show_condition=not blind)
    session.start()
    for _ in range(ticks):
        session.step()
    return session


def test_the_window_shows_the_policys_own_safe_set():
    s = _session("nearest-safe", blind=False)
    np.testing.assert_array_equal(s.latest.safe, s.env.policy.last.safe)
    none = _session("none", blind=False)
    assert none.latest.safe is None and "n_safe" not in none.latest.hud
    assert "clearance_m" in none.latest.hud and "contacts" in none.latest.hud


def test_blinded_every_condition_shows_the_maps_check():
    pruning = _session("nearest-safe", blind=True)
    # the same check the pruning policy made, made by the window's own pruner
    np.testing.assert_array_equal(pruning.latest.safe, pruning.env.policy.last.safe)
    for condition in ("none", "lowpass", "safety-scale"):
        s = _session(condition, blind=True)
        assert s.latest.safe is not None and s.latest.safe.shape == (101,)
        assert s.latest.hud.keys() == pruning.latest.hud.keys()
        assert "condition" not in s.latest.hud


def test_a_condition_that_needs_a_world_is_refused_without_one():
    with pytest.raises(ValueError, match="needs a scenario with obstacles.*forest"):
        SessionConfig(scenario="racetrack", platform="kinematic", condition="nearest-safe")


def test_drive_in_the_forest_runs_and_exits(tmp_path, sdl, capsys):
    pytest.importorskip("mcap_ros2", reason="needs the live extra")
    from mpteleop.cli import main

    shot = tmp_path / "forest.png"
    args = ["drive", "--scenario", "forest", "--platform", "kinematic", "--device", "keyboard"]
    args += ["--frames", "20", "--size", "480x270", "--log", str(tmp_path / "f.mcap")]
    assert main([*args, "--screenshot", str(shot)]) == 0
    assert shot.read_bytes()[:4] == b"\x89PNG"
    assert "session" in capsys.readouterr().out


def test_an_experiment_among_obstacles_is_blinded(tmp_path):
    from mpteleop.app.experiment import Experiment, ExperimentConfig

    cfg = ExperimentConfig(
        participant="P1", scenarios=("forest",), trials=1, platform="kinematic", out=str(tmp_path)
    )
    exp = Experiment(cfg)
    session = exp.new_session(exp.plan[0], ScriptedOperator(np.zeros((1, 1))), clock="sim")
    assert session.safety.blind and session.safety.pruner is not None
    assert session.scene.obstacles is not None
