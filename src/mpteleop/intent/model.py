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
from mpteleop.intent.gate import ReversionGate
from mpteleop.intent.reward import RewardModel, training_targets
from mpteleop.intent.tracker import Forecast, TrendTracker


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
    tracker : TrendTracker
        Forecast of the raw input (used by the ``tracked`` prior and the forecast basis).
    forecast : Forecast or None
        The forecast the last belief was built from (stick units).
    gate : ReversionGate or None
        With ``gate.kind="reversion"``: how far the band at the forecast is opened.
    gate_opening : float
        The opening g mixed into the last belief (0 without the gate).
    """

    def __init__(self, grid: ActionGrid, config: IntentConfig) -> None:
        self.grid = grid
        self.config = config
        self.reward = RewardModel(config)
        self.w = np.full(grid.n, 1.0 / grid.n)
        self.predicted_reward = np.zeros(grid.n)
        self.fallbacks = 0
        self._features: np.ndarray | None = None
        self._sigma = config.reward.sigma_r * grid.normalized_step if grid.n > 1 else 1.0
        step = grid.normalized_step if grid.n > 1 else 1.0
        self._step = step
        self.tracker = TrendTracker(
            process_noise=config.tracker.process_noise,
            change_threshold=config.tracker.change_threshold,
            noise_window=config.tracker.noise_window,
            noise_floor=config.tracker.noise_floor_steps * step,
            score_discount=config.tracker.discount,
            switch_margin=config.tracker.margin,
        )
        self.forecast: Forecast | None = None
        self.changed = False
        self.gate: ReversionGate | None = None
        gc = config.gate
        if gc.kind == "reversion" and config.belief.prior == "tracked":  # gates that prior
            lo, hi = gc.reversion
            self.gate = ReversionGate(
                horizon=gc.horizon,
                discount=gc.discount,
                open_below=lo,
                closed_above=hi,
                prior_weight=gc.prior_weight * step**2,
                cap=gc.cap_steps * step,
                prior_reversion=gc.prior_reversion,
                sparse=gc.sparse,
            )
        self.gate_opening = 0.0
        # the narrow band's interval and change radius of the last belief (the gate's clip)
        self._band: tuple[float, float, float, float] | None = None

    def _gate_observe(self, t: float, raw_input: float) -> None:
        """Give the gate the reading and the clip the last band would have applied to it."""
        if self.gate is None:
            return
        band = None
        if self._band is not None:
            lo, hi, centre, radius = self._band
            if abs(raw_input - centre) <= radius:  # beyond: a change draw takes it unclipped
                band = (lo, hi)
        self.gate.observe(t, raw_input, band)

    def observe(self, t: float, raw_input: float) -> None:
        """Feed a reading to the tracker only (a held stick between input events)."""
        if np.isfinite(raw_input):
            self._gate_observe(t, raw_input)
            self.changed = self.tracker.update(t, raw_input)

    def update(self, raw_input: float, t: float | None = None) -> bool:
        """Learn from the raw input.

        Trains on (features of the last candidates, reward targets around ``raw_input``);
        with ``t`` (s) the tracker takes the input too.

        Returns False (and the reward model learns nothing) when there are no pending
        features or the input is not finite.
        """
        if not np.isfinite(raw_input):
            return False
        if t is not None:
            self._gate_observe(t, raw_input)
            self.changed = self.tracker.update(t, raw_input)
        if self._features is None:
            return False
        targets = training_targets(self.grid.normalized_values, float(raw_input), self._sigma)
        self.reward.update(self._features, targets)
        return True

    def next_forecast(self, horizon: float) -> Forecast | None:
        """The tracker's forecast ``horizon`` s after its last input (None before any)."""
        if not self.tracker.started:
            return None
        return self.tracker.forecast(horizon)

    def predict(
        self, features: np.ndarray, last_index: int | None, forecast: Forecast | None = None
    ) -> np.ndarray:
        """Belief over the next candidates given their features (N, Q).

        With the ``tracked`` prior and a ``forecast``: prior = Gaussian at the forecast
        (its intent standard deviation, at least ``prior_min_steps``), posterior mixed with
        ``change_mass`` of :func:`~mpteleop.intent.belief.change_component` beyond
        ``tracker.change_threshold`` predictive standard deviations; with ``gate.kind="reversion"``
        then mixed with the gate's opening (:func:`opening_window`).
        """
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
        cfg = self.config.belief
        lik = B.likelihood(r_hat, cfg)
        values = self.grid.normalized_values
        self.forecast = forecast
        if cfg.prior == "tracked" and forecast is not None:
            if cfg.prior_width == "gain":  # spread of the Kalman update f + K (u − f)
                spread = forecast.intent_var / np.sqrt(forecast.predictive_var)
            else:
                spread = cfg.prior_scale * np.sqrt(forecast.intent_var)
            std = max(spread, cfg.prior_min_steps * self._step)
            pri = B.tracked_prior(values, forecast.mean, std)
            w = lik * pri
            total = w.sum()
            w = w / total if np.isfinite(total) and total > 0 else pri
            # Eq. (16) picks the nearest offered primitive: an input midway between the band
            # at the forecast and the first change draw goes to the draw, so the change
            # region starts at 2k predictive std (inputs within k std stay with the band)
            radius = 2.0 * self.config.tracker.change_threshold * np.sqrt(forecast.predictive_var)
            far = B.change_component(values, forecast.mean, radius)
            if far is not None and cfg.change_mass > 0:
                w = (1.0 - cfg.change_mass) * w + cfg.change_mass * far
            n = w.shape[0]
            self._band = None
            self.gate_opening = 0.0
            if self.gate is not None and forecast.model >= 0:  # a trend forecast
                k = self.config.sampling.n_samples or n  # draws
                self._band = band_interval(w, values, k, forecast.mean, radius)
                g = self.gate_opening = self.gate.opening
                if g > 0.0:
                    window = opening_window(values, forecast.mean, g * g, k)
                    w = (1.0 - g) * w + g * window
            self.w = (1.0 - cfg.floor) * w + cfg.floor / n
            return self.w
        pri = B.prior(self.grid.n, last_index, cfg)
        self.w = B.posterior(lik, pri, cfg)
        return self.w

    def moments(self) -> tuple[float, float]:
        """Belief mean and variance in stick units."""
        return B.moments(self.w, self.grid.normalized_values)


def band_interval(
    w: np.ndarray, values: np.ndarray, k: int, centre: float, radius: float
) -> tuple[float, float, float, float] | None:
    """The band the draws offer around the forecast, as the gate's clip.

    (lo, hi, centre, radius): the extent of the candidates within ``radius`` of ``centre``
    whose belief is at least 1/K (each is drawn by the K systematic draws); None when no
    candidate there reaches it.
    """
    near = (np.abs(values - centre) <= radius) & (w >= 1.0 / max(k, 1))
    if not np.any(near):
        return None
    v = values[near]
    return float(v.min()), float(v.max()), float(centre), float(radius)


def opening_window(values: np.ndarray, centre: float, share: float, k: int) -> np.ndarray:
    """The gate's component of the belief (N,): uniform on the candidates nearest ``centre``.

    ⌈share × K⌉ of them (at least one), normalised. The policy mixes it in with the opening
    g as weight and ``share = g²``: each of those candidates then gets at least
    g / (g² K) ≥ 1/K of the belief, so the K systematic draws offer all of them. The band
    around the forecast widens contiguously to about ±g²K/2 grid steps (no isolated draw far
    from the forecast to catch an input; a uniform mix measured worse), and at g = 1 with
    K = N the whole library is offered.
    """
    n = values.shape[0]
    m = int(min(max(np.ceil(share * k - 1e-9), 1), n))
    near = np.argsort(np.abs(values - centre), kind="stable")[:m]
    out = np.zeros(n)
    out[near] = 1.0 / m
    return out
