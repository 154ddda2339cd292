"""Operator plausibility check: an operator drives an ideal unicycle through a scenario.

No primitives, no assistance: the stick reading goes straight to the yaw rate,
ω = stick · omega_max, at the scenario's constant forward speed. The unicycle is integrated
exactly (constant-ω arcs) at ``sim_dt`` with the stick held between reads at
``read_period``. This is how the operator figures in ``docs/operators.md`` are measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpteleop.operators.base import Operator
from mpteleop.scenarios.scenario import Scenario
from mpteleop.vehicles.base import VehicleState


@dataclass(frozen=True, eq=False)
class UnicycleTrial:
    """Result of :func:`ideal_unicycle_trial`.

    Attributes
    ----------
    t : ndarray of shape (N,)
        Simulation times, s.
    position : ndarray of shape (N, 3)
        Positions, m.
    yaw : ndarray of shape (N,)
        Headings, rad (unwrapped).
    distance : ndarray of shape (N,)
        Distance to the scenario path, m.
    read_t : ndarray of shape (K,)
        Stick read times, s.
    stick : ndarray of shape (K, q)
        Stick readings (None readings recorded as NaN).
    terminated, truncated : bool
        Lap completed / time limit hit.
    """

    t: np.ndarray
    position: np.ndarray
    yaw: np.ndarray
    distance: np.ndarray
    read_t: np.ndarray
    stick: np.ndarray
    terminated: bool
    truncated: bool

    @property
    def duration(self) -> float:
        """Trial duration, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def mean_distance(self) -> float:
        """Time-averaged distance to the path, m."""
        return float(np.mean(self.distance))

    @property
    def max_distance(self) -> float:
        """Largest distance to the path, m."""
        return float(np.max(self.distance))

    @property
    def change_rate(self) -> float:
        """Reads per second whose value differs from the previous read, 1/s."""
        changed = np.any(np.diff(self.stick, axis=0) != 0, axis=1)
        return float(np.sum(changed) / max(self.duration, 1e-9))

    def change_rate_above(self, step: float) -> float:
        """Reads per second that moved by more than ``step`` stick units since the last one."""
        changed = np.any(np.abs(np.diff(self.stick, axis=0)) > step, axis=1)
        return float(np.sum(changed) / max(self.duration, 1e-9))


def ideal_unicycle_trial(
    scenario: Scenario,
    operator: Operator,
    *,
    seed: int | None = None,
    omega_max: float = 3.0,
    read_period: float = 0.1,
    sim_dt: float = 0.01,
) -> UnicycleTrial:
    """Run one trial of ``operator`` on ``scenario`` with an ideal unicycle.

    Parameters
    ----------
    scenario : Scenario
        Start pose, speed, path for the lap rule and distances, time limit.
    operator : Operator
        Reset with ``seed`` before the trial; must steer a single axis (stick[0] → ω).
    seed : int, optional
        Passed to ``operator.reset``.
    omega_max : float, default=3.0
        Yaw rate at full deflection, rad/s.
    read_period : float, default=0.1
        Stick read period, s (10 Hz).
    sim_dt : float, default=0.01
        Integration step, s (100 Hz); ``read_period`` must be a multiple of it.
    """
    n_sub = int(round(read_period / sim_dt))
    if n_sub < 1 or abs(n_sub * sim_dt - read_period) > 1e-9:
        raise ValueError("read_period must be a positive multiple of sim_dt")
    v = scenario.forward_speed
    operator.reset(seed=seed)
    tracker = scenario.lap_tracker()
    pos = np.array(scenario.start_position, dtype=float)
    yaw = float(scenario.start_yaw)
    omega = 0.0
    ts, ps, ys, ds = [0.0], [pos.copy()], [yaw], [0.0]
    read_t, sticks = [], []
    terminated = truncated = False
    i = 0
    while not (terminated or truncated):
        t = i * sim_dt
        if i % n_sub == 0:
            vel = np.array([v * math.cos(yaw), v * math.sin(yaw), 0.0])
            state = VehicleState(t, pos.copy(), vel, yaw, omega)
            reading = operator.act(t, state)
            read_t.append(t)
            if reading is None:
                sticks.append(np.full(1, np.nan))
            else:
                reading = np.asarray(reading, dtype=float).reshape(-1)
                sticks.append(reading)
                omega = float(np.clip(reading[0], -1.0, 1.0)) * omega_max
        # exact unicycle arc over sim_dt
        if abs(omega) > 1e-12:
            yaw_new = yaw + omega * sim_dt
            pos[0] += v / omega * (math.sin(yaw_new) - math.sin(yaw))
            pos[1] -= v / omega * (math.cos(yaw_new) - math.cos(yaw))
        else:
            yaw_new = yaw
            pos[0] += v * sim_dt * math.cos(yaw)
            pos[1] += v * sim_dt * math.sin(yaw)
        yaw = yaw_new
        i += 1
        t = i * sim_dt
        terminated, truncated = tracker.update(t, pos)
        ts.append(t)
        ps.append(pos.copy())
        ys.append(yaw)
        ds.append(tracker.distance)
    width = max((len(s) for s in sticks), default=1)
    stick = np.array([np.resize(s, width) for s in sticks]) if sticks else np.zeros((0, 1))
    return UnicycleTrial(
        t=np.array(ts),
        position=np.array(ps),
        yaw=np.array(ys),
        distance=np.array(ds),
        read_t=np.array(read_t),
        stick=stick,
        terminated=bool(terminated),
        truncated=bool(truncated),
    )
