import os

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

pygame = pytest.importorskip("pygame", reason="needs the live extra (pygame-ce)")


@pytest.fixture
def sdl():
    """pygame with display (dummy) and joystick started; virtual pads detached after."""
    pygame.display.init()
    pygame.joystick.init()
    pygame.event.clear()
    yield pygame
    if pygame.display.get_init():
        pygame.event.clear()
