"""Options shared by the commands, each defined once, and the parser every command uses.

* :class:`Parser`: an :class:`argparse.ArgumentParser` whose usage errors are one line,
  ``mpteleop CMD: error: …``, followed by ``see 'mpteleop CMD --help'`` (exit status 2).
* Names: :func:`condition_choices`, :func:`platform_choices` and :func:`scenario_choices`
  are the only places the command line reads the valid conditions, platforms and scenarios
  from (the registries of :mod:`mpteleop.conditions` and :mod:`mpteleop.platforms`);
  :func:`choice` and :func:`choice_list` refuse other names with
  ``unknown scenario 'magic'; valid: racetrack, lemniscate``.
* ``add_*`` helpers: one per shared option (``--out``, ``--seed``, ``--trials``,
  ``--scenarios``, ``--conditions``, ``--condition``, ``--platform``, ``--max-duration``,
  ``--workers``, ``--set``, ``--json``). Every numeric option takes its type from
  :mod:`mpteleop.validators`, which refuses ``nan``, ``inf`` and values out of range.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from mpteleop.app.session import session_conditions, session_platforms
from mpteleop.conditions import condition_names
from mpteleop.platforms import PLATFORMS, get_platform, platform_names
from mpteleop.validators import (
    UsageError,
    positive_float,
    positive_int,
    seed,
)

__all__ = [
    "EXIT_FAILURE",
    "EXIT_INTERRUPT",
    "EXIT_OK",
    "EXIT_USAGE",
    "Parser",
    "add_condition",
    "add_command",
    "add_conditions",
    "add_json",
    "add_max_duration",
    "add_out",
    "add_scenario",
    "add_scenarios",
    "add_seed",
    "add_set",
    "add_trials",
    "add_platform",
    "add_executor",
    "add_workers",
    "check_choices",
    "executor_of",
    "choice",
    "choice_list",
    "condition_choices",
    "platform_choices",
    "scenario_choices",
    "usage_message",
]

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPT = 0, 1, 2, 130


# ---------------------------------------------------------------- the parser
def usage_message(prog: str, message: str) -> str:
    """The two lines of a usage error of the command ``prog``."""
    return f"{prog}: error: {message}\nsee '{prog} --help'\n"


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and a pointer to ``--help``."""

    def error(self, message: str) -> NoReturn:
        """Print the usage error of this command and exit with status 2."""
        self.exit(EXIT_USAGE, usage_message(self.prog, message))

    def _check_value(self, action: argparse.Action, value: Any) -> None:
        # options validate their names in their type (choice); what is left are command names
        if action.choices is not None and value not in action.choices:
            kind = str(action.metavar or action.dest or "value").lower()
            valid = [str(name) for name in action.choices]
            raise argparse.ArgumentError(action, _unknown(kind, value, valid))


def add_command(sub, name: str, func: Callable[[argparse.Namespace], int], **kwargs) -> Parser:
    """Register the sub-command ``name`` running ``func``; returns its parser.

    The parsed arguments carry ``func`` and ``command_prog`` (e.g. ``"mpteleop study"``,
    used in the command's usage errors found after parsing).
    """
    p = sub.add_parser(name, **kwargs)
    p.set_defaults(func=func, command_prog=p.prog)
    return p


# ---------------------------------------------------------------- names
def condition_choices(*, live: bool = False) -> tuple[str, ...]:
    """Registered conditions: all (a study's), or (``live``) those a person can drive."""
    return session_conditions() if live else condition_names()


def platform_choices(*, live: bool = False) -> tuple[str, ...]:
    """Registered platforms: all (a study's), or (``live``) those the live window offers."""
    return session_platforms() if live else platform_names()


def scenario_choices(platform: str | None = None) -> tuple[str, ...]:
    """The scenarios of ``platform``; None: every platform's.

    Raises
    ------
    UsageError
        For a name that is not a registered platform.
    """
    if platform is None:
        return tuple(dict.fromkeys(s for p in PLATFORMS for s in p.all_scenarios))
    if platform not in platform_names():
        raise UsageError(_unknown("platform", platform, platform_names()))
    return get_platform(platform).all_scenarios


def _unknown(kind: str, value: object, valid: Sequence[str], where: str = "") -> str:
    return f"unknown {kind} {value!r}{where}; valid: {', '.join(valid)}"


def check_choices(kind: str, values: Sequence[str], valid: Sequence[str], where: str = "") -> None:
    """Raise :class:`UsageError` naming the first of ``values`` not in ``valid``.

    ``where`` follows the name in the message (e.g. ``" for the biped"``).
    """
    for value in values:
        if value not in valid:
            raise UsageError(_unknown(kind, value, valid, where))


def choice(kind: str, valid: Sequence[str]) -> Callable[[str], str]:
    """An argument type: one of ``valid`` (``kind`` names it in the message)."""

    def parse(text: str) -> str:
        if text not in valid:
            raise argparse.ArgumentTypeError(_unknown(kind, text, valid))
        return text

    parse.__name__ = kind
    return parse


def choice_list(kind: str, valid: Sequence[str]) -> Callable[[str], list[str]]:
    """An argument type: comma-separated names of ``valid``, at least one, none twice."""

    def parse(text: str) -> list[str]:
        out = [t.strip() for t in text.split(",") if t.strip()]
        if not out:
            raise argparse.ArgumentTypeError(f"must name at least one {kind}, got {text!r}")
        for name in out:
            if name not in valid:
                raise argparse.ArgumentTypeError(_unknown(kind, name, valid))
        if len(set(out)) != len(out):
            raise argparse.ArgumentTypeError(f"a {kind} is named twice in {text!r}")
        return out

    parse.__name__ = f"{kind} list"
    return parse


# ---------------------------------------------------------------- shared options
def add_out(p: argparse.ArgumentParser, default: str | None, help: str) -> None:
    """``--out``: where a command writes (a file or a folder, as ``help`` says)."""
    p.add_argument("--out", default=default, help=help)


def add_seed(p: argparse.ArgumentParser, default: int | None, help: str) -> None:
    """``--seed``: an integer >= 0."""
    p.add_argument("--seed", type=seed, default=default, help=help)


def add_trials(p: argparse.ArgumentParser, default: int | None, help: str) -> None:
    """``--trials``: an integer >= 1."""
    p.add_argument("--trials", type=positive_int, default=default, help=help)


def add_workers(p: argparse.ArgumentParser, default: int | None, help: str) -> None:
    """``--workers``: processes, an integer >= 1."""
    p.add_argument("--workers", type=positive_int, default=default, help=help)


def add_executor(p: argparse.ArgumentParser) -> None:
    """``--executor``, ``--scheduler`` and ``--scheduler-timeout``: where trials run."""
    from mpteleop.study.executors import EXECUTORS

    p.add_argument(
        "--executor",
        type=choice("executor", EXECUTORS),
        choices=EXECUTORS,
        default=None,
        help="where the trials run: local worker processes (default) or dask (a LocalCluster "
        "of --workers processes here, or the cluster of --scheduler; the dask extra)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786 (implies "
        "--executor dask; docs/study.md)",
    )
    p.add_argument(
        "--scheduler-timeout",
        type=positive_float,
        default=10.0,
        help="seconds to wait for the scheduler before giving up (default 10)",
    )


def executor_of(args: argparse.Namespace, workers: int | None):
    """The executor of parsed ``add_executor`` options, or None for the default (local).

    Raises
    ------
    UsageError
        For ``--scheduler`` with ``--executor local``.
    """
    from mpteleop.study.executors import make_executor

    name = args.executor or ("dask" if args.scheduler else None)
    if name is None:
        return None
    if name == "local" and args.scheduler:
        raise UsageError("--scheduler needs --executor dask")
    return make_executor(
        name, workers=workers, scheduler=args.scheduler, timeout=args.scheduler_timeout
    )


def add_max_duration(p: argparse.ArgumentParser, help: str) -> None:
    """``--max-duration``: a time limit in s, > 0 (default None: the scenario's)."""
    p.add_argument("--max-duration", type=positive_float, default=None, help=help)


def add_scenario(p: argparse.ArgumentParser, valid: Sequence[str], default: str) -> None:
    """``--scenario``: one of ``valid``."""
    p.add_argument(
        "--scenario",
        type=choice("scenario", valid),
        choices=valid,
        default=default,
        help=f"scenario: {', '.join(valid)} (default {default})",
    )


def add_scenarios(
    p: argparse.ArgumentParser, valid: Sequence[str], default: str | None, help: str
) -> None:
    """``--scenarios``: comma-separated names of ``valid``."""
    p.add_argument(
        "--scenarios",
        type=choice_list("scenario", valid),
        default=default,
        metavar="NAME[,NAME...]",
        help=f"comma-separated scenarios ({', '.join(valid)}); {help}",
    )


def add_conditions(p: argparse.ArgumentParser, valid: Sequence[str], help: str) -> None:
    """``--conditions``: comma-separated names of ``valid`` (default None: all)."""
    p.add_argument(
        "--conditions",
        type=choice_list("condition", valid),
        default=None,
        metavar="NAME[,NAME...]",
        help=f"comma-separated conditions ({', '.join(valid)}); {help}",
    )


def add_condition(
    p: argparse.ArgumentParser, valid: Sequence[str], default: str, help: str
) -> None:
    """``--condition``: the one condition of a live session, from ``valid``."""
    p.add_argument(
        "--condition", type=choice("condition", valid), choices=valid, default=default, help=help
    )


def add_platform(
    p: argparse.ArgumentParser, valid: Sequence[str], default: str | None, help: str
) -> None:
    """``--platform``: the robot (library, vehicle, input rate), from ``valid``."""
    p.add_argument(
        "--platform", type=choice("platform", valid), choices=valid, default=default, help=help
    )


def add_json(p: argparse.ArgumentParser) -> None:
    """``--json``: print one JSON object instead of a table."""
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def add_set(p: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE`` (repeatable): intent settings by dotted name.

    Read with :func:`mpteleop.settings.apply_overrides`.
    """
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="override an intent setting (docs/intent.md, Configuration), e.g. --set "
        "reward.mode=selective or --set tracker.process_noise=0.1,1e-5 (repeatable)",
    )
