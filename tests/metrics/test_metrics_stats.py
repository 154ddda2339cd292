"""Paired bootstrap comparisons, signed-rank tests and linear trends."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.metrics.stats import linear_trend, paired_comparison


def test_clear_shift_is_lower_with_interval_excluding_zero():
    rng = np.random.default_rng(0)
    a = rng.normal(1.0, 0.2, 30)
    b = a - 0.3 + rng.normal(0, 0.05, 30)
    pc = paired_comparison(a, b, n_boot=2000)
    assert pc.n == 30 and pc.verdict == "lower"
    assert pc.ci_low < -0.3 + 0.05 < pc.ci_high + 0.1
    assert pc.ci_high < 0 and pc.p_value < 1e-4
    assert pc.n_lower == 30 and pc.n_higher == 0
    assert pc.rel_change == pytest.approx(b.mean() / a.mean() - 1)
    assert pc.rel_ci_low < pc.rel_change < pc.rel_ci_high


def test_no_shift_gives_no_clear_difference_and_large_p():
    rng = np.random.default_rng(1)
    a = rng.normal(0, 1, 40)
    b = a + rng.normal(0, 0.5, 40)
    b = b - (b - a).mean()  # exactly zero mean difference
    pc = paired_comparison(a, b, n_boot=2000)
    assert pc.verdict == "no clear difference"
    assert pc.ci_low < 0 < pc.ci_high and pc.p_value > 0.2


def test_wilcoxon_matches_scipy_and_edge_cases():
    from scipy import stats

    a = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    b = a + np.array([0.5, -0.2, 0.9, 0.3, 0.0, 0.7])
    d = b - a
    pc = paired_comparison(a, b, n_boot=200)
    assert pc.p_value == pytest.approx(stats.wilcoxon(d[d != 0]).pvalue)
    same = paired_comparison(a, a, n_boot=200)
    assert same.p_value == 1.0 and same.mean_diff == 0 and same.ci_low == same.ci_high == 0
    one = paired_comparison([1.0], [2.0], n_boot=200)
    assert one.n == 1 and math.isnan(one.ci_low) and one.verdict == "too few pairs"
    empty = paired_comparison([math.nan], [1.0], n_boot=200)
    assert empty.n == 0 and math.isnan(empty.mean_diff)
    with pytest.raises(ValueError):
        paired_comparison([1.0, 2.0], [1.0], n_boot=200)


def test_same_seed_same_interval():
    a, b = np.arange(10.0), np.arange(10.0) ** 1.1
    assert paired_comparison(a, b, seed=3) == paired_comparison(a, b, seed=3)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=2, max_size=15))
def test_interval_brackets_the_mean_difference(pairs):
    a, b = np.array(pairs).T
    pc = paired_comparison(a, b, n_boot=300)
    assert pc.ci_low <= pc.mean_diff + 1e-9 and pc.mean_diff <= pc.ci_high + 1e-9
    assert not math.isnan(pc.mean_diff)


def test_linear_trend_recovers_a_line_and_flags_noise():
    t = np.linspace(0, 100, 50)
    rng = np.random.default_rng(0)
    fits = [linear_trend(t, 3.0 - 0.02 * t + rng.normal(0, 0.05, 50)) for _ in range(300)]
    coverage = np.mean([f.slope_ci_low < -0.02 < f.slope_ci_high for f in fits])
    assert 0.91 <= coverage <= 0.99  # a 95 % interval
    assert all(f.p_value < 1e-6 for f in fits)
    assert np.mean([f.intercept for f in fits]) == pytest.approx(3.0, abs=0.01)
    flat = linear_trend(t, np.random.default_rng(1).normal(0, 1, 50))
    assert flat.slope_ci_low < 0 < flat.slope_ci_high
    assert math.isnan(linear_trend([0.0, 1.0], [1.0, 2.0]).p_value)
    assert math.isnan(linear_trend([1.0, 1.0, 1.0], [1.0, 2.0, 3.0]).slope)
