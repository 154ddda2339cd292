"""``mpteleop drive``: drive a vehicle yourself in a live window."""

from __future__ import annotations

import argparse
import datetime as _dt
from pathlib import Path

from mpteleop.cli._live import (
    END_PAUSE_S,
    OUT,
    add_device_options,
    add_foxglove_options,
    fail,
    live_scenarios,
    open_device,
    start_live_view,
    usage,
)
from mpteleop.cli.options import (
    add_command,
    add_condition,
    add_scenario,
    add_seed,
    check_choices,
    condition_choices,
    scenario_choices,
)
from mpteleop.validators import nonnegative_int


def add_parser(sub) -> None:
    """Register ``drive`` on ``sub``."""
    p = add_command(
        sub,
        "drive",
        run,
        help="drive a vehicle yourself in a live window (gamepad or keyboard)",
        description="Open a window and drive the vehicle with a gamepad (or the keyboard): "
        "the library fan, the available set coloured by belief and the selected primitive "
        "are drawn live; the session is logged to an MCAP file.",
    )
    p.add_argument(
        "--config",
        default=None,
        help="drive config file (TOML: session, device, log, window, foxglove; see "
        "docs/drive.md); options given here win over it",
    )
    p.set_defaults(config_loader=_config_defaults, command_parser=p, mapping_table=None)
    add_scenario(p, live_scenarios(), "racetrack")
    live = condition_choices(live=True)
    add_condition(p, live, "adaptive", "condition: " + ", ".join(live))
    add_seed(p, 0, "episode seed (>= 0)")
    add_device_options(p)
    p.add_argument(
        "--log",
        default=None,
        help="session log (.mcap; default LOG_FOLDER/SCENARIO-CONDITION-TIME.mcap)",
    )
    p.add_argument(
        "--log-folder",
        default=f"{OUT}/sessions",
        help=f"folder of the session logs named by time (default {OUT}/sessions)",
    )
    add_foxglove_options(p)
    p.add_argument(
        "--stay",
        action="store_true",
        help="keep the window open after the session ends (until Esc); "
        f"default: close {END_PAUSE_S:g} s after the end",
    )
    p.add_argument(
        "--list-devices",
        action="store_true",
        help="list the gamepads SDL sees (axis and button counts) and exit",
    )
    p.add_argument(
        "--frames",
        type=nonnegative_int,
        default=None,
        help="close after this many frames of the running session (scripted or headless runs)",
    )
    p.add_argument(
        "--screenshot", default=None, help="save the last frame to this PNG when the window closes"
    )


def _config_defaults(path: str) -> dict:
    """The options a drive config file sets (``{dest: value}``)."""
    from mpteleop.app.drive_config import load_drive_config

    return load_drive_config(path).defaults()


def run(args: argparse.Namespace) -> int:
    """Drive one session (or list the gamepads); returns the exit status."""
    from mpteleop.app.live import LiveViewError
    from mpteleop.app.preflight import PreflightError
    from mpteleop.devices import DeviceError

    valid = scenario_choices(args.platform)
    check_choices("scenario", [args.scenario], valid, f" for the {args.platform}")
    try:
        return _drive(args)
    except (DeviceError, ImportError, PreflightError, LiveViewError) as exc:
        return fail(str(exc))


def _drive(args: argparse.Namespace) -> int:
    from mpteleop.app.session import Session, SessionConfig
    from mpteleop.app.window import DriveWindow

    if args.list_devices:
        from mpteleop.devices import list_gamepads

        pads = list_gamepads()
        for p in pads:
            print(f"{p['index']}: {p['name']} ({p['axes']} axes, {p['buttons']} buttons)")
        if not pads:
            print("no gamepad found")
        return 0

    config = usage(
        lambda: SessionConfig(
            scenario=args.scenario,
            platform=args.platform,
            condition=args.condition,
            seed=args.seed,
            max_duration=args.max_duration,
            axes=tuple(args.axes),
        )
    )
    from mpteleop.app.preflight import check_writable

    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    log = Path(args.log or f"{args.log_folder}/{args.scenario}-{args.condition}-{stamp}.mcap")
    check_writable(log, "--log")  # before the session, not after it
    if args.screenshot:
        check_writable(args.screenshot, "--screenshot")
    sinks: tuple = ()
    live = None
    if args.foxglove:
        live = start_live_view(args)
        sinks = (live,)
    try:
        device = open_device(args, config.axes)
    except BaseException:
        if live is not None:
            live.close()
        raise
    try:
        session = Session(config, device, clock="wall", log_path=log, sinks=sinks)
        window = DriveWindow(
            session,
            args.size,
            args.fps,
            screenshot=args.screenshot,
            screenshot_on_close=bool(args.screenshot),
        )
        window.run(max_frames=args.frames, close_after_end=None if args.stay else END_PAUSE_S)
        if args.screenshot:
            print(f"wrote {args.screenshot}")
    finally:
        if live is not None:
            live.close()
        device.close()
    if session.error is not None:
        return fail(f"the session stopped: {session.error}")
    out = session.outcome()
    print(
        f"session {out['status']} after {out['duration_s']:.1f} s; log: {log}; "
        f"tick lateness p99 {1e3 * out['overrun_p99_s']:.1f} ms"
    )
    return 0
