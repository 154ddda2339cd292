import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.intent import IntentConfig, draw, likelihood, moments, posterior, prior
from mpteleop.intent.config import BeliefConfig
from mpteleop.settings import update


def test_prior_uniform_at_start_and_peaked_at_last_action():
    cfg = BeliefConfig()
    p = prior(101, None, cfg)
    assert np.allclose(p, 1 / 101)
    p = prior(101, 70, cfg)
    assert p.sum() == pytest.approx(1.0) and np.argmax(p) == 70
    assert p.min() >= cfg.prior_uniform / 101 - 1e-15


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=101, max_size=101), st.integers(0, 100))
def test_posterior_normalised_floored_finite(r_hat, last):
    cfg = BeliefConfig()
    w = posterior(likelihood(np.array(r_hat), cfg), prior(101, last, cfg), cfg)
    assert np.all(np.isfinite(w))
    assert w.sum() == pytest.approx(1.0)
    assert w.min() >= cfg.floor / 101 - 1e-15


def test_likelihood_clips_negative_and_sharpens():
    cfg = BeliefConfig()
    lik = likelihood(np.array([-5.0, 0.0, 0.5, 1.0]), cfg)
    assert lik[0] == lik[1]
    assert lik[3] / lik[2] == pytest.approx((1.001 / 0.501) ** cfg.likelihood_power)


def test_draw_with_replacement_distinct_sorted_and_seeded():
    w = np.full(101, 1 / 101)
    a = draw(w, 101, np.random.default_rng(3))
    b = draw(w, 101, np.random.default_rng(3))
    assert np.array_equal(a, b) and np.all(np.diff(a) > 0)
    # coverage of N draws from a uniform belief: 1 − (1 − 1/N)^N ≈ 63 %
    sizes = [draw(w, 101, np.random.default_rng(s)).size for s in range(200)]
    assert 0.60 < np.mean(sizes) / 101 < 0.66
    assert draw(w, 20000, np.random.default_rng(0)).size == 101
    peaked = np.zeros(101)
    peaked[40] = 1.0
    assert draw(peaked, 101, np.random.default_rng(0)).tolist() == [40]


def test_moments():
    w = np.zeros(5)
    w[[1, 3]] = 0.5
    assert moments(w, np.arange(5.0)) == (2.0, 1.0)


@pytest.mark.parametrize(
    "kwargs, msg",
    [
        ({"reward.mode": "sometimes"}, "reward.mode"),
        ({"reward.queue_length": 0}, "reward.queue_length"),
        ({"reward.sigma_r": -1.0}, "reward.sigma_r"),
        ({"belief.floor": 1.5}, "belief.floor"),
        ({"features.bases": ("smoothness", "charm")}, "features.bases"),
        ({"reward.lwpr.w_gen": 2.0}, "reward.lwpr.w_gen"),
        ({"reward.lwpr.bogus": 1}, "unknown setting 'reward.lwpr.bogus'"),
        ({"sampling.n_samples": 0}, "sampling.n_samples"),
    ],
)
def test_config_validation(kwargs, msg):
    with pytest.raises(ValueError, match=msg):
        update(IntentConfig(), kwargs)


@pytest.mark.parametrize("width", ["scaled", "gain"])
@pytest.mark.parametrize("intent_var, noise_var", [(4e-4, 1e-4), (1e-4, 4e-3), (2e-3, 1e-6)])
def test_tracked_prior_width_closed_form(width, intent_var, noise_var):
    """Inside the change radius the belief is the Gaussian prior of the stated std:
    ``prior_scale`` √P (scaled) or P / √(P + r) (gain, the spread of the Kalman update),
    floored at ``prior_min_steps``."""
    from mpteleop.actions import ActionGrid
    from mpteleop.intent.model import DimensionIntent
    from mpteleop.intent.tracker import Forecast

    grid = ActionGrid("omega", -3.0, 3.0, 101)
    cfg = update(
        IntentConfig(),
        {"belief.prior_width": width, "belief.change_mass": 0.0, "gate.kind": "off"},
    )
    dim = DimensionIntent(grid, cfg)
    dim.reward.predict = lambda features: np.ones(features.shape[0])  # flat likelihood
    fc = Forecast(0.1, intent_var, intent_var + noise_var, 0)
    w = dim.predict(np.zeros((grid.n, 1)), 50, fc)
    step = grid.normalized_step
    if width == "gain":
        spread = intent_var / np.sqrt(intent_var + noise_var)
    else:
        spread = cfg.belief.prior_scale * np.sqrt(intent_var)
    std = max(spread, cfg.belief.prior_min_steps * step)
    expected = np.exp(-0.5 * ((grid.normalized_values - 0.1) / std) ** 2)
    np.testing.assert_allclose(w, expected / expected.sum(), rtol=1e-9, atol=1e-15)


def test_unknown_prior_width_is_refused():
    with pytest.raises(ValueError, match="prior_width"):
        BeliefConfig(prior_width="wide")
