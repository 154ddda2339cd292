"""Compiled kernel of the distance basis (Eq. 14), :func:`mpteleop.intent.bases.distance_error`.

Profiling: 101 candidates × 10 samples cost ≈ 75 µs in NumPy, nearly all temporaries. The
kernel sums as NumPy does (each 3-vector norm term by term; the sum over samples by
NumPy's pairwise summation: sequential below 8 terms, 8 partial sums up to 128 terms), so
its results equal the NumPy formulation (tested with a tolerance; equal to the bit on the
NumPy this was written with). It takes at most :data:`MAX_SAMPLES` samples per path
(NumPy splits longer sums in halves; the caller uses NumPy there).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Longest sampled path the kernel takes (129 samples: 128 terms).
MAX_SAMPLES = 129


@njit(cache=True)
def _pairwise_sum(a, lo, n):
    """Σ a[lo : lo + n] in NumPy's pairwise order, n ≤ 128.

    No recursion for longer sums: numba's on-disk cache cannot hold recursive functions.
    """
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    if n > 128:
        raise ValueError("at most 128 terms")
    r = np.empty(8)
    for j in range(8):
        r[j] = a[lo + j]
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True, inline="always")
def _norm3(x0, x1, x2):
    return math.sqrt((x0 * x0 + x1 * x1) + x2 * x2)


@njit(cache=True)
def distance_error_kernel(paths, ref, out):
    """``out[k] = Σ_i ½(‖p_i − p_{i−1}‖ + ‖q_i − q_{i−1}‖) ‖p_i − q_i‖`` for paths (N, S, 3).

    3-D points only, 2 ≤ S ≤ :data:`MAX_SAMPLES` (the caller checks: no bounds checks).
    """
    n, s, _ = paths.shape
    dq = np.empty(s - 1)
    terms = np.empty(s - 1)
    for i in range(s - 1):
        dq[i] = _norm3(
            ref[i + 1, 0] - ref[i, 0], ref[i + 1, 1] - ref[i, 1], ref[i + 1, 2] - ref[i, 2]
        )
    for k in range(n):
        for i in range(s - 1):
            dp = _norm3(
                paths[k, i + 1, 0] - paths[k, i, 0],
                paths[k, i + 1, 1] - paths[k, i, 1],
                paths[k, i + 1, 2] - paths[k, i, 2],
            )
            gap = _norm3(
                paths[k, i + 1, 0] - ref[i + 1, 0],
                paths[k, i + 1, 1] - ref[i + 1, 1],
                paths[k, i + 1, 2] - ref[i + 1, 2],
            )
            terms[i] = 0.5 * (dp + dq[i]) * gap
        out[k] = _pairwise_sum(terms, 0, s - 1)
