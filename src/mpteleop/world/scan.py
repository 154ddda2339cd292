"""Laser scans as points, and a local occupancy grid around the sensor built from them.

Readings follow ``sensor_msgs/LaserScan``: reading ``i`` is a range along the angle
``angle_min + i·angle_increment`` (rad, counter-clockwise from the sensor's x axis). A
reading is kept when it is finite and in ``[range_min, range_max]``; NaN (no valid
measurement), −inf (too close to measure), +inf (no return within range) and other
out-of-range values give no point. A +inf reading still says the ray is clear up to
``range_max``: :func:`scan_rays` returns those rays' end points separately, and
:func:`grid_from_points` marks them free.
"""

from __future__ import annotations

import math

import numpy as np

from mpteleop.validators import real_array, real_scalar
from mpteleop.world.grid import MAX_CELLS, UNKNOWN, OccupancyGrid

__all__ = ["grid_from_points", "scan_points", "scan_rays"]

#: Ray samples handled at once by :func:`grid_from_points` (bounds its memory).
RAY_BATCH = 1 << 18


def scan_rays(
    ranges, angle_min: float, angle_increment: float, range_min: float, range_max: float
) -> tuple[np.ndarray, np.ndarray]:
    """The hits (N, 2) and the clear-ray ends (M, 2) of a scan, sensor frame, m.

    Hits are the kept readings (see the module docstring); clear-ray ends are the points
    at ``range_max`` along the +inf readings (nothing within range: free to there).

    Raises ValueError for ranges that are not a 1-D array of real numbers, a non-finite
    angle or range bound, ``angle_increment`` 0, ``range_min`` < 0 or ``range_max`` not
    above ``range_min``.
    """
    r = real_array("ranges", ranges)
    if r.ndim != 1:
        raise ValueError(f"ranges must be a 1-D array, got shape {r.shape}")
    a0 = real_scalar("angle_min", angle_min)
    da = real_scalar("angle_increment", angle_increment)
    if da == 0.0:
        raise ValueError("angle_increment must be non-zero, got 0")
    lo = real_scalar("range_min", range_min)
    hi = real_scalar("range_max", range_max)
    if lo < 0.0 or not hi > lo:
        raise ValueError(f"need 0 <= range_min < range_max, got {lo!r} and {hi!r}")
    angles = a0 + da * np.arange(r.size)
    with np.errstate(invalid="ignore"):
        kept = np.isfinite(r) & (r >= lo) & (r <= hi)
    clear = r == np.inf
    hits = r[kept, None] * np.stack((np.cos(angles[kept]), np.sin(angles[kept])), axis=-1)
    ends = hi * np.stack((np.cos(angles[clear]), np.sin(angles[clear])), axis=-1)
    return hits.reshape(-1, 2), ends.reshape(-1, 2)


def scan_points(
    ranges, angle_min: float, angle_increment: float, range_min: float, range_max: float
) -> np.ndarray:
    """The points (N, 2) of a scan's kept readings, sensor frame, m (see :func:`scan_rays`)."""
    return scan_rays(ranges, angle_min, angle_increment, range_min, range_max)[0]


def _points(name: str, value) -> np.ndarray:
    p = real_array(name, value)
    if p.size == 0:
        return p.reshape(0, 2)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite ({int(np.sum(~np.isfinite(p)))} values are not)")
    return p


def grid_from_points(
    points,
    resolution: float,
    half_width: float,
    frame: str,
    stamp: float,
    *,
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    free_rays: bool = True,
    clear=None,
    **options,
) -> OccupancyGrid:
    """A local :class:`OccupancyGrid` centred on the sensor, from its points.

    Parameters
    ----------
    points : array (N, 2)
        Hits in the sensor frame, m: their cells are occupied (100).
    resolution : float
        Cell size, m.
    half_width : float
        Half the grid's side, m: the grid has ``2·ceil(half_width/resolution)`` cells a
        side, aligned with the sensor, its centre (a cell corner) at the sensor.
    frame : str
        The frame ``pose`` is given in (the grid's frame).
    stamp : float
        Time of the scan, s.
    pose : tuple (x, y, yaw)
        The sensor's pose in ``frame``, m and rad.
    free_rays : bool, default=True
        Mark free (0) the cells along each ray from the sensor to its hit (the hit's cell
        excluded) and along each ``clear`` ray to its end (included). Rays are sampled at
        steps of at most ``resolution / 2``: a cell a ray only grazes may stay unknown.
    clear : array (M, 2), optional
        Ends of rays with no return within range, sensor frame, m (:func:`scan_rays`).
    **options
        ``occupied_threshold``, ``unknown_is_occupied`` of :class:`OccupancyGrid`.

    Occupied wins over free; every other cell is unknown (−1). With no points and no
    clear rays the grid is all unknown: with ``unknown_is_occupied`` (the default)
    everything is blocked and the robot stops.
    """
    hits = _points("points", points)
    ends = _points("clear", [] if clear is None else clear)
    res = real_scalar("resolution", resolution)
    half = real_scalar("half_width", half_width)
    if not res > 0 or not half > 0:
        raise ValueError(f"resolution and half_width must be > 0 m, got {res!r} and {half!r}")
    x, y, yaw = (real_scalar("pose", v) for v in _pose(pose))
    k = max(1, math.ceil(half / res - 1e-9))
    n = 2 * k
    if n * n > MAX_CELLS:
        raise ValueError(
            f"a local grid of half_width {half!r} m at resolution {res!r} m has {n} x {n} "
            f"cells, more than the {MAX_CELLS:,} accepted"
        )
    values = np.full((n, n), UNKNOWN, dtype=np.int8)
    centre = k * res  # the sensor, in grid coordinates (both axes)
    if free_rays:
        _trace(values, hits, res, centre, include_end=False)
        _trace(values, ends, res, centre, include_end=True)
    rows, cols = _cells(hits + centre, res, n)
    values[rows, cols] = 100
    c, s = math.cos(yaw), math.sin(yaw)
    origin = (x - centre * (c - s), y - centre * (s + c), yaw)
    return OccupancyGrid(values, res, origin, frame, stamp=stamp, **options)


def _pose(pose) -> np.ndarray:
    p = real_array("pose", pose)
    if p.shape != (3,):
        raise ValueError(f"pose must be (x, y, yaw), got shape {p.shape}")
    return p


def _cells(q: np.ndarray, res: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the grid points ``q`` (..., 2) that fall inside."""
    col = np.floor(q[..., 0] / res)
    row = np.floor(q[..., 1] / res)
    inside = (col >= 0) & (col < n) & (row >= 0) & (row < n)
    return row[inside].astype(np.intp), col[inside].astype(np.intp)


def _trace(
    values: np.ndarray, ends: np.ndarray, res: float, centre: float, *, include_end: bool
) -> None:
    """Mark free the cells along the rays from the sensor to ``ends`` (R, 2), in place."""
    if len(ends) == 0:
        return
    length = np.hypot(ends[:, 0], ends[:, 1])
    extent = np.maximum(np.abs(ends[:, 0]), np.abs(ends[:, 1]))
    # distance at which each ray leaves the grid (the sensor sits at its centre)
    exit_ = centre * length / np.where(extent > 0, extent, 1.0)
    reach = np.minimum(length, exit_)
    step = 0.5 * res
    if include_end:  # samples 0, step, 2·step, … and the end itself
        count = np.floor(reach / step).astype(np.int64) + 2
    else:  # samples strictly before the hit
        count = np.ceil(reach / step).astype(np.int64)
    unit = ends / np.where(length > 0, length, 1.0)[:, None]
    n = values.shape[0]
    start = 0
    cumulative = np.cumsum(count)
    while start < len(ends):
        done = cumulative[start - 1] if start else 0
        stop = max(int(np.searchsorted(cumulative, done + RAY_BATCH, side="right")), start + 1)
        ray = np.repeat(np.arange(start, stop), count[start:stop])
        first = np.repeat(cumulative[start:stop] - count[start:stop], count[start:stop])
        t = (np.arange(done, done + ray.size) - first) * step
        if include_end:
            t = np.minimum(t, reach[ray])
        rows, cols = _cells(unit[ray] * t[:, None] + centre, res, n)
        values[rows, cols] = 0
        start = stop
