"""A 2-D occupancy grid and its clearance field.

Conventions follow ROS ``nav_msgs/OccupancyGrid``: cell ``(row, col)`` covers
``[col·r, (col+1)·r) × [row·r, (row+1)·r)`` in the grid frame (x along columns, y along
rows, ``r`` the resolution in m), and the grid frame sits at ``origin = (x, y, yaw)`` in
the world (map) frame. Cell values are occupancy in percent (0 free … 100 occupied) or −1
for unknown; a cell is *blocked* when its value is at least ``occupied_threshold`` or when
it is unknown and ``unknown_is_occupied`` (the default: what the robot has not seen, it
does not drive into). Outside the grid counts as unknown.

Clearance
---------
:meth:`OccupancyGrid.clearance` is a **lower bound** on the Euclidean distance from a
point to the nearest blocked cell (each cell a closed square), m. With ``D(c)`` the
distance between the centre of the grid cell ``c`` nearest to the point ``p`` and the centre
of the nearest blocked cell (one ``scipy.ndimage.distance_transform_edt`` of the grid),

    clearance(p) = max(0, D(c) − |p − centre(c)| − r/√2),

(``D`` from the exact Euclidean distance transform of the ``edt`` package, ~3× faster
than ``scipy.ndimage.distance_transform_edt`` on 400 × 400), which the triangle
inequality makes a lower bound; it is at most ``(√2 + 1/√2)·r ≈ 2.12 r``
below the exact distance for a point inside the grid. With no blocked cell at all the
clearance is infinite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import edt
import numpy as np

from mpteleop.validators import real_array, real_scalar

__all__ = ["MAX_CELLS", "UNKNOWN", "OccupancyGrid", "grid_from_array"]

#: Value of an unknown cell (as in ``nav_msgs/OccupancyGrid``).
UNKNOWN = -1
#: Largest grid accepted, cells (10⁸: 100 MB of values and 800 MB of clearance field);
#: a larger map is refused with a clear error instead of exhausting memory.
MAX_CELLS = 100_000_000
#: Slack of the clearance bound inside the grid, in resolutions: √2 + 1/√2.
CLEARANCE_SLACK = math.sqrt(2.0) + 1.0 / math.sqrt(2.0)


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An occupancy grid with its clearance field (computed once, at construction).

    Parameters
    ----------
    values : ndarray of shape (H, W) of int8
        Occupancy per cell in percent, −1 unknown; rows along +y, columns along +x.
    resolution : float
        Cell size, m.
    origin : tuple (x, y, yaw)
        Pose of cell (0, 0)'s outer corner in the world frame, m and rad.
    frame : str, default="map"
        The world frame the origin is given in.
    occupied_threshold : int, default=65
        Values at or above it are occupied (``map_server``'s default 0.65).
    unknown_is_occupied : bool, default=True
        Whether unknown cells (and everything outside the grid) are blocked.
    stamp : float or None, default=None
        Time of the data, s (for the staleness rules of the users of the grid); None: a
        static map, which never goes stale.

    Attributes
    ----------
    blocked : ndarray (H, W) of bool
        Cells the robot must not enter.
    distance : ndarray (H, W) of float
        Distance between each cell's centre and the centre of the nearest blocked cell,
        m (inf when nothing is blocked).
    """

    values: np.ndarray
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame: str = "map"
    occupied_threshold: int = 65
    unknown_is_occupied: bool = True
    stamp: float | None = None
    blocked: np.ndarray = field(init=False, repr=False)
    distance: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        values = np.asarray(self.values)
        if values.ndim != 2 or values.shape[0] < 1 or values.shape[1] < 1:
            raise ValueError(
                f"an occupancy grid is a non-empty 2-D array, got shape {values.shape}"
            )
        if values.size > MAX_CELLS:
            raise ValueError(
                f"an occupancy grid of {values.shape[0]} x {values.shape[1]} cells is larger "
                f"than the {MAX_CELLS:,} cells mpteleop accepts; crop or coarsen the map"
            )
        if not np.issubdtype(values.dtype, np.integer) or values.dtype == bool:
            if not np.issubdtype(values.dtype, np.floating) or not np.all(np.isfinite(values)):
                raise ValueError("occupancy values must be integers in [-1, 100]")
            if np.any(values != np.round(values)):
                raise ValueError("occupancy values must be integers in [-1, 100]")
        if values.min() < UNKNOWN or values.max() > 100:
            raise ValueError(
                f"occupancy values must lie in [-1, 100], got [{values.min()}, {values.max()}]"
            )
        values = values.astype(np.int8)
        values.setflags(write=False)
        res = real_scalar("resolution", self.resolution)
        if not res > 0:
            raise ValueError(f"resolution must be > 0 m, got {self.resolution!r}")
        origin = real_array("origin", self.origin)
        if origin.shape != (3,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"origin must be 3 finite numbers (x m, y m, yaw rad), got {origin}")
        if not isinstance(self.frame, str) or not self.frame:
            raise ValueError(f"frame must be a non-empty string, got {self.frame!r}")
        thr = self.occupied_threshold
        if isinstance(thr, bool) or not isinstance(thr, int | np.integer) or not 0 < thr <= 100:
            raise ValueError(f"occupied_threshold must be an integer in [1, 100], got {thr!r}")
        if self.stamp is not None:
            real_scalar("stamp", self.stamp)
        blocked = values >= thr
        if self.unknown_is_occupied:
            blocked |= values == UNKNOWN
        blocked.setflags(write=False)
        set_ = object.__setattr__
        set_(self, "values", values)
        set_(self, "resolution", res)
        set_(self, "origin", tuple(float(v) for v in origin))
        set_(self, "unknown_is_occupied", bool(self.unknown_is_occupied))
        set_(self, "occupied_threshold", int(thr))
        set_(self, "stamp", None if self.stamp is None else float(self.stamp))
        set_(self, "blocked", blocked)
        set_(self, "distance", _distance_field(blocked, res, self.unknown_is_occupied))

    def is_stale(self, now: float, max_age: float) -> bool:
        """Whether the data is older than ``max_age`` s at ``now`` s (a static map never is)."""
        return self.stamp is not None and not now - self.stamp <= max_age

    # ------------------------------------------------------------------ geometry

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) cells."""
        return (int(self.values.shape[0]), int(self.values.shape[1]))

    @property
    def size_m(self) -> tuple[float, float]:
        """Extent (width along x, height along y) in the grid frame, m."""
        return (self.shape[1] * self.resolution, self.shape[0] * self.resolution)

    def to_grid(self, points) -> np.ndarray:
        """World points (..., 2+) m → grid-frame points (..., 2) m (x along columns)."""
        p = np.asarray(points, dtype=float)[..., :2]
        x0, y0, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = p[..., 0] - x0, p[..., 1] - y0
        with np.errstate(invalid="ignore"):  # inf · 0 for a non-finite point: NaN
            return np.stack((c * dx + s * dy, -s * dx + c * dy), axis=-1)

    def to_world(self, points) -> np.ndarray:
        """Grid-frame points (..., 2) m → world points (..., 2) m."""
        q = np.asarray(points, dtype=float)
        x0, y0, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        return np.stack(
            (x0 + c * q[..., 0] - s * q[..., 1], y0 + s * q[..., 0] + c * q[..., 1]), -1
        )

    def cell_centres(self) -> np.ndarray:
        """World positions (H, W, 2) of every cell centre, m."""
        h, w = self.shape
        cols, rows = np.meshgrid(np.arange(w), np.arange(h))
        return self.to_world(np.stack(((cols + 0.5), (rows + 0.5)), -1) * self.resolution)

    def clearance(self, points) -> np.ndarray:
        """Lower bound on the distance to the nearest blocked cell, m, shape (...).

        ``points`` (..., 2) or (..., 3) world positions (z ignored). See the module
        docstring for the bound; a non-finite point gets clearance 0 (never safe).
        """
        q = self.to_grid(points)
        r = self.resolution
        h, w = self.shape
        finite = np.all(np.isfinite(q), axis=-1)
        q = np.where(finite[..., None], q, 0.0)
        col = np.clip(np.floor(q[..., 0] / r), 0, w - 1).astype(np.intp)
        row = np.clip(np.floor(q[..., 1] / r), 0, h - 1).astype(np.intp)
        off = np.hypot(q[..., 0] - (col + 0.5) * r, q[..., 1] - (row + 0.5) * r)
        d = self.distance[row, col]
        with np.errstate(invalid="ignore"):
            out = np.maximum(d - off - r / math.sqrt(2.0), 0.0)
        inside = (q[..., 0] >= 0) & (q[..., 0] < w * r) & (q[..., 1] >= 0) & (q[..., 1] < h * r)
        if self.unknown_is_occupied:
            out = np.where(inside, out, 0.0)
        return np.where(finite, out, 0.0)

    def is_blocked(self, points) -> np.ndarray:
        """Whether each world point (..., 2+) lies in a blocked cell (outside: unknown)."""
        q = self.to_grid(points)
        r = self.resolution
        h, w = self.shape
        col = np.floor(q[..., 0] / r)
        row = np.floor(q[..., 1] / r)
        inside = np.isfinite(col) & np.isfinite(row)
        inside &= (col >= 0) & (col < w) & (row >= 0) & (row < h)
        ci = np.where(inside, col, 0).astype(np.intp)
        ri = np.where(inside, row, 0).astype(np.intp)
        return np.where(inside, self.blocked[ri, ci], self.unknown_is_occupied)


#: Relative shrink of the float32 distance transform, so that its rounding (≤ 2⁻²⁴
#: relative) never lifts the clearance bound above the exact distance.
_FLOAT32_SHRINK = 1.0 - 2.0**-20


def _distance_field(blocked: np.ndarray, resolution: float, border_blocked: bool) -> np.ndarray:
    """Centre-to-centre distance (H, W) to the nearest blocked cell, m.

    One exact Euclidean distance transform (the ``edt`` package, float32, shrunk by
    2⁻²⁰ relative to stay a lower bound). With ``border_blocked`` the ring of cells just
    outside the grid counts as blocked.
    """
    if not border_blocked and not blocked.any():
        out = np.full(blocked.shape, np.inf)
    else:
        free = np.ascontiguousarray(~blocked, dtype=np.uint8)
        dist = edt.edt(free, black_border=border_blocked, parallel=1)
        out = dist.astype(float) * (resolution * _FLOAT32_SHRINK)
    out.setflags(write=False)
    return out


def grid_from_array(
    occupied,
    resolution: float,
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
    **options,
) -> OccupancyGrid:
    """An :class:`OccupancyGrid` from a boolean array (H, W) (True: occupied).

    ``options`` are the other fields of :class:`OccupancyGrid`; cells are known (free or
    occupied), so only the outside of the grid is unknown.
    """
    occ = np.asarray(occupied)
    if occ.dtype != bool:
        raise ValueError(f"an occupancy mask must be boolean, got dtype {occ.dtype}")
    return OccupancyGrid(np.where(occ, 100, 0).astype(np.int8), resolution, origin, **options)
