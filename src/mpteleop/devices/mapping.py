"""Gamepad mappings: which device axis drives which action dimension, and how.

A mapping follows the style of ROS ``teleop_twist_joy``: per action dimension an axis
index, a scale, an inversion flag and a dead zone, plus an optional *enable button* (a
dead-man switch: while it is released the device gives no reading, and the teleoperation
loop commands the stop primitive once its stale timeout passes). Mappings are data, kept
in TOML files::

    # mpteleop gamepad mapping
    enable_button = 4          # optional; omit for "always enabled"

    [axes.omega]               # an action dimension of the library (omega, v_x, v_z, psi)
    axis = 0                   # device axis index, from 0
    scale = 1.0                # stick units per unit of axis deflection (after the dead zone)
    invert = true              # SDL: stick right = +1; omega > 0 turns left
    deadzone = 0.08            # |axis| below this reads 0; the rest is rescaled to [0, 1]

Reading an axis value x ∈ [−1, 1]: ``d = 0`` if ``|x| < deadzone`` else
``sign(x) (|x| − deadzone) / (1 − deadzone)`` (continuous at the edge of the dead zone),
then ``s = scale · d`` (negated if ``invert``), clamped to [−1, 1].
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from mpteleop.validators import parse_structured

__all__ = ["AxisMap", "JoyMapping", "MappingError", "default_mapping", "load_mapping"]


class MappingError(ValueError):
    """A mapping file or table is invalid, or does not fit the device or the library."""


_AXIS_KEYS = ("axis", "scale", "invert", "deadzone")
_TOP_KEYS = ("enable_button", "axes")


@dataclass(frozen=True)
class AxisMap:
    """How one device axis drives one action dimension.

    Parameters
    ----------
    axis : int
        Device axis index, ``>= 0``.
    scale : float, default=1.0
        Stick units per unit of deflection, finite and non-zero.
    invert : bool, default=False
        Negate the value.
    deadzone : float, default=0.05
        Dead zone in axis units, in [0, 1).
    """

    axis: int
    scale: float = 1.0
    invert: bool = False
    deadzone: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.axis, int) or isinstance(self.axis, bool) or self.axis < 0:
            raise MappingError(f"axis must be an integer >= 0, got {self.axis!r}")
        if isinstance(self.scale, bool) or not isinstance(self.scale, (int, float)):
            raise MappingError(f"scale must be a number, got {self.scale!r}")
        if not math.isfinite(self.scale) or self.scale == 0:
            raise MappingError(f"scale must be finite and non-zero, got {self.scale}")
        if not isinstance(self.invert, bool):
            raise MappingError(f"invert must be true or false, got {self.invert!r}")
        if isinstance(self.deadzone, bool) or not isinstance(self.deadzone, (int, float)):
            raise MappingError(f"deadzone must be a number, got {self.deadzone!r}")
        if not 0.0 <= self.deadzone < 1.0:
            raise MappingError(f"deadzone must be in [0, 1), got {self.deadzone}")

    def apply(self, value: float) -> float:
        """Stick value (stick units, in [−1, 1]) of an axis deflection ``value``."""
        x = max(-1.0, min(1.0, float(value)))
        mag = abs(x)
        d = (
            0.0
            if mag < self.deadzone
            else math.copysign((mag - self.deadzone) / (1.0 - self.deadzone), x)
        )
        s = -self.scale * d if self.invert else self.scale * d
        return max(-1.0, min(1.0, s))


@dataclass(frozen=True)
class JoyMapping:
    """Axes per action dimension and an optional enable button.

    Parameters
    ----------
    axes : mapping of str to AxisMap
        Action dimension name (a library grid name) → axis.
    enable_button : int or None, default=None
        Button that must be held for the device to give readings (None: always enabled).
    """

    axes: Mapping[str, AxisMap]
    enable_button: int | None = None
    _order: tuple[str, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.axes:
            raise MappingError("a mapping needs at least one entry under [axes]")
        for name, ax in self.axes.items():
            if not isinstance(ax, AxisMap):
                raise MappingError(f"axes.{name}: expected an AxisMap, got {type(ax).__name__}")
        eb = self.enable_button
        if eb is not None and (not isinstance(eb, int) or isinstance(eb, bool) or eb < 0):
            raise MappingError(f"enable_button must be an integer >= 0, got {eb!r}")
        object.__setattr__(self, "axes", dict(self.axes))
        object.__setattr__(self, "_order", tuple(self.axes))

    def for_actions(self, names: tuple[str, ...]) -> JoyMapping:
        """The mapping restricted to the action dimensions ``names``, in that order.

        Raises
        ------
        MappingError
            If a dimension has no axis in the mapping.
        """
        missing = [n for n in names if n not in self.axes]
        if missing:
            raise MappingError(
                f"the mapping has no axis for action dimension(s) {', '.join(missing)} "
                f"(it maps {', '.join(self._order)})"
            )
        return JoyMapping({n: self.axes[n] for n in names}, self.enable_button)

    def check_device(self, name: str, n_axes: int, n_buttons: int) -> None:
        """Raise :class:`MappingError` if the device lacks an axis or button the mapping uses."""
        for action, ax in self.axes.items():
            if ax.axis >= n_axes:
                raise MappingError(
                    f"mapping axis {ax.axis} (for {action}) does not exist: device {name!r} "
                    f"has {n_axes} axes (0..{n_axes - 1})"
                    if n_axes
                    else f"mapping axis {ax.axis} (for {action}) does not exist: device "
                    f"{name!r} has no axes"
                )
        if self.enable_button is not None and self.enable_button >= n_buttons:
            raise MappingError(
                f"mapping enable_button {self.enable_button} does not exist: device {name!r} "
                f"has {n_buttons} buttons"
            )

    def reading(self, axes: np.ndarray, buttons: np.ndarray) -> np.ndarray | None:
        """Stick reading (q,) from raw axis (A,) and button (B,) values; None if not enabled."""
        if self.enable_button is not None and not buttons[self.enable_button]:
            return None
        return np.array([self.axes[n].apply(axes[self.axes[n].axis]) for n in self._order])

    @classmethod
    def from_dict(cls, data: Mapping, source: str = "mapping") -> JoyMapping:
        """Build from a parsed TOML table; errors name ``source`` and the offending key."""
        if not isinstance(data, Mapping):
            raise MappingError(f"{source}: expected a table, got {type(data).__name__}")
        unknown = [k for k in data if k not in _TOP_KEYS]
        if unknown:
            raise MappingError(
                f"{source}: unknown key(s) {', '.join(unknown)}; valid: {', '.join(_TOP_KEYS)}"
            )
        table = data.get("axes")
        if not isinstance(table, Mapping) or not table:
            raise MappingError(f"{source}: needs an [axes.NAME] table per action dimension")
        axes = {}
        for name, entry in table.items():
            where = f"{source}: axes.{name}"
            if not isinstance(entry, Mapping):
                raise MappingError(f"{where}: expected a table with axis, scale, invert, deadzone")
            bad = [k for k in entry if k not in _AXIS_KEYS]
            if bad:
                raise MappingError(
                    f"{where}: unknown key(s) {', '.join(bad)}; valid: {', '.join(_AXIS_KEYS)}"
                )
            if "axis" not in entry:
                raise MappingError(f"{where}: missing 'axis'")
            try:
                axes[name] = AxisMap(**entry)
            except MappingError as exc:
                raise MappingError(f"{where}: {exc}") from None
        try:
            return cls(axes, data.get("enable_button"))
        except MappingError as exc:
            raise MappingError(f"{source}: {exc}") from None


def load_mapping(path: str | os.PathLike) -> JoyMapping:
    """Read a TOML mapping file.

    Raises
    ------
    MappingError
        If the file is missing, is not TOML, or its content is invalid (the message names
        the file and the key).
    """
    try:
        with open(path, "rb") as fh:
            text = fh.read().decode("utf-8")
        data = parse_structured(text, "toml")
    except FileNotFoundError:
        raise MappingError(f"{path}: no such mapping file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MappingError(f"{path}: cannot read: {exc}") from None
    except ValueError as exc:  # TOMLDecodeError, or nested too deeply
        raise MappingError(f"{path}: not valid TOML: {exc}") from None
    return JoyMapping.from_dict(data, source=str(path))


def default_mapping() -> JoyMapping:
    """The built-in mapping (SDL game-controller axis order), no enable button.

    Left stick: x → ω (right turns right), y → v_z (up climbs); right stick: y → v_x,
    x → gait heading ψ.
    """
    return JoyMapping(
        {
            "omega": AxisMap(0, 1.0, True, 0.08),
            "v_z": AxisMap(1, 1.0, True, 0.08),
            "v_x": AxisMap(3, 1.0, True, 0.08),
            "psi": AxisMap(2, 1.0, True, 0.08),
        }
    )
