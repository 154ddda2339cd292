"""TeleopLoop's contract for bad input, the stale-input rule and bounded memory."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpteleop.assist import DirectPolicy, LowPassPolicy
from mpteleop.primitives import MotionState, air_library, ground_library
from mpteleop.teleop import STOP_INDEX, LoopConfig, RecordBuffer, TeleopLoop, time_tolerance

LIB = ground_library()
AIR = air_library(n=5)


def make_loop(lib=LIB, policy=None, **cfg):
    loop = TeleopLoop(lib, policy or DirectPolicy(), LoopConfig(**cfg))
    loop.reset(MotionState.steady([0.5, 0, 0], [0, 0, 1]), seed=0)
    return loop


def public_state(loop):
    """Everything a caller can observe of the loop."""
    segs = [(s.state.t, s.index) for s in loop.trajectory.segments]
    recs = [(r.t, r.index, r.new_input, r.stale, r.switched) for r in loop.records]
    return dict(loop.counts), loop.index, segs, recs


def same_records(a, b):
    la, lb = a.log(), b.log()
    assert la.keys() == lb.keys()
    for k in la:
        np.testing.assert_array_equal(la[k], lb[k], err_msg=k)


BAD_READINGS = [
    np.array([0.1, 0.2]),  # wrong shape
    np.zeros((1, 1)),
    [],
    np.array([0.5 + 0.5j]),  # complex
    0.5 + 0j,
    np.array(["0.5"]),  # strings
    "0.5",
    np.array([True]),  # bool
    True,
    [None],  # objects
    {"x": 1.0},
]


@pytest.mark.parametrize("bad", BAD_READINGS, ids=repr)
def test_bad_reading_raises_and_leaves_the_loop_unchanged(bad):
    loop = make_loop()
    loop.step(0.0, np.array([0.2]))
    before = public_state(loop)
    with pytest.raises(ValueError, match="stick reading"):
        loop.step(0.1, bad)
    assert public_state(loop) == before


BAD_TIMES = [
    (math.nan, "finite"),
    (math.inf, "finite"),
    (-math.inf, "finite"),
    (0.05, "backwards"),  # before the previous step at 0.1
    (-1.0, "backwards"),
    (1e300, "limit"),
    (-2e10, "limit"),
    (10**400, "finite"),  # an int beyond the float range: OverflowError before
    (1j, "real number"),
    ("0.3", "real number"),
    (True, "real number"),
    (None, "real number"),
    (np.array([0.3]), "real number"),
]


@pytest.mark.parametrize("t, message", BAD_TIMES, ids=repr)
def test_bad_time_raises_and_leaves_the_loop_unchanged(t, message):
    loop = make_loop()
    loop.step(0.0, np.array([0.2]))
    loop.step(0.1, np.array([0.6]))
    before = public_state(loop)
    with pytest.raises(ValueError, match=message):
        loop.step(t, np.array([-0.4]))
    assert public_state(loop) == before
    # and the loop goes on exactly as one that never saw the bad call
    ref = make_loop()
    ref.step(0.0, np.array([0.2]))
    ref.step(0.1, np.array([0.6]))
    for k in range(2, 12):
        loop.step(0.1 * k, np.array([-0.4]))
        ref.step(0.1 * k, np.array([-0.4]))
    same_records(loop, ref)


def test_time_may_not_go_back_even_after_a_step_without_a_switch():
    loop = make_loop()
    loop.step(0.0, np.array([0.2]))  # switch at 0.0
    loop.step(0.5, np.array([0.2]))  # held: no switch, the anchor stays at 0.0
    with pytest.raises(ValueError, match="backwards"):
        loop.step(0.3, np.array([-0.9]))
    assert loop.trajectory.state.t == 0.0 and loop.index == 60


def test_the_first_step_may_not_precede_the_start():
    loop = make_loop()
    with pytest.raises(ValueError, match="backwards"):
        loop.step(-0.1, np.array([0.2]))
    assert loop.counts["steps"] == 0


def test_repeated_time_is_another_reading_at_the_same_instant():
    loop = make_loop()
    r0 = loop.step(0.0, np.array([0.2]))
    r1 = loop.step(0.0, np.array([0.2]))  # same reading again: nothing new
    assert r0.new_input and not r1.new_input and r1.index == r0.index
    r2 = loop.step(0.0, np.array([-0.8]))  # a change at the same instant: rate-limited
    assert r2.rate_limited and not r2.new_input and r2.index == r0.index
    r3 = loop.step(0.1, None)  # the deferred reading is used at the next allowed tick
    assert r3.new_input and r3.index == 10
    assert loop.counts["steps"] == 4


def test_repeated_time_switch_replaces_the_primitive_started_at_that_instant():
    loop = make_loop(input_rate_hz=1e12)  # no rate bound in practice
    loop.step(0.2, np.array([0.2]))
    loop.step(0.2, np.array([-0.8]))
    segs = loop.trajectory.segments
    assert [s.index for s in segs[-2:]] == [60, 10] and segs[-1].state.t == segs[-2].state.t
    out = loop.trajectory.sample(np.array([0.2, 1.0]))
    assert np.all(np.isfinite(out["x"]))


def test_real_number_readings_of_any_real_dtype_are_accepted():
    for reading in (np.array([1], dtype=np.int8), np.float32(0.25), 0.25, [0.25], (1,)):
        loop = make_loop()
        r = loop.step(0.0, reading)
        assert r.new_input and r.raw.dtype == np.float64


def test_record_does_not_alias_the_callers_array():
    loop = make_loop()
    u = np.array([0.3])
    r = loop.step(0.0, u)
    u[0] = -1.0
    assert r.raw[0] == 0.3


# ------------------------------------------------------------------ stale-input rule
def _tick_times(kind, n):
    if kind == "k/10":
        return [k / 10 for k in range(n)]
    if kind == "k*0.1":
        return [k * 0.1 for k in range(n)]
    t, out = 0.0, []  # accumulated: rounding error grows with k
    for _ in range(n):
        out.append(t)
        t += 0.1
    return out


@pytest.mark.parametrize("kind", ["k/10", "k*0.1", "sum"])
def test_stale_stop_comes_exactly_six_ticks_after_the_last_valid_reading(kind):
    """The rule ``t − t_valid > 0.5 s + 1 ns`` at 10 Hz: the sixth tick, for every k."""
    times = _tick_times(kind, 400)
    for last_valid in range(0, 380, 7):
        loop = make_loop()
        stop_at = None
        for k, t in enumerate(times[: last_valid + 12]):
            r = loop.step(t, np.array([0.3]) if k <= last_valid else None)
            if r.stale and stop_at is None:
                stop_at = k
                assert r.switched and r.index == STOP_INDEX
        assert stop_at == last_valid + 6, (kind, last_valid, stop_at)


def test_stale_rule_counts_from_the_start_without_any_reading():
    loop = make_loop()
    flags = [loop.step(k / 10, None).stale for k in range(8)]
    assert flags == [False] * 6 + [True, True]


@given(
    timeout_ticks=st.integers(1, 30),
    period=st.sampled_from([0.01, 0.02, 0.05, 0.1, 0.2, 1 / 3]),
    last_valid=st.integers(0, 3000),
)
@settings(max_examples=60, deadline=None)
def test_stale_rule_holds_exactly_for_any_integer_number_of_ticks(
    timeout_ticks, period, last_valid
):
    """Timeout = n ticks: the stop comes at tick n + 1 after the last valid reading."""
    loop = TeleopLoop(LIB, DirectPolicy(), LoopConfig(stale_timeout_s=timeout_ticks * period))
    loop.reset(MotionState.steady([0.5, 0, 0], [0, 0, 1]))
    t_valid = last_valid * period
    loop.step(t_valid, np.array([0.1]))
    stale = [loop.step((last_valid + j) * period, None).stale for j in range(1, timeout_ticks + 3)]
    assert stale == [False] * timeout_ticks + [True, True]


@pytest.mark.parametrize("t0", [1.7e9, 86400.0 * 365])
def test_stale_rule_is_exact_at_wall_clock_times_too(t0):
    for last_valid in range(0, 60, 7):
        loop = TeleopLoop(LIB, DirectPolicy())
        loop.reset(MotionState.steady([0.5, 0, 0], [0, 0, 1], t=t0))
        stop_at = None
        for k in range(last_valid + 10):
            r = loop.step(t0 + k / 10, np.array([0.3]) if k <= last_valid else None)
            if r.stale and stop_at is None:
                stop_at = k
        assert stop_at == last_valid + 6


def test_a_far_time_that_cannot_be_evaluated_raises_and_changes_nothing():
    loop = make_loop()
    loop.step(0.0, np.array([0.2]))
    before = public_state(loop)
    with pytest.raises(ValueError, match="limit"):
        loop.step(9.9e10, np.array([0.2]))
    assert public_state(loop) == before


def test_a_reading_deferred_when_the_input_goes_stale_is_dropped():
    """Found by the fuzzer: a rate-limited reading was accepted as an input at the stale
    tick (counted, never given to the policy), and the next valid reading was then
    rate-limited, so the loop stayed stopped while valid readings arrived."""
    loop = make_loop()
    loop.step(0.0, np.array([0.5]))
    r = loop.step(0.05, np.array([-0.5]))  # deferred by the 10 Hz rate bound
    assert r.rate_limited
    r = loop.step(0.6, None)  # 0.6 s after the last valid reading: stale
    assert r.stale and r.index == STOP_INDEX and not r.new_input
    assert loop.counts["inputs"] == 1
    r = loop.step(0.62, np.array([0.2]))  # a valid reading resumes at once
    assert r.new_input and not r.stale and r.index == 60


def test_the_first_valid_reading_after_a_stale_stop_resumes_at_once():
    """Found by the fuzzer: a deferred reading released late (0.47 s after it was read), the
    stale stop 0.04 s later, then a valid reading at the same instant: the rate bound,
    counting from the released input, held it back, so the loop stayed stopped while the
    input was not stale."""
    loop = make_loop()
    loop.step(0.0, np.array([0.5]))
    assert loop.step(0.05, np.array([-0.5])).rate_limited
    r = loop.step(0.52, None)  # the deferred reading, released: 0.47 s after it was read
    assert r.new_input and not r.stale
    r = loop.step(0.56, None)  # 0.51 s after the last valid reading: stale
    assert r.stale and r.index == STOP_INDEX
    r = loop.step(0.56, np.array([0.2]))  # a valid reading at the same instant
    assert r.new_input and not r.stale and not r.rate_limited and r.index == 60
    r = loop.step(0.58, np.array([-0.2]))  # the rate bound counts from that input again
    assert r.rate_limited and r.index == 60


def test_repeated_time_after_a_switch_whose_anchor_time_rounded_up():
    """Found by the fuzzer: the anchor of a switch at t is computed as prev + (t − prev),
    which can be one ulp after t; a repeated t then looked like time going backwards."""
    loop = make_loop(input_rate_hz=1e12)
    t = 1.7864967946015364  # 0.35 + (t - 0.35) == t + 1 ulp
    loop.step(0.35, np.array([0.5]))
    loop.step(t, np.array([-0.5]))
    anchor = loop.trajectory.state.t
    loop.step(t, np.array([0.9]))  # must not raise, whatever the rounding of the anchor
    assert loop.trajectory.state.t in (anchor, t) and loop.index == 95


# ------------------------------------------------------------------ random streams
reading_st = st.one_of(
    st.none(),
    st.floats(-3, 3, allow_nan=False).map(lambda v: np.array([v])),
    st.sampled_from([np.array([np.nan]), np.array([np.inf]), np.array([-np.inf])]),
)
bad_call_st = st.one_of(
    st.sampled_from(BAD_READINGS).map(lambda r: ("reading", r)),
    st.floats(0.001, 5.0).map(lambda back: ("back", back)),
    st.sampled_from([math.nan, math.inf, 1e300]).map(lambda t: ("time", t)),
)
event_st = st.tuples(
    st.floats(0.0, 0.7),  # dt to the next step (0: a repeated time)
    reading_st,
    st.one_of(st.none(), bad_call_st),
)


def _drive(loop, events, *, with_bad_calls):
    t = 0.0
    for dt, reading, bad in events:
        t += dt
        if with_bad_calls and bad is not None:
            kind, v = bad
            before = public_state(loop)
            with pytest.raises(ValueError):
                if kind == "reading":
                    loop.step(t, v)
                elif kind == "back":
                    loop.step(loop.records[-1].t - v if loop.records else -v, reading)
                else:
                    loop.step(v, reading)
            assert public_state(loop) == before
        loop.step(t, reading)


@given(events=st.lists(event_st, max_size=60), policy=st.sampled_from(["direct", "lowpass"]))
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_random_streams_keep_every_invariant(events, policy):
    def pol():
        return DirectPolicy() if policy == "direct" else LowPassPolicy()

    loop = make_loop(policy=pol(), max_records=25)
    _drive(loop, events, with_bad_calls=True)
    ref = make_loop(policy=pol(), max_records=25)
    _drive(ref, events, with_bad_calls=False)
    same_records(loop, ref)  # calls that raised changed nothing
    c = loop.counts
    n = len(events)
    assert c["steps"] == n and len(loop.records) == min(n, 25)
    kinds = [(r is None, r is not None and not np.isfinite(r).all()) for _, r, _ in events]
    assert c["no_reading"] == sum(a for a, _ in kinds)
    assert c["invalid"] == sum(b for _, b in kinds)
    assert c["inputs"] <= n - c["no_reading"] - c["invalid"]  # each from a valid reading
    # the stale rule, recomputed from the stream
    t, t_valid, stopped_needed = 0.0, 0.0, []
    for dt, r, _ in events:
        t += dt
        if r is not None and np.isfinite(r).all():
            t_valid = t
        stopped_needed.append(t - t_valid > 0.5 + time_tolerance(t))
    assert c["stale"] == sum(stopped_needed)
    for rec, need in zip(loop.records, stopped_needed[-len(loop.records) :], strict=True):
        assert rec.stale == need
        assert (rec.index == STOP_INDEX) == need
        assert -2 <= rec.index < LIB.size
    times = [r.t for r in loop.records]
    assert times == sorted(times)


@given(
    readings=st.lists(st.tuples(*[st.floats(-1.5, 1.5)] * 3).map(np.array), min_size=1, max_size=30)
)
@settings(max_examples=20, deadline=None)
def test_three_axis_air_library_streams(readings):
    loop = make_loop(lib=AIR)
    for k, u in enumerate(readings):
        r = loop.step(0.1 * k, u)
        assert r.stick.shape == (3,) and np.all(np.abs(r.stick) <= 1)
        assert -2 <= r.index < AIR.size


# ------------------------------------------------------------------ bounded memory
def test_records_are_a_bounded_buffer_with_exact_counters():
    loop = make_loop(max_records=5)
    for k in range(40):
        loop.step(0.1 * k, np.array([0.02 * k - 0.4]) if k % 3 else None)
    assert isinstance(loop.records, RecordBuffer) and len(loop.records) == 5
    assert loop.counts["steps"] == 40 and loop.counts["no_reading"] == 14
    assert [r.t for r in loop.records] == pytest.approx([0.1 * k for k in range(35, 40)])
    assert len(loop.records[-3:]) == 3 and loop.records[-1].t == pytest.approx(3.9)
    log = loop.log()
    assert log["t"].shape == (5,) and log["raw"].shape == (5, 1)


def test_unbounded_records_when_asked():
    loop = make_loop(max_records=None)
    for k in range(50):
        loop.step(0.1 * k, np.array([0.0]))
    assert len(loop.records) == 50


def test_trajectory_keeps_only_the_history_window_and_evaluates_identically():
    short = make_loop(history_s=1.0)
    full = make_loop(history_s=None)
    rng = np.random.default_rng(3)
    for k in range(300):
        u = np.array([rng.uniform(-1, 1)])
        short.step(0.1 * k, u)
        full.step(0.1 * k, u)
    assert len(full.trajectory.segments) > 250
    assert len(short.trajectory.segments) <= 12
    assert short.trajectory.start_time <= short.records[-1].t - 1.0
    times = np.linspace(29.0, 31.0, 41)
    a, b = short.trajectory.sample(times), full.trajectory.sample(times)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    with pytest.raises(ValueError, match="dropped"):
        short.trajectory.sample(np.array([1.0]))
    with pytest.raises(ValueError, match="dropped"):
        short.trajectory.flat_output(1.0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"max_records": 0}, "max_records"),
        ({"max_records": 2.5}, "max_records"),
        ({"max_records": True}, "max_records"),
        ({"history_s": -1.0}, "history_s"),
        ({"history_s": math.nan}, "history_s"),
        ({"input_rate_hz": "10"}, "input_rate_hz"),
        ({"stale_timeout_s": 1j}, "stale_timeout_s"),
        ({"change_threshold": math.inf}, "change_threshold"),
    ],
)
def test_loop_config_refuses_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LoopConfig(**kwargs)
