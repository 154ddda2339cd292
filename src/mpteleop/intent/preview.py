"""Where the operator is about to steer: a regression of the stick on the known path ahead.

A forecast of the stick from its own past (:mod:`mpteleop.intent.tracker`) cannot see how
late the stick is: a person reacts to what they see after a visual-motor delay and corrects
intermittently, so their stick trails what they mean by 0.2–0.5 s. Where the path is known
(a racetrack), what the operator is about to do is visible in the path ahead of the
vehicle. This module learns, online and per operator, how this operator's stick answers the
path ahead, and applies that to the path ahead *now*:

* **preview features** (:func:`preview_features`): for each look-ahead distance L, the turn
  rate that would bring the vehicle onto the path point L ahead of its projection along a
  circular arc, ``2 v sin α / d`` (α its bearing, d its distance), in stick units; plus the
  current stick and a constant;
* **lag**: for each candidate lag τ, an exponentially weighted least-squares fit of the stick
  at t on the path features at t − τ (:class:`ForgettingLeastSquares`); the lag whose
  prequential (predict, then learn) error is smallest is the operator's delay;
* **forecast**: a second fit per lag of the stick at t on the features *and the stick* at
  t − τ; at the chosen lag, applied to the features and stick now, it predicts the stick τ
  from now, i.e. the input the operator means now. Its spread is its own prequential error.

The regression is generic (a weighted sum of preview turn rates and the stick, refitted
with forgetting); it is not told how any operator steers. Where the path says little (an
operator who misperceives where the vehicle is), the fit leans on the stick.
"""

from __future__ import annotations

import numpy as np

from mpteleop.intent._preview_kernels import pair_rows, rls_update, score_lags, turn_rates
from mpteleop.intent.tracker import Forecast


def preview_features(
    path, position: np.ndarray, yaw: float, speed: float, lookaheads, omega_max: float, s_hint
) -> tuple[np.ndarray, float]:
    """Preview turn rates (len(lookaheads),), stick units, and the projection's arc length.

    Parameters
    ----------
    path : path-like
        ``project(points, s_hint=, window=) -> (s, dist)`` and ``point_at(s)`` (m).
    position : ndarray of shape (3,)
        Vehicle position, m.
    yaw : float
        Heading, rad.
    speed : float
        Forward speed, m/s (its magnitude is used).
    lookaheads : sequence of float
        Distances along the path ahead of the projection, m (> 0).
    omega_max : float
        Turn rate of full stick, rad/s (> 0): the scale of the features.
    s_hint : float or None
        Arc length of the previous projection (searched within 2 m of it), or None (whole
        path).

    The turn rate to a point at distance d and bearing α on a circular arc is
    ``2 |v| sin α / d``, with d floored at L/2 (a point closer than that, as at the end of
    an open path, would make it unbounded); a point closer than 1 mm counts as straight
    ahead (0). Each feature therefore lies within ±4 |v| / (L ω_max).
    """
    pos = np.asarray(position, dtype=float).reshape(3)
    if s_hint is None:
        s, _ = path.project(pos[None])
    else:
        s, _ = path.project(pos[None], s_hint=s_hint, window=2.0)
    s0 = float(s[0])
    dist = np.ascontiguousarray(lookaheads, dtype=float)
    ahead = np.asarray(path.point_at(s0 + dist), dtype=float).reshape(-1, 3)
    rates = np.empty(dist.shape[0])
    turn_rates(ahead, pos, np.cos(yaw), np.sin(yaw), float(speed), dist, float(omega_max), rates)
    return rates, s0


class ForgettingLeastSquares:
    """Exponentially weighted recursive least squares, m independent fits of p weights.

    After n updates with forgetting λ, the weights of fit j minimise
    ``Σ_i λ^(n−i) (y_i − x_i·w)² + λ^n w·w / δ`` (δ = ``initial_scale``): ridge-regularised
    weighted least squares, updated in O(p²) per sample (tested against the closed form).
    Forgetting inflates the covariance by 1/λ per sample in directions the inputs do not
    excite (a straight stretch, a held stick; the preview features are strongly collinear,
    and over a racetrack lap the trace grows from 700 to 1e5–2e6), so its trace is capped
    at ``trace_cap`` × p δ: a guard against overflow on a long unexcited stretch (at 0.995
    it would overflow after ≈ 4 h at 10 Hz), not a regulariser; the fit still learns
    afterwards.

    Parameters
    ----------
    n_fits : int
        m, fits updated side by side (one per lag here).
    n_weights : int
        p, weights per fit.
    forgetting : float
        λ in (0, 1].
    initial_scale : float
        δ > 0: initial covariance δ I (large = weak prior towards 0).
    trace_cap : float
        Upper bound of the covariance trace, in units of the initial trace p δ (≥ 1).
    """

    def __init__(
        self,
        n_fits: int,
        n_weights: int,
        forgetting: float,
        initial_scale: float = 100.0,
        trace_cap: float = 1e6,
    ) -> None:
        if int(n_fits) < 1 or int(n_weights) < 1:
            raise ValueError(f"n_fits and n_weights must be >= 1, got {n_fits}, {n_weights}")
        if not 0.0 < forgetting <= 1.0:
            raise ValueError(f"forgetting must be in (0, 1], got {forgetting}")
        if not (np.isfinite(initial_scale) and initial_scale > 0):
            raise ValueError(f"initial_scale must be > 0, got {initial_scale}")
        self.lam = float(forgetting)
        if not (np.isfinite(trace_cap) and trace_cap >= 1.0):
            raise ValueError(f"trace_cap must be >= 1, got {trace_cap}")
        self.cap = float(trace_cap) * n_weights * float(initial_scale)
        self.w = np.zeros((n_fits, n_weights))
        self.P = np.broadcast_to(np.eye(n_weights) * initial_scale, (n_fits, n_weights, n_weights))
        self.P = self.P.copy()

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Predictions (m,) for inputs x of shape (m, p)."""
        return np.einsum("mp,mp->m", self.w, x)

    def update(self, x: np.ndarray, y: float, mask: np.ndarray | None = None) -> np.ndarray:
        """Learn y from x (m, p) in the fits where ``mask`` (m,) is True; prequential errors.

        Returns y − prediction before the update (m,); NaN where masked out.
        """
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != self.w.shape:
            raise ValueError(f"x must have shape {self.w.shape}, got {x.shape}")
        use = np.ones(len(x), dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        if use.shape != (len(x),):
            raise ValueError(f"mask must have shape ({len(x)},), got {use.shape}")
        errors = np.empty(len(x))
        rls_update(self.w, self.P, x, float(y), self.lam, self.cap, use, errors)
        return errors


class PreviewForecaster:
    """Forecast of one stick axis from the known path ahead (see the module docstring).

    Feed every reading with :meth:`observe` (its time and the preview features of the
    state it was made on); :meth:`forecast` then predicts the input the operator means.
    A reading is paired with the one τ earlier only if that one is at most τ + min(lags)
    old, so a gap in the readings (a stopped loop, stale input) is never bridged.

    Parameters
    ----------
    n_features : int
        Preview features per reading (the look-ahead distances).
    lags : sequence of float
        Candidate delays of the stick behind the path, s (> 0, increasing).
    forgetting : float
        λ of the least-squares fits per reading, in (0, 1].
    min_readings : int
        Readings at the chosen lag before a forecast is made (None before).
    score_discount : float
        Discount per reading of the lag scores (discounted mean squared error), in (0, 1].
    floor : float
        Lower bound of the forecast's standard deviation, stick units (> 0).

    Attributes
    ----------
    lag : float or None
        The chosen delay, s (None before any lag has been scored).
    """

    def __init__(
        self,
        n_features: int,
        lags=(0.1, 0.2, 0.3, 0.4, 0.5),
        forgetting: float = 0.995,
        min_readings: int = 50,
        score_discount: float = 0.99,
        floor: float = 0.01,
    ) -> None:
        lags = tuple(float(v) for v in lags)
        if not lags or any(not (np.isfinite(v) and v > 0) for v in lags):
            raise ValueError(f"lags must be non-empty and > 0 s, got {lags}")
        if int(n_features) < 1:
            raise ValueError(f"n_features must be >= 1, got {n_features}")
        if int(min_readings) < 1:
            raise ValueError(f"min_readings must be >= 1, got {min_readings}")
        if not 0.0 < score_discount <= 1.0:
            raise ValueError(f"score_discount must be in (0, 1], got {score_discount}")
        if not (np.isfinite(floor) and floor > 0):
            raise ValueError(f"floor must be > 0, got {floor}")
        self.lags = np.array(lags)
        self._max_gap = float(self.lags.min()) + 1e-9
        self.p = int(n_features)
        self.forgetting = float(forgetting)
        self.min_readings = int(min_readings)
        self.discount = float(score_discount)
        self.floor = float(floor)
        self.reset()

    def reset(self) -> None:
        """Forget every reading."""
        m = len(self.lags)
        self.path_fit = ForgettingLeastSquares(m, self.p + 1, self.forgetting)
        self.full_fit = ForgettingLeastSquares(m, self.p + 2, self.forgetting)
        self._sse = np.zeros((2, m))  # discounted squared errors: path-only, full
        self._weight = np.zeros(m)  # discounted count
        self.counts = np.zeros(m, dtype=int)
        self._horizon = float(self.lags.max()) + 1.0
        # readings of the last ``_horizon`` s: times and rows, oldest first, kept in
        # ``[_first, _end)`` of buffers that are compacted when full
        self._times = np.empty(64)
        self._rows = np.empty((64, self.p + 2))
        self._first = 0
        self._end = 0
        self._paired = np.zeros((m, self.p + 2))
        self._have = np.zeros(m, dtype=bool)
        self.lag: float | None = None
        self._lag_index = -1  # index of ``lag`` in ``lags``

    @property
    def n_history(self) -> int:
        """Readings kept for pairing (those of the last max(lags) + 1 s)."""
        return self._end - self._first

    def _append(self, t: float, row: np.ndarray) -> None:
        if self._end == len(self._times):
            n = self._end - self._first
            if 2 * n > len(self._times):  # more than half full: grow
                self._times = np.concatenate([self._times, np.empty(len(self._times))])
                self._rows = np.concatenate([self._rows, np.empty_like(self._rows)])
            self._times[:n] = self._times[self._first : self._end]
            self._rows[:n] = self._rows[self._first : self._end]
            self._first, self._end = 0, n
        self._times[self._end] = t
        self._rows[self._end] = row
        self._end += 1
        while self._times[self._first] < t - self._horizon:
            self._first += 1

    def _row(self, features: np.ndarray, stick: float) -> np.ndarray:
        return np.concatenate([features, [stick, 1.0]])

    def observe(self, t: float, stick: float, features: np.ndarray) -> None:
        """Take the reading ``stick`` (stick units) at ``t`` (s, non-decreasing).

        ``features`` (n_features,) are the preview features of the state it was made on.
        Non-finite readings or features are ignored (the fits are not touched).
        """
        f = np.asarray(features, dtype=float).reshape(-1)
        if f.shape[0] != self.p:
            raise ValueError(f"expected {self.p} features, got {f.shape[0]}")
        t, stick = float(t), float(stick)
        if not (np.isfinite(t) and np.isfinite(stick) and np.all(np.isfinite(f))):
            return
        if self._end > self._first and t < self._times[self._end - 1]:
            raise ValueError(f"time went backwards: {t} < {self._times[self._end - 1]}")
        # the row made at the newest time ≤ t − τ, for each lag τ; a row older than τ +
        # the shortest lag lies across a gap in the readings (the loop was stopped, the
        # input went stale): not a pair
        rows, have = self._paired, self._have
        live = slice(self._first, self._end)
        pair_rows(self._times[live], self._rows[live], t, self.lags, self._max_gap, rows, have)
        if have.any():
            path_rows = np.concatenate([rows[:, : self.p], rows[:, -1:]], axis=1)
            e_path = self.path_fit.update(path_rows, stick, have)
            e_full = self.full_fit.update(rows, stick, have)
            best = score_lags(
                self._sse, self._weight, self.counts, e_path, e_full, have, self.discount
            )
            self._lag_index = best
            self.lag = float(self.lags[best])
        self._append(t, self._row(f, stick))

    def forecast(self, features: np.ndarray, stick: float) -> Forecast | None:
        """The input the operator means, from the preview ``features`` and the ``stick`` now.

        None until the chosen lag has ``min_readings`` readings. The mean is clipped to the
        stick range [−1, 1]; its variance (intent and predictive alike) is the fit's
        discounted mean squared prequential error, at least ``floor²``. ``model`` is −1
        (not a trend filter).
        """
        if self.lag is None:
            return None
        j = self._lag_index
        if self.counts[j] < self.min_readings or not np.isfinite(stick):
            return None
        x = self._row(np.asarray(features, dtype=float).reshape(-1), float(stick))
        if not np.all(np.isfinite(x)):
            return None
        mean = float(np.clip(self.full_fit.w[j] @ x, -1.0, 1.0))
        var = max(float(self._sse[1, j] / self._weight[j]), self.floor**2)
        return Forecast(mean, var, var, -1)


def forecaster_for(config, step: float) -> PreviewForecaster:
    """The forecaster of an :class:`~mpteleop.intent.IntentConfig`'s preview settings.

    ``step``: the yaw-rate grid step in stick units (the floor of the forecast's standard
    deviation is ``config.belief.prior_min_steps`` of them).
    """
    pc = config.preview
    return PreviewForecaster(
        len(pc.lookaheads),
        lags=pc.lags,
        forgetting=pc.forgetting,
        min_readings=pc.min_readings,
        floor=config.belief.prior_min_steps * step,
    )
