"""First run against later runs: the numba kernels compiled cold, then loaded from the cache.

Run alone (about 4 minutes on 2 cores; ``quadrotor`` extra)::

    python benchmarks/bench_first_run.py [--skip-study] [--copy-sources]

Every measurement is a fresh interpreter (``sys.executable``) with ``NUMBA_CACHE_DIR``
pointing at a new, empty folder for the cold run and at the same, now filled, folder for
the warm run. numba looks in ``NUMBA_CACHE_DIR`` before the ``__pycache__`` folders beside
the sources, so an empty one is a cold start of every kernel, as on a fresh install
(Python's own bytecode cache is kept: ``pip install`` writes it). ``--copy-sources`` instead
copies the ``mpteleop`` package to a temporary folder and runs it from there with
``NUMBA_CACHE_DIR`` unset: no bytecode and no kernel cache at all.

Rows:

* **first env step**: ``make_env("racetrack", "adaptive")`` (kinematic), ``reset`` and one
  ``step``, in a fresh interpreter after the imports; then the first 10 s of the episode
  (100 steps: the LWPR kernels compile on its first training updates). The number of
  mpteleop kernels numba compiled is counted through numba's event API (``numba:compile``
  is broadcast on a cache miss only);
* **study --quick**: ``mpteleop study quadrotor --quick`` from scratch (2 worker
  processes), the whole command's wall time.

Benchmarks assert correctness too: the cold run compiles kernels and the warm run none, the
study exits 0, and the CLI's first-run notice appears on the cold run only. Exit status 1
otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

FIRST_STEP = textwrap.dedent(
    """
    import json, time
    t0 = time.perf_counter()
    from numba.core import event

    compiled = []

    class Count(event.Listener):
        def on_start(self, ev):
            fn = ev.data["dispatcher"].py_func
            if fn.__module__.startswith("mpteleop"):
                compiled.append(f"{fn.__module__}.{fn.__qualname__}")

        def on_end(self, ev):
            pass

    event.register("numba:compile", Count())
    import numpy as np
    from mpteleop.env.factory import make_env

    t1 = time.perf_counter()
    env = make_env("racetrack", "adaptive", "kinematic")
    env.reset(seed=0)
    env.step(np.array([0.2]))
    t2 = time.perf_counter()
    for k in range(99):
        env.step(np.array([0.3 * np.sin(0.2 * k)]))
    t3 = time.perf_counter()
    print(json.dumps({"imports_s": t1 - t0, "first_step_s": t2 - t1, "ten_s_s": t3 - t1,
                      "compiled": len(compiled)}))
    """
)

STUDY = "import sys; from mpteleop.cli import main; sys.exit(main(sys.argv[1:]))"


def _run(code: str, args: list[str], env: dict[str, str]) -> tuple[float, subprocess.Popen]:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, env=env
    )
    return time.perf_counter() - t0, proc


def _environment(tmp: Path, label: str, copy_sources: bool) -> dict[str, str]:
    """A subprocess environment whose kernel cache is the empty folder ``tmp/label``."""
    env = dict(os.environ)
    if copy_sources:
        import mpteleop

        src = tmp / label / "src"
        shutil.copytree(
            Path(mpteleop.__file__).parent,
            src / "mpteleop",
            ignore=shutil.ignore_patterns("__pycache__"),
        )
        env.pop("NUMBA_CACHE_DIR", None)
        env["PYTHONPATH"] = os.pathsep.join([str(src), env.get("PYTHONPATH", "")])
    else:
        (tmp / label).mkdir()
        env["NUMBA_CACHE_DIR"] = str(tmp / label)
    return env


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-study", action="store_true", help="only the first env step")
    ap.add_argument(
        "--copy-sources",
        action="store_true",
        help="cold: a copy of the package without caches (not an empty NUMBA_CACHE_DIR)",
    )
    args = ap.parse_args(argv)
    load = os.getloadavg()
    cores = os.cpu_count()
    print(f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {cores} cores")
    rows: list[tuple[str, float, float, str]] = []
    ok = True
    with tempfile.TemporaryDirectory(prefix="mpteleop-first-run-") as d:
        tmp = Path(d)
        env = _environment(tmp, "env", args.copy_sources)
        result = {}
        for run in ("cold", "warm"):
            wall, proc = _run(FIRST_STEP, [], env)
            if proc.returncode != 0:
                print(proc.stderr, file=sys.stderr)
                return 1
            result[run] = json.loads(proc.stdout.strip().splitlines()[-1])
            result[run]["wall_s"] = wall
        cold, warm = result["cold"], result["warm"]
        if not (cold["compiled"] > 0 and warm["compiled"] == 0):
            print(f"FAILED: kernels compiled cold {cold['compiled']}, warm {warm['compiled']}")
            ok = False
        kernels = f"{cold['compiled']} / {warm['compiled']} kernels compiled"
        rows.append(("first env step", cold["first_step_s"], warm["first_step_s"], kernels))
        rows.append(("first 10 s of the episode", cold["ten_s_s"], warm["ten_s_s"], ""))
        rows.append(("whole process (imports too)", cold["wall_s"], warm["wall_s"], ""))
        if not args.skip_study:
            env = _environment(tmp, "study", args.copy_sources)
            walls = {}
            for run in ("cold", "warm"):
                out = tmp / f"study-{run}"
                argv_ = ["study", "quadrotor", "--quick", "--out", str(out)]
                walls[run], proc = _run(STUDY, argv_, env)
                notice = "compiling the numba kernels" in proc.stderr
                if proc.returncode != 0 or notice != (run == "cold"):
                    print(f"FAILED: study {run}: exit {proc.returncode}, notice {notice}")
                    print(proc.stderr[-2000:], file=sys.stderr)
                    ok = False
            rows.append(("mpteleop study quadrotor --quick", walls["cold"], walls["warm"], ""))
    load = os.getloadavg()
    print(f"load average at end:   {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    how = "package copy, no cache" if args.copy_sources else "empty NUMBA_CACHE_DIR"
    print(f"\ncold = {how}; warm = the same again\n")
    print(f"{'wall time, s':34s} {'cold':>8s} {'warm':>8s}  notes")
    for name, c, w, note in rows:
        print(f"{name:34s} {c:8.1f} {w:8.1f}  {note}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
