"""Metrics of a trial among obstacles: collisions, clearance, stops.

Collisions are counted against the world's true shapes (not the grid the assistance
sees), at the positions observed at every input tick: a tick is *in contact* when the
footprint disc of radius ``r`` overlaps a shape (distance to the nearest shape < r); a
*collision* is the start of a run of contact ticks.
"""

from __future__ import annotations

import math

import numpy as np

from mpteleop.world.shapes import ShapeWorld

__all__ = ["collision_metrics", "stop_metrics"]


def collision_metrics(
    positions: np.ndarray, tick: float, world: ShapeWorld, radius: float
) -> dict[str, float]:
    """Collisions, contact time and clearance of positions (T, 3) m observed every ``tick`` s.

    Returns ``collisions`` (count), ``contact_time_s``, ``min_clearance_m`` (smallest
    distance between the footprint and a shape; negative: overlap depth) and
    ``mean_clearance_m``.
    """
    p = np.asarray(positions, dtype=float)
    if p.ndim != 2 or p.shape[0] == 0:
        nan = math.nan
        return {
            "collisions": 0,
            "contact_time_s": 0.0,
            "min_clearance_m": nan,
            "mean_clearance_m": nan,
        }
    gap = world.distance(p) - radius
    contact = gap < 0.0
    starts = int(contact[0]) + int(np.sum(contact[1:] & ~contact[:-1]))
    return {
        "collisions": starts,
        "contact_time_s": float(contact.sum() * tick),
        "min_clearance_m": float(gap.min()),
        "mean_clearance_m": float(gap.mean()),
    }


def stop_metrics(index: np.ndarray, stale: np.ndarray, switched: np.ndarray, tick: float):
    """Stops the assistance commanded (not those of stale input) and the time stopped.

    ``index`` (T,) executed library index per tick (−1: the stop command), ``stale`` and
    ``switched`` (T,) the loop's flags. Returns ``stops`` (count) and ``stopped_time_s``.
    """
    index = np.asarray(index)
    stale = np.asarray(stale, dtype=bool)
    switched = np.asarray(switched, dtype=bool)
    at_stop = index == -1
    stops = int(np.sum(at_stop & switched & ~stale))
    return {"stops": stops, "stopped_time_s": float(np.sum(at_stop) * tick)}
