"""Compiled kernels of the path preview (:mod:`mpteleop.intent.preview`).

Profiling: one reading cost ≈ 0.25 ms in NumPy, nearly all array set-up for arrays of 5–7
elements. The kernels do the same arithmetic in the same order: dot products are summed in
two interleaved partial sums (even and odd terms) added at the end, which is how NumPy's
``einsum`` sums contractions of up to 7 terms (fits of up to 5 look-ahead distances, the
default), so results equal the NumPy formulation there (tested with a tolerance; equal to
the bit on the NumPy this was written with). With more weights NumPy sums differently
and results differ from it in the last bits (relative 1e-16 to 1e-13).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _dot(a, b):
    """Σ a_i b_i: even and odd terms in two partial sums, added at the end."""
    n = a.shape[0]
    if n == 0:
        return 0.0
    even = a[0] * b[0]
    if n == 1:
        return even
    odd = a[1] * b[1]
    for i in range(2, n):
        if i % 2 == 0:
            even += a[i] * b[i]
        else:
            odd += a[i] * b[i]
    return even + odd


@njit(cache=True)
def rls_update(w, P, x, y, lam, cap, use, errors):
    """One forgetting-least-squares step of m fits (see ``ForgettingLeastSquares.update``).

    ``w`` (m, p) and ``P`` (m, p, p) are updated in place where ``use`` (m,) is True;
    ``errors`` (m,) receives y − x·w before the update (NaN where not used).
    """
    m, p = w.shape
    px = np.empty(p)
    gain = np.empty(p)
    new_p = np.empty((p, p))
    for i in range(m):
        e = y - _dot(w[i], x[i])
        errors[i] = e if use[i] else math.nan
        if not use[i]:
            continue
        for a in range(p):
            px[a] = _dot(P[i, a], x[i])
        denom = lam + _dot(x[i], px)
        for a in range(p):
            gain[a] = px[a] / denom
        for a in range(p):
            for b in range(p):
                new_p[a, b] = (P[i, a, b] - gain[a] * px[b]) / lam
        for a in range(p):
            w[i, a] = w[i, a] + gain[a] * e
        trace = 0.0
        for a in range(p):
            for b in range(p):
                P[i, a, b] = 0.5 * (new_p[a, b] + new_p[b, a])  # keep it symmetric
            trace = P[i, a, a] if a == 0 else trace + P[i, a, a]
        if trace > cap:
            scale = cap / trace
            for a in range(p):
                for b in range(p):
                    P[i, a, b] *= scale


@njit(cache=True)
def pair_rows(times, rows, t, lags, max_gap, out, have):
    """For each lag τ_j, the newest row made at a time ≤ t − τ_j (+1e-9) into ``out[j]``.

    ``times`` (n,) non-decreasing, ``rows`` (n, r). A row older than τ_j + ``max_gap``
    lies across a gap in the readings and is not paired (``have[j]`` False).
    """
    for j in range(lags.shape[0]):
        i = np.searchsorted(times, t - lags[j] + 1e-9, side="right") - 1
        have[j] = i >= 0 and t - times[i] <= lags[j] + max_gap
        if have[j]:
            out[j] = rows[i]
        else:
            out[j] = 0.0


@njit(cache=True)
def turn_rates(ahead, pos, cos_yaw, sin_yaw, speed, lookaheads, omega_max, out):
    """Preview turn rates (see ``preview_features``) into ``out`` (L,), stick units.

    ``ahead`` (L, 3) the path points L ahead, ``pos`` (3,) the vehicle, m.
    """
    for i in range(lookaheads.shape[0]):
        rel0 = ahead[i, 0] - pos[0]
        rel1 = ahead[i, 1] - pos[1]
        xb = cos_yaw * rel0 + sin_yaw * rel1
        yb = -sin_yaw * rel0 + cos_yaw * rel1
        d = math.hypot(xb, yb)
        if d > 1e-3:
            half = 0.5 * lookaheads[i]
            d_floor = d if d >= half else half
            rate = 2.0 * abs(speed) * yb / (d * d_floor)
        else:
            rate = 0.0
        out[i] = rate / omega_max


@njit(cache=True)
def score_lags(sse, weight, counts, e_path, e_full, have, discount):
    """Discounted squared prequential errors of the paired lags; the best lag's index.

    ``sse`` (2, m): path-only and full fits, ``weight`` (m,) the discounted counts,
    ``counts`` (m,) the readings per lag, updated in place where ``have`` (m,) is True.
    The best lag has the smallest discounted mean path-only error (the first on ties).
    """
    best = -1
    best_mse = math.inf
    for j in range(have.shape[0]):
        if have[j]:
            sse[0, j] = discount * sse[0, j] + e_path[j] ** 2
            sse[1, j] = discount * sse[1, j] + e_full[j] ** 2
            weight[j] = discount * weight[j] + 1.0
            counts[j] += 1
        mse = sse[0, j] / weight[j] if weight[j] > 0 else math.inf
        if best < 0 or mse < best_mse:
            best = j
            best_mse = mse
    return best
