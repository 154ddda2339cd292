"""The scripted-intent operator: the simulated hand and device with a known intent."""

import math

import numpy as np
import pytest

from mpteleop.operators import OPERATORS, OperatorParams, ScriptedIntentOperator
from mpteleop.operators.scripted_intent import corner_intent, sine_intent, step_intent
from mpteleop.vehicles import VehicleState

STATE = VehicleState(0.0, np.zeros(3), np.zeros(3), 0.0, 0.0)
CLEAN = OperatorParams(
    tremor=0.0, motor_noise=0.0, motor_noise_floor=0.0, deadband=0.0, resolution=0.0
)


def _reads(op, n, dt=0.1, seed=0):
    op.reset(seed=seed)
    return np.array([op.act(dt * k, STATE)[0] for k in range(n)])


def test_noise_free_step_overshoots_by_the_second_order_closed_form():
    """One decision to a constant intent: the stick follows the underdamped step response,
    whose first peak is 1 + exp(−ζπ/√(1−ζ²)) times the step."""
    params = OperatorParams(
        tremor=0.0,
        motor_noise=0.0,
        motor_noise_floor=0.0,
        deadband=0.0,
        resolution=0.0,
        threshold=0.05,
        refractory=10.0,
    )
    op = ScriptedIntentOperator(lambda t: 0.4, params)
    x = _reads(op, 300, dt=0.001)
    z = params.zeta
    peak = 1.0 + math.exp(-z * math.pi / math.sqrt(1.0 - z * z))
    assert x.max() == pytest.approx(0.4 * peak, rel=2e-3)
    t_peak = math.pi / (params.omega_n * math.sqrt(1.0 - z * z))
    assert 0.001 * int(np.argmax(x)) == pytest.approx(t_peak, abs=0.002)


def test_settles_on_a_constant_intent_and_reports_it():
    op = ScriptedIntentOperator(lambda t: -0.3, CLEAN)
    x = _reads(op, 60)
    assert x[-1] == pytest.approx(-0.3, abs=1e-3)
    assert op.last_intent()[0] == -0.3


def test_readings_ignore_the_state_and_repeat_with_the_seed():
    fn = sine_intent(0.5, 6.0)
    a = _reads(ScriptedIntentOperator(fn, OPERATORS["C"]), 100, seed=3)
    op = ScriptedIntentOperator(fn, OPERATORS["C"])
    op.reset(seed=3)
    moved = VehicleState(0.0, np.array([5.0, -2.0, 1.0]), np.ones(3), 1.0, 0.3)
    b = np.array([op.act(0.1 * k, moved)[0] for k in range(100)])
    np.testing.assert_array_equal(a, b)
    c = _reads(ScriptedIntentOperator(fn, OPERATORS["C"]), 100, seed=4)
    assert not np.array_equal(a, c)


def test_stick_trails_a_moving_intent():
    """The hand responds after decisions: the stick lags a sine intent (by 0.2–0.5 s)."""
    fn = sine_intent(0.5, 6.0)
    x = _reads(ScriptedIntentOperator(fn, OPERATORS["B"]), 300)
    u = np.array([fn(0.1 * k) for k in range(300)])
    corr = [np.dot(x[lag:], u[: 300 - lag]) for lag in range(11)]
    assert 2 <= int(np.argmax(corr)) <= 5
    assert np.all(np.abs(x) <= 1.0)


def test_intent_is_clipped_and_non_finite_intent_raises():
    x = _reads(ScriptedIntentOperator(lambda t: 3.0, CLEAN), 40)
    assert np.all(x <= 1.0) and x[-1] == pytest.approx(1.0, abs=1e-3)
    op = ScriptedIntentOperator(lambda t: float("nan"), CLEAN)
    op.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        op.act(0.0, STATE)
    with pytest.raises(TypeError):
        ScriptedIntentOperator(0.5, CLEAN)


def test_intent_shapes():
    steps = step_intent((0.1, -0.2), 3.0)
    assert steps(0.0) == 0.1 and steps(2.99) == 0.1 and steps(3.0) == -0.2 and steps(6.5) == 0.1
    tri = corner_intent(0.6, 8.0)
    assert tri(0.0) == pytest.approx(-0.6) and tri(4.0) == pytest.approx(0.6)
    assert tri(2.0) == pytest.approx(0.0) and tri(8.0) == pytest.approx(-0.6)
    assert sine_intent(0.5, 6.0)(1.5) == pytest.approx(0.5)
    for bad in (
        lambda: sine_intent(0.5, 0.0),
        lambda: step_intent((), 1.0),
        lambda: corner_intent(float("nan"), 1.0),
    ):
        with pytest.raises(ValueError):
            bad()
