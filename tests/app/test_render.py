import numpy as np
import pytest

from mpteleop.app.render import Renderer, belief_colors
from mpteleop.app.snapshot import Scene, take_snapshot
from mpteleop.assist import AdaptivePolicy
from mpteleop.intent.config import IntentConfig
from mpteleop.platforms import get_platform
from mpteleop.primitives import MotionState
from mpteleop.scenarios import get_scenario
from mpteleop.settings import update
from mpteleop.teleop import TeleopLoop


@pytest.fixture(scope="module")
def snap():
    sc = get_scenario("racetrack")
    lib = get_platform("quadrotor").build_library(sc)
    # the band itself: this clean scripted stick would open the reversion gate, which
    # offers the whole library until the preview forecasts
    cfg = update(IntentConfig(), {"gate.kind": "off"})
    pol = AdaptivePolicy(cfg, reference_path=sc.path, record_belief=True)
    loop = TeleopLoop(lib, pol)
    loop.reset(MotionState.at_rest(sc.start_position, sc.start_yaw), seed=0)
    w = None
    for k in range(15):
        rec = loop.step(k * 0.1, np.array([0.2 * np.sin(k / 3)]))
        w = rec.info["belief"][0] if "belief" in rec.info else w
    st = loop.trajectory.state_at(rec.t)
    s = take_snapshot(
        lib,
        loop.trajectory,
        rec.t,
        st.position,
        st.yaw,
        rec,
        available=pol.available[0],
        weights=w,
        hud={"condition": "B"},
        device="pad",
    )
    return sc, s


def _scene(sc, vehicle="quadrotor"):
    return Scene(sc.path.vertices, sc.path.closed, 1.0, vehicle, vehicle == "quadrotor", sc.name)


def test_snapshot_holds_the_whole_fan(snap):
    _, s = snap
    assert s.fan.shape == (101, 12, 2)
    assert s.available is not None and 1 <= s.available.size < 101
    assert s.weights.shape == (101,) and s.selected >= 0


def test_frames_render_and_screenshot(snap, sdl, tmp_path):
    sc, s = snap
    surf = sdl.Surface((640, 360))
    r = Renderer(_scene(sc), (640, 360))
    r.draw(surf, None)
    r.draw(surf, s, fps=60.0)
    # the selected primitive is drawn red near the vehicle (screen centre in follow mode)
    red = sdl.surfarray.array3d(surf)
    hits = (red[..., 0] > 200) & (red[..., 1] < 100) & (red[..., 2] < 100)
    assert hits.sum() > 20
    out = tmp_path / "shot.png"
    r.screenshot(surf, out)
    assert out.stat().st_size > 1000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ground_vehicle_has_no_altitude_strip(snap, sdl):
    sc, _s = snap
    assert Renderer(_scene(sc, "kinematic"), (640, 360)).map_w == 640
    assert Renderer(_scene(sc), (640, 360)).map_w < 640


def test_belief_colors_scale_by_max():
    c = belief_colors(np.array([0.0, 0.5, 1.0, 2.0]))
    assert c.shape == (4, 3) and c.dtype == np.uint8
    assert tuple(c[0]) == (68, 1, 84) and tuple(c[-1]) == (253, 231, 37)
    assert tuple(belief_colors(np.zeros(2))[0]) == (68, 1, 84)


def test_only_the_visible_track_is_drawn(snap, sdl):
    sc, s = snap
    r = Renderer(_scene(sc), (640, 360))
    r._set_view(s.position)
    px = r._track_px()
    runs = r._visible_runs(px, 10)
    n = sum(len(run) for run in runs)
    assert 2 <= n < len(px) // 4  # a few metres of a 71 m lap at 300 px/m
    for run in runs:
        run = np.array(run)
        # every drawn segment has an end inside the view (plus margin)
        inside = (run[:, 0] > -10) & (run[:, 0] < 650) & (run[:, 1] > -10) & (run[:, 1] < 370)
        assert (inside[:-1] | inside[1:]).all()
    r._set_view(np.array([500.0, 500.0]))
    assert r._visible_runs(r._track_px(), 10) == []
