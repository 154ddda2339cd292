"""Simulated operator: contract, seeding, delay, refractory period, bounds, parameters."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.diagnostics.plausibility import ideal_unicycle_trial
from mpteleop.operators import OPERATORS, Operator, OperatorParams, SimulatedOperator, get_operator
from mpteleop.scenarios import Path, get_scenario
from mpteleop.vehicles import VehicleState

STRAIGHT = Path([[-10.0, 0.0, 1.0], [200.0, 0.0, 1.0]])
QUIET = dict(deadband=0.0, resolution=0.0, tremor=0.0)  # make every stick movement visible
# … and no perception error (it makes the reference operator steer at random times)
CLEAN = dict(QUIET, position_noise=0.0, heading_noise=0.0)


def straight_state(t, y=0.0, yaw=0.0):
    return VehicleState(t, np.array([0.5 * t, y, 1.0]), np.array([0.5, 0.0, 0.0]), yaw, 0.0)


def run_open_loop(op, times, y_of_t):
    return np.array([op.act(t, straight_state(t, y_of_t(t)))[0] for t in times])


def test_protocol_and_custom_operator():
    op = get_operator("A", STRAIGHT)
    assert isinstance(op, Operator)

    class Hold:
        """Minimal custom operator: a constant left turn."""

        def reset(self, *, seed=None):
            pass

        def act(self, t, state):
            return np.array([0.2])

    assert isinstance(Hold(), Operator)
    trial = ideal_unicycle_trial(get_scenario("lemniscate"), Hold(), seed=0)
    assert trial.truncated and not trial.terminated  # circles forever, the time limit ends it


def test_act_contract():
    op = SimulatedOperator(STRAIGHT)
    with pytest.raises(RuntimeError):
        op.act(0.0, straight_state(0.0))
    op.reset(seed=1)
    r = op.act(0.0, straight_state(0.0))
    assert r.shape == (1,) and r.dtype == float
    np.testing.assert_array_equal(op.act(0.0, straight_state(0.0)), r)  # same t: same reading
    op.act(0.1, straight_state(0.1))
    with pytest.raises(ValueError):
        op.act(0.05, straight_state(0.05))
    with pytest.raises(ValueError):
        op.act(0.2, VehicleState(0.2, np.array([np.nan, 0, 1.0]), np.zeros(3), 0.0, 0.0))


def test_satisficing_on_track_no_decisions():
    op = get_operator("C", STRAIGHT, **QUIET)
    op.reset(seed=0)
    u = run_open_loop(op, np.arange(0, 10, 0.1), lambda t: 0.0)
    assert np.all(u == 0.0) and op.decisions_ == []


def lemniscate_trial(name, seed, **overrides):
    sc = get_scenario("lemniscate")
    op = sc.make_operator(name, **overrides)
    return op, ideal_unicycle_trial(sc, op, seed=seed)


@pytest.mark.parametrize("name", sorted(OPERATORS))
def test_same_seed_identical_different_seed_different(name):
    op1, a = lemniscate_trial(name, 7)
    op2, b = lemniscate_trial(name, 7)
    np.testing.assert_array_equal(a.stick, b.stick)
    np.testing.assert_array_equal(a.position, b.position)
    assert op1.decisions_ == op2.decisions_
    _, c = lemniscate_trial(name, 8)
    n = min(len(a.stick), len(c.stick))
    assert not np.array_equal(a.stick[:n], c.stick[:n])
    # reseeding the same object reproduces the trial (Gymnasium reset semantics)
    sc = get_scenario("lemniscate")
    again = ideal_unicycle_trial(sc, op1, seed=7)
    np.testing.assert_array_equal(again.stick, a.stick)


def test_reset_without_seed_continues_stream():
    op = get_operator("B", STRAIGHT)
    op.reset(seed=3)
    x1 = op.np_random_motor.standard_normal()
    op.reset()
    x2 = op.np_random_motor.standard_normal()
    op.reset(seed=3)
    assert op.np_random_motor.standard_normal() == x1 != x2


@pytest.mark.parametrize("name", sorted(OPERATORS))
@pytest.mark.parametrize("read_dt", [0.1, 0.01])
@pytest.mark.parametrize("perception", ["linear", "hold"])
def test_step_reaches_stick_not_before_delay(name, read_dt, perception):
    """A lateral jump first observed at t_s (last unchanged observation at t_s − dt).

    Linear interpolation treats the jump as a ramp over (t_s − dt, t_s]: no stick change
    before (t_s − dt) + delay. Zero-order hold is strictly causal: none before t_s + delay.
    """
    t_s = 2.0
    times = np.round(np.arange(0.0, 4.0, read_dt), 10)
    op_ref = get_operator(name, STRAIGHT, perception=perception, **CLEAN)
    op_step = get_operator(name, STRAIGHT, perception=perception, **CLEAN)
    op_ref.reset(seed=5)
    op_step.reset(seed=5)
    u_ref = run_open_loop(op_ref, times, lambda t: 0.0)
    u_step = run_open_loop(op_step, times, lambda t: 1.0 if t >= t_s - 1e-9 else 0.0)
    delay = op_step.params.delay
    differs = times[u_ref != u_step]
    assert len(differs) > 0, "the operator never reacted to a 1 m jump"
    first = differs[0]
    t_prev_obs = t_s - read_dt  # last observation before the jump
    earliest = t_prev_obs + delay if perception == "linear" else t_s + delay
    assert first >= earliest - 1e-9
    assert first <= t_s + delay + read_dt + op_step.params.substep + 1e-9
    # first decision happens after the delay as well, and turns towards the path (right)
    t_dec, wanted, _ = op_step.decisions_[0]
    assert t_dec >= earliest - 1e-9 and wanted < 0


@pytest.mark.parametrize("name", sorted(OPERATORS))
def test_refractory_period_between_decisions(name):
    op, trial = lemniscate_trial(name, 11)
    times = np.array([d[0] for d in op.decisions_])
    assert len(times) > 5
    assert np.min(np.diff(times)) >= op.params.refractory - 1e-9


@settings(max_examples=15, deadline=None)
@given(
    st.sampled_from(sorted(OPERATORS)),
    st.integers(0, 2**32 - 1),
    st.floats(0.0, 0.3),
)
def test_stick_always_within_bounds(name, seed, tremor):
    """Wild observations (jumps, spins) saturate the stick but never push it past ±1."""
    op = get_operator(name, STRAIGHT, tremor=tremor)
    op.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for k in range(150):
        t = 0.1 * k
        pos = np.array([rng.uniform(-20, 20), rng.uniform(-20, 20), 1.0])
        st_ = VehicleState(t, pos, np.zeros(3), rng.uniform(-10, 10), 0.0)
        r = op.act(t, st_)
        assert r.shape == (1,) and np.all(np.abs(r) <= 1.0) and np.all(np.isfinite(r))


def test_device_deadband_and_resolution():
    op = get_operator("B", STRAIGHT)
    p = op.params
    op.reset(seed=0)
    u = run_open_loop(op, np.arange(0, 6, 0.1), lambda t: 0.0 if t < 1 else 0.6)
    counts = u / p.resolution
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert op._device(0.9 * p.deadband) == 0.0
    assert op._device(1.0) == 1.0 and op._device(-1.5) == -1.0
    for x in (0.1, 0.37, 0.8):  # the operator's inverse of the device map
        assert op._deadzone(op._deadzone_inverse(x)) == pytest.approx(x)


def test_neuromuscular_lag_exact():
    """The closed-form stick dynamics match a fine numerical integration."""
    from scipy.integrate import solve_ivp

    op = get_operator("A", STRAIGHT)
    wn, z = op.params.omega_n, op.params.zeta
    sol = solve_ivp(
        lambda t, y: [y[1], wn**2 * (0.5 - y[0]) - 2 * z * wn * y[1]],
        (0, 0.7),
        [0.1, -0.3],
        rtol=1e-11,
        atol=1e-12,
    )
    x, v = op._propagate(0.1, -0.3, 0.5, 0.7)
    np.testing.assert_allclose([x, v], sol.y[:, -1], atol=1e-8)
    # composition: two half steps equal one step
    xa, va = op._propagate(*op._propagate(0.1, -0.3, 0.5, 0.35), 0.5, 0.35)
    np.testing.assert_allclose([xa, va], [x, v], atol=1e-12)
    # step-response overshoot of the second-order lag
    peak = max(op._propagate(0.0, 0.0, 1.0, t)[0] for t in np.linspace(0, 1, 2001))
    assert peak - 1 == pytest.approx(np.exp(-np.pi * z / np.sqrt(1 - z * z)), rel=1e-4)


def test_params_validation_and_registry():
    with pytest.raises(ValueError, match="delay"):
        OperatorParams(delay=-0.1)
    with pytest.raises(ValueError, match="zeta"):
        OperatorParams(zeta=1.0)
    with pytest.raises(ValueError, match="deadband"):
        OperatorParams(deadband=1.0)
    with pytest.raises(ValueError, match="substep"):
        OperatorParams(substep=0.2)
    with pytest.raises(ValueError):
        OperatorParams(tremor=float("nan"))
    with pytest.raises(TypeError):
        OperatorParams(delay="0.2")
    with pytest.raises(ValueError, match="perception"):
        OperatorParams(perception="cubic")
    with pytest.raises(ValueError, match="A, B, C"):
        get_operator("D", STRAIGHT)
    with pytest.raises(TypeError, match="bogus"):
        get_operator("A", STRAIGHT, bogus=2.0)
    with pytest.raises(TypeError):
        SimulatedOperator([[0, 0, 0], [1, 0, 0]])
    op = get_operator("A", STRAIGHT, delay=0.15)
    assert op.params.delay == 0.15 and OPERATORS["A"].delay != 0.15
    with pytest.raises(dataclasses.FrozenInstanceError):
        OPERATORS["A"].delay = 0.1


def test_presets_inside_literature_ranges():
    for p in OPERATORS.values():
        assert 0.14 <= p.delay <= 0.25
        assert 0.25 <= p.refractory <= 0.55
        assert 10.0 <= p.omega_n <= 12.0
        assert 0.2 <= p.zeta <= 0.3
        assert 0.05 <= p.deadband <= 0.1
        assert p.omega_max == 3.0
    assert len({dataclasses.astuple(p) for p in OPERATORS.values()}) == len(OPERATORS) == 6
    for name in ("A", "B", "C"):  # the practised presets have no novice behaviour
        p = OPERATORS[name]
        assert p.gain == 1.0 and p.pulse_hold == 0.0
        assert p.position_noise == 0.0 and p.heading_noise == 0.0


def test_novice_behaviours():
    # over-correction: the wanted reading scales with the gain
    base = get_operator("B", STRAIGHT)
    hot = get_operator("B", STRAIGHT, gain=1.5)
    state = VehicleState(0.0, np.array([0.0, 0.3, 1.0]), np.array([0.5, 0.0, 0.0]), 0.0, 0.0)
    for op in (base, hot):
        op.reset(seed=0)
        op.act(0.0, state)
    assert hot.last_intent()[0] == pytest.approx(1.5 * base.last_intent()[0])
    assert base.last_intent()[0] < 0  # the path is to the right (y = 0 below y = 0.3)
    # pulsive: after pulse_hold the command is released to the centre
    op = get_operator("B", STRAIGHT, pulse_hold=0.2, refractory=0.5)
    op.reset(seed=0)
    sticks = [op.act(0.1 * k, state)[0] for k in range(5)]
    assert op.decisions_ and max(abs(v) for v in sticks) > 0.05  # pushed
    assert op._cmd == 0.0  # released by t = 0.4 s
    # perception error: deterministic per seed, absent in the intent when off
    a = get_operator("B", STRAIGHT, position_noise=0.2, heading_noise=0.1)
    b = get_operator("B", STRAIGHT, position_noise=0.2, heading_noise=0.1)
    ia, ib = [], []
    for op, out in ((a, ia), (b, ib)):
        op.reset(seed=3)
        for k in range(20):
            op.act(0.1 * k, state)
            out.append(op.last_intent()[0])
    assert ia == ib and np.std(ia) > 0  # the perceived position wanders
    with pytest.raises(ValueError, match="gain"):
        OperatorParams(gain=0.0)
    with pytest.raises(ValueError, match="perception_tau"):
        OperatorParams(perception_tau=0.0)


def test_start_on_crossing_without_start_s_picks_heading_branch():
    sc = get_scenario("lemniscate")
    with_s = sc.make_operator("B")
    without = get_operator("B", sc.operator_plan)  # no start_s: heading decides the branch
    a = ideal_unicycle_trial(sc, with_s, seed=2)
    b = ideal_unicycle_trial(sc, without, seed=2)
    np.testing.assert_array_equal(a.stick, b.stick)
    # heading along the second branch at the crossing: the estimate starts there
    op = get_operator("B", sc.operator_plan)
    op.reset(seed=0)
    yaw2 = sc.path.yaw_at(sc.path.length / 2 + 1e-6)
    op.act(0.0, VehicleState(0.0, sc.start_position, np.zeros(3), yaw2, 0.0))
    assert op._s_est == pytest.approx(sc.path.length / 2, abs=0.05)


def test_operators_do_not_import_scenarios():
    import subprocess
    import sys

    code = "import sys, mpteleop.operators; assert 'mpteleop.scenarios' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_every_parameter_documented_with_units():
    doc = OperatorParams.__doc__
    for f in dataclasses.fields(OperatorParams):
        assert f"{f.name} :" in doc, f"{f.name} is not documented"
    for f in dataclasses.fields(OperatorParams):
        if f.name != "perception":
            block = doc.split(f"{f.name} :", 1)[1].split("\n    ", 2)[1]
            assert "[" in block and "]" in block, f"{f.name} has no unit in brackets"
