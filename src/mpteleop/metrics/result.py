"""A trial's recorded signals (:class:`TrialResult`), how it ended, and its metric summary.

:class:`TrialResult` is a plain container of named arrays in the spirit of python-control's
``TimeResponseData``: it knows nothing of scenarios, vehicles or policies. Whatever runs a
trial fills it in; :func:`summarize` turns it into one flat row of metrics for a CSV file.

==================== ============ ======= ===============================================
field                shape        unit    meaning
==================== ============ ======= ===============================================
``time``             (T,)         s       sample times, non-decreasing
``stick``            (T, q)       stick   raw operator input (1-D input becomes (T, 1))
``action``           (T, q)       action  executed action (of the selected primitive)
``position``         (T, D)       m       robot position (D = 3 in the world frame)
``event_times``      (E,)         s       times of new operator inputs
``subsample_size``   (S,)         –       size of the available set Γ̄ per decision
``step_times``       (K + 1,)     s       walking-step boundaries (legged robots)
``status``           –            –       :class:`TrialStatus`
``duration``         ()           s       trial duration (default ``time[-1] - time[0]``)
``input_rate``       ()           Hz      rate at which ``stick`` is resampled for entropy
``metadata``         dict         –       JSON scalars, e.g. operator, condition, seed
``signals``          dict         –       further named float arrays (any shape)
==================== ============ ======= ===============================================

``action``, ``position``, ``subsample_size`` and ``step_times`` are optional (``None``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpteleop.metrics.entropy import sample_at_rate, steering_entropy
from mpteleop.metrics.frequency import input_frequency, inputs_per_step
from mpteleop.metrics.path import lap_progress, path_distance_stats
from mpteleop.metrics.subsample import subsample_stats

__all__ = ["TrialResult", "TrialStatus", "summarize"]

_FORMAT = "mpteleop.metrics.TrialResult"
_VERSION = 1


class TrialStatus(Enum):
    """How a trial ended.

    Attributes
    ----------
    COMPLETED
        The task was finished (e.g. the lap or the path was completed).
    TIMEOUT
        The time limit was reached before the task was finished (truncated, not failed).
    FAILED
        The trial ended early because of a failure (crash, fall, leaving the safe region,
        numerical failure of the simulation).
    """

    COMPLETED = "completed"
    TIMEOUT = "timeout"
    FAILED = "failed"


def _frozen(a: ArrayLike | None, dtype: Any = float) -> NDArray | None:
    """A read-only copy of ``a`` as an ndarray (None passes through)."""
    if a is None:
        return None
    out = np.array(a, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


def _to_json(a: NDArray | None) -> Any:
    """Nested lists with NaN written as None (strict JSON); None passes through."""
    if a is None:
        return None
    if a.dtype.kind in "iub":
        return a.tolist()
    return np.where(np.isnan(a), None, a.astype(object)).tolist()


@dataclass(frozen=True, eq=False)
class TrialResult:
    """Signals recorded during one trial; see the module docstring for units and shapes.

    Arrays are copied and made read-only on construction; ``stick`` and ``action`` of shape
    (T,) are stored as (T, 1); ``duration`` defaults to ``time[-1] - time[0]``.

    Attributes
    ----------
    time : ndarray of shape (T,)
        Sample times, s (finite, non-decreasing, T ≥ 1).
    stick : ndarray of shape (T, q)
        Raw operator input, stick units.
    action : ndarray of shape (T, q) or None
        Executed action, action units.
    position : ndarray of shape (T, D) or None
        Robot position, m.
    event_times : ndarray of shape (E,)
        Times of new operator inputs, s.
    subsample_size : ndarray of int of shape (S,) or None
        Available-set size per decision step.
    step_times : ndarray of shape (K + 1,) or None
        Walking-step boundaries, s.
    status : TrialStatus
        How the trial ended.
    duration : float
        Trial duration, s.
    input_rate : float or None
        If set, :func:`summarize` samples ``stick`` at this rate (Hz, zero-order hold) before
        computing the steering entropy; if None the rows of ``stick`` are taken to be one
        per input period already.
    metadata : dict
        JSON-serialisable scalars describing the trial (operator, condition, trial, seed…).
    signals : dict of str to ndarray
        Further named float signals.

    Examples
    --------
    >>> r = TrialResult(time=[0.0, 0.1, 0.2], stick=[0.0, 0.5, 0.5], event_times=[0.1])
    >>> r.stick.shape, r.duration, r.status
    ((3, 1), 0.2, <TrialStatus.COMPLETED: 'completed'>)
    >>> TrialResult.from_dict(r.to_dict()).stick.tolist()
    [[0.0], [0.5], [0.5]]
    """

    time: NDArray[np.float64]
    stick: NDArray[np.float64]
    action: NDArray[np.float64] | None = None
    position: NDArray[np.float64] | None = None
    event_times: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    subsample_size: NDArray[np.int64] | None = None
    step_times: NDArray[np.float64] | None = None
    status: TrialStatus = TrialStatus.COMPLETED
    duration: float | None = None
    input_rate: float | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    signals: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Convert and check the fields (shapes, finite non-decreasing time)."""
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        t = _frozen(self.time)
        if t.ndim != 1 or t.shape[0] == 0:
            raise ValueError(f"time must have shape (T,) with T >= 1, got {t.shape}")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
            raise ValueError("time must be finite and non-decreasing")
        n = t.shape[0]
        set_("time", t)
        for name in ("stick", "action"):
            a = _frozen(getattr(self, name))
            if a is not None:
                if a.ndim == 1:
                    a = _frozen(a[:, None])
                if a.ndim != 2 or a.shape[0] != n:
                    raise ValueError(f"{name} must have shape ({n}, q), got {a.shape}")
            set_(name, a)
        if self.action is not None and self.action.shape[1] != self.stick.shape[1]:
            raise ValueError(
                f"action has {self.action.shape[1]} columns, stick has {self.stick.shape[1]}"
            )
        pos = _frozen(self.position)
        if pos is not None and (pos.ndim != 2 or pos.shape[0] != n):
            raise ValueError(f"position must have shape ({n}, D), got {pos.shape}")
        set_("position", pos)
        for name in ("event_times", "step_times"):
            a = _frozen(getattr(self, name))
            if a is not None and a.ndim != 1:
                raise ValueError(f"{name} must be 1-D, got shape {a.shape}")
            set_(name, a)
        if self.event_times is None:
            set_("event_times", _frozen(np.zeros(0)))
        if self.subsample_size is not None:
            s = np.asarray(self.subsample_size)
            if s.ndim != 1 or (s.size and (np.any(s < 0) or np.any(s != np.round(s)))):
                raise ValueError("subsample_size must be a 1-D array of non-negative integers")
            set_("subsample_size", _frozen(s, np.int64))
        set_("status", TrialStatus(self.status))
        dur = float(t[-1] - t[0]) if self.duration is None else float(self.duration)
        if not (math.isfinite(dur) and dur >= 0):
            raise ValueError(f"duration must be finite and >= 0 s, got {dur}")
        set_("duration", dur)
        if self.input_rate is not None:
            rate = float(self.input_rate)
            if not (math.isfinite(rate) and rate > 0):
                raise ValueError(f"input_rate must be > 0 Hz, got {rate}")
            set_("input_rate", rate)
        set_("metadata", dict(self.metadata))
        set_("signals", {str(k): _frozen(v) for k, v in dict(self.signals).items()})

    @property
    def n_samples(self) -> int:
        """Number of samples T."""
        return int(self.time.shape[0])

    @property
    def n_dims(self) -> int:
        """Number of stick dimensions q."""
        return int(self.stick.shape[1])

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable dict (arrays as nested lists, NaN as None, status by value).

        Returns
        -------
        dict
            Keys ``format``, ``version`` and one per field; read back with
            :meth:`from_dict`.
        """
        return {
            "format": _FORMAT,
            "version": _VERSION,
            "time": _to_json(self.time),
            "stick": _to_json(self.stick),
            "action": _to_json(self.action),
            "position": _to_json(self.position),
            "event_times": _to_json(self.event_times),
            "subsample_size": _to_json(self.subsample_size),
            "step_times": _to_json(self.step_times),
            "status": self.status.value,
            "duration": self.duration,
            "input_rate": self.input_rate,
            "metadata": dict(self.metadata),
            "signals": {k: _to_json(v) for k, v in self.signals.items()},
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrialResult:
        """Rebuild a result from :meth:`to_dict` output (e.g. after a JSON round trip).

        Parameters
        ----------
        data : mapping
            As produced by :meth:`to_dict`.

        Returns
        -------
        TrialResult

        Raises
        ------
        ValueError
            If the format or version is not recognised, or there are unknown keys.
        """
        d = dict(data)
        fmt, ver = d.pop("format", _FORMAT), d.pop("version", _VERSION)
        if fmt != _FORMAT or ver != _VERSION:
            raise ValueError(f"unsupported result format {fmt!r} version {ver!r}")
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown keys in TrialResult dict: {sorted(unknown)}")

        def arr(key: str) -> NDArray | None:
            v = d.get(key)
            return None if v is None else np.asarray(v, dtype=float)

        sizes = d.get("subsample_size")
        return cls(
            time=arr("time"),
            stick=arr("stick"),
            action=arr("action"),
            position=arr("position"),
            event_times=arr("event_times"),
            subsample_size=None if sizes is None else np.asarray(sizes, dtype=np.int64),
            step_times=arr("step_times"),
            status=TrialStatus(d.get("status", TrialStatus.COMPLETED.value)),
            duration=d.get("duration"),
            input_rate=d.get("input_rate"),
            metadata=d.get("metadata") or {},
            signals={k: np.asarray(v, dtype=float) for k, v in (d.get("signals") or {}).items()},
        )


def summarize(
    result: TrialResult,
    alpha: float | ArrayLike | None,
    *,
    path: ArrayLike | None = None,
    closed_path: bool = True,
    window: float = 1.0,
    library_size: int | None = None,
) -> dict[str, Any]:
    """One flat row of metrics for a trial (for a CSV file).

    Parameters
    ----------
    result : TrialResult
        The recorded trial.
    alpha : float, array_like of shape (q,), or None
        Steering-entropy scale α of this operator (:func:`~mpteleop.metrics.steering_alpha`
        over their no-assistance trials); None skips the entropy.
    path : array_like of shape (P, D), optional
        Reference path (m) to measure distance against; needs ``result.position``.
    closed_path : bool, default=True
        Treat ``path`` as closed: adds the closing segment and the lap metrics.
    window : float, default=1.0
        Window length (s) of the fixed windows for the input-rate trend.
    library_size : int, optional
        Number of primitives N, adds ``subsample_fraction_mean``.

    Returns
    -------
    dict
        In this order (a key is present only when its inputs are):

        - every ``result.metadata`` item;
        - ``status`` (str), ``duration_s``, ``n_samples``;
        - ``steering_entropy``: mean over the stick dimensions of H (for q = 1 the value
          itself); ``steering_entropy_<d>`` per dimension d when q > 1;
        - ``n_inputs``, ``input_rate_hz`` (events per second over the trial),
          ``input_rate_trend_hz_per_s`` (slope of the rate in fixed windows, NaN with fewer
          than two windows);
        - ``n_steps``, ``inputs_per_step`` (with ``step_times``);
        - ``subsample_size_mean``, ``_std`` (ddof=0), ``_min``, ``_max`` and
          ``subsample_fraction_mean`` (with ``subsample_size``, ``library_size``);
        - ``path_distance_mean_m``, ``path_distance_rms_m``, ``path_distance_max_m``;
        - closed paths: ``path_length_m``, ``lap_completed`` (bool), ``lap_time_s`` (NaN if
          not completed), ``lap_fraction`` (largest progress in laps).

    Raises
    ------
    ValueError
        If a metadata key collides with a metric name, ``path`` is given without
        positions, or a metric's own checks fail (e.g. fewer than 4 stick samples for the
        entropy, α ≤ 0, NaN in the stick).
    """
    row: dict[str, Any] = {}
    metrics: dict[str, Any] = {
        "status": result.status.value,
        "duration_s": result.duration,
        "n_samples": result.n_samples,
    }
    if alpha is not None:
        u = result.stick
        if result.input_rate is not None:
            _, u = sample_at_rate(result.time, u, result.input_rate)
        h = np.atleast_1d(steering_entropy(u, alpha))
        metrics["steering_entropy"] = float(h.mean())
        if h.shape[0] > 1:
            for d, v in enumerate(h):
                metrics[f"steering_entropy_{d}"] = float(v)
    t0 = float(result.time[0])
    metrics["n_inputs"] = int(
        np.sum((result.event_times >= t0) & (result.event_times <= t0 + result.duration))
    )
    if result.duration > 0:
        f = input_frequency(result.event_times, result.duration, window=window, t0=t0)
        metrics["input_rate_hz"] = f.mean_rate
        metrics["input_rate_trend_hz_per_s"] = f.trend()
    else:
        metrics["input_rate_hz"] = float("nan")
        metrics["input_rate_trend_hz_per_s"] = float("nan")
    if result.step_times is not None:
        ps = inputs_per_step(result.event_times, result.step_times)
        metrics["n_steps"] = ps.n_steps
        metrics["inputs_per_step"] = ps.mean
    if result.subsample_size is not None and result.subsample_size.size:
        s = subsample_stats(result.subsample_size, library_size=library_size)
        metrics.update(
            subsample_size_mean=s.mean,
            subsample_size_std=s.std,
            subsample_size_min=s.min,
            subsample_size_max=s.max,
        )
        if s.fraction is not None:
            metrics["subsample_fraction_mean"] = float(s.fraction.mean())
    if path is not None:
        if result.position is None:
            raise ValueError("a reference path was given but the result has no positions")
        dist = path_distance_stats(result.position, path, closed=closed_path)
        metrics.update(
            path_distance_mean_m=dist.mean,
            path_distance_rms_m=dist.rms,
            path_distance_max_m=dist.max,
        )
        if closed_path:
            lap = lap_progress(path, result.position, result.time)
            metrics.update(
                path_length_m=lap.path_length,
                lap_completed=lap.lap_completed,
                lap_time_s=lap.lap_time,
                lap_fraction=lap.fraction,
            )
    clash = set(result.metadata) & set(metrics)
    if clash:
        raise ValueError(f"metadata keys collide with metric names: {sorted(clash)}")
    row.update(result.metadata)
    row.update(metrics)
    return row
