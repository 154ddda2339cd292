import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

# The live window and gamepad tests run headless: SDL's dummy video and audio drivers.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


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


@pytest.fixture(scope="session")
def stack() -> dict:
    """The :func:`numerical_stack` of this run."""
    return numerical_stack()


@pytest.fixture
def sdl():
    """pygame (pygame-ce, the ``live`` extra) with its display (dummy) and joystick started."""
    pygame = pytest.importorskip("pygame", reason="needs the live extra (pygame-ce)")
    pygame.display.init()
    pygame.joystick.init()
    pygame.event.clear()
    yield pygame
    if pygame.display.get_init():
        pygame.event.clear()
