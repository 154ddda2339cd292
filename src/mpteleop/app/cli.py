"""``mpteleop drive | replay | analyze | experiment``: thin wrappers over :mod:`mpteleop.app`.

Registered into the main parser by :func:`add_live_parsers`. A user's mistake ends with
one line on stderr, never a traceback, with the exit status of the main command line: 2
for an invalid name or value (unknown scenario, a bad participant ID), 1 for a file that
cannot be used (a missing or invalid mapping, a foreign or damaged log, no usable logs),
a gamepad the mapping does not fit, a missing extra, a replay that differs.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import sys
from pathlib import Path

from mpteleop.app.session import session_conditions, session_platforms
from mpteleop.validators import nonnegative_int, positive_float, positive_int

__all__ = ["add_live_parsers"]

_OUT = "mpteleop-out"
#: Seconds an experiment trial's window stays open after the trial ended.
END_PAUSE_S = 2.0


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if w < 320 or h < 200:
        raise argparse.ArgumentTypeError(f"window too small: {w}x{h} (at least 320x200)")
    return w, h


def _device_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--device",
        choices=("auto", "gamepad", "keyboard"),
        default="auto",
        help="input device: a gamepad if one is plugged in, else the keyboard (auto); "
        "gamepad waits for one",
    )
    p.add_argument(
        "--mapping", default=None, help="gamepad mapping file (TOML: axes, scale, invert, ...)"
    )
    p.add_argument(
        "--vehicle",
        choices=session_platforms(),
        default="quadrotor",
        help="what executes the primitives",
    )
    p.add_argument(
        "--max-duration",
        type=positive_float,
        default=None,
        help="time limit per session, s (default: the scenario's)",
    )
    p.add_argument("--size", type=_size, default=(1280, 720), help="window size WIDTHxHEIGHT")
    p.add_argument("--fps", type=positive_float, default=60.0, help="frame-rate cap of the window")


def add_live_parsers(sub) -> None:
    """Add ``drive``, ``replay``, ``analyze`` and ``experiment`` to ``sub``."""
    p = sub.add_parser(
        "drive",
        help="drive a vehicle yourself in a live window (gamepad or keyboard)",
        description="Open a window and drive the vehicle with a gamepad (or the keyboard): "
        "the library fan, the available set coloured by belief and the selected primitive "
        "are drawn live; the session is logged to an MCAP file.",
    )
    p.add_argument("--scenario", default="racetrack", help="scenario (racetrack, lemniscate)")
    p.add_argument(
        "--assist",
        choices=session_conditions(),
        default="adaptive",
        help="assistance: none, EMA low-pass, adaptive",
    )
    p.add_argument("--seed", type=nonnegative_int, default=0, help="episode seed")
    _device_args(p)
    p.add_argument(
        "--log",
        default=None,
        help=f"session log (.mcap; default {_OUT}/sessions/SCENARIO-ASSIST-TIME.mcap)",
    )
    p.add_argument(
        "--foxglove",
        action="store_true",
        help="also serve the channels live over Foxglove's WebSocket protocol",
    )
    p.add_argument(
        "--foxglove-port",
        type=nonnegative_int,
        default=8765,
        help="port of the Foxglove server (loopback only)",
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
    p.set_defaults(func=_cmd_drive)

    p = sub.add_parser(
        "replay",
        help="re-run a logged session from its inputs and check its selections",
        description="Rebuild the session's environment from the log, feed it the logged "
        "readings and compare every tick's selected primitive with the log.",
    )
    p.add_argument("log", help="session log (.mcap)")
    p.set_defaults(func=_needs_extra(_cmd_replay))

    p = sub.add_parser(
        "analyze",
        help="study metrics and the study report from session logs",
        description="Compute the study metrics of session logs (per participant and "
        "condition) and write trials.csv, report.md and the figures.",
    )
    p.add_argument("logs", nargs="+", help="session logs (.mcap) or folders of them")
    p.add_argument("--out", default=f"{_OUT}/analysis", help="output folder")
    p.set_defaults(func=_needs_extra(_cmd_analyze))

    p = sub.add_parser(
        "experiment",
        help="run the study protocol for a participant (randomised, hidden conditions)",
        description="Per scenario, 5 trials x 3 conditions in a randomised order with the "
        "condition names hidden and a break screen between trials; resumable; logs per "
        "participant; the study report pooled over all participants.",
    )
    p.add_argument("--participant", required=True, help="participant ID (letters, digits, _ -)")
    p.add_argument(
        "--scenarios",
        default="racetrack,lemniscate",
        help="comma-separated scenarios, run in this order",
    )
    p.add_argument(
        "--trials", type=positive_int, default=5, help="trials per scenario and condition"
    )
    p.add_argument("--seed", type=nonnegative_int, default=0, help="base seed (order and trials)")
    p.add_argument("--out", default=f"{_OUT}/experiment", help="experiment folder")
    p.add_argument(
        "--report-only",
        action="store_true",
        help="only write the pooled report of the trials done so far",
    )
    _device_args(p)
    p.set_defaults(func=_cmd_experiment)


def _needs_extra(command):
    """``command`` with a missing optional dependency reported in one line."""

    def run(args) -> int:
        try:
            return command(args)
        except ImportError as exc:
            return _fail(f"{exc}; the live commands need: pip install 'mpteleop[live]'")

    return run


def _fail(message: str) -> int:
    print(f"mpteleop: error: {message}", file=sys.stderr)
    return 1


def _usage(make):
    """``make()``; a ``ValueError`` of the settings becomes a usage error (exit 2)."""
    from mpteleop.validators import UsageError

    try:
        return make()
    except UsageError:
        raise
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _open_device(args, actions):
    from mpteleop.devices import load_mapping, open_device

    mapping = load_mapping(args.mapping) if args.mapping else None
    device, message = open_device(actions, args.device, mapping)
    print(message)
    return device


def _cmd_drive(args) -> int:
    from mpteleop.devices import DeviceError

    try:
        return _drive(args)
    except (DeviceError, ImportError) as exc:
        return _fail(str(exc))


def _drive(args) -> int:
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

    config = _usage(
        lambda: SessionConfig(
            scenario=args.scenario,
            platform=args.vehicle,
            condition=args.assist,
            seed=args.seed,
            max_duration=args.max_duration,
        )
    )
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    log = Path(args.log or f"{_OUT}/sessions/{args.scenario}-{args.assist}-{stamp}.mcap")
    device = _open_device(args, ("omega",))
    sinks = ()
    live = None
    if args.foxglove:
        from mpteleop.app.live import FoxgloveLive

        live = FoxgloveLive(port=args.foxglove_port)
        sinks = (live,)
        print(f"Foxglove live view: open a connection to {live.url}")
    try:
        session = Session(config, device, clock="wall", log_path=log, sinks=sinks)
        window = DriveWindow(
            session,
            args.size,
            args.fps,
            screenshot=args.screenshot,
            screenshot_on_close=bool(args.screenshot),
        )
        window.run(max_frames=args.frames)
        if args.screenshot:
            print(f"wrote {args.screenshot}")
    finally:
        if live is not None:
            live.close()
        device.close()
    if session.error is not None:
        return _fail(f"the session stopped: {session.error}")
    out = session.outcome()
    print(
        f"session {out['status']} after {out['duration_s']:.1f} s; log: {log}; "
        f"tick lateness p99 {1e3 * out['overrun_p99_s']:.1f} ms"
    )
    return 0


def _cmd_replay(args) -> int:
    import warnings

    from mpteleop.app.replay import replay_log
    from mpteleop.logs import read_session

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = read_session(args.log)
    for w in caught:
        print(f"mpteleop: warning: {w.message}", file=sys.stderr)
    result = replay_log(log)
    print(f"{args.log}: {result.n_ticks} ticks, {result.n_inputs} inputs replayed")
    if result.ok:
        print("every logged selection was reproduced")
        return 0
    for k, what, logged, got in result.mismatches[:10]:
        print(f"  tick {k}: {what} logged {logged}, replayed {got}")
    print(f"{len(result.mismatches)} mismatches", file=sys.stderr)
    return 1


def _cmd_analyze(args) -> int:
    from mpteleop.app.analyze import analyze_logs

    result = analyze_logs(args.logs, args.out)
    for _path, reason in result.skipped:
        print(f"skipped {reason}", file=sys.stderr)
    if not result.outcomes:
        return _fail("no usable session logs")
    print(f"{len(result.outcomes)} sessions analysed")
    for role, path in result.paths.items():
        print(f"wrote {role}: {path}")
    return 0


def _cmd_experiment(args) -> int:
    from mpteleop.devices import DeviceError

    try:
        return _experiment(args)
    except (DeviceError, ImportError) as exc:
        return _fail(str(exc))


def _experiment(args) -> int:
    from mpteleop.app.experiment import Experiment, ExperimentConfig, pooled_report
    from mpteleop.app.window import DriveWindow, message_screen

    cfg = _usage(
        lambda: ExperimentConfig(
            participant=args.participant,
            scenarios=tuple(s.strip() for s in args.scenarios.split(",") if s.strip()),
            trials=args.trials,
            seed=args.seed,
            platform=args.vehicle,
            max_duration=args.max_duration,
            out=args.out,
        )
    )
    exp = Experiment(cfg)
    pending = exp.pending()
    print(
        f"participant {cfg.participant}: {len(exp.plan) - len(pending)} of {len(exp.plan)} "
        "trials done"
    )
    if not args.report_only and pending:
        device = _open_device(args, ("omega",))
        try:
            for trial in pending:
                lines = [
                    f"{exp.label(trial)} - {trial.scenario}",
                    "Take a break if you like.",
                    "Press Space or a gamepad button to start, Esc to stop (resume later).",
                ]
                if not message_screen(lines, device, args.size):
                    print("stopped; run the same command again to resume")
                    break
                session = exp.new_session(trial, device)
                window = DriveWindow(session, args.size, args.fps, quit_display=False)
                window.run(close_after_end=END_PAUSE_S)
                if session.error is not None:
                    return _fail(f"the trial stopped: {session.error}")
                if session.done not in ("completed", "timeout", "failed"):
                    print("trial stopped before its end; it will be run again on resume")
                    break
            else:
                message_screen(["All trials are done. Thank you!"], device, args.size, 5.0)
        finally:
            device.close()
            from mpteleop.devices import require_pygame

            require_pygame().display.quit()
    result = pooled_report(cfg.out)
    if result.outcomes:
        print(f"pooled report over {len(result.outcomes)} trials: {result.paths['report']}")
    return 0
