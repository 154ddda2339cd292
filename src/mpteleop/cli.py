"""The ``mpteleop`` command line: thin wrappers over the library.

Errors never show a traceback unless ``mpteleop --debug ...`` is given. Exit status:

====  =====================================================================================
0     success
1     failure: a file could not be read or written, an input file is damaged or of another
      kind, a study had failed trials, or an internal error (``--debug`` shows where)
2     usage: unknown command or option, an invalid option value, name or config file
      (``argparse`` and :class:`~mpteleop.validators.UsageError`,
      :class:`~mpteleop.study.config.StudyConfigError`)
130   interrupted (Ctrl-C); an interrupted study resumes when run again
====  =====================================================================================
"""

from __future__ import annotations

import argparse
import sys
import traceback
import warnings
from pathlib import Path

from mpteleop.validators import (
    UsageError,
    finite_float,
    names,
    nonnegative_float,
    nonnegative_int,
    positive_int,
    seed,
)

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPT = 0, 1, 2, 130
#: Commands that run the numba kernels: a cold numba cache is announced before they start.
COMPILING_COMMANDS = ("study", "probe", "drive", "experiment", "replay", "ros2")


def _cmd_primitives(args: argparse.Namespace) -> int:
    from mpteleop.figures.primitives import draw_primitives_figure

    out = draw_primitives_figure(args.out, n=args.n, steps=args.steps, seed=args.seed)
    print(f"wrote {out}")
    return 0


def _cmd_probe(args: argparse.Namespace) -> int:
    import json
    from dataclasses import replace

    from mpteleop.intent import table3_lwpr
    from mpteleop.intent.config import intent_preset
    from mpteleop.probe import ProbeConfig, format_probe, run_probe

    overrides = dict(_intent_override(item) for item in args.set or [])
    base = intent_preset(args.preset)
    lwpr = {
        None: base.lwpr,
        "library": {},
        "table3": table3_lwpr(1.0),
        "table3-noprune": {**table3_lwpr(1.0), "w_prune": 1.0},
        "table3-noprune-lowpenalty": {**table3_lwpr(1.0), "w_prune": 1.0, "penalty": 1e-6},
    }[args.lwpr]
    bases = tuple(args.bases) if args.bases else base.bases
    try:
        intent = replace(base, lwpr=lwpr, bases=bases, **overrides)
        cfg = ProbeConfig(
            seed=args.seed,
            noise=args.noise,
            omega=args.omega,
            input_interval=args.input_interval,
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.record is not None:
        args.record = _record_path(args.record)
    result = run_probe(cfg, intent, record=args.record)
    if args.json:
        print(json.dumps(result))
    else:
        print(format_probe(result))
    return 0


def _intent_override(item: str) -> tuple[str, object]:
    """``NAME=VALUE`` of ``--set`` → (name, value typed like the IntentConfig field)."""
    from dataclasses import fields

    from mpteleop.intent import IntentConfig

    key, sep, value = item.partition("=")
    kinds = {f.name: str(f.type) for f in fields(IntentConfig)}
    if not sep or key not in kinds or key in ("lwpr", "bases"):
        raise UsageError(
            f"--set {item!r}: expected NAME=VALUE with NAME an IntentConfig parameter "
            f"(not lwpr or bases; use --lwpr and --bases): "
            f"{', '.join(k for k in kinds if k not in ('lwpr', 'bases'))}"
        )
    kind = kinds[key]
    if value == "None" and "None" in kind:
        return key, None
    try:
        if kind.startswith("int"):
            return key, int(value)
        if kind.startswith("float"):
            return key, finite_float(value)
        if kind == "bool":
            if value.lower() not in ("true", "false", "1", "0"):
                raise ValueError("expected true or false")
            return key, value.lower() in ("true", "1")
        if kind.startswith("tuple[float"):
            return key, tuple(finite_float(v) for v in value.split(","))
    except (ValueError, argparse.ArgumentTypeError) as exc:
        raise UsageError(f"--set {key}={value!r}: expected {kind} ({exc})") from None
    return key, value


def _record_path(text: str) -> str:
    if not text.endswith(".npz") or Path(text).is_dir():
        raise UsageError(f"--record {text!r}: expected a file name ending in .npz")
    return text


def _cmd_plot(args: argparse.Namespace) -> int:
    from mpteleop.figures.belief import draw_belief, draw_subsample
    from mpteleop.recording import load_run
    from mpteleop.validators import figure_path

    figure_path(args.out, args.what)  # a bad --out is a usage error, found before reading
    run = load_run(args.run)
    if args.what == "belief":
        out = draw_belief(run, args.times, args.out, dim=args.dim)
    else:
        out = draw_subsample(run, args.out)
    print(f"wrote {out}")
    return 0


def _cmd_ros2(args: argparse.Namespace) -> int:
    from mpteleop.ros2.main import defaults_yaml, run

    if args.print_params:
        print(defaults_yaml(), end="")
        return 0
    return run(args.ros_args, sim=args.sim)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (every option has a help text; see tests/test_cli.py)."""
    parser = argparse.ArgumentParser(
        prog="mpteleop",
        description="Assistive teleoperation through motion primitives and intent inference.",
        epilog="Exit status: 0 success, 1 failure, 2 usage error, 130 interrupted.",
    )
    parser.add_argument(
        "--debug",
        action="store_true",
        help="show the Python traceback of an error (put it before the command)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "primitives",
        help="draw primitive libraries and a concatenated trajectory (paper Fig. 3)",
        description="Draw a ground and an air forward-arc library and a trajectory "
        "concatenated from selected primitives to a PNG.",
    )
    p.add_argument(
        "--out",
        default="mpteleop-out/primitives.png",
        help="output .png file, or a folder (then FOLDER/primitives.png)",
    )
    p.add_argument(
        "--n",
        type=positive_int,
        default=21,
        help="grid values per axis to draw (Table 4 uses 101; 21 is readable)",
    )
    p.add_argument(
        "--steps",
        type=positive_int,
        default=4,
        help="number of inputs in the concatenated trajectory (panel c)",
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of the random stick sequence (>= 0)")
    p.set_defaults(func=_cmd_primitives)

    p = sub.add_parser(
        "probe",
        help="diagnose the adaptive policy on scripted operator streams",
        description="Drive the adaptive policy with a constant noisy intent, intent steps "
        "across the range, a sine and a linear ramp, a forced uniform belief, and the "
        "simulated operators' hand and device driven by scripted intents (hand streams); "
        "print belief concentration, subsample size, executed vs raw std, retention time, "
        "intent errors against direct, agreement with direct and per-step timing.",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument(
        "--seed", type=seed, default=0, help="seed of the scripted streams and policy (>= 0)"
    )
    p.add_argument(
        "--noise",
        type=nonnegative_float,
        default=0.15,
        help="stick noise σ of the constant stream, stick units",
    )
    p.add_argument(
        "--omega",
        type=finite_float,
        default=0.9,
        help="constant intent ω*, rad/s (beyond the library's range the stick saturates)",
    )
    p.add_argument(
        "--input-interval",
        type=finite_float,
        default=0.1,
        help="s between two readings of the scripted and hand streams, in (0, 1] (e.g. 0.26: "
        "the walking humanoid's); the intents keep their time scales in s",
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="override an IntentConfig parameter, e.g. --set mode=global (repeatable)",
    )
    p.add_argument(
        "--preset",
        default="anticipating",
        choices=("anticipating", "selective", "paper"),
        help="named intent configuration: anticipating (the default: trend tracker, belief "
        "at the forecast), selective (the previous default) or paper (its bases, Table 3 "
        "as printed, rolling queue)",
    )
    p.add_argument(
        "--lwpr",
        default=None,
        choices=("library", "table3", "table3-noprune", "table3-noprune-lowpenalty"),
        help="LWPR parameters (default: the preset's): library defaults, the "
        "paper's Table 3 with w_cutoff read as w_prune, without pruning, or "
        "without pruning and with the library penalty 1e-6",
    )
    p.add_argument(
        "--bases",
        type=names,
        default=None,
        help="comma-separated bases, e.g. smoothness,orthogonality (the paper's "
        "hindsight bases) or action (default: the preset's, where they apply)",
    )
    p.add_argument(
        "--record",
        default=None,
        help="also save the constant-stream run to this .npz (for `mpteleop plot`)",
    )
    p.set_defaults(func=_cmd_probe)

    p = sub.add_parser(
        "plot",
        help="figures from a recorded run: belief at chosen times, subsample size",
        description="Draw the belief over the library at chosen times (like the paper's "
        "Fig. 6) or the subsample size over time (Fig. 17) from a run saved with "
        "--record or by a study.",
    )
    p.add_argument("what", choices=("belief", "subsample"), help="which figure")
    p.add_argument("run", help="run file (.npz) written by mpteleop.recording.save_run")
    p.add_argument(
        "--times",
        type=finite_float,
        nargs="+",
        default=[0.0, 0.5, 5.0],
        help="times (s) of the belief panels (nearest inputs are used)",
    )
    p.add_argument(
        "--dim", type=nonnegative_int, default=0, help="input dimension of the belief (>= 0)"
    )
    p.add_argument(
        "--out",
        default="mpteleop-out/plot.png",
        help="output .png file, or a folder (then FOLDER/belief.png or FOLDER/subsample.png)",
    )
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser(
        "ros2",
        help="run the assistance as a ROS 2 node between a joystick and a robot",
        description="Subscribe to sensor_msgs/Joy (or geometry_msgs/Twist), run the chosen "
        "assistance and publish velocity commands on cmd_vel, the selected primitive, the "
        "available set and diagnostics. ROS arguments follow --ros-args (e.g. "
        "--ros-args --params-file params.yaml). Needs the ros2 extra.",
    )
    p.add_argument(
        "--sim",
        action="store_true",
        help="also run a kinematic robot that follows cmd_vel and publishes odom (a demo)",
    )
    p.add_argument(
        "--print-params",
        action="store_true",
        help="print every node parameter with its default as a --params-file YAML and exit",
    )
    p.set_defaults(func=_cmd_ros2, ros_args=[])

    from mpteleop.study.cli import add_study_parser

    add_study_parser(sub)
    from mpteleop.humanoid_cli import add_humanoid_parser

    add_humanoid_parser(sub)

    from mpteleop.app.cli import add_live_parsers

    add_live_parsers(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``mpteleop`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (None: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status (see the module docstring). ``argparse`` usage errors (and ``--help``)
        raise ``SystemExit`` as usual (status 2 and 0).
    """
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if "--ros-args" in argv:  # ROS arguments go to rclpy untouched
        cut = argv.index("--ros-args")
        argv, ros_args = argv[:cut], argv[cut:]
    args = parser.parse_args(argv)
    if ros_args:
        if args.command != "ros2":
            parser.error("--ros-args is only for the ros2 command")
        args.ros_args = ros_args
    if args.command in COMPILING_COMMANDS:
        from mpteleop.warmup import first_run_message

        notice = first_run_message()
        if notice:
            print(f"mpteleop: {notice}", file=sys.stderr, flush=True)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = _show_warning
        try:
            return int(args.func(args) or 0)
        except KeyboardInterrupt:
            _report(args, "interrupted")
            return EXIT_INTERRUPT
        except Exception as exc:  # noqa: BLE001 - the one top-level handler
            return _fail(args, exc)


def _fail(args: argparse.Namespace, exc: Exception) -> int:
    from mpteleop.study.config import StudyConfigError

    if isinstance(exc, (UsageError, StudyConfigError)):
        _report(args, f"error: {exc}")
        return EXIT_USAGE
    if isinstance(exc, (ValueError, OSError)):
        _report(args, f"error: {exc}")
        return EXIT_FAILURE
    _report(
        args,
        f"internal error: {type(exc).__name__}: {exc}"
        + ("" if args.debug else " (run `mpteleop --debug ...` for the traceback)"),
    )
    return EXIT_FAILURE


def _report(args: argparse.Namespace, message: str) -> None:
    if args.debug:
        traceback.print_exc(file=sys.stderr)
    print(f"mpteleop: {message}", file=sys.stderr)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"mpteleop: warning: {message}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
