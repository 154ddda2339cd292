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
4. **Rate bound**: new inputs closer than ``1 / input_rate_hz − tol`` to the last accepted
   one are deferred (counted); the latest deferred reading is used at the next allowed
   tick. ``tol`` is :func:`time_tolerance` (1 ns, or 8 float64 spacings of ``t`` at
   wall-clock times).
5. **Stale input**: when ``t − t_valid > stale_timeout_s + tol`` (``t_valid``: time of the
   last valid reading, or the start), the loop commands the stop primitive
   (zero speed and yaw rate; hover for a quadrotor) once, and waits for a valid reading to
   resume; a reading still deferred by the rate bound at that moment is dropped (it is
   older than the timeout), and the rate bound starts again: the first valid reading after
   the stop is an input at once. With ticks at ``k/10`` s and the default 0.5 s timeout the stop
   therefore comes exactly at the sixth tick (0.6 s) after the last valid reading, whatever
   the rounding of the tick times.
6. No new input ⇒ ``a_{t+1} = a_t``: the policy is still asked (a filter may run on the held
   input) but the primitive only changes when the policy selects a different index.

Contract for bad input (every case is tested):

* ``t`` must be a finite real number with ``|t| <= MAX_TIME_S`` (1e10 s), not earlier
  than the previous step's time (or the start time for the first step); otherwise
  ``ValueError``. A **repeated time** (equal to
  the previous step's) is accepted: it is another reading at the same instant (the rate
  bound defers a changed input; a switch there replaces the primitive started at that
  instant).
* A reading must be ``None`` or real numbers of shape ``(q,)`` (a scalar for one axis);
  another shape, complex numbers, strings, bools or objects raise ``ValueError``.
* A time so far ahead that the reference cannot be evaluated there raises ``ValueError``.
* A call that raises leaves the loop unchanged: counters, records, the executed index and
  the trajectory are only updated once every check has passed. (An exception raised by the
  policy itself leaves the loop unchanged too; the policy's own state is its business.)

Memory is bounded: :attr:`TeleopLoop.records` keeps the last ``LoopConfig.max_records``
steps (the counters in :attr:`TeleopLoop.counts` stay exact over the whole session), and
the executed trajectory keeps only the segments that overlap the last
``LoopConfig.history_s`` seconds.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from mpteleop.actions import CHANNELS
from mpteleop.assist.base import STOP_INDEX, AssistPolicy, PolicyContext, Selection
from mpteleop.assist.selector import check_stick
from mpteleop.primitives.kinematics import MotionState
from mpteleop.primitives.library import PrimitiveLibrary
from mpteleop.primitives.trajectory import Trajectory
from mpteleop.validators import real_scalar

INITIAL_INDEX = -2
#: Tolerance of the loop's time comparisons (rate bound and stale timeout), s: far above
#: float rounding of tick times (~1e-15 s) and far below any tick period. At large times
#: (wall-clock stamps) it grows to 8 float64 spacings of ``t`` (2e-6 s at 1.7e9 s).
TIME_TOLERANCE_S = 1e-9
#: Largest accepted ``|t|``, s (317 years: Unix time stamps pass; float64 still resolves
#: 2e-6 s there).
MAX_TIME_S = 1e10


def time_tolerance(t: float) -> float:
    """Tolerance of time comparisons at ``t``: ``max(1 ns, 8 ulp(t))``, s."""
    return max(TIME_TOLERANCE_S, 8.0 * math.ulp(t))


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
    max_records : int or None, default=3000
        Step records kept in :attr:`TeleopLoop.records` (the latest ones: five minutes at
        10 Hz, about 14 MiB with the adaptive policy's belief records). None keeps every
        record (memory grows with the session); a driver that needs the whole session
        records each step's ``StepRecord`` itself (or streams it to disk).
    history_s : float or None, default=60.0
        Seconds of executed trajectory kept before the current step: older segments are
        dropped, and evaluating the trajectory before them raises ``ValueError``. None
        keeps every segment.
    """

    input_rate_hz: float = 10.0
    stale_timeout_s: float = 0.5
    change_threshold: float = 0.01
    max_records: int | None = 3000
    history_s: float | None = 60.0

    def __post_init__(self) -> None:
        rate = real_scalar("input_rate_hz", self.input_rate_hz)
        if not rate > 0:
            raise ValueError(f"input_rate_hz must be > 0, got {self.input_rate_hz}")
        if not real_scalar("stale_timeout_s", self.stale_timeout_s) > 0:
            raise ValueError(f"stale_timeout_s must be > 0, got {self.stale_timeout_s}")
        if not real_scalar("change_threshold", self.change_threshold) >= 0:
            raise ValueError(f"change_threshold must be >= 0, got {self.change_threshold}")
        m = self.max_records
        if m is not None and (isinstance(m, bool) or not isinstance(m, int) or m < 1):
            raise ValueError(f"max_records must be None or an int >= 1, got {m!r}")
        if self.history_s is not None and not real_scalar("history_s", self.history_s) >= 0:
            raise ValueError(f"history_s must be None or >= 0, got {self.history_s}")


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
        Physical action executed: that of ``index``, or the channels of the policy's own
        command when it gave one (NaN for stop/initial without one).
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


class RecordBuffer(deque):
    """The latest step records: a length-bounded :class:`collections.deque`.

    It also accepts slices (``records[-20:]`` gives a list).
    """

    def __getitem__(self, key):
        if isinstance(key, slice):
            return list(self)[key]
        return super().__getitem__(key)


class TeleopLoop:
    """Runs a policy on stick readings and builds the executed trajectory.

    Parameters
    ----------
    library : PrimitiveLibrary
    policy : AssistPolicy
    config : LoopConfig, optional
    record_candidates : bool, default=True
        Keep each step's candidate set in the records (memory: K ints per step).

    Attributes
    ----------
    records : RecordBuffer of StepRecord
        The latest ``config.max_records`` steps, oldest first.
    counts : dict of str to int
        Steps, inputs and each kind of reading over the whole session since
        :meth:`reset` (never truncated).
    trajectory : Trajectory
        The executed reference (the last ``config.history_s`` seconds of it).
    """

    def __init__(
        self,
        library: PrimitiveLibrary,
        policy: AssistPolicy,
        config: LoopConfig | None = None,
        record_candidates: bool = True,
    ) -> None:
        self.library = library
        self.policy = policy
        self.config = config or LoopConfig()
        self.record_candidates = record_candidates
        self.records: RecordBuffer = RecordBuffer(maxlen=self.config.max_records)
        self.trajectory: Trajectory | None = None

    def reset(
        self, start: MotionState, *, seed: int | None = None, keep_policy: bool = False
    ) -> None:
        """Start from ``start``; the policy is reset with ``seed``.

        With ``keep_policy``, a policy that has a ``resume(library)`` method (the adaptive
        one) keeps what it learnt instead (``seed`` is then unused); others are reset.
        """
        self.trajectory = Trajectory(start, self.library.transition_time)
        resume = getattr(self.policy, "resume", None) if keep_policy else None
        if resume is not None:
            resume(self.library)
        else:
            self.policy.reset(self.library, seed=seed)
        self.records = RecordBuffer(maxlen=self.config.max_records)
        self.index = INITIAL_INDEX
        self._last_t = start.t
        self._last_accepted: np.ndarray | None = None
        self._last_accept_time = -np.inf
        self._last_valid_time = start.t
        self._stick: np.ndarray | None = None
        self._deferred = False
        self._stopped = False
        self.counts = dict.fromkeys(
            ("steps", "inputs", "no_reading", "invalid", "clamped", "rate_limited", "stale"), 0
        )

    @property
    def last_time(self) -> float:
        """Time of the latest step (the start's before the first), s."""
        if self.trajectory is None:
            raise RuntimeError("call reset() before using the loop")
        return self._last_t

    def accepts(self, t: float, reading) -> bool:
        """Whether a step at ``t`` with ``reading`` would take it as a new input at once.

        Pure (the loop is unchanged): true for a valid reading that differs from the last
        accepted input by more than ``change_threshold`` (or is the first, or the first
        after a stale stop) when the rate bound lets an input through at ``t``. An
        event-driven driver steps at an input's arrival when this holds.
        """
        if self.trajectory is None or reading is None:
            return False
        raw = np.asarray(reading, dtype=float).reshape(-1)
        if raw.shape != (self.library.space.ndim,) or not np.all(np.isfinite(raw)):
            return False
        last = self._last_accepted
        changed = (
            last is None
            or self._stopped
            or float(np.abs(raw.clip(-1.0, 1.0) - last).max()) > self.config.change_threshold
        )
        bound = 1.0 / self.config.input_rate_hz - time_tolerance(t)
        return changed and t - self._last_accept_time >= bound

    def step(self, t: float, reading) -> StepRecord:
        """Process one stick reading at time ``t``.

        Parameters
        ----------
        t : float
            Time of the reading, s: finite, not earlier than the previous step's time.
        reading : array-like of shape (q,), scalar (q = 1) or None
            Raw stick values in stick units; None when the device gave nothing.

        Returns
        -------
        StepRecord

        Raises
        ------
        RuntimeError
            Before :meth:`reset`.
        ValueError
            For a bad time or reading (see the module docstring); the loop is unchanged.
        """
        if self.trajectory is None:
            raise RuntimeError("call reset() before step()")
        # 1. Every check before any change of state.
        t = real_scalar("time t", t, finite=False)
        if not math.isfinite(t):
            raise ValueError(f"time t must be finite, got {t}")
        if abs(t) > MAX_TIME_S:
            raise ValueError(f"time t={t!r} s is beyond the loop's limit of ±{MAX_TIME_S:g} s")
        if t < self._last_t:
            raise ValueError(
                f"time went backwards: t={t!r} s is before the previous step at "
                f"t={self._last_t!r} s"
            )
        space = self.library.space
        cfg = self.config
        no_reading = reading is None
        raw = np.full(space.ndim, np.nan) if no_reading else check_stick(space, reading)
        invalid = (not no_reading) and not math.isfinite(float(raw.sum()))
        valid = not (no_reading or invalid)
        traj = self.trajectory
        try:
            now = traj.state_at(t)  # the anchor at t; raises if t is too far to evaluate
        except ValueError as exc:
            raise ValueError(f"time t={t!r} s: the reference cannot be evaluated ({exc})") from None

        # 2. Decide on local copies.
        stick, deferred, last_valid = self._stick, self._deferred, self._last_valid_time
        last_accepted, last_accept_time = self._last_accepted, self._last_accept_time
        index, stopped = self.index, self._stopped
        clamped = new_input = rate_limited = switched = False
        if valid:
            clipped = raw.clip(-1.0, 1.0)
            clamped = bool((clipped != raw).any())
            last_valid = t
            if (
                last_accepted is None
                or stopped
                or float(np.abs(clipped - last_accepted).max()) > cfg.change_threshold
            ):
                stick, deferred = clipped, True
        tol = time_tolerance(t)
        stale = t - last_valid > cfg.stale_timeout_s + tol
        if stale:
            deferred = False  # a reading still deferred when the input goes stale is dropped,
            last_accept_time = -math.inf  # and the first valid reading after it is taken at once
        elif deferred:
            if t - last_accept_time >= 1.0 / cfg.input_rate_hz - tol:
                new_input, deferred = True, False
                last_accepted, last_accept_time = stick.copy(), t
            elif valid:
                rate_limited = True
        selection = None
        if stale:
            if not stopped:
                traj.switch(t, self.library.stop_command, STOP_INDEX)  # atomic
                index, stopped, switched = STOP_INDEX, True, True
        elif stick is not None and (new_input or not stopped):
            context = PolicyContext(self.library, now, self.index)
            selection = self.policy.select(t, stick, new_input, context)
            if selection is not None:
                command = self._command_of(selection)
                if selection.index != index or not np.array_equal(command, traj.state.command):
                    traj.switch(t, command, selection.index)  # atomic
                    index, switched = int(selection.index), True
            if new_input:
                stopped = False

        # 3. Commit.
        self._last_t = t
        self._stick, self._deferred, self._last_valid_time = stick, deferred, last_valid
        self._last_accepted, self._last_accept_time = last_accepted, last_accept_time
        self.index, self._stopped = index, stopped
        counts = self.counts
        counts["steps"] += 1
        counts["no_reading"] += int(no_reading)
        counts["invalid"] += int(invalid)
        counts["clamped"] += int(clamped)
        counts["inputs"] += int(new_input)
        counts["rate_limited"] += int(rate_limited)
        counts["stale"] += int(stale)
        if cfg.history_s is not None:
            traj.forget_before(t - cfg.history_s)

        action = self._action_of(index, selection)
        record = StepRecord(
            t=t,
            raw=raw,
            stick=stick.copy() if stick is not None else np.full(space.ndim, np.nan),
            new_input=new_input,
            no_reading=no_reading,
            invalid=invalid,
            clamped=clamped,
            rate_limited=rate_limited,
            stale=stale,
            switched=switched,
            index=index,
            action=action,
            n_candidates=selection.n_candidates if selection is not None else 0,
            candidates=(
                selection.candidates if selection is not None and self.record_candidates else None
            ),
            info=selection.info if selection is not None else {},
        )
        self.records.append(record)
        return record

    def _action_of(self, index: int, selection: Selection | None) -> np.ndarray:
        """The physical action (q,) executed after the step.

        The library action of ``index``, or, when the policy gave its own command (a
        slowed twist, a turn on the spot), that command's values on the space's channels;
        NaN for the stop and the initial state.
        """
        space = self.library.space
        if selection is not None and selection.command is not None and selection.index == index:
            command = np.asarray(selection.command, dtype=float).reshape(3)
            return np.array(
                [command[CHANNELS.index(n)] if n in CHANNELS else np.nan for n in space.names]
            )
        return space.values(index)[0] if index >= 0 else np.full(space.ndim, np.nan)

    def _command_of(self, selection: Selection) -> np.ndarray:
        """The command (3,) a selection asks for: its own, the stop, or the library's."""
        if selection.command is not None:
            command = np.asarray(selection.command, dtype=float).reshape(3)
            if not np.all(np.isfinite(command)):
                raise ValueError(f"policy {self.policy.name!r} selected a non-finite command")
            return command
        if selection.index == STOP_INDEX:
            return np.asarray(self.library.stop_command, dtype=float)
        return self.library.commands(selection.index)[0]

    def log(self) -> dict[str, np.ndarray]:
        """The kept records as arrays, see :func:`records_to_arrays`.

        These are the latest ``max_records`` steps: T is less than ``counts["steps"]`` once
        older records were dropped.
        """
        return records_to_arrays(self.records, self.library.space.ndim)


FLAGS = ("new_input", "no_reading", "invalid", "clamped", "rate_limited", "stale", "switched")


def records_to_arrays(records, q: int) -> dict[str, np.ndarray]:
    """Step records as arrays.

    ``t`` (T,), ``raw``/``stick``/``action`` (T, q), the flags (T,) bool, ``index`` (T,),
    ``n_candidates`` (T,).
    """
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
