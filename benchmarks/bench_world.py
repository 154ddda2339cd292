"""World benchmarks: the distance transform, pruning, the safety layer's tick.

Run: ``python benchmarks/bench_world.py``. Prints one table (median / p99 over repeats)
with the targets: pruning 101 primitives × 20 samples on a 400 × 400 grid ≤ 1 ms p99; the
distance transform of a 400 × 400 grid ≤ 10 ms; pruning the offered subsample of the
three-axis library ≤ 2 ms. The adaptive policy's default (K = N draws per axis) offers
nearly the whole 101³ library, so the three-axis rows prune all of it: its planar part,
the 101² (v_x, ω) pairs (v_z moves only z and is checked against altitude limits alone),
and the flat mask over its 101³ primitives. Each is timed per primitive's samples (the
one-axis path) and by pairs (the fused kernel) in the same run, in open space and
among trees (where more pairs are checked sample by sample); ``×`` is the ratio of the
medians.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from _timing import timeit
from mpteleop.assist import DirectPolicy
from mpteleop.assist.base import PolicyContext
from mpteleop.assist.safe import SafePolicy
from mpteleop.assist.safety_scale import SafetyScalePolicy
from mpteleop.primitives import MotionState, advance, air_library, ground_library
from mpteleop.world import OccupancyGrid
from mpteleop.world.pruning import Pruner, SafetyConfig


def forest_values(rng: np.random.Generator, n: int = 400, trees: int = 300) -> np.ndarray:
    """A 400 × 400 grid (0.05 m cells, 20 m × 20 m) of random trunks and some unknown."""
    vals = np.zeros((n, n), np.int8)
    yy, xx = np.mgrid[0:n, 0:n]
    for cx, cy, r in zip(
        rng.uniform(0, n, trees), rng.uniform(0, n, trees), rng.uniform(3, 6, trees), strict=True
    ):
        vals[(xx - cx) ** 2 + (yy - cy) ** 2 <= r * r] = 100
    vals[:, :20] = -1
    return vals


def main() -> None:
    rng = np.random.default_rng(0)
    vals = forest_values(rng)
    rows = []
    s = timeit(lambda: OccupancyGrid(vals, 0.05), 50)
    rows.append(("map → clearance field, 400 × 400 (OccupancyGrid)", s, 10e-3))
    blocked = vals != 0
    s = timeit(lambda: ndimage.distance_transform_edt(~blocked), 50)
    rows.append(("  scipy.ndimage.distance_transform_edt, same grid, for comparison", s, None))
    grid = OccupancyGrid(vals, 0.05)
    free = np.argwhere(grid.distance > 1.0)
    row, col = free[len(free) // 2]
    start = np.array([(col + 0.5) * 0.05, (row + 0.5) * 0.05, 0.0])

    lib = ground_library(n=101)
    pruner = Pruner(grid, SafetyConfig(n_samples=20))
    state = advance(MotionState.at_rest(start, 0.4), 0.0, lib.transition_time, lib.commands(70)[0])
    state = advance(state, 0.15, lib.transition_time, lib.commands(30)[0])
    res = pruner.check(lib, state)
    s = timeit(lambda: pruner.check(lib, state), 2000)
    rows.append((f"prune 101 ω primitives × 20 samples ({res.n_safe} safe)", s, 1e-3))
    pts = np.random.default_rng(1).uniform(0, 20, size=(2020, 3))
    s = timeit(lambda: grid.clearance(pts), 2000)
    rows.append(("  of which the clearance lookup of 2020 points", s, None))
    s = timeit(lambda: pruner.check(lib, state, method="pairs"), 2000)
    rows.append(("  the same 101 by pairs, for comparison", s, None))

    # the three-axis library: its 101² (v_x, ω) pairs (v_z moves only z) and all of it
    planar = air_library(channels=("v_x", "omega"), n=101)
    three = air_library(n=101)
    flying = Pruner(grid, SafetyConfig(n_samples=20, altitude_limits=(-1.0, 1.0)))
    near = np.argwhere((grid.distance > 0.55) & (grid.distance < 0.65))
    row, col = near[len(near) // 3]
    among = np.array([(col + 0.5) * 0.05, (row + 0.5) * 0.05, 0.0])
    for where, at in (("open space", start), ("among trees", among)):
        pstate = advance(MotionState.at_rest(at, 0.4), 0.0, 0.3, planar.commands(7000)[0])
        tstate = advance(MotionState.at_rest(at, 0.4), 0.0, 0.3, three.commands(707_070)[0])
        res = pruner.check(planar, pstate)
        name = f"prune the 101² (v_x, ω) pairs × 20 samples, {where} ({res.n_safe} safe)"
        old = timeit(lambda p=pstate: pruner.check(planar, p, method="samples"), 30)
        rows.append((f"{name}: per samples", old, None))
        new = timeit(lambda p=pstate: pruner.check(planar, p), 500)
        ratio = np.median(old) / np.median(new)
        rows.append((f"  the same by pairs (×{ratio:.0f})", new, 2e-3))
        res = flying.check(three, tstate)
        name = f"prune the 101³ library (flat mask), {where} ({res.n_safe} safe)"
        new = timeit(lambda t=tstate: flying.check(three, t), 500)
        rows.append((f"{name}: by pairs (×{np.median(old) / np.median(new):.0f})", new, 2e-3))
    sub = np.random.default_rng(2).choice(planar.size, 500, replace=False)
    s = timeit(lambda: pruner.check(planar, pstate, sub), 500)
    rows.append(("prune 500 of the pairs per samples (an offered subsample)", s, None))
    safe3 = SafePolicy(DirectPolicy(), flying)
    safe3.reset(three)
    ctx3 = PolicyContext(three, tstate, 707_070)
    stick3 = np.array([0.8, 0.1, 0.3])
    s = timeit(lambda: safe3.select(0.0, stick3, True, ctx3), 200)
    rows.append(("nearest-safe decision, 101³ library among trees (prune + Eq. 16)", s, None))

    safe = SafePolicy(DirectPolicy(), pruner)
    safe.reset(lib)
    ctx = PolicyContext(lib, state, 70)
    s = timeit(lambda: safe.select(0.0, np.array([0.2]), True, ctx), 2000)
    rows.append(("nearest-safe decision (prune + Eq. 16)", s, None))
    scale = SafetyScalePolicy(pruner)
    scale.reset(lib)
    s = timeit(lambda: scale.select(0.0, np.array([0.2]), True, ctx), 2000)
    rows.append(("safety-scale decision (Nav2's rule, 10 poses)", s, None))

    print(f"{'case':84s} {'median':>10s} {'p99':>10s} {'target':>10s}  ok")
    for name, t, target in rows:
        med, p99 = np.median(t), np.percentile(t, 99)
        tgt = f"{target * 1e3:.1f} ms" if target else "-"
        ok = "" if target is None else ("yes" if p99 <= target else "NO")
        print(f"{name:84s} {med * 1e3:8.3f} ms {p99 * 1e3:8.3f} ms {tgt:>10s}  {ok}")


if __name__ == "__main__":
    main()
