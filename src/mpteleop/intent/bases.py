"""Reward bases of Sect. 3.2.1 (Eq. 11–14), vectorised over the N candidates of one step.

All functions are pure NumPy. Shapes: N candidates, m history steps, S path samples.
Actions are in normalised stick units; positions in m.
"""

from __future__ import annotations

import numpy as np

from mpteleop.intent._distance_kernel import MAX_SAMPLES, distance_error_kernel

#: Below this chord length (m) the orthogonality ratio is undefined; the basis is 0 there.
MIN_CHORD = 1e-9


def smoothness(history_actions: np.ndarray, candidate_actions: np.ndarray) -> np.ndarray:
    """Eq. (11): ``Σ_{j=t-m+1}^{t+1} ‖a_j − a_{j−1}‖₁`` with ``a_{t+1}`` = each candidate.

    Parameters
    ----------
    history_actions : ndarray of shape (m + 1, q) or (m + 1,)
        Executed actions ``a_{t−m} … a_t`` (oldest first); at least one row.
    candidate_actions : ndarray of shape (N, q) or (N,)
        Candidate actions ``a_{t+1}``.

    Returns
    -------
    ndarray of shape (N,)
    """
    hist = np.asarray(history_actions, dtype=float)
    cand = np.asarray(candidate_actions, dtype=float)
    if hist.ndim == 1:
        hist = hist[:, None]
    if cand.ndim == 1:
        cand = cand[:, None]
    if hist.shape[0] < 1 or hist.shape[1] != cand.shape[1]:
        raise ValueError(
            f"history (m+1, q) and candidates (N, q) must agree in q; got {hist.shape}, "
            f"{cand.shape}"
        )
    past = np.abs(np.diff(hist, axis=0)).sum()
    return past + np.abs(cand - hist[-1]).sum(axis=1)


def orthogonality(p_old: np.ndarray, p_now: np.ndarray, p_next: np.ndarray) -> np.ndarray:
    """Eq. (12), the orthogonality of candidate end points, with the corrected sign.

    ``(‖p_t − p_{t−m}‖ + ‖p_{t+1} − p_t‖) / ‖p_{t+1} − p_{t−m}‖ − 1``.

    0 for a straight continuation, growing with turning (triangle inequality: ≥ 0). The
    paper prints a minus sign in the numerator, which does not vanish on a straight line;
    we read it as a typo. Where the chord ``‖p_{t+1} − p_{t−m}‖`` vanishes (no motion, or an
    exact reversal) the ratio is undefined: 0 is returned when the path has zero length
    too (no motion, no turning) and ``inf`` is never returned — see :func:`bounded`.

    Parameters
    ----------
    p_old, p_now : ndarray of shape (3,)
        End points ``p_{t−m}`` and ``p_t`` of executed primitives, m.
    p_next : ndarray of shape (N, 3)
        Candidate end points ``p_{t+1}``.

    Returns
    -------
    ndarray of shape (N,)
        The ratio minus one; where the chord < MIN_CHORD but the path is longer, the value
        for a full reversal of that path length is capped at ``1 / MIN_CHORD``-free
        ``path / MIN_CHORD`` clipped to 1e9.
    """
    p_old = np.asarray(p_old, dtype=float).reshape(3)
    p_now = np.asarray(p_now, dtype=float).reshape(3)
    p_next = np.asarray(p_next, dtype=float).reshape(-1, 3)
    path = np.linalg.norm(p_now - p_old) + np.linalg.norm(p_next - p_now, axis=1)
    chord = np.linalg.norm(p_next - p_old, axis=1)
    out = np.zeros(p_next.shape[0])
    ok = chord >= MIN_CHORD
    out[ok] = path[ok] / chord[ok] - 1.0
    bad = ~ok & (path >= MIN_CHORD)
    out[bad] = 1e9
    return np.maximum(out, 0.0)


def bounded(ratio_minus_one: np.ndarray) -> np.ndarray:
    """Map the orthogonality value ``ρ − 1 ∈ [0, ∞)`` to ``1 − 1/ρ ∈ [0, 1)`` (monotone)."""
    x = np.asarray(ratio_minus_one, dtype=float)
    return x / (1.0 + x)


def time_cost(v_x: np.ndarray, v_min: float = 0.05) -> np.ndarray:
    """Eq. (13): ``1 / v_x``, guarded against division by zero.

    Computed as ``1 / max(|v_x|, v_min)`` (s/m), so a stop or a reversal does not divide by
    zero.
    """
    if not v_min > 0:
        raise ValueError(f"v_min must be > 0, got {v_min}")
    return 1.0 / np.maximum(np.abs(np.asarray(v_x, dtype=float)), v_min)


def distance_error(paths: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Eq. (14): ``Σ_{i=2}^{S} ½(‖p_i − p_{i−1}‖ + ‖q_i − q_{i−1}‖) ‖p_i − q_i‖`` (m²).

    Parameters
    ----------
    paths : ndarray of shape (N, S, 3)
        Sampled candidate paths ``p_1 … p_S``.
    reference : ndarray of shape (S, 3)
        The matching stretch of the reference ``q_1 … q_S``.

    Returns
    -------
    ndarray of shape (N,)
        Approximate area between each candidate and the reference (0 for S < 2).
    """
    paths = np.asarray(paths, dtype=float)
    ref = np.asarray(reference, dtype=float)
    if paths.ndim != 3 or ref.shape != paths.shape[1:]:
        raise ValueError(
            f"paths (N, S, 3) and reference (S, 3) must agree; got {paths.shape}, {ref.shape}"
        )
    if paths.shape[1] < 2:
        return np.zeros(paths.shape[0])
    if paths.shape[1] <= MAX_SAMPLES and paths.shape[2] == 3:
        out = np.empty(paths.shape[0])
        distance_error_kernel(np.ascontiguousarray(paths), np.ascontiguousarray(ref), out)
        return out
    dp = np.linalg.norm(np.diff(paths, axis=1), axis=2)  # (N, S-1)
    dq = np.linalg.norm(np.diff(ref, axis=0), axis=1)  # (S-1,)
    gap = np.linalg.norm(paths[:, 1:] - ref[None, 1:], axis=2)  # (N, S-1)
    return np.sum(0.5 * (dp + dq[None]) * gap, axis=1)
