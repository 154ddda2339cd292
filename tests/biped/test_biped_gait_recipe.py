"""The shipped optimised gait is what ``mpteleop humanoid optimise-gait`` makes with its
defaults: the recorded recipe, command, cache key and digest are the current code's, and
the one-command pipeline (straight gait, then steering) runs and writes such a file."""

import shlex
import time

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from mpteleop.biped.optimise import GaitRecipe
from mpteleop.biped.trajopt import PACKAGED_GAIT, gait_digest, load_gait
from mpteleop.cli import build_parser, main
from mpteleop.humanoid.commands import gait_cache_key, gait_command, gait_recipe, straight_cache_key

SETTINGS = ("design", "dt", "config", "turn", "warm_turns", "turning_config")


def _args(*options: str):
    return build_parser().parse_args(["humanoid", "optimise-gait", *options])


def _args_of_command(command: str):
    words = shlex.split(command)
    assert words[:3] == ["mpteleop", "humanoid", "optimise-gait"]
    return build_parser().parse_args(words[1:])


def test_cli_defaults_are_the_recipe():
    args = _args()
    assert gait_recipe(args) == GaitRecipe()
    # the recorded command spells out every setting and parses back to them
    again = _args_of_command(gait_command(args))
    assert gait_recipe(again) == GaitRecipe()
    assert gait_command(again) == gait_command(args)
    # an option changes the recipe, its command and its cache key
    other = _args("--iterations", "3", "--turn", "0.3", "--warm-turns=0.1", "--solver", "slsqp")
    other = _args(*shlex.split(gait_command(other))[3:], "--step-bound", "0.05")
    assert gait_recipe(other).straight.max_iter == 3 and gait_recipe(other).turn == 0.3
    assert gait_recipe(other).straight.solver == "slsqp"
    assert gait_recipe(other).straight.step_bound == 0.05
    assert gait_recipe(other).warm_turns == (0.1,)
    assert gait_recipe(_args("--warm-turns=")).warm_turns == ()
    assert gait_recipe(_args_of_command(gait_command(other))) == gait_recipe(other)
    assert gait_cache_key(gait_recipe(other)) != gait_cache_key(GaitRecipe())
    # settings added later are recorded (and keyed) only away from the original algorithm's
    # values, so earlier gait files and cache keys stay valid
    assert not {"solver", "step_bound", "restore_iter"} & set(GaitRecipe().settings()["config"])
    ipopt = _args("--solver", "ipopt", "--step-bound", "0.1", "--restore-iterations", "5")
    config = gait_recipe(ipopt).settings()["config"]
    assert (config["solver"], config["step_bound"], config["restore_iter"]) == ("ipopt", 0.1, 5)
    assert gait_recipe(_args_of_command(gait_command(ipopt))) == gait_recipe(ipopt)
    assert gait_cache_key(gait_recipe(ipopt)) != gait_cache_key(GaitRecipe())


def test_shipped_gait_is_made_by_the_default_command():
    """If this fails, the defaults or the code changed since the shipped gait was made:
    rerun ``mpteleop humanoid optimise-gait --package`` and rebuild the libraries."""
    from mpteleop.biped.library import GAIT_CODE_VERSION

    gait, meta = load_gait(PACKAGED_GAIT)
    recipe = GaitRecipe()
    assert {k: meta[k] for k in SETTINGS} == recipe.settings()
    assert meta["key"] == gait_cache_key(recipe)
    assert gait_recipe(_args_of_command(meta["command"])) == recipe
    assert meta["digest"] == gait_digest(gait)
    assert meta["code"]["gait_code_version"] == GAIT_CODE_VERSION
    assert "start" not in meta  # from the keyframe design, not from an earlier gait
    assert "turning" in meta and meta["turn"] > 0
    # the steering schedule: every turn of the continuation, in order
    assert gait.steer_turns.tolist() == [*recipe.warm_turns, recipe.turn]
    assert [w["turn"] for w in meta["warm_turning"]] == list(recipe.warm_turns)


def test_recipe_refuses_a_continuation_that_does_not_increase():
    for warm, turn in (((0.2, 0.1), 0.4), ((0.15,), 0.1), ((0.0,), 0.4), ((0.15,), 0.0)):
        with pytest.raises(ValueError, match="warm_turns"):
            GaitRecipe(turn=turn, warm_turns=warm)
    with pytest.raises(ValueError, match="tuple of floats"):
        GaitRecipe(warm_turns=[0.15])  # type: ignore[arg-type]
    for bad in ("--warm-turns=0.1,x", "--warm-turns=nan", "--warm-turns=0.1,inf"):
        with pytest.raises(SystemExit):
            _args(bad)
    # --turn 0: no steering, so no continuation; a turn below the warm turns is a usage error
    none = gait_recipe(_args("--turn", "0"))
    assert none.turn == 0.0 and none.warm_turns == ()
    assert gait_recipe(_args_of_command(gait_command(_args("--turn", "0")))) == none
    from mpteleop.validators import UsageError

    with pytest.raises(UsageError, match="warm_turns"):
        gait_recipe(_args("--turn", "0.2"))
    assert main(["humanoid", "optimise-gait", "--turn", "0.2"]) == 2


def test_one_command_runs_straight_and_turning(tmp_path, capsys):
    """The pipeline with one SLSQP iteration per phase (10 ms steps, no cost phase), from
    the shipped gait (one iteration from the design does not give a gait that walks)."""
    from mpteleop.biped.design import design_gait
    from mpteleop.biped.model import load_g1

    out = tmp_path / "gait.npz"
    options = [
        *("--iterations", "1", "--turn-iterations", "1", "--no-cost-phase", "--dt", "0.01"),
        *("--start", str(PACKAGED_GAIT), "--cache-dir", str(tmp_path / "cache")),
        *("--out", str(out)),
    ]
    t0 = time.perf_counter()
    assert main(["humanoid", "optimise-gait", *options]) == 0
    seconds = time.perf_counter() - t0
    gait, meta = load_gait(out)
    start = load_gait(PACKAGED_GAIT)[0]
    recipe = gait_recipe(_args(*options))
    assert recipe.turn == 0.4 and recipe.warm_turns == (0.15, 0.275)
    assert recipe.dt == 0.01 and not recipe.straight.cost_phase
    assert {k: meta[k] for k in SETTINGS} == recipe.settings()
    assert meta["start"]["digest"] == gait_digest(start)
    assert meta["key"] == gait_cache_key(recipe, gait_digest(start))
    assert meta["key"] != gait_cache_key(recipe)
    assert meta["digest"] == gait_digest(gait)
    assert gait_recipe(_args_of_command(meta["command"])) == recipe
    assert meta["code"]["gait_code_version"] and meta["code"]["pinocchio"]
    assert meta["seconds"] == pytest.approx(seconds, rel=0.2)
    # both optimisations ran: one iteration, its Jacobian and its line search
    phases = [meta["straight"], *meta["warm_turning"], meta["turning"]]
    for numbers, n in zip(phases, (59, 55, 55, 55), strict=True):
        # (one iteration at 0.4 rad from a poor start ends worse still: the start is kept)
        assert numbers["margin_phase"].startswith("Iteration limit reached")
        assert numbers["n_evaluations"] > n
        assert numbers["cost_phase"] == "not run"
    assert gait.steer_turns.tolist() == [0.15, 0.275, 0.4]
    assert not np.array_equal(gait.alpha, start.alpha)  # the straight coefficients moved
    designed = design_gait(load_g1(), recipe.design)
    assert not np.allclose(gait.dalpha, designed.dalpha)  # and the steering direction
    assert meta["orbit"]["step_length"] > 0.1 and meta["orbit"]["min_cop_margin"] > 0
    # the same options again: the cached file, not a new run
    capsys.readouterr()
    assert main(["humanoid", "optimise-gait", *options]) == 0
    assert "cache hit" in capsys.readouterr().out
    assert gait_digest(load_gait(out)[0]) == meta["digest"]


def test_straight_cache_key_ignores_the_steering_settings():
    """The straight gait kept between the two optimisations does not depend on the
    steering's turns or iterations, so changing those does not re-run it."""
    base = gait_recipe(_args())
    for options in (
        ("--turn-iterations", "3"),
        ("--turn", "0.3", "--warm-turns=0.1"),
        ("--turn", "0"),
    ):
        other = gait_recipe(_args(*options))
        assert straight_cache_key(other) == straight_cache_key(base)
        assert gait_cache_key(other) != gait_cache_key(base)
    for options in (("--iterations", "3"), ("--dt", "0.01"), ("--min-margin", "0.02")):
        assert straight_cache_key(gait_recipe(_args(*options))) != straight_cache_key(base)
    assert straight_cache_key(base, "abc") != straight_cache_key(base)


def test_the_15_joint_model_is_a_recorded_setting(capsys):
    """``--joints 15`` (legs and waist) is recorded and keyed; the 12-joint default is not
    recorded, so the shipped gait's settings and key are those of before the option; a
    first iterate of the other model is a usage error."""
    assert "joints" not in GaitRecipe().settings()
    waist = _args("--joints", "15")
    recipe = gait_recipe(waist)
    assert recipe.joints == 15 and recipe.settings()["joints"] == 15
    assert "--joints 15" in gait_command(waist)
    assert gait_recipe(_args_of_command(gait_command(waist))) == recipe
    assert gait_cache_key(recipe) != gait_cache_key(GaitRecipe())
    assert straight_cache_key(recipe) != straight_cache_key(GaitRecipe())
    with pytest.raises(ValueError, match="joints"):
        GaitRecipe(joints=13)
    with pytest.raises(SystemExit):
        _args("--joints", "13")
    capsys.readouterr()
    assert main(["humanoid", "optimise-gait", "--joints", "15", "--start", str(PACKAGED_GAIT)]) == 2
    assert "12-joint model" in capsys.readouterr().err


def test_the_shipped_15_joint_gait_is_made_by_its_command():
    """The 15-joint gait shipped alongside is what ``optimise-gait --joints 15`` makes: its
    recorded recipe, command and key are the current code's, it holds 14 joint outputs and
    the three turns of the continuation, and it walks its orbit with > 20 mm of margin."""
    from mpteleop.biped.design import initial_state
    from mpteleop.biped.gait import StepMap, reduced_state
    from mpteleop.biped.library import GAIT_CODE_VERSION
    from mpteleop.biped.model import load_g1
    from mpteleop.biped.simulate import SimConfig, Walker
    from mpteleop.biped.trajopt import PACKAGED_WAIST_GAIT

    gait, meta = load_gait(PACKAGED_WAIST_GAIT)
    recipe = GaitRecipe(joints=15)
    assert {k: meta[k] for k in (*SETTINGS, "joints")} == recipe.settings()
    assert meta["key"] == gait_cache_key(recipe)
    assert gait_recipe(_args_of_command(meta["command"])) == recipe
    assert meta["digest"] == gait_digest(gait)
    assert meta["code"]["gait_code_version"] == GAIT_CODE_VERSION
    assert gait.n_joints == 15 and gait.alpha.shape == (14, 7)
    assert gait.steer_turns.tolist() == [*recipe.warm_turns, recipe.turn]
    bm = load_g1(15)
    q, v = initial_state(bm, recipe.design)
    warm = StepMap(Walker(bm, SimConfig(check_falls=False)), gait)
    xi = reduced_state(bm, q, v, "left")
    for _ in range(3):  # the keyframe start is off the orbit (as the recipe's start)
        xi = warm(xi).xi
    out = StepMap(Walker(bm), gait)(xi)  # GaitFell if it falls
    assert out.result.min_cop_margin > 0.02


def test_turns_of_the_15_joint_gait_from_the_cli(capsys):
    assert main(["humanoid", "turns", "--joints", "15", "--turns", "0.1", "--steps", "2"]) == 0
    out = capsys.readouterr().out
    assert "the 15-joint gait (15 joints)" in out and out.count("0.100") == 2
    with pytest.raises(SystemExit):
        main(["humanoid", "turns", "--joints", "15", "--gait", str(PACKAGED_GAIT)])
