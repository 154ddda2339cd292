"""Timing of the benchmarks: repeated calls after a warm-up."""

from __future__ import annotations

import time

import numpy as np


def timeit(fn, repeat: int, warmup: int = 3) -> np.ndarray:
    for _ in range(warmup):
        fn()
    out = np.empty(repeat)
    for i in range(repeat):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out
