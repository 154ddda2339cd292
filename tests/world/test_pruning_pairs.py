"""Pruning by (v_x, ω) pairs (the fused kernel) against pruning per primitive's samples."""

from __future__ import annotations

import numpy as np
import pytest
from _exact import exact_distance
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.actions import ActionGrid, ActionSpace
from mpteleop.primitives import air_library
from mpteleop.primitives.kinematics import MotionState, advance
from mpteleop.primitives.library import ForwardArcLibrary, ground_library
from mpteleop.world import OccupancyGrid, grid_from_array
from mpteleop.world.grid import CLEARANCE_SLACK
from mpteleop.world.pruning import Pruner, PruneResult, SafetyConfig, planar_pairs
from mpteleop.world.shapes import Disc, ShapeWorld

#: Margins of the two methods agree to this, m (they differ by rounding only).
TOL = 1e-9

CHANNELS = (("v_x", "omega"), ("v_x", "v_z", "omega"), ("omega", "v_x"), ("v_z", "omega"))


def library(channels: tuple[str, ...], n: int) -> ForwardArcLibrary:
    return air_library(channels, n=n)


def random_world(rng: np.random.Generator, n: int, res: float, yaw: float, unknown: bool):
    discs = tuple(
        Disc(float(x), float(y), float(r))
        for x, y, r in zip(
            rng.uniform(0, 6, n), rng.uniform(0, 6, n), rng.uniform(0.1, 0.4, n), strict=True
        )
    )
    grid = ShapeWorld(discs, (0.0, 0.0, 6.0, 6.0)).rasterise(res)
    return OccupancyGrid(grid.values, res, (0.3, -0.2, yaw), unknown_is_occupied=unknown)


def random_state(rng: np.random.Generator, lib: ForwardArcLibrary, grid) -> MotionState:
    """A state on the map, moving and blending towards another command (or at rest)."""
    centre = grid.to_world(np.array([3.0, 3.0]))
    pos = np.array([*(centre + rng.uniform(-2.5, 2.5, 2)), rng.uniform(-0.5, 0.5)])
    s = MotionState.at_rest(pos, rng.uniform(-3, 3), t=2.0)
    for _ in range(int(rng.integers(0, 4))):
        cmd = lib.commands(int(rng.integers(lib.size)))[0]
        s = advance(s, float(rng.uniform(0.0, 0.4)), lib.transition_time, cmd)
    return s


def samples(pruner: Pruner, lib, state, indices=None) -> tuple[np.ndarray, np.ndarray]:
    """Clearance (K, M) of the primitives' samples as the sample path computes it, and
    whether any sample of each (K,) lies within rounding of a cell's edge."""
    x = lib.evaluate(state, indices, pruner.times(lib), order=0)["x"]
    edge = np.zeros(x.shape[0], bool)
    for g in getattr(pruner.grid, "layers", (pruner.grid,)):
        u = g.to_grid(x) / g.resolution
        edge |= (np.abs(u - np.round(u)) < 1e-7).any(axis=(1, 2))
    return pruner.grid.clearance(x), edge


def assert_same(fast: PruneResult, ref: PruneResult, clear: np.ndarray, edge: np.ndarray):
    """Same rule: same flags, margins to rounding, the same safe set off the borderline.

    ``clear``, ``edge``: of :func:`samples`. A sample within rounding of a cell's edge
    may fall in either cell; there the pair path takes the smaller bound, so it may only
    be stricter.
    """
    assert fast.escape == ref.escape and fast.clearance == ref.clearance
    assert fast.reason == ref.reason or (ref.escape and edge.all())
    assert fast.safe.shape == ref.safe.shape and fast.safe.dtype == bool
    fm, rm = fast.margin, ref.margin
    finite = np.isfinite(rm)
    assert np.array_equal(finite, np.isfinite(fm))
    assert np.array_equal(fm[~finite], rm[~finite])
    close = np.ones(fm.shape, bool)
    close[finite] = np.abs(fm[finite] - rm[finite]) <= TOL
    assert np.all(close | (edge & (fm <= rm + TOL)))
    differ = fast.safe != ref.safe
    if not ref.escape:
        # a primitive whose margin is within rounding of 0 may fall either way
        assert np.all((np.abs(rm[differ]) < TOL) | (edge[differ] & ~fast.safe[differ]))
    else:
        # escape: the pair path passes "ends farther" by more than rounding only
        here = ref.clearance
        near = (np.abs(clear.min(axis=1) - (here - 1e-9)) < TOL) | (
            np.abs(clear[:, -1] - here) <= TOL
        )
        assert np.all((near | edge)[differ]) and not np.any(fast.safe & ~ref.safe & ~near)


def compare(pruner: Pruner, lib, state) -> tuple[PruneResult, PruneResult]:
    """Both methods on the whole library, checked to agree; returns (pairs, samples)."""
    fast = pruner.check(lib, state, method="pairs")
    ref = pruner.check(lib, state, method="samples")
    assert_same(fast, ref, *samples(pruner, lib, state))
    return fast, ref


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    trees=st.integers(0, 25),
    res=st.sampled_from([0.05, 0.1]),
    yaw=st.sampled_from([0.0, 0.7, -2.0]),
    unknown=st.booleans(),
    channels=st.sampled_from(CHANNELS),
    n=st.sampled_from([5, 9, 12]),
    limits=st.sampled_from([None, (-0.2, 0.2), (-0.05, 0.5)]),
    braking=st.sampled_from([None, 2.0]),
)
def test_pairs_equal_samples_on_random_worlds_and_states(
    seed, trees, res, yaw, unknown, channels, n, limits, braking
):
    rng = np.random.default_rng(seed)
    grid = random_world(rng, trees, res, yaw, unknown)
    lib = library(channels, n)
    cfg = SafetyConfig(
        footprint_radius=float(rng.uniform(0.05, 0.3)),
        margin=0.05,
        latency=float(rng.uniform(0.0, 0.2)),
        max_deceleration=braking,
        n_samples=int(rng.integers(2, 25)),
        altitude_limits=limits,
    )
    state = random_state(rng, lib, grid)
    compare(Pruner(grid, cfg), lib, state)


def wall_grid() -> OccupancyGrid:
    occ = np.zeros((100, 100), bool)
    occ[:, 60:] = True  # a wall at x = 3 m (0.05 m cells)
    return grid_from_array(occ, 0.05)


@pytest.mark.parametrize("channels", CHANNELS)
def test_escape_from_inside_the_envelope_is_the_same(channels):
    lib = library(channels, 9)
    pruner = Pruner(wall_grid(), SafetyConfig(footprint_radius=0.2, margin=0.05))
    cmd = lib.commands(lib.size - 1)[0]  # full speed, turning
    for yaw in (0.0, np.pi, 0.5 * np.pi, 2.5):
        state = MotionState(0.0, np.array([2.8, 2.5, 0.0]), yaw, cmd)
        compare(pruner, lib, state)
    away = MotionState(0.0, np.array([2.8, 2.5, 0.0]), np.pi, np.array([0.5, 0.0, 0.0]))
    fast, _ = compare(pruner, air_library(("v_x", "omega"), n=9), away)
    assert fast.escape and fast.safe.any()


def test_escape_with_altitude_limits_and_at_rest():
    lib = library(("v_x", "v_z", "omega"), 7)
    cfg = SafetyConfig(footprint_radius=0.2, margin=0.05, altitude_limits=(-0.1, 0.3))
    pruner = Pruner(wall_grid(), cfg)
    for pos, yaw in (([2.8, 2.5, 0.0], np.pi), ([2.8, 2.5, 0.25], 0.3), ([2.9, 2.5, 0.0], 0.0)):
        for cmd in (np.zeros(3), np.array([0.5, 1.0, 0.5]), np.array([-0.5, 0.0, -0.5])):
            state = MotionState(0.0, np.array(pos), yaw, cmd)
            compare(pruner, lib, state)


def test_no_v_z_within_the_altitude_limits_blocks_everything_alike():
    lib = library(("v_x", "v_z", "omega"), 5)
    cfg = SafetyConfig(altitude_limits=(1.0, 2.0))  # the robot flies at z = 0
    fast, _ = compare(Pruner(wall_grid(), cfg), lib, MotionState.at_rest([1.0, 2.5, 0.0]))
    assert not fast.safe.any() and fast.reason == "blocked"


def test_an_all_occupied_map_and_an_empty_one():
    lib = library(("v_x", "v_z", "omega"), 5)
    state = MotionState(0.0, np.array([2.0, 2.0, 0.0]), 0.3, np.array([0.3, 0.5, 0.1]))
    full = grid_from_array(np.ones((50, 50), bool), 0.1)
    fast, _ = compare(Pruner(full, SafetyConfig()), lib, state)
    assert not fast.safe.any() and fast.clearance == 0.0
    for unknown in (True, False):
        empty = OccupancyGrid(np.zeros((50, 50), np.int8), 0.1, unknown_is_occupied=unknown)
        fast, _ = compare(Pruner(empty, SafetyConfig()), lib, state)
        assert fast.safe.all() and np.isinf(fast.margin).all() == (not unknown)


@pytest.mark.parametrize("channels", CHANNELS)
def test_zero_velocity_and_a_stationary_library(channels):
    grid = wall_grid()
    lib = library(channels, 5)
    at_rest = MotionState.at_rest([2.0, 2.5, 0.0])
    compare(Pruner(grid, SafetyConfig()), lib, at_rest)
    still = ForwardArcLibrary(ActionSpace((ActionGrid("omega", -1.0, 1.0, 5),)), "air", {"v_x": 0})
    fast, _ = compare(Pruner(grid, SafetyConfig()), still, at_rest)
    assert fast.safe.all()
    # inside the envelope, turning on the spot does not end farther: no escape by it
    inside = MotionState.at_rest([2.8, 2.5, 0.0], np.pi)
    fast, ref = compare(Pruner(grid, SafetyConfig()), still, inside)
    assert ref.escape and not fast.safe.any()


def test_one_axis_libraries_keep_the_sample_path_bit_for_bit():
    lib = ground_library(n=21)
    pruner = Pruner(wall_grid(), SafetyConfig())
    state = MotionState(0.0, np.array([2.0, 2.5, 0.0]), 0.2, lib.commands(3)[0])
    auto = pruner.check(lib, state)
    ref = pruner.check(lib, state, method="samples")
    assert np.array_equal(auto.safe, ref.safe) and np.array_equal(auto.margin, ref.margin)
    compare(pruner, lib, state)


def test_the_full_three_axis_library_against_samples_of_it():
    """The 101³ library by pairs, against the sample path on 3000 of its primitives."""
    lib = air_library(n=101)
    rng = np.random.default_rng(5)
    grid = random_world(rng, 20, 0.05, 0.0, True)
    pruner = Pruner(grid, SafetyConfig(footprint_radius=0.1, margin=0.1, altitude_limits=(-1, 1)))
    row, col = np.argwhere(grid.distance > 0.7)[0]
    start = [*grid.cell_centres()[row, col], 0.9]
    state = advance(MotionState.at_rest(start), 0.0, 0.3, lib.commands(777_777)[0])
    fast = pruner.check(lib, state)
    assert fast.safe.shape == (101**3,) and not fast.escape
    some = rng.choice(lib.size, 3000, replace=False)
    ref = pruner.check(lib, state, some, method="samples")
    part = PruneResult(fast.safe[some], fast.margin[some], fast.clearance, False, ref.reason)
    assert_same(part, ref, *samples(pruner, lib, state, some))
    assert 0 < fast.n_safe < lib.size  # some pairs hit, some v_z leave the limits
    assert planar_pairs(lib) == 101**2


def test_methods_and_planar_pairs():
    lib = library(("v_x", "omega"), 5)
    pruner = Pruner(wall_grid(), SafetyConfig())
    state = MotionState.at_rest([1.0, 2.5, 0.0])
    with pytest.raises(ValueError, match="method"):
        pruner.check(lib, state, method="fast")
    with pytest.raises(ValueError, match="whole"):
        pruner.check(lib, state, np.arange(3), method="pairs")
    assert planar_pairs(ground_library(n=21)) == 21
    assert planar_pairs(air_library(("v_z", "omega"), n=11)) == 11


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 25), res=st.sampled_from([0.05, 0.1]))
def test_pairs_are_sound_and_tight_against_dense_brute_force(seed, n, res):
    """As the sample path's test: a pair found safe keeps footprint + margin off every
    blocked cell densely, and whatever clears the rule by the grid's slack is safe."""
    rng = np.random.default_rng(seed)
    grid = random_world(rng, n, res, 0.0, True)
    lib = library(("v_x", "omega"), 7)
    cfg = SafetyConfig(footprint_radius=0.2, margin=0.05, latency=0.1)
    pruner = Pruner(grid, cfg)
    state = random_state(rng, lib, grid)
    result = pruner.check(lib, state, method="pairs")
    times = pruner.times(lib)
    dense = np.linspace(0.0, times[-1], 25 * (times.size - 1) + 1)
    out = lib.evaluate(state, None, dense, order=1)
    exact = exact_distance(grid, out["x"][..., :2].reshape(-1, 2)).reshape(out["x"].shape[:2])
    speed = np.hypot(out["x_dot"][..., 0], out["x_dot"][..., 1])
    if not result.escape:
        assert np.all(exact[result.safe] >= cfg.footprint_radius + cfg.margin - 1e-9)
        need = pruner.required(speed[:, ::25], lib)
        assert np.all(exact[:, ::25][result.safe] >= need[result.safe] - 1e-9)
    dt = times[1] - times[0]
    need = pruner.required(speed[:, ::25], lib) + speed[:, ::25].max(1, keepdims=True) * dt / 2
    clear_enough = (exact[:, ::25] - need >= CLEARANCE_SLACK * res + 1e-9).all(axis=1)
    assert np.all(result.safe[clear_enough])


class Layers:
    """A view of several grids, as the ROS 2 node's map and scan layers."""

    stamp = None

    def __init__(self, *layers: OccupancyGrid) -> None:
        self.layers = layers

    def is_stale(self, now: float, max_age: float) -> bool:
        return False

    def clearance(self, points) -> np.ndarray:
        return np.minimum(*(g.clearance(points) for g in self.layers))


def test_a_view_of_several_layers_is_pruned_by_pairs_as_their_smallest_clearance():
    rng = np.random.default_rng(11)
    lib = library(("v_x", "v_z", "omega"), 7)
    for _ in range(10):
        view = Layers(
            random_world(rng, 10, 0.05, 0.0, True), random_world(rng, 10, 0.1, 0.4, False)
        )
        pruner = Pruner(view, SafetyConfig())  # type: ignore[arg-type]
        compare(pruner, lib, random_state(rng, lib, view.layers[0]))

    class Opaque:  # a grid-like of no known layers
        stamp = None
        is_stale = view.is_stale
        clearance = view.clearance

    opaque = Pruner(Opaque(), SafetyConfig())  # type: ignore[arg-type]
    state = MotionState.at_rest([3.0, 3.0, 0.0])
    ref = Pruner(view, SafetyConfig()).check(lib, state, method="samples")  # type: ignore[arg-type]
    assert np.array_equal(opaque.check(lib, state).safe, ref.safe)  # by samples
    with pytest.raises(ValueError, match="occupancy grids"):
        opaque.check(lib, state, method="pairs")
