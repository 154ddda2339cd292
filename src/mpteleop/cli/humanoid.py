"""``mpteleop humanoid ACTION``: the parser; the commands are :mod:`mpteleop.humanoid.commands`."""

from __future__ import annotations

import argparse

from mpteleop.biped.sizes import DEFAULT_JOINTS, JOINT_COUNTS
from mpteleop.cli.options import add_command, add_out, add_workers
from mpteleop.validators import (
    finite_float,
    finite_floats,
    int_range,
    positive_float,
    positive_int,
)


def _command(name: str):
    """The command ``name`` of :mod:`mpteleop.humanoid.commands` (imported when it runs)."""

    def run(args: argparse.Namespace) -> int:
        from mpteleop.humanoid import commands

        return getattr(commands, name)(args)

    run.__name__ = name
    return run


def _add_cache_dir(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--cache-dir",
        default=None,
        help="cache folder (default $MPTELEOP_CACHE/humanoid or ~/.cache/mpteleop/humanoid)",
    )


def _add_force(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--force", action="store_true", help=help)


def _add_spec_options(p: argparse.ArgumentParser) -> None:
    """The options of the gait library's spec, and its cache folder."""
    p.add_argument("--n-psi", type=positive_int, default=101, help="headings (odd, default 101)")
    p.add_argument(
        "--psi-max",
        type=positive_float,
        default=0.4,
        help="heading range ±psi_max, rad per step, also the steering's saturation (default 0.4)",
    )
    p.add_argument(
        "--n-table", type=positive_int, default=21, help="fast-path table grid per axis (21)"
    )
    _add_cache_dir(p)


def add_parser(subparsers) -> None:
    """Register ``humanoid`` and its actions on ``subparsers``."""
    p = subparsers.add_parser(
        "humanoid",
        help="the walking biped: build the gait library, check the fast path, draw it",
        description="Gait library of the 3-D walking biped (G1 legs, HZD, DLQR heading).",
    )
    sub = p.add_subparsers(dest="humanoid_command", metavar="ACTION", required=True)
    _add_build_library(sub)
    _add_summary(sub)
    _add_verify_fast_path(sub)
    _add_animate(sub)
    _add_optimise_gait(sub)
    _add_turns(sub)
    _add_search_design(sub)
    _add_figures(sub)


def _add_build_library(sub) -> None:
    """``mpteleop humanoid build-library``."""
    b = add_command(
        sub,
        "build-library",
        _command("build_library"),
        help="compute (or load) the gait library and cache it",
        description="Run the whole pipeline on the full simulation and cache it on disk; "
        "a cached library of the same code version and spec is only loaded.",
    )
    _add_spec_options(b)
    add_workers(b, 2, "processes (default 2)")
    _add_force(b, "rebuild even if cached")
    add_out(b, None, "also write the tables to this .npz")


def _add_summary(sub) -> None:
    """``mpteleop humanoid summary``."""
    s = add_command(
        sub,
        "summary",
        _command("summary"),
        help="print the per-heading table of a cached library",
    )
    _add_spec_options(s)
    s.add_argument("--rows", type=positive_int, default=10, help="rows to print (about)")


def _add_verify_fast_path(sub) -> None:
    """``mpteleop humanoid verify-fast-path``."""
    v = add_command(
        sub,
        "verify-fast-path",
        _command("verify_fast_path"),
        help="walk a circle with the full simulation and with the step map; compare",
        description="Walk n steps of a circle (pursuit on the heading) with both models "
        "and print the largest differences of the stance-foot positions and headings.",
    )
    _add_spec_options(v)
    v.add_argument("--steps", type=positive_int, default=840, help="steps (840 ≈ one lap)")
    v.add_argument("--radius", type=positive_float, default=20.0, help="circle radius, m")


def _add_animate(sub) -> None:
    """``mpteleop humanoid animate``."""
    a = add_command(
        sub,
        "animate",
        _command("animate"),
        help="stick-figure film strip (.png) or animation (.gif) of the walker",
    )
    _add_spec_options(a)
    add_out(a, "docs/figures/humanoid_walker.png", "output PNG (or .gif: an animation)")
    a.add_argument("--steps", type=positive_int, default=2, help="steps to draw")
    a.add_argument("--psi", type=finite_float, default=0.0, help="heading command, rad")


def _add_optimise_gait(sub) -> None:
    """``mpteleop humanoid optimise-gait``."""
    # the defaults are GaitRecipe()'s (tested; not imported here: it needs pinocchio)
    o = add_command(
        sub,
        "optimise-gait",
        _command("optimise_gait"),
        help="trajectory optimisation (SLSQP, IPOPT) of the gait's Bezier coefficients",
        description="Optimisation on the full simulation: the straight gait's coefficients "
        "(periodic orbit, CoP, friction, torque, clearance, landing-tilt and step "
        "constraints; largest CoP margin with SLSQP, then least torque squared per metre "
        "with SLSQP, kept if feasible, or with IPOPT and/or a restoration, the least-cost "
        "feasible candidate kept), then the steering direction for a steady turn "
        "(SLSQP), then the steered cost phase: the straight coefficients again, for least "
        "torque squared with every turn of the steering schedule held (IPOPT). The "
        "defaults make the gait the library uses (--package writes it there). Cached, "
        "each stage under its settings.",
    )
    o.add_argument(
        "--turn",
        type=finite_float,
        default=0.4,
        help="steady turn of the steering optimisation, rad/step (0.4; 0: none; it must "
        "exceed the --warm-turns)",
    )
    o.add_argument(
        "--warm-turns",
        type=finite_floats,
        default=[0.15, 0.275],
        help="smaller turns optimised first, each from the previous, comma-separated "
        "rad/step (0.15,0.275; empty: none)",
    )
    o.add_argument(
        "--min-margin",
        type=finite_float,
        default=0.024,
        help="CoP margin the cost phase keeps at least (or the margin phase's less 1 mm), "
        "m (0.024)",
    )
    o.add_argument(
        "--iterations",
        type=positive_int,
        default=20,
        help="SLSQP iterations of the straight gait's margin phase (20)",
    )
    o.add_argument(
        "--cost-iterations",
        type=positive_int,
        default=15,
        help="iterations of the straight gait's cost phase (15)",
    )
    o.add_argument(
        "--solver",
        choices=("slsqp", "ipopt"),
        default="slsqp",
        help="the cost phase's solver: SLSQP or IPOPT (casadi) (slsqp)",
    )
    o.add_argument(
        "--step-bound",
        type=positive_float,
        default=None,
        help="the cost phase keeps every coefficient within this of the margin phase's "
        "result, rad or m/s (default: unbounded)",
    )
    o.add_argument(
        "--restore-iterations",
        type=int_range(0),
        default=0,
        help="SLSQP iterations restoring feasibility from the cost phase's last iterate "
        "if it violates a row (0: none)",
    )
    o.add_argument(
        "--turn-iterations",
        type=positive_int,
        default=16,
        help="SLSQP iterations of each steering optimisation (16)",
    )
    o.add_argument(
        "--turn-restore-iterations",
        type=int_range(0),
        default=0,
        help="SLSQP iterations restoring feasibility after each steering optimisation "
        "if its result violates a row, its CoP rows held to the phase's margin less 1 mm "
        "(at most 15 mm) (0: none)",
    )
    o.add_argument(
        "--steered-cost-iterations",
        type=int_range(0),
        default=40,
        help="IPOPT iterations of the steered cost phase after the steering: the straight "
        "coefficients re-optimised for least torque squared with every turn of the "
        "schedule held (40; 0: none, the gait is then the CoP-margin optimum; --turn 0: "
        "none)",
    )
    o.add_argument(
        "--steered-min-margin",
        type=finite_float,
        default=0.015,
        help="CoP margin the steered cost phase keeps on the straight step and every turn's "
        "steps, m (0.015)",
    )
    o.add_argument(
        "--steered-step-bound",
        type=positive_float,
        default=0.1,
        help="the steered cost phase keeps every coefficient within this of its start, "
        "rad or m/s (0.1)",
    )
    o.add_argument(
        "--steered-restore-iterations",
        type=int_range(0),
        default=15,
        help="SLSQP iterations restoring feasibility from the steered cost phase's last "
        "iterate if it violates a row (15)",
    )
    o.add_argument("--dt", type=positive_float, default=0.005, help="integration step, s (0.005)")
    _add_joints(
        o,
        "the model's actuated joints: 15 (legs and waist: the 6-DoF base and 15 joints "
        "of the paper) or 12 (legs, waist locked upright) (15)",
    )
    add_workers(
        o,
        2,
        "processes simulating each Jacobian's candidates (default 2; the result "
        "does not depend on it)",
    )
    _add_cache_dir(o)
    _add_force(o, "recompute even if cached")
    o.add_argument("--start", default=None, help="first iterate: a gait .npz (default: design)")
    o.add_argument("--no-cost-phase", action="store_true", help="straight: margin phase only")
    add_out(o, None, "also write the gait to this .npz")
    o.add_argument(
        "--package",
        action="store_true",
        help="also write the shipped gait of its model: the library's "
        "(mpteleop/biped/data/optimised_gait.npz; 15 joints) or the 12-joint one "
        "(optimised_gait_12.npz)",
    )


def _add_turns(sub) -> None:
    """``mpteleop humanoid turns``."""
    tu = add_command(
        sub,
        "turns",
        _command("turns"),
        help="CoP margins of steady turns of the shipped gait (full simulation)",
        description="Walk steady turns both ways from the straight orbit and print each "
        "turn's smallest centre-of-pressure margin (first step, later steps), landing tilt, "
        "torque saturations and heading change per step.",
    )
    tu.add_argument(
        "--turns",
        type=finite_floats,
        default=[0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4],
        help="turns, rad per step, comma-separated (0.05,...,0.4)",
    )
    tu.add_argument("--steps", type=int_range(2), default=8, help="steps per turn (8, >= 2)")
    which = tu.add_mutually_exclusive_group()
    which.add_argument("--gait", default=None, help="a gait .npz (default: the shipped gait)")
    _add_joints(
        which,
        "the shipped gait of this model: 15 joints (legs and waist; the library's) or 12 "
        "(waist locked) (15)",
    )


def _add_joints(parser, help_text: str) -> None:
    """``--joints {12,15}``: the walker model's size (default :data:`DEFAULT_JOINTS`)."""
    parser.add_argument(
        "--joints", type=positive_int, choices=JOINT_COUNTS, default=DEFAULT_JOINTS, help=help_text
    )


def _add_search_design(sub) -> None:
    """``mpteleop humanoid search-design``."""
    sd = add_command(
        sub,
        "search-design",
        _command("search_design"),
        help="search the keyframe design for the largest centre-of-pressure margin",
        description="Nelder-Mead over the GaitDesign numbers on the simulated orbit and "
        "steady turns; prints the best design (the defaults come from this search).",
    )
    sd.add_argument("--turn", type=finite_float, default=0.05, help="steady turn, rad/step (0.05)")
    sd.add_argument("--evals", type=positive_int, default=120, help="evaluations (120)")


def _add_figures(sub) -> None:
    """``mpteleop humanoid figures``."""
    f = add_command(sub, "figures", _command("figures"), help="library figures (paper Fig. 4)")
    _add_spec_options(f)
    add_out(f, "docs/figures", "output folder")
