"""What the window shows, as plain data: the static :class:`Scene` and a per-tick :class:`Snapshot`.

The control thread builds a :class:`Snapshot` after every input tick (:func:`take_snapshot`)
and publishes it; the window draws the latest one. A snapshot is immutable and holds NumPy
copies only, so the two threads share nothing mutable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["FAN_SAMPLES", "ObstacleLayer", "Scene", "Snapshot", "take_snapshot"]

#: Samples per primitive drawn in the fan.
FAN_SAMPLES = 12


@dataclass(frozen=True, eq=False)
class ObstacleLayer:
    """The obstacles of a world, as drawn.

    Attributes
    ----------
    blocked : ndarray of bool of shape (H, W)
        The map's blocked cells (what the assistance sees); rows along +y.
    resolution : float
        Cell size, m.
    origin : (float, float)
        World position of cell (0, 0)'s outer corner, m (the map is not rotated).
    discs : ndarray of shape (D, 3)
        The true discs: x, y, radius, m.
    boxes : ndarray of shape (B, 4)
        The true boxes: x0, y0, x1, y1, m.
    """

    blocked: np.ndarray
    resolution: float
    origin: tuple[float, float]
    discs: np.ndarray
    boxes: np.ndarray

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the map, m."""
        h, w = self.blocked.shape
        x0, y0 = self.origin
        return x0, x0 + w * self.resolution, y0, y0 + h * self.resolution


@dataclass(frozen=True)
class Scene:
    """The static part of the view.

    Attributes
    ----------
    path : ndarray of shape (N, 3)
        Track vertices, m.
    closed : bool
        Whether the track is a loop.
    target_height : float
        Height the track is flown at, m (the altitude strip's reference).
    vehicle : str
        The platform's name.
    altitude : bool, default=False
        Show an altitude strip (a flying platform).
    title : str
        Window title / scenario name.
    obstacles : ObstacleLayer or None, default=None
        The world's obstacles (None: a scenario without a world).
    footprint_radius : float, default=0.0
        Radius of the footprint disc drawn around the vehicle among obstacles, m.
    """

    path: np.ndarray
    closed: bool
    target_height: float
    vehicle: str
    altitude: bool = False
    title: str = "mpteleop"
    obstacles: ObstacleLayer | None = None
    footprint_radius: float = 0.0

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the track (and the map) with a 1.5 m margin, m."""
        lo = self.path[:, :2].min(axis=0)
        hi = self.path[:, :2].max(axis=0)
        if self.obstacles is not None:
            x0, x1, y0, y1 = self.obstacles.bounds
            lo = np.minimum(lo, [x0, y0])
            hi = np.maximum(hi, [x1, y1])
        lo, hi = lo - 1.5, hi + 1.5
        return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


@dataclass(frozen=True)
class Snapshot:
    """The state of a session after one input tick.

    Attributes
    ----------
    t : float
        Session time, s.
    position : ndarray of shape (3,)
        Vehicle position, m.
    yaw : float
        Vehicle heading, rad.
    fan : ndarray of shape (K, M, 2)
        The whole library's primitives from the current anchor, world xy, m.
    available : ndarray of int of shape (A,) or None
        Flat indices offered at the next input (None: the whole library).
    weights : ndarray of shape (K,) or None
        Belief over the library (None without an intent model).
    selected : int
        Executing library index (−1 stop, −2 initial).
    selected_path : ndarray of shape (M, 3)
        The executing trajectory ahead, m.
    trail : ndarray of shape (L, 3)
        Recent vehicle positions, m.
    hud : dict
        Heads-up values: ``condition`` (str), ``input_rate_hz``, ``steering_entropy``,
        ``distance_m``, ``lap_time_s``, ``progress`` (0..1), ``overrun_ms``; among
        obstacles ``clearance_m``, ``contacts``, ``stop_reason`` (str) and, with a safe
        set, ``n_safe``.
    device : str
        The input device's status line.
    device_ok : bool
        Whether the device gives readings.
    stopped : bool
        Whether the stop primitive is commanded.
    done : str
        "" while running, else how the session ended (``completed``, ``timeout``…).
    safe : ndarray of bool of shape (K,) or None, default=None
        The primitives of the fan found safe (None: nothing is pruned).
    contact : bool, default=False
        Whether the footprint overlaps an obstacle.
    """

    t: float
    position: np.ndarray
    yaw: float
    fan: np.ndarray
    available: np.ndarray | None
    weights: np.ndarray | None
    selected: int
    selected_path: np.ndarray
    trail: np.ndarray
    hud: dict = field(default_factory=dict)
    device: str = ""
    device_ok: bool = True
    stopped: bool = False
    done: str = ""
    safe: np.ndarray | None = None
    contact: bool = False


def take_snapshot(
    library,
    trajectory,
    t: float,
    position: np.ndarray,
    yaw: float,
    record,
    *,
    available: np.ndarray | None = None,
    weights: np.ndarray | None = None,
    trail: np.ndarray | None = None,
    hud: dict | None = None,
    device: str = "",
    device_ok: bool = True,
    done: str = "",
    safe: np.ndarray | None = None,
    contact: bool = False,
    fan_indices: np.ndarray | None = None,
) -> Snapshot:
    """Build a snapshot from the loop's state at time ``t``.

    Parameters
    ----------
    library : PrimitiveLibrary
    trajectory : Trajectory
        The executed trajectory (the fan starts from its anchor moved to ``t``).
    t : float
        s.
    position : ndarray (3,)
        Observed vehicle position, m; ``yaw`` rad.
    record : StepRecord
        The tick's loop record.
    available, weights, trail, hud, device, device_ok, done, safe, contact
        See :class:`Snapshot`.
    fan_indices : ndarray of int, optional
        The library's primitives drawn as the fan (None: all of them).
    """
    t = max(float(t), float(trajectory.state.t))  # float round-off at a switch
    anchor = trajectory.state_at(t)
    times = np.linspace(0.0, library.duration, FAN_SAMPLES)
    fan = library.evaluate(anchor, fan_indices, times, order=0)["x"][..., :2].astype(np.float32)
    ahead = trajectory.sample(t + times, order=0)["x"]
    return Snapshot(
        t=float(t),
        position=np.array(position, dtype=float),
        yaw=float(yaw),
        fan=fan,
        available=None if available is None else np.array(available, dtype=int),
        weights=None if weights is None else np.array(weights, dtype=float),
        selected=int(record.index),
        selected_path=np.asarray(ahead, dtype=float),
        trail=np.zeros((0, 3)) if trail is None else np.array(trail, dtype=float),
        hud=dict(hud or {}),
        device=device,
        device_ok=bool(device_ok),
        stopped=int(record.index) == -1,
        done=done,
        safe=None if safe is None else np.array(safe, dtype=bool),
        contact=bool(contact),
    )


def fmt(value: float, unit: str = "", digits: int = 2) -> str:
    """A HUD number, '–' for NaN."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:.{digits}f}{unit}"
