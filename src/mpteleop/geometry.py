"""Point-to-segment geometry shared by the scenario paths and the path metrics.

:func:`nearest_on_segments` is the one implementation of "nearest point of a set of
segments" in the package: :class:`mpteleop.scenarios.Path` (projection with an arc-length
hint, the lap rule) and :mod:`mpteleop.metrics.path` (distances of recorded trajectories)
both call it.

Rules
-----
* Distances are exact point-to-segment distances, ``|p − a − t d|`` with the clamped
  parameter ``t = clip((p − a)·d / d·d, 0, 1)`` (not the expanded quadratic, which loses
  ~1e-10 m to cancellation near the segment).
* A zero-length segment — shorter than floating-point rounding at the coordinates' scale,
  or subnormal — is a point: ``t = 0``. No NaN appears for finite input.
* Ties (several segments equally near) go to the lowest segment index.

:func:`nearest_in_window` is the one-point case over a run of consecutive segments (the
hinted projection of a vehicle every control tick), compiled: the same arithmetic per
segment as :func:`nearest_on_segments`, without its array set-up, which dominated the
cost of a single point.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Bound on the (points × segments) block evaluated at once, to bound memory (~50 MB).
_BLOCK = 1 << 18


def degenerate_segments(starts: np.ndarray, deltas: np.ndarray) -> np.ndarray:
    """Boolean (M,): segments too short to have a direction (treated as points)."""
    dd = np.einsum("md,md->m", deltas, deltas)
    scale = float(np.max(np.abs(starts))) if starts.size else 0.0
    scale = max(scale, float(np.max(np.abs(starts + deltas))) if starts.size else 0.0)
    return ~(dd > max((np.finfo(float).eps * scale) ** 2, np.finfo(float).tiny))


def nearest_on_segments(
    points: np.ndarray,
    starts: np.ndarray,
    deltas: np.ndarray,
    mask: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest segment of each point and where on it.

    Parameters
    ----------
    points : ndarray of shape (T, D)
        Query points (finite).
    starts : ndarray of shape (M, D)
        Segment starts ``a_j``, M ≥ 1.
    deltas : ndarray of shape (M, D)
        Segment vectors ``d_j`` (segment j runs from ``a_j`` to ``a_j + d_j``).
    mask : ndarray of bool of shape (T, M), optional
        Segments each point may use (each row must allow at least one).

    Returns
    -------
    segment : ndarray of int of shape (T,)
        Index of the nearest allowed segment (lowest index on ties).
    fraction : ndarray of shape (T,)
        Clamped parameter t in [0, 1] on it (0 on a zero-length segment).
    distance : ndarray of shape (T,)
        Euclidean distance to the nearest point, ≥ 0.
    """
    dd = np.einsum("md,md->m", deltas, deltas)
    proper = ~degenerate_segments(starts, deltas)
    n, m = points.shape[0], starts.shape[0]
    seg = np.empty(n, dtype=np.intp)
    frac = np.empty(n)
    dist = np.empty(n)
    chunk = max(1, _BLOCK // max(m, 1))
    for i in range(0, n, chunk):
        w = points[i : i + chunk, None, :] - starts[None, :, :]  # (c, M, D)
        dot = np.einsum("cmd,md->cm", w, deltas)
        t = np.clip(np.divide(dot, dd, out=np.zeros_like(dot), where=proper), 0.0, 1.0)
        r = w - t[:, :, None] * deltas[None, :, :]
        d2 = np.einsum("cmd,cmd->cm", r, r)
        if mask is not None:
            d2 = np.where(mask[i : i + chunk], d2, np.inf)
        j = np.argmin(d2, axis=1)
        rows = np.arange(j.shape[0])
        seg[i : i + chunk] = j
        frac[i : i + chunk] = t[rows, j]
        dist[i : i + chunk] = np.sqrt(d2[rows, j])
    return seg, frac, dist


def segment_lengths_squared(deltas: np.ndarray) -> np.ndarray:
    """``d_j · d_j`` (M,) for segment vectors (M, D), as :func:`nearest_on_segments` sums it."""
    return np.einsum("md,md->m", deltas, deltas)


@njit(cache=True)
def nearest_in_window(point, starts, deltas, dd, first, count):
    """Nearest of the segments ``first, first + 1, …, first + count − 1`` (modulo M).

    ``point`` (3,), ``starts`` and ``deltas`` (M, 3), ``dd`` (M,) from
    :func:`segment_lengths_squared` (> 0: no zero-length segment). Returns (segment index,
    clamped fraction t in [0, 1], distance); ties go to the first segment of the run. The
    products are summed in the order NumPy's ``einsum`` uses for these shapes (x, z, y), so
    the result equals :func:`nearest_on_segments` on the same segments (tested). Returns
    index −1 if every distance is NaN (non-finite point).
    """
    m_count = starts.shape[0]
    best_j = -1
    best_t = 0.0
    best_d2 = math.inf
    for i in range(count):
        j = (first + i) % m_count
        w0 = point[0] - starts[j, 0]
        w1 = point[1] - starts[j, 1]
        w2 = point[2] - starts[j, 2]
        d0 = deltas[j, 0]
        d1 = deltas[j, 1]
        d2 = deltas[j, 2]
        t = ((w0 * d0 + w2 * d2) + w1 * d1) / dd[j]
        t = min(max(t, 0.0), 1.0)
        r0 = w0 - t * d0
        r1 = w1 - t * d1
        r2 = w2 - t * d2
        dist2 = (r0 * r0 + r2 * r2) + r1 * r1
        if dist2 < best_d2:
            best_j = j
            best_t = t
            best_d2 = dist2
    return best_j, best_t, math.sqrt(best_d2)


@njit(cache=True)
def points_on_polyline(starts, deltas, seg_len, arclength, closed, length, s, out):
    """Points (n, 3) into ``out`` at arc lengths ``s`` (n,) of a polyline of length > 0.

    ``starts``/``deltas`` (M, 3) the segments, ``seg_len`` (M,) their lengths (> 0),
    ``arclength`` (M + 1,) at the vertices. ``s`` is wrapped (modulo ``length``) on a closed
    polyline and clamped to [0, length] on an open one; a NaN arc length gives NaN.
    """
    m = starts.shape[0]
    for i in range(s.shape[0]):
        si = s[i]
        if closed:
            si = si % length
        elif si < 0.0:
            si = 0.0
        elif si > length:
            si = length
        if si != si:  # NaN (also an infinite arc length on a closed path)
            for c in range(3):
                out[i, c] = math.nan
            continue
        # the last vertex with arclength ≤ s starts the segment
        j = min(max(np.searchsorted(arclength, si, side="right") - 1, 0), m - 1)
        f = (si - arclength[j]) / seg_len[j]
        f = min(max(f, 0.0), 1.0)
        for c in range(3):
            out[i, c] = starts[j, c] + f * deltas[j, c]
