import argparse
import importlib
import re
import tomllib
from pathlib import Path

import pytest

from mpteleop.cli import build_parser, main
from mpteleop.cli.options import (
    EXIT_USAGE,
    condition_choices,
    platform_choices,
    scenario_choices,
)
from mpteleop.validators import UsageError

ROOT = Path(__file__).resolve().parents[1]


def _parsers(parser, path=()):
    """(words of the command, parser) of every parser of the tree."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*path, name))


def _all_actions(parser):
    for path, p in _parsers(parser):
        for action in p._actions:
            if not isinstance(action, argparse._SubParsersAction):
                yield path, action


def _required_words(parser):
    """Words that satisfy the parser's required positionals and options."""
    words = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            continue
        if not action.option_strings:
            words.append(sorted(action.choices)[0] if action.choices else "x.npz")
        elif action.required:
            words += [action.option_strings[0], "P1"]
    return words


def _is_numeric(action):
    if action.type is None:
        return False
    try:
        value = action.type("1")
    except (argparse.ArgumentTypeError, ValueError):
        return False
    values = value if isinstance(value, list) else [value]
    return all(isinstance(v, (int, float)) for v in values)


NUMERIC = [
    pytest.param(path, action, id=" ".join((*path, action.option_strings[0])))
    for path, action in _all_actions(build_parser())
    if action.option_strings and _is_numeric(action)
]


def run_cli(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    return code, out, err


def usage_error(argv, capsys):
    """The error line of a usage error of ``argv``, checked to be one line + see-help."""
    code, _, err = run_cli(argv, capsys)
    assert code == EXIT_USAGE, (argv, err)
    lines = err.splitlines()
    assert len(lines) == 2, (argv, err)
    prog = lines[1].removeprefix("see '").removesuffix(" --help'")
    assert lines[1] == f"see '{prog} --help'" and prog.startswith("mpteleop"), err
    assert lines[0].startswith(f"{prog}: error: "), err
    return lines[0]


# ------------------------------------------------------------------ the parser tree
def test_every_option_is_documented():
    for path, action in _all_actions(build_parser()):
        if action.dest == "help":
            continue
        where = " ".join(("mpteleop", *path))
        assert action.help, f"{where}: option {action.option_strings or action.dest} has no help"


def test_every_typed_option_uses_a_validator():
    """No option converts with bare float or int (they take nan, inf, 1e400)."""
    for path, action in _all_actions(build_parser()):
        assert action.type not in (float, int), (path, action.option_strings)
    assert len(NUMERIC) > 40


@pytest.mark.parametrize("path, action", NUMERIC)
@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_every_numeric_option_refuses_non_finite_values(capsys, path, action, bad):
    with pytest.raises(argparse.ArgumentTypeError):
        action.type(bad)
    parser = dict(_parsers(build_parser()))[path]
    argv = [*path, *_required_words(parser), f"{action.option_strings[0]}={bad}"]
    line = usage_error(argv, capsys)
    assert f"argument {'/'.join(action.option_strings)}:" in line, line


def test_shared_options_are_defined_once():
    """--out, --seed, ... are added by one helper each (mpteleop.cli.options)."""
    sources = [p.read_text() for p in (ROOT / "src" / "mpteleop").rglob("*.py")]
    for flag in ("--out", "--seed", "--trials", "--scenarios", "--conditions", "--platform"):
        defined = sum(len(re.findall(rf'add_argument\(\s*"{flag}"', s)) for s in sources)
        assert defined == 1, (flag, defined)
    for flag in (
        "--set",
        "--json",
        "--condition",
        "--scenario",
        "--max-duration",
        "--workers",
        "--executor",
        "--scheduler",
    ):
        defined = sum(len(re.findall(rf'add_argument\(\s*"{flag}"', s)) for s in sources)
        assert defined == 1, (flag, defined)
    uses = {path: {a.dest for a in p._actions} for path, p in _parsers(build_parser())}
    assert sum("out" in dests for dests in uses.values()) == 10  # … study and sweep
    assert sum("executor" in dests for dests in uses.values()) == 2
    assert sum("seed" in dests for dests in uses.values()) == 5


def test_entry_point_is_main():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    module, _, name = scripts["mpteleop"].partition(":")
    assert getattr(importlib.import_module(module), name) is main


# ------------------------------------------------------------------ usage errors
@pytest.mark.parametrize(
    "argv, prog",
    [
        ([], "mpteleop"),
        (["nonsense"], "mpteleop"),
        (["primitives", "--bogus"], "mpteleop primitives"),
        (["primitives", "--n", "0"], "mpteleop primitives"),
        (["probe", "--omega", "nan"], "mpteleop probe"),
        (["plot", "belief"], "mpteleop plot"),
        (["study", "quadrotor", "--trials", "0"], "mpteleop study"),
        (["humanoid"], "mpteleop humanoid"),
        (["humanoid", "turns", "--steps", "1"], "mpteleop humanoid turns"),
        (["humanoid", "optimise-gait", "--dt", "inf"], "mpteleop humanoid optimise-gait"),
        (["drive", "--fps", "0"], "mpteleop drive"),
        (["drive", "--size", "infxinf"], "mpteleop drive"),
        (["experiment"], "mpteleop experiment"),
        (["primitives", "--ros-args", "-p", "x:=1"], "mpteleop"),
        (["probe", "--set", "window"], "mpteleop probe"),  # found after parsing
        (["study", "quadrotor", "--operators", "A,Q"], "mpteleop study"),
    ],
    ids=repr,
)
def test_a_usage_error_is_one_line_and_the_help_pointer(capsys, argv, prog):
    line = usage_error(argv, capsys)
    assert line.startswith(f"{prog}: error: "), line


@pytest.mark.parametrize(
    "argv, message",
    [
        (["nonsense"], "unknown command 'nonsense'; valid: primitives, probe, plot"),
        (["humanoid", "magic"], "unknown action 'magic'; valid: build-library, summary"),
        (
            ["drive", "--scenario", "magic"],
            "unknown scenario 'magic'; valid: racetrack, lemniscate, forest, forest-tight, "
            "warehouse, warehouse-tight",
        ),
        (
            ["drive", "--condition", "magic"],
            "unknown condition 'magic'; valid: none, lowpass, adaptive, adaptive-paper",
        ),
        (
            ["drive", "--platform", "magic"],
            "unknown platform 'magic'; valid: quadrotor, kinematic",
        ),
        (["drive", "--device", "magic"], "unknown device 'magic'; valid: auto, gamepad, keyboard"),
        (
            ["study", "quadrotor", "--conditions", "none,magic"],
            "unknown condition 'magic'; valid: none, lowpass, adaptive, adaptive-paper, oracle",
        ),
        (
            ["study", "quadrotor", "--scenarios", "magic"],
            "unknown scenario 'magic'; valid: racetrack, lemniscate, forest, forest-tight, "
            "warehouse, warehouse-tight, circle, sinusoid",
        ),
        (
            ["study", "quadrotor", "--scenarios", "circle"],
            "unknown scenario 'circle' of the quadrotor platform; valid: racetrack, lemniscate",
        ),
        (
            ["study", "humanoid", "--scenarios", "racetrack"],
            "unknown scenario 'racetrack' of the humanoid platform; valid: circle, sinusoid",
        ),
        (["study", "magic"], "unknown platform 'magic'; valid: quadrotor, kinematic, humanoid"),
        (["study", "humanoid", "--model", "magic"], "unknown model 'magic'; valid: default, map"),
        (["study", "quadrotor", "--model", "full"], "unknown model 'full' of platform"),
        (["probe", "--preset", "magic"], "unknown preset 'magic'; valid: anticipating"),
        (["plot", "magic", "r.npz"], "unknown figure 'magic'; valid: belief, subsample"),
        (
            ["experiment", "--participant", "P1", "--scenarios", "racetrack,magic"],
            "unknown scenario 'magic'; valid: racetrack, lemniscate, forest, forest-tight, "
            "warehouse, warehouse-tight",
        ),
    ],
    ids=repr,
)
def test_invalid_choices_name_the_valid_ones(capsys, argv, message):
    line = usage_error(argv, capsys)
    assert message in line, line
    assert "[" not in line and "choose from" not in line and "', '" not in line, line


def test_drive_takes_only_the_scenarios_its_help_lists(capsys):
    parser = dict(_parsers(build_parser()))[("drive",)]
    (scenario,) = [a for a in parser._actions if a.dest == "scenario"]
    arcs = ("racetrack", "lemniscate", "forest", "forest-tight", "warehouse", "warehouse-tight")
    assert tuple(scenario.choices) == arcs
    assert ", ".join(arcs) in scenario.help
    for name in ("circle", "sinusoid"):
        line = usage_error(["drive", "--scenario", name, "--frames", "1"], capsys)
        assert f"unknown scenario '{name}'; valid: {', '.join(arcs)}" in line
    line = usage_error(["experiment", "--participant", "P1", "--scenarios", "circle"], capsys)
    assert f"unknown scenario 'circle'; valid: {', '.join(arcs)}" in line


# ------------------------------------------------------------------ names
def test_choices_are_the_registries():
    from mpteleop.app.session import session_conditions, session_platforms
    from mpteleop.conditions import condition_names
    from mpteleop.platforms import PLATFORMS, platform_names

    assert condition_choices() == condition_names()
    assert condition_choices(live=True) == session_conditions() == condition_names("product")
    assert platform_choices() == platform_names()
    assert platform_choices(live=True) == session_platforms() == ("quadrotor", "kinematic")
    arcs = ("racetrack", "lemniscate", "forest", "forest-tight", "warehouse", "warehouse-tight")
    assert scenario_choices() == (*arcs, "circle", "sinusoid")
    for p in PLATFORMS:
        assert scenario_choices(p.name) == p.all_scenarios
    with pytest.raises(UsageError, match="unknown platform 'moon'; valid: quadrotor"):
        scenario_choices("moon")


# ------------------------------------------------------------------ commands
def test_primitives_writes_png(tmp_path):
    out = tmp_path / "fig.png"
    assert main(["primitives", "--out", str(out), "--n", "11"]) == 0
    assert out.stat().st_size > 10_000


def test_unknown_option_fails():
    with pytest.raises(SystemExit):
        main(["primitives", "--bogus"])


def test_range_and_list_types():
    from mpteleop.validators import finite_floats, int_range

    assert int_range(2)("2") == 2 and int_range(0, 9)("9") == 9
    for bad in ("1", "x", "1.5"):
        with pytest.raises(argparse.ArgumentTypeError):
            int_range(2)(bad)
    with pytest.raises(argparse.ArgumentTypeError, match=r"in \[0, 9\]"):
        int_range(0, 9)("10")
    assert finite_floats("0.1, 0.2") == [0.1, 0.2] and finite_floats("") == []
    for bad in ("0.1,nan", "inf", "0.1,x"):
        with pytest.raises(argparse.ArgumentTypeError):
            finite_floats(bad)
