"""Clocks of the closed loop: simulated time (as fast as possible) or wall time.

Both map the loop's tick times (s, from the episode start) to when a tick may run.
:class:`SimClock` never waits. :class:`WallClock` sleeps until the tick's wall-clock
deadline and reports how late it was (the overrun), so a driver with a person or a robot
on the other side (the live window, the ROS 2 node) keeps the 10 Hz input schedule.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """Decides when the tick at episode time ``t`` (s) may run."""

    def start(self, t0: float) -> None:
        """Episode start at episode time ``t0`` s (now, on the wall)."""
        ...

    def wait_until(self, t: float) -> float:
        """Block until episode time ``t`` s; returns the overrun, s (≥ 0, 0 if on time)."""
        ...


class SimClock:
    """Simulated time: every tick runs at once (no waiting, overrun 0)."""

    def start(self, t0: float) -> None:
        """Nothing to do."""

    def wait_until(self, t: float) -> float:
        """Return at once."""
        return 0.0


class WallClock:
    """Wall time: tick ``t`` runs ``t − t0`` seconds after :meth:`start`.

    Parameters
    ----------
    sleep : callable, default=time.sleep
        Sleep function (injected for tests).
    now : callable, default=time.perf_counter
        Monotonic clock, s.
    """

    def __init__(self, sleep=time.sleep, now=time.perf_counter) -> None:
        self._sleep = sleep
        self._now = now
        self._origin: float | None = None
        self._t0 = 0.0

    def start(self, t0: float) -> None:
        """Anchor episode time ``t0`` to now."""
        self._origin = self._now()
        self._t0 = float(t0)

    def wait_until(self, t: float) -> float:
        """Sleep until the deadline of episode time ``t``; returns how late we are, s."""
        if self._origin is None:
            raise RuntimeError("WallClock.start() was not called")
        deadline = self._origin + (t - self._t0)
        remaining = deadline - self._now()
        if remaining > 0:
            self._sleep(remaining)
            return 0.0
        return -remaining


def make_clock(clock: str | Clock) -> Clock:
    """``"sim"`` → :class:`SimClock`, ``"wall"`` → :class:`WallClock`, or a clock object."""
    if clock == "sim":
        return SimClock()
    if clock == "wall":
        return WallClock()
    if isinstance(clock, str) or not (hasattr(clock, "start") and hasattr(clock, "wait_until")):
        raise ValueError(f"clock must be 'sim', 'wall' or a Clock object, got {clock!r}")
    return clock
