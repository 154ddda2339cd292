"""Trials per minute on the local and the dask executors, per-task overhead, the serial part.

Run::

    python benchmarks/bench_sweep.py [--trials 16] [--max-duration 30] [--skip-dask]

One workload (kinematic racetrack, operator B, conditions none and adaptive, ``--trials``
trials per condition of ``--max-duration`` s each) runs from scratch on

* the local executor with 1 worker (this process) and 2 worker processes;
* a dask ``LocalCluster`` of 1 and of 2 processes (its start-up timed apart);

and the table gives the trial phase's wall time (each worker's warm-up included, on both
executors), trials per minute, and the mean wall time of one trial inside its worker (it
grows when other work shares the cores). Then:

* per-task overhead: 200 tasks that do nothing and 50 that return a trial-sized record
  (≈ 0.3 MB of JSON-ready data), on the local pool and on the cluster, per task;
* the serial part: a fully resumed ``run_study`` with the report (reading the records back,
  trials.csv, study.json, report.md and its figures), which runs in one process whatever
  the executor;
* the projected wall time for N workers: ``serial + n · (t_trial + overhead) / N``, with
  ``t_trial`` the 1-worker trial time per trial, for this workload and for a 10⁴-trial
  sweep of trials of the same length.

The machine's load (``os.getloadavg``) is printed before and after: other jobs on the
machine slow every figure. Exit status 1 if a trial failed or the executors' trials.csv
differ (timing columns aside).
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

TIMING = {"wall_time_s", "sim_per_wall"}


def _config(out: Path, trials: int, max_duration: float, workers: int):
    from mpteleop.study import StudyConfig

    return StudyConfig(
        platform="kinematic",
        scenarios=("racetrack",),
        operators=("B",),
        conditions=("none", "adaptive"),
        trials=trials,
        max_duration=max_duration,
        workers=workers,
        out=str(out),
    )


def _rows(path: Path) -> list[dict]:
    rows = list(csv.DictReader(open(path)))
    return sorted(({k: v for k, v in r.items() if k not in TIMING} for r in rows), key=str)


def _per_trial(run) -> float:
    """Mean wall time of one trial inside its worker (grows when the cores are shared)."""
    return sum(o.metrics["wall_time_s"] for o in run.outcomes) / max(len(run.outcomes), 1)


def _noop(x=None):
    return x


def _record_sized(i: int) -> dict:
    import numpy as np

    return {"i": i, "signals": np.zeros(36_000).tolist()}  # ≈ 0.3 MB, like a trial record


def _overhead_local(workers: int) -> tuple[float, float]:
    with ProcessPoolExecutor(max_workers=workers) as pool:
        list(pool.map(_noop, range(20)))  # start the workers
        t0 = time.perf_counter()
        list(pool.map(_noop, range(200)))
        noop = (time.perf_counter() - t0) / 200
        t0 = time.perf_counter()
        list(pool.map(_record_sized, range(50)))
        big = (time.perf_counter() - t0) / 50
    return noop, big


def _overhead_dask(client) -> tuple[float, float]:
    client.gather([client.submit(_noop, i, pure=False) for i in range(20)])
    t0 = time.perf_counter()
    client.gather([client.submit(_noop, i, pure=False) for i in range(200)])
    noop = (time.perf_counter() - t0) / 200
    t0 = time.perf_counter()
    for fut in [client.submit(_record_sized, i, pure=False) for i in range(50)]:
        fut.result()
    big = (time.perf_counter() - t0) / 50
    return noop, big


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=16, help="trials per condition (default 16)")
    ap.add_argument("--max-duration", type=float, default=30.0, help="s per trial (default 30)")
    ap.add_argument("--skip-dask", action="store_true", help="the local executor only")
    args = ap.parse_args(argv)

    from mpteleop.study import run_study
    from mpteleop.study.executors.local import LocalExecutor

    load0 = os.getloadavg()
    n = 2 * args.trials
    print(
        f"machine: {os.cpu_count()} cores; load average {load0[0]:.2f} {load0[1]:.2f} "
        f"{load0[2]:.2f} (1/5/15 min) at the start"
    )
    print(
        f"workload: kinematic racetrack, operator B, none + adaptive, {n} trials of "
        f"{args.max_duration:g} s\n"
    )
    status = 0
    # executor, workers, start-up, trial phase, mean wall time of one trial
    results: list[tuple[str, int, float, float, float]] = []
    tables: dict[str, list[dict]] = {}
    overheads: dict[str, tuple[float, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for workers in (1, 2):
            out = root / f"local-{workers}"
            run = run_study(
                _config(out, args.trials, args.max_duration, workers),
                progress=False,
                report=False,
                executor=LocalExecutor(workers),
            )
            status |= bool(run.failures)
            results.append(("local", workers, 0.0, run.wall_time_s, _per_trial(run)))
            tables[f"local-{workers}"] = _rows(out / "trials.csv")
        overheads["local pool (2 processes)"] = _overhead_local(2)
        if not args.skip_dask:
            from mpteleop.study.executors.dask_cluster import DaskExecutor

            for workers in (1, 2):
                out = root / f"dask-{workers}"
                t0 = time.perf_counter()
                with DaskExecutor(workers, timeout=60) as ex:
                    ex.check([])
                    start = time.perf_counter() - t0
                    run = run_study(
                        _config(out, args.trials, args.max_duration, workers),
                        progress=False,
                        report=False,
                        executor=ex,
                    )
                    if workers == 2:
                        overheads["dask LocalCluster (2 processes)"] = _overhead_dask(ex.client)
                status |= bool(run.failures)
                results.append(("dask", workers, start, run.wall_time_s, _per_trial(run)))
                tables[f"dask-{workers}"] = _rows(out / "trials.csv")
        # the serial part: everything a fully resumed study does, report and figures included
        t0 = time.perf_counter()
        resumed = run_study(
            _config(root / "local-1", args.trials, args.max_duration, 1), progress=False
        )
        serial = time.perf_counter() - t0
        assert resumed.n_run == 0

    first = next(iter(tables.values()))
    same = all(t == first for t in tables.values())
    status |= not same
    print(
        f"{'executor':<8} {'workers':>7} {'start-up s':>10} {'trials s':>9} {'trials/min':>10} "
        f"{'s per trial':>11}"
    )
    for name, workers, start, wall, one in results:
        print(
            f"{name:<8} {workers:>7} {start:>10.1f} {wall:>9.1f} {60 * n / wall:>10.1f} "
            f"{one:>11.2f}"
        )
    print(f"\ntrials.csv identical on every executor (timings aside): {same}")
    print("\nper-task overhead      no-op task ms   0.3 MB result ms")
    for name, (noop, big) in overheads.items():
        print(f"{name:<32} {1e3 * noop:>8.2f} {1e3 * big:>12.2f}")
    print(f"\nserial part (resumed study: read records, tables, report, figures): {serial:.1f} s")

    t_trial = results[0][3] / n  # one worker, per trial (trial phase / trials)
    dask_over = overheads.get("dask LocalCluster (2 processes)", (0.0, 0.0))[1]
    print(
        f"\nprojection: T(N) = serial + n * (t_trial + overhead) / N, t_trial = {t_trial:.2f} s, "
        f"overhead = {1e3 * dask_over:.1f} ms (dask, trial-sized result)"
    )
    print(f"{'N workers':>9} {f'{n} trials s':>14} {'10^4 trials h':>14}")
    for workers in (1, 2, 8, 32, 128):
        t_small = serial + n * (t_trial + dask_over) / workers
        t_big = serial + 1e4 * (t_trial + dask_over) / workers
        print(f"{workers:>9} {t_small:>14.1f} {t_big / 3600:>14.2f}")
    load1 = os.getloadavg()
    print(f"\nload average {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f} at the end")
    return int(status)


if __name__ == "__main__":
    sys.exit(main())
