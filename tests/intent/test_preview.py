"""The path-preview forecaster: least squares against its closed form, preview geometry,
lag recovery, bad input, and its use by the adaptive policy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.intent import IntentConfig
from mpteleop.intent.config import PreviewConfig, intent_preset
from mpteleop.intent.preview import ForgettingLeastSquares, PreviewForecaster, preview_features
from mpteleop.scenarios.path import Path
from mpteleop.settings import update


def test_forgetting_least_squares_matches_the_weighted_ridge_closed_form():
    rng = np.random.default_rng(0)
    n, p, lam, delta = 60, 4, 0.97, 50.0
    x = rng.normal(size=(n, p))
    y = x @ np.array([0.5, -1.0, 2.0, 0.1]) + 0.1 * rng.normal(size=n)
    fit = ForgettingLeastSquares(2, p, lam, delta)
    for i in range(n):
        fit.update(np.stack([x[i], x[i]]), y[i], np.array([True, i % 2 == 0]))
    weights = lam ** (n - 1 - np.arange(n))
    a = (x * weights[:, None]).T @ x + lam**n / delta * np.eye(p)
    b = (x * weights[:, None]).T @ y
    np.testing.assert_allclose(fit.w[0], np.linalg.solve(a, b), rtol=1e-8, atol=1e-10)
    # the masked fit learnt only the even samples
    even = np.arange(0, n, 2)
    w_even = lam ** (len(even) - 1 - np.arange(len(even)))
    a2 = (x[even] * w_even[:, None]).T @ x[even] + lam ** len(even) / delta * np.eye(p)
    b2 = (x[even] * w_even[:, None]).T @ y[even]
    np.testing.assert_allclose(fit.w[1], np.linalg.solve(a2, b2), rtol=1e-8, atol=1e-10)


def test_forgetting_least_squares_returns_prequential_errors_and_validates():
    fit = ForgettingLeastSquares(1, 1, 1.0)
    e = fit.update(np.array([[1.0]]), 2.0)
    assert e[0] == 2.0  # predicted 0 before learning
    assert np.isnan(fit.update(np.array([[1.0]]), 2.0, np.array([False]))[0])
    with pytest.raises(ValueError, match="forgetting"):
        ForgettingLeastSquares(1, 1, 0.0)
    with pytest.raises(ValueError, match="initial_scale"):
        ForgettingLeastSquares(1, 1, 0.9, -1.0)
    with pytest.raises(ValueError, match="trace_cap"):
        ForgettingLeastSquares(1, 1, 0.9, trace_cap=0.5)
    two = ForgettingLeastSquares(2, 3, 0.99)
    with pytest.raises(ValueError, match="shape"):  # the compiled step checks no bounds
        two.update(np.ones((1, 3)), 1.0)
    with pytest.raises(ValueError, match="mask"):
        two.update(np.ones((2, 3)), 1.0, np.array([True]))
    assert np.all(two.w == 0.0)  # refused updates leave the fits untouched


def _circle(radius: float, n: int = 2000) -> Path:
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return Path(np.c_[radius * np.cos(a), radius * np.sin(a), np.zeros(n)], closed=True)


def test_preview_on_a_circle_is_the_circle_turn_rate_at_every_lookahead():
    # a point at arc length L on a circle of radius R: bearing L/2R, chord 2R sin(L/2R),
    # so 2 v sin(α)/d = v/R whatever L
    radius, speed, omega_max = 5.0, 0.5, 3.0
    path = _circle(radius)
    f, s = preview_features(
        path, np.array([radius, 0.0, 0.0]), np.pi / 2, speed, (0.4, 1.0, 2.0), omega_max, None
    )
    np.testing.assert_allclose(f, speed / radius / omega_max, rtol=2e-3)
    assert s == pytest.approx(0.0, abs=1e-9)


def test_preview_straight_path_signs_and_degenerate_cases():
    path = Path(np.array([[0.0, 0, 0], [10.0, 0, 0]]))
    on = preview_features(path, np.array([1.0, 0, 0]), 0.0, 0.5, (1.0,), 3.0, None)[0]
    assert on[0] == pytest.approx(0.0, abs=1e-12)
    right = preview_features(path, np.array([1.0, -0.5, 0]), 0.0, 0.5, (1.0,), 3.0, None)[0]
    # the point (2, 0) seen from (1, -0.5): body (1, 0.5), d² = 1.25 → 2·0.5·0.5/1.25/3
    assert right[0] == pytest.approx(2 * 0.5 * 0.5 / 1.25 / 3.0)
    assert preview_features(path, np.array([1.0, -0.5, 0]), 0.0, 0.0, (1.0,), 3.0, None)[0][0] == 0
    # at the end of an open path the look-ahead point is the vehicle's own position
    end = preview_features(path, np.array([10.0, 0, 0]), 0.0, 0.5, (1.0,), 3.0, None)[0]
    assert end[0] == 0.0
    # 5 cm before the end and 5 cm to its side: the point is 7 cm away, counted as 0.5 m
    near = preview_features(path, np.array([9.95, -0.05, 0]), 0.0, 0.5, (1.0,), 3.0, None)[0]
    d = np.hypot(0.05, 0.05)
    assert near[0] == pytest.approx(2 * 0.5 * 0.05 / (d * 0.5) / 3.0)
    assert abs(near[0]) <= 4 * 0.5 / 3.0


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-20, 20),
    y=st.floats(-20, 20),
    yaw=st.floats(-10, 10),
    speed=st.floats(-2, 2),
)
def test_preview_features_are_finite_and_bounded(x, y, yaw, speed):
    path = _circle(3.0, 200)
    looks = np.array([0.4, 2.0])
    f, s = preview_features(path, np.array([x, y, 0.0]), yaw, speed, looks, 3.0, None)
    assert np.all(np.isfinite(f)) and np.isfinite(s)
    assert np.all(np.abs(f) <= 4 * abs(speed) / (looks * 3.0) + 1e-12)


def _operator_stream(lag_ticks: int, gain: float, noise: float, n: int, seed: int):
    """A stick that answers a preview feature ``lag_ticks`` ticks late."""
    rng = np.random.default_rng(seed)
    t = 0.1 * np.arange(n)
    feature = 0.6 * np.sin(2 * np.pi * t / 7.0) + 0.2 * np.sin(2 * np.pi * t / 2.3)
    stick = np.zeros(n)
    stick[lag_ticks:] = gain * feature[:-lag_ticks]
    stick += noise * rng.normal(size=n)
    return t, feature, stick


def test_forecaster_finds_the_delay_and_forecasts_what_is_meant_now():
    t, feature, stick = _operator_stream(3, 0.8, 0.005, 400, 0)
    fc = PreviewForecaster(1, lags=(0.1, 0.2, 0.3, 0.4, 0.5), min_readings=50)
    errors_stick, errors_fc = [], []
    for k in range(len(t)):
        if k > 100:
            out = fc.forecast(np.array([feature[k]]), stick[k])
            assert out is not None and out.model == -1
            meant = 0.8 * feature[k]  # the stick 0.3 s from now
            errors_fc.append(out.mean - meant)
            errors_stick.append(stick[k] - meant)
        fc.observe(t[k], stick[k], np.array([feature[k]]))
    assert fc.lag == pytest.approx(0.3)
    rms_fc = np.sqrt(np.mean(np.square(errors_fc)))
    rms_stick = np.sqrt(np.mean(np.square(errors_stick)))
    assert rms_fc < 0.2 * rms_stick
    assert out.intent_var == out.predictive_var >= fc.floor**2


def test_forecaster_leans_on_the_stick_when_the_path_says_nothing():
    rng = np.random.default_rng(1)
    n = 400
    t = 0.1 * np.arange(n)
    stick = np.cumsum(0.02 * rng.normal(size=n))  # a random walk the path does not explain
    unrelated = rng.normal(size=n)
    fc = PreviewForecaster(1, min_readings=50)
    errs = []
    for k in range(n):
        if k > 150:
            out = fc.forecast(np.array([unrelated[k]]), stick[k])
            errs.append(out.mean - stick[k])
        fc.observe(t[k], stick[k], np.array([unrelated[k]]))
    # close to persistence of the stick (its step is 0.02 per tick)
    assert np.sqrt(np.mean(np.square(errs))) < 0.06


def test_forecaster_bad_input_is_ignored_or_refused():
    fc = PreviewForecaster(2, min_readings=1)
    assert fc.forecast(np.zeros(2), 0.0) is None
    fc.observe(0.0, 0.1, np.array([0.1, 0.2]))
    fc.observe(0.1, np.nan, np.array([0.1, 0.2]))
    fc.observe(0.1, 0.1, np.array([np.inf, 0.2]))
    assert fc.counts.sum() == 0 and fc.n_history == 1
    with pytest.raises(ValueError, match="features"):
        fc.observe(0.2, 0.1, np.zeros(3))
    fc.observe(0.2, 0.1, np.zeros(2))
    with pytest.raises(ValueError, match="backwards"):
        fc.observe(0.1, 0.1, np.zeros(2))
    assert fc.forecast(np.zeros(2), np.nan) is None
    for kwargs in ({"lags": ()}, {"lags": (0.0,)}, {"min_readings": 0}, {"floor": 0.0}):
        with pytest.raises(ValueError):
            PreviewForecaster(1, **kwargs)


def _racetrack_run(assistance: str, intent=None, seconds: float = 40.0, seed: int = 0):
    from mpteleop.env import IntentRecordingOperator, run_episode
    from mpteleop.env.factory import build_env

    env = build_env("kinematic", assistance, "racetrack", max_duration=seconds, intent=intent)
    scenario, lib, policy = env.scenario, env.library, env.loop.policy
    operator = IntentRecordingOperator(scenario.make_operator("B"))
    episode = run_episode(env, operator, seed=seed)
    index = np.array([r.index for r in episode.records])
    executed = lib.space.normalized(np.maximum(index, 0))[:, 0]
    intent = np.array([u[0] for u in operator.intents])
    ok = np.isfinite(intent) & (index >= 0)
    error = np.sqrt(np.mean(((executed - intent)[ok] / lib.space.grids[0].normalized_step) ** 2))
    return policy, episode, float(error)


def test_policy_uses_the_preview_only_where_the_path_is_known():
    from mpteleop.assist import AdaptivePolicy
    from mpteleop.primitives import air_library, ground_library

    path = Path(np.array([[0.0, 0, 0], [10.0, 0, 0]]))
    lib = ground_library()
    for policy, expect in (
        (AdaptivePolicy(IntentConfig(), reference_path=path), True),
        (
            AdaptivePolicy(IntentConfig(preview=PreviewConfig(enabled=False)), reference_path=path),
            False,
        ),
        (AdaptivePolicy(IntentConfig()), False),
    ):
        policy.reset(lib, seed=0)
        assert (policy.preview is not None) is expect
    no_omega = air_library(channels=("v_x",), fixed={"omega": 0.0, "v_z": 0.0})
    policy = AdaptivePolicy(IntentConfig(), reference_path=path)
    policy.reset(no_omega, seed=0)
    assert policy.preview is None


def test_preview_forecasts_in_the_closed_loop_and_executes_closer_to_the_intent():
    """Simulated operator B on the racetrack for 40 s (kinematic vehicle, seed 0): after its
    warm-up the belief is centred on the preview forecast, and the executed actions are
    closer to B's intent than B's own stick (``none``) and than without the preview. The
    trend forecast alone executes further from it; its reversion gate opens for B's clean
    stick and gives B's own stick back."""
    policy, episode, err_preview = _racetrack_run("adaptive")
    lags = [r.info.get("preview_lag") for r in episode.records if r.info]
    assert policy.preview is not None and policy.preview.lag is not None
    assert any(lag is not None for lag in lags)
    _, _, err_none = _racetrack_run("none")
    _, _, err_trend = _racetrack_run(
        "adaptive", update(IntentConfig(), {"preview.enabled": False, "gate.kind": "off"})
    )
    _, _, err_gated = _racetrack_run("adaptive", IntentConfig(preview=PreviewConfig(enabled=False)))
    assert err_preview < err_none < err_trend
    assert abs(err_gated - err_none) <= 0.05 * err_none


def test_probe_preview_streams_report_the_forecast_against_the_raw_stick():
    """One racetrack lap of B without assistance: the forecast covers the lap after its
    warm-up, its figures are finite, and it is closer to B's intent than B's stick
    (open loop, seed 0: 0.55×; docs/intent.md)."""
    from mpteleop.diagnostics import probe

    res = probe.preview_streams(probe.ProbeConfig(seed=0, preview_operators=("B",)), IntentConfig())
    b = res["B"]
    assert res["mean_ratio"] == b["ratio"]
    assert 0.9 < b["forecast_share"] < 1.0  # 5 s of warm-up in a 143 s lap
    assert b["lag_s"] in IntentConfig().preview.lags
    assert np.isfinite(b["preview"]) and np.isfinite(b["raw"])
    assert b["ratio"] < 0.8
    lines = probe.format_preview(res)
    assert "mean ratio" in lines[0] and lines[1].split()[0] == "B"
    assert f"delay {b['lag_s']:.1f} s" in lines[1]
    with pytest.raises(ValueError, match="preview operators"):
        probe.ProbeConfig(preview_operators=("Z",))
    empty = probe.preview_streams(probe.ProbeConfig(preview_operators=()), IntentConfig())
    assert np.isnan(empty["mean_ratio"])


def test_preview_config_is_validated():
    for bad in (
        {"enabled": 1},
        {"lookaheads": ()},
        {"lookaheads": (0.0,)},
        {"lags": (-0.1,)},
        {"lags": (True,)},
        {"forgetting": 0.0},
        {"forgetting": 1.5},
        {"min_readings": 0},
    ):
        name = next(iter(bad))
        with pytest.raises(ValueError, match=f"preview.{name}"):
            update(IntentConfig(), {f"preview.{name}": bad[name]})
        with pytest.raises(ValueError, match=f"PreviewConfig.{name}"):
            PreviewConfig(**bad)
    assert PreviewConfig(lags=[0.2, 0.3]).lags == (0.2, 0.3)  # type: ignore[arg-type]
    assert not intent_preset("paper").preview.enabled
    assert not intent_preset("selective").preview.enabled


@settings(max_examples=40, deadline=None)
@given(
    sticks=st.lists(st.floats(-1, 1), min_size=5, max_size=80),
    scale=st.floats(1e-6, 1e3),
    dt=st.floats(0.01, 0.3),
)
def test_forecaster_never_produces_nan_or_leaves_the_stick_range(sticks, scale, dt):
    fc = PreviewForecaster(2, min_readings=3)
    rng = np.random.default_rng(len(sticks))
    for k, u in enumerate(sticks):
        f = scale * rng.normal(size=2)
        fc.observe(k * dt, u, f)
        out = fc.forecast(f, u)
        if out is not None:
            assert -1.0 <= out.mean <= 1.0
            assert np.isfinite(out.intent_var) and out.intent_var >= fc.floor**2
    assert np.all(np.isfinite(fc.full_fit.w)) and np.all(np.isfinite(fc.path_fit.P))


def test_least_squares_covariance_stays_bounded_without_excitation():
    # a straight stretch with a held stick: only the constant is excited; without the cap
    # the other directions would grow by 1/λ per sample and overflow (0.9^-7000 = inf)
    fit = ForgettingLeastSquares(1, 3, 0.9, 10.0, trace_cap=1e6)
    x = np.array([[0.0, 0.0, 1.0]])
    for _ in range(10_000):
        fit.update(x, 0.2)
    assert np.all(np.isfinite(fit.P)) and np.trace(fit.P[0]) <= 1e6 * 3 * 10.0 * (1 + 1e-9)
    assert fit.w[0, 2] == pytest.approx(0.2, abs=1e-4)
    # it still learns once the inputs move again
    for k in range(200):
        u = np.sin(0.3 * k)
        fit.update(np.array([[u, 0.0, 1.0]]), 0.5 * u + 0.2)
    np.testing.assert_allclose(fit.w[0, [0, 2]], [0.5, 0.2], atol=1e-3)


def test_forecaster_never_pairs_readings_across_a_gap():
    fc = PreviewForecaster(1, lags=(0.1, 0.2), min_readings=1)
    for k in range(20):
        fc.observe(0.1 * k, 0.1, np.array([0.2]))
    counts = fc.counts.copy()
    fc.observe(20.0, 0.5, np.array([0.2]))  # 18 s of silence: no row is τ old
    np.testing.assert_array_equal(fc.counts, counts)
    fc.observe(20.1, 0.5, np.array([0.2]))  # 0.1 s after: the 0.1 s lag pairs again
    np.testing.assert_array_equal(fc.counts, counts + np.array([1, 0]))


def test_policy_feeds_every_tick_and_starts_afresh_each_episode():
    """Held ticks (no new input) reach the preview too; reset forgets it."""
    from mpteleop.env import ScriptedOperator, run_episode
    from mpteleop.env.factory import build_env

    env = build_env("kinematic", "adaptive", "racetrack", max_duration=8.0)
    policy = env.loop.policy
    readings = np.repeat([0.0, 0.1, 0.1, 0.1, 0.2], 16)[:80]  # mostly held values
    episode = run_episode(env, ScriptedOperator(readings), seed=0)
    n = len(episode.records)
    held = sum(not r.new_input for r in episode.records)
    assert held > n // 2
    # every tick was observed: the longest lag (0.5 s = 5 ticks) pairs all but the first 5
    assert policy.preview.counts[-1] == n - 5
    sources = [r.info.get("forecast_source") for r in episode.records if r.info]
    assert sources[0] == "trend" and "preview" in sources  # after the 5 s warm-up
    policy.reset(env.library, seed=1)
    assert policy.preview.counts.sum() == 0 and policy.preview.lag is None
