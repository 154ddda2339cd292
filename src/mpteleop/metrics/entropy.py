"""Joystick steering entropy (Sect. 4.1, Eq. 17–18 of the paper).

The raw stick signal ``u`` is taken at the input rate (one sample per input period). The
second-order Taylor predictor

    û_t = u_{t-1} + (u_{t-1} - u_{t-2}) + ½((u_{t-1} - u_{t-2}) - (u_{t-2} - u_{t-3}))
        = 2.5 u_{t-1} - 2 u_{t-2} + 0.5 u_{t-3}

gives the prediction error ``e_t = u_t - û_t`` for t ≥ 3 (the first three samples have no
error). The errors are counted in 9 bins whose edges are ±0.5α, ±α, ±2.5α, ±5α; the outer
two bins are open-ended. ``α`` is the 90th percentile of ``|e|`` over one operator's
no-assistance (baseline) trials, see :func:`steering_alpha`. With ``n_i`` the count of bin
``i``, ``P_i = n_i / Σ n + ε`` (ε = 1e-6, not renormalised) and ``H = -Σ P_i log₉ P_i``.

Edge convention
---------------
Each bin is closed on the side nearer zero, so the binning depends only on ``|e|`` and the
sign of ``e`` and is mirror-symmetric (``e`` and ``-e`` land in mirrored bins):

===== ======================
bin   interval
===== ======================
0     (-∞, -5α)
1     [-5α, -2.5α)
2     [-2.5α, -α)
3     [-α, -0.5α)
4     [-0.5α, 0.5α]
5     (0.5α, α]
6     (α, 2.5α]
7     (2.5α, 5α]
8     (5α, ∞)
===== ======================

An error exactly equal to ``5α`` therefore lands in bin 7, one equal to ``-0.5α`` in bin 4.

Multi-dimensional sticks
------------------------
A signal of shape ``(T, q)`` is treated per dimension: every function returns one value per
column (``α`` of shape ``(q,)``, or a scalar broadcast to all columns). A 1-D signal of shape
``(T,)`` gives scalar results.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BIN_LABELS",
    "DEFAULT_EPSILON",
    "EDGE_FACTORS",
    "N_BINS",
    "SteeringEntropyResult",
    "bin_counts",
    "entropy_bin_edges",
    "entropy_from_counts",
    "error_bins",
    "prediction_error",
    "sample_at_rate",
    "steering_alpha",
    "steering_entropy",
    "steering_entropy_histogram",
]

#: Number of error bins.
N_BINS = 9
#: Positive bin edges in units of α (the negative edges mirror them).
EDGE_FACTORS = np.array([0.5, 1.0, 2.5, 5.0])
#: Padding ε added to every proportion, Eq. (18).
DEFAULT_EPSILON = 1e-6
#: Human-readable interval of each bin, index 0..8 (see the module docstring).
BIN_LABELS = (
    "(-inf, -5a)",
    "[-5a, -2.5a)",
    "[-2.5a, -a)",
    "[-a, -0.5a)",
    "[-0.5a, 0.5a]",
    "(0.5a, a]",
    "(a, 2.5a]",
    "(2.5a, 5a]",
    "(5a, inf)",
)
# α at or below this fraction of the baseline's largest |u| is rounding noise, i.e. zero.
_ALPHA_RTOL = 1e-10


def _as_signal(u: ArrayLike, name: str = "u") -> tuple[NDArray[np.float64], bool]:
    """Return ``u`` as a float array of shape (T, q) and whether it was 1-D."""
    a = np.asarray(u, dtype=float)
    if a.ndim == 1:
        a2 = a[:, None]
    elif a.ndim == 2:
        a2 = a
    else:
        raise ValueError(f"{name} must have shape (T,) or (T, q), got {a.shape}")
    if a2.shape[1] == 0:
        raise ValueError(f"{name} has no dimensions (shape {a.shape})")
    if not np.all(np.isfinite(a2)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a2, a.ndim == 1


def _as_alpha(alpha: ArrayLike, q: int) -> NDArray[np.float64]:
    """Validate ``alpha`` (scalar or (q,)) and broadcast it to shape (q,)."""
    a = np.asarray(alpha, dtype=float)
    if a.ndim > 1 or (a.ndim == 1 and a.shape[0] not in (1, q)):
        raise ValueError(f"alpha must be a scalar or have shape ({q},), got {a.shape}")
    a = np.broadcast_to(a, (q,))
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(
            f"alpha must be finite and > 0 in every dimension, got {a.tolist()} "
            "(alpha = 0 means the baseline signal had no prediction error)"
        )
    return a


def prediction_error(u: ArrayLike) -> NDArray[np.float64]:
    """Prediction error of the second-order Taylor predictor.

    Parameters
    ----------
    u : array_like of shape (T,) or (T, q)
        Raw stick signal, one sample per input period (stick units, e.g. normalised to
        [-1, 1]). Must be finite.

    Returns
    -------
    e : ndarray of shape (max(T - 3, 0),) or (max(T - 3, 0), q)
        ``e_t = u_t - (2.5 u_{t-1} - 2 u_{t-2} + 0.5 u_{t-3})`` for t = 3..T-1, in stick
        units. Empty when T ≤ 3. Computed from second differences,
        ``e_t = Δ²u_t - ½ Δ²u_{t-1}``, so a constant signal gives exactly 0 (a linear one
        exactly 0 when its samples are exact, else rounding noise).

    Raises
    ------
    ValueError
        If ``u`` has the wrong number of dimensions or contains NaN/inf, or the error
        overflows (values near the largest float).

    Examples
    --------
    >>> prediction_error([0.0, 1.0, 2.0, 3.0, 4.0])
    array([0., 0.])
    >>> prediction_error([0.0, 0.0, 0.0, 1.0])
    array([1.])
    """
    a, squeeze = _as_signal(u)
    if a.shape[0] <= 3:
        e = np.zeros((0, a.shape[1]))
    else:
        # Difference form of u_t - (2.5 u_{t-1} - 2 u_{t-2} + 0.5 u_{t-3}):
        # e_t = Δ²u_t - ½ Δ²u_{t-1}, exactly 0 for a constant signal in floating point.
        with np.errstate(over="ignore", invalid="ignore"):
            d2 = np.diff(a, n=2, axis=0)
            e = d2[1:] - 0.5 * d2[:-1]
        if not np.all(np.isfinite(e)):
            raise ValueError("the prediction error overflowed; rescale the signal")
    return e[:, 0] if squeeze else e


def entropy_bin_edges(alpha: ArrayLike) -> NDArray[np.float64]:
    """The 8 finite bin edges ``[-5, -2.5, -1, -0.5, 0.5, 1, 2.5, 5] · α``.

    Parameters
    ----------
    alpha : float or array_like of shape (q,)
        Error scale α > 0 (stick units), one per dimension.

    Returns
    -------
    edges : ndarray of shape (8,) or (q, 8)
        Edges in stick units, ascending; shape (8,) for a scalar ``alpha``.

    Examples
    --------
    >>> entropy_bin_edges(2.0)
    array([-10.,  -5.,  -2.,  -1.,   1.,   2.,   5.,  10.])
    """
    scalar = np.ndim(alpha) == 0
    a = _as_alpha(alpha, int(np.size(alpha)))
    factors = np.concatenate([-EDGE_FACTORS[::-1], EDGE_FACTORS])
    edges = a[:, None] * factors[None, :]
    return edges[0] if scalar else edges


def error_bins(errors: ArrayLike, alpha: ArrayLike) -> NDArray[np.intp]:
    """Bin index (0..8) of each prediction error; see the module docstring for the edges.

    Parameters
    ----------
    errors : array_like of shape (n,) or (n, q)
        Prediction errors (stick units). Must be finite.
    alpha : float or array_like of shape (q,)
        Error scale α > 0, broadcast over the columns of ``errors``.

    Returns
    -------
    bins : ndarray of int, same shape as ``errors``
        Bin index; 4 is the central bin ``[-0.5α, 0.5α]``. Each bin is closed on the side
        nearer zero.

    Raises
    ------
    ValueError
        If ``errors`` contains NaN/inf, or ``alpha`` is not finite and positive.

    Examples
    --------
    >>> error_bins([0.0, 0.5, 0.51, -1.0, -1.01, 5.0, 5.01], 1.0)
    array([4, 4, 5, 3, 2, 7, 8])
    """
    e, squeeze = _as_signal(errors, "errors")
    a = _as_alpha(alpha, e.shape[1])
    pos_edges = a[:, None] * EDGE_FACTORS[None, :]  # (q, 4)
    k = np.sum(np.abs(e)[:, :, None] > pos_edges[None, :, :], axis=-1)  # (n, q), 0..4
    bins = (N_BINS // 2 + np.sign(e).astype(np.intp) * k).astype(np.intp)
    return bins[:, 0] if squeeze else bins


def bin_counts(errors: ArrayLike, alpha: ArrayLike) -> NDArray[np.int64]:
    """Number of prediction errors in each of the 9 bins.

    Parameters
    ----------
    errors : array_like of shape (n,) or (n, q)
        Prediction errors (stick units). Must be finite.
    alpha : float or array_like of shape (q,)
        Error scale α > 0.

    Returns
    -------
    counts : ndarray of int of shape (9,) or (q, 9)
        ``counts[..., i]`` is the number of errors in bin ``i``.

    Examples
    --------
    >>> bin_counts([0.0, 0.1, 7.0], 1.0)
    array([0, 0, 0, 0, 2, 0, 0, 0, 1])
    """
    e, squeeze = _as_signal(errors, "errors")
    bins = error_bins(e, alpha)  # (n, q)
    q = e.shape[1]
    flat = (bins + N_BINS * np.arange(q)[None, :]).ravel()
    counts = np.bincount(flat, minlength=N_BINS * q).reshape(q, N_BINS).astype(np.int64)
    return counts[0] if squeeze else counts


def entropy_from_counts(
    counts: ArrayLike, *, epsilon: float = DEFAULT_EPSILON
) -> float | NDArray[np.float64]:
    """Entropy ``H = -Σ P_i log₉ P_i`` with ``P_i = n_i / Σ n + ε`` (Eq. 17–18).

    Parameters
    ----------
    counts : array_like of shape (9,) or (q, 9)
        Non-negative bin counts.
    epsilon : float, default=1e-6
        Padding ε ≥ 0 added to every proportion (not renormalised, as in the paper). With
        ``epsilon=0`` empty bins contribute 0 (the limit of ``p log p``).

    Returns
    -------
    H : float or ndarray of shape (q,)
        Entropy in base-9 units: 0 when every error is in one bin (up to the padding), 1 when
        the bins are equally filled. With the default ε the range is about
        [5e-5, 1 + 5e-6].

    Raises
    ------
    ValueError
        If the counts are negative, the last axis is not 9, a row sums to 0, or ``epsilon``
        is negative or not finite.

    Examples
    --------
    >>> float(entropy_from_counts([1] * 9, epsilon=0.0))
    1.0
    """
    c = np.asarray(counts, dtype=float)
    if c.ndim not in (1, 2) or c.shape[-1] != N_BINS:
        raise ValueError(f"counts must have shape (9,) or (q, 9), got {c.shape}")
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        raise ValueError("counts must be finite and non-negative")
    if not (np.isfinite(epsilon) and epsilon >= 0):
        raise ValueError(f"epsilon must be finite and >= 0, got {epsilon}")
    total = c.sum(axis=-1, keepdims=True)
    if np.any(total == 0):
        raise ValueError("no prediction errors to bin (a row of counts sums to 0)")
    p = c / total + epsilon
    plogp = np.zeros_like(p)
    np.multiply(p, np.log(p, out=np.zeros_like(p), where=p > 0), out=plogp, where=p > 0)
    h = -plogp.sum(axis=-1) / np.log(N_BINS)
    return float(h) if h.ndim == 0 else h


@dataclass(frozen=True, eq=False)
class SteeringEntropyResult:
    """Steering entropy of one trial with its histogram (for plots).

    Shapes are given for a (T, q) signal; a 1-D signal drops the ``q`` axis.

    Attributes
    ----------
    entropy : float or ndarray of shape (q,)
        ``H`` (base-9 units), Eq. (17).
    counts : ndarray of int of shape (q, 9)
        Errors per bin (bin intervals in :data:`BIN_LABELS`).
    proportions : ndarray of shape (q, 9)
        Padded proportions ``P_i = n_i / Σ n + ε``, Eq. (18).
    edges : ndarray of shape (q, 8)
        Finite bin edges, stick units.
    alpha : float or ndarray of shape (q,)
        Error scale α used, stick units.
    errors : ndarray of shape (T - 3, q)
        Prediction errors, stick units.
    epsilon : float
        Padding ε used.
    """

    entropy: float | NDArray[np.float64]
    counts: NDArray[np.int64]
    proportions: NDArray[np.float64]
    edges: NDArray[np.float64]
    alpha: float | NDArray[np.float64]
    errors: NDArray[np.float64]
    epsilon: float

    @property
    def n_errors(self) -> int:
        """Number of prediction errors (T - 3)."""
        return int(self.errors.shape[0])


def steering_entropy_histogram(
    u: ArrayLike, alpha: ArrayLike, *, epsilon: float = DEFAULT_EPSILON
) -> SteeringEntropyResult:
    """Steering entropy of a stick signal, with bin counts and proportions.

    Parameters
    ----------
    u : array_like of shape (T,) or (T, q)
        Raw stick signal at the input rate, stick units, T ≥ 4. Must be finite.
    alpha : float or array_like of shape (q,)
        Error scale α > 0 from the operator's baseline trials (:func:`steering_alpha`); a
        scalar is used for every dimension.
    epsilon : float, default=1e-6
        Padding ε of Eq. (18).

    Returns
    -------
    SteeringEntropyResult
        Entropy, counts, padded proportions, edges, α, errors and ε.

    Raises
    ------
    ValueError
        If ``u`` has fewer than 4 samples (no prediction error), contains NaN/inf, or
        ``alpha`` is not finite and positive.

    See Also
    --------
    steering_entropy : the entropy alone.
    """
    a, squeeze = _as_signal(u)
    if a.shape[0] < 4:
        raise ValueError(
            f"steering entropy needs at least 4 samples (3 to start the predictor), "
            f"got {a.shape[0]}"
        )
    al = _as_alpha(alpha, a.shape[1])
    e = prediction_error(a)
    counts = bin_counts(e, al)
    h = entropy_from_counts(counts, epsilon=epsilon)
    props = counts / counts.sum(axis=-1, keepdims=True) + epsilon
    edges = entropy_bin_edges(al)
    if squeeze:
        return SteeringEntropyResult(
            entropy=float(h[0]),
            counts=counts[0],
            proportions=props[0],
            edges=edges[0],
            alpha=float(al[0]),
            errors=e[:, 0],
            epsilon=float(epsilon),
        )
    return SteeringEntropyResult(
        entropy=h,
        counts=counts,
        proportions=props,
        edges=edges,
        alpha=al.copy(),
        errors=e,
        epsilon=float(epsilon),
    )


def steering_entropy(
    u: ArrayLike, alpha: ArrayLike, *, epsilon: float = DEFAULT_EPSILON
) -> float | NDArray[np.float64]:
    """Joystick steering entropy ``H`` of a stick signal (Eq. 17–18).

    Parameters
    ----------
    u : array_like of shape (T,) or (T, q)
        Raw stick signal at the input rate, stick units, T ≥ 4. Must be finite.
    alpha : float or array_like of shape (q,)
        Error scale α > 0 (:func:`steering_alpha`); a scalar is used for every dimension.
    epsilon : float, default=1e-6
        Padding ε of Eq. (18).

    Returns
    -------
    H : float or ndarray of shape (q,)
        Entropy in base-9 units, per dimension for a (T, q) signal.

    Raises
    ------
    ValueError
        If ``u`` has fewer than 4 samples, contains NaN/inf, or ``alpha`` is not finite and
        positive.

    Examples
    --------
    >>> u = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]   # errors 1, -1.5, 0.5, 0
    >>> round(steering_entropy(u, 1.0, epsilon=0.0), 6)   # bins 5, 2, 4, 4
    0.473197
    """
    return steering_entropy_histogram(u, alpha, epsilon=epsilon).entropy


def steering_alpha(
    baseline_signals: Sequence[ArrayLike], *, percentile: float = 90.0
) -> float | NDArray[np.float64]:
    """Error scale α: a percentile of ``|e|`` pooled over an operator's baseline trials.

    Parameters
    ----------
    baseline_signals : sequence of array_like, each of shape (T_k,) or (T_k, q)
        Raw stick signals (input rate, stick units) of the operator's no-assistance trials.
        All must have the same number of dimensions q. Signals with T_k ≤ 3 contribute no
        errors. Pass a single signal as ``[u]``.
    percentile : float, default=90.0
        Percentile in [0, 100] (NumPy's default linear interpolation).

    Returns
    -------
    alpha : float or ndarray of shape (q,)
        α in stick units; a float when every signal is 1-D.

    Raises
    ------
    TypeError
        If ``baseline_signals`` is an ndarray (ambiguous: wrap one signal in a list).
    ValueError
        If there are no signals or no prediction errors, the dimensions differ, a signal has
        NaN/inf, or α would be 0 in some dimension (a constant or linear baseline).
        α ≤ 1e-10 × max |u| of the baseline counts as 0 (floating-point rounding noise).

    Examples
    --------
    >>> float(steering_alpha([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]], percentile=100))
    2.5
    """
    if isinstance(baseline_signals, np.ndarray):
        raise TypeError("baseline_signals must be a sequence of signals; wrap one in a list")
    if not 0.0 <= percentile <= 100.0:
        raise ValueError(f"percentile must be in [0, 100], got {percentile}")
    if len(baseline_signals) == 0:
        raise ValueError("no baseline signals given")
    errs = []
    q: int | None = None
    all_1d = True
    for k, s in enumerate(baseline_signals):
        a, is_1d = _as_signal(s, f"baseline_signals[{k}]")
        all_1d &= is_1d
        if q is None:
            q = a.shape[1]
        elif a.shape[1] != q:
            raise ValueError(f"baseline_signals[{k}] has {a.shape[1]} dimensions, expected {q}")
        errs.append(prediction_error(a))
    e = np.concatenate(errs, axis=0)
    if e.shape[0] == 0:
        raise ValueError("baseline signals are too short: need at least 4 samples in one")
    alpha = np.percentile(np.abs(e), percentile, axis=0)
    scale = np.max(np.abs(np.concatenate([_as_signal(s)[0] for s in baseline_signals])), axis=0)
    if np.any(alpha <= _ALPHA_RTOL * scale):
        raise ValueError(
            f"alpha is 0 in dimension(s) {np.flatnonzero(alpha <= 0).tolist()}: the baseline "
            "has (almost) no prediction error there, so the entropy bins are undefined"
        )
    return float(alpha[0]) if all_1d else alpha


def sample_at_rate(
    time: ArrayLike, signal: ArrayLike, rate: float, *, t0: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sample a signal at a fixed rate with a zero-order hold (the value last recorded).

    Use it to obtain the stick "at the input rate" from a log recorded at a higher rate.

    Parameters
    ----------
    time : array_like of shape (T,)
        Non-decreasing sample times, s.
    signal : array_like of shape (T,) or (T, q)
        Signal at ``time`` (any unit).
    rate : float
        Sampling rate, Hz (> 0).
    t0 : float, optional
        First sampling instant, s; defaults to ``time[0]``.

    Returns
    -------
    t_s : ndarray of shape (S,)
        Sampling instants ``t0 + k / rate`` up to ``time[-1]``, s.
    x_s : ndarray of shape (S,) or (S, q)
        Value of the latest sample at or before each instant (a sample within 1e-9 s after
        an instant counts as at it, to absorb rounding of the time stamps).

    Raises
    ------
    ValueError
        If shapes disagree, ``time`` decreases, ``rate`` ≤ 0, or ``t0 < time[0]``.

    Examples
    --------
    >>> t, x = sample_at_rate([0.0, 0.05, 0.1, 0.15, 0.2], [0, 1, 2, 3, 4], 10.0)
    >>> t.tolist(), x.tolist()
    ([0.0, 0.1, 0.2], [0.0, 2.0, 4.0])
    """
    t = np.asarray(time, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.ndim != 1 or t.shape[0] == 0 or x.shape[0] != t.shape[0]:
        raise ValueError(f"time (T,) and signal (T, ...) disagree: {t.shape} vs {x.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError("time must be finite and non-decreasing")
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be > 0 Hz, got {rate}")
    start = float(t[0]) if t0 is None else float(t0)
    if start < t[0]:
        raise ValueError(f"t0 = {start} is before the first sample {t[0]}")
    n = int(np.floor((t[-1] - start) * rate + 1e-9)) + 1
    ts = start + np.arange(n) / rate
    idx = np.searchsorted(t, ts + 1e-9, side="right") - 1
    return ts, x[idx]
