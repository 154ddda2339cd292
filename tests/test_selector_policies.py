import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.actions import table4_space
from mpteleop.assist import (
    DirectPolicy,
    LowPassPolicy,
    PolicyContext,
    select_in_set,
    select_per_axis,
)
from mpteleop.primitives import ForwardArcLibrary, MotionState, ground_library


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=2, max_size=2))
def test_per_axis_equals_brute_force(u):
    sp = table4_space("v_x", "omega", n=11)
    u = np.array(u)
    assert select_per_axis(sp, u) == select_in_set(sp, u, np.arange(sp.size))


def test_selector_tie_break_is_lowest_index():
    sp = table4_space("omega", n=3)  # stick values -1, 0, 1
    assert select_in_set(sp, np.array([0.5]), np.array([2, 1])) == 1
    assert select_in_set(sp, np.array([0.0]), np.array([0, 2])) == 0
    assert select_per_axis(sp, np.array([-0.5])) == 0


def test_selector_restricted_set():
    sp = table4_space("omega", n=101)
    assert select_in_set(sp, np.array([0.9]), np.array([10, 50, 60])) == 60
    with pytest.raises(ValueError, match="empty"):
        select_in_set(sp, np.array([0.0]), np.array([], dtype=int))
    with pytest.raises(ValueError, match=r"shape \(1,\)"):
        select_in_set(sp, np.array([0.0, 1.0]), np.array([1]))


def _ctx(lib):
    return PolicyContext(lib, MotionState.at_rest(), -2)


def test_direct_passes_input_through_to_grid_resolution():
    lib = ground_library()
    pol = DirectPolicy()
    pol.reset(lib)
    for u in np.linspace(-1, 1, 37):
        sel = pol.select(0.0, np.array([u]), True, _ctx(lib))
        assert abs(lib.space.normalized(sel.index)[0, 0] - u) <= 0.01 + 1e-12
        assert sel.n_candidates == 101
    assert pol.select(0.0, np.array([0.3]), False, _ctx(lib)) is None


def test_lowpass_ema_input_rate():
    lib = ground_library()
    pol = LowPassPolicy(alpha=0.5, rate="input")
    pol.reset(lib)
    pol.select(0.0, np.array([0.0]), True, _ctx(lib))
    sel = pol.select(0.1, np.array([1.0]), True, _ctx(lib))
    assert sel.info["filtered"][0] == pytest.approx(0.5)
    assert pol.select(0.2, np.array([1.0]), False, _ctx(lib)) is None  # held: no update
    sel = pol.select(0.3, np.array([1.0]), True, _ctx(lib))
    assert sel.info["filtered"][0] == pytest.approx(0.75)


def test_lowpass_tick_rate_converges_on_held_input():
    lib = ground_library()
    pol = LowPassPolicy(alpha=0.5, rate="tick")
    pol.reset(lib)
    pol.select(0.0, np.array([0.0]), True, _ctx(lib))
    for k in range(10):
        sel = pol.select(0.1 * k, np.array([1.0]), k == 0, _ctx(lib))
    assert sel.info["filtered"][0] == pytest.approx(1 - 0.5**10)


def test_lowpass_alpha_one_equals_direct():
    lib = ForwardArcLibrary(table4_space("v_x", "omega", n=21), "ground")
    lp, d = LowPassPolicy(alpha=1.0), DirectPolicy()
    lp.reset(lib)
    d.reset(lib)
    rng = np.random.default_rng(0)
    for u in rng.uniform(-1, 1, size=(50, 2)):
        assert lp.select(0, u, True, _ctx(lib)).index == d.select(0, u, True, _ctx(lib)).index


def test_lowpass_validation():
    with pytest.raises(ValueError, match="alpha"):
        LowPassPolicy(alpha=0.0)
    with pytest.raises(ValueError, match="rate"):
        LowPassPolicy(rate="sometimes")
