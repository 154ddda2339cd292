"""What the node knows of the obstacles: its map and scan layers, their frames and ages.

No ROS import (:mod:`mpteleop.ros2.world_input` turns messages into layers). The node
keeps at most one **map** layer (the latest ``nav_msgs/OccupancyGrid``) and one **scan**
layer (the latest ``sensor_msgs/LaserScan`` as a local grid around the sensor), both in
the odometry frame (``world_frame``), the frame the session's episodes run in. There is
no TF: a map must be in the odometry frame; a scan in the odometry frame (the sensor at
its origin) or in the robot's base frame (the odometry's ``child_frame_id``), placed with
the latest fresh odometry pose. Any other frame is refused.

Nothing is safe, so the pruning policies stop, while an enabled source has no layer yet,
its latest message was refused, or its layer is stale. Ages are measured on the node's
clock from the older of the header stamp and the receipt time. A scan older than
``world.max_age`` is stale; a map older than ``world.map_max_age``, unless that is 0 (a
static map: ``map_server``'s latched ``/map``) or the map's stamp is zero. The pruner sees
the fresh layers as one grid (:class:`WorldView`): blocked where any layer is blocked.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from mpteleop.ros2.params import NodeConfig
from mpteleop.world.grid import OccupancyGrid
from mpteleop.world.pruning import SafetyConfig
from mpteleop.world.scan import grid_from_points

__all__ = ["SOURCES", "WorldMonitor", "WorldSettings", "WorldView", "scan_grid"]

#: The layers a node may have, in this order.
SOURCES = ("map", "scan")


@dataclass(frozen=True)
class WorldSettings:
    """The ``world.*`` parameters of a node whose world is on (see :meth:`from_config`).

    Attributes
    ----------
    topics : dict of str to str
        Topic per enabled source (``map``, ``scan``).
    safety : SafetyConfig
        Footprint radius, margin, latency (m, m, s) of the pruning rule.
    scan_max_age, map_max_age : float
        Age beyond which a scan (map) is stale, s; ``map_max_age`` 0: a static map.
    unknown_is_occupied : bool
    occupied_threshold : int
        Cell values at or above it are blocked, percent.
    scan_resolution, scan_half_width : float
        Cell size and half side of the local grid of a scan, m.
    odom_frame, base_frame : str
        The odometry frame (``world_frame``) and the base frame assumed until odometry
        names its ``child_frame_id`` (the ``frame`` parameter).
    """

    topics: dict[str, str]
    safety: SafetyConfig
    scan_max_age: float
    map_max_age: float
    unknown_is_occupied: bool
    occupied_threshold: int
    scan_resolution: float
    scan_half_width: float
    odom_frame: str
    base_frame: str

    @classmethod
    def from_config(cls, config: NodeConfig) -> WorldSettings | None:
        """The settings of ``config``, or None when no ``world.*_topic`` is set."""
        topics = {s: config[f"world.{s}_topic"] for s in SOURCES if config[f"world.{s}_topic"]}
        if not topics:
            return None
        safety = SafetyConfig(
            footprint_radius=config["world.footprint_radius"],
            margin=config["world.margin"],
            latency=config["world.latency"],
            max_age=config["world.max_age"],
        )
        return cls(
            topics,
            safety,
            config["world.max_age"],
            config["world.map_max_age"],
            config["world.unknown_is_occupied"],
            config["world.occupied_threshold"],
            config["world.scan_resolution"],
            config["world.scan_half_width"],
            config["world_frame"],
            config["frame"],
        )

    @property
    def grid_options(self) -> dict[str, object]:
        """The :class:`OccupancyGrid` options of every layer."""
        return {
            "occupied_threshold": self.occupied_threshold,
            "unknown_is_occupied": self.unknown_is_occupied,
        }


class WorldView:
    """Layers (all in one frame) as one grid for the pruner: blocked where any is.

    Freshness is the monitor's to judge, on the node's clock (the pruner's clock is the
    episode's): :meth:`is_stale` returns the monitor's verdict ``stale``, whatever
    ``now``, so the pruner finds nothing safe in a stale view ("stale map").
    """

    stamp = None

    def __init__(self, layers: tuple[OccupancyGrid, ...], stale: bool = False) -> None:
        if not layers or len({g.frame for g in layers}) != 1:
            raise ValueError("a view needs one or more layers, all in one frame")
        self.layers = layers
        self.frame = layers[0].frame
        self.stale = bool(stale)

    def is_stale(self, now: float, max_age: float) -> bool:
        """The monitor's verdict (``now`` and ``max_age`` are the pruner's, not used)."""
        return self.stale

    def clearance(self, points) -> np.ndarray:
        """The smallest of the layers' clearance bounds (...,) m at ``points`` (..., 2+)."""
        out = self.layers[0].clearance(points)
        for g in self.layers[1:]:
            out = np.minimum(out, g.clearance(points))
        return out

    def is_blocked(self, points) -> np.ndarray:
        """Whether any layer blocks each point (..., 2+)."""
        out = self.layers[0].is_blocked(points)
        for g in self.layers[1:]:
            out = out | g.is_blocked(points)
        return out


@dataclass(frozen=True)
class _Layer:
    grid: OccupancyGrid | None = None
    receipt: float = -math.inf
    stamp: float | None = None  # None: measured from the receipt
    static: bool = False
    problem: str = ""
    level: str = "ok"

    def age(self, now: float) -> float:
        ref = self.receipt if self.stamp is None else min(self.stamp, self.receipt)
        return now - ref


def scan_grid(
    hits: np.ndarray,
    clear: np.ndarray,
    frame: str,
    stamp: float,
    settings: WorldSettings,
    sensor_pose: tuple[float, float, float],
) -> OccupancyGrid:
    """The local grid (odometry frame) of a scan's hits (N, 2) and clear-ray ends (M, 2).

    ``sensor_pose`` (x, y, yaw) is the sensor frame's pose in the odometry frame, m and
    rad. Raises ValueError for a scan with no valid reading (no hit, no clear ray): an
    empty or all-NaN scan says nothing, and must not count as free.
    """
    if len(hits) == 0 and len(clear) == 0:
        raise ValueError(f"the scan in {frame!r} has no valid reading (empty, NaN or out of range)")
    # the grid is aligned with the sensor at its pose; the points stay in the sensor frame
    return grid_from_points(
        hits,
        settings.scan_resolution,
        settings.scan_half_width,
        settings.odom_frame,
        stamp,
        pose=sensor_pose,
        clear=clear,
        occupied_threshold=settings.occupied_threshold,
        unknown_is_occupied=settings.unknown_is_occupied,
    )


class WorldMonitor:
    """The node's map and scan layers, their frames, ages and problems.

    Thread-safe: the node's worker thread sets layers while its control timer reads them.

    Parameters
    ----------
    settings : WorldSettings
    """

    def __init__(self, settings: WorldSettings) -> None:
        self.settings = settings
        self._lock = threading.Lock()
        self._layers: dict[str, _Layer] = {s: _Layer() for s in settings.topics}
        self.received = dict.fromkeys(settings.topics, 0)
        self.refused = dict.fromkeys(settings.topics, 0)
        self._odom_frames = ("", "")
        self._view: WorldView | None = None
        self._view_key: tuple[int, ...] = ()

    # ----------------------------------------------------------------- frames
    def observe_odometry_frames(self, frame: str, child_frame: str) -> None:
        """Record the odometry's ``header.frame_id`` and ``child_frame_id``."""
        self._odom_frames = (frame, child_frame)

    @property
    def base_frame(self) -> str:
        """The robot's base frame: the odometry's child frame, else the ``frame`` parameter."""
        return self._odom_frames[1] or self.settings.base_frame

    def frame_problem(self, source: str, frame: str) -> str:
        """Why a ``source`` message in ``frame`` cannot be used ("" if it can)."""
        odom = self.settings.odom_frame
        if not frame:
            return f"{source} refused: header.frame_id is empty"
        if frame == odom:
            return ""
        if source == "scan" and frame == self.base_frame:
            odom_frame = self._odom_frames[0]
            if odom_frame and odom_frame != odom:
                return (
                    f"scan refused: odometry is in frame {odom_frame!r}, not world_frame "
                    f"{odom!r}, so a scan in {frame!r} cannot be placed"
                )
            return ""
        if source == "scan":
            return (
                f"scan refused: frame {frame!r} is neither the odometry frame {odom!r} nor "
                f"the base frame {self.base_frame!r} (no TF: publish scans in one of them)"
            )
        return (
            f"map refused: frame {frame!r} is not the odometry frame {odom!r} (no TF: "
            "publish the map in it, e.g. a costmap with global_frame odom)"
        )

    def needs_pose(self, frame: str) -> bool:
        """Whether a scan in ``frame`` must be placed with the odometry pose."""
        return frame != self.settings.odom_frame

    # ----------------------------------------------------------------- layers
    def accept(self, source: str, grid: OccupancyGrid, receipt: float, stamp: float) -> None:
        """Take ``grid`` (odometry frame) as the ``source`` layer, received at ``receipt`` s.

        ``stamp`` is the message's header stamp, s (0: unstamped; a map is then static).
        """
        static = source == "map" and (stamp == 0.0 or self.settings.map_max_age == 0.0)
        layer = _Layer(grid, receipt, stamp if stamp > 0.0 else None, static)
        with self._lock:
            self._layers[source] = layer
            self.received[source] += 1

    def refuse(self, source: str, problem: str, receipt: float, level: str = "error") -> None:
        """Drop the ``source`` layer: its latest message (at ``receipt`` s) cannot be used."""
        with self._lock:
            self._layers[source] = _Layer(receipt=receipt, problem=problem, level=level)
            self.received[source] += 1
            self.refused[source] += 1

    def _problem(self, source: str, layer: _Layer, now: float) -> tuple[str, str]:
        if layer.problem:
            return layer.problem, layer.level
        if layer.grid is None:
            return f"no {source} yet on {self.settings.topics[source]!r}", "warn"
        if layer.static:
            return "", "ok"
        limit = self.settings.map_max_age if source == "map" else self.settings.scan_max_age
        name = "world.map_max_age" if source == "map" else "world.max_age"
        age = layer.age(now)
        if not age <= limit:
            return f"stale {source}: {age:.2f} s old (> {name} {limit:g} s)", "warn"
        return "", "ok"

    def status(self, now: float) -> tuple[WorldView | None, str, str]:
        """``(view, problem, level)`` at node time ``now`` s.

        The problem is the first enabled source's ("" when every layer is fresh), at
        level ``warn`` (no data yet, stale) or ``error`` (refused). Nothing is safe unless
        it is "": the view is None while a source has no layer, or marked stale.
        """
        with self._lock:
            layers = dict(self._layers)
        problems = [self._problem(source, layer, now) for source, layer in layers.items()]
        first = next(((p, lv) for p, lv in problems if p), ("", "ok"))
        if any(layer.grid is None for layer in layers.values()):
            return None, *first
        grids = tuple(layer.grid for layer in layers.values() if layer.grid is not None)
        key = (*(id(g) for g in grids), bool(first[0]))
        if key != self._view_key:
            self._view, self._view_key = WorldView(grids, stale=bool(first[0])), key
        return self._view, *first

    def diagnostics(self, now: float) -> dict[str, object]:
        """``world.*`` key/values: per source its age (s, 1e9: none), counts and status."""
        with self._lock:
            layers = dict(self._layers)
        values: dict[str, object] = {"world.sources": "+".join(layers)}
        for source, layer in layers.items():
            age = layer.age(now) if layer.grid is not None else math.inf
            values[f"world.{source}_age_s"] = float(min(age, 1e9))
            values[f"world.{source}s_received"] = self.received[source]
            values[f"world.{source}s_refused"] = self.refused[source]
            values[f"world.{source}_problem"] = self._problem(source, layer, now)[0]
            if source == "map":
                values["world.map_static"] = layer.static
        return values
