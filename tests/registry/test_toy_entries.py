"""A condition and a platform are each one new module plus one registry line.

The toy modules are written to a temporary folder; ``add_module`` is the registry line.
Once registered they are offered everywhere a condition or a platform is named: the study
config, the trial, ``build_env``, the live window's choices and the CLI.
"""

import sys
import textwrap

import pytest

from mpteleop.conditions import CONDITIONS, condition_names
from mpteleop.platforms import PLATFORMS, platform_names

TOY_CONDITION = """
from mpteleop.assist.lowpass import LowPassPolicy
from mpteleop.conditions.base import Condition

CONDITION = Condition(
    name="toy-heavy-filter",
    summary="a heavier EMA (weight 0.2 of the newest input)",
    role="product",
    build=lambda ctx: LowPassPolicy(alpha=0.2, rate="tick"),
)
"""

TOY_PLATFORM = """
from mpteleop.platforms._arcs import arc_library_text
from mpteleop.platforms.base import Platform
from mpteleop.primitives import ground_library
from mpteleop.vehicles.kinematic import KinematicVehicle

PLATFORM = Platform(
    name="toy-rover",
    summary="a slow ground rover, 21 yaw rates, stick read at 5 Hz",
    scenarios=("lemniscate",),
    build_library=lambda scenario: ground_library(n=21, v_x=scenario.forward_speed),
    build_vehicle=lambda library, model: KinematicVehicle(),
    input_rate_hz=lambda library: 5.0,
    library_text=arc_library_text,
    study_out="mpteleop-out/study-toy",
)
"""


@pytest.fixture
def toys(tmp_path, monkeypatch):
    (tmp_path / "toy_condition.py").write_text(textwrap.dedent(TOY_CONDITION))
    (tmp_path / "toy_platform.py").write_text(textwrap.dedent(TOY_PLATFORM))
    monkeypatch.syspath_prepend(str(tmp_path))
    CONDITIONS.add_module("toy_condition")  # the one registry line of each
    PLATFORMS.add_module("toy_platform")
    yield
    CONDITIONS.remove("toy-heavy-filter")
    PLATFORMS.remove("toy-rover")
    for name in ("toy_condition", "toy_platform"):
        sys.modules.pop(name, None)


def test_toy_entries_are_offered_everywhere(toys, tmp_path):
    from mpteleop.app.session import session_conditions, session_platforms
    from mpteleop.env.factory import build_env
    from mpteleop.study.config import StudyConfig
    from mpteleop.study.runner import run_study

    assert condition_names()[-1] == "toy-heavy-filter" and platform_names()[-1] == "toy-rover"
    assert "toy-heavy-filter" in session_conditions() and "toy-rover" in session_platforms()
    env = build_env("toy-rover", "toy-heavy-filter", "lemniscate")
    assert env.library.size == 21 and env.tick == pytest.approx(0.2)
    cfg = StudyConfig(
        platform="toy-rover",
        operators=("B",),
        conditions=("none", "toy-heavy-filter"),
        trials=1,
        max_duration=4.0,
        workers=1,
        out=str(tmp_path / "study"),
    )
    assert cfg.scenarios == ("lemniscate",)
    run = run_study(cfg, progress=False)
    assert not run.failures and len(run.outcomes) == 2
    rows = {r["condition"]: r for r in run.rows}
    assert rows["toy-heavy-filter"]["platform"] == "toy-rover"
    assert rows["none"]["n_inputs"] > 0
    report = (tmp_path / "study" / "report.md").read_text()
    assert "toy-heavy-filter: a heavier EMA" in report and "21 omega primitives" in report


def test_toy_entries_are_cli_choices(toys, capsys):
    from mpteleop.cli import build_parser

    args = build_parser().parse_args(["study", "toy-rover", "--conditions", "toy-heavy-filter"])
    assert args.platform == "toy-rover"
    help_text = build_parser().format_help()
    assert "study" in help_text


def test_registries_refuse_what_is_not_an_entry(tmp_path, monkeypatch):
    from mpteleop.registry import UnknownNameError

    (tmp_path / "not_a_condition.py").write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(TypeError, match="has no CONDITION"):
        CONDITIONS.add_module("not_a_condition")
    with pytest.raises(UnknownNameError, match="valid: none, lowpass"):
        CONDITIONS.get("magic")
    with pytest.raises(UnknownNameError, match="unknown platform 'boat'"):
        PLATFORMS.get("boat")
    (tmp_path / "dup_condition.py").write_text("from mpteleop.conditions.none import CONDITION\n")
    with pytest.raises(ValueError, match="registered twice"):
        CONDITIONS.add_module("dup_condition")
    assert "none" in condition_names() and len(condition_names()) == 7
