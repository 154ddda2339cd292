"""The executed trajectory: primitives concatenated at switch times (Fig. 3c).

Memory: every switch adds a :class:`Segment`. A long-running driver bounds the list with
:meth:`Trajectory.forget_before`, which drops the segments that end before a given time;
evaluating the trajectory before the earliest kept segment then raises ``ValueError``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpteleop.primitives.kinematics import MotionState, advance, evaluate


@dataclass(frozen=True)
class Segment:
    """One executed primitive: from ``state.t`` until the next switch.

    ``index`` is the library index (−1 for the stop command, −2 for the initial state).
    """

    state: MotionState
    index: int


class Trajectory:
    """Snap-continuous concatenation of forward-arc primitives.

    Parameters
    ----------
    start : MotionState
        Initial anchor.
    transition_time : float
        Blend time τ of every switch, s.
    """

    def __init__(self, start: MotionState, transition_time: float) -> None:
        if not (np.isfinite(transition_time) and transition_time > 0):
            raise ValueError(f"transition_time must be > 0 s, got {transition_time}")
        self.tau = float(transition_time)
        self.segments: list[Segment] = [Segment(start, -2)]
        #: Number of segments dropped by :meth:`forget_before`.
        self.n_forgotten = 0

    @property
    def state(self) -> MotionState:
        """The latest anchor."""
        return self.segments[-1].state

    def _since_anchor(self, t: float) -> float:
        """``t`` minus the latest anchor's time, s.

        An anchor's time is computed as ``previous + (t − previous)``, which can round to
        one ulp after ``t``; a ``t`` that close before the anchor (within 1 ns or 8 ulp)
        counts as at the anchor.
        """
        dt = t - self.state.t
        if dt < 0 and -dt <= max(1e-9, 8.0 * math.ulp(t)):
            return 0.0
        return dt

    def state_at(self, t: float) -> MotionState:
        """Anchor moved forward to ``t`` (≥ latest switch), without switching."""
        return advance(self.state, self._since_anchor(t), self.tau)

    def switch(self, t: float, command: np.ndarray, index: int) -> MotionState:
        """Start the primitive of ``command`` (3,) at time ``t`` ≥ the last switch."""
        dt = self._since_anchor(t)
        if dt < 0:
            raise ValueError(f"switch at t={t} s precedes the last switch at {self.state.t} s")
        new = advance(self.state, dt, self.tau, command)
        self.segments.append(Segment(new, int(index)))
        return new

    def relocate(self, t: float, position: np.ndarray, yaw: float) -> MotionState:
        """Re-seat the trajectory at the pose ``position`` (3,) m, ``yaw`` rad at ``t`` (s).

        A new segment starts at ``t`` with the current primitive's index, command and
        blends still running, only its pose replaced: for a vehicle that executes the
        primitives' commands but not their positions (a walker, one heading command per
        step), the reference then starts from where the vehicle is. Evaluation before
        ``t`` is unchanged.
        """
        dt = self._since_anchor(t)
        if dt < 0:
            raise ValueError(f"relocate at t={t} s precedes the last switch at {self.state.t} s")
        pos = np.asarray(position, dtype=float).reshape(3)
        if not (np.all(np.isfinite(pos)) and math.isfinite(yaw)):
            raise ValueError("relocate: position and yaw must be finite")
        now = advance(self.state, dt, self.tau)
        new = MotionState(now.t, pos, float(yaw), now.command, now.pending)
        self.segments.append(Segment(new, self.segments[-1].index))
        return new

    @property
    def start_time(self) -> float:
        """Earliest time the trajectory can still be evaluated at, s."""
        return self.segments[0].state.t

    def forget_before(self, t: float) -> int:
        """Drop the segments that end at or before ``t`` (s); return how many went.

        The segment executing at ``t`` and every later one are kept, so evaluation at any
        time ``>= t`` is unchanged, bit for bit. The latest segment is never dropped.
        """
        k = 0
        segs = self.segments
        while k + 1 < len(segs) and segs[k + 1].state.t <= t:
            k += 1
        if k:
            del segs[:k]
            self.n_forgotten += k
        return k

    def flat_output(self, t: float) -> dict[str, np.ndarray]:
        """Flat-output reference at one time ``t`` (s), shapes (3,) and scalars."""
        seg = self._segment_for(t)
        out = evaluate(seg.state, None, np.array([t - seg.state.t]), self.tau, order=4)
        return {k: (v[0, 0].copy() if v.ndim == 3 else float(v[0, 0])) for k, v in out.items()}

    def sample(self, times: np.ndarray, order: int = 4) -> dict[str, np.ndarray]:
        """Flat outputs at sorted times (M,), arrays (M, 3) / (M,)."""
        times = np.asarray(times, dtype=float)
        if times.ndim != 1 or np.any(np.diff(times) < 0):
            raise ValueError("times must be a sorted 1-D array")
        starts = np.array([s.state.t for s in self.segments])
        which = np.searchsorted(starts, times, side="right") - 1
        if np.any(which < 0):
            raise ValueError(self._before_message(float(times[0])))
        parts: dict[str, list[np.ndarray]] = {}
        for j in np.unique(which):
            st = self.segments[j].state
            out = evaluate(st, None, times[which == j] - st.t, self.tau, order)
            for k, v in out.items():
                parts.setdefault(k, []).append(v[0])
        return {k: np.concatenate(v) for k, v in parts.items()}

    def _segment_for(self, t: float) -> Segment:
        for seg in reversed(self.segments):
            if seg.state.t <= t:
                return seg
        raise ValueError(self._before_message(t))

    def _before_message(self, t: float) -> str:
        if self.n_forgotten:
            return (
                f"t={t} s precedes the earliest kept segment at {self.start_time} s "
                f"({self.n_forgotten} earlier segments were dropped by forget_before)"
            )
        return f"t={t} s precedes the start of the trajectory at {self.start_time} s"
