"""Foundation benchmarks: primitive evaluation, the 101³ air library, one loop step.

Run: ``python benchmarks/bench_primitives.py``. Prints a table (median / p99 over repeats)
with the issue's targets. Peak memory of the 101³ end points is measured in a child
process (ru_maxrss delta).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np

from _timing import timeit
from mpteleop.assist import DirectPolicy
from mpteleop.primitives import MotionState, advance, air_library, ground_library
from mpteleop.teleop import TeleopLoop


def _peak_child() -> None:
    import resource

    lib = air_library(n=101)
    state = advance(MotionState.steady([0.3, 1.0, 0.1], [0, 0, 1]), 0.0, 0.3, [0.1, -1, 0.2])
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    pos, yaw = lib.end_points(state)
    dt = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert pos.shape == (1030301, 3) and np.all(np.isfinite(pos))
    print(json.dumps({"seconds": dt, "peak_delta_mib": (after - before) / 1024}))


def main() -> None:
    rows = []
    lib = ground_library()
    times = lib.default_times()
    pose = np.array([1.0, 2.0, 1.0])
    # sanity: the arcs agree with the state-based evaluation from a steady state
    steady = MotionState.steady(lib.commands(50)[0], pose, 0.3)
    a = lib.forward_arcs(pose, 0.3, np.array([50]))["x"]
    b = lib.evaluate(steady, np.array([50]))["x"]
    assert np.allclose(a, b, atol=1e-12)

    s = timeit(lambda: lib.forward_arcs(pose, 0.3, None, times, order=4), 300)
    rows.append(("101 ω-arcs (Eq. 1) × 50 samples, derivatives to snap", s, 100e-6))
    moving = advance(steady, 0.0, lib.transition_time, lib.commands(80)[0])
    s = timeit(lambda: lib.evaluate(moving, None, times, order=4), 200)
    rows.append(("101 primitives × 50 samples from a blending state (τ blend)", s, None))

    loop = TeleopLoop(lib, DirectPolicy(), record_candidates=False)
    loop.reset(steady)
    rng = np.random.default_rng(0)
    sticks = rng.uniform(-1, 1, size=5000)
    k = [0]

    def one_step():
        i = k[0]
        k[0] += 1
        loop.step(0.1 * i, np.array([sticks[i % 5000]]))

    s = timeit(one_step, 2000)
    rows.append(("one loop step, direct policy, 101-prim. library (new input)", s, 50e-6))
    held = np.array([0.25])
    loop.step(0.1 * k[0], held)

    def held_step():
        i = k[0]
        k[0] += 1
        loop.step(0.1 * i, held)

    s = timeit(held_step, 2000)
    rows.append(("one loop step, direct policy, held input (no switch)", s, None))

    child = subprocess.run(
        [sys.executable, __file__, "--peak-child"], capture_output=True, text=True, check=True
    )
    peak = json.loads(child.stdout.strip().splitlines()[-1])

    print(f"{'benchmark':62s} {'median':>10s} {'p99':>10s} {'target':>10s}  ok")
    for name, samples, target in rows:
        med, p99 = np.median(samples), np.percentile(samples, 99)
        tgt = f"{target * 1e6:.0f} µs" if target else "-"
        ok = "yes" if target is None or med <= target else "NO"
        print(f"{name:62s} {med * 1e6:8.1f}µs {p99 * 1e6:8.1f}µs {tgt:>10s}  {ok}")
    ok = "yes" if peak["seconds"] <= 0.5 else "NO"
    print(
        f"{'101³ air library end points (1,030,301 primitives)':62s} "
        f"{peak['seconds']:9.3f}s {'':>10s} {'0.5 s':>10s}  {ok}"
    )
    ok = "yes" if peak["peak_delta_mib"] <= 1024 else "NO"
    print(
        f"{'  peak memory increase for those end points':62s} "
        f"{peak['peak_delta_mib']:7.0f}MiB {'':>10s} {'1 GiB':>10s}  {ok}"
    )


if __name__ == "__main__":
    if "--peak-child" in sys.argv:
        _peak_child()
    else:
        main()
