"""Operator input → stick reading of the library: Joy axes and buttons, or a Twist.

Pure Python and NumPy (no ROS import); the node passes message fields in. A joystick
axis is scaled to a physical command (m/s, rad/s) as ``teleop_twist_joy`` does, and the
command is expressed in the library's stick units (``-1 ↔`` the grid's low end,
``+1 ↔`` its high end), which the teleoperation loop then clamps to [-1, 1].

Bad input has a documented behaviour: an axis index beyond the Joy message's axes, or a
non-finite axis value, makes the reading *invalid* (all NaN): the loop does not count it
as input, it does not refresh the stale-input timer, and :attr:`InputSample.problem`
says why (the node puts it in its diagnostics).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mpteleop.actions import CHANNELS
from mpteleop.primitives.library import ForwardArcLibrary
from mpteleop.ros2.params import JoyMapping


@dataclass(frozen=True)
class InputSample:
    """One operator input, mapped.

    Attributes
    ----------
    command : ndarray of shape (3,)
        Physical command ``(v_x, omega, v_z)`` (m/s, rad/s, m/s); NaN when invalid.
    enabled : bool
        Whether motion is enabled (enable or turbo button held, or not required).
    turbo : bool
        Whether the turbo scales were used.
    problem : str
        Empty, or why the reading is invalid.
    """

    command: np.ndarray
    enabled: bool
    turbo: bool
    problem: str = ""

    @property
    def valid(self) -> bool:
        """Whether the sample is an input (no problem)."""
        return not self.problem


def _pressed(buttons: Sequence[int], index: int) -> bool:
    return 0 <= index < len(buttons) and bool(buttons[index])


def map_joy(axes: Sequence[float], buttons: Sequence[int], mapping: JoyMapping) -> InputSample:
    """Map a Joy message's ``axes`` (A,) and ``buttons`` (B,) to a physical command.

    Parameters
    ----------
    axes : sequence of float
        Joy axes, each in [-1, 1] by the Joy convention.
    buttons : sequence of int
        Joy buttons (1 pressed, 0 released).
    mapping : JoyMapping

    Returns
    -------
    InputSample
        A missing button counts as released; a missing mapped axis or a non-finite axis
        value makes the sample invalid.
    """
    turbo = _pressed(buttons, mapping.enable_turbo_button)
    enabled = (
        (not mapping.require_enable_button) or turbo or _pressed(buttons, mapping.enable_button)
    )
    scales = mapping.turbo_scales if turbo else mapping.scales
    command = np.zeros(3)
    for c, name in enumerate(CHANNELS):
        axis = mapping.axes[name]
        if axis < 0:
            continue
        if axis >= len(axes):
            problem = f"axis {axis} ({name}) missing: the Joy message has {len(axes)} axes"
            return InputSample(np.full(3, np.nan), enabled, turbo, problem)
        value = float(axes[axis])
        if not math.isfinite(value):
            problem = f"axis {axis} ({name}) is not finite: {value}"
            return InputSample(np.full(3, np.nan), enabled, turbo, problem)
        command[c] = value * scales[name]
    if mapping.inverted_reverse and command[0] < 0:
        command[1] = -command[1]
    return InputSample(command, enabled, turbo)


def map_twist(linear_x: float, angular_z: float, linear_z: float) -> InputSample:
    """A velocity command from another source (``geometry_msgs/Twist``) as an input.

    Always enabled (the source has its own enable logic); invalid if any value is not
    finite.
    """
    command = np.array([linear_x, angular_z, linear_z], dtype=float)
    if not np.all(np.isfinite(command)):
        return InputSample(np.full(3, np.nan), True, False, f"Twist not finite: {command}")
    return InputSample(command, True, False)


def to_stick(command: np.ndarray, library: ForwardArcLibrary) -> np.ndarray:
    """Physical command (3,) → stick reading (q,) over the library's channels.

    Channels the library does not vary are ignored (e.g. ``v_x`` when it is fixed).
    Values beyond a grid map beyond [-1, 1] (the loop clamps and counts them).
    """
    command = np.asarray(command, dtype=float).reshape(3)
    return np.array(
        [g.normalize(command[CHANNELS.index(g.name)]) for g in library.space.grids], dtype=float
    )
