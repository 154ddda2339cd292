import os

import pytest

from _numerical_stack import numerical_stack

os.environ.setdefault("MPLBACKEND", "Agg")

# The live window and gamepad tests run headless: SDL's dummy video and audio drivers.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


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
