"""The shipped optimised gait is what ``mpteleop humanoid optimise-gait`` makes with its
defaults: the recorded recipe, command, cache key and digest are the current code's, and
the one-command pipeline (straight gait, then steering) runs and writes such a file."""

import shlex
import time

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from mpteleop.biped.optimise import GaitRecipe
from mpteleop.biped.trajopt import PACKAGED_GAIT, gait_digest, load_gait, packaged_gait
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
    # a restoration after each steering optimisation: the turning config's, keyed likewise
    assert "restore_iter" not in GaitRecipe().settings()["turning_config"]
    restoring = _args("--turn-restore-iterations", "10")
    assert gait_recipe(restoring).turning.restore_iter == 10
    assert gait_recipe(restoring).settings()["turning_config"]["restore_iter"] == 10
    assert gait_recipe(restoring).straight == GaitRecipe().straight
    assert gait_recipe(_args_of_command(gait_command(restoring))) == gait_recipe(restoring)
    assert gait_cache_key(gait_recipe(restoring)) != gait_cache_key(GaitRecipe())


@pytest.mark.parametrize("joints", [15, 12])
def test_shipped_gait_is_made_by_the_default_command(joints):
    """The shipped gait of each model (15 joints: the library's; 12: waist locked) is what
    ``optimise-gait --joints N`` makes: its recorded recipe, command, key and digest are
    the current code's, it holds the three turns of the continuation and walks its orbit
    with > 20 mm of CoP margin. If this fails, the defaults or the code changed since it
    was made: rerun ``mpteleop humanoid optimise-gait --joints N --package`` and rebuild
    the libraries."""
    from mpteleop.biped.gait import StepMap, settled_state
    from mpteleop.biped.library import GAIT_CODE_VERSION
    from mpteleop.biped.model import load_g1
    from mpteleop.biped.simulate import Walker

    gait, meta = load_gait(packaged_gait(joints))
    # the 12-joint gait is the CoP-margin optimum: the recipe without the steered phase
    recipe = GaitRecipe(joints=joints) if joints == 15 else GaitRecipe(joints=12, steered=None)
    recorded = (*SETTINGS, "joints", "steered_config") if joints != 12 else SETTINGS
    assert {k: meta[k] for k in recorded} == recipe.settings()
    assert meta["key"] == gait_cache_key(recipe)
    command = meta["command"]  # the 12-joint gait's predates --joints and --steered-...
    command += "" if "--joints" in command else " --joints 12"
    command += "" if "--steered-cost" in command else " --steered-cost-iterations 0"
    assert gait_recipe(_args_of_command(command)) == recipe
    assert meta["digest"] == gait_digest(gait)
    assert meta["code"]["gait_code_version"] == GAIT_CODE_VERSION
    assert "start" not in meta  # from the keyframe design, not from an earlier gait
    assert "turning" in meta and meta["turn"] > 0
    assert gait.n_joints == joints and gait.alpha.shape == (joints - 1, 7)
    # the steering schedule: every turn of the continuation, in order
    assert gait.steer_turns.tolist() == [*recipe.warm_turns, recipe.turn]
    assert [w["turn"] for w in meta["warm_turning"]] == list(recipe.warm_turns)
    bm = load_g1(joints)
    xi = settled_state(bm, gait, recipe.design)  # the keyframe start is off the orbit
    out = StepMap(Walker(bm), gait)(xi)  # GaitFell if it falls
    if recipe.steered is None:
        assert out.result.min_cop_margin > 0.02
        return
    # the steered cost phase ran from the margin optimum of the recipe without it
    assert meta["before_steered"]["key"] == gait_cache_key(recipe.before_steered())
    assert meta["steered"]["cost"] < meta["steered"]["cost0"] and meta["steered"]["cost_phase_kept"]
    assert out.result.min_cop_margin > recipe.steered.min_margin - 5e-4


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
    the shipped gait (one iteration from the design does not give a gait that walks), and
    a continuation of two turns (0.15 then 0.275 rad per step; the default's three are
    checked on the shipped gait's schedule)."""
    from mpteleop.biped.design import design_gait
    from mpteleop.biped.model import load_g1

    out = tmp_path / "gait.npz"
    options = [
        *("--iterations", "1", "--turn-iterations", "1", "--no-cost-phase", "--dt", "0.01"),
        *("--steered-cost-iterations", "0"),
        *("--turn", "0.275", "--warm-turns=0.15"),
        *("--start", str(PACKAGED_GAIT), "--cache-dir", str(tmp_path / "cache")),
        *("--out", str(out)),
    ]
    t0 = time.perf_counter()
    assert main(["humanoid", "optimise-gait", *options]) == 0
    seconds = time.perf_counter() - t0
    gait, meta = load_gait(out)
    start = load_gait(PACKAGED_GAIT)[0]
    recipe = gait_recipe(_args(*options))
    assert recipe.turn == 0.275 and recipe.warm_turns == (0.15,)
    assert recipe.dt == 0.01 and not recipe.straight.cost_phase
    assert {k: meta[k] for k in recipe.settings()} == recipe.settings()
    assert meta["start"]["digest"] == gait_digest(start)
    assert meta["key"] == gait_cache_key(recipe, gait_digest(start))
    assert meta["key"] != gait_cache_key(recipe)
    assert meta["digest"] == gait_digest(gait)
    assert gait_recipe(_args_of_command(meta["command"])) == recipe
    assert meta["code"]["gait_code_version"] and meta["code"]["pinocchio"]
    assert meta["seconds"] == pytest.approx(seconds, rel=0.2)
    # both optimisations ran: one iteration, its Jacobian and its line search
    phases = [meta["straight"], *meta["warm_turning"], meta["turning"]]
    for numbers, n in zip(phases, (74, 70, 70), strict=True):
        # (a phase whose one iteration ends worse than its start keeps the start)
        assert numbers["margin_phase"].startswith("Iteration limit reached")
        assert numbers["n_evaluations"] > n
        assert numbers["cost_phase"] == "not run"
    assert gait.steer_turns.tolist() == [0.15, 0.275]
    assert not np.array_equal(gait.alpha, start.alpha)  # the straight coefficients moved
    designed = design_gait(load_g1(), recipe.design)
    # and the steering directions (a phase whose one iteration ends worse than its start
    # keeps the start, but not both do)
    linear = gait.steer_turns[:, None, None] * designed.dalpha
    assert not np.allclose(gait.steer_offsets, linear)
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
        ("--steered-cost-iterations", "3"),
        ("--steered-cost-iterations", "0"),
    ):
        other = gait_recipe(_args(*options))
        assert straight_cache_key(other) == straight_cache_key(base)
        assert gait_cache_key(other) != gait_cache_key(base)
    for options in (("--iterations", "3"), ("--dt", "0.01"), ("--min-margin", "0.02")):
        assert straight_cache_key(gait_recipe(_args(*options))) != straight_cache_key(base)
    assert straight_cache_key(base, "abc") != straight_cache_key(base)


def test_the_model_size_is_a_recorded_setting(capsys):
    """The model (``--joints``, 15 by default) is recorded and keyed, except 12 (the gaits
    first made had no option and 12 joints, so their settings and keys stand); a first
    iterate of the other model is a usage error."""
    assert GaitRecipe().joints == 15 and GaitRecipe().settings()["joints"] == 15
    locked = _args("--joints", "12")
    recipe = gait_recipe(locked)
    assert recipe.joints == 12 and "joints" not in recipe.settings()
    assert "--joints 12" in gait_command(locked) and "--joints 15" in gait_command(_args())
    assert gait_recipe(_args_of_command(gait_command(locked))) == recipe
    assert gait_cache_key(recipe) != gait_cache_key(GaitRecipe())
    assert straight_cache_key(recipe) != straight_cache_key(GaitRecipe())
    with pytest.raises(ValueError, match="joints"):
        GaitRecipe(joints=13)
    with pytest.raises(SystemExit):
        _args("--joints", "13")
    capsys.readouterr()
    assert main(["humanoid", "optimise-gait", "--joints", "12", "--start", str(PACKAGED_GAIT)]) == 2
    assert "15-joint model" in capsys.readouterr().err


def test_turns_of_the_12_joint_gait_from_the_cli(capsys):
    assert main(["humanoid", "turns", "--joints", "12", "--turns", "0.1", "--steps", "2"]) == 0
    out = capsys.readouterr().out
    assert "the shipped 12-joint gait (12 joints)" in out
    assert [line.split()[:2] for line in out.splitlines()[2:]] == [
        ["0.100", "left"],
        ["0.100", "right"],
    ]
    with pytest.raises(SystemExit):
        main(["humanoid", "turns", "--joints", "12", "--gait", str(PACKAGED_GAIT)])


def test_the_steered_cost_phase_is_a_recorded_setting():
    """``--steered-cost-iterations K`` (40 by default; 0: none) sets the steered cost
    phase (IPOPT, its margin, box and restoration) of the recipe: recorded and keyed only
    when on, its start the recipe without it, the straight gait's key unchanged; it needs
    a steering schedule (``--turn 0``: none)."""
    default = GaitRecipe().steered
    assert default is not None and (default.cost_iter, default.solver) == (40, "ipopt")
    assert (default.min_margin, default.step_bound, default.restore_iter) == (0.015, 0.1, 15)
    off = gait_recipe(_args("--steered-cost-iterations", "0"))
    assert off == GaitRecipe().before_steered() and "steered_config" not in off.settings()
    assert gait_cache_key(off) != gait_cache_key(GaitRecipe())
    args = _args("--steered-cost-iterations", "7", "--steered-min-margin", "0.016")
    recipe = gait_recipe(args)
    steered = recipe.steered
    assert steered is not None and (steered.cost_iter, steered.solver) == (7, "ipopt")
    assert (steered.min_margin, steered.step_bound, steered.restore_iter) == (0.016, 0.1, 15)
    config = recipe.settings()["steered_config"]
    assert (config["cost_iter"], config["solver"], config["step_bound"]) == (7, "ipopt", 0.1)
    assert recipe.before_steered() == off
    assert gait_cache_key(recipe) != gait_cache_key(GaitRecipe())
    assert straight_cache_key(recipe) == straight_cache_key(GaitRecipe())
    assert gait_recipe(_args_of_command(gait_command(args))) == recipe
    assert gait_recipe(_args_of_command(gait_command(_args()))) == GaitRecipe()
    zero = _args("--steered-cost-iterations", "0")
    assert "--steered-step-bound" not in gait_command(zero)
    assert gait_recipe(_args_of_command(gait_command(zero))) == off
    # --turn 0: no schedule, so no steered phase either; the recipe itself refuses one
    no_turn = _args("--turn", "0", "--steered-cost-iterations", "3")
    assert gait_recipe(no_turn).steered is None
    assert "--steered-cost-iterations 0" in gait_command(no_turn)
    with pytest.raises(ValueError, match="steering schedule"):
        GaitRecipe(turn=0.0, warm_turns=())
    bad_options = (
        "--steered-cost-iterations=-1",
        "--steered-step-bound=0",
        "--steered-min-margin=nan",
    )
    for bad in bad_options:
        with pytest.raises(SystemExit):
            _args(bad)


def test_the_steered_cost_phase_starts_from_the_cached_gait_without_it(
    tmp_path, capsys, monkeypatch
):
    """With a steered cost phase the command first takes the gait of the recipe without
    it (here the shipped gait, in the cache under that recipe's key: not optimised again),
    runs the phase from it (a stand-in here) and caches the result under its own key, with
    the start's key, digest and time recorded; the same command again is a cache hit, and
    ``--force`` re-runs only the phase."""
    import shutil
    from dataclasses import replace

    from mpteleop.humanoid import commands

    shipped, shipped_meta = load_gait(PACKAGED_GAIT)
    cache = tmp_path / "cache"
    cache.mkdir()
    before = gait_cache_key(GaitRecipe().before_steered())
    shutil.copy(PACKAGED_GAIT, cache / f"optimised_gait_{before}.npz")
    starts = []

    def stand_in(recipe, gait, meta, log=None, workers=1):
        starts.append(gait_digest(gait))
        moved = replace(gait, alpha=gait.alpha + 1e-3)
        return moved, {**meta, **recipe.settings(), "steered": {"cost": 1.0}}

    monkeypatch.setattr(commands, "optimise_steered_gait", stand_in)
    out = tmp_path / "steered.npz"
    options = ["--steered-cost-iterations", "2", "--cache-dir", str(cache), "--out", str(out)]
    assert main(["humanoid", "optimise-gait", *options]) == 0
    printed = capsys.readouterr().out
    assert "cache hit" in printed and "--steered-cost-iterations 2" in printed
    assert starts == [shipped_meta["digest"]]
    gait, meta = load_gait(out)
    recipe = gait_recipe(_args(*options))
    assert meta["key"] == gait_cache_key(recipe) and meta["digest"] == gait_digest(gait)
    assert meta["before_steered"] == {k: shipped_meta[k] for k in ("key", "digest", "seconds")}
    assert gait_recipe(_args_of_command(meta["command"])) == recipe
    assert meta["steered"] == {"cost": 1.0} and meta["steered_config"]["cost_iter"] == 2
    assert (cache / f"optimised_gait_{meta['key']}.npz").exists()
    assert main(["humanoid", "optimise-gait", *options]) == 0
    assert "cache hit" in capsys.readouterr().out and len(starts) == 1
    assert main(["humanoid", "optimise-gait", *options, "--force"]) == 0
    assert len(starts) == 2 and "cache hit" in capsys.readouterr().out  # the start's
