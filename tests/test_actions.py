import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.actions import ActionGrid, ActionSpace, omega_grid, table4_space


def test_table4_defaults():
    g = omega_grid()
    assert g.n == 101 and g.low == -3 and g.high == 3
    assert g.step == pytest.approx(0.06)
    assert g.values[50] == 0.0
    sp = table4_space("v_x", "v_z", "omega")
    assert sp.shape == (101, 101, 101) and sp.size == 1030301


@pytest.mark.parametrize(
    "kwargs, msg",
    [
        (dict(n=0), "n must be >= 1"),
        (dict(low=1.0, high=1.0), "low < high"),
        (dict(low=2.0, high=1.0), "low < high"),
        (dict(low=np.nan), "finite"),
        (dict(n=2.5), "integer"),
    ],
)
def test_invalid_grids_rejected(kwargs, msg):
    args = dict(name="omega", low=-3.0, high=3.0, n=11) | kwargs
    with pytest.raises(ValueError, match=msg):
        ActionGrid(**args)


def test_single_value_grid_is_midpoint():
    g = ActionGrid("v", 0.0, 1.0, 1)
    assert g.values.tolist() == [0.5]
    assert g.nearest_index(0.7) == 0


@settings(max_examples=100, deadline=None)
@given(st.floats(-1, 1), st.integers(2, 201))
def test_normalisation_round_trip(u, n):
    g = ActionGrid("omega", -3.0, 3.0, n)
    assert g.normalize(g.denormalize(u)) == pytest.approx(u, abs=1e-12)
    assert g.normalized_values[0] == -1 and g.normalized_values[-1] == pytest.approx(1)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1.5, 1.5), st.integers(2, 101))
def test_nearest_index_is_nearest(u, n):
    g = ActionGrid("omega", -3.0, 3.0, n)
    i = int(g.nearest_index(u))
    d = np.abs(g.normalized_values - np.clip(u, -1, 1))
    assert d[i] <= d.min() + 1e-12


def test_nearest_tie_goes_low():
    g = ActionGrid("x", -1.0, 1.0, 3)  # values -1, 0, 1
    assert g.nearest_index(0.5) == 1
    assert g.nearest_index(-0.5) == 0


def test_product_space_indexing():
    sp = table4_space("v_x", "omega", n=5)
    flat = np.arange(sp.size)
    assert np.array_equal(sp.ravel(sp.unravel(flat)), flat)
    vals = sp.values()
    assert vals.shape == (25, 2)
    assert np.allclose(sp.denormalize(sp.normalized()), vals)
    with pytest.raises(ValueError, match="out of range"):
        sp.unravel(25)
    with pytest.raises(ValueError, match="unique"):
        ActionSpace((omega_grid(), omega_grid()))
    with pytest.raises(ValueError, match="unknown channel"):
        table4_space("yaw")
