"""Metrics of a trial among obstacles: collisions, clearance, stops, halts.

Collisions are counted against the world's true shapes (not the grid the assistance
sees), at the positions observed at every input tick: a tick is *in contact* when the
footprint disc of radius ``r`` overlaps a shape (distance to the nearest shape < r); a
*collision* is the start of a run of contact ticks.

A *stop* is the assistance switching to its stop command; a *halt* is the robot coming to
rest. The two differ: a stop the assistance lifts a tick later barely slows the robot
(the blend to rest takes longer than a tick), and a baseline that only scales the
operator's speed brings the robot to rest without a stop command.
"""

from __future__ import annotations

import math

import numpy as np

from mpteleop.world.shapes import ShapeWorld

__all__ = ["REST_FRACTION", "collision_metrics", "rest_metrics", "stop_metrics"]

#: The robot is at rest below this fraction of its cruise speed (planar speed).
REST_FRACTION = 0.1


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


def rest_metrics(positions: np.ndarray, tick: float, cruise_speed: float) -> dict[str, float]:
    """Halts of positions (T, 3) m observed every ``tick`` s, and the time at rest.

    The planar speed of each tick is the distance from the previous tick's position over
    ``tick``; the robot is at rest below :data:`REST_FRACTION` × ``cruise_speed`` (m/s).
    Ticks before it first moves faster than that (the start) do not count. Returns
    ``halts`` (starts of runs of ticks at rest) and ``rest_time_s``.
    """
    p = np.asarray(positions, dtype=float)
    if p.ndim != 2 or p.shape[0] < 2:
        return {"halts": 0, "rest_time_s": 0.0}
    speed = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1) / tick
    rest = ~(speed >= REST_FRACTION * cruise_speed)  # a NaN position counts as at rest
    moving = np.flatnonzero(~rest)
    if moving.size == 0:
        return {"halts": 0, "rest_time_s": 0.0}
    rest = rest[moving[0] :]
    halts = int(np.sum(rest[1:] & ~rest[:-1]))
    return {"halts": halts, "rest_time_s": float(rest.sum() * tick)}
