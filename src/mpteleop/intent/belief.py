"""The belief of Eq. (10) over one dimension's grid, and Algorithm 1's draws."""

from __future__ import annotations

import numpy as np

from mpteleop.intent.config import BeliefConfig


def prior(n: int, center: int | None, config: BeliefConfig) -> np.ndarray:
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


def tracked_prior(values: np.ndarray, mean: float, std: float) -> np.ndarray:
    """Gaussian prior (N,) around the forecast, normalised.

    ``mean`` and the standard deviation ``std`` (> 0) are in the units of ``values``.
    """
    if not (np.isfinite(mean) and np.isfinite(std) and std > 0):
        raise ValueError(f"mean must be finite and std > 0, got {mean}, {std}")
    g = np.exp(-0.5 * ((np.asarray(values, dtype=float) - mean) / std) ** 2)
    total = g.sum()
    if not total > 0:  # the forecast is far outside the grid: nearest value
        g = np.zeros(len(values))
        g[int(np.argmin(np.abs(np.asarray(values) - mean)))] = 1.0
        return g
    return g / total


def change_component(values: np.ndarray, mean: float, radius: float) -> np.ndarray | None:
    """Belief for a change of intent (N,), normalised.

    Density ∝ 1/|a − mean| on the candidates farther than ``radius`` from the forecast (as
    many draws per octave of distance); None when no candidate is that far.
    """
    d = np.abs(np.asarray(values, dtype=float) - mean)
    far = d > radius
    if not np.any(far):
        return None
    c = np.where(far, 1.0 / np.maximum(d, 1e-12), 0.0)
    return c / c.sum()


def likelihood(predicted_reward: np.ndarray, config: BeliefConfig) -> np.ndarray:
    """``ℓ_n = (max(R̂_n, 0) + floor)^β`` (non-finite predictions must be handled before)."""
    r = np.maximum(np.asarray(predicted_reward, dtype=float), 0.0)
    return (r + config.likelihood_floor) ** config.likelihood_power


def posterior(lik: np.ndarray, pri: np.ndarray, config: BeliefConfig) -> np.ndarray:
    """``w ∝ ℓ ⊙ prior``, normalised, then mixed with ``floor`` of uniform mass."""
    w = lik * pri
    total = w.sum()
    n = w.shape[0]
    if not np.isfinite(total) or total <= 0:
        w = np.full(n, 1.0 / n)
    else:
        w = w / total
    return (1.0 - config.floor) * w + config.floor / n


def moments(w: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """Mean and variance of the belief over ``values`` (N,)."""
    mean = float(np.dot(w, values))
    return mean, float(np.dot(w, (values - mean) ** 2))


def draw(w: np.ndarray, k: int, rng: np.random.Generator, method: str = "iid") -> np.ndarray:
    """Algorithm 1: draw the available set from the weights ``w``.

    Returns the distinct drawn indices, sorted. ``method="iid"``: K draws with replacement
    (the paper). ``"systematic"``: one uniform offset ``u₀ ~ U[0, 1/K)`` and the K quantiles
    ``u₀ + j/K`` of the belief (low-variance resampling: each index is drawn ⌊K w_n⌋ or
    ⌈K w_n⌉ times, the same expectation K w_n).
    """
    cdf = np.cumsum(w)
    cdf /= cdf[-1]
    if method == "iid":
        u = rng.random(k)
    elif method == "systematic":
        u = (rng.random() + np.arange(k)) / k
    else:
        raise ValueError(f"method must be 'iid' or 'systematic', got {method!r}")
    picks = np.searchsorted(cdf, u, side="right")
    return np.unique(np.minimum(picks, w.shape[0] - 1))
