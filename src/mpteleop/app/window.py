"""The live window: renders the latest snapshot while the control thread drives the session.

Threads: the control thread runs :meth:`Session.run` (the env's wall clock sleeps to each
10 Hz tick; the adaptive step, the vehicle and the log writing happen there). The window's
thread pumps SDL events (window keys, the devices' events), draws the latest published
snapshot and flips the display, at most ``fps`` times a second. A slow frame only delays
the next frame; the control loop never waits for the window, and the window does not start
a frame shortly before a tick is due (8 ms, or the 90th percentile of recent drawing times
plus 2 ms) until the control thread has started the tick (drawing holds Python's
interpreter lock for a few milliseconds). Python's thread switch interval is lowered to
1 ms while the window runs so a tick that wakes up gets the interpreter promptly, and the
objects alive at start are frozen out of the garbage collector (``gc.freeze``) so that a
full collection stays short.
"""

from __future__ import annotations

import gc
import sys
import threading
import time
from pathlib import Path

import numpy as np

from mpteleop.app.render import Renderer
from mpteleop.devices._sdl import require_pygame

__all__ = ["KEYMAP", "DriveWindow"]

#: A frame does not start within this time before a tick is due (at least), s; the guard
#: grows to the 90th percentile of recent drawing times plus 2 ms, at most 30 ms.
TICK_GUARD_S = 0.008
#: How long after a tick's deadline the window waits at most for the tick to start, s.
TICK_GIVE_UP_S = 0.02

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
    screenshot_on_close : bool, default=False
        Save the last frame to ``screenshot`` when the window closes.
    quit_display : bool, default=True
        Close pygame's display on :meth:`close` (False: keep it for the next screen).
    """

    def __init__(
        self,
        session,
        size=(1280, 720),
        fps: float = 60.0,
        screenshot=None,
        *,
        screenshot_on_close: bool = False,
        quit_display: bool = True,
    ) -> None:
        self.screenshot_on_close = screenshot_on_close and screenshot is not None
        self.quit_display = quit_display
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
        self.draw_times: list[float] = []
        if not self.pg.display.get_init():
            self.pg.display.init()  # key names need the video subsystem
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
        blind = not getattr(self.session, "show_condition", True)
        self.renderer = Renderer(self.session.scene, self.size, blind=blind)
        self._old_switch = sys.getswitchinterval()
        sys.setswitchinterval(0.001)
        # objects alive now (modules, kernels, the library) never become garbage: keep
        # them out of the collector so a full collection cannot hold the interpreter long
        gc.collect()
        gc.freeze()
        # the control thread warms up, resets the env (the wall clock starts) and ticks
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
        self._keep_clear_of_tick()
        fps = self._measured_fps()
        t0 = time.perf_counter()
        self.renderer.draw(self._screen, self.session.latest, fps)
        pg.display.flip()
        self.frame_times.append(time.perf_counter())
        self.draw_times.append(self.frame_times[-1] - t0)
        del self.draw_times[:-60]
        del self.frame_times[:-120]
        return keep

    def _keep_clear_of_tick(self) -> None:
        """Do not start a frame just before a tick is due; wait until just after.

        Drawing holds the interpreter for a few milliseconds, which would make the tick late.
        """
        deadline = self.session.next_deadline()
        if deadline is None:
            return
        guard = TICK_GUARD_S
        if len(self.draw_times) >= 10:
            guard = min(max(guard, float(np.percentile(self.draw_times, 90)) + 0.002), 0.03)
        ahead = deadline - time.perf_counter()
        if not 0.0 <= ahead < guard:
            return
        started = len(self.session.tick_wall)
        time.sleep(ahead)
        # then let the control thread take the tick first (it may wake up late)
        give_up = deadline + TICK_GIVE_UP_S
        while len(self.session.tick_wall) == started and time.perf_counter() < give_up:
            time.sleep(0.0005)

    def _measured_fps(self) -> float:
        ft = self.frame_times
        if len(ft) < 2:
            return float("nan")
        return (len(ft) - 1) / (ft[-1] - ft[0])

    def run(self, max_frames: int | None = None, close_after_end: float | None = None) -> None:
        """Open, show frames until closed, then close.

        Closed by Esc, Q or the window's close button, after ``max_frames`` frames of the
        running session (the warm-up screen not counted), or
        ``close_after_end`` s after the session ended (None: stay open).
        """
        clock = None
        ended_at = None
        try:
            self.open()
            clock = self.pg.time.Clock()
            n = 0
            while self.frame():
                n += self.session.latest is not None  # frames of the running session
                if max_frames is not None and n >= max_frames:
                    break
                if self.session.error is not None:
                    break
                if close_after_end is not None and self.session.done:
                    ended_at = ended_at or time.perf_counter()
                    if time.perf_counter() - ended_at >= close_after_end:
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
            self._thread.join(timeout=10.0)
        if self._thread is None or not self._thread.is_alive():
            self.session.close()  # else the control thread closes the log when it ends
        if hasattr(self, "_old_switch"):
            sys.setswitchinterval(self._old_switch)
        if self.screenshot_on_close and self._screen is not None:
            self.save_screenshot()
        gc.unfreeze()
        if self.quit_display:
            self.pg.display.quit()


def open_screen(size=(1280, 720)):
    """The pygame module (display and fonts initialised) and the window surface (made if none)."""
    pg = require_pygame()
    if not pg.display.get_init():
        pg.display.init()
    if not pg.font.get_init():
        pg.font.init()
    return pg, pg.display.get_surface() or pg.display.set_mode(size)


def message_screen(
    lines: list[str],
    device=None,
    size=(1280, 720),
    timeout: float | None = None,
    *,
    min_wait: float = 0.0,
):
    """Show ``lines`` and wait for the person to go on (True) or stop (False).

    Space, Enter or any gamepad button go on (not before ``min_wait`` s, counted down on
    the screen: a rest); Esc, Q or closing the window stop; after ``timeout`` s (None: wait
    forever) it returns False. Used between the trials of an experiment (breaks).
    """
    pg, screen = open_screen(size)
    font = pg.font.Font(None, 36)
    clock = pg.time.Clock()
    t0 = time.perf_counter()
    go_keys = {pg.K_SPACE, pg.K_RETURN, pg.K_KP_ENTER}
    stop_keys = {pg.K_ESCAPE, pg.K_q}
    while timeout is None or time.perf_counter() - t0 < timeout:
        events = pg.event.get()
        handle = getattr(device, "handle_events", None)
        if handle is not None:
            handle(events)
        for ev in events:
            if ev.type == pg.QUIT or (ev.type == pg.KEYDOWN and ev.key in stop_keys):
                return False
            go = (ev.type == pg.KEYDOWN and ev.key in go_keys) or ev.type == pg.JOYBUTTONDOWN
            if go and time.perf_counter() - t0 >= min_wait:
                return True
        screen.fill((24, 26, 30))
        y = screen.get_height() // 3
        left = min_wait - (time.perf_counter() - t0)
        shown = [*lines, f"Rest: {left:.0f} s"] if left > 0 else lines
        for line in shown:
            img = font.render(line, True, (225, 228, 235))
            screen.blit(img, ((screen.get_width() - img.get_width()) // 2, y))
            y += 46
        pg.display.flip()
        clock.tick(30)
    return False
