"""Distance to a reference path, arc-length progress and lap time.

A path is a polyline of P vertices, shape (P, D) (D = 3 for world positions, m; any D ≥ 1
works). Distances are exact point-to-segment distances from
:func:`mpteleop.geometry.nearest_on_segments` (the same code as the scenario paths'):
zero-length segments (repeated vertices) are handled as points, and a single-vertex path is
a point, so no NaN appears.

Projection and ties
-------------------
A point is projected onto the nearest point of the polyline. When several segments are
equally near (a vertex shared by two segments, or a track that comes back close to itself)
the lowest segment index wins. Near a self-crossing (e.g. a lemniscate) the nearest point
may jump between branches; progress along such paths is only meaningful away from the
crossing.

Closed paths and laps
---------------------
With ``closed=True`` the closing segment from the last vertex back to the first is added
(unless the last vertex already equals the first). Arc length ``s`` of a projection lies in
``[0, L)``; :func:`lap_progress` unwraps it across the seam (a jump of more than L/2 between
consecutive samples counts as crossing the seam, so samples must be dense enough that the
robot moves less than L/2 between them) and measures progress from the trajectory's first
sample. One lap is complete when ``|progress|`` first reaches L (either direction of travel);
the time is interpolated linearly between the two samples around the crossing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpteleop.geometry import nearest_on_segments

__all__ = [
    "LapProgress",
    "PathDistance",
    "PolylineProjection",
    "cumulative_arc_length",
    "distance_to_path",
    "lap_progress",
    "path_distance_stats",
    "polyline_length",
    "project_to_polyline",
]


def _as_points(x: ArrayLike, name: str) -> NDArray[np.float64]:
    """Validate an array of points of shape (N, D), N ≥ 1, finite."""
    a = np.asarray(x, dtype=float)
    if a.ndim != 2 or a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"{name} must have shape (N, D) with N, D >= 1, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a


def _close(path: NDArray[np.float64]) -> NDArray[np.float64]:
    """Append the first vertex unless the path already ends on it."""
    if path.shape[0] > 1 and np.array_equal(path[0], path[-1]):
        return path
    return np.concatenate([path, path[:1]], axis=0)


def cumulative_arc_length(path: ArrayLike, *, closed: bool = False) -> NDArray[np.float64]:
    """Arc length at each vertex of a polyline.

    Parameters
    ----------
    path : array_like of shape (P, D)
        Polyline vertices (e.g. m).
    closed : bool, default=False
        Add the closing segment back to the first vertex (the result then has one more
        entry, the total length, unless the path already ends on its first vertex).

    Returns
    -------
    s : ndarray of shape (P,) or (P + 1,)
        ``s[0] = 0`` and ``s[-1]`` = path length, same unit as ``path``.

    Examples
    --------
    >>> cumulative_arc_length([[0, 0], [3, 4], [3, 5]]).tolist()
    [0.0, 5.0, 6.0]
    """
    p = _as_points(path, "path")
    if closed:
        p = _close(p)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def polyline_length(path: ArrayLike, *, closed: bool = False) -> float:
    """Length of a polyline.

    Parameters
    ----------
    path : array_like of shape (P, D)
        Polyline vertices (e.g. m).
    closed : bool, default=False
        Include the closing segment from the last vertex back to the first.

    Returns
    -------
    length : float
        Same unit as ``path``; 0 for a single vertex.

    Examples
    --------
    >>> polyline_length([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True)
    4.0
    """
    return float(cumulative_arc_length(path, closed=closed)[-1])


@dataclass(frozen=True, eq=False)
class PolylineProjection:
    """Nearest points of a polyline to a set of points.

    Attributes
    ----------
    distance : ndarray of shape (T,)
        Euclidean distance to the nearest point of the polyline (path units, ≥ 0).
    segment : ndarray of int of shape (T,)
        Index j of the nearest segment (vertices j, j + 1).
    fraction : ndarray of shape (T,)
        Position along that segment in [0, 1] (0 on a zero-length segment, including one
        shorter than floating-point rounding at the path's coordinate scale).
    closest : ndarray of shape (T, D)
        The nearest points.
    arc_length : ndarray of shape (T,)
        Arc length of the nearest points from the first vertex.
    """

    distance: NDArray[np.float64]
    segment: NDArray[np.intp]
    fraction: NDArray[np.float64]
    closest: NDArray[np.float64]
    arc_length: NDArray[np.float64]


def project_to_polyline(
    points: ArrayLike, path: ArrayLike, *, closed: bool = False
) -> PolylineProjection:
    """Project points onto the nearest point of a polyline (exact, vectorised).

    Parameters
    ----------
    points : array_like of shape (T, D)
        Query points (e.g. robot positions, m).
    path : array_like of shape (P, D)
        Polyline vertices, P ≥ 1 (a single vertex is a point).
    closed : bool, default=False
        Include the closing segment back to the first vertex.

    Returns
    -------
    PolylineProjection
        Distance, segment index, fraction, nearest point and arc length per point.

    Raises
    ------
    ValueError
        If the shapes are wrong, the dimensions D differ, or a value is NaN/inf.

    Examples
    --------
    >>> pr = project_to_polyline([[0.5, 1.0], [3.0, 0.0]], [[0, 0], [1, 0], [1, 2]])
    >>> pr.distance.tolist(), pr.arc_length.tolist()
    ([0.5, 2.0], [2.0, 1.0])
    """
    q = _as_points(points, "points")
    p = _as_points(path, "path")
    if q.shape[1] != p.shape[1]:
        raise ValueError(f"points have D = {q.shape[1]} but path has D = {p.shape[1]}")
    if closed:
        p = _close(p)
    if p.shape[0] == 1:
        p = np.concatenate([p, p], axis=0)  # one zero-length segment
    a = p[:-1]  # (M, D)
    d = np.diff(p, axis=0)  # (M, D)
    seg_len = np.sqrt(np.einsum("md,md->m", d, d))
    s0 = np.concatenate([[0.0], np.cumsum(seg_len)[:-1]])
    seg, frac, _ = nearest_on_segments(q, a, d)
    closest = a[seg] + frac[:, None] * d[seg]
    dist = np.linalg.norm(q - closest, axis=1)
    return PolylineProjection(
        distance=dist,
        segment=seg,
        fraction=frac,
        closest=closest,
        arc_length=s0[seg] + frac * seg_len[seg],
    )


def distance_to_path(
    points: ArrayLike, path: ArrayLike, *, closed: bool = False
) -> NDArray[np.float64]:
    """Shortest distance from each point to a polyline.

    Parameters
    ----------
    points : array_like of shape (T, D)
        Query points (e.g. positions, m).
    path : array_like of shape (P, D)
        Polyline vertices, P ≥ 1.
    closed : bool, default=False
        Include the closing segment back to the first vertex.

    Returns
    -------
    distance : ndarray of shape (T,)
        Distances (≥ 0), path units.

    Examples
    --------
    >>> distance_to_path([[0, 1, 0], [2, 0, 0]], [[0, 0, 0], [1, 0, 0]]).tolist()
    [1.0, 1.0]
    """
    return project_to_polyline(points, path, closed=closed).distance


@dataclass(frozen=True, eq=False)
class PathDistance:
    """Per-point distance to a path and its summary.

    Attributes
    ----------
    distance : ndarray of shape (T,)
        Distance of each point to the path, path units (e.g. m).
    mean : float
        Mean distance.
    rms : float
        Root-mean-square distance.
    max : float
        Largest distance.
    """

    distance: NDArray[np.float64]
    mean: float
    rms: float
    max: float


def path_distance_stats(
    points: ArrayLike, path: ArrayLike, *, closed: bool = False
) -> PathDistance:
    """Distance of a trajectory to a reference path: per point, mean, RMS and max.

    Parameters
    ----------
    points : array_like of shape (T, D)
        Trajectory points, T ≥ 1 (e.g. positions, m).
    path : array_like of shape (P, D)
        Reference polyline, P ≥ 1.
    closed : bool, default=False
        Include the closing segment back to the first vertex.

    Returns
    -------
    PathDistance
        Per-point distances and their mean, RMS and maximum.

    Examples
    --------
    >>> r = path_distance_stats([[0, 1], [1, 3]], [[0, 0], [1, 0]])
    >>> r.mean, r.max, round(r.rms, 4)
    (2.0, 3.0, 2.2361)
    """
    d = distance_to_path(points, path, closed=closed)
    return PathDistance(
        distance=d, mean=float(d.mean()), rms=float(np.sqrt(np.mean(d * d))), max=float(d.max())
    )


@dataclass(frozen=True, eq=False)
class LapProgress:
    """Progress of a trajectory along a closed path.

    Attributes
    ----------
    time : ndarray of shape (T,)
        Sample times, s.
    arc_length : ndarray of shape (T,)
        Arc length of each projection from the path's first vertex, in [0, L), path units.
    progress : ndarray of shape (T,)
        Unwrapped arc length relative to the first sample (signed; positive along the
        vertex order), path units. ``progress[0] = 0``.
    distance : ndarray of shape (T,)
        Distance of each sample to the path, path units.
    path_length : float
        Closed path length L, path units.
    lap_time : float
        Time (s) at which ``|progress|`` first reaches L, measured from ``time[0]``; NaN if
        the lap is never completed (check :attr:`lap_completed`).
    """

    time: NDArray[np.float64]
    arc_length: NDArray[np.float64]
    progress: NDArray[np.float64]
    distance: NDArray[np.float64]
    path_length: float
    lap_time: float

    @property
    def lap_completed(self) -> bool:
        """Whether one full lap was completed."""
        return bool(np.isfinite(self.lap_time))

    @property
    def fraction(self) -> float:
        """Largest ``|progress|`` reached, in laps (≥ 1 once a lap is completed)."""
        return float(np.max(np.abs(self.progress)) / self.path_length)


def lap_progress(path: ArrayLike, positions: ArrayLike, time: ArrayLike) -> LapProgress:
    """Arc-length progress along a closed path, unwrapped across the seam, and lap time.

    Parameters
    ----------
    path : array_like of shape (P, D)
        Closed reference polyline (the closing segment is added unless the last vertex equals
        the first), path length L > 0.
    positions : array_like of shape (T, D)
        Trajectory, same units as ``path``; consecutive samples must be less than L/2 apart
        along the path.
    time : array_like of shape (T,)
        Non-decreasing sample times, s.

    Returns
    -------
    LapProgress
        Arc length, unwrapped progress, distance, L and the lap time (NaN if never).

    Raises
    ------
    ValueError
        If the shapes disagree, the path has zero length, ``time`` decreases, or a value is
        NaN/inf.

    Examples
    --------
    >>> square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    >>> pos = [[0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5], [0.5, 0]]
    >>> r = lap_progress(square, pos, [0, 1, 2, 3, 4])
    >>> r.progress.tolist(), r.lap_time
    ([0.0, 1.0, 2.0, 3.0, 4.0], 4.0)
    """
    t = np.asarray(time, dtype=float)
    x = _as_points(positions, "positions")
    if t.ndim != 1 or t.shape[0] != x.shape[0]:
        raise ValueError(f"time (T,) and positions (T, D) disagree: {t.shape} vs {x.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError("time must be finite and non-decreasing")
    length = polyline_length(path, closed=True)
    if not length > 0:
        raise ValueError("the path has zero length; a lap is undefined")
    pr = project_to_polyline(x, path, closed=True)
    s = np.mod(pr.arc_length, length)
    unwrapped = np.unwrap(s, period=length)
    prog = unwrapped - unwrapped[0]
    a = np.abs(prog)
    hit = np.flatnonzero(a >= length)
    lap_time = float("nan")
    if hit.size:
        k = int(hit[0])  # k ≥ 1 since prog[0] = 0 < L
        a0, a1 = a[k - 1], a[k]
        f = (length - a0) / (a1 - a0) if a1 > a0 else 1.0
        lap_time = float(t[k - 1] + f * (t[k] - t[k - 1]) - t[0])
    return LapProgress(
        time=t,
        arc_length=s,
        progress=prog,
        distance=pr.distance,
        path_length=length,
        lap_time=lap_time,
    )
