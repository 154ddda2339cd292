"""Paired comparisons and trends for study reports: bootstrap intervals, signed-rank tests.

Conditions of a study share their seeds (common random numbers), so a treatment is
compared with a reference *pair by pair*: ``d_i = treatment_i − reference_i``.

* :func:`paired_comparison`: mean of ``d`` with a percentile bootstrap confidence interval
  (resampling the pairs), the relative change ``mean(treatment) / mean(reference) − 1``
  with its own bootstrap interval over the same resamples, and the Wilcoxon signed-rank
  test of ``d`` (``scipy.stats.wilcoxon``, two-sided; zero differences dropped, the
  ``"wilcox"`` convention).
* :func:`linear_trend`: least-squares line through (t, y) with the slope's confidence
  interval from its standard error and Student's t (``scipy.stats.linregress``).

Randomness only from the injected generator (or ``seed``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PairedComparison", "Trend", "linear_trend", "paired_comparison"]


def _finite_pairs(x, y, names: tuple[str, str], confidence: float):
    """``x``, ``y`` as flat float arrays of equal length with non-finite pairs dropped.

    Raises ``ValueError`` when they do not pair up or ``confidence`` is not in (0, 1).
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    if x.shape != y.shape:
        raise ValueError(f"{names[0]} and {names[1]} must pair up, got {x.shape} and {y.shape}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    ok = np.isfinite(x) & np.isfinite(y)
    return x[ok], y[ok]


@dataclass(frozen=True)
class PairedComparison:
    """Result of :func:`paired_comparison` (NaN where undefined).

    Attributes
    ----------
    n : int
        Pairs with both values finite.
    reference_mean, treatment_mean : float
    mean_diff : float
        Mean of ``treatment − reference``.
    ci_low, ci_high : float
        Bootstrap percentile interval of ``mean_diff`` at ``confidence``.
    rel_change, rel_ci_low, rel_ci_high : float
        ``treatment_mean / reference_mean − 1`` and its bootstrap interval (NaN when the
        reference mean is 0).
    p_value : float
        Two-sided Wilcoxon signed-rank p-value (NaN with fewer than 2 non-zero
        differences; 1.0 when all differences are 0).
    n_lower, n_higher : int
        Pairs where the treatment is lower / higher.
    confidence : float
    """

    n: int
    reference_mean: float
    treatment_mean: float
    mean_diff: float
    ci_low: float
    ci_high: float
    rel_change: float
    rel_ci_low: float
    rel_ci_high: float
    p_value: float
    n_lower: int
    n_higher: int
    confidence: float

    @property
    def verdict(self) -> str:
        """Call of the difference.

        "lower"/"higher" when the interval of the mean difference excludes 0, else "no
        clear difference" ("too few pairs" below 2).
        """
        if self.n < 2 or not math.isfinite(self.ci_low):
            return "too few pairs"
        if self.ci_high < 0:
            return "lower"
        if self.ci_low > 0:
            return "higher"
        return "no clear difference"


def paired_comparison(
    reference,
    treatment,
    *,
    n_boot: int = 10_000,
    confidence: float = 0.95,
    rng: np.random.Generator | None = None,
    seed: int = 0,
) -> PairedComparison:
    """Compare paired samples (same length; pairs with a non-finite value are dropped).

    Parameters
    ----------
    reference, treatment : array_like of shape (n,)
        Values of the reference condition and of the treatment, pair i = index i.
    n_boot : int, default=10000
        Bootstrap resamples of the pairs (≥ 100).
    confidence : float, default=0.95
        Level of the intervals, in (0, 1).
    rng : numpy.random.Generator, optional
        Generator of the resamples (default: ``default_rng(seed)``).
    seed : int, default=0

    Returns
    -------
    PairedComparison
    """
    from scipy import stats

    if n_boot < 100:
        raise ValueError(f"n_boot must be >= 100, got {n_boot}")
    a, b = _finite_pairs(reference, treatment, ("reference", "treatment"), confidence)
    n = int(a.size)
    nan = math.nan
    if n == 0:
        return PairedComparison(0, nan, nan, nan, nan, nan, nan, nan, nan, nan, 0, 0, confidence)
    d = b - a
    ma, mb = float(a.mean()), float(b.mean())
    rel = mb / ma - 1.0 if ma != 0 else nan
    lo = hi = rlo = rhi = nan
    if n >= 2:
        gen = rng if rng is not None else np.random.default_rng(seed)
        idx = gen.integers(0, n, size=(n_boot, n))
        boot_d = d[idx].mean(axis=1)
        q = [(1 - confidence) / 2, (1 + confidence) / 2]
        lo, hi = (float(v) for v in np.quantile(boot_d, q))
        boot_a = a[idx].mean(axis=1)
        if np.all(boot_a != 0):
            rlo, rhi = (float(v) for v in np.quantile(b[idx].mean(axis=1) / boot_a - 1.0, q))
    nz = d[d != 0]
    if nz.size == 0:
        p = 1.0
    elif nz.size < 2:
        p = nan
    else:
        p = float(stats.wilcoxon(nz, zero_method="wilcox", alternative="two-sided").pvalue)
    return PairedComparison(
        n,
        ma,
        mb,
        float(d.mean()),
        lo,
        hi,
        rel,
        rlo,
        rhi,
        p,
        int(np.sum(d < 0)),
        int(np.sum(d > 0)),
        confidence,
    )


@dataclass(frozen=True)
class Trend:
    """Least-squares line ``y ≈ intercept + slope · t`` (NaN where undefined).

    Attributes
    ----------
    n : int
    slope, intercept : float
    slope_ci_low, slope_ci_high : float
        Interval of the slope (standard error × Student's t with n − 2 dof).
    p_value : float
        Two-sided test of slope = 0.
    confidence : float
    """

    n: int
    slope: float
    intercept: float
    slope_ci_low: float
    slope_ci_high: float
    p_value: float
    confidence: float


def linear_trend(t, y, *, confidence: float = 0.95) -> Trend:
    """Fit a line through the finite points of (t, y).

    Fewer than 3 points, or a constant ``t``, give NaN slope interval and p-value.

    Parameters
    ----------
    t, y : array_like of shape (n,)
        Abscissae and values (pairs with a non-finite value are dropped).
    confidence : float, default=0.95
        Level of the slope interval, in (0, 1).

    Returns
    -------
    Trend
    """
    from scipy import stats

    t, y = _finite_pairs(t, y, ("t", "y"), confidence)
    n = int(t.size)
    nan = math.nan
    if n < 3 or np.ptp(t) == 0:
        if n >= 2 and np.ptp(t) > 0:
            slope = float((y[-1] - y[0]) / (t[-1] - t[0]))
            return Trend(n, slope, float(y[0] - slope * t[0]), nan, nan, nan, confidence)
        return Trend(n, nan, nan, nan, nan, nan, confidence)
    res = stats.linregress(t, y)
    half = float(stats.t.ppf((1 + confidence) / 2, n - 2) * res.stderr)
    return Trend(
        n,
        float(res.slope),
        float(res.intercept),
        float(res.slope - half),
        float(res.slope + half),
        float(res.pvalue),
        confidence,
    )
