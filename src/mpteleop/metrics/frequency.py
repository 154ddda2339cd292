"""Frequency of inputs (paper Sect. 4.1): input events per second, or per walking step.

An *input event* is a new command received from the operator, given by its time stamp (s).
:func:`input_events` derives event times from a sampled stick signal when a log has no
explicit events.

Windows
-------
:func:`input_frequency` counts events in windows ``[start, start + window)`` (closed on the
left, open on the right) and divides by the window length. Window starts are
``t0 + k · step``; the default ``step = window`` gives fixed, non-overlapping windows, a
smaller ``step`` gives sliding windows. Only windows that fit completely inside
``[t0, t0 + duration]`` are reported (a trailing partial window is dropped); a trial shorter
than one window gets a single window of length ``duration``. The overall mean is the number
of events in ``[t0, t0 + duration]`` divided by ``duration``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "InputFrequency",
    "InputsPerStep",
    "input_events",
    "input_frequency",
    "inputs_per_step",
]

# Tolerance (in units of one window step) absorbing rounding in ``duration / step``.
_COUNT_TOL = 1e-9


def _as_times(x: ArrayLike, name: str) -> NDArray[np.float64]:
    """Validate a 1-D array of finite time stamps and return it sorted."""
    t = np.asarray(x, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"{name} must have shape (n,), got {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return np.sort(t)


@dataclass(frozen=True, eq=False)
class InputFrequency:
    """Input events per second over time.

    Attributes
    ----------
    window_start : ndarray of shape (K,)
        Start of each window, s.
    window_end : ndarray of shape (K,)
        End of each window (exclusive), s.
    counts : ndarray of int of shape (K,)
        Events in each window.
    rate : ndarray of shape (K,)
        ``counts / (window_end - window_start)``, Hz (events per second).
    mean_rate : float
        Events in ``[t0, t0 + duration]`` divided by ``duration``, Hz.
    n_events : int
        Events in ``[t0, t0 + duration]``.
    duration : float
        Trial duration, s.
    """

    window_start: NDArray[np.float64]
    window_end: NDArray[np.float64]
    counts: NDArray[np.int64]
    rate: NDArray[np.float64]
    mean_rate: float
    n_events: int
    duration: float

    @property
    def window_center(self) -> NDArray[np.float64]:
        """Centre of each window, s, shape (K,) (for plotting the rate over time)."""
        return 0.5 * (self.window_start + self.window_end)

    def trend(self) -> float:
        """Least-squares slope of ``rate`` against ``window_center``.

        Returns
        -------
        float
            Slope in Hz/s: negative when the operator gives inputs less and less often; NaN
            with fewer than two windows.
        """
        if self.rate.shape[0] < 2:
            return float("nan")
        return float(np.polyfit(self.window_center, self.rate, 1)[0])


def input_frequency(
    event_times: ArrayLike,
    duration: float,
    *,
    window: float = 1.0,
    step: float | None = None,
    t0: float = 0.0,
) -> InputFrequency:
    """Input events per second in fixed or sliding windows, and the overall mean.

    Parameters
    ----------
    event_times : array_like of shape (E,)
        Time stamps of the input events, s (any order; events outside
        ``[t0, t0 + duration]`` are ignored).
    duration : float
        Trial duration, s (> 0).
    window : float, default=1.0
        Window length, s (> 0).
    step : float, optional
        Distance between window starts, s (> 0). Defaults to ``window`` (fixed,
        non-overlapping windows); smaller values give sliding windows.
    t0 : float, default=0.0
        Trial start time, s.

    Returns
    -------
    InputFrequency
        Per-window counts and rates (Hz) and the overall mean rate.

    Raises
    ------
    ValueError
        If ``duration``, ``window`` or ``step`` is not finite and positive, or an event
        time is NaN/inf.

    Examples
    --------
    >>> f = input_frequency([0.1, 0.2, 0.5, 1.0, 2.5], 3.0)
    >>> f.counts.tolist(), f.rate.tolist(), f.mean_rate
    ([3, 1, 1], [3.0, 1.0, 1.0], 1.6666666666666667)
    """
    ev = _as_times(event_times, "event_times")
    step = window if step is None else step
    for name, val in (("duration", duration), ("window", window), ("step", step)):
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"{name} must be finite and > 0 s, got {val}")
    if not np.isfinite(t0):
        raise ValueError(f"t0 must be finite, got {t0}")
    if duration < window:
        starts = np.array([float(t0)])
        ends = np.array([float(t0) + float(duration)])
    else:
        k = int(np.floor((duration - window) / step + _COUNT_TOL)) + 1
        if step == window:  # fixed windows tile exactly: each end is the next start
            edges = t0 + np.arange(k + 1) * step
            starts, ends = edges[:-1], edges[1:]
        else:
            starts = t0 + np.arange(k) * step
            ends = starts + window
    counts = np.searchsorted(ev, ends, side="left") - np.searchsorted(ev, starts, side="left")
    n = int(np.searchsorted(ev, t0 + duration, side="right") - np.searchsorted(ev, t0, "left"))
    return InputFrequency(
        window_start=starts,
        window_end=ends,
        counts=counts.astype(np.int64),
        rate=counts / (ends - starts),
        mean_rate=n / float(duration),
        n_events=n,
        duration=float(duration),
    )


@dataclass(frozen=True, eq=False)
class InputsPerStep:
    """Input events per walking step.

    Attributes
    ----------
    step_start : ndarray of shape (S,)
        Start of each step, s.
    step_end : ndarray of shape (S,)
        End of each step (exclusive), s.
    counts : ndarray of int of shape (S,)
        Events during each step, ``[step_start, step_end)``.
    mean : float
        Mean events per step (``counts.mean()``).
    """

    step_start: NDArray[np.float64]
    step_end: NDArray[np.float64]
    counts: NDArray[np.int64]
    mean: float

    @property
    def n_steps(self) -> int:
        """Number of steps S."""
        return int(self.counts.shape[0])


def inputs_per_step(event_times: ArrayLike, step_times: ArrayLike) -> InputsPerStep:
    """Input events per walking step.

    Parameters
    ----------
    event_times : array_like of shape (E,)
        Time stamps of the input events, s.
    step_times : array_like of shape (S + 1,)
        Strictly increasing step boundaries (e.g. touch-down instants), s; S + 1 boundaries
        delimit S steps. Events before the first or at/after the last boundary are not
        counted.

    Returns
    -------
    InputsPerStep
        Counts per step and their mean.

    Raises
    ------
    ValueError
        If there are fewer than 2 step times, they are not strictly increasing, or a time is
        NaN/inf.

    Examples
    --------
    >>> r = inputs_per_step([0.2, 0.4, 1.5, 2.9], [0.0, 1.0, 2.0, 3.0])
    >>> r.counts.tolist(), r.mean
    ([2, 1, 1], 1.3333333333333333)
    """
    ev = _as_times(event_times, "event_times")
    st = np.asarray(step_times, dtype=float)
    if st.ndim != 1 or st.shape[0] < 2:
        raise ValueError(f"need at least 2 step times (one step), got shape {st.shape}")
    if not np.all(np.isfinite(st)) or np.any(np.diff(st) <= 0):
        raise ValueError("step_times must be finite and strictly increasing")
    idx = np.searchsorted(ev, st, side="left")
    counts = np.diff(idx).astype(np.int64)
    return InputsPerStep(
        step_start=st[:-1].copy(),
        step_end=st[1:].copy(),
        counts=counts,
        mean=float(counts.mean()),
    )


def input_events(
    time: ArrayLike, stick: ArrayLike, *, tol: float = 0.0, include_first: bool = False
) -> NDArray[np.float64]:
    """Event times derived from a sampled stick: instants where the stick value changes.

    Parameters
    ----------
    time : array_like of shape (T,)
        Sample times, s.
    stick : array_like of shape (T,) or (T, q)
        Raw stick signal, stick units.
    tol : float, default=0.0
        A sample is an event when ``max_d |stick[t, d] - stick[t-1, d]| > tol``.
    include_first : bool, default=False
        Count the first sample as an event if it is non-zero (beyond ``tol``).

    Returns
    -------
    times : ndarray of shape (E,)
        Event times, s.

    Raises
    ------
    ValueError
        If the shapes disagree, ``tol`` < 0, or a value is NaN/inf.

    Examples
    --------
    >>> input_events([0.0, 0.1, 0.2, 0.3], [0.0, 0.5, 0.5, 0.2]).tolist()
    [0.1, 0.3]
    """
    t = np.asarray(time, dtype=float)
    u = np.asarray(stick, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    if t.ndim != 1 or u.ndim != 2 or u.shape[0] != t.shape[0]:
        raise ValueError(f"time (T,) and stick (T, q) disagree: {t.shape} vs {u.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
        raise ValueError("time and stick must be finite")
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol must be >= 0, got {tol}")
    if t.shape[0] == 0:
        return np.zeros(0)
    change = np.zeros(t.shape[0], dtype=bool)
    change[1:] = np.max(np.abs(np.diff(u, axis=0)), axis=1) > tol
    if include_first:
        change[0] = np.max(np.abs(u[0])) > tol
    return t[change]
