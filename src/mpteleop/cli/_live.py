"""What the live commands (``drive``, ``replay``, ``analyze``, ``experiment``) share.

A user's mistake ends with one line on stderr, never a traceback, with the exit status of
the main command line: 2 for an invalid name or value (unknown scenario, a bad participant
ID), 1 for a file that cannot be used (a missing or invalid mapping, a foreign or damaged
log, no usable logs), a gamepad the mapping does not fit, a missing extra, a replay that
differs.
"""

from __future__ import annotations

import argparse
import sys

from mpteleop.cli.options import (
    add_max_duration,
    add_platform,
    choice,
    platform_choices,
    scenario_choices,
)
from mpteleop.platforms import get_platform
from mpteleop.validators import positive_float

#: Default output folder of the live commands.
OUT = "mpteleop-out"
DEVICES = ("auto", "gamepad", "keyboard")
#: Seconds a session's window stays open after the session ended (``drive`` without
#: ``--stay``, and every experiment trial).
END_PAUSE_S = 2.0


def live_scenarios() -> tuple[str, ...]:
    """The scenarios of the platforms the live window offers."""
    names = (s for v in platform_choices(live=True) for s in scenario_choices(v))
    return tuple(dict.fromkeys(names))


def window_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` in pixels, at least 320x200."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if w < 320 or h < 200:
        raise argparse.ArgumentTypeError(f"window too small: {w}x{h} (at least 320x200)")
    return w, h


def add_device_options(p: argparse.ArgumentParser) -> None:
    """The options of a live window: device, mapping, platform, time limit, size, fps."""
    p.add_argument(
        "--device",
        type=choice("device", DEVICES),
        choices=DEVICES,
        default="auto",
        help="input device: a gamepad if one is plugged in, else the keyboard (auto); "
        "gamepad waits for one",
    )
    p.add_argument(
        "--mapping", default=None, help="gamepad mapping file (TOML: axes, scale, invert, ...)"
    )
    add_platform(
        p,
        platform_choices(live=True),
        "quadrotor",
        "the robot: "
        + "; ".join(f"{n}: {get_platform(n).summary}" for n in platform_choices(live=True)),
    )
    p.add_argument(
        "--axes",
        type=_axes,
        default="omega",
        help="input axes: omega (the study's ω library) or v_x,v_z,omega (the quadrotor's "
        "three-axis library: forward speed, climb, yaw from two sticks)",
    )
    add_max_duration(p, "time limit per session, s (default: the scenario's)")
    p.add_argument("--size", type=window_size, default=(1280, 720), help="window size WIDTHxHEIGHT")
    p.add_argument(
        "--fps", type=positive_float, default=60.0, help="frame-rate cap of the window (> 0)"
    )


def _axes(text: str) -> tuple[str, ...]:
    from mpteleop.app.session import AXES

    axes = tuple(a.strip() for a in text.split(","))
    if axes not in AXES:
        valid = " or ".join(",".join(a) for a in AXES)
        raise argparse.ArgumentTypeError(f"expected {valid}, got {text!r}")
    return axes


def _host(text: str) -> str:
    from mpteleop.app.drive_config import check_host

    try:
        return check_host(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_foxglove_options(p: argparse.ArgumentParser) -> None:
    """``--foxglove``, ``--foxglove-port``, ``--foxglove-host``: the live view's server."""
    from mpteleop.validators import int_range

    p.add_argument(
        "--foxglove",
        action="store_true",
        help="also serve the channels live over Foxglove's WebSocket protocol",
    )
    p.add_argument(
        "--foxglove-port",
        type=int_range(0, 65535),
        default=8765,
        help="port of the Foxglove server (0 to 65535; 0 picks a free one)",
    )
    p.add_argument(
        "--foxglove-host",
        type=_host,
        default="127.0.0.1",
        help="interface the Foxglove server binds (default 127.0.0.1, this machine only; "
        "0.0.0.0 to view from another machine)",
    )


def start_live_view(args):
    """The Foxglove server ``args`` ask for (its address printed)."""
    from mpteleop.app.live import FoxgloveLive

    live = FoxgloveLive(host=args.foxglove_host, port=args.foxglove_port)
    print(f"Foxglove live view: open a connection to {live.url}")
    return live


def needs_extra(command):
    """``command`` with a missing optional dependency reported in one line."""

    def run(args) -> int:
        try:
            return command(args)
        except ImportError as exc:
            return fail(f"{exc}; the live commands need: pip install 'mpteleop[live]'")

    return run


def fail(message: str) -> int:
    """Print ``mpteleop: error: message``; returns the failure status 1."""
    print(f"mpteleop: error: {message}", file=sys.stderr)
    return 1


def usage(make):
    """``make()``; a ``ValueError`` of the settings becomes a usage error (exit 2)."""
    from mpteleop.validators import UsageError

    try:
        return make()
    except UsageError:
        raise
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def open_device(args, actions):
    """The input device ``args`` ask for (its message printed)."""
    from mpteleop.devices import JoyMapping, load_mapping
    from mpteleop.devices import open_device as open_input

    mapping = load_mapping(args.mapping) if args.mapping else None
    table = getattr(args, "mapping_table", None)
    if mapping is None and table is not None:  # a config file's [device.mapping]
        mapping = JoyMapping.from_dict(table, source=f"{args.config}: [device.mapping]")
    device, message = open_input(actions, args.device, mapping)
    print(message)
    return device
