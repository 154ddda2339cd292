"""The teleoperation loop: stick readings → policy → primitive switches, with diagnostics.

Call :meth:`TeleopLoop.step` at every stick read (the input tick, 10 Hz by default) with
the raw reading. Semantics, in order:

1. **No reading** (``None``: device gave nothing) and **invalid readings** (any NaN/inf)
   are not inputs: the current primitive continues and the reading is counted. Neither
   refreshes the staleness timer.
2. **Out of range** values are clamped to [-1, 1] and counted.
3. A valid reading is a **new input** when it differs from the last accepted input by more
   than ``change_threshold`` (stick units, max over axes), or when it is the first one
   (or the first after a stale stop).
4. **Rate bound**: new inputs closer than ``1 / input_rate_hz`` to the last accepted one are
   deferred (counted); the latest deferred reading is used at the next allowed tick.
5. **Stale input**: if no valid reading arrived for more than ``stale_timeout_s``, the loop
   commands the stop primitive (zero speed and yaw rate; hover for a quadrotor) once, and
   waits for a valid reading to resume.
6. No new input ⇒ ``a_{t+1} = a_t``: the policy is still asked (a filter may run on the held
   input) but the primitive only changes when the policy selects a different index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mpteleop.assist.base import AssistPolicy, PolicyContext
from mpteleop.assist.selector import check_stick
from mpteleop.primitives.kinematics import MotionState
from mpteleop.primitives.library import ForwardArcLibrary
from mpteleop.primitives.trajectory import Trajectory

STOP_INDEX = -1
INITIAL_INDEX = -2


@dataclass(frozen=True)
class LoopConfig:
    """Loop parameters.

    Parameters
    ----------
    input_rate_hz : float, default=10.0
        Upper bound on accepted inputs per second (Sect. 4.2: 10 Hz).
    stale_timeout_s : float, default=0.5
        Seconds without a valid reading before the stop primitive is commanded.
    change_threshold : float, default=0.01
        Smallest change of the stick (stick units, max over axes) that counts as a new
        input: half a grid step of a 101-value grid (0.02 stick units per step).
    """

    input_rate_hz: float = 10.0
    stale_timeout_s: float = 0.5
    change_threshold: float = 0.01

    def __post_init__(self) -> None:
        if not (np.isfinite(self.input_rate_hz) and self.input_rate_hz > 0):
            raise ValueError(f"input_rate_hz must be > 0, got {self.input_rate_hz}")
        if not (np.isfinite(self.stale_timeout_s) and self.stale_timeout_s > 0):
            raise ValueError(f"stale_timeout_s must be > 0, got {self.stale_timeout_s}")
        if not (np.isfinite(self.change_threshold) and self.change_threshold >= 0):
            raise ValueError(f"change_threshold must be >= 0, got {self.change_threshold}")


@dataclass(frozen=True)
class StepRecord:
    """Diagnostics of one loop step.

    Attributes
    ----------
    t : float
        Time, s.
    raw : ndarray (q,)
        Reading as received (NaN where there was none).
    stick : ndarray (q,)
        Clamped stick value used by the policy (NaN before the first valid reading).
    new_input, no_reading, invalid, clamped, rate_limited, stale, switched : bool
        Flags, see the module docstring.
    index : int
        Library index executed after the step (−1 stop, −2 initial).
    action : ndarray (q,)
        Physical action of ``index`` (NaN for stop/initial).
    n_candidates : int
        Size of the available set offered (0 when the policy was not asked).
    candidates : ndarray or None
        Flat indices offered (None: full library or not asked).
    info : dict
        Policy diagnostics.
    """

    t: float
    raw: np.ndarray
    stick: np.ndarray
    new_input: bool
    no_reading: bool
    invalid: bool
    clamped: bool
    rate_limited: bool
    stale: bool
    switched: bool
    index: int
    action: np.ndarray
    n_candidates: int
    candidates: np.ndarray | None = None
    info: dict = field(default_factory=dict)


class TeleopLoop:
    """Runs a policy on stick readings and builds the executed trajectory.

    Parameters
    ----------
    library : ForwardArcLibrary
    policy : AssistPolicy
    config : LoopConfig, optional
    record_candidates : bool, default=True
        Keep each step's candidate set in the records (memory: K ints per step).
    """

    def __init__(
        self,
        library: ForwardArcLibrary,
        policy: AssistPolicy,
        config: LoopConfig | None = None,
        record_candidates: bool = True,
    ) -> None:
        self.library = library
        self.policy = policy
        self.config = config or LoopConfig()
        self.record_candidates = record_candidates
        self.records: list[StepRecord] = []
        self.trajectory: Trajectory | None = None

    def reset(self, start: MotionState, *, seed: int | None = None) -> None:
        """Start from ``start``; the policy is reset with ``seed``."""
        self.trajectory = Trajectory(start, self.library.transition_time)
        self.policy.reset(self.library, seed=seed)
        self.records = []
        self.index = INITIAL_INDEX
        self._last_accepted: np.ndarray | None = None
        self._last_accept_time = -np.inf
        self._last_valid_time = start.t
        self._stick: np.ndarray | None = None
        self._deferred = False
        self._stopped = False
        self.counts = dict.fromkeys(
            ("steps", "inputs", "no_reading", "invalid", "clamped", "rate_limited", "stale"), 0
        )

    def step(self, t: float, reading) -> StepRecord:
        """Process one stick reading (q,) or None at time ``t`` (s, non-decreasing)."""
        if self.trajectory is None:
            raise RuntimeError("call reset() before step()")
        if not np.isfinite(t) or t < self.trajectory.state.t:
            raise ValueError(f"time must be finite and non-decreasing, got t={t}")
        space = self.library.space
        cfg = self.config
        self.counts["steps"] += 1
        no_reading = reading is None
        raw = np.full(space.ndim, np.nan) if no_reading else check_stick(space, reading)
        invalid = (not no_reading) and not math.isfinite(float(raw.sum()))
        clamped = False
        new_input = rate_limited = stale = False
        if no_reading:
            self.counts["no_reading"] += 1
        elif invalid:
            self.counts["invalid"] += 1
        else:
            clipped = raw.clip(-1.0, 1.0)
            clamped = bool((clipped != raw).any())
            self.counts["clamped"] += int(clamped)
            self._last_valid_time = t
            changed = (
                self._last_accepted is None
                or self._stopped
                or float(np.abs(clipped - self._last_accepted).max()) > cfg.change_threshold
            )
            if changed:
                self._stick = clipped
                self._deferred = True
        if self._deferred:
            if t - self._last_accept_time >= 1.0 / cfg.input_rate_hz - 1e-9:
                new_input, self._deferred = True, False
                self._last_accepted = self._stick.copy()
                self._last_accept_time = t
                self.counts["inputs"] += 1
            elif not no_reading and not invalid:
                rate_limited = True
                self.counts["rate_limited"] += 1

        switched = False
        selection = None
        if t - self._last_valid_time > cfg.stale_timeout_s:
            stale = True
            self.counts["stale"] += 1
            if not self._stopped:
                self.trajectory.switch(t, self.library.stop_command, STOP_INDEX)
                self.index, self._stopped, switched = STOP_INDEX, True, True
        elif self._stick is not None and (new_input or not self._stopped):
            context = PolicyContext(self.library, lambda: self.trajectory.state_at(t), self.index)
            selection = self.policy.select(t, self._stick, new_input, context)
            if selection is not None and selection.index != self.index:
                command = self.library.commands(selection.index)[0]
                self.trajectory.switch(t, command, selection.index)
                self.index, switched = selection.index, True
            if new_input:
                self._stopped = False

        action = space.values(self.index)[0] if self.index >= 0 else np.full(space.ndim, np.nan)
        record = StepRecord(
            t=float(t),
            raw=raw,
            stick=self._stick.copy() if self._stick is not None else np.full(space.ndim, np.nan),
            new_input=new_input,
            no_reading=no_reading,
            invalid=invalid,
            clamped=clamped,
            rate_limited=rate_limited,
            stale=stale,
            switched=switched,
            index=self.index,
            action=action,
            n_candidates=selection.n_candidates if selection is not None else 0,
            candidates=(
                selection.candidates if selection is not None and self.record_candidates else None
            ),
            info=selection.info if selection is not None else {},
        )
        self.records.append(record)
        return record

    def log(self) -> dict[str, np.ndarray]:
        """The records as arrays, see :func:`records_to_arrays`."""
        return records_to_arrays(self.records, self.library.space.ndim)


FLAGS = ("new_input", "no_reading", "invalid", "clamped", "rate_limited", "stale", "switched")


def records_to_arrays(records, q: int) -> dict[str, np.ndarray]:
    """Step records as arrays: ``t`` (T,), ``raw``/``stick``/``action`` (T, q), the flags
    (T,) bool, ``index`` (T,), ``n_candidates`` (T,)."""
    recs = list(records)
    out = {
        "t": np.array([r.t for r in recs], dtype=float),
        "raw": np.array([r.raw for r in recs], dtype=float).reshape(-1, q),
        "stick": np.array([r.stick for r in recs], dtype=float).reshape(-1, q),
        "action": np.array([r.action for r in recs], dtype=float).reshape(-1, q),
        "index": np.array([r.index for r in recs], dtype=int),
        "n_candidates": np.array([r.n_candidates for r in recs], dtype=int),
    }
    for flag in FLAGS:
        out[flag] = np.array([getattr(r, flag) for r in recs], dtype=bool)
    return out
