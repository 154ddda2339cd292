"""Options shared by the commands, each defined once, and the parser every command uses.

* :class:`Parser`: an :class:`argparse.ArgumentParser` whose usage errors are one line,
  ``mpteleop CMD: error: …``, followed by ``see 'mpteleop CMD --help'`` (exit status 2).
* Names: :func:`condition_choices`, :func:`platform_choices` and :func:`scenario_choices`
  are the only places the command line reads the valid conditions, vehicles and scenarios
  from; :func:`choice` and :func:`choice_list` refuse other names with
  ``unknown scenario 'magic'; valid: racetrack, lemniscate``.
* ``add_*`` helpers: one per shared option (``--out``, ``--seed``, ``--trials``,
  ``--scenarios``, ``--conditions``, ``--assist``, ``--vehicle``, ``--max-duration``,
  ``--workers``, ``--set``, ``--json``). Every numeric option takes its type from
  :mod:`mpteleop.validators`, which refuses ``nan``, ``inf`` and values out of range.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from mpteleop.validators import (
    UsageError,
    finite_float,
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
    "add_assist",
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
    "add_vehicle",
    "add_workers",
    "check_choices",
    "choice",
    "choice_list",
    "condition_choices",
    "intent_override",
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
    """Names of the conditions: the study's, or (``live``) those a live session runs."""
    if live:
        from mpteleop.app.session import CONDITIONS as LIVE_CONDITIONS

        return tuple(LIVE_CONDITIONS)
    from mpteleop.study.config import CONDITIONS

    return tuple(CONDITIONS)


def platform_choices(*, live: bool = False) -> tuple[str, ...]:
    """Names of the vehicles: the study's, or (``live``) those a live session drives."""
    if live:
        from mpteleop.app.session import VEHICLES as LIVE_VEHICLES

        return tuple(LIVE_VEHICLES)
    from mpteleop.study.config import VEHICLES

    return tuple(VEHICLES)


def scenario_choices(platform: str | None = None) -> tuple[str, ...]:
    """Names of the scenarios ``platform`` (a vehicle name) drives; None: every scenario.

    Raises
    ------
    UsageError
        For a name that is not among :func:`platform_choices`.
    """
    from mpteleop.study.config import BIPED_VEHICLES, HUMANOID_SCENARIO_NAMES, SCENARIO_NAMES

    if platform is None:
        return tuple(SCENARIO_NAMES) + tuple(HUMANOID_SCENARIO_NAMES)
    if platform not in platform_choices():
        raise UsageError(_unknown("vehicle", platform, platform_choices()))
    return tuple(HUMANOID_SCENARIO_NAMES if platform in BIPED_VEHICLES else SCENARIO_NAMES)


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


def add_assist(p: argparse.ArgumentParser, valid: Sequence[str], default: str, help: str) -> None:
    """``--assist``: the one condition of a live session, from ``valid``."""
    p.add_argument(
        "--assist", type=choice("condition", valid), choices=valid, default=default, help=help
    )


def add_vehicle(
    p: argparse.ArgumentParser, valid: Sequence[str], default: str | None, help: str
) -> None:
    """``--vehicle``: what executes the primitives, from ``valid``."""
    p.add_argument(
        "--vehicle", type=choice("vehicle", valid), choices=valid, default=default, help=help
    )


def add_json(p: argparse.ArgumentParser) -> None:
    """``--json``: print one JSON object instead of a table."""
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def add_set(p: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE`` (repeatable): intent overrides, read by :func:`intent_override`."""
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="override an IntentConfig parameter, e.g. --set mode=global (repeatable)",
    )


def intent_override(item: str) -> tuple[str, object]:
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
