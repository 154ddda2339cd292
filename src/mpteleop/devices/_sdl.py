"""pygame-ce (SDL2) access: a lazy import, subsystem start-up and SDL's virtual joystick.

pygame is imported only when a device or the window is used, so the rest of mpteleop runs
without it. :class:`VirtualJoystick` attaches one of SDL's virtual joysticks through
``ctypes`` on the SDL2 library that pygame-ce itself loaded: its axis and button changes
arrive as ordinary joystick events (device added, axis motion, button, device removed), so
the real gamepad input path can be driven without hardware, e.g. headless with
``SDL_VIDEODRIVER=dummy`` and ``SDL_AUDIODRIVER=dummy``.
"""

from __future__ import annotations

import ctypes
import os
from types import ModuleType
from typing import Self

__all__ = ["DeviceError", "VirtualJoystick", "init_joystick", "require_pygame"]


class DeviceError(RuntimeError):
    """An input device cannot be used (missing library, bad mapping, no such device)."""


def require_pygame() -> ModuleType:
    """Import pygame-ce, or raise :class:`DeviceError` saying how to install it.

    Returns
    -------
    module
        The ``pygame`` module (pygame-ce ≥ 2.5).
    """
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise DeviceError(
            "the live window and gamepads need pygame-ce: pip install 'mpteleop[live]'"
        ) from exc
    if not getattr(pygame, "IS_CE", False):  # pragma: no cover - depends on the install
        raise DeviceError(
            "found pygame, not pygame-ce: pip uninstall pygame && pip install pygame-ce"
        )
    return pygame


def init_joystick() -> ModuleType:
    """Start pygame's display (needed for its event queue) and joystick subsystems."""
    pygame = require_pygame()
    if not pygame.display.get_init():
        pygame.display.init()
    if not pygame.joystick.get_init():
        pygame.joystick.init()
    return pygame


def _sdl_library() -> ctypes.CDLL:
    """The SDL2 shared library pygame-ce loaded (found in this process's memory map)."""
    init_joystick()
    path = None
    try:
        with open("/proc/self/maps") as maps:
            for line in maps:
                name = line.rsplit(None, 1)[-1] if line.strip() else ""
                if "libSDL2-2" in os.path.basename(name) or os.path.basename(name).startswith(
                    "libSDL2-2.0.so"
                ):
                    path = name
                    break
    except OSError:  # pragma: no cover - non-Linux
        path = None
    if path is None:
        raise DeviceError("cannot find the SDL2 library loaded by pygame-ce (Linux only)")
    lib = ctypes.CDLL(path)
    lib.SDL_JoystickAttachVirtual.restype = ctypes.c_int
    lib.SDL_JoystickAttachVirtual.argtypes = [ctypes.c_int] * 4
    lib.SDL_JoystickDetachVirtual.restype = ctypes.c_int
    lib.SDL_JoystickDetachVirtual.argtypes = [ctypes.c_int]
    lib.SDL_JoystickOpen.restype = ctypes.c_void_p
    lib.SDL_JoystickOpen.argtypes = [ctypes.c_int]
    lib.SDL_JoystickClose.restype = None
    lib.SDL_JoystickClose.argtypes = [ctypes.c_void_p]
    lib.SDL_JoystickInstanceID.restype = ctypes.c_int32
    lib.SDL_JoystickInstanceID.argtypes = [ctypes.c_void_p]
    lib.SDL_JoystickSetVirtualAxis.restype = ctypes.c_int
    lib.SDL_JoystickSetVirtualAxis.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int16]
    lib.SDL_JoystickSetVirtualButton.restype = ctypes.c_int
    lib.SDL_JoystickSetVirtualButton.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint8]
    lib.SDL_GetError.restype = ctypes.c_char_p
    return lib


class VirtualJoystick:
    """A joystick that exists only in SDL, for tests and demonstrations without hardware.

    Parameters
    ----------
    n_axes, n_buttons : int
        Number of axes (values in [−1, 1]) and buttons.

    Notes
    -----
    :meth:`plug` attaches the device (SDL posts a device-added event), :meth:`unplug`
    detaches it (device removed). Values set with :meth:`set_axis` / :meth:`set_button`
    reach pygame as joystick events at its next event pump. ``close`` is safe to call twice.
    """

    _JOYSTICK_TYPE_GAMECONTROLLER = 1

    def __init__(self, n_axes: int = 4, n_buttons: int = 8) -> None:
        if n_axes < 0 or n_buttons < 0:
            raise ValueError("n_axes and n_buttons must be >= 0")
        self.n_axes = int(n_axes)
        self.n_buttons = int(n_buttons)
        self._lib = _sdl_library()
        self._index: int | None = None
        self._handle: int | None = None
        self.instance_id: int | None = None

    @property
    def plugged(self) -> bool:
        """Whether the device is attached."""
        return self._handle is not None

    def plug(self) -> VirtualJoystick:
        """Attach the device; returns ``self``."""
        if self.plugged:
            return self
        lib = self._lib
        index = lib.SDL_JoystickAttachVirtual(
            self._JOYSTICK_TYPE_GAMECONTROLLER, self.n_axes, self.n_buttons, 0
        )
        if index < 0:
            raise DeviceError(f"SDL cannot attach a virtual joystick: {lib.SDL_GetError()}")
        handle = lib.SDL_JoystickOpen(index)
        if not handle:
            lib.SDL_JoystickDetachVirtual(index)
            raise DeviceError(f"SDL cannot open the virtual joystick: {lib.SDL_GetError()}")
        self._index, self._handle = index, handle
        self.instance_id = int(lib.SDL_JoystickInstanceID(handle))
        return self

    def unplug(self) -> None:
        """Detach the device (SDL posts a device-removed event)."""
        if not self.plugged:
            return
        lib = self._lib
        # the device index may have shifted if other devices left; find ours by instance id
        lib.SDL_JoystickClose(self._handle)
        self._handle = None
        self._detach()

    def _detach(self) -> None:
        pygame = require_pygame()
        lib = self._lib
        for index in range(pygame.joystick.get_count()):
            if pygame.joystick.Joystick(index).get_instance_id() == self.instance_id:
                lib.SDL_JoystickDetachVirtual(index)
                break
        self._index = None

    def set_axis(self, axis: int, value: float) -> None:
        """Set ``axis`` to ``value`` in [−1, 1] (SDL's int16 scale, clamped)."""
        raw = round(max(-1.0, min(1.0, float(value))) * 32767)
        self._call(self._lib.SDL_JoystickSetVirtualAxis, axis, raw, self.n_axes, "axis")

    def set_button(self, button: int, pressed: bool) -> None:
        """Press or release ``button``."""
        self._call(
            self._lib.SDL_JoystickSetVirtualButton,
            button,
            int(bool(pressed)),
            self.n_buttons,
            "button",
        )

    def _call(self, fn, which: int, value: int, count: int, kind: str) -> None:
        if not self.plugged:
            raise DeviceError("the virtual joystick is unplugged")
        if not 0 <= which < count:
            raise ValueError(f"{kind} {which} out of range: the device has {count} {kind}s")
        if fn(self._handle, which, value) != 0:
            raise DeviceError(f"SDL refused to set {kind} {which}: {self._lib.SDL_GetError()}")

    def close(self) -> None:
        """Unplug; safe to call twice."""
        self.unplug()

    def __enter__(self) -> Self:
        return self.plug()

    def __exit__(self, *exc) -> None:
        self.close()
