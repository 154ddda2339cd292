"""Speed of the walking biped: one full hybrid step, one step-map step, the library cache.

Run: ``python benchmarks/bench_humanoid.py [--repeats 5] [--lap] [--study quick|default]``

Rows (best and median of ``--repeats``):

* ``full hybrid step``: one walking step of the full simulation (RK4 at 5 ms, HZD
  controller, KKT dynamics, strike detection, impact map) from the straight gait;
* ``step, 12 joints`` and ``step, 15 joints``: one full step of each model's shipped gait
  (:class:`~mpteleop.biped.simulate.Walker`, three steps from the keyframes), timed in
  turn, and the ratio of their medians;
* ``step-map step``: one step of the tabulated step-to-step map (``--model map``);
* ``cache hit``: loading the default 101-heading library from disk;
* ``library build``: the build time recorded in the library (measured when it was built,
  with the workers and machine load of that run).

``--study quick`` (or ``default``) also times ``mpteleop study humanoid [--quick]`` in a
subprocess (goals: 60 s and 10 min on 2 cores), into a temporary output folder.

``--lap`` also walks one lap of the R = 20 m circle with both models and prints the
largest differences (the fast path's tolerance, docs/humanoid.md). The machine's load is
printed: on a shared machine the numbers scale with the CPU share this process gets.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np


def _time(fn, repeats: int) -> tuple[float, float]:
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return min(runs), statistics.median(runs)


def _interleaved(fns: dict, repeats: int) -> dict:
    """Best and median of each callable, timed in turn (so a drift of the machine's speed
    affects all alike)."""
    runs: dict = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            runs[k].append(time.perf_counter() - t0)
    return {k: (min(r), statistics.median(r)) for k, r in runs.items()}


def _time_study(which: str) -> float:
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as out:
        exe = os.path.join(os.path.dirname(sys.executable), "mpteleop")
        cmd = [exe, "study", "humanoid", "--out", out, "--no-progress"]
        if which == "quick":
            cmd.append("--quick")
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - t0


def _model_step(joints: int):
    """One full step of the shipped gait of the ``joints``-joint model, as a callable."""
    from mpteleop.biped.design import GaitDesign
    from mpteleop.biped.gait import settled_state
    from mpteleop.biped.model import load_g1
    from mpteleop.biped.simulate import SimConfig, Walker, state_on_foot
    from mpteleop.biped.trajopt import load_gait, packaged_gait

    gait, meta = load_gait(packaged_gait(joints))
    bm = load_g1(joints)
    walker = Walker(bm, SimConfig(dt=meta["dt"], check_falls=False))
    xi = settled_state(bm, gait, GaitDesign(**meta["design"]), meta["dt"])
    q, v = state_on_foot(bm, bm.data(), xi[:joints], xi[joints:], "left")
    return lambda: walker.step(q, v, "left", gait)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--lap", action="store_true", help="also compare the models over a lap")
    ap.add_argument(
        "--study", choices=("quick", "default"), default=None, help="also time the study"
    )
    args = ap.parse_args()

    from mpteleop.biped.gait_library import GaitLibrary
    from mpteleop.humanoid.verify import compare_models
    from mpteleop.vehicles.biped import BipedVehicle

    t0 = time.perf_counter()
    lib = GaitLibrary.load()
    first_load = time.perf_counter() - t0
    load_best, load_med = _time(lambda: GaitLibrary.load(), args.repeats)

    full = BipedVehicle(lib, "full")
    fast = BipedVehicle(lib, "map")

    def one(veh):
        veh.reset(np.zeros(3), 0.0)
        veh._take_step(0.1)

    full_best, full_med = _time(lambda: one(full), args.repeats)
    fast_best, fast_med = _time(lambda: one(fast), args.repeats * 20)
    by_model = _interleaved({n: _model_step(n) for n in (12, 15)}, args.repeats)
    print(
        f"# {platform.node()} {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}"
    )
    print(f"{'row':<22s} {'best':>10s} {'median':>10s}")
    print(f"{'full hybrid step':<22s} {full_best:9.3f}s {full_med:9.3f}s")
    for n, (best, med) in by_model.items():
        print(f"{f'step, {n} joints':<22s} {best:9.3f}s {med:9.3f}s")
    ratio = by_model[15][1] / by_model[12][1]
    print(f"{'15 / 12 joints':<22s} {'':>10s} {ratio:9.2f}x  (medians)")
    print(f"{'step-map step':<22s} {fast_best * 1e3:8.3f}ms {fast_med * 1e3:8.3f}ms")
    print(f"{'cache hit':<22s} {load_best:9.3f}s {load_med:9.3f}s   (first: {first_load:.3f}s)")
    build = float(lib.tables.get("build_seconds", np.nan))
    print(f"{'library build':<22s} {build:9.1f}s   (recorded at build time)")
    step_time = float(np.mean(lib.tables["duration"]))
    print(
        f"simulated step duration {step_time:.3f} s -> full model {step_time / full_med:.2f}x "
        "real time"
    )
    if args.study:
        print(f"{'study ' + args.study:<22s} {_time_study(args.study):9.1f}s")
    if args.lap:
        rep = compare_models(lib, n_steps=840, radius=20.0)
        for k, v in rep.items():
            print(f"{k:>28s}: {v:.6g}" if isinstance(v, float) else f"{k:>28s}: {v}")


if __name__ == "__main__":
    main()
