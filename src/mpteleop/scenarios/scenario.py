"""Scenario definitions (the paper's Sect. 4.3) and the lap / termination rule.

A :class:`Scenario` is data: the track, what the assistance may know about it, where the
vehicle starts, the constant forward speed, and when a trial ends. Ending follows the
Gymnasium split: *terminated* (the task is done: one lap, or the end of an open path) versus
*truncated* (the time limit, ``max_duration``). :class:`LapTracker` applies the rule online.

========== ========== ========== ================= =======================
name       path known v_x (m/s)  nominal lap (s)   max duration (s)
========== ========== ========== ================= =======================
racetrack  True       0.5        142.8 (71.42 m)   285.7 (2 × nominal)
lemniscate False      0.5        26.2 (13.11 m)    52.4 (2 × nominal)
circle     True       0.30       418.9 (125.66 m)  837.8 (2 × nominal)
sinusoid   True       0.30       59.9 (17.97 m)    119.8 (2 × nominal)
========== ========== ========== ================= =======================

Which intent model runs is the assistance condition's choice (docs/study.md), not the
scenario's.
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass
from functools import cache, cached_property
from typing import TYPE_CHECKING

import numpy as np

from mpteleop.operators import get_operator
from mpteleop.scenarios.obstacles import (
    HEIGHT,
    forest_world,
    operator_route,
    warehouse_world,
)
from mpteleop.scenarios.path import Path
from mpteleop.scenarios.tracks import circle, lemniscate, racetrack, sinusoid
from mpteleop.validators import real_array, real_scalar
from mpteleop.world.grid import OccupancyGrid
from mpteleop.world.shapes import Disc, ShapeWorld

if TYPE_CHECKING:  # pragma: no cover
    from mpteleop.operators import SimulatedOperator


@dataclass(frozen=True, eq=False)
class Scenario:
    """One evaluation scenario.

    Attributes
    ----------
    name : str
        Registry name.
    path : Path
        The reference track, used by metrics and plots, and by the assistance only when
        ``path_known`` is True.
    path_known : bool
        Whether the assistance may use ``path`` (racetrack: distance-error basis on;
        lemniscate: False, hindsight bases only).
    start_position : ndarray of shape (3,)
        Start position, m; on the path at arc length ``start_s``.
    start_yaw : float
        Start heading, rad: the path tangent at ``start_s``.
    forward_speed : float, default=0.5
        Constant forward speed v_x, m/s (the operator steers ω only).
    laps : int, default=1
        Laps to complete (closed paths); an open path is complete at its end.
    max_duration : float
        Time limit, s (default: 2 × nominal time for ``laps``).
    operator_plan : Path
        What the simulated operator follows. Racetrack: the track itself (it is shown to
        the operator). Lemniscate: the operator's own figure-eight plan, which the system
        does not see.
    start_s : float, default=0.0
        Arc length of the start on ``path`` and on ``operator_plan``, m.
    description : str
        One line for reports.
    world : ShapeWorld or None, default=None
        The obstacles (ground truth: collisions are counted against these shapes).
    map_resolution : float, default=0.05
        Cell size of the occupancy grid the assistance sees (:attr:`map`), m.
    """

    name: str
    path: Path
    path_known: bool
    start_position: np.ndarray
    start_yaw: float
    operator_plan: Path
    forward_speed: float = 0.5
    laps: int = 1
    max_duration: float | None = None
    start_s: float = 0.0
    description: str = ""
    world: ShapeWorld | None = None
    map_resolution: float = 0.05

    def __post_init__(self) -> None:
        pos = real_array("start_position", self.start_position)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"start_position must be 3 finite numbers (m), got {pos}")
        pos.setflags(write=False)
        object.__setattr__(self, "start_position", pos)
        real_scalar("start_yaw", self.start_yaw)
        real_scalar("start_s", self.start_s)
        if not real_scalar("forward_speed", self.forward_speed) > 0:
            raise ValueError(f"forward_speed must be > 0 m/s, got {self.forward_speed}")
        laps = self.laps
        if isinstance(laps, bool) or not isinstance(laps, numbers.Integral) or laps < 1:
            raise ValueError(f"laps must be a positive integer, got {laps!r}")
        if self.max_duration is None:
            object.__setattr__(self, "max_duration", 2.0 * self.nominal_duration)
        elif not real_scalar("max_duration", self.max_duration) > 0:
            raise ValueError(f"max_duration must be > 0 s, got {self.max_duration}")

    @cached_property
    def map(self) -> OccupancyGrid | None:
        """The occupancy grid of :attr:`world` the assistance sees (None without one)."""
        if self.world is None:
            return None
        return self.world.rasterise(self.map_resolution)

    @property
    def distance_basis(self) -> bool:
        """Whether the distance-error reward basis (Eq. 14) is on (= ``path_known``)."""
        return self.path_known

    @property
    def task_length(self) -> float:
        """Arc length to cover, m: ``laps × length`` (closed) or the rest of the path (open)."""
        if self.path.closed:
            return self.laps * self.path.length
        return self.path.length - self.start_s

    @property
    def nominal_duration(self) -> float:
        """Time to cover ``task_length`` at ``forward_speed`` on the path, s."""
        return self.task_length / self.forward_speed

    def lap_tracker(self) -> LapTracker:
        """A fresh :class:`LapTracker` for one trial of this scenario."""
        return LapTracker(self)

    def make_operator(self, name: str, **overrides) -> SimulatedOperator:
        """The preset simulated operator ``name`` following this scenario's operator plan.

        ``overrides`` replace fields of the preset's :class:`~mpteleop.operators.OperatorParams`;
        ``speed`` defaults to this scenario's forward speed.
        """
        overrides.setdefault("speed", self.forward_speed)
        return get_operator(name, self.operator_plan, start_s=self.start_s, **overrides)

    def replace(self, **changes) -> Scenario:
        """A copy with fields replaced (``max_duration`` is recomputed unless given)."""
        derived_from = ("path", "laps", "forward_speed", "start_s")
        if "max_duration" not in changes and any(k in changes for k in derived_from):
            changes["max_duration"] = None
        return dataclasses.replace(self, **changes)


class LapTracker:
    """Online lap / termination rule for one trial (Gymnasium-style flags).

    Progress is the unwrapped arc length of the vehicle's projection on the scenario path,
    followed with a local search window (so the lemniscate's crossing is passed on the
    right branch). The trial is *terminated* when ``progress − start_s ≥ task_length``
    (1 mm tolerance) and *truncated* when ``t ≥ max_duration`` without completing.

    Attributes
    ----------
    progress : float
        Unwrapped arc length of the latest projection, m.
    distance : float
        Latest distance to the path, m.
    """

    def __init__(self, scenario: Scenario, window: float = 1.0) -> None:
        self.scenario = scenario
        self.window = float(window)
        self.reset()

    def reset(self) -> None:
        """Restart at the scenario's start."""
        self.progress = float(self.scenario.start_s)
        self.distance = 0.0

    @property
    def covered(self) -> float:
        """Arc length covered so far, m (negative when driving backwards)."""
        return self.progress - self.scenario.start_s

    def update(self, t: float, position: np.ndarray) -> tuple[bool, bool]:
        """Feed the vehicle position (3,) m at time ``t`` s; returns ``(terminated, truncated)``."""
        t = real_scalar("t", t)
        p = real_array("position", position)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"position must be 3 finite numbers (m), got {p}")
        p = p.reshape(1, 3)
        path = self.scenario.path
        s, d = path.project(p, s_hint=self.progress, window=self.window)
        self.progress = path.unwrap(float(s[0]), self.progress)
        self.distance = float(d[0])
        terminated = self.covered >= self.scenario.task_length - 1e-3
        truncated = (not terminated) and t >= self.scenario.max_duration
        return terminated, truncated


def _on_track(name: str, path: Path, path_known: bool, description: str, **extra) -> Scenario:
    """A scenario that starts at the beginning of its track, heading along it.

    Its simulated operator follows the track itself.
    """
    return Scenario(
        name=name,
        path=path,
        path_known=path_known,
        start_position=path.point_at(0.0),
        start_yaw=path.yaw_at(0.0),
        operator_plan=path,
        description=description,
        **extra,
    )


@cache
def _racetrack() -> Scenario:
    return _on_track(
        "racetrack",
        racetrack(),
        True,
        "Quadrotor racetrack 30 m x 10 m at 1 m, one lap, known path",
    )


@cache
def _lemniscate() -> Scenario:
    return _on_track(
        "lemniscate",
        lemniscate(),
        False,
        "Free-form lemniscate 5 m long at 1 m, one figure-eight, path not known",
    )


#: Forward speed of the humanoid's gait, m/s (step length / duration of the gait library's
#: straight gait: 0.153 m / 0.50 s; checked against the library by a test).
WALKING_SPEED = 0.30


@cache
def _circle() -> Scenario:
    return _on_track(
        "circle",
        circle(),
        True,
        "Humanoid circle R = 20 m, one lap, known path",
        forward_speed=WALKING_SPEED,
    )


@cache
def _sinusoid() -> Scenario:
    return _on_track(
        "sinusoid",
        sinusoid(),
        True,
        "Humanoid sinusoid y = 1.5 sin(x), x in [0, 4 pi], to its end, known path",
        forward_speed=WALKING_SPEED,
    )


#: Cell size of the maps of the obstacle worlds, m.
OBSTACLE_MAP_RESOLUTION = 0.025


def _forest(tight: bool) -> Scenario:
    density, gap, prefer = (0.20, 1.0, 0.3) if tight else (0.12, 1.6, 0.6)
    world, start, goal = forest_world(density, gap, seed=0)
    route = Path([[*start, HEIGHT], [*goal, HEIGHT]])
    trees = sum(isinstance(s, Disc) for s in world.shapes)
    x0, y0, x1, y1 = world.bounds
    return Scenario(
        name="forest-tight" if tight else "forest",
        path=route,
        path_known=False,
        start_position=route.point_at(0.0),
        start_yaw=0.0,
        operator_plan=operator_route(world, start, goal, prefer=prefer),
        description=(
            f"Forest {x1 - x0:g} m x {y1 - y0:g} m, {trees} trees "
            f"({trees / ((x1 - x0) * (y1 - y0)):.2f} per m2), gaps >= {gap:g} m; start to "
            f"goal {route.length:g} m; the operator's plan keeps {prefer:g} m from trunks "
            "where it can; path not known"
        ),
        world=world,
        map_resolution=OBSTACLE_MAP_RESOLUTION,
    )


def _warehouse(tight: bool) -> Scenario:
    aisle, door, prefer = (1.6, 1.0, 0.3) if tight else (2.0, 1.4, 0.6)
    world, waypoints = warehouse_world(aisle, door)
    route = Path(np.column_stack((waypoints, np.full(len(waypoints), HEIGHT))))
    return Scenario(
        name="warehouse-tight" if tight else "warehouse",
        path=route,
        path_known=False,
        start_position=route.point_at(0.0),
        start_yaw=float(route.yaw_at(0.0)),
        operator_plan=operator_route(world, waypoints[0], waypoints[-1], prefer=prefer),
        description=(
            f"Warehouse serpentine of three aisles {aisle:g} m wide with doorways {door:g} m "
            f"wide, {route.length:.1f} m along the aisles; the operator's plan keeps "
            f"{prefer:g} m from walls where it can; path not known"
        ),
        world=world,
        map_resolution=OBSTACLE_MAP_RESOLUTION,
    )


#: Scenario factories by name (quadrotor: racetrack, lemniscate; humanoid: circle, sinusoid;
#: obstacle worlds: forest, warehouse and their tight variants).
SCENARIOS = {
    "racetrack": _racetrack,
    "lemniscate": _lemniscate,
    "circle": _circle,
    "sinusoid": _sinusoid,
    "forest": cache(lambda: _forest(False)),
    "forest-tight": cache(lambda: _forest(True)),
    "warehouse": cache(lambda: _warehouse(False)),
    "warehouse-tight": cache(lambda: _warehouse(True)),
}


def get_scenario(name: str) -> Scenario:
    """The named scenario (``"racetrack"`` or ``"lemniscate"``); immutable, built once.

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid ones).
    """
    try:
        factory = SCENARIOS[name]
    except (KeyError, TypeError):
        valid = ", ".join(sorted(SCENARIOS))
        raise ValueError(f"unknown scenario {name!r}; valid names: {valid}") from None
    return factory()
