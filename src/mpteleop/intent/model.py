"""Per-dimension intent: the reward regression, the belief and its diagnostics.

filterpy-style verbs: :meth:`DimensionIntent.update` learns from the operator's raw input
(evidence about the candidates of the previous decision); :meth:`DimensionIntent.predict`
turns the features of the next candidates into the belief ``w`` (N,).
"""

from __future__ import annotations

import numpy as np

from mpteleop.actions import ActionGrid
from mpteleop.intent import belief as B
from mpteleop.intent.config import IntentConfig
from mpteleop.intent.reward import RewardModel, training_targets


class DimensionIntent:
    """Intent over one input dimension (the paper assumes conditional independence).

    Attributes
    ----------
    w : ndarray of shape (N,)
        Current belief over the dimension's grid (uniform before any input).
    predicted_reward : ndarray of shape (N,)
        Last R̂ (NaN where the model failed).
    fallbacks : int
        Steps whose prediction was not finite (model reset, previous belief kept).
    """

    def __init__(self, grid: ActionGrid, config: IntentConfig) -> None:
        self.grid = grid
        self.config = config
        self.reward = RewardModel(config)
        self.w = np.full(grid.n, 1.0 / grid.n)
        self.predicted_reward = np.zeros(grid.n)
        self.fallbacks = 0
        self._features: np.ndarray | None = None
        self._sigma = config.sigma_r * grid.normalized_step if grid.n > 1 else 1.0

    def update(self, raw_input: float) -> bool:
        """Train on (features of the last candidates, reward targets around ``raw_input``).

        Returns False (and learns nothing) when there are no pending features or the
        input is not finite.
        """
        if self._features is None or not np.isfinite(raw_input):
            return False
        targets = training_targets(self.grid.normalized_values, float(raw_input), self._sigma)
        self.reward.update(self._features, targets)
        return True

    def predict(self, features: np.ndarray, last_index: int | None) -> np.ndarray:
        """Belief over the next candidates given their features (N, Q)."""
        if features.shape[0] != self.grid.n:
            raise ValueError(
                f"expected features for {self.grid.n} candidates, got {features.shape}"
            )
        r_hat = self.reward.predict(features)
        self.predicted_reward = r_hat
        self._features = features
        if not np.all(np.isfinite(r_hat)):
            self.fallbacks += 1
            return self.w
        lik = B.likelihood(r_hat, self.config)
        pri = B.prior(self.grid.n, last_index, self.config)
        self.w = B.posterior(lik, pri, self.config)
        return self.w

    def moments(self) -> tuple[float, float]:
        """Belief mean and variance in stick units."""
        return B.moments(self.w, self.grid.normalized_values)
