"""Bézier polynomials of degree M on s ∈ [0, 1] and their first two derivatives."""

from __future__ import annotations

from functools import cache
from math import comb

import numpy as np


@cache
def _binomials(degree: int) -> tuple[np.ndarray, np.ndarray]:
    k = np.arange(degree + 1)
    return np.array([comb(degree, int(i)) for i in k], dtype=float), k.astype(float)


def bernstein(s: float, degree: int) -> np.ndarray:
    """Bernstein basis b_k(s) = C(M, k) s^k (1 − s)^(M − k), shape (M + 1,)."""
    binom, k = _binomials(degree)
    return binom * s**k * (1.0 - s) ** (degree - k)


def bezier(alpha: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, d/ds and d²/ds² of Bézier curves with coefficients ``alpha`` (n, M + 1).

    Evaluated at any real ``s`` (the polynomial extends outside [0, 1]). Returns three
    arrays of shape (n,). The derivative of a degree-M Bézier curve is the degree-(M−1)
    curve of ``M Δα``.
    """
    alpha = np.atleast_2d(np.asarray(alpha, dtype=float))
    m = alpha.shape[1] - 1
    if m < 2:
        raise ValueError("Bézier degree must be >= 2")
    d1 = m * np.diff(alpha, axis=1)
    d2 = (m - 1) * np.diff(d1, axis=1)
    return alpha @ bernstein(s, m), d1 @ bernstein(s, m - 1), d2 @ bernstein(s, m - 2)


def derivative_coefficients(alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients of the first and second derivative curves of ``alpha`` (n, M + 1)."""
    alpha = np.atleast_2d(np.asarray(alpha, dtype=float))
    m = alpha.shape[1] - 1
    d1 = m * np.diff(alpha, axis=1)
    return d1, (m - 1) * np.diff(d1, axis=1)


def bezier_with(
    alpha: np.ndarray, d1: np.ndarray, d2: np.ndarray, s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`bezier` with precomputed derivative coefficients (the fast path)."""
    m = alpha.shape[1] - 1
    return alpha @ bernstein(s, m), d1 @ bernstein(s, m - 1), d2 @ bernstein(s, m - 2)


def fit_bezier(s: np.ndarray, values: np.ndarray, degree: int) -> np.ndarray:
    """Least-squares Bézier fit with pinned end coefficients.

    Least-squares Bézier coefficients (n, degree + 1) through samples ``values`` (K, n)
    at ``s`` (K,), with the end coefficients pinned to the first and last samples.
    """
    s = np.asarray(s, dtype=float)
    values = np.asarray(values, dtype=float).reshape(len(s), -1)
    basis = np.stack([bernstein(float(x), degree) for x in s])  # (K, M+1)
    alpha = np.empty((values.shape[1], degree + 1))
    alpha[:, 0], alpha[:, -1] = values[0], values[-1]
    rhs = values - np.outer(basis[:, 0], alpha[:, 0]) - np.outer(basis[:, -1], alpha[:, -1])
    inner, *_ = np.linalg.lstsq(basis[:, 1:-1], rhs, rcond=None)
    alpha[:, 1:-1] = inner.T
    return alpha
