"""The live window: renders the latest snapshot while the control thread drives the session.

Threads: the control thread runs :meth:`Session.run` (the env's wall clock sleeps to each
10 Hz tick; the adaptive step, the vehicle and the log writing happen there). The window's
thread pumps SDL events (window keys, the devices' events), draws the latest published
snapshot and flips the display, at most ``fps`` times a second. A slow frame only delays
the next frame; the control loop never waits for the window. Python's thread switch
interval is lowered to 1 ms while the window runs so a tick that wakes up gets the
interpreter promptly.
"""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

from mpteleop.app.render import Renderer
from mpteleop.devices._sdl import require_pygame

__all__ = ["KEYMAP", "DriveWindow"]

#: Window keys → actions (data; the devices read their own keys).
KEYMAP: dict[str, str] = {"escape": "quit", "q": "quit", "f12": "screenshot"}


class DriveWindow:
    """A pygame window over a running :class:`~mpteleop.app.session.Session`.

    Parameters
    ----------
    session : Session
    size : (int, int), default=(1280, 720)
    fps : float, default=60.0
        Frame-rate cap.
    screenshot : path-like, optional
        Where F12 (and :meth:`save_screenshot`) saves a PNG.
    """

    def __init__(self, session, size=(1280, 720), fps: float = 60.0, screenshot=None) -> None:
        self.session = session
        self.size = (int(size[0]), int(size[1]))
        self.fps = float(fps)
        self.screenshot_path = Path(screenshot) if screenshot else Path("mpteleop-drive.png")
        self.pg = require_pygame()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._screen = None
        self._closed = False
        self.frame_times: list[float] = []
        keys = {}
        for name, action in KEYMAP.items():
            keys[self.pg.key.key_code(name)] = action
        self._keys = keys

    def open(self) -> None:
        """Create the window and start the control thread."""
        pg = self.pg
        if not pg.display.get_init():
            pg.display.init()
        pg.display.set_caption(f"mpteleop drive - {self.session.scene.title}")
        self._screen = pg.display.set_mode(self.size)
        self.renderer = Renderer(self.session.scene, self.size)
        self._old_switch = sys.getswitchinterval()
        sys.setswitchinterval(0.001)
        self.session.start()
        self._thread = threading.Thread(
            target=self.session.run, args=(self._stop,), name="mpteleop-control", daemon=True
        )
        self._thread.start()

    def frame(self) -> bool:
        """Handle events and draw one frame; returns False when the window should close."""
        pg = self.pg
        events = pg.event.get()
        keep = True
        for ev in events:
            if ev.type == pg.QUIT:
                keep = False
            elif ev.type == pg.KEYDOWN and ev.key in self._keys:
                action = self._keys[ev.key]
                if action == "quit":
                    keep = False
                elif action == "screenshot":
                    self.save_screenshot()
        handle = getattr(self.session.device, "handle_events", None)
        if handle is not None:
            handle(events)
        fps = self._measured_fps()
        self.renderer.draw(self._screen, self.session.latest, fps)
        pg.display.flip()
        self.frame_times.append(time.perf_counter())
        del self.frame_times[:-120]
        return keep

    def _measured_fps(self) -> float:
        ft = self.frame_times
        if len(ft) < 2:
            return float("nan")
        return (len(ft) - 1) / (ft[-1] - ft[0])

    def run(self, max_frames: int | None = None) -> None:
        """Open, show frames until closed (Esc, Q, window close) or ``max_frames``, close."""
        clock = None
        try:
            self.open()
            clock = self.pg.time.Clock()
            n = 0
            while self.frame():
                n += 1
                if max_frames is not None and n >= max_frames:
                    break
                if self.session.error is not None:
                    break
                clock.tick(self.fps)
        finally:
            self.close()

    def save_screenshot(self, path=None) -> Path:
        """Save the current frame as PNG."""
        out = Path(path) if path else self.screenshot_path
        out.parent.mkdir(parents=True, exist_ok=True)
        self.renderer.screenshot(self._screen, out)
        return out

    def close(self) -> None:
        """Stop the control thread (the session closes its log), close the window; safe twice."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self.session.close()
        if hasattr(self, "_old_switch"):
            sys.setswitchinterval(self._old_switch)
        self.pg.display.quit()
