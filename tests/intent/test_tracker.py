"""The trend tracker (forecast of the raw input) and the tracked belief pieces."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.intent import belief as B
from mpteleop.intent.config import PRESET_NAMES, IntentConfig, TrackerConfig, intent_preset
from mpteleop.intent.tracker import TrendTracker, second_difference_noise


def test_noiseless_ramp_is_forecast_exactly():
    tr = TrendTracker(process_noise=(0.1,), noise_floor=1e-6)
    for k in range(40):
        tr.update(0.1 * k, -0.5 + 0.02 * k)
    f = tr.forecast(0.1)
    assert f.mean == pytest.approx(-0.5 + 0.02 * 40, abs=1e-4)
    assert tr.changes == 0


def test_steady_intent_forecast_averages_the_noise():
    rng = np.random.default_rng(0)
    tr = TrendTracker()
    err = []
    for k in range(200):
        if k >= 100:
            err.append(tr.forecast(0.1).mean - 0.3)
        tr.update(0.1 * k, 0.3 + rng.normal(0, 0.15))
    assert np.sqrt(np.mean(np.square(err))) < 0.3 * 0.15
    assert np.sqrt(tr.r) == pytest.approx(0.15, rel=0.3)


def test_jump_restarts_at_the_new_level():
    rng = np.random.default_rng(1)
    tr = TrendTracker()
    for k in range(30):
        tr.update(0.1 * k, -0.45 + rng.normal(0, 0.05))
    assert tr.update(3.0, 0.44)
    assert tr.changes == 1
    assert tr.forecast(0.1).mean == pytest.approx(0.44, abs=1e-9)


def test_second_difference_noise_ignores_a_line_and_a_jump():
    assert second_difference_noise(np.linspace(0, 1, 20), 1e-3) == pytest.approx(1e-6)
    rng = np.random.default_rng(2)
    x = rng.normal(0, 0.1, 40)
    x[20:] += 1.0
    assert np.sqrt(second_difference_noise(x, 1e-3)) == pytest.approx(0.1, rel=0.35)
    assert np.isnan(second_difference_noise(np.zeros(3), 1e-3))


def test_tracker_validation_and_forecast_before_input():
    with pytest.raises(ValueError):
        TrendTracker(process_noise=())
    with pytest.raises(ValueError):
        TrendTracker(change_threshold=0.0)
    with pytest.raises(RuntimeError):
        TrendTracker().forecast(0.1)
    with pytest.raises(ValueError):
        TrendTracker().update(0.0, float("nan"))


@settings(max_examples=40, deadline=None)
@given(
    mean=st.floats(-2, 2),
    std=st.floats(1e-3, 2.0),
    radius=st.floats(0.0, 3.0),
)
def test_belief_pieces_are_normalised(mean, std, radius):
    values = np.linspace(-1, 1, 101)
    p = B.tracked_prior(values, mean, std)
    assert np.all(np.isfinite(p)) and p.sum() == pytest.approx(1.0) and np.all(p >= 0)
    c = B.change_component(values, mean, radius)
    if c is not None:
        assert c.sum() == pytest.approx(1.0)
        assert np.all(c[np.abs(values - mean) <= radius] == 0)


def test_change_component_has_equal_mass_per_octave():
    values = np.arange(1, 1025, dtype=float)
    c = B.change_component(values, 0.0, 0.5)
    octaves = [c[(values >= 2**j) & (values < 2 ** (j + 1))].sum() for j in range(4, 9)]
    assert max(octaves) / min(octaves) < 1.05


def test_systematic_draws_have_floor_or_ceiling_counts():
    rng = np.random.default_rng(0)
    w = rng.random(50)
    w /= w.sum()
    k = 200
    cdf = np.cumsum(w)
    for _ in range(20):
        u = (rng.random() + np.arange(k)) / k
        counts = np.bincount(np.searchsorted(cdf / cdf[-1], u, side="right"), minlength=50)
        assert np.all(counts >= np.floor(k * w) - 1e-9) and np.all(counts <= np.ceil(k * w) + 1e-9)
    drawn = B.draw(w, k, np.random.default_rng(1), "systematic")
    assert set(np.flatnonzero(w * k >= 1.0)) <= set(drawn)
    with pytest.raises(ValueError):
        B.draw(w, k, rng, "other")


def test_presets_by_name():
    assert intent_preset("anticipating") == IntentConfig()
    paper = intent_preset("paper")
    assert paper.reward.mode == "rolling" and paper.sampling.method == "iid"
    assert paper.belief.prior == "executed"
    assert paper.features.bases == ("smoothness", "orthogonality", "time", "distance")
    assert paper.reward.lwpr.w_gen == 0.3
    assert set(PRESET_NAMES) == {"anticipating", "selective", "paper"}
    with pytest.raises(ValueError, match="valid"):
        intent_preset("nope")
    with pytest.raises(ValueError, match="belief.prior"):
        intent_preset("anticipating", {"belief.prior": "bad"})
    with pytest.raises(ValueError, match="process_noise"):
        TrackerConfig(process_noise=(-1.0,))
