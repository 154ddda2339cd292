"""Blinding as a tested property: in experiment mode a frame does not reveal the condition.

Every condition a person can drive runs the same scripted stick; each tick's published
snapshot is put on one common state (the vehicle, the fan, the map's safe set and the HUD
numbers that follow from them, taken from the first condition) and rendered. Blinded, the
frames of all conditions are identical pixel for pixel; unblinded they are not (the test
would see a leak).
"""

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.app.blind import BLIND_HUD_KEYS
from mpteleop.app.render import Renderer
from mpteleop.app.session import Session, SessionConfig, session_conditions
from mpteleop.conditions import get_condition

#: Snapshot fields that describe the vehicle's state (and the map's check of it).
STATE = (
    "t",
    "position",
    "yaw",
    "fan",
    "selected",
    "selected_path",
    "trail",
    "stopped",
    "contact",
    "safe",
    "done",
)
#: HUD values that follow from the state.
STATE_HUD = (
    "distance_m",
    "distance_to_path_m",
    "progress",
    "lap_time_s",
    "clearance_m",
    "contacts",
    "n_safe",
    "speed_ms",  # the executing primitive's command (three axes)
    "climb_ms",
)
TICKS = (0, 4, 9, 14)


class Hand:
    def reset(self, *, seed=None):
        pass

    def act(self, t, state):
        return np.array([0.5 * np.sin(1.5 * t)])


class TwoSticks(Hand):
    def act(self, t, state):
        return np.array([0.6, 0.2 * np.cos(t), 0.5 * np.sin(1.5 * t)])


def _snapshots(scenario, condition, blind, axes=("omega",)):
    platform = "kinematic" if axes == ("omega",) else "quadrotor"
    cfg = SessionConfig(scenario, platform, condition, seed=3, max_duration=5.0, axes=axes)
    hand = Hand() if axes == ("omega",) else TwoSticks()
    s = Session(cfg, hand, clock="sim", show_condition=not blind, label="trial 2 of 6")
    s.start()
    out = []
    for k in range(max(TICKS) + 1):
        s.step()
        if k in TICKS:
            out.append(s.latest)
    s.close()
    return s.scene, out


def _on_state(snap, ref):
    hud = dict(snap.hud)
    hud.update({k: ref.hud[k] for k in STATE_HUD if k in ref.hud})
    return replace(snap, hud=hud, **{f: getattr(ref, f) for f in STATE})


def _frames(scenario, blind, sdl, axes=("omega",)):
    conditions = [
        c for c in session_conditions() if scenario == "forest" or not get_condition(c).needs_world
    ]
    runs = {c: _snapshots(scenario, c, blind, axes) for c in conditions}
    scene, ref = runs[conditions[0]]
    renderer = Renderer(scene, (480, 270), blind=blind)
    surface = sdl.Surface((480, 270))
    frames = {}
    for c, (_, snaps) in runs.items():
        frames[c] = []
        for snap, r in zip(snaps, ref, strict=True):
            renderer.draw(surface, _on_state(snap, r), fps=60.0)
            frames[c].append(sdl.surfarray.array3d(surface).copy())
    return frames


@pytest.mark.parametrize(
    "scenario, axes",
    [("racetrack", ("omega",)), ("forest", ("omega",)), ("lemniscate", ("v_x", "v_z", "omega"))],
)
def test_blinded_frames_of_every_condition_are_identical(scenario, axes, sdl):
    if len(axes) > 1:
        pytest.importorskip("rotorpy", reason="three axes fly the quadrotor")
    frames = _frames(scenario, True, sdl, axes)
    first, *others = frames
    assert len(frames) >= (6 if scenario == "forest" else 4)
    for c in others:
        for k, (a, b) in enumerate(zip(frames[first], frames[c], strict=True)):
            assert np.array_equal(a, b), f"{c} differs from {first} at tick {TICKS[k]}"


def test_unblinded_frames_name_the_condition(sdl):
    frames = _frames("racetrack", False, sdl)
    pairs = zip(frames["none"], frames["adaptive"], strict=True)
    differ = [not np.array_equal(a, b) for a, b in pairs]
    assert any(differ)  # the offered set coloured by belief, the condition's name


def test_blinded_snapshot_holds_no_condition_channel():
    _, snaps = _snapshots("forest", "nearest-safe", True)
    for snap in snaps:
        assert snap.available is None and snap.weights is None
        assert set(snap.hud) <= set(BLIND_HUD_KEYS)
        assert "nearest-safe" not in repr(snap.hud)
    _, snaps = _snapshots("forest", "none", True)  # a condition that does not prune
    assert all(snap.safe is not None for snap in snaps)  # the map's check, for all alike
