"""The ground truth of a simulated world: discs and boxes in the plane.

A simulated robot collides with the shapes themselves; the assistance sees only the
occupancy grid rasterised from them (:meth:`ShapeWorld.rasterise`), as a real robot sees
a map. Rasterisation is conservative: a cell is occupied whenever it meets a shape, so a
clearance on the grid is a clearance from the shapes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpteleop.world.grid import MAX_CELLS, OccupancyGrid, grid_from_array

__all__ = ["Box", "Disc", "ShapeWorld"]


@dataclass(frozen=True)
class Disc:
    """A disc (a tree, a pillar): centre (x, y) m and radius m."""

    x: float
    y: float
    radius: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.x) and math.isfinite(self.y)):
            raise ValueError(f"disc centre must be finite, got ({self.x}, {self.y})")
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"disc radius must be > 0 m, got {self.radius}")

    def distance(self, p: np.ndarray) -> np.ndarray:
        """Signed distance (...,) of points (..., 2) m to the disc (negative inside)."""
        return np.hypot(p[..., 0] - self.x, p[..., 1] - self.y) - self.radius


@dataclass(frozen=True)
class Box:
    """An axis-aligned box (a wall, a shelf): ``[x0, x1] × [y0, y1]`` m."""

    x0: float
    y0: float
    x1: float
    y1: float

    def __post_init__(self) -> None:
        vals = (self.x0, self.y0, self.x1, self.y1)
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"box corners must be finite, got {vals}")
        if not (self.x1 > self.x0 and self.y1 > self.y0):
            raise ValueError(f"a box needs x1 > x0 and y1 > y0, got {vals}")

    def distance(self, p: np.ndarray) -> np.ndarray:
        """Signed distance (...,) of points (..., 2) m to the box (negative inside)."""
        cx, cy = 0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1)
        hx, hy = 0.5 * (self.x1 - self.x0), 0.5 * (self.y1 - self.y0)
        qx = np.abs(p[..., 0] - cx) - hx
        qy = np.abs(p[..., 1] - cy) - hy
        outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
        return outside + np.minimum(np.maximum(qx, qy), 0.0)


@dataclass(frozen=True, eq=False)
class ShapeWorld:
    """Shapes inside a rectangular region (the map's extent).

    Parameters
    ----------
    shapes : tuple of Disc or Box
    bounds : tuple (x0, y0, x1, y1)
        The region the map covers, m; outside it is unknown to the assistance.
    """

    shapes: tuple[Disc | Box, ...]
    bounds: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        Box(*self.bounds)  # validates the region
        object.__setattr__(self, "shapes", tuple(self.shapes))

    def distance(self, points) -> np.ndarray:
        """Exact distance (...,) of points (..., 2+) m to the nearest shape (0 inside one)."""
        p = np.asarray(points, dtype=float)[..., :2]
        d = np.full(p.shape[:-1], np.inf)
        for shape in self.shapes:
            d = np.minimum(d, shape.distance(p))
        return np.maximum(d, 0.0)

    def rasterise(self, resolution: float, **options) -> OccupancyGrid:
        """The occupancy grid of the bounds at ``resolution`` m.

        A cell meeting a shape is occupied; ``options`` are :class:`OccupancyGrid` fields.
        """
        x0, y0, x1, y1 = self.bounds
        if not (math.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution must be > 0 m, got {resolution}")
        w = math.ceil((x1 - x0) / resolution - 1e-9)
        h = math.ceil((y1 - y0) / resolution - 1e-9)
        if w * h > MAX_CELLS:
            raise ValueError(f"{w} x {h} cells exceed the {MAX_CELLS:,} cells of a grid")
        xs = x0 + (np.arange(w) + 0.5) * resolution
        ys = y0 + (np.arange(h) + 0.5) * resolution
        occ = np.zeros((h, w), dtype=bool)
        half_diag = resolution / math.sqrt(2.0)
        for shape in self.shapes:
            # only the rows and columns the shape's bounding box reaches
            bx0, by0, bx1, by1 = _bbox(shape)
            c0 = max(int(np.searchsorted(xs, bx0 - half_diag)), 0)
            c1 = min(int(np.searchsorted(xs, bx1 + half_diag, side="right")), w)
            r0 = max(int(np.searchsorted(ys, by0 - half_diag)), 0)
            r1 = min(int(np.searchsorted(ys, by1 + half_diag, side="right")), h)
            if c0 >= c1 or r0 >= r1:
                continue
            cx, cy = np.meshgrid(xs[c0:c1], ys[r0:r1])
            occ[r0:r1, c0:c1] |= shape.distance(np.stack((cx, cy), -1)) <= half_diag
        return grid_from_array(occ, resolution, (x0, y0, 0.0), **options)


def _bbox(shape: Disc | Box) -> tuple[float, float, float, float]:
    if isinstance(shape, Disc):
        r = shape.radius
        return (shape.x - r, shape.y - r, shape.x + r, shape.y + r)
    return (shape.x0, shape.y0, shape.x1, shape.y1)
