"""Wall time of the default study (budget: ≤ 5 min on 2 cores) and sim-s/wall-s per trial.

Run::

    python benchmarks/bench_study.py [--trials 5 | --quick] [--workers N] [--out DIR]
                                     [--profile]

With the default ``--trials 5`` this runs the whole default study (2 scenarios × 3
operators × 3 conditions × 5 trials = 90 RotorPy flights) from scratch (no resume) into a
temporary folder (or ``--out``), report included, and prints:

* per trial: simulated seconds, wall seconds, simulated seconds per wall second;
* per scenario × condition: the median sim-s/wall-s;
* the wall time of the trial phase, of the report, and in total.

With ``--trials k < 5`` only that fraction of the study runs; the total is then
extrapolated linearly (×5/k) and labelled EXTRAPOLATED. ``--profile`` instead profiles
one full racetrack trial per condition in this process and prints the top functions
(what limits the speed).

Benchmarks assert correctness too: no trial may fail, and one trial of each condition is
replayed from its record and must give identical numbers. Exit status 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time


def _profile() -> int:
    import cProfile
    import pstats

    from mpteleop.study.trial import TrialSpec, run_trial, trial_seed

    run_trial(TrialSpec("lemniscate", "B", "adaptive", 0, 0, max_duration=1.0))  # warm up
    for cond in ("none", "lowpass", "adaptive"):
        spec = TrialSpec("racetrack", "B", cond, 0, trial_seed(0, "racetrack", "B", 0))
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.enable()
        out = run_trial(spec)
        prof.disable()
        wall = time.perf_counter() - t0
        print(
            f"\n=== racetrack B {cond}: {out.metrics['sim_time_s']:.1f} sim s in {wall:.2f} s "
            f"(profiled) ==="
        )
        pstats.Stats(prof).sort_stats("cumulative").print_stats(18)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=5, help="trials per cell (5 = full study)")
    ap.add_argument(
        "--workers", type=int, default=None, help="worker processes (default: all cores)"
    )
    ap.add_argument("--out", default=None, help="output folder (default: a temporary one)")
    ap.add_argument("--profile", action="store_true", help="profile single trials instead")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="the smoke configuration of `mpteleop study quadrotor --quick` (budget 30 s)",
    )
    args = ap.parse_args(argv)
    if args.profile:
        return _profile()

    from mpteleop.study import StudyConfig, run_study
    from mpteleop.study.report import write_report
    from mpteleop.study.runner import replay_trial, trial_path

    tmp = None
    if args.out is None:
        tmp = tempfile.TemporaryDirectory(prefix="bench-study-")
        out = tmp.name
    else:
        out = args.out
    if args.quick:
        cfg = StudyConfig.quick(workers=args.workers, out=out)
    else:
        cfg = StudyConfig(trials=args.trials, workers=args.workers, out=out)
    print(
        f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}; load average "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}"
    )
    print(
        f"study: {cfg.n_trials} trials ({args.trials}/5 of the default study), "
        f"{cfg.n_workers} workers, vehicle {cfg.vehicle}, out {out}"
    )
    t0 = time.perf_counter()
    run = run_study(cfg, resume=False, progress=True, report=False)
    t_trials = time.perf_counter() - t0
    t1 = time.perf_counter()
    write_report(run)
    t_report = time.perf_counter() - t1
    total = time.perf_counter() - t0

    print(f"\n{'trial':32s} {'status':9s} {'sim s':>7s} {'wall s':>7s} {'sim/wall':>9s}")
    for o in sorted(run.outcomes, key=lambda o: o.spec.trial_id):
        m = o.metrics
        print(
            f"{o.spec.trial_id:32s} {m['status']:9s} {m['sim_time_s']:7.1f} "
            f"{m['wall_time_s']:7.2f} {m['sim_per_wall']:9.0f}"
        )
    print(f"\n{'scenario':12s} {'condition':10s} {'median sim/wall':>16s} {'mean wall s':>12s}")
    for sc in cfg.scenarios:
        for c in cfg.conditions:
            g = [o.metrics for o in run.outcomes if o.spec.scenario == sc and o.spec.condition == c]
            if g:
                print(
                    f"{sc:12s} {c:10s} {statistics.median(m['sim_per_wall'] for m in g):16.0f} "
                    f"{statistics.mean(m['wall_time_s'] for m in g):12.2f}"
                )
    sim = sum(o.metrics["sim_time_s"] for o in run.outcomes)
    busy = sum(o.metrics["wall_time_s"] for o in run.outcomes)
    print(
        f"\nsimulated {sim:.0f} s; trial wall time summed over workers {busy:.1f} s "
        f"({sim / max(busy, 1e-9):.0f}x real time per worker)"
    )
    print(
        f"trial phase {t_trials:.1f} s (incl. worker start-up), report {t_report:.1f} s, "
        f"total {total:.1f} s wall"
    )
    if args.quick:
        print(f"quick budget 30 s: {'OK' if total <= 30.0 else 'EXCEEDED'} ({total:.0f} s)")
    elif args.trials < 5:
        scale = 5 / args.trials
        print(
            f"EXTRAPOLATED to the full default study (x{scale:g}, linear in trials): trial "
            f"phase {t_trials * scale:.0f} s, total {t_trials * scale + t_report:.0f} s"
        )
    if not args.quick:
        est = total if args.trials >= 5 else t_trials * 5 / args.trials + t_report
        print(f"budget 300 s: {'OK' if est <= 300.0 else 'EXCEEDED'} ({est:.0f} s)")

    ok = not run.failures
    if run.failures:
        print(f"FAILED trials: {[f['spec'] for f in run.failures]}", file=sys.stderr)
    for cond in cfg.conditions:
        spec = next((o.spec for o in run.outcomes if o.spec.condition == cond), None)
        if spec is None:
            continue
        _, identical = replay_trial(trial_path(out, spec))
        print(f"replay {spec.trial_id}: {'identical' if identical else 'DIFFERENT'}")
        ok &= identical
    if tmp is not None:
        tmp.cleanup()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
