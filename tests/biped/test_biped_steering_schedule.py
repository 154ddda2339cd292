"""The steering schedule of a step's virtual constraints (``StepGait.steering_offset``):
odd in β, continuous, exact at its optimised turns, the linear sensitivity below the first,
and refused when malformed."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.biped.hzd import StepGait
from mpteleop.biped.trajopt import gait_digest, load_gait, save_gait

RNG = np.random.default_rng(3)
SHAPE = (11, 7)
DALPHA = RNG.normal(size=SHAPE)
TURNS = np.array([0.15, 0.275, 0.4])
OFFSETS = np.stack([0.15 * DALPHA, 0.275 * RNG.normal(size=SHAPE), 0.4 * RNG.normal(size=SHAPE)])


def _gait(turns=TURNS, offsets=OFFSETS) -> StepGait:
    return StepGait(np.zeros(SHAPE), np.ones(5), 0.0, 0.1, DALPHA, np.zeros(SHAPE), turns, offsets)


def test_exact_at_the_turns_and_linear_below_the_first():
    gait = _gait()
    for turn, offset in zip(TURNS, OFFSETS, strict=True):
        np.testing.assert_allclose(gait.steering_offset(turn), offset, rtol=0, atol=1e-15)
        np.testing.assert_allclose(gait.steering_offset(-turn), -offset, rtol=0, atol=1e-15)
    for beta in (0.0, 0.05, -0.1, 0.15):
        np.testing.assert_array_equal(gait.steering_offset(beta), beta * DALPHA)
    # halfway between two turns: the mean of their offsets
    np.testing.assert_allclose(
        gait.steering_offset(0.3375), 0.5 * (OFFSETS[1] + OFFSETS[2]), atol=1e-14
    )
    # beyond the last turn: its direction scaled
    np.testing.assert_allclose(gait.steering_offset(0.5), OFFSETS[2] * 0.5 / 0.4, atol=1e-14)


def test_one_turn_schedule_is_the_linear_sensitivity():
    one = _gait(TURNS[:1], OFFSETS[:1])
    linear = StepGait(np.zeros(SHAPE), np.ones(5), 0.0, 0.1, DALPHA, np.zeros(SHAPE))
    for beta in np.linspace(-0.6, 0.6, 25):
        np.testing.assert_allclose(
            one.steering_offset(beta), linear.steering_offset(beta), rtol=1e-13, atol=1e-15
        )
    np.testing.assert_allclose(one.steered(0.3).alpha, linear.steered(0.3).alpha, atol=1e-14)


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.6, 0.6))
def test_odd_finite_and_continuous(beta):
    gait = _gait()
    off = gait.steering_offset(beta)
    assert np.all(np.isfinite(off))
    np.testing.assert_allclose(gait.steering_offset(-beta), -off, atol=1e-15)
    # Lipschitz: no jump anywhere (the largest slope is that of a segment or of β·dalpha)
    h = 1e-7
    slope = max(
        np.max(np.abs(DALPHA)),
        *(
            np.max(np.abs(np.diff(np.concatenate([[0.15 * DALPHA], OFFSETS[1:]]), axis=0)[k]))
            / np.diff(TURNS)[k]
            for k in range(2)
        ),
        np.max(np.abs(OFFSETS[2])) / 0.4,
    )
    assert np.max(np.abs(gait.steering_offset(beta + h) - off)) <= slope * h * (1 + 1e-6) + 1e-15


@pytest.mark.parametrize(
    ("turns", "offsets", "message"),
    [
        (TURNS, None, "come together"),
        (np.array([0.2, 0.1, 0.4]), OFFSETS, "increase"),
        (np.array([0.0, 0.2, 0.4]), OFFSETS, "increase"),
        (np.array([0.1, np.nan, 0.4]), OFFSETS, "increase"),
        (TURNS, OFFSETS[:2], "shape"),
        (TURNS, np.where(np.arange(3)[:, None, None] == 2, np.nan, OFFSETS), "finite"),
        (TURNS, np.concatenate([2 * OFFSETS[:1], OFFSETS[1:]]), "dalpha"),
    ],
)
def test_malformed_schedule_is_refused(turns, offsets, message):
    with pytest.raises(ValueError, match=message):
        _gait(turns, offsets)


def test_schedule_round_trips_through_the_gait_file(tmp_path):
    gait = _gait()
    save_gait(tmp_path / "g.npz", gait, {"x": 1})
    again, meta = load_gait(tmp_path / "g.npz")
    np.testing.assert_array_equal(again.steer_turns, TURNS)
    np.testing.assert_array_equal(again.steer_offsets, OFFSETS)
    assert gait_digest(again) == gait_digest(gait) and meta == {"x": 1}
    # the schedule is part of the digest; a gait without one still loads without one
    assert gait_digest(_gait(TURNS[:1], OFFSETS[:1])) != gait_digest(gait)
    linear = StepGait(np.zeros(SHAPE), np.ones(5), 0.0, 0.1, DALPHA, np.zeros(SHAPE))
    save_gait(tmp_path / "l.npz", linear, {})
    assert load_gait(tmp_path / "l.npz")[0].steer_turns is None


def test_non_finite_steering_is_refused_and_lists_are_arrays():
    gait = _gait(TURNS.tolist(), OFFSETS.tolist())
    assert isinstance(gait.steer_turns, np.ndarray) and isinstance(gait.steer_offsets, np.ndarray)
    np.testing.assert_allclose(gait.steering_offset(0.3), _gait().steering_offset(0.3))
    for beta in (np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError, match="finite"):
            gait.steering_offset(beta)
        with pytest.raises(ValueError, match="finite"):
            gait.steered(beta)


def test_continuation_appends_a_turn_and_keeps_the_lower_ones():
    """``_turning_gait`` on a gait with a schedule: the new turn's offset is
    ``turn·(D + dα/dγ)``, the turns below and ``dalpha`` are kept; ``optimise_turning``
    refuses a turn that does not exceed the schedule's."""
    from mpteleop.biped.trajopt import _turning_gait, optimise_turning

    d_start = RNG.normal(size=SHAPE)
    base = _gait(TURNS[:2], OFFSETS[:2])
    base = StepGait(base.alpha, base.alpha_v, 0.0, 0.1, DALPHA, d_start, TURNS[:2], OFFSETS[:2])
    x = RNG.normal(size=SHAPE[0] * (SHAPE[1] - 2))
    out = _turning_gait(base, d_start, x, 0.4)
    direction = np.zeros(SHAPE)
    direction[:, 2:] = x.reshape(SHAPE[0], SHAPE[1] - 2)
    np.testing.assert_array_equal(out.steer_turns, TURNS)
    np.testing.assert_array_equal(out.steer_offsets[:2], OFFSETS[:2])
    np.testing.assert_allclose(out.steering_offset(0.4), 0.4 * (direction + d_start))
    np.testing.assert_allclose(out.steering_offset(-0.4), -0.4 * (direction + d_start))
    np.testing.assert_array_equal(out.dalpha, DALPHA)
    # the first turn of a gait without a schedule becomes its dalpha and first node
    plain = StepGait(base.alpha, base.alpha_v, 0.0, 0.1, DALPHA, d_start)
    first = _turning_gait(plain, d_start, x, 0.15)
    np.testing.assert_allclose(first.dalpha, direction + d_start)
    np.testing.assert_allclose(first.steer_offsets[0], 0.15 * (direction + d_start))
    for turn in (0.2, 0.275):
        with pytest.raises(ValueError, match="exceed"):
            optimise_turning(None, base, np.zeros(24), turn, (0.15, -0.16, 0.5))
