"""The reversion gate (``IntentConfig.band_gate="reversion"``): opens for a clean late stick,
stays closed for white stick noise, finite and bounded whatever it is fed."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.intent import IntentConfig
from mpteleop.intent.config import intent_preset
from mpteleop.intent.gate import ReversionGate
from mpteleop.intent.model import DimensionIntent, opening_window
from mpteleop.operators import OPERATORS, ScriptedIntentOperator
from mpteleop.operators.scripted_intent import sine_intent
from mpteleop.primitives import ground_library
from mpteleop.vehicles import VehicleState

STEP = 0.02  # grid step of the 101-value ω library, stick units


def _intent(**changes) -> DimensionIntent:
    cfg = IntentConfig(band_gate="reversion", **changes)
    return DimensionIntent(ground_library().space.grids[0], cfg)


def _drive(dim: DimensionIntent, sticks) -> list[float]:
    """Feed the readings (one per 0.1 s) as the policy does; the opening after each."""
    features = np.zeros((dim.grid.n, 1))
    out = []
    for k, u in enumerate(sticks):
        dim.update(float(u), 0.1 * k)
        dim.predict(features, None, dim.next_forecast(0.1))
        out.append(dim.gate_opening)
    return out


def _white_noise_sine(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    k = np.arange(180)
    return 0.5 * np.sin(2 * np.pi * 0.1 * k / 6.0) + rng.normal(0, 0.05, k.size)


def _clean_late_sine(operator: str = "B", seed: int = 0) -> np.ndarray:
    """The simulated hand of ``operator`` steering the sine intent (the probe's hand
    stream): a clean stick that moves at decisions, rings and trails the intent."""
    op = ScriptedIntentOperator(sine_intent(0.5, 6.0), OPERATORS[operator])
    op.reset(seed=seed)
    state = VehicleState(0.0, np.zeros(3), np.zeros(3), 0.0, 0.0)
    return np.array([op.act(0.1 * k, state)[0] for k in range(180)])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gate_stays_closed_for_white_stick_noise(seed):
    g = _drive(_intent(), _white_noise_sine(seed))
    assert np.mean(g[30:]) < 0.15  # measured 0.004–0.09


def test_gate_stays_closed_for_a_noisy_steady_intent():
    rng = np.random.default_rng(0)
    g = _drive(_intent(), 0.3 + rng.normal(0, 0.15, 100))
    assert np.mean(g[30:]) < 0.05


@pytest.mark.parametrize("operator", ["A", "B", "C", "N2"])
def test_gate_opens_for_a_clean_late_stick(operator):
    g = _drive(_intent(), _clean_late_sine(operator))
    assert np.mean(g[30:]) > 0.8


def test_open_gate_offers_the_whole_library():
    dim = _intent()
    _drive(dim, _clean_late_sine())
    dim.gate.sxy, dim.gate.sxx = -1.0, 1.0  # β̂ ≈ −1: fully open
    w = dim.predict(np.zeros((dim.grid.n, 1)), None, dim.next_forecast(0.1))
    assert dim.gate_opening == 1.0
    assert np.all(w * dim.grid.n >= 1.0 - 1e-9)  # each candidate ≥ 1/K: all drawn


def test_gate_is_the_default_and_off_changes_nothing():
    assert IntentConfig().band_gate == "reversion"
    for preset in ("selective", "paper"):
        assert intent_preset(preset).band_gate == "off"
    dim = DimensionIntent(ground_library().space.grids[0], IntentConfig(band_gate="off"))
    assert dim.gate is None
    _drive(dim, _clean_late_sine()[:20])
    assert dim.gate_opening == 0.0


def test_gate_leaves_a_preview_forecast_alone():
    """The path preview's forecast (model −1) is judged by its own fit, not by the gate: the
    belief is the one without the gate even while the gate is open."""
    from mpteleop.intent.tracker import Forecast

    grid = ground_library().space.grids[0]
    gated, plain = _intent(), DimensionIntent(grid, IntentConfig(band_gate="off"))
    for dim in (gated, plain):
        dim.reward.predict = lambda features: np.ones(features.shape[0])
    assert gated.gate is not None and gated.gate.opening == 1.0  # starts open
    fc = Forecast(0.1, 4e-4, 5e-4, -1)
    w = gated.predict(np.zeros((grid.n, 1)), 50, fc)
    np.testing.assert_array_equal(w, plain.predict(np.zeros((grid.n, 1)), 50, fc))
    assert gated.gate_opening == 0.0
    trend = Forecast(0.1, 4e-4, 5e-4, 0)
    assert not np.array_equal(gated.predict(np.zeros((grid.n, 1)), 50, trend), w)
    assert gated.gate_opening == 1.0


def test_gate_parameters_are_validated():
    with pytest.raises(ValueError, match="band_gate"):
        IntentConfig(band_gate="maybe")
    with pytest.raises(ValueError, match="gate_reversion"):
        IntentConfig(gate_reversion=(0.4, 0.1))
    with pytest.raises(ValueError, match="gate_discount"):
        IntentConfig(gate_discount=0.0)
    with pytest.raises(ValueError, match="gate_prior_weight"):
        IntentConfig(gate_prior_weight=-1.0)
    with pytest.raises(ValueError):
        ReversionGate(horizon=0.0)


def test_gate_never_pairs_across_a_gap():
    gate = ReversionGate(horizon=0.1)
    gate.observe(0.0, 0.5, (0.0, 0.1))
    gate.observe(1.0, 0.5, (0.0, 0.1))  # 1 s later: beyond 2 × horizon, not scored
    assert gate.pairs == 0
    gate.observe(1.1, 0.2, (0.0, 0.1))  # 0.1 s later: scored (reverted 0.3 of 0.4)
    assert gate.pairs == 1
    assert gate.sxy / gate.sxx == pytest.approx(0.75)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(0.0, 0.5),
            st.one_of(st.floats(-1e3, 1e3), st.sampled_from([np.nan, np.inf, -np.inf])),
            st.floats(-2.0, 2.0),
            st.floats(0.0, 2.0),
        ),
        min_size=1,
        max_size=60,
    )
)
def test_gate_is_finite_and_bounded(readings):
    gate = ReversionGate(horizon=0.1, cap=3 * STEP, prior_weight=4 * STEP**2)
    t = 0.0
    for dt, u, lo, width in readings:
        t += dt
        gate.observe(t, u, (lo, lo + width))
        assert np.isfinite(gate.reversion)
        assert -1.0 - 1e-12 <= gate.reversion <= 2.0 + 1e-12
        assert 0.0 <= gate.opening <= 1.0


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(0.0, 1.0))
def test_opening_window_is_a_contiguous_distribution(centre, g):
    values = ground_library().space.grids[0].normalized_values
    w = opening_window(values, centre, g, values.size)
    assert w.sum() == pytest.approx(1.0)
    idx = np.flatnonzero(w > 0)
    assert idx.size >= 1 and np.all(np.diff(idx) == 1)
