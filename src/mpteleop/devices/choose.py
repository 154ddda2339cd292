"""Choosing the input device: a gamepad if one is plugged in, else the keyboard."""

from __future__ import annotations

from mpteleop.devices._sdl import init_joystick
from mpteleop.devices.gamepad import GamepadOperator
from mpteleop.devices.keyboard import KeyboardOperator
from mpteleop.devices.mapping import JoyMapping, MappingError

__all__ = ["list_gamepads", "open_device"]


def list_gamepads() -> list[dict]:
    """The joysticks SDL sees now: ``index``, ``name``, ``axes``, ``buttons``, ``guid``."""
    pg = init_joystick()
    out = []
    for i in range(pg.joystick.get_count()):
        joy = pg.joystick.Joystick(i)
        out.append(
            {
                "index": i,
                "name": joy.get_name(),
                "axes": joy.get_numaxes(),
                "buttons": joy.get_numbuttons(),
                "guid": joy.get_guid(),
            }
        )
    return out


def open_device(
    actions: tuple[str, ...], device: str = "auto", mapping: JoyMapping | None = None
) -> tuple[GamepadOperator | KeyboardOperator, str]:
    """Open the input device.

    Parameters
    ----------
    actions : tuple of str
        Action dimension names in library order.
    device : {"auto", "gamepad", "keyboard"}, default="auto"
        ``auto``: a gamepad when one is plugged in (hot-plug then works), the keyboard
        otherwise; ``gamepad``: the gamepad even if none is plugged in yet (the vehicle stays
        stopped until one is); ``keyboard``: the keyboard.
    mapping : JoyMapping, optional
        Gamepad mapping.

    Returns
    -------
    operator, message
        The device and one line saying what was chosen and why.

    Raises
    ------
    MappingError
        If a gamepad is plugged in but lacks an axis or button the mapping uses (the
        message names the axis and the device's axis count).
    """
    if device not in ("auto", "gamepad", "keyboard"):
        raise ValueError(f"unknown device {device!r}; valid: auto, gamepad, keyboard")
    pg = init_joystick()
    if device == "keyboard":
        return KeyboardOperator(actions), "keyboard (arrow keys steer)"
    if device == "auto" and pg.joystick.get_count() == 0:
        return KeyboardOperator(actions), (
            "no gamepad found: using the keyboard (arrow keys steer); "
            "pass --device gamepad to wait for one"
        )
    pad = GamepadOperator(actions, mapping)
    if not pad.connected and pg.joystick.get_count() > 0 and pad.mapping_error:
        raise MappingError(pad.mapping_error)  # a gamepad is there but the mapping does not fit
    return pad, f"gamepad: {pad.status.message}"
