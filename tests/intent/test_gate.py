"""The reversion gate (``IntentConfig.gate.kind="reversion"``): opens for a clean late stick,
stays closed for white stick noise, finite and bounded whatever it is fed."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.intent import IntentConfig
from mpteleop.intent.config import GateConfig, intent_preset
from mpteleop.intent.gate import ReversionGate
from mpteleop.intent.model import DimensionIntent, opening_window
from mpteleop.operators import OPERATORS, ScriptedIntentOperator
from mpteleop.operators.scripted_intent import sine_intent
from mpteleop.primitives import ground_library
from mpteleop.settings import update
from mpteleop.vehicles import VehicleState

STEP = 0.02  # grid step of the 101-value ω library, stick units


def _intent(**changes) -> DimensionIntent:
    cfg = IntentConfig(gate=GateConfig(kind="reversion", **changes))
    return DimensionIntent(ground_library().space.grids[0], cfg)


def _drive(dim: DimensionIntent, sticks, dt: float = 0.1) -> list[float]:
    """Feed the readings (one per ``dt`` s) as the policy does; the opening after each."""
    features = np.zeros((dim.grid.n, 1))
    out = []
    for k, u in enumerate(sticks):
        dim.update(float(u), dt * k)
        dim.predict(features, None, dim.next_forecast(0.1))
        out.append(dim.gate_opening)
    return out


def _white_noise_sine(seed: int, dt: float = 0.1) -> np.ndarray:
    """The probe's white-noise sine (period 6 s, noise 0.05) read every ``dt`` s for 18 s."""
    rng = np.random.default_rng(seed)
    k = np.arange(int(round(18.0 / dt)))
    return 0.5 * np.sin(2 * np.pi * dt * k / 6.0) + rng.normal(0, 0.05, k.size)


def _clean_late_sine(operator: str = "B", seed: int = 0, dt: float = 0.1) -> np.ndarray:
    """The simulated hand of ``operator`` steering the sine intent (the probe's hand
    stream), read every ``dt`` s for 18 s: a clean stick that moves at decisions, rings
    and trails the intent."""
    op = ScriptedIntentOperator(sine_intent(0.5, 6.0), OPERATORS[operator])
    op.reset(seed=seed)
    state = VehicleState(0.0, np.zeros(3), np.zeros(3), 0.0, 0.0)
    return np.array([op.act(dt * k, state)[0] for k in range(int(round(18.0 / dt)))])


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
    assert IntentConfig().gate.kind == "reversion"
    for preset in ("selective", "paper"):
        assert intent_preset(preset).gate.kind == "off"
    off = update(IntentConfig(), {"gate.kind": "off"})
    dim = DimensionIntent(ground_library().space.grids[0], off)
    assert dim.gate is None
    _drive(dim, _clean_late_sine()[:20])
    assert dim.gate_opening == 0.0


def test_gate_leaves_a_preview_forecast_alone():
    """The path preview's forecast (model −1) is judged by its own fit, not by the gate: the
    belief is the one without the gate even while the gate is open."""
    from mpteleop.intent.tracker import Forecast

    grid = ground_library().space.grids[0]
    gated, plain = _intent(), DimensionIntent(grid, update(IntentConfig(), {"gate.kind": "off"}))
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
    with pytest.raises(ValueError, match="gate.kind"):
        update(IntentConfig(), {"gate.kind": "maybe"})
    with pytest.raises(ValueError, match="reversion"):
        GateConfig(reversion=(0.4, 0.1))
    with pytest.raises(ValueError, match="gate.discount"):
        update(IntentConfig(), {"gate.discount": 0.0})
    with pytest.raises(ValueError, match="prior_weight"):
        GateConfig(prior_weight=-1.0)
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


# ---------------------------------------------------------------- sparse readings


def _old_rule(gate: ReversionGate) -> ReversionGate:
    """The same gate with the pairing window fixed at 2 × horizon (no interval estimate)."""
    gate.INTERVALS = 10**9  # never a full window of intervals
    gate.reset()
    return gate


def test_sparse_pairing_is_off_by_default():
    """By default readings 0.26 s apart are never scored (the gate stays open), and the
    default gate equals the sparse one at 10 Hz."""
    rng = np.random.default_rng(0)
    sticks = 0.3 + rng.normal(0, 0.15, 115)
    default = _intent()
    assert default.gate is not None and not default.gate.sparse
    g = _drive(default, sticks, 0.26)
    assert default.gate.pairs == 0 and min(g) == 1.0
    assert default.gate.interval == pytest.approx(0.26)  # estimated, not used
    a, b = _intent(), _intent(sparse=True)
    np.testing.assert_array_equal(_drive(a, sticks, 0.1), _drive(b, sticks, 0.1))
    with pytest.raises(ValueError, match="sparse"):
        GateConfig(sparse=1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="sparse"):
        ReversionGate(sparse=1)  # type: ignore[arg-type]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gate_pairs_sparse_readings_and_closes_for_white_stick_noise(seed):
    """Read every 0.26 s (the walking humanoid's two readings per step) the readings are
    scored against the next one, and white noise around a steady or slow intent closes
    the gate as at 10 Hz (measured mean opening 0.00; β̂ 0.4–1.1)."""
    rng = np.random.default_rng(seed)
    k = np.arange(115)  # 30 s
    for sticks in (
        0.3 + rng.normal(0, 0.15, k.size),
        0.06 * np.sin(2 * np.pi * 0.26 * k / 8.0) + rng.normal(0, 0.05, k.size),
    ):
        dim = _intent(sparse=True)
        g = _drive(dim, sticks, 0.26)
        assert dim.gate.pairs > 60
        assert dim.gate.interval == pytest.approx(0.26)
        assert np.mean(g[30:]) < 0.05


@pytest.mark.parametrize("operator", ["A", "B", "C", "N2"])
def test_gate_opens_for_a_clean_late_stick_at_sparse_readings(operator):
    """The hands' sine read every 0.26 s: their movement persists, the gate opens."""
    dim = _intent(sparse=True)
    g = _drive(dim, _clean_late_sine(operator, dt=0.26), 0.26)
    assert dim.gate.pairs > 40
    assert np.mean(g[15:]) > 0.8


def test_gate_pairs_sparse_readings_and_opens_for_a_persistent_stick():
    """A stick whose deviations from the band persist (each reading keeps what the band
    would have clipped) opens the gate at 0.26 s, and the old 0.1–0.2 s rule scored none."""
    gate = ReversionGate(horizon=0.1, prior_weight=4 * STEP**2, cap=3 * STEP, sparse=True)
    old = _old_rule(ReversionGate(horizon=0.1, prior_weight=4 * STEP**2, cap=3 * STEP, sparse=True))
    for k in range(40):
        u = 0.02 * k  # a steady drift the band (0.04 behind it) clips every time
        for gt in (gate, old):
            gt.observe(0.26 * k, u, (u - 0.06, u - 0.04))
    assert gate.pairs == 40 - 1 - ReversionGate.INTERVALS
    assert gate.reversion < 0.1 and gate.opening == 1.0
    assert old.pairs == 0


def test_gate_does_not_bridge_a_pause_at_sparse_readings():
    """At 0.26 s a missed reading (0.52 s) is scored, a 2 s pause is not; and the pause does
    not widen the window for the reading after it."""
    gate = ReversionGate(horizon=0.1, sparse=True)
    t = 0.0
    for _ in range(8):
        gate.observe(t, 0.5, (0.0, 0.1))
        t += 0.26
    n = gate.pairs
    gate.observe(t + 0.26, 0.5, (0.0, 0.1))  # one reading missed: 0.52 s, scored
    assert gate.pairs == n + 1
    t += 0.26 + 2.0  # a pause of 2 s: not scored
    gate.observe(t, 0.5, (0.0, 0.1))
    assert gate.pairs == n + 1
    assert gate.interval == pytest.approx(0.26)  # the median ignores the one pause
    gate.observe(t + 0.26, 0.5, (0.0, 0.1))
    assert gate.pairs == n + 2


def test_gate_needs_most_intervals_long_to_bridge_them():
    """Until five intervals are known the window is 0.1–0.2 s; a pause is bridged only
    when most of the five intervals before it are at least half as long (then it is the
    stream's interval); the interval ending at a reading never widens its own window."""
    gate = ReversionGate(horizon=0.1, sparse=True)
    for t in (0.0, 3.0, 8.0, 8.3, 8.6, 8.9):  # pauses, then 0.3 s: no full window yet
        gate.observe(t, 0.5, (0.0, 0.1))
    assert gate.pairs == 0 and gate.interval == pytest.approx(0.3)  # median of 3, 5, 0.3 ×3
    gate.observe(13.0, 0.5, (0.0, 0.1))  # 4.1 s > 2 × 0.3: not bridged
    assert gate.pairs == 0
    gate.observe(13.3, 0.5, (0.0, 0.1))
    assert gate.pairs == 1
    sparse = ReversionGate(horizon=0.1, sparse=True)
    for k in range(7):  # a stream read every 3 s: its readings are paired from the 7th on
        sparse.observe(3.0 * k, 0.5, (0.0, 0.1))
    assert sparse.pairs == 1


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.sampled_from([0.1, 0.1, 0.1, 0.1, 0.05, 0.02, 0.2, 0.3, 1.0]),
            st.floats(-1.0, 1.0),
            st.floats(-1.0, 1.0),
            st.floats(0.0, 0.2),
        ),
        min_size=1,
        max_size=80,
    )
)
def test_gate_at_10_hz_or_faster_is_the_old_rule(readings):
    """While at most two of any five intervals are longer than the horizon (readings at
    10 Hz or faster, the odd missed reading or pause), the interval estimate never moves
    the window: votes identical to the bit to the 0.1–0.2 s rule."""
    times, t, recent = [], 0.0, []
    for dt, *_ in readings:
        if dt > 0.1 and sum(recent[-4:]) >= 2:
            dt = 0.1  # at most two of any five intervals longer than the horizon
        recent.append(dt > 0.1)
        t = t + dt  # as the loop's tick times accumulate
        times.append(t)
    new = ReversionGate(horizon=0.1, cap=3 * STEP, prior_weight=4 * STEP**2, sparse=True)
    old = _old_rule(ReversionGate(horizon=0.1, cap=3 * STEP, prior_weight=4 * STEP**2, sparse=True))
    for tk, (_, u, lo, width) in zip(times, readings, strict=True):
        for gt in (new, old):
            gt.observe(tk, u, (lo, lo + width))
    assert (new.sxy, new.sxx, new.pairs) == (old.sxy, old.sxx, old.pairs)


def test_gate_ignores_bad_times_in_the_interval_estimate():
    """Non-finite readings or times are ignored; a time going backwards adds no interval."""
    gate = ReversionGate(horizon=0.1, sparse=True)
    for k in range(6):
        gate.observe(0.26 * k, 0.5, (0.0, 0.1))
    est = gate.interval
    gate.observe(np.nan, 0.5, (0.0, 0.1))
    gate.observe(2.0, np.inf, (0.0, 0.1))
    gate.observe(0.5, 0.5, (0.0, 0.1))  # backwards
    assert gate.interval == est
    gate.reset()
    assert gate.interval is None and gate.pairs == 0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 0.04), st.floats(-1.0, 1.0)), min_size=6, max_size=80))
def test_sparse_pairing_ignores_timing_jitter_at_10_hz(readings):
    """Readings 0.1 s apart plus up to 40 ms of jitter (a loaded computer's 10 Hz): the
    typical interval stays under 1.5 horizons, so ``sparse`` changes no vote."""
    new = ReversionGate(horizon=0.1, cap=3 * STEP, prior_weight=4 * STEP**2, sparse=True)
    old = ReversionGate(horizon=0.1, cap=3 * STEP, prior_weight=4 * STEP**2)
    t = 0.0
    for jitter, u in readings:
        t += 0.1 + jitter
        for gt in (new, old):
            gt.observe(t, u, (u - 0.05, u - 0.02))
    assert new.interval is not None and new.interval < 0.15
    assert (new.sxy, new.sxx, new.pairs) == (old.sxy, old.sxx, old.pairs)
