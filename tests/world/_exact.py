"""Brute-force distances for the world tests."""

from __future__ import annotations

import numpy as np

from mpteleop.world import OccupancyGrid


def exact_distance(grid: OccupancyGrid, points: np.ndarray) -> np.ndarray:
    """Brute force: distance of world points (P, 2) to every blocked square (and, with
    unknown blocked, to the outside of the grid)."""
    q = grid.to_grid(points)
    r = grid.resolution
    rows, cols = np.nonzero(grid.blocked)
    lo_x, lo_y = cols * r, rows * r
    dx = np.maximum(np.maximum(lo_x[None] - q[:, :1], q[:, :1] - (lo_x[None] + r)), 0.0)
    dy = np.maximum(np.maximum(lo_y[None] - q[:, 1:], q[:, 1:] - (lo_y[None] + r)), 0.0)
    d = np.hypot(dx, dy).min(axis=1) if rows.size else np.full(len(q), np.inf)
    if grid.unknown_is_occupied:
        w, h = grid.size_m
        inside = (q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)
        to_edge = np.minimum.reduce([q[:, 0], w - q[:, 0], q[:, 1], h - q[:, 1]])
        d = np.where(inside, np.minimum(d, to_edge), 0.0)
    return d
