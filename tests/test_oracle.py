"""The oracle ruler: offers only the primitives within ±W grid steps of the true intent."""

import numpy as np
import pytest

from mpteleop.assist import OraclePolicy, PolicyContext
from mpteleop.primitives import MotionState, air_library, ground_library


def _ctx(lib):
    return PolicyContext(lib, MotionState.steady(lib.commands(50)[0]), 50)


def test_selection_is_clipped_into_the_band_around_the_intent():
    lib = ground_library()
    intent = np.array([0.3])
    pol = OraclePolicy(lambda: intent, half_width=2)
    pol.reset(lib)
    grid = lib.space.grids[0]
    centre = int(grid.nearest_index(0.3))
    for stick, expected in (
        (0.3, centre),
        (0.9, centre + 2),
        (-0.5, centre - 2),
        (0.32, centre + 1),
    ):
        sel = pol.select(0.0, np.array([stick]), True, _ctx(lib))
        assert sel.index == expected
        assert sel.n_candidates == 5 and set(sel.candidates) == set(range(centre - 2, centre + 3))
    assert pol.select(0.0, np.array([0.9]), False, _ctx(lib)) is None  # no new input


def test_band_clips_at_the_grid_ends_and_no_intent_means_direct():
    lib = ground_library()
    pol = OraclePolicy(lambda: np.array([1.0]), half_width=3)
    pol.reset(lib)
    assert list(pol.band(lib.space, np.array([1.0]))[0]) == [97, 98, 99, 100]
    free = OraclePolicy(lambda: None)
    free.reset(lib)
    sel = free.select(0.0, np.array([-0.7]), True, _ctx(lib))
    assert sel.index == lib.space.grids[0].nearest_index(-0.7) and sel.n_candidates == lib.size
    zero = OraclePolicy(lambda: np.array([0.0]), half_width=0)
    zero.reset(lib)
    assert zero.select(0.0, np.array([0.8]), True, _ctx(lib)).index == 50


def test_multidimensional_band_is_a_product():
    lib = air_library(("v_x", "v_z", "omega"), n=21)
    pol = OraclePolicy(lambda: np.array([0.0, 0.5, -0.5]), half_width=1)
    pol.reset(lib)
    ctx = PolicyContext(lib, MotionState.steady([0.3, 0.0, 0.0]), 0)
    sel = pol.select(0.0, np.array([1.0, 1.0, 1.0]), True, ctx)
    assert sel.n_candidates == 27
    multi = lib.space.unravel(sel.index)[0]
    bands = pol.band(lib.space, np.array([0.0, 0.5, -0.5]))
    assert all(multi[d] == bands[d].max() for d in range(3))


def test_validation():
    with pytest.raises(TypeError):
        OraclePolicy(None)
    with pytest.raises(ValueError):
        OraclePolicy(lambda: None, half_width=-1)
    with pytest.raises(TypeError):
        OraclePolicy(lambda: None, half_width=1.5)
