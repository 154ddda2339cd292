"""The window headless: frames render while the control thread drives the session on the
wall clock; a virtual gamepad drives it, unplugging stops the vehicle and says so."""

import time

import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.app.session import Session, SessionConfig
from mpteleop.app.window import DriveWindow
from mpteleop.devices import AxisMap, GamepadOperator, JoyMapping, VirtualJoystick
from mpteleop.logs import read_session


def _frames_until(win, cond, timeout=10.0):
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < timeout:
        assert win.frame()
        if cond():
            return True
        time.sleep(0.01)
    return False


def test_gamepad_drives_the_window_and_hot_plug_stops_and_resumes(sdl, tmp_path):
    vj = VirtualJoystick(4, 4).plug()
    pad = GamepadOperator(("omega",), JoyMapping({"omega": AxisMap(0, 1.0, True, 0.05)}))
    cfg = SessionConfig("racetrack", "kinematic", "none", seed=0, max_duration=30.0)
    log = tmp_path / "drive.mcap"
    session = Session(cfg, pad, clock="wall", log_path=log)
    win = DriveWindow(session, size=(480, 270), fps=60)
    try:
        win.open()
        vj.set_axis(0, -0.5)  # stick left → turn left (inverted axis)
        omega = session.env.library.space.values

        def turning_left():
            snap = session.latest
            return snap is not None and snap.selected >= 0 and omega(snap.selected)[0][0] > 1.0

        assert _frames_until(win, turning_left)  # ω ≈ +1.5 rad/s: turning left
        assert session.latest.device_ok
        vj.unplug()
        assert _frames_until(win, lambda: session.latest.stopped, timeout=5.0)
        assert "no device" in session.latest.device and not session.latest.device_ok
        vj.plug()
        vj.set_axis(0, 0.3)
        assert _frames_until(win, lambda: session.latest.selected >= 0 and session.latest.device_ok)
        shot = win.save_screenshot(tmp_path / "shot.png")
        assert shot.read_bytes()[:4] == b"\x89PNG"
    finally:
        win.close()
        win.close()
        vj.close()
    assert session.error is None
    data = read_session(log)
    assert data.outcome["status"] == "stopped"
    assert (data.ticks["index"] == -1).any() and not data.ticks["has_reading"].all()
    # the live (wall-clock) session replays to identical selections
    from mpteleop.app.replay import replay_log

    result = replay_log(data)
    assert result.ok, result.mismatches[:5]


def test_no_frame_starts_until_a_due_tick_has_started(sdl, monkeypatch):
    import threading

    import mpteleop.app.window as window

    # wide margins so that a loaded machine cannot make the test miss its moments
    monkeypatch.setattr(window, "TICK_GUARD_S", 0.3)
    monkeypatch.setattr(window, "TICK_GIVE_UP_S", 0.3)

    class FakeSession:
        device = None

        def __init__(self):
            self.tick_wall = []
            self.deadline = 0.0

        def next_deadline(self):
            return self.deadline

    s = FakeSession()
    win = DriveWindow(s, size=(320, 200))
    s.deadline = time.perf_counter() + 0.15  # a tick due in 150 ms
    started_at = s.deadline + 0.05  # the control thread wakes up 50 ms late
    th = threading.Timer(started_at - time.perf_counter(), lambda: s.tick_wall.append(1))
    th.start()
    win._keep_clear_of_tick()
    assert s.tick_wall == [1] and time.perf_counter() >= started_at
    th.join()
    # far from a deadline: no waiting
    s.deadline = time.perf_counter() + 5.0
    t0 = time.perf_counter()
    win._keep_clear_of_tick()
    assert time.perf_counter() - t0 < 0.05
