"""Input devices behind the operator interface: gamepads through SDL and the keyboard.

:class:`GamepadOperator` and :class:`KeyboardOperator` implement
:class:`mpteleop.operators.Operator` (``reset(*, seed)``, ``act(t, state)``), so a person
drives the same teleoperation loop as a simulated operator. A :class:`JoyMapping` (TOML,
ROS ``teleop_twist_joy`` style) says which axis drives which action dimension.
:func:`open_device` picks a gamepad when one is plugged in and falls back to the keyboard.
These need pygame-ce (``pip install 'mpteleop[live]'``); it is imported when used.
"""

from mpteleop.devices._sdl import DeviceError, VirtualJoystick, require_pygame
from mpteleop.devices.choose import list_gamepads, open_device
from mpteleop.devices.gamepad import DeviceStatus, GamepadOperator
from mpteleop.devices.keyboard import DEFAULT_KEYMAP, KeyboardOperator
from mpteleop.devices.mapping import (
    AxisMap,
    JoyMapping,
    MappingError,
    default_mapping,
    load_mapping,
)

__all__ = [
    "DEFAULT_KEYMAP",
    "AxisMap",
    "DeviceError",
    "DeviceStatus",
    "GamepadOperator",
    "JoyMapping",
    "KeyboardOperator",
    "MappingError",
    "VirtualJoystick",
    "default_mapping",
    "list_gamepads",
    "load_mapping",
    "open_device",
    "require_pygame",
]
