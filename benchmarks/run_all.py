"""Run every benchmark in this folder, one after the other, printing each table.

``python benchmarks/run_all.py`` (add ``--skip study`` etc. to leave some out). Each
benchmark is also runnable alone. Figures depend on the machine's load: compare the ratios
printed within one benchmark's run.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

BENCHMARKS = ("primitives", "lwpr", "intent", "quadrotor", "study", "sweep", "app", "world")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--skip", nargs="*", default=[], choices=BENCHMARKS, help="benchmarks to leave out"
    )
    args = parser.parse_args()
    here = Path(__file__).parent
    status = 0
    for name in BENCHMARKS:
        if name in args.skip:
            continue
        print(f"\n=== benchmarks/bench_{name}.py ===", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call([sys.executable, str(here / f"bench_{name}.py")])
        print(f"--- {name}: exit {rc}, {time.perf_counter() - t0:.0f} s", flush=True)
        status = status or rc
    return status


if __name__ == "__main__":
    sys.exit(main())
