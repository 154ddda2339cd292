"""Where the operator is about to steer when no path is known: the free space ahead.

Without a known path (:mod:`mpteleop.intent.preview`), a map still says where the robot
*can* go. From the robot's pose this module traces one path hypothesis through the free
space ahead — the **free-space centreline** that continues the current heading — and gives
the same preview features as a known path: the turn rates towards its points at the
look-ahead distances. The :class:`~mpteleop.intent.preview.PreviewForecaster` then learns,
online and per operator, how this operator's stick answers them, exactly as on a known
track; where the hypothesis explains nothing (open space, an operator heading elsewhere)
the fit leans on the stick.

The trace (:func:`trace_free_space`) is a greedy ascent of the map's clearance field:
from the pose, ``n_steps`` steps of ``step`` m, each in the heading within ±``turn_limit``
of the previous one that maximises ``min(clearance, clearance_cap) − turn_cost · |turn|``
(ties go straight). In open space (clearance ≥ the cap on every heading) it runs straight;
between two obstacles it climbs to the ridge of the clearance field (the medial axis, a
corridor's centreline, the middle of a gap or a doorway) and follows it. It uses only the
occupancy grid the assistance is given, never the operator's plan. A step whose every
heading is blocked ends the trace: the remaining points repeat the last one.
"""

from __future__ import annotations

import numpy as np

from mpteleop.intent._preview_kernels import turn_rates


def trace_free_space(
    clearance,
    position: np.ndarray,
    yaw: float,
    n_steps: int,
    step: float = 0.1,
    turn_limit: float = 0.35,
    headings_per_side: int = 4,
    clearance_cap: float = 1.0,
    turn_cost: float = 0.02,
) -> np.ndarray:
    """The free-space centreline ahead of a pose: points (n_steps + 1, 2), m.

    Parameters
    ----------
    clearance : callable
        ``clearance(points (..., 2)) -> (...)`` distance to the nearest obstacle, m (e.g.
        :meth:`mpteleop.world.OccupancyGrid.clearance`).
    position : ndarray of shape (2,) or (3,)
        Start, m (z ignored).
    yaw : float
        Heading at the start, rad.
    n_steps : int
        Steps of the trace (≥ 1).
    step : float
        Length of a step, m (> 0).
    turn_limit : float
        Largest heading change per step, rad (≥ 0).
    headings_per_side : int
        k: 2k + 1 headings tried per step, evenly spaced over ±``turn_limit`` (straight on
        among them).
    clearance_cap : float
        Clearance beyond which more does not matter, m (> 0).
    turn_cost : float
        Score lost per rad of turn, m of clearance (≥ 0; below ``step``, or the trace
        never turns towards more clearance: a step gains at most ``step · sin(turn)``).

    Point 0 is the start; point i lies i·step m along the trace, until a step finds every
    heading blocked (clearance 0), after which the points repeat the last one reached.
    """
    pos = np.asarray(position, dtype=float).reshape(-1)[:2].copy()
    if not (np.all(np.isfinite(pos)) and np.isfinite(yaw)):
        raise ValueError(f"the pose must be finite, got position {position}, yaw {yaw}")
    n_headings = 2 * int(headings_per_side) + 1
    offsets = np.linspace(-turn_limit, turn_limit, n_headings)
    penalty = turn_cost * np.abs(offsets)
    out = np.empty((n_steps + 1, 2))
    out[0] = pos
    heading = float(yaw)
    for i in range(1, n_steps + 1):
        cand = heading + offsets
        pts = pos + step * np.column_stack((np.cos(cand), np.sin(cand)))
        c = np.asarray(clearance(pts), dtype=float)
        if not np.any(c > 0.0):
            out[i:] = pos
            break
        score = np.minimum(c, clearance_cap) - penalty
        score[c <= 0.0] = -np.inf
        best = int(np.argmax(score))  # ties: the first maximum; straight on is preferred below
        centre = n_headings // 2
        if score[centre] >= score[best]:
            best = centre
        heading = float(cand[best])
        pos = pts[best]
        out[i] = pos
    return out


class FreeSpacePreview:
    """Preview features from the free-space centreline of a map (see the module docstring).

    Parameters
    ----------
    world : object
        Holds the current map as ``world.grid`` (an :class:`~mpteleop.world.OccupancyGrid`
        or None), e.g. a :class:`~mpteleop.world.Pruner`, so that a map update is seen at
        the next reading.
    lookaheads : sequence of float
        Distances along the trace, m (> 0); the trace is as long as the largest.
    config : FreeSpaceConfig
        The trace's settings (``step``, ``turn_limit``, ``headings_per_side``,
        ``clearance_cap``, ``turn_cost``).
    """

    def __init__(self, world, lookaheads, config) -> None:
        self.world = world
        self.config = config
        self.lookaheads = np.ascontiguousarray(lookaheads, dtype=float)
        step = float(config.step)
        self._index = np.maximum(np.rint(self.lookaheads / step).astype(int), 1)
        self.n_steps = int(self._index.max())

    def trace(self, position: np.ndarray, yaw: float) -> np.ndarray | None:
        """The centreline (n_steps + 1, 2) from the pose, m; None without a map."""
        grid = getattr(self.world, "grid", None)
        if grid is None:
            return None
        c = self.config
        return trace_free_space(
            grid.clearance,
            position,
            yaw,
            self.n_steps,
            c.step,
            c.turn_limit,
            c.headings_per_side,
            c.clearance_cap,
            c.turn_cost,
        )

    def features(
        self, position: np.ndarray, yaw: float, speed: float, omega_max: float
    ) -> np.ndarray | None:
        """Turn rates (len(lookaheads),) towards the trace's points, stick units; or None.

        As :func:`~mpteleop.intent.preview.preview_features` with the trace as the path:
        ``2 |v| sin α / d`` to the point L along the trace (d floored at L/2), ÷
        ``omega_max``. None without a map or for a non-finite pose.
        """
        pos = np.asarray(position, dtype=float).reshape(-1)
        if not (np.all(np.isfinite(pos)) and np.isfinite(yaw) and np.isfinite(speed)):
            return None
        line = self.trace(pos, yaw)
        if line is None:
            return None
        z = pos[2] if pos.shape[0] > 2 else 0.0
        ahead = np.column_stack((line[self._index], np.full(len(self._index), z)))
        here = np.array([pos[0], pos[1], z])
        rates = np.empty(len(self._index))
        turn_rates(
            ahead,
            here,
            np.cos(yaw),
            np.sin(yaw),
            float(speed),
            self.lookaheads,
            float(omega_max),
            rates,
        )
        return rates
