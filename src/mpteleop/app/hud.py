"""Running numbers for the heads-up display and the metrics channel of the log.

* input rate: accepted inputs per second over the last 5 s;
* steering entropy (the 9-bin form of :func:`mpteleop.metrics.steering_entropy`) of the
  stick signal so far, with α the 90th percentile of the session's own prediction error so
  far (a study computes α over the operator's unassisted trials instead);
* distance to the path and progress from the env's lap tracker; lap time = time so far.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from mpteleop.metrics import steering_alpha, steering_entropy

__all__ = ["RunningMetrics"]

RATE_WINDOW_S = 5.0


class RunningMetrics:
    """Updated once per tick.

    Parameters
    ----------
    scenario : Scenario or None
    tick : float
        Tick period, s.
    steer : int, default=0
        The stick dimension the steering entropy is of (ω).
    """

    def __init__(self, scenario, tick: float, steer: int = 0) -> None:
        self.scenario = scenario
        self.steer = int(steer)
        self.tick = float(tick)
        self._inputs: deque[float] = deque()
        self._stick: list[float] = []
        self._t0: float | None = None
        self._t = 0.0
        self._entropy = math.nan
        self._distance = math.nan
        self._progress = math.nan
        self._overrun_max = 0.0

    def update(self, t: float, record, position, env) -> None:
        """Feed one tick (its time s, its loop record, the observed position, the env)."""
        if self._t0 is None:
            self._t0 = t
        self._t = t
        if record.new_input:
            self._inputs.append(t)
        while self._inputs and self._inputs[0] < t - RATE_WINDOW_S:
            self._inputs.popleft()
        u = record.stick[self.steer]
        s = float(u) if np.isfinite(u) else 0.0
        self._stick.append(s)
        n = len(self._stick)
        if n >= 8 and n % 10 == 0:
            u = np.array(self._stick)
            try:
                a = float(np.atleast_1d(steering_alpha([u]))[0])
                self._entropy = float(np.atleast_1d(steering_entropy(u, a))[0])
            except ValueError:  # no prediction error yet (a constant stick)
                self._entropy = math.nan
        tracker = getattr(env, "tracker", None)
        if tracker is not None and self.scenario is not None:
            self._distance = float(tracker.distance)
            self._progress = float(tracker.covered / self.scenario.task_length)

    def values(self) -> dict[str, float]:
        """The running numbers.

        Keys ``input_rate_hz``, ``steering_entropy``, ``distance_m`` (and the same as
        ``distance_to_path_m``), ``progress``, ``lap_time_s``.
        """
        span = min(RATE_WINDOW_S, self._t - (self._t0 or 0.0) + self.tick)
        rate = len(self._inputs) / span if span > 0 else math.nan
        lap = self._t - self._t0 + self.tick if self._t0 is not None else math.nan
        return {
            "input_rate_hz": rate,
            "steering_entropy": self._entropy,
            "distance_m": self._distance,
            "distance_to_path_m": self._distance,
            "progress": self._progress,
            "lap_time_s": lap,
        }
