"""Bad input at the other public entry points: env, policies, operators, scenarios, study
config. Each either raises a clear ValueError (naming what is wrong) or has a documented,
safe behaviour; none changes state when it raises."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpteleop.assist import AdaptivePolicy, DirectPolicy, LowPassPolicy
from mpteleop.assist.base import PolicyContext
from mpteleop.env import TeleopEnv
from mpteleop.operators import OperatorParams, SimulatedOperator
from mpteleop.primitives import MotionState, ground_library
from mpteleop.scenarios import Path, get_scenario
from mpteleop.study import StudyConfig, StudyConfigError
from mpteleop.vehicles import KinematicVehicle, VehicleState

LIB = ground_library()
FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

BAD_READINGS = [
    np.array([0.1, 0.2]),
    np.array([0.5 + 0.5j]),
    "0.5",
    np.array([True]),
    [None],
]


# ------------------------------------------------------------------ env
def _env(policy=None):
    env = TeleopEnv(LIB, policy or DirectPolicy(), KinematicVehicle())
    env.reset(seed=3)
    return env


@pytest.mark.parametrize("bad", BAD_READINGS, ids=repr)
def test_env_step_with_a_bad_reading_raises_and_changes_nothing(bad):
    env, ref = _env(), _env()
    for k in range(3):
        env.step(np.array([0.1 * k]))
        ref.step(np.array([0.1 * k]))
    t, n, state = env.time, env.n_ticks, env.state
    with pytest.raises(ValueError, match="stick reading"):
        env.step(bad)
    assert (env.time, env.n_ticks, env.state) == (t, n, state)
    for _ in range(5):
        a = env.step(np.array([-0.3]))
        b = ref.step(np.array([-0.3]))
        np.testing.assert_array_equal(a[0]["position"], b[0]["position"])
        assert a[4]["record"].index == b[4]["record"].index


def test_env_reset_refuses_bad_options():
    env = TeleopEnv(LIB, DirectPolicy(), KinematicVehicle())
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"begin": 1})
    with pytest.raises(ValueError, match="MotionState"):
        env.reset(options={"start": (0, 0, 0)})
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))


# ------------------------------------------------------------------ policies
def _context(index=-2):
    return PolicyContext(LIB, MotionState.steady(LIB.commands(50)[0]), index)


@pytest.mark.parametrize("make", [DirectPolicy, LowPassPolicy, AdaptivePolicy], ids=str)
@pytest.mark.parametrize("bad", BAD_READINGS + [np.array([np.nan])], ids=repr)
def test_policies_refuse_bad_sticks(make, bad):
    policy = make()
    policy.reset(LIB, seed=0)
    with pytest.raises(ValueError):
        policy.select(0.0, bad, True, _context())


def test_policy_parameters_are_checked():
    for kwargs in ({"alpha": 0.0}, {"alpha": 1.5}, {"alpha": math.nan}, {"rate": "often"}):
        with pytest.raises(ValueError):
            LowPassPolicy(**kwargs)


@given(
    sticks=st.lists(st.floats(-1, 1, allow_nan=False), min_size=1, max_size=12),
    news=st.lists(st.booleans(), min_size=12, max_size=12),
)
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_adaptive_policy_on_random_streams_selects_valid_indices(sticks, news):
    policy = AdaptivePolicy()
    policy.reset(LIB, seed=0)
    index = -2
    for k, (u, new) in enumerate(zip(sticks, news, strict=False)):
        sel = policy.select(0.1 * k, np.array([u]), new or k == 0, _context(index))
        if sel is not None:
            assert 0 <= sel.index < LIB.size
            assert 1 <= sel.n_candidates <= LIB.size
            w = sel.info["belief"][0]
            assert np.all(np.isfinite(w)) and abs(w.sum() - 1) < 1e-9
            index = sel.index


# ------------------------------------------------------------------ operators
def _state(position=(0.0, -5.0, 1.0), yaw=0.0, t=0.0):
    return VehicleState(t, np.asarray(position, float), np.array([0.5, 0, 0]), yaw, 0.0)


def _operator():
    sc = get_scenario("racetrack")
    op = SimulatedOperator(sc.operator_plan, OperatorParams(), start_s=0.0)
    op.reset(seed=0)
    return op


def test_operator_time_rules():
    op = _operator()
    with pytest.raises(RuntimeError, match="reset"):
        SimulatedOperator(get_scenario("racetrack").path).act(0.0, _state())
    op.act(0.0, _state())
    r1 = op.act(1.0, _state(t=1.0))
    assert np.array_equal(op.act(1.0, _state(t=1.0)), r1)  # repeated time: same reading
    with pytest.raises(ValueError, match="decrease"):
        op.act(0.5, _state(t=0.5))
    for t in (math.nan, math.inf):
        with pytest.raises(ValueError, match="finite"):
            op.act(t, _state())


@given(
    steps=st.lists(
        st.tuples(
            st.floats(0.0, 0.3),
            st.tuples(*[st.floats(-50, 50)] * 3),
            st.floats(-10, 10),
        ),
        min_size=1,
        max_size=25,
    )
)
@FAST
def test_operator_readings_stay_in_range_for_any_observed_state(steps):
    """Whatever the vehicle does (far from the path, spinning), readings are in [-1, 1]."""
    op = _operator()
    t = 0.0
    for dt, pos, yaw in steps:
        t += dt
        r = op.act(t, _state(pos, yaw, t))
        assert r.shape == (1,) and np.all(np.isfinite(r)) and np.all(np.abs(r) <= 1)


def test_operator_refuses_a_non_finite_observed_state():
    op = _operator()
    op.act(0.0, _state())
    with pytest.raises(ValueError, match="finite"):
        op.act(0.1, _state((np.nan, 0.0, 1.0), t=0.1))
    r = op.act(0.2, _state(t=0.2))  # unchanged by the refused call: goes on normally
    assert np.all(np.isfinite(r))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"delay": -0.1},
        {"zeta": 1.0},
        {"deadband": 1.0},
        {"substep": 0.0},
        {"perception": "psychic"},
        {"delay": math.nan},
        {"delay": "0.2"},
    ],
    ids=repr,
)
def test_operator_params_are_checked(kwargs):
    with pytest.raises((TypeError, ValueError), match=next(iter(kwargs))):  # TypeError: type
        OperatorParams(**kwargs)


# ------------------------------------------------------------------ scenarios
@pytest.mark.parametrize(
    "changes, field",
    [
        ({"forward_speed": 0.0}, "forward_speed"),
        ({"forward_speed": "0.5"}, "forward_speed"),
        ({"forward_speed": math.nan}, "forward_speed"),
        ({"laps": 1.5}, "laps"),
        ({"laps": "1"}, "laps"),
        ({"laps": True}, "laps"),
        ({"max_duration": -1.0}, "max_duration"),
        ({"max_duration": "60"}, "max_duration"),
        ({"start_position": [0.0, 1.0]}, "start_position"),
        ({"start_position": [0.0, math.nan, 1.0]}, "start_position"),
        ({"start_yaw": math.inf}, "start_yaw"),
    ],
    ids=repr,
)
def test_scenario_values_are_checked(changes, field):
    with pytest.raises(ValueError, match=field):
        get_scenario("lemniscate").replace(**changes)


def test_unknown_scenario_lists_the_valid_names():
    with pytest.raises(ValueError, match="racetrack"):
        get_scenario("moon")


@given(
    pts=st.lists(st.tuples(*[st.floats(-1e3, 1e3, allow_nan=False)] * 3), min_size=1, max_size=12),
    queries=st.lists(st.tuples(*[st.floats(-1e4, 1e4)] * 3), min_size=1, max_size=5),
    closed=st.booleans(),
)
@FAST
def test_path_projection_is_finite_for_any_polyline(pts, queries, closed):
    path = Path(np.array(pts), closed=closed)
    s, d = path.project(np.array(queries))
    assert np.all(np.isfinite(s)) and np.all(d >= 0)
    assert np.all(s >= -1e-9) and np.all(s <= path.length + 1e-9)
    p = path.point_at(s)
    assert np.all(np.isfinite(p))


def test_lap_tracker_refuses_a_non_finite_position():
    tracker = get_scenario("racetrack").lap_tracker()
    before = (tracker.progress, tracker.distance)
    with pytest.raises(ValueError, match="finite"):
        tracker.update(0.1, np.array([np.nan, 0.0, 1.0]))
    assert (tracker.progress, tracker.distance) == before


# ------------------------------------------------------------------ study config
VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 10),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.lists(st.sampled_from(["A", "B", "Q", "racetrack", "none", "magic", ""]), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)
KEYS = st.sampled_from(
    [
        "trials",
        "seed",
        "operators",
        "conditions",
        "scenarios",
        "vehicle",
        "workers",
        "max_duration",
        "lowpass_rate",
        "lowpass_alpha",
        "out",
        "speed",
    ]
)


@given(data=st.dictionaries(KEYS, VALUES, max_size=4))
@settings(max_examples=200, deadline=None)
def test_study_config_from_any_mapping(data):
    """Any mapping gives a valid config or a StudyConfigError (never another exception)."""
    try:
        cfg = StudyConfig.from_mapping(data)
    except StudyConfigError as exc:
        assert str(exc)
        return
    assert cfg.trials >= 1 and cfg.seed >= 0 and 0 < cfg.lowpass_alpha <= 1
    assert (
        cfg.n_trials == len(cfg.scenarios) * len(cfg.operators) * len(cfg.conditions) * cfg.trials
    )
