"""The numerical stack a recorded float result depends on (tests only)."""


def numerical_stack() -> dict:
    """NumPy, SciPy and numba versions, the machine and the CPU features NumPy dispatches on.

    Recorded float results are reproduced to the bit on the stack they were recorded on;
    on another, SIMD kernels may sum in another order and the last bits differ.
    """
    import platform

    import numba
    import numpy as np
    import scipy

    try:
        from numpy._core._multiarray_umath import __cpu_features__ as feats
    except ImportError:  # pragma: no cover - older NumPy
        feats = {}
    return {
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "machine": platform.machine(),
        "cpu_features": sorted(k for k, v in feats.items() if v),
    }
