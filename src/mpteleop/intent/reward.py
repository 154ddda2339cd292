"""The reward regression of Sect. 3.2.2: LWPR over the bases, in three modes.

* ``rolling`` (paper): a queue of l models; every model is trained with each step's data;
  at each input the oldest (it has seen the last l steps) predicts and is replaced by a
  fresh one.
* ``global`` (paper): one persistent model (single intent).
* ``selective`` (ours, default): the global model *and* the rolling queue; the model that
  predicts is the one whose recent predictions explained the operator's raw inputs best
  (discounted predictive log score). A steady intent is served by the long-memory model;
  after a change of intent the young queue models, trained only on the new inputs, win
  within a few inputs (retention of control). See docs/intent.md for the measurements.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from mpteleop.intent.config import IntentConfig
from mpteleop.lwpr import LWPR


def training_targets(grid_values: np.ndarray, raw_input: float, sigma: float) -> np.ndarray:
    """``r_n = exp(−(a_n − u)² / (2σ²))`` (N,), everything in stick units."""
    return np.exp(-0.5 * ((np.asarray(grid_values) - raw_input) / sigma) ** 2)


def _fitted(model: LWPR) -> bool:
    return getattr(model, "n_features_in_", None) is not None


class RewardModel:
    """LWPR estimate of the operator's reward as a function of the bases.

    Attributes
    ----------
    models : list of LWPR
        The pool: ``[global]``, the queue (oldest first), or ``[global, *queue]``.
    scores : ndarray
        Discounted predictive log scores of the pool (``selective`` mode).
    chosen : int
        Pool index of the model that predicted last.
    resets : int
        Models replaced because they predicted a non-finite value.
    """

    def __init__(self, config: IntentConfig) -> None:
        self.config = config
        rc = config.reward
        self._template = LWPR(**rc.lwpr.kwargs(), max_rfs=rc.max_rfs)
        self.global_model = self._template.clone() if rc.mode != "rolling" else None
        self.queue: deque[LWPR] = deque(
            self._template.clone() for _ in range(rc.queue_length if rc.mode != "global" else 0)
        )
        n = len(self.models)
        self.scores = np.zeros(n)
        self._last_pred: list[np.ndarray] | None = None
        self.chosen = 0
        self.resets = 0

    @property
    def models(self) -> list[LWPR]:
        """The pool: ``[global]``, the queue (oldest first), or ``[global, *queue]``."""
        return ([self.global_model] if self.global_model is not None else []) + list(self.queue)

    def update(self, features: np.ndarray, targets: np.ndarray) -> None:
        """Score the pool on the new evidence, then train every model.

        ``features`` (N, Q), ``targets`` (N,) in [0, 1], peaked at the raw input.
        """
        if self._last_pred is not None and self.config.reward.mode == "selective":
            self.scores = self.config.reward.score_discount * self.scores + np.array(
                [self._log_score(p, targets) for p in self._last_pred]
            )
        for model in self.models:
            model.partial_fit(features, targets)

    def _log_score(self, pred: np.ndarray, targets: np.ndarray) -> float:
        """Log of the (normalised, floored) predicted reward mass where the targets are."""
        floor = self.config.belief.likelihood_floor
        lik = np.maximum(pred, 0.0) + floor
        if not np.all(np.isfinite(lik)):
            return float(np.log(floor))
        return float(np.log(np.dot(lik / lik.sum(), targets / targets.sum())))

    def predict(self, features: np.ndarray) -> np.ndarray:
        """R̂ (N,) from the predicting model (untrained models predict 0).

        NaN if that model failed (it is then replaced by a fresh one, counted in
        :attr:`resets`).

        Afterwards the queue rolls (rolling and selective modes): its oldest model retires
        and a fresh one joins (scores and stored predictions roll with it).
        """
        cfg = self.config.reward
        n = features.shape[0]
        models = self.models
        if cfg.mode == "selective":
            preds = [self._predict_one(m, features) for m in models]
            # the longest-memory model (pool order: global, then the queue oldest first)
            # whose score is within switch_margin of the best: a young model must explain
            # the recent inputs clearly better before it takes over
            ok = np.flatnonzero(self.scores >= self.scores.max() - cfg.switch_margin)
            self.chosen = int(ok[0])
        else:
            self.chosen = 0
            preds = [self._predict_one(models[0], features)]
        pred = preds[self.chosen]
        failed = not np.all(np.isfinite(pred))
        if failed:
            self.resets += 1
            self._replace(self.chosen)
            preds[self.chosen] = np.zeros(n)
        if cfg.mode != "global":
            off = 1 if self.global_model is not None else 0
            self.queue.popleft()
            self.queue.append(self._template.clone())
            if cfg.mode == "selective":
                fresh = float(self.scores[off:].min())
                self.scores = np.concatenate([self.scores[:off], self.scores[off + 1 :], [fresh]])
                preds = preds[:off] + preds[off + 1 :] + [np.zeros(n)]
        self._last_pred = preds if cfg.mode == "selective" else None
        return np.full(n, np.nan) if failed else pred

    def _replace(self, index: int) -> None:
        """Put a fresh model at pool position ``index``."""
        if self.global_model is not None and index == 0:
            self.global_model = self._template.clone()
        else:
            self.queue[index - (1 if self.global_model is not None else 0)] = self._template.clone()

    @staticmethod
    def _predict_one(model: LWPR, features: np.ndarray) -> np.ndarray:
        if not _fitted(model):
            return np.zeros(features.shape[0])
        return np.asarray(model.predict(features), dtype=float).reshape(-1)

    @property
    def n_rfs(self) -> int:
        """Receptive fields of the model chosen last."""
        models = self.models
        model = models[min(self.chosen, len(models) - 1)]
        return model.n_rfs if _fitted(model) else 0
