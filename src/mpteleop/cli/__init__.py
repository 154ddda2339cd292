"""The ``mpteleop`` command line: thin wrappers over the library.

One module per command registers its parser (``add_parser``) and runs it; the options
several commands share are defined once in :mod:`mpteleop.cli.options`.

Errors never show a traceback unless ``mpteleop --debug ...`` is given. Exit status:

====  =====================================================================================
0     success
1     failure: a file could not be read or written, an input file is damaged or of another
      kind, a study had failed trials, or an internal error (``--debug`` shows where)
2     usage: unknown command or option, an invalid option value, name or config file
      (``argparse`` and :class:`~mpteleop.validators.UsageError`,
      :class:`~mpteleop.study.config.StudyConfigError`,
      :class:`~mpteleop.app.toml_file.SettingsFileError`); printed as
      ``mpteleop CMD: error: …`` and ``see 'mpteleop CMD --help'``
130   interrupted (Ctrl-C); an interrupted study resumes when run again
====  =====================================================================================

Deprecation warnings raised outside mpteleop (third-party packages) are not shown unless
``--debug`` is given.
"""

from __future__ import annotations

import argparse
import sys
import traceback
import warnings

from mpteleop.cli import (
    analyze,
    drive,
    experiment,
    humanoid,
    plot,
    primitives,
    probe,
    replay,
    ros2,
    study,
    sweep,
)
from mpteleop.cli.options import (
    EXIT_FAILURE,
    EXIT_INTERRUPT,
    EXIT_OK,
    EXIT_USAGE,
    Parser,
    usage_message,
)
from mpteleop.validators import UsageError
from mpteleop.warmup import first_run_message

__all__ = ["EXIT_FAILURE", "EXIT_INTERRUPT", "EXIT_OK", "EXIT_USAGE", "build_parser", "main"]

#: Commands that run the numba kernels: a cold numba cache is announced before they start.
COMPILING_COMMANDS = ("study", "sweep", "probe", "drive", "experiment", "replay", "ros2")

#: The command modules, in the order of ``mpteleop --help``.
COMMANDS = (
    primitives,
    probe,
    plot,
    ros2,
    study,
    sweep,
    humanoid,
    drive,
    replay,
    analyze,
    experiment,
)


def build_parser() -> Parser:
    """The argument parser (every option has a help text; see tests/test_cli.py)."""
    parser = Parser(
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
    for command in COMMANDS:
        command.add_parser(sub)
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
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # named by the command they were given to
        prog = getattr(args, "command_prog", parser.prog)
        parser.exit(EXIT_USAGE, usage_message(prog, f"unrecognized arguments: {' '.join(unknown)}"))
    if ros_args:
        if args.command != "ros2":
            parser.error("--ros-args is only for the ros2 command")
        args.ros_args = ros_args
    if args.command in COMPILING_COMMANDS:
        notice = first_run_message()
        if notice:
            print(f"mpteleop: {notice}", file=sys.stderr, flush=True)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        if not args.debug:  # deprecations in third-party code are not the user's business
            for category in (DeprecationWarning, PendingDeprecationWarning):
                warnings.filterwarnings("ignore", category=category)
                warnings.filterwarnings("default", category=category, module=r"mpteleop\b")
        warnings.showwarning = _show_warning
        try:
            args = _with_config_file(parser, argv, args)
            return int(args.func(args) or 0)
        except KeyboardInterrupt:
            _report(args, "interrupted")
            return EXIT_INTERRUPT
        except Exception as exc:  # noqa: BLE001 - the one top-level handler
            return _fail(args, exc)


def _with_config_file(parser, argv: list[str], args: argparse.Namespace) -> argparse.Namespace:
    """``args`` with a command's ``--config FILE`` applied: the file's values are defaults.

    A command that reads a config file sets ``config_loader`` (path → ``{dest: value}``)
    and ``command_parser``; options given on the command line win over the file.
    """
    loader = getattr(args, "config_loader", None)
    if loader is None or not getattr(args, "config", None):
        return args
    args.command_parser.set_defaults(**loader(args.config))
    again, _ = parser.parse_known_args(argv)
    return again


def _fail(args: argparse.Namespace, exc: Exception) -> int:
    from mpteleop.app.toml_file import SettingsFileError
    from mpteleop.study.config import StudyConfigError

    if isinstance(exc, (UsageError, StudyConfigError, SettingsFileError)):
        if args.debug:
            traceback.print_exc(file=sys.stderr)
        print(usage_message(args.command_prog, str(exc)), end="", file=sys.stderr)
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
