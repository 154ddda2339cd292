"""Polyline paths with an arc-length parameterisation and exact closest-point projection.

A :class:`Path` is the geometric object behind every track and operator plan: built once
from a polyline of shape (P, 3) in metres, immutable afterwards. Arc length ``s`` (m) is
measured from the first vertex along the polyline.

Conventions
-----------
- **Closed paths** wrap: any ``s`` is taken modulo :attr:`Path.length`, so
  ``point_at(length + 1.0) == point_at(1.0)``. The closing segment (last vertex → first) is
  added automatically unless the polyline already ends where it starts.
- **Open paths** clamp ``s`` to ``[0, length]``.
- **Degenerate input** is legal: consecutive vertices closer than 1e-12 m are merged, a single point
  gives a path of length 0 whose every query returns that point (tangent ``[1, 0, 0]`` by
  convention, distance ``|p − point|``). No query returns NaN for finite input.
- **Tangents** are piecewise constant (the direction of the segment that contains ``s``;
  at a vertex, the segment that starts there).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mpteleop.geometry import (
    nearest_in_window,
    nearest_on_segments,
    points_on_polyline,
    segment_lengths_squared,
)

_DEFAULT_WINDOW = 1.0  # m, half-width of the local search window when a hint is given
_CHUNK = 1_000_000  # max (points × segments) per vectorised block, bounds memory to ~100 MB


_MIN_SEGMENT = 1e-12  # m, shorter segments are merged away


def _dedupe(pts: np.ndarray) -> np.ndarray:
    """Drop vertices closer than _MIN_SEGMENT to the previous kept vertex."""
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if np.all(steps > _MIN_SEGMENT):
        return pts
    keep = [0]
    for i in range(1, len(pts)):
        if np.linalg.norm(pts[i] - pts[keep[-1]]) > _MIN_SEGMENT:
            keep.append(i)
    return pts[keep]


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Path:
    """An immutable polyline path in 3-D with arc-length queries.

    Parameters
    ----------
    points : array_like of shape (P, 3) or (P, 2)
        Polyline vertices, m. 2-D input gets z = 0. Must be finite; P ≥ 1.
    closed : bool, default=False
        Whether the path is a loop (the last vertex connects back to the first).

    Attributes
    ----------
    vertices : ndarray of shape (M, 3)
        Cleaned vertices (duplicates removed); for a closed path the first vertex is
        repeated at the end, so segment ``j`` runs from ``vertices[j]`` to
        ``vertices[j + 1]``.
    arclength : ndarray of shape (M,)
        Arc length at each vertex, m; ``arclength[0] == 0`` and ``arclength[-1] == length``.
    length : float
        Total length, m (0 for a single point).

    Examples
    --------
    >>> p = Path([[0, 0, 0], [3, 0, 0], [3, 4, 0]])
    >>> p.length
    7.0
    >>> p.point_at(5.0).tolist()
    [3.0, 2.0, 0.0]
    >>> s, d = p.project([[1.0, 1.0, 0.0]])
    >>> float(s[0]), float(d[0])
    (1.0, 1.0)
    """

    points: np.ndarray
    closed: bool = False
    vertices: np.ndarray = field(init=False, repr=False)
    arclength: np.ndarray = field(init=False, repr=False)
    length: float = field(init=False)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim == 1 and pts.size in (2, 3):
            pts = pts[None, :]
        if pts.ndim != 2 or pts.shape[1] not in (2, 3) or pts.shape[0] < 1:
            raise ValueError(f"points must have shape (P, 3) or (P, 2), P >= 1, got {pts.shape}")
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        if not np.all(np.isfinite(pts)):
            raise ValueError("points must be finite")
        object.__setattr__(self, "points", _readonly(pts))
        # Drop (near-)duplicate consecutive vertices: zero-length segments carry no geometry.
        v = _dedupe(pts)
        closed = bool(self.closed)
        if closed and len(v) > 1:
            if np.linalg.norm(v[-1] - v[0]) <= _MIN_SEGMENT:
                v = v[:-1]
            if len(v) > 1:
                v = np.vstack([v, v[:1]])
        seg = np.linalg.norm(np.diff(v, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        object.__setattr__(self, "closed", closed)
        object.__setattr__(self, "vertices", _readonly(v))
        object.__setattr__(self, "arclength", _readonly(s))
        object.__setattr__(self, "length", float(s[-1]))
        # Private derived arrays for the projection (segment starts, directions, lengths).
        d = np.diff(v, axis=0)
        object.__setattr__(self, "_a", v[:-1])
        object.__setattr__(self, "_d", d)
        object.__setattr__(self, "_len", seg)
        object.__setattr__(self, "_dd", segment_lengths_squared(d))

    def __repr__(self) -> str:
        kind = "closed" if self.closed else "open"
        return f"Path({kind}, {len(self.vertices)} vertices, length={self.length:.6g} m)"

    # ------------------------------------------------------------------ arc length
    @property
    def n_segments(self) -> int:
        """Number of segments (0 for a single point)."""
        return len(self.vertices) - 1

    def wrap(self, s: np.ndarray | float) -> np.ndarray | float:
        """Map arc length(s) onto ``[0, length]``: modulo for closed paths, clamp for open."""
        s_arr = np.asarray(s, dtype=float)
        if self.length == 0.0:
            out = np.zeros_like(s_arr)
        elif self.closed:
            out = np.mod(s_arr, self.length)
        else:
            out = np.clip(s_arr, 0.0, self.length)
        return float(out) if out.ndim == 0 else out

    def _locate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and fraction along it for wrapped arc lengths ``s``."""
        if self.n_segments == 0:
            return np.zeros(s.shape, dtype=int), np.zeros(s.shape)
        j = np.searchsorted(self.arclength, s, side="right") - 1
        j = np.clip(j, 0, self.n_segments - 1)
        frac = (s - self.arclength[j]) / self._len[j]  # segments are never zero-length
        return j, np.clip(frac, 0.0, 1.0)

    def point_at(self, s: np.ndarray | float) -> np.ndarray:
        """Point(s) at arc length ``s`` (m): shape ``s.shape + (3,)``."""
        s_arr = np.asarray(s, dtype=float)
        if self.n_segments == 0:
            return np.broadcast_to(self.vertices[0], s_arr.shape + (3,)).copy()
        flat = np.ascontiguousarray(s_arr.reshape(-1))
        out = np.empty((flat.shape[0], 3))
        points_on_polyline(
            self._a, self._d, self._len, self.arclength, self.closed, self.length, flat, out
        )
        return out.reshape(s_arr.shape + (3,))

    def tangent_at(self, s: np.ndarray | float) -> np.ndarray:
        """Unit tangent(s) at arc length ``s``: shape ``s.shape + (3,)``."""
        s_w = np.asarray(self.wrap(s), dtype=float)
        if self.n_segments == 0:
            return np.broadcast_to(np.array([1.0, 0.0, 0.0]), s_w.shape + (3,)).copy()
        j, _ = self._locate(s_w)
        return self._d[j] / self._len[j][..., None]

    def yaw_at(self, s: np.ndarray | float) -> np.ndarray | float:
        """Heading of the tangent in the x–y plane, rad in (−π, π]."""
        tan = self.tangent_at(s)
        yaw = np.arctan2(tan[..., 1], tan[..., 0])
        return float(yaw) if np.ndim(yaw) == 0 else yaw

    def lookahead(self, s: np.ndarray | float, distance: float) -> np.ndarray:
        """Point ``distance`` m further along the path from ``s`` (wraps or clamps)."""
        return self.point_at(np.asarray(s, dtype=float) + distance)

    def segment(self, s0: float, s1: float, n: int) -> np.ndarray:
        """``n`` points (n, 3) equally spaced in arc length from ``s0`` to ``s1``.

        ``s0``/``s1`` are unwrapped: on a closed path ``segment(L - 1, L + 1, n)`` walks
        forward across the seam; ``s1 < s0`` walks backwards. On an open path the ends are
        clamped, so points pile up at an end rather than leaving the path.
        """
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        return self.point_at(np.linspace(float(s0), float(s1), int(n)))

    def resample(self, ds: float) -> Path:
        """A new path with vertices equally spaced in arc length, spacing ≤ ``ds`` m.

        The number of segments is ``ceil(length / ds)``; vertices lie on the original
        polyline (chords of curved stretches get slightly shorter).
        """
        if not (np.isfinite(ds) and ds > 0):
            raise ValueError(f"ds must be a positive finite number, got {ds}")
        if self.length == 0.0:
            return Path(self.vertices[:1], closed=self.closed)
        n = max(int(np.ceil(self.length / ds - 1e-9)), 1)
        if self.closed:
            s = np.arange(n) * (self.length / n)
        else:
            s = np.linspace(0.0, self.length, n + 1)
        return Path(self.point_at(s), closed=self.closed)

    # ------------------------------------------------------------------ projection
    def _window_mask(self, hint: np.ndarray, window: float) -> np.ndarray:
        """(T, n_segments) bool: segment overlaps [hint − window, hint + window]."""
        a = self.arclength[:-1][None, :]
        b = self.arclength[1:][None, :]
        h = hint[:, None]
        if self.closed:
            L = self.length
            if window >= 0.5 * L:
                return np.ones((len(hint), self.n_segments), dtype=bool)
            rel_a = np.mod(a - h, L)  # how far ahead the segment starts, [0, L)
            inside = (rel_a + (b - a) >= L) | (rel_a == 0.0)
            dist = np.minimum(rel_a, L - (rel_a + (b - a)))
            return inside | (dist <= window)
        return (np.maximum(np.maximum(a - h, h - b), 0.0)) <= window

    def project(
        self,
        points: np.ndarray,
        s_hint: np.ndarray | float | None = None,
        window: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Closest points on the path: exact point-to-segment distance, vectorised.

        Parameters
        ----------
        points : array_like of shape (T, 3) or (3,)
            Query points, m.
        s_hint : float or array_like of shape (T,), optional
            Expected arc length of each point (m, unwrapped allowed). When given, only
            segments within ``window`` of the hint (along the path) are searched, so a
            point near a self-crossing stays on the stretch it is travelling.
        window : float, optional
            Half-width of the search window along the path, m; default 1.0 when a hint
            is given. Ignored without a hint (global search).

        Returns
        -------
        s : ndarray of shape (T,)
            Arc length of the closest point, in ``[0, length]`` (ties: lowest segment).
        distance : ndarray of shape (T,)
            Euclidean distance to it, m (≥ 0, never NaN for finite input).
        """
        p = np.asarray(points, dtype=float)
        single = p.ndim == 1
        p = np.atleast_2d(p)
        if p.shape[-1] == 2:
            p = np.column_stack([p, np.zeros(len(p))])
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"points must have shape (T, 3), got {np.shape(points)}")
        T = len(p)
        if self.n_segments == 0:
            s = np.zeros(T)
            d = np.linalg.norm(p - self.vertices[0], axis=1)
            return (s[:1], d[:1]) if single else (s, d)
        if s_hint is not None:
            w = _DEFAULT_WINDOW if window is None else float(window)
            if not w >= 0:
                raise ValueError(f"window must be >= 0, got {window}")
            hint = np.broadcast_to(np.asarray(s_hint, dtype=float), (T,))
            if self.closed:
                hint = np.mod(hint, self.length)
            else:
                hint = np.clip(hint, 0.0, self.length)
        else:
            hint = None
        if hint is not None and T == 1:
            return self._project_local(p[0], float(hint[0]), w)
        s_out = np.empty(T)
        d_out = np.empty(T)
        step = max(1, _CHUNK // max(self.n_segments, 1))
        for i0 in range(0, T, step):
            sl = slice(i0, min(T, i0 + step))
            mask = None if hint is None else self._window_mask(hint[sl], w)
            s_out[sl], d_out[sl] = self._project_block(p[sl], mask)
        return (s_out, d_out)

    def _project_local(self, p: np.ndarray, hint: float, w: float) -> tuple[np.ndarray, np.ndarray]:
        """Fast path for one point with a hint: only the segments of the window."""
        L, M = self.length, self.n_segments
        if self.closed and w >= 0.5 * L:
            first, last = 0, M - 1
        elif self.closed:
            lo = hint - w
            hi = hint + w
            # unwrapped index range, then modulo: segments overlapping [lo, hi]
            k_lo = int(np.floor(lo / L))
            first = int(np.searchsorted(self.arclength, lo - k_lo * L, side="right")) - 1 + k_lo * M
            k_hi = int(np.floor(hi / L))
            last = int(np.searchsorted(self.arclength, hi - k_hi * L, side="left")) - 1 + k_hi * M
        else:
            # a hint at the very end (hint − w = length) still searches the last segment
            first = min(
                max(int(np.searchsorted(self.arclength, hint - w, side="right")) - 1, 0), M - 1
            )
            last = min(
                max(int(np.searchsorted(self.arclength, hint + w, side="left")) - 1, 0), M - 1
            )
        # a window of zero width at a vertex touches the segments on both sides of it
        # (last = first − 1), as in the batched search
        first, count = min(first, last), abs(last - first) + 1
        j, frac, dist = nearest_in_window(p, self._a, self._d, self._dd, first % M, count)
        if j < 0:  # a non-finite point: the vectorised search gives the NaN answer
            idx = np.mod(np.arange(first, first + count), M)
            seg, fr, d = nearest_on_segments(p[None, :], self._a[idx], self._d[idx])
            j, frac, dist = int(idx[seg[0]]), float(fr[0]), float(d[0])
        s = min(self.arclength[j] + frac * self._len[j], L)
        return np.array([s]), np.array([dist])

    def _project_block(
        self, p: np.ndarray, mask: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        j, tj, dist = nearest_on_segments(p, self._a, self._d, mask)
        s = self.arclength[j] + tj * self._len[j]
        return np.minimum(s, self.length), dist

    def track(
        self,
        points: np.ndarray,
        s0: float | None = None,
        window: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sequential projection of a trajectory, each point searched near the previous.

        This is the lap-long projection: the first point is projected globally (or near
        ``s0`` if given), every following point within ``window`` (default 1.0 m) of the
        previous result. Consecutive points should be closer than ``window`` along the path.

        Returns
        -------
        progress : ndarray of shape (T,)
            Unwrapped arc length, m: on closed paths it keeps growing past ``length``
            (``progress[-1] - progress[0]`` is the distance travelled along the path, laps
            included; negative when driving backwards).
        distance : ndarray of shape (T,)
            Distance to the path, m.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        T = len(p)
        prog = np.empty(T)
        dist = np.empty(T)
        if T == 0:
            return prog, dist
        s_prev, d0 = self.project(p[:1], s_hint=s0, window=window)
        prog[0] = s_prev[0] if s0 is None or not self.closed else self.unwrap(s_prev[0], s0)
        dist[0] = d0[0]
        for i in range(1, T):
            s_i, d_i = self.project(p[i : i + 1], s_hint=prog[i - 1], window=window)
            prog[i] = self.unwrap(s_i[0], prog[i - 1]) if self.closed else s_i[0]
            dist[i] = d_i[0]
        return prog, dist

    def unwrap(self, s: float, ref: float) -> float:
        """On a closed path, the representative of ``s`` (mod length) closest to ``ref``.

        Used to turn wrapped projections into continuous progress; open paths return ``s``.
        """
        if not self.closed:
            return float(s)
        L = self.length
        if L == 0.0:
            return 0.0
        return float(ref + (np.mod(s - ref + 0.5 * L, L) - 0.5 * L))
