"""``mpteleop sweep SPEC.toml``: a grid or seeded random design of studies.

Thin over :func:`~mpteleop.study.sweep.run_sweep`.
Exit status 0 (every trial of every point finished), 1 (some failed; listed in each
point's ``study.json``), 2 (an invalid spec: unknown keys, empty ranges, bad values,
before any trial), 130 (interrupted; run the same command again to resume).
"""

from __future__ import annotations

import argparse
import sys
import time

from mpteleop.cli.options import add_command, add_executor, add_out, add_workers, executor_of

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``sweep`` sub-command on ``subparsers``; returns its parser."""
    p = add_command(
        subparsers,
        "sweep",
        run,
        help="run a grid or random design of studies and the paired adaptive − none figure "
        "(docs/study.md)",
        description="Run one study per point of the design in SPEC (TOML or JSON: [study] "
        "settings, [design], [parameters]), each in its own folder; write sweep.csv, "
        "paired.csv, sweep.md and the figure of the paired difference with its interval. "
        "Interrupted sweeps resume.",
    )
    p.add_argument("spec", metavar="SPEC", help="the sweep's .toml or .json file")
    add_out(p, None, "output folder (default: the spec's out, else mpteleop-out/sweep)")
    add_workers(p, None, "worker processes (default: os.cpu_count(); 1 runs in this process)")
    add_executor(p)
    p.add_argument(
        "--list",
        action="store_true",
        help="print the design's points and trial count, and run nothing",
    )
    p.add_argument(
        "--resume",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="resume each point's study from its records (default on)",
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="show a progress bar per point on stderr (default on)",
    )
    return p


def run(args: argparse.Namespace) -> int:
    """Run the sweep of ``args``; print where the outputs are. Returns the exit status."""
    from mpteleop.study.sweep import SweepSpec, run_sweep

    spec = SweepSpec.from_file(args.spec, out=args.out, workers=args.workers)
    points = spec.points()
    n_trials = sum(p.config.n_trials for p in points)
    if args.list:
        for pt in points:
            values = ", ".join(f"{k} = {v!r}" for k, v in pt.values)
            print(f"{pt.point_id}  {values}  ({pt.config.n_trials} trials)")
        print(f"{len(points)} points, {n_trials} trials -> {spec.out}")
        return 0
    executor = executor_of(args, spec.workers)
    print(
        f"mpteleop sweep: {len(points)} points, {n_trials} trials -> {spec.out}",
        file=sys.stderr,
    )
    t0 = time.perf_counter()
    try:
        if executor is None:
            result = run_sweep(spec, resume=args.resume, progress=args.progress)
        else:
            with executor:
                result = run_sweep(
                    spec, executor=executor, resume=args.resume, progress=args.progress
                )
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: the finished trials are recorded under {spec.out}/points; run the "
            "same command again to resume",
            file=sys.stderr,
        )
        return 130
    n_run = sum(s.n_run for s in result.studies)
    print(
        f"{len(points)} points, {n_trials} trials ({n_run} run, {n_trials - n_run} resumed), "
        f"{result.n_failed} failed, {time.perf_counter() - t0:.1f} s wall"
    )
    for role in ("report", "csv", "paired", "figure", "summary"):
        if result.paths.get(role) is not None:
            print(f"wrote {result.paths[role]}")
    return 1 if result.n_failed else 0
