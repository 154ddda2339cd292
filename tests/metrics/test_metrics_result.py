"""Tests of TrialResult, TrialStatus and summarize."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mpteleop.metrics import (
    TrialResult,
    TrialStatus,
    input_frequency,
    lap_progress,
    path_distance_stats,
    steering_entropy,
    summarize,
)


def circle(radius=5.0, n=200):
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([radius * np.cos(th), radius * np.sin(th), np.ones(n)], axis=1)


def make_trial(q=2, seed=0, **kw):
    rng = np.random.default_rng(seed)
    t = np.arange(0, 20, 0.1)  # one sample per input period (10 Hz)
    stick = np.cumsum(rng.normal(scale=0.05, size=(t.size, q)), axis=0)
    th = 0.4 * t
    pos = np.stack([5 * np.cos(th), 5 * np.sin(th), np.ones_like(t)], axis=1)
    pos[:, :2] += rng.normal(scale=0.05, size=(t.size, 2))
    fields = dict(
        time=t,
        stick=stick,
        action=np.round(stick, 1),
        position=pos,
        event_times=t[::3],
        subsample_size=rng.integers(1, 50, t.size),
        metadata={"operator": "op1", "condition": "adaptive", "trial": 3, "seed": seed},
        signals={"belief_mean": rng.normal(size=t.size)},
    )
    fields.update(kw)
    return TrialResult(**fields)


def test_construction_converts_and_freezes():
    r = TrialResult(time=[0, 1, 2], stick=[0.0, 1.0, 2.0])
    assert r.stick.shape == (3, 1) and r.n_dims == 1 and r.n_samples == 3
    assert r.duration == 2.0 and r.status is TrialStatus.COMPLETED
    assert r.event_times.shape == (0,) and r.action is None and r.position is None
    with pytest.raises(ValueError):
        r.time[0] = 5.0  # read-only
    with pytest.raises(AttributeError):
        r.status = TrialStatus.FAILED  # frozen dataclass
    src = np.zeros(3)
    r2 = TrialResult(time=[0, 1, 2], stick=src)
    src[0] = 9.0
    assert r2.stick[0, 0] == 0.0  # copied, not aliased


def test_status_enum():
    assert {s.value for s in TrialStatus} == {"completed", "timeout", "failed"}
    r = TrialResult(time=[0.0], stick=[0.0], status="timeout")
    assert r.status is TrialStatus.TIMEOUT
    with pytest.raises(ValueError):
        TrialResult(time=[0.0], stick=[0.0], status="crashed")


@pytest.mark.parametrize(
    "kw",
    [
        {"time": [], "stick": []},
        {"time": [0, 2, 1], "stick": [0, 0, 0]},
        {"time": [0, np.nan], "stick": [0, 0]},
        {"time": [0, 1], "stick": [0, 0, 0]},
        {"time": [0, 1], "stick": [0, 0], "action": np.zeros((2, 2))},
        {"time": [0, 1], "stick": [0, 0], "position": np.zeros((3, 3))},
        {"time": [0, 1], "stick": [0, 0], "subsample_size": [1, -2]},
        {"time": [0, 1], "stick": [0, 0], "duration": -1.0},
        {"time": [0, 1], "stick": [0, 0], "input_rate": 0.0},
    ],
)
def test_construction_rejects_bad_fields(kw):
    with pytest.raises(ValueError):
        TrialResult(**kw)


def test_dict_round_trip_through_json():
    r = make_trial(step_times=np.arange(0, 20, 0.8), status=TrialStatus.TIMEOUT, input_rate=10.0)
    pos = np.array(r.position)
    pos[5] = np.nan  # NaN must survive as strict JSON (null) and come back as NaN
    r = TrialResult(**{**{f: getattr(r, f) for f in r.__dataclass_fields__}, "position": pos})
    text = json.dumps(r.to_dict(), allow_nan=False)
    back = TrialResult.from_dict(json.loads(text))
    for name in ("time", "stick", "action", "event_times", "subsample_size", "step_times"):
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    np.testing.assert_array_equal(back.position, r.position)  # NaN-aware equality
    assert np.isnan(back.position[5]).all()
    assert back.subsample_size.dtype == np.int64
    assert back.status is TrialStatus.TIMEOUT and back.duration == r.duration
    assert back.input_rate == 10.0 and back.metadata == r.metadata
    np.testing.assert_array_equal(back.signals["belief_mean"], r.signals["belief_mean"])
    assert back.to_dict() == json.loads(text)


def test_from_dict_rejects_unknown_keys_and_formats():
    d = make_trial().to_dict()
    with pytest.raises(ValueError, match="unknown keys"):
        TrialResult.from_dict({**d, "colour": "red"})
    with pytest.raises(ValueError, match="format"):
        TrialResult.from_dict({**d, "version": 99})


def test_summarize_matches_the_metric_functions():
    r = make_trial()
    path = circle()
    alpha = np.array([0.05, 0.08])
    row = summarize(r, alpha, path=path, library_size=101)
    assert list(row)[:4] == ["operator", "condition", "trial", "seed"]
    h = steering_entropy(r.stick, alpha)
    assert row["steering_entropy_0"] == h[0] and row["steering_entropy_1"] == h[1]
    assert row["steering_entropy"] == pytest.approx(h.mean())
    f = input_frequency(r.event_times, r.duration)
    assert row["input_rate_hz"] == f.mean_rate and row["n_inputs"] == f.n_events
    assert row["input_rate_trend_hz_per_s"] == f.trend()
    assert row["subsample_size_mean"] == pytest.approx(r.subsample_size.mean())
    assert row["subsample_fraction_mean"] == pytest.approx(r.subsample_size.mean() / 101)
    d = path_distance_stats(r.position, path, closed=True)
    assert row["path_distance_rms_m"] == d.rms
    lap = lap_progress(path, r.position, r.time)
    assert row["lap_completed"] and row["lap_time_s"] == lap.lap_time
    assert row["lap_time_s"] == pytest.approx(2 * np.pi / 0.4, rel=0.02)
    assert row["status"] == "completed" and row["duration_s"] == pytest.approx(19.9)
    # flat: every value is a scalar that csv/json can write
    assert all(isinstance(v, (str, int, float, bool)) for v in row.values())
    json.dumps(row)


def test_summarize_single_dimension_and_optional_parts():
    r = make_trial(q=1, position=None, subsample_size=None, step_times=[0, 5, 10, 15])
    row = summarize(r, 0.05)
    assert "steering_entropy_0" not in row
    assert row["steering_entropy"] == steering_entropy(r.stick[:, 0], 0.05)
    assert row["n_steps"] == 3 and "subsample_size_mean" not in row
    assert "path_distance_mean_m" not in row
    assert "steering_entropy" not in summarize(r, None)
    with pytest.raises(ValueError, match="no positions"):
        summarize(r, 0.05, path=circle())
    open_row = summarize(make_trial(q=1), None, path=circle(), closed_path=False)
    assert "path_distance_mean_m" in open_row and "lap_time_s" not in open_row


def test_summarize_resamples_the_stick_at_the_input_rate():
    t = np.arange(0, 10, 0.01)  # 100 Hz log
    held = np.repeat(np.random.default_rng(3).normal(size=100), 10)  # stick held 0.1 s
    r = TrialResult(time=t, stick=held, input_rate=10.0)
    assert summarize(r, 0.3)["steering_entropy"] == steering_entropy(held[::10], 0.3)


def test_summarize_lap_not_completed_and_failure_status():
    t = np.linspace(0, 5, 50)
    th = 0.5 * t
    pos = np.stack([5 * np.cos(th), 5 * np.sin(th), np.ones_like(t)], axis=1)
    r = TrialResult(time=t, stick=np.zeros(50), position=pos, status=TrialStatus.FAILED)
    row = summarize(r, None, path=circle())
    assert row["status"] == "failed" and row["lap_completed"] is False
    assert math.isnan(row["lap_time_s"])


def test_summarize_metadata_collision():
    r = TrialResult(time=[0, 1], stick=[0, 0], metadata={"status": "x"})
    with pytest.raises(ValueError, match="collide"):
        summarize(r, None)
