"""The belief of Eq. (10) over one dimension's grid, and Algorithm 1's draws."""

from __future__ import annotations

import numpy as np

from mpteleop.intent.config import IntentConfig


def prior(n: int, center: int | None, config: IntentConfig) -> np.ndarray:
    """The prior ``p(γ^n_{t+1} | γ_{t−m:t})`` over the ``n`` library indices.

    Gaussian (``prior_std`` grid steps) around the last executed index mixed with a uniform
    share; uniform when nothing was executed yet.
    """
    if center is None:
        return np.full(n, 1.0 / n)
    idx = np.arange(n)
    g = np.exp(-0.5 * ((idx - center) / config.prior_std) ** 2)
    g /= g.sum()
    return (1.0 - config.prior_uniform) * g + config.prior_uniform / n


def likelihood(predicted_reward: np.ndarray, config: IntentConfig) -> np.ndarray:
    """``ℓ_n = (max(R̂_n, 0) + floor)^β`` (non-finite predictions must be handled before)."""
    r = np.maximum(np.asarray(predicted_reward, dtype=float), 0.0)
    return (r + config.likelihood_floor) ** config.likelihood_power


def posterior(lik: np.ndarray, pri: np.ndarray, config: IntentConfig) -> np.ndarray:
    """``w ∝ ℓ ⊙ prior``, normalised, then mixed with ``belief_floor`` of uniform mass."""
    w = lik * pri
    total = w.sum()
    n = w.shape[0]
    if not np.isfinite(total) or total <= 0:
        w = np.full(n, 1.0 / n)
    else:
        w = w / total
    return (1.0 - config.belief_floor) * w + config.belief_floor / n


def moments(w: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """Mean and variance of the belief over ``values`` (N,)."""
    mean = float(np.dot(w, values))
    return mean, float(np.dot(w, (values - mean) ** 2))


def draw(w: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """Algorithm 1: draw the available set from the weights ``w``.

    K indices are drawn i.i.d. with replacement from ``w``; returns the distinct indices,
    sorted (the available set).
    """
    cdf = np.cumsum(w)
    cdf /= cdf[-1]
    picks = np.searchsorted(cdf, rng.random(k), side="right")
    return np.unique(np.minimum(picks, w.shape[0] - 1))
