"""Operator plausibility check: an operator drives a near-ideal unicycle through a scenario.

No assistance: the ``direct`` policy on a ground library with a fine ω grid (2001 yaw rates
in [−3, 3] rad/s, 0.003 rad/s apart) and a short blend (τ = 5 ms), at the scenario's
forward speed, executed by the kinematic vehicle — the stick reading goes (to within 0.0015
rad/s and 5 ms) straight to the yaw rate, ω = stick · 3 rad/s. It runs on
:class:`~mpteleop.env.TeleopEnv` like every other driver, with the loop's change threshold
at 0 (every changed reading is an input) and the 10 Hz read rate. The path is sampled
every ``sample_dt`` for the distances. This is how the operator figures in
``docs/operators.md`` are measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpteleop.assist import DirectPolicy
from mpteleop.env import EpisodeRecorder, TeleopEnv, run_episode
from mpteleop.operators.base import Operator
from mpteleop.primitives import LibraryConfig, MotionState, ground_library
from mpteleop.scenarios.scenario import Scenario
from mpteleop.teleop import LoopConfig
from mpteleop.vehicles.kinematic import KinematicVehicle


@dataclass(frozen=True, eq=False)
class UnicycleTrial:
    """Result of :func:`ideal_unicycle_trial`.

    Attributes
    ----------
    t : ndarray of shape (N,)
        Sample times, s (every ``sample_dt`` from the start).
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


class _DenseRecorder(EpisodeRecorder):
    """Also samples the executed trajectory every ``sample_dt`` within each tick."""

    def __init__(self, env: TeleopEnv, sample_dt: float) -> None:
        super().__init__()
        self.env = env
        self.n_sub = round(env.tick / sample_dt)
        self.sample_dt = sample_dt
        self.times: list[np.ndarray] = []
        self.points: list[np.ndarray] = []
        self.yaws: list[np.ndarray] = []

    def add(self, info: dict) -> None:
        super().add(info)
        times = info["t"] + self.sample_dt * np.arange(1, self.n_sub + 1)
        s = self.env.trajectory.sample(times, order=0)
        self.times.append(times)
        self.points.append(s["x"])
        self.yaws.append(s["yaw"])


def ideal_unicycle_trial(
    scenario: Scenario,
    operator: Operator,
    *,
    seed: int | None = None,
    read_period: float = 0.1,
    sample_dt: float = 0.01,
) -> UnicycleTrial:
    """Run one trial of ``operator`` on ``scenario`` with a near-ideal unicycle.

    Parameters
    ----------
    scenario : Scenario
        Start pose, speed, path for the lap rule and distances, time limit.
    operator : Operator
        Reset with the episode's operator seed; steers a single axis (stick[0] → ω).
    seed : int, optional
        Episode seed (the operator's seed is spawned from it).
    read_period : float, default=0.1
        Stick read period (the env's tick), s.
    sample_dt : float, default=0.01
        Sampling period of the path, s; ``read_period`` must be a multiple of it.
    """
    n_sub = round(read_period / sample_dt)
    if n_sub < 1 or abs(n_sub * sample_dt - read_period) > 1e-9:
        raise ValueError("read_period must be a positive multiple of sample_dt")
    speed = scenario.forward_speed
    library = ground_library(2001, v_x=speed, config=LibraryConfig(transition_time=0.005))
    env = TeleopEnv(
        library,
        DirectPolicy(),
        KinematicVehicle(),
        scenario,
        loop_config=LoopConfig(input_rate_hz=1.0 / read_period, change_threshold=0.0),
    )
    start = MotionState.steady([speed, 0.0, 0.0], scenario.start_position, scenario.start_yaw)
    recorder = _DenseRecorder(env, sample_dt)
    run_episode(env, operator, seed=seed, options={"start": start}, recorder=recorder)
    t = np.concatenate([[start.t], *recorder.times])
    position = np.vstack([start.position[None, :], *recorder.points])
    yaw = np.concatenate([[start.yaw], *recorder.yaws])
    _, distance = scenario.path.track(position, s0=scenario.start_s)
    log = recorder.arrays(1)
    status = env.status
    return UnicycleTrial(
        t=t,
        position=position,
        yaw=yaw,
        distance=distance,
        read_t=log["t"],
        stick=log["raw"],
        terminated=status is not None and status.value == "completed",
        truncated=status is not None and status.value == "timeout",
    )
