"""Where the operator's input is heading: local-linear-trend tracking of the raw input.

The reward estimate of Sect. 3.2.2 averages past evidence, so a belief built from it trails
an intent that keeps changing (measured: the executed action lagged a sine intent by 0.3 s).
This module forecasts the input one decision period ahead instead, and gives the belief a
centre and a scale that move with the intent:

* a pool of Kalman filters on the state (level u, rate u̇) with continuous white-noise
  acceleration of spectral density ``q`` (stick units² / s³), one per entry of
  ``process_noise``: a large ``q`` follows a turning intent, a small one averages a steady
  intent; the filter whose discounted one-step predictive log density is highest forecasts;
* the measurement noise r (stick units²) is estimated from the last ``noise_window`` raw
  inputs by second differences (a straight ramp has none), winsorised at 3 robust standard
  deviations so a jump of intent does not inflate it, floored at ``noise_floor``, and
  shrunk towards ``initial_noise`` with the weight of 5 inputs;
* a **change of intent**: an input farther than ``change_threshold`` predictive standard
  deviations from the forecast restarts every filter at that input (rate 0).

Everything is in stick units and seconds; times may be irregular (input events).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Pseudo-inputs of the initial noise guess in the noise estimate (a short history must not
#: make the noise look small and every input a change of intent).
PRIOR_INPUTS = 5


@dataclass(frozen=True)
class Forecast:
    """The tracker's forecast of the intent at a future time.

    Attributes
    ----------
    mean : float
        Forecast intent, stick units.
    intent_var : float
        Variance of the forecast intent (state uncertainty), stick units².
    predictive_var : float
        Variance of the next raw input about ``mean`` (intent + measurement noise).
    model : int
        Index of the forecasting filter in ``process_noise``; −1 for a forecast that is not
        the trend tracker's (the path preview's).
    """

    mean: float
    intent_var: float
    predictive_var: float
    model: int


def _transition(h: float, q: float) -> tuple[np.ndarray, np.ndarray]:
    f = np.array([[1.0, h], [0.0, 1.0]])
    qm = q * np.array([[h**3 / 3.0, h**2 / 2.0], [h**2 / 2.0, h]])
    return f, qm


def second_difference_noise(values: np.ndarray, floor: float) -> float:
    """Measurement-noise variance from second differences (stick units²).

    For i.i.d. noise of variance r on a locally linear signal, ``var(Δ²u) = 6 r``. The
    differences are winsorised at 3 × 1.4826 × their median absolute value (robust to a jump)
    and the variance is floored at ``floor²``. Fewer than 4 values return NaN.
    """
    v = np.asarray(values, dtype=float)
    if v.size < 4:
        return float("nan")
    d2 = np.diff(v, 2)
    m = 1.4826 * float(np.median(np.abs(d2)))
    d2 = np.clip(d2, -3.0 * m, 3.0 * m)
    return max(float(np.mean(d2**2)) / 6.0, floor**2)


class TrendTracker:
    """Forecasts one stick axis from its raw inputs (see the module docstring).

    Parameters
    ----------
    process_noise : tuple of float
        Spectral densities q of the filters' white-noise acceleration, stick units²/s³.
    change_threshold : float
        k: an input more than k predictive standard deviations from the forecast restarts
        the filters.
    noise_window : int
        Raw inputs used for the noise estimate.
    noise_floor : float
        Lower bound of the noise standard deviation, stick units.
    initial_noise : float
        Noise standard deviation assumed before 4 inputs, stick units.
    initial_rate_std : float
        Standard deviation of the rate after a (re)start, stick units/s.
    score_discount : float
        Discount per input of the filters' predictive log scores, in [0, 1].
    switch_margin : float
        Nats by which a filter with more process noise must beat the steadiest filter
        within that margin of the best before it forecasts (a steady intent is not handed
        to a jittery filter on a lucky streak).

    Attributes
    ----------
    changes : int
        Restarts after a change of intent.
    n : int
        Inputs seen.
    """

    def __init__(
        self,
        process_noise: tuple[float, ...] = (0.1, 1e-4),
        change_threshold: float = 4.0,
        noise_window: int = 40,
        noise_floor: float = 0.01,
        initial_noise: float = 0.1,
        initial_rate_std: float = 0.5,
        score_discount: float = 0.9,
        switch_margin: float = 1.0,
    ) -> None:
        if not process_noise or any(not (np.isfinite(q) and q >= 0) for q in process_noise):
            raise ValueError(f"process_noise must be non-empty and >= 0, got {process_noise}")
        for name, v in (
            ("change_threshold", change_threshold),
            ("noise_floor", noise_floor),
            ("initial_noise", initial_noise),
            ("initial_rate_std", initial_rate_std),
        ):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v}")
        if int(noise_window) < 4:
            raise ValueError(f"noise_window must be >= 4, got {noise_window}")
        if not 0.0 <= score_discount <= 1.0:
            raise ValueError(f"score_discount must be in [0, 1], got {score_discount}")
        self.q = tuple(float(q) for q in process_noise)
        self.k = float(change_threshold)
        self.window = int(noise_window)
        self.floor = float(noise_floor)
        self.initial_noise = float(initial_noise)
        self.rate_var0 = float(initial_rate_std) ** 2
        self.discount = float(score_discount)
        if not (np.isfinite(switch_margin) and switch_margin >= 0):
            raise ValueError(f"switch_margin must be >= 0, got {switch_margin}")
        self.margin = float(switch_margin)
        self._order = np.argsort(self.q, kind="stable")  # steadiest first
        self.reset()

    def reset(self) -> None:
        """Forget everything (no input seen)."""
        m = len(self.q)
        self.x = np.zeros((m, 2))
        self.P = np.zeros((m, 2, 2))
        self.scores = np.zeros(m)
        self.t: float | None = None
        self.history: list[float] = []
        self.r = self.initial_noise**2
        self.changes = 0
        self.n = 0

    @property
    def started(self) -> bool:
        """Whether an input has been seen since the last reset."""
        return self.t is not None

    def _restart(self, u: float) -> None:
        self.x[:] = (u, 0.0)
        self.P[:] = np.diag([self.r, self.rate_var0])
        self.scores[:] = 0.0

    def _predict(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        xs = np.empty_like(self.x)
        ps = np.empty_like(self.P)
        for i, q in enumerate(self.q):
            f, qm = _transition(h, q)
            xs[i] = f @ self.x[i]
            ps[i] = f @ self.P[i] @ f.T + qm
        return xs, ps

    def update(self, t: float, u: float) -> bool:
        """Take the raw input ``u`` (stick units) at time ``t`` (s, non-decreasing).

        Returns True when the input was a change of intent (the filters restarted).
        Non-finite inputs raise ValueError.
        """
        t, u = float(t), float(u)
        if not (np.isfinite(t) and np.isfinite(u)):
            raise ValueError(f"t and u must be finite, got {t}, {u}")
        self.n += 1
        self.history.append(u)
        if len(self.history) > self.window:
            del self.history[0]
        if self.t is None:
            self.t = t
            self._restart(u)
            return False
        h = max(t - self.t, 0.0)
        self.t = t
        xs, ps = self._predict(h)
        s = ps[:, 0, 0] + self.r
        innov = u - xs[:, 0]
        best = self.best()
        changed = abs(innov[best]) > self.k * np.sqrt(s[best])
        r_new = second_difference_noise(np.array(self.history), self.floor)
        if np.isfinite(r_new):  # shrunk towards the initial guess while few inputs are seen
            n_d2 = len(self.history) - 2
            self.r = (n_d2 * r_new + PRIOR_INPUTS * self.initial_noise**2) / (n_d2 + PRIOR_INPUTS)
        if changed:
            self.changes += 1
            self._restart(u)
            return True
        self.scores = self.discount * self.scores - 0.5 * (innov**2 / s + np.log(2 * np.pi * s))
        gain = ps[:, :, 0] / s[:, None]  # (m, 2)
        self.x = xs + gain * innov[:, None]
        self.P = ps - gain[:, :, None] * ps[:, None, 0, :]
        return False

    def best(self) -> int:
        """Index of the forecasting filter.

        The steadiest filter whose score is within ``switch_margin`` of the best.
        """
        ok = self.scores[self._order] >= self.scores.max() - self.margin
        return int(self._order[int(np.argmax(ok))])

    def forecast(self, horizon: float) -> Forecast:
        """The intent ``horizon`` s after the last input (RuntimeError before any input)."""
        if self.t is None:
            raise RuntimeError("forecast() before the first update()")
        xs, ps = self._predict(max(float(horizon), 0.0))
        best = self.best()
        var = float(ps[best, 0, 0])
        return Forecast(float(xs[best, 0]), var, var + self.r, best)
