"""The numba kernels' first compilation: when it will happen, and doing it ahead.

The primitive, LWPR, intent, geometry and quadrotor kernels are compiled by numba on their
first call and kept in numba's on-disk cache (``cache=True``): next to the package's
sources in ``__pycache__`` folders when those are writable, else in numba's per-user
cache folder, or in ``NUMBA_CACHE_DIR`` when that is set. A fresh install therefore spends
one to three minutes compiling in its first episodes (at most :data:`FIRST_RUN_S` s of
CPU); every later process loads the compiled code in about a second. Changing a kernel's
source, or the numba version, compiles that kernel again; so does the first episode of an
intent model with another number of reward bases (the LWPR kernels are specialised to it).

* :func:`cold_kernels` says which of the kernels that dominate this time have nothing in
  the cache yet (without compiling anything).
* :func:`announce_first_run` logs that at level INFO on the ``mpteleop`` logger, once per
  process (the ``mpteleop`` command prints it on stderr; a library user sees it only when
  logging is configured).
* :func:`warm_up` compiles everything a study or a Gymnasium episode uses, ahead of time:
  ``python -m mpteleop.warmup`` (for example in a container image's build step).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import time
from collections.abc import Sequence
from importlib.util import find_spec

import numpy as np

__all__ = [
    "ENTRY_KERNELS",
    "FIRST_RUN_S",
    "announce_first_run",
    "cold_kernels",
    "first_run_message",
    "warm_up",
]

logger = logging.getLogger(__name__)

#: The kernels whose compilation dominates a first run, as (module, function): together
#: about three quarters of it (the rest: the intent, geometry and quadrotor kernels).
ENTRY_KERNELS = (
    ("mpteleop.primitives._kernels", "advance_kernel"),
    ("mpteleop.primitives._kernels", "evaluate_kernel"),
    ("mpteleop.lwpr._kernels", "update_one"),
    ("mpteleop.lwpr._kernels", "update_batch"),
)

#: Compile time of everything :func:`warm_up` runs, s of CPU (measured: 158 s on the 2-core
#: development machine); one study or episode compiles a part of it
#: (``benchmarks/bench_first_run.py`` measures both).
FIRST_RUN_S = 160

_announced = False


def cold_kernels() -> list[str]:
    """The :data:`ENTRY_KERNELS` that numba's on-disk cache holds no compiled code for.

    Imports the kernel modules (and numba) but compiles nothing.

    Returns
    -------
    list of str
        ``module.function`` names; empty when the cache is warm. Kernels whose cache
        cannot be inspected (another numba's internals) count as warm.
    """
    cold = []
    for module, name in ENTRY_KERNELS:
        kernel = getattr(importlib.import_module(module), name)
        try:  # numba's cache index: {} when absent, stale (source changed) or of another numba
            index = kernel._cache._cache_file._load_index()
        except Exception:  # noqa: BLE001 - private numba API; when it changes, say nothing
            continue
        if not index:
            cold.append(f"{module}.{name}")
    return cold


def first_run_message() -> str | None:
    """The one-line notice of a cold cache (None when it is warm)."""
    if not cold_kernels():
        return None
    return (
        f"compiling the numba kernels (first run only: up to about {FIRST_RUN_S / 60:.0f} min; "
        "later runs load them from numba's cache in about a second; "
        "`python -m mpteleop.warmup` compiles them ahead)"
    )


def announce_first_run() -> str | None:
    """Log :func:`first_run_message` at INFO on ``mpteleop.warmup``, once per process.

    Returns
    -------
    str or None
        The message when it was logged now.
    """
    global _announced
    if _announced:
        return None
    _announced = True
    message = first_run_message()
    if message is not None:
        logger.info(message)
    return message


def warm_up(vehicles: Sequence[str] | None = None, *, seed: int = 0) -> float:
    """Compile the kernels by running 1 s of each adaptive episode a study runs.

    Both scenarios (``racetrack``, with its path, and ``lemniscate``) with the ``adaptive``
    and ``adaptive-paper`` conditions, on each vehicle. With a warm cache this takes a few
    seconds and compiles nothing.

    Parameters
    ----------
    vehicles : sequence of {"kinematic", "quadrotor"}, optional
        Default: both when RotorPy (the ``quadrotor`` extra) is installed, else kinematic.
    seed : int, default=0
        Episode seed.

    Returns
    -------
    float
        Wall time, s.
    """
    from mpteleop.env.factory import make_env

    if vehicles is None:
        vehicles = ("kinematic",) + (("quadrotor",) if find_spec("rotorpy") else ())
    t0 = time.perf_counter()
    for vehicle in vehicles:
        for scenario in ("racetrack", "lemniscate"):
            for condition in ("adaptive", "adaptive-paper"):
                t1 = time.perf_counter()
                env = make_env(scenario, condition, vehicle, max_duration=1.0)
                env.reset(seed=seed)
                for k in range(10):
                    _, _, terminated, truncated, _ = env.step(np.array([0.3 * np.sin(k)]))
                    if terminated or truncated:
                        break
                env.close()
                logger.info(
                    "%s %s %s: %.1f s", vehicle, scenario, condition, time.perf_counter() - t1
                )
    return time.perf_counter() - t0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m mpteleop.warmup [--vehicle kinematic quadrotor]``."""
    parser = argparse.ArgumentParser(
        prog="python -m mpteleop.warmup",
        description="Compile mpteleop's numba kernels into numba's on-disk cache now.",
    )
    parser.add_argument(
        "--vehicle",
        nargs="+",
        choices=("kinematic", "quadrotor"),
        default=None,
        help="vehicles to warm up (default: kinematic, and quadrotor when RotorPy is installed)",
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="mpteleop: %(message)s")
    cache = getattr(importlib.import_module(ENTRY_KERNELS[0][0]), ENTRY_KERNELS[0][1])._cache
    if cold_kernels():
        logger.info("compiling the numba kernels (up to about %.0f min)", FIRST_RUN_S / 60)
    else:
        logger.info("numba's cache is warm; loading every kernel once")
    seconds = warm_up(args.vehicle)
    logger.info("done in %.0f s; numba's cache: %s (and beside it)", seconds, cache.cache_path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
