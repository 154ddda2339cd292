"""The clearance patch of the observation: the map around the vehicle, in its body frame.

``N × N`` points on a square of side ``size`` m in the body frame (x forward, y left),
biased ahead: x from ``−size/4`` to ``3·size/4``, y from ``−size/2`` to ``size/2``, the
points at the centres of the square's ``N × N`` equal cells. ``patch[i, j]`` is the map's
clearance (:meth:`~mpteleop.world.OccupancyGrid.clearance`, a lower bound on the distance
to the nearest blocked cell, m) at ``(x_i, y_j)``; both grow with the index. The default
N = 16 over 4 m gives one point every 0.25 m, from 1 m behind to 3 m ahead.
"""

from __future__ import annotations

import math

import numpy as np

from mpteleop.world.grid import OccupancyGrid

__all__ = ["PATCH_POINTS", "PATCH_SIZE", "clearance_patch", "patch_points"]

#: Default points N along each side of the patch.
PATCH_POINTS = 16
#: Default side of the patch, m.
PATCH_SIZE = 4.0


def patch_points(n: int = PATCH_POINTS, size: float = PATCH_SIZE) -> np.ndarray:
    """Body-frame points (N, N, 2) of the patch, m (``[i, j]`` at ``(x_i, y_j)``)."""
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f"patch points must be a positive integer, got {n!r}")
    if not (math.isfinite(size) and size > 0):
        raise ValueError(f"patch size must be > 0 m, got {size!r}")
    centres = (np.arange(int(n)) + 0.5) * (size / n)
    x = centres - size / 4.0
    y = centres - size / 2.0
    gx, gy = np.meshgrid(x, y, indexing="ij")
    return np.stack((gx, gy), axis=-1)


def clearance_patch(
    grid: OccupancyGrid, position: np.ndarray, yaw: float, points: np.ndarray
) -> np.ndarray:
    """The map's clearance (N, N) m at body-frame ``points`` (N, N, 2) of a vehicle.

    ``position`` (2+,) m and ``yaw`` rad place the body frame in the world.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = points[..., 0], points[..., 1]
    world = np.stack((position[0] + c * bx - s * by, position[1] + s * bx + c * by), axis=-1)
    return np.asarray(grid.clearance(world), dtype=float)
