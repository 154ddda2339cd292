"""The reference LWPR test problem ("cross", Vijayakumar et al. 2005).

For tests, benchmarks and users who want to reproduce the reference accuracy.
"""

from __future__ import annotations

import numpy as np


def cross(X: np.ndarray) -> np.ndarray:
    """``max(exp(−10 x1²), exp(−50 x2²), 1.25 exp(−5 (x1² + x2²)))`` for X (n, 2)."""
    x1, x2 = X[:, 0], X[:, 1]
    return np.maximum.reduce(
        [np.exp(-10 * x1**2), np.exp(-50 * x2**2), 1.25 * np.exp(-5 * (x1**2 + x2**2))]
    )


def cross_problem(seed: int = 0, n: int = 500, noise: float = 0.1, grid: int = 41):
    """Training set on U[−1, 1]² with N(0, noise²) noise and the noise-free test grid.

    Returns ``(rng, X (n, 2), y (n,), G (grid², 2), y_grid (grid²,))``; ``rng`` is the
    generator that drew the data (use it to reshuffle epochs).
    """
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 2))
    y = cross(X) + rng.normal(0, noise, size=n)
    g = np.linspace(-1, 1, grid)
    G = np.column_stack([np.tile(g, grid), np.repeat(g, grid)])
    return rng, X, y, G, cross(G)
