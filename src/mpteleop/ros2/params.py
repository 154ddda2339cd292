"""Parameters of the assistance node: a declarative table and the configs built from it.

Pure Python (no ROS import): :data:`NODE_PARAMETERS` lists every ROS parameter the node
declares (name, default, description, range or choices), and :func:`build_config` turns a
``{name: value}`` mapping (what the node read from ROS, e.g. from a YAML file given with
``--ros-args --params-file``) into validated frozen configs. The joystick parameters
follow ``teleop_twist_joy``'s names (``enable_button``, ``axis_linear.x``,
``scale_angular_turbo.yaw``, …); the defaults are this node's own (sized to the Table 4
grids of the library).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from mpteleop.actions import CHANNELS
from mpteleop.assist.safe import MAX_PRUNED_PRIMITIVES
from mpteleop.conditions import condition_names, get_condition
from mpteleop.intent import IntentConfig
from mpteleop.settings import Leaf, leaves
from mpteleop.world.grid import MAX_CELLS

INPUT_SOURCES = ("joy", "twist")
LOWPASS_RATES = ("input", "tick")


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter.

    Parameters
    ----------
    name : str
        Dotted ROS parameter name.
    default : bool, int, float, str or list of str
        Default value; its Python type is the parameter's ROS type.
    description : str
        What the parameter does, with its unit.
    low, high : float or None
        Inclusive range for numbers (None: unbounded on that side).
    choices : tuple of str, optional
        Allowed values of a string parameter (or of each item of a string array).
    none : int or float, optional
        The value that stands for None in the configuration (ROS has no None).
    constraint : str, optional
        The exact constraint in words where the inclusive range says less (an open bound:
        ``"> 0"``); checked when the config is built.
    read_only : str, optional
        Why the parameter cannot change while the node runs ("" : it can; see
        :data:`READ_ONLY`).
    """

    name: str
    default: bool | int | float | str | list
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    none: int | float | None = None
    constraint: str = ""
    read_only: str = ""

    def check(self, value) -> None:
        """Raise ValueError if ``value`` breaks the type, range or choices."""
        kind = type(self.default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is list and self.default and isinstance(self.default[0], float):
            ok = isinstance(value, (list, tuple)) and len(value) > 0
            ok = ok and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in value
            )
            if not ok:
                raise ValueError(
                    f"parameter {self.name!r} must be a non-empty list of finite numbers, "
                    f"got {value!r}"
                )
            for v in value:
                if (self.low is not None and v < self.low) or (
                    self.high is not None and v > self.high
                ):
                    raise ValueError(
                        f"parameter {self.name!r}: every value must be in "
                        f"[{self.low}, {self.high}], got {v}"
                    )
            return
        if kind is list:
            if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
                raise ValueError(
                    f"parameter {self.name!r} must be a list of strings, got {value!r}"
                )
            items = value
        elif type(value) is not kind:
            raise ValueError(
                f"parameter {self.name!r} must be of type {kind.__name__}, got {value!r}"
            )
        else:
            items = [value]
        if kind in (int, float):
            if kind is float and not math.isfinite(value):
                raise ValueError(f"parameter {self.name!r} must be finite, got {value}")
            if (self.low is not None and value < self.low) or (
                self.high is not None and value > self.high
            ):
                raise ValueError(
                    f"parameter {self.name!r} must be in [{self.low}, {self.high}], got {value}"
                )
        if self.choices:
            bad = [v for v in items if v not in self.choices]
            if bad:
                raise ValueError(
                    f"parameter {self.name!r}: {bad} not among the choices {self.choices}"
                )


def _none_code(leaf: Leaf) -> int | float:
    """The ROS value that stands for None (ROS has no None): 0, else just below the range."""
    if not leaf.allows(0):
        return 0 if leaf.kind is int else 0.0
    assert leaf.meta.low is not None, leaf.name  # an optional field allowing 0 needs a range
    return leaf.kind(leaf.meta.low - 1)


def _intent_spec(leaf: Leaf) -> ParamSpec:
    """``intent.<dotted name>`` of one :class:`IntentConfig` leaf, from its declaration."""
    m = leaf.meta
    text = m.doc + (f", {m.unit}" if m.unit else "")
    default = leaf.default
    low, high = m.low, m.high
    none = None
    if leaf.optional:
        none = _none_code(leaf)
        text += f"; {none:g}: {m.none}"
        low = none if low is None else min(low, none)
        high = None if high is None else max(high, none)
        default = none if default is None else default
    if leaf.sequence:
        default = list(default)
    elif leaf.kind is float:
        default = float(default)
    constraint = "" if m.choices else leaf.range_text()
    if constraint and none is not None:
        constraint += f", or {none:g}"
    return ParamSpec(
        f"intent.{leaf.name}", default, text, low, high, m.choices or (), none, constraint
    )


#: Every parameter the node declares, in the order of the documentation's table.
NODE_PARAMETERS: tuple[ParamSpec, ...] = (
    # --- joystick (teleop_twist_joy names) ---
    ParamSpec("require_enable_button", True, "move only while the enable button is held"),
    ParamSpec("enable_button", 0, "Joy button index enabling regular-speed motion", 0, 127),
    ParamSpec(
        "enable_turbo_button", -1, "Joy button index enabling turbo scales (-1: none)", -1, 127
    ),
    ParamSpec("axis_linear.x", 1, "Joy axis of forward speed v_x (-1: none, 0 m/s)", -1, 127),
    ParamSpec("axis_linear.z", -1, "Joy axis of vertical speed v_z (-1: none, 0 m/s)", -1, 127),
    ParamSpec("axis_angular.yaw", 0, "Joy axis of yaw rate omega (-1: none, 0 rad/s)", -1, 127),
    ParamSpec("scale_linear.x", 0.25, "m/s of v_x at full deflection", -100.0, 100.0),
    ParamSpec("scale_linear.z", 0.25, "m/s of v_z at full deflection", -100.0, 100.0),
    ParamSpec("scale_angular.yaw", 1.5, "rad/s of omega at full deflection", -100.0, 100.0),
    ParamSpec("scale_linear_turbo.x", 0.5, "m/s of v_x at full deflection, turbo", -100.0, 100.0),
    ParamSpec("scale_linear_turbo.z", 0.5, "m/s of v_z at full deflection, turbo", -100.0, 100.0),
    ParamSpec(
        "scale_angular_turbo.yaw", 3.0, "rad/s of omega at full deflection, turbo", -100.0, 100.0
    ),
    ParamSpec("inverted_reverse", False, "invert the yaw axis while driving backwards"),
    ParamSpec("publish_stamped_twist", False, "publish TwistStamped instead of Twist"),
    ParamSpec("frame", "base_link", "frame_id of TwistStamped commands"),
    # --- node ---
    ParamSpec(
        "input_source",
        "joy",
        "operator input: joy (sensor_msgs/Joy on joy) or twist (geometry_msgs/Twist on "
        "cmd_vel_in, e.g. from teleop_twist_joy or a keyboard)",
        choices=INPUT_SOURCES,
    ),
    ParamSpec("control_rate_hz", 50.0, "rate of cmd_vel commands, Hz", 1.0, 1000.0),
    ParamSpec("input_rate_hz", 10.0, "rate of input ticks (assistance decisions), Hz", 1.0, 200.0),
    ParamSpec(
        "joy_timeout_s",
        0.5,
        "s without a valid input before a zero command is sent (stale input)",
        0.01,
        60.0,
    ),
    ParamSpec(
        "change_threshold", 0.01, "stick change (stick units) that counts as a new input", 0.0, 2.0
    ),
    ParamSpec(
        "odom_timeout_s",
        0.5,
        "s after which odometry is too old to use; dead reckoning then",
        0.01,
        60.0,
    ),
    ParamSpec("world_frame", "odom", "frame_id of the primitive path and markers"),
    ParamSpec(
        "viz_rate_hz", 5.0, "rate of primitive path and marker messages, Hz (0: off)", 0.0, 100.0
    ),
    ParamSpec("max_markers", 101, "most primitives drawn in the available set", 1, 100_000),
    ParamSpec("diagnostics_period_s", 1.0, "s between diagnostics messages", 0.05, 60.0),
    # --- assistance ---
    ParamSpec(
        "condition",
        "adaptive",
        "condition: "
        + ", ".join(condition_names("product"))
        + " (the last two need a `world.*_topic`)",
        choices=condition_names("product"),
    ),
    ParamSpec("seed", 0, "seed of the adaptive policy's draws", 0, 2**31 - 1),
    ParamSpec(
        "keep_belief",
        True,
        "keep the adaptive policy's learnt intent from one engagement to the next (false: "
        "each engagement starts afresh); ~/reset_belief starts it afresh at once",
    ),
    ParamSpec("lowpass.alpha", 0.5, "weight of the newest input in the low-pass filter", 1e-6, 1.0),
    ParamSpec(
        "lowpass.rate",
        "input",
        "low-pass update: per input event or per input tick",
        choices=LOWPASS_RATES,
    ),
    # --- library ---
    ParamSpec(
        "library.channels",
        ["v_x", "omega"],
        "command channels the stick chooses (v_x m/s, omega rad/s, v_z m/s); with v_z the "
        "library is an air (quadrotor) one",
        choices=CHANNELS,
    ),
    ParamSpec("library.n", 101, "grid values per channel (Table 4: 101)", 2, 1001),
    ParamSpec("library.v_x", 0.5, "forward speed when v_x is not a channel, m/s", -5.0, 5.0),
    ParamSpec("library.duration_s", 1.0, "primitive length T, s", 0.05, 60.0),
    ParamSpec("library.transition_time_s", 0.3, "blend time of a switch, s", 0.01, 10.0),
    # --- world (obstacles) ---
    ParamSpec(
        "world.map_topic",
        "",
        "nav_msgs/OccupancyGrid topic of the obstacles, in world_frame (e.g. "
        "local_costmap/costmap); empty: no map",
    ),
    ParamSpec(
        "world.scan_topic",
        "",
        "sensor_msgs/LaserScan topic, in world_frame or the robot's base frame (e.g. scan); "
        "empty: no scan",
    ),
    ParamSpec("world.footprint_radius", 0.2, "radius of a disc containing the robot, m", 0.0, 10.0),
    ParamSpec("world.margin", 0.05, "distance kept beyond the footprint, m", 0.0, 10.0),
    ParamSpec("world.latency", 0.1, "time from sensing to the command taking effect, s", 0.0, 10.0),
    ParamSpec(
        "world.max_age", 0.5, "age beyond which a scan is stale (nothing is safe), s", 0.01, 60.0
    ),
    ParamSpec(
        "world.map_max_age",
        0.0,
        "age beyond which a map is stale, s; 0: a static map (map_server's), never stale "
        "(a map stamped 0 is always static)",
        0.0,
        3600.0,
    ),
    ParamSpec(
        "world.unknown_is_occupied",
        True,
        "unknown cells (map value -1, outside the map, what a scan did not see) are blocked",
    ),
    ParamSpec(
        "world.occupied_threshold", 65, "cell values at or above it are blocked, percent", 1, 100
    ),
    ParamSpec("world.scan_resolution", 0.05, "cell size of a scan's local grid, m", 0.005, 1.0),
    ParamSpec("world.scan_half_width", 4.0, "half the side of a scan's local grid, m", 0.1, 100.0),
    *(_intent_spec(leaf) for leaf in leaves(IntentConfig)),
)

#: Why a parameter is read-only at runtime, by name or ``prefix.`` (every other parameter
#: can be changed with ``ros2 param set`` and is validated as at start).
READ_ONLY: dict[str, str] = {
    "publish_stamped_twist": "the cmd_vel publisher's message type is fixed at start",
    "input_source": "the input subscription is made at start",
    "control_rate_hz": "the control timer is made at start",
    "input_rate_hz": "the loop's input period is fixed at start",
    "odom_timeout_s": "the odometry vehicle reads it at start",
    "world_frame": "the episodes and layers are in this frame from the start",
    "viz_rate_hz": "the visualisation schedule is fixed at start",
    "library.": "the primitive library is built at start",
    "world.": "the map and scan subscriptions and layers are made at start",
}
#: Runtime changes of these rebuild the policy (one zero command if the robot was moving;
#: the next engagement starts with a fresh belief).
REBUILDS = ("condition", "lowpass.", "intent.")


def read_only_reason(name: str) -> str:
    """Why ``name`` cannot change at runtime ("" : it can)."""
    for key, reason in READ_ONLY.items():
        if name == key or (key.endswith(".") and name.startswith(key)):
            return reason
    return ""


def rebuilds(name: str) -> bool:
    """Whether a runtime change of ``name`` rebuilds the policy."""
    return any(name == k or (k.endswith(".") and name.startswith(k)) for k in REBUILDS)


NODE_PARAMETERS = tuple(
    dataclasses.replace(spec, read_only=read_only_reason(spec.name)) for spec in NODE_PARAMETERS
)
SPECS: dict[str, ParamSpec] = {s.name: s for s in NODE_PARAMETERS}


#: Former names of parameters, suggested under their current name.
RENAMED = {"policy": "condition"}


def unknown_names(names, known) -> str:
    """One line naming unknown ``names`` with the closest ``known`` ones ("" : none)."""
    known = sorted(set(known))
    bad = sorted(set(names) - set(known))
    if not bad:
        return ""
    words = known + [a for a, target in RENAMED.items() if target in known]
    parts = []
    for name in bad[:3]:
        matches = difflib.get_close_matches(name, words, n=3, cutoff=0.6)
        close = list(dict.fromkeys(RENAMED.get(m, m) for m in matches))
        hint = f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""
        parts.append(f"{name!r}{hint}")
    more = f" and {len(bad) - 3} more" if len(bad) > 3 else ""
    return (
        f"unknown parameter{'s' if len(bad) > 1 else ''} {', '.join(parts)}{more}; "
        "'mpteleop ros2 --print-params' lists them all"
    )


@dataclass(frozen=True)
class JoyMapping:
    """Joystick axes and buttons → physical command channels (teleop_twist_joy style).

    Parameters
    ----------
    require_enable_button : bool
        Move only while ``enable_button`` (or the turbo button) is held.
    enable_button, enable_turbo_button : int
        Button indices (turbo −1: none).
    axes : dict of str to int
        Joy axis index per channel ``v_x``, ``v_z``, ``omega`` (−1: channel held at 0).
    scales, turbo_scales : dict of str to float
        Physical value per unit deflection (m/s or rad/s) per channel.
    inverted_reverse : bool
        Negate ``omega`` while ``v_x < 0`` (steer like a car backing up).
    """

    require_enable_button: bool = True
    enable_button: int = 0
    enable_turbo_button: int = -1
    axes: Mapping[str, int] = None  # type: ignore[assignment]
    scales: Mapping[str, float] = None  # type: ignore[assignment]
    turbo_scales: Mapping[str, float] = None  # type: ignore[assignment]
    inverted_reverse: bool = False

    def __post_init__(self) -> None:
        defaults = {
            "axes": {"v_x": 1, "omega": 0, "v_z": -1},
            "scales": {"v_x": 0.25, "omega": 1.5, "v_z": 0.25},
            "turbo_scales": {"v_x": 0.5, "omega": 3.0, "v_z": 0.5},
        }
        for name, default in defaults.items():
            value = dict(default if getattr(self, name) is None else getattr(self, name))
            if set(value) != set(CHANNELS):
                raise ValueError(f"{name} must give every channel {CHANNELS}, got {sorted(value)}")
            object.__setattr__(self, name, MappingProxyType(value))
        if self.enable_button < 0 or self.enable_turbo_button < -1:
            raise ValueError("enable_button must be >= 0 and enable_turbo_button >= -1")
        if any(a < -1 for a in self.axes.values()):
            raise ValueError(f"axis indices must be >= -1, got {self.axes}")
        for name in ("scales", "turbo_scales"):
            if not all(math.isfinite(v) for v in getattr(self, name).values()):
                raise ValueError(f"{name} must be finite")


@dataclass(frozen=True)
class NodeConfig:
    """Everything the node reads from its parameters, validated.

    Attributes
    ----------
    joy : JoyMapping
    values : dict
        Every parameter of :data:`NODE_PARAMETERS` by name (defaults filled in).
    intent : IntentConfig
        The adaptive policy's configuration.
    """

    joy: JoyMapping
    values: Mapping[str, object]
    intent: IntentConfig

    def __getitem__(self, name: str):
        return self.values[name]

    @property
    def channels(self) -> tuple[str, ...]:
        """The library's command channels, in stick-axis order."""
        return tuple(self.values["library.channels"])


def _intent_values(full: Mapping[str, object]) -> dict[str, object]:
    """The ``intent.*`` values by dotted field name, the None stand-ins as None."""
    leaf_of = {leaf.name: leaf for leaf in leaves(IntentConfig)}
    out = {}
    for name, value in full.items():
        if name.startswith("intent."):
            spec, key = SPECS[name], name.removeprefix("intent.")
            if spec.none is not None and value == spec.none:
                value = None
            out[key] = leaf_of[key].check(value, owner="intent.")
    return out


def _nest(flat: Mapping[str, object]) -> dict[str, object]:
    """``{"a.b": 1}`` → ``{"a": {"b": 1}}``."""
    out: dict[str, object] = {}
    for name, value in flat.items():
        *heads, last = name.split(".")
        node = out
        for h in heads:
            node = node.setdefault(h, {})  # type: ignore[assignment]
        node[last] = value  # type: ignore[index]
    return out


def _check_world(full: Mapping[str, Any]) -> None:
    """Raise ValueError for world parameters that cannot work together."""
    if get_condition(str(full["condition"])).needs_world and not (
        full["world.map_topic"] or full["world.scan_topic"]
    ):
        raise ValueError(
            f"condition {full['condition']!r} prunes against obstacles: set world.map_topic "
            "and/or world.scan_topic"
        )
    # pruned by its (v_x, ω) pairs: v_z moves only z and is checked against altitude alone
    planar = [c for c in full["library.channels"] if c != "v_z"]
    size = full["library.n"] ** len(planar)
    if (full["world.map_topic"] or full["world.scan_topic"]) and size > MAX_PRUNED_PRIMITIVES:
        raise ValueError(
            f"with obstacles every (v_x, omega) pair of the library is checked at every "
            f"input tick: library.n {full['library.n']} over {', '.join(planar)} gives "
            f"{size} pairs, more than {MAX_PRUNED_PRIMITIVES}"
        )
    side = 2 * math.ceil(full["world.scan_half_width"] / full["world.scan_resolution"] - 1e-9)
    if full["world.scan_topic"] and side * side > MAX_CELLS:
        raise ValueError(
            f"world.scan_half_width / world.scan_resolution make a {side} x {side} local grid, "
            f"more than the {MAX_CELLS:,} cells accepted"
        )


def build_config(values: Mapping[str, object] | None = None) -> NodeConfig:
    """Validate parameter values (missing ones take their defaults) into a NodeConfig.

    Raises
    ------
    ValueError
        Unknown name, wrong type, out-of-range value, or inconsistent combination
        (e.g. duplicate channels, a period longer than the input timeout).
    """
    values = dict(values or {})
    unknown = sorted(set(values) - set(SPECS))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}")
    full = {}
    for spec in NODE_PARAMETERS:
        value = values.get(spec.name, spec.default)
        spec.check(value)
        if isinstance(spec.default, float):
            value = float(value)
        full[spec.name] = list(value) if isinstance(spec.default, list) else value
    channels = full["library.channels"]
    if not channels or len(set(channels)) != len(channels):
        raise ValueError(f"library.channels must be distinct and non-empty, got {channels}")
    if full["control_rate_hz"] < full["input_rate_hz"]:
        raise ValueError("control_rate_hz must be >= input_rate_hz")
    if full["joy_timeout_s"] <= 1.0 / full["input_rate_hz"]:
        raise ValueError("joy_timeout_s must exceed one input period (1 / input_rate_hz)")
    _check_world(full)
    joy = JoyMapping(
        require_enable_button=full["require_enable_button"],
        enable_button=full["enable_button"],
        enable_turbo_button=full["enable_turbo_button"],
        axes={
            "v_x": full["axis_linear.x"],
            "v_z": full["axis_linear.z"],
            "omega": full["axis_angular.yaw"],
        },
        scales={
            "v_x": full["scale_linear.x"],
            "v_z": full["scale_linear.z"],
            "omega": full["scale_angular.yaw"],
        },
        turbo_scales={
            "v_x": full["scale_linear_turbo.x"],
            "v_z": full["scale_linear_turbo.z"],
            "omega": full["scale_angular_turbo.yaw"],
        },
        inverted_reverse=full["inverted_reverse"],
    )
    intent = IntentConfig.from_dict(_nest(_intent_values(full)))
    return NodeConfig(joy, MappingProxyType(full), intent)
