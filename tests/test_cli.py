import argparse

import pytest

from mpteleop.cli import build_parser, main


def _all_actions(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _all_actions(sub)
        else:
            yield parser.prog, action


def test_every_option_is_documented():
    for prog, action in _all_actions(build_parser()):
        if action.dest == "help":
            continue
        assert action.help, f"{prog}: option {action.option_strings or action.dest} has no help"


def test_primitives_writes_png(tmp_path):
    out = tmp_path / "fig.png"
    assert main(["primitives", "--out", str(out), "--n", "11"]) == 0
    assert out.stat().st_size > 10_000


def test_unknown_option_fails():
    with pytest.raises(SystemExit):
        main(["primitives", "--bogus"])
