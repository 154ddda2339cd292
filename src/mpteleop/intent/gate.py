"""Whether the band at the forecast helps: the reversion gate (``IntentConfig.gate``).

The offered band around the trend forecast clips the raw stick towards the forecast. That
helps when the stick's deviations from the forecast are noise, and harms when they are real
movement (a clean stick trailing a moving intent: the simulated operators' hand). The two
differ in what the stick does next, which is observable: noise *reverts* (the next reading
comes back towards the forecast), movement *persists*.

:class:`ReversionGate` measures that prequentially, with discounting, from the stick
readings and their times only (never the intent). For every reading ``u_i`` it keeps the
clip the band would have applied, ``c_i = clip(u_i, band_i) − u_i`` (the band built before
``u_i`` arrived; the gate's own opening does not enter it), and when the first reading
``u_j`` at least ``horizon`` s later arrives (at most ``2 × horizon`` s later, or ``2 × Δ̂``
with ``sparse`` once Δ̂ > 1.5 × horizon: a gap is never bridged) it scores one vote, the
share of the clip the stick reverted,

    z_i = clip((u_j − u_i) / c_i, −1, 2),   weight  v_i = min(c_i², cap²),
    β̂ = (Σ λ^k v_i z_i + κ β₀) / (Σ λ^k v_i + κ).

β̂ ≈ 1: the stick came back by what the band removed (white noise); β̂ ≤ 0: it kept going
(the band clipped real movement). The opening is ``g = clip((β_hi − β̂)/(β_hi − β_lo), 0, 1)``:
0 keeps the band, 1 passes the raw stick (the policy then offers the whole library).

Scoring the plain squared errors of the clipped and the raw reading as predictors of later
readings (horizons 0.1–0.5 s) did not separate the two kinds of stick: at 0.3–0.5 s both
are dominated by how far the intent moves, and the band's small lag behind a noisy sine
scores as badly as its clipping of a clean late stick (docs/intent.md). The bounded votes
keep one jump of intent (a large clip that does not revert) from outweighing the many
clips of the noise around it.

**Sparse readings** (``sparse=True``, off by default). Δ̂ is the typical interval between
readings: the median of the last :attr:`ReversionGate.INTERVALS` (5) intervals before the
reading being paired (the interval ending at it does not count), used once that many are
known. Unless Δ̂ exceeds 1.5 × ``horizon`` (the default horizon 0.1 s: readings slower
than 6.7 Hz) the window is ``2 × horizon``, as without it, jittered 10 Hz included;
readings sparser than the horizon (a walking robot read twice per step, every 0.26 s) are
paired with the next reading, or the one after if one was missed, instead of never. A
pause longer than twice the median of the intervals before it is not bridged: bridging it
would need most of those intervals to be at least half as long, which makes it the
stream's typical interval, not a pause.
"""

from __future__ import annotations

from collections import deque

import numpy as np

#: Readings count as sparse (with ``sparse``) when their typical interval exceeds this
#: many horizons: timing jitter around one reading per horizon does not widen the window.
SPARSE = 1.5


class ReversionGate:
    """Discounted estimate of how much of the band's clip the stick's next reading reverts.

    Parameters
    ----------
    horizon : float
        s between a reading and the later reading it is scored against (> 0): the first
        reading at least ``horizon`` later, at most ``2 × horizon`` later (with ``sparse``
        and Δ̂ > 1.5 × horizon, ``2 × Δ̂``; Δ̂: the median of the last :attr:`INTERVALS`
        reading intervals).
    discount : float
        Discount per scored pair, in (0, 1].
    open_below, closed_above : float
        β̂ at or below which the gate is fully open (1), at or above which it is closed (0);
        ``open_below < closed_above``.
    prior_weight : float
        κ, pseudo-evidence of the prior β₀, in stick units² (≥ 0).
    cap : float
        Upper bound of a vote's weight: a clip counts with min(c², cap²) (stick units;
        0: no bound).
    prior_reversion : float or None
        β₀; None: ``open_below`` (the gate starts open).
    sparse : bool, default=False
        Pair readings sparser than the horizon with the next one (window
        ``2 × Δ̂`` once Δ̂ > 1.5 × horizon); False: the window is ``2 × horizon`` whatever the
        reading rate (readings further apart are never scored and the gate stays at its
        prior). Measured at 0.26 s, it closes the gate on the simulated hands' corrections
        and the band it then applies is worse than the raw stick (docs/intent.md).

    Attributes
    ----------
    sxy, sxx : float
        Discounted sums of weight × vote and of the weights (stick units²).
    pairs : int
        Pairs scored.
    interval : float or None
        Δ̂, the median of the last :attr:`INTERVALS` intervals between readings (s; None
        until that many are known).
    """

    #: Reading intervals whose median is the typical interval Δ̂ (a full window is needed;
    #: odd, so the median is one of them).
    INTERVALS = 5

    def __init__(
        self,
        horizon: float = 0.1,
        discount: float = 0.95,
        open_below: float = 0.1,
        closed_above: float = 0.3,
        prior_weight: float = 1.6e-3,
        cap: float = 0.0,
        prior_reversion: float | None = None,
        sparse: bool = False,
    ) -> None:
        if not isinstance(sparse, bool):
            raise TypeError(f"sparse must be a bool, got {sparse!r}")
        self.sparse = sparse
        if not (np.isfinite(horizon) and horizon > 0):
            raise ValueError(f"horizon must be a finite number > 0, got {horizon}")
        if not (0.0 < discount <= 1.0):
            raise ValueError(f"discount must be in (0, 1], got {discount}")
        if not (
            np.isfinite(open_below) and np.isfinite(closed_above) and open_below < closed_above
        ):
            raise ValueError(
                f"need finite open_below < closed_above, got {open_below}, {closed_above}"
            )
        if not (np.isfinite(prior_weight) and prior_weight >= 0):
            raise ValueError(f"prior_weight must be a finite number >= 0, got {prior_weight}")
        self.horizon = float(horizon)
        self.discount = float(discount)
        self.lo = float(open_below)
        self.hi = float(closed_above)
        self.kappa = float(prior_weight)
        if not (np.isfinite(cap) and cap >= 0):
            raise ValueError(f"cap must be a finite number >= 0, got {cap}")
        self.cap = float(cap)
        b0 = self.lo if prior_reversion is None else float(prior_reversion)
        if not np.isfinite(b0):
            raise ValueError(f"prior_reversion must be finite or None, got {prior_reversion}")
        self.b0 = b0
        self.reset()

    def reset(self) -> None:
        """Forget every reading and pair."""
        self._pending: deque[tuple[float, float, float]] = deque()
        self._intervals: deque[float] = deque(maxlen=self.INTERVALS)
        self._t_last: float | None = None
        self.interval: float | None = None
        self.sxy = 0.0
        self.sxx = 0.0
        self.pairs = 0

    def observe(self, t: float, u: float, band: tuple[float, float] | None) -> None:
        """Take the reading ``u`` at time ``t`` (s, non-decreasing).

        ``band``: the interval (lo, hi) the narrow band would have clipped ``u`` to (None:
        no band, no clip; a reading beyond the change-of-intent radius passes unclipped and
        is given as None or as an interval containing it). Non-finite values are ignored.
        """
        t, u = float(t), float(u)
        if not (np.isfinite(t) and np.isfinite(u)):
            return
        eps = 1e-9
        # the pairing window: 2 × the horizon, or 2 × the typical reading interval where
        # readings are sparser than 1.5 horizons (jitter around one per horizon: the horizon)
        span = self.horizon
        if self.sparse and self.interval is not None and self.interval > SPARSE * self.horizon:
            span = self.interval
        while self._pending and t - self._pending[0][0] >= self.horizon - eps:
            ti, ui, ci = self._pending.popleft()
            if t - ti <= 2.0 * span + eps and ci != 0.0:
                # one bounded vote per clip: the share of the clip reverted, in [-1, 2],
                # weighted by the clip's size up to the cap (a jump is one large clip that
                # does not revert; it must not outweigh the many clips around it)
                z = min(max((u - ui) / ci, -1.0), 2.0)
                wt = min(ci * ci, self.cap * self.cap) if self.cap > 0 else ci * ci
                self.sxy = self.discount * self.sxy + wt * z
                self.sxx = self.discount * self.sxx + wt
                self.pairs += 1
        c = 0.0
        if band is not None:
            lo, hi = float(band[0]), float(band[1])
            if np.isfinite(lo) and np.isfinite(hi) and lo <= hi:
                c = min(max(u, lo), hi) - u
        self._pending.append((t, u, c))
        # the interval ending at this reading counts for the readings after it only
        if self._t_last is not None and t - self._t_last > eps:
            self._intervals.append(t - self._t_last)
            if len(self._intervals) == self.INTERVALS:
                self.interval = sorted(self._intervals)[self.INTERVALS // 2]  # odd: the median
        self._t_last = t if self._t_last is None else max(self._t_last, t)

    @property
    def reversion(self) -> float:
        """β̂: the share of the clip the stick reverted (prior β₀ = ``open_below``)."""
        den = self.sxx + self.kappa
        if den <= 0.0:
            return self.b0
        return (self.sxy + self.kappa * self.b0) / den

    @property
    def opening(self) -> float:
        """The opening g in [0, 1]: 0 keeps the band, 1 passes the raw stick through."""
        g = (self.hi - self.reversion) / (self.hi - self.lo)
        return float(min(max(g, 0.0), 1.0)) if np.isfinite(g) else 1.0
