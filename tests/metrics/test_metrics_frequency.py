"""Tests of input frequency, inputs per step and subsample sizes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from mpteleop.metrics import frequency as F
from mpteleop.metrics import subsample as S


def test_fixed_windows_default_one_second():
    ev = [0.0, 0.5, 0.99, 1.0, 1.5, 2.0, 3.999]
    f = F.input_frequency(ev, 4.0)
    assert f.window_start.tolist() == [0, 1, 2, 3]
    assert f.window_end.tolist() == [1, 2, 3, 4]
    assert f.counts.tolist() == [3, 2, 1, 1]  # [start, end): 1.0 and 2.0 open a window
    np.testing.assert_array_equal(f.rate, [3, 2, 1, 1])
    assert f.n_events == 7 and f.mean_rate == pytest.approx(7 / 4)
    np.testing.assert_array_equal(f.window_center, [0.5, 1.5, 2.5, 3.5])


def test_events_outside_trial_and_unsorted_events():
    f = F.input_frequency([2.5, -1.0, 0.5, 10.0, 3.0], 3.0)
    assert f.counts.tolist() == [1, 0, 1]
    assert f.n_events == 3  # 0.5, 2.5 and 3.0 (the end time is inside the trial)
    assert f.mean_rate == pytest.approx(1.0)


def test_sliding_windows_and_partial_window_dropped():
    ev = np.arange(0, 10, 0.1)  # 10 Hz
    f = F.input_frequency(ev, 10.0, window=2.0, step=0.1)
    assert f.window_start.shape == (81,)  # 0.0 .. 8.0 (rounding absorbed)
    assert f.window_end[-1] == pytest.approx(10.0)
    np.testing.assert_allclose(f.rate, 10.0, atol=0.51)
    g = F.input_frequency(ev, 9.5)  # 9 full windows, the last half second is dropped
    assert g.window_start.shape == (9,)
    assert g.mean_rate == pytest.approx(np.sum(ev <= 9.5) / 9.5)


def test_short_trial_gets_one_window():
    f = F.input_frequency([0.1, 0.2], 0.5, t0=0.0)
    assert f.counts.tolist() == [2] and f.rate.tolist() == [4.0]


def test_t0_offset():
    f = F.input_frequency([100.2, 100.7, 101.1], 2.0, t0=100.0)
    assert f.counts.tolist() == [2, 1]


def test_trend_of_decreasing_rate():
    ev = np.concatenate([np.linspace(0, 1, 6, endpoint=False), [1.5, 2.5]])
    f = F.input_frequency(ev, 3.0)
    assert f.rate.tolist() == [6, 1, 1]
    assert f.trend() < 0
    assert np.isnan(F.input_frequency([], 0.5).trend())


def test_frequency_errors():
    for kw in (
        {"duration": 0.0},
        {"duration": np.nan},
        {"duration": 1.0, "window": 0.0},
        {"duration": 1.0, "step": -1.0},
    ):
        with pytest.raises(ValueError):
            F.input_frequency([0.1], **kw)
    with pytest.raises(ValueError):
        F.input_frequency([np.nan], 1.0)


def test_inputs_per_step():
    r = F.inputs_per_step([0.1, 0.2, 1.0, 1.9, 2.0, 5.0, -1.0], [0.0, 1.0, 2.0, 3.0])
    assert r.counts.tolist() == [2, 2, 1]
    assert r.mean == pytest.approx(5 / 3) and r.n_steps == 3
    assert r.step_start.tolist() == [0, 1, 2] and r.step_end.tolist() == [1, 2, 3]
    with pytest.raises(ValueError):
        F.inputs_per_step([0.1], [0.0])
    with pytest.raises(ValueError):
        F.inputs_per_step([0.1], [0.0, 1.0, 1.0])


def test_input_events_from_stick():
    t = np.arange(6) * 0.1
    u = np.array([[0, 0], [0, 0], [0.5, 0], [0.5, 0], [0.5, 0.01], [0.5, 0.5]])
    np.testing.assert_allclose(F.input_events(t, u), [0.2, 0.4, 0.5])
    np.testing.assert_allclose(F.input_events(t, u, tol=0.05), [0.2, 0.5])
    np.testing.assert_allclose(F.input_events(t, u[:, 0] + 1, include_first=True), [0.0, 0.2])
    assert F.input_events([], []).shape == (0,)
    with pytest.raises(ValueError):
        F.input_events(t, u[:3])


@settings(deadline=None, max_examples=50)
@given(
    ev=hnp.arrays(np.float64, st.integers(0, 60), elements=st.floats(0, 20)),
    duration=st.floats(0.3, 20.0),
    window=st.floats(0.2, 5.0),
)
def test_frequency_properties(ev, duration, window):
    f = F.input_frequency(ev, duration, window=window)
    assert np.all(f.rate >= 0) and np.all(np.isfinite(f.rate))
    assert np.all(f.window_end <= duration + 1e-9)
    assert f.counts.sum() <= f.n_events <= len(ev)
    assert f.mean_rate == pytest.approx(np.sum((ev >= 0) & (ev <= duration)) / duration)


# --- subsample sizes --------------------------------------------------------------------


def test_subsample_sizes_counts_and_index_arrays():
    assert S.subsample_sizes([5, 3, 0]).tolist() == [5, 3, 0]
    assert S.subsample_sizes(np.array([5, 3])).tolist() == [5, 3]
    assert S.subsample_sizes([np.array([1, 1, 2]), [], np.arange(7)]).tolist() == [2, 0, 7]
    rows = np.array([[0, 1], [0, 1], [2, 1], [0, 2]])
    assert S.subsample_sizes([rows, np.zeros((0, 2))]).tolist() == [3, 0]
    with pytest.raises(ValueError):
        S.subsample_sizes([-1])
    with pytest.raises(ValueError):
        S.subsample_sizes([1.5])
    with pytest.raises(ValueError):
        S.subsample_sizes([np.zeros((2, 2, 2))])


def test_subsample_stats():
    s = S.subsample_stats([[1, 2, 3], 5, 7, [4, 4]])
    assert s.sizes.tolist() == [3, 5, 7, 1]
    assert s.mean == 4.0 and s.median == 4.0 and s.min == 1 and s.max == 7
    assert s.std == pytest.approx(np.std([3, 5, 7, 1]))
    assert s.fraction is None
    assert S.subsample_stats([50, 101], library_size=101).fraction.tolist() == [50 / 101, 1.0]
    with pytest.raises(ValueError):
        S.subsample_stats([])
    with pytest.raises(ValueError):
        S.subsample_stats([1], library_size=0)
