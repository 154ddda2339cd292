"""Frame rate of the live window and the 10 Hz input schedule while it renders (headless).

Run: ``python benchmarks/bench_app.py [--seconds 20] [--platform quadrotor] [--fps 60]``

Needs the ``live`` extra. Runs with ``SDL_VIDEODRIVER=dummy`` (no screen) and prints:

* **render only**: frames/s of :class:`mpteleop.app.render.Renderer` drawing a snapshot of
  the racetrack with the whole 101-primitive library fan, the available set coloured by
  belief and the selected primitive (1280×720), no simulation;
* **window + session**: the real window loop (:class:`mpteleop.app.window.DriveWindow`)
  while the control thread drives an adaptive session on the wall clock (a scripted hand
  on the stick): frames/s achieved at the frame cap ``--fps`` and uncapped, and the
  lateness of each 10 Hz tick (how long after its deadline the tick started: p50, p99,
  max) and the spread of the tick-to-tick intervals;
* **session alone**: the same session with no window (the baseline lateness of the
  machine at the moment).

Targets: ≥ 30 frames/s with the library shown; tick lateness p99 ≤ 5 ms while rendering.
Exit status 1 if the frame rate target is missed or a session fails. Lateness depends
on the machine's load (other processes compete for the cores): compare the rows of one run.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import numpy as np


class _Hand:
    """A scripted stick: a slow sine with noise."""

    def reset(self, *, seed=None):
        self.rng = np.random.default_rng(seed)

    def act(self, t, state):
        return np.array([0.35 * np.sin(0.8 * t) + 0.05 * self.rng.standard_normal()])


def _config(vehicle: str, seconds: float):
    from mpteleop.app.session import SessionConfig

    return SessionConfig("racetrack", vehicle, "adaptive", seed=0, max_duration=seconds + 30)


def render_only(n: int = 300) -> float:
    """Frames/s of the renderer alone on a live adaptive snapshot."""
    import pygame

    from mpteleop.app.render import Renderer
    from mpteleop.app.session import Session, SessionConfig

    s = Session(
        SessionConfig("racetrack", "kinematic", "adaptive", max_duration=5.0), _Hand(), clock="sim"
    )
    s.start()
    for _ in range(20):
        s.step()
    snap = s.latest
    assert snap.fan.shape[0] == 101 and snap.weights is not None
    pygame.display.init()
    surf = pygame.Surface((1280, 720))
    r = Renderer(s.scene, (1280, 720))
    r.draw(surf, snap, 60.0)
    t0 = time.perf_counter()
    for _ in range(n):
        r.draw(surf, snap, 60.0)
    return n / (time.perf_counter() - t0)


def _lateness(session) -> dict[str, float]:
    ov = np.array(session.overruns[1:]) * 1e3  # the first tick: episode start
    iv = np.diff(np.array(session.tick_wall)) * 1e3
    return {
        "ticks": len(ov),
        "p50": float(np.percentile(ov, 50)),
        "p99": float(np.percentile(ov, 99)),
        "max": float(ov.max()),
        "interval_std": float(iv.std()),
        "interval_p99": float(np.percentile(np.abs(iv - 100.0), 99)),
    }


def window_run(vehicle: str, seconds: float, fps: float) -> tuple[float, dict]:
    """Frames/s and tick lateness of the window loop with a running session."""
    import pygame

    from mpteleop.app.session import Session
    from mpteleop.app.window import DriveWindow

    session = Session(_config(vehicle, seconds), _Hand(), clock="wall")
    win = DriveWindow(session, (1280, 720), fps=fps)
    win.open()
    clock = pygame.time.Clock()
    while session.latest is None:  # the control thread warms up first
        win.frame()
        time.sleep(0.01)
    n = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        win.frame()
        n += 1
        if fps > 0:
            clock.tick(fps)
    wall = time.perf_counter() - t0
    win.close()
    if session.error is not None:
        raise RuntimeError(f"session failed: {session.error}")
    return n / wall, _lateness(session)


def session_alone(vehicle: str, seconds: float) -> dict:
    """Tick lateness of the same session without a window."""
    import threading

    from mpteleop.app.session import Session

    session = Session(_config(vehicle, seconds), _Hand(), clock="wall")
    stop = threading.Event()
    th = threading.Thread(target=session.run, args=(stop,))
    th.start()
    time.sleep(seconds + 1.0)
    stop.set()
    th.join()
    if session.error is not None:
        raise RuntimeError(f"session failed: {session.error}")
    return _lateness(session)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="length of each run, s")
    parser.add_argument(
        "--platform",
        default="quadrotor",
        choices=("quadrotor", "kinematic"),
        help="vehicle of the session",
    )
    parser.add_argument("--fps", type=float, default=60.0, help="frame cap of the capped run")
    args = parser.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"# bench_app: {platform.node()}, {os.cpu_count()} cores, load {load:.1f}, "
        f"Python {platform.python_version()}, {args.platform}, adaptive, racetrack, "
        f"{args.seconds:g} s per run"
    )
    rows = []
    fps_render = render_only()
    rows.append(("render only (101-primitive fan)", fps_render, None))
    fps_cap, lat_cap = window_run(args.platform, args.seconds, args.fps)
    rows.append((f"window + session, cap {args.fps:g}/s", fps_cap, lat_cap))
    fps_free, lat_free = window_run(args.platform, args.seconds, 0.0)
    rows.append(("window + session, uncapped", fps_free, lat_free))
    lat_alone = session_alone(args.platform, args.seconds)
    rows.append(("session alone (no window)", None, lat_alone))
    print()
    print(
        "| run | frames/s | ticks | lateness p50 ms | p99 ms | max ms "
        "| interval std ms | \\|interval − 100 ms\\| p99 |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, fps, lat in rows:
        f = f"{fps:.0f}" if fps is not None else "–"
        if lat is None:
            print(f"| {name} | {f} | – | – | – | – | – | – |")
        else:
            print(
                f"| {name} | {f} | {lat['ticks']} | {lat['p50']:.2f} | {lat['p99']:.2f} | "
                f"{lat['max']:.2f} | {lat['interval_std']:.2f} | {lat['interval_p99']:.2f} |"
            )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"\nload average after the runs: {load:.1f} on {os.cpu_count()} cores")
    ok = fps_render >= 30 and fps_cap >= 30
    print("frame rate target (>= 30 /s):", "met" if ok else "MISSED")
    print(
        "lateness target (p99 <= 5 ms while rendering):",
        "met"
        if lat_cap["p99"] <= 5.0
        else "MISSED (see the session-alone row for the machine's own lateness)",
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
