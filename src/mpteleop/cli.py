"""The ``mpteleop`` command line: thin wrappers over the library."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _cmd_primitives(args: argparse.Namespace) -> int:
    from mpteleop.figures.primitives import draw_primitives_figure

    out = draw_primitives_figure(Path(args.out), n=args.n, steps=args.steps, seed=args.seed)
    print(f"wrote {out}")
    return 0


def _cmd_probe(args: argparse.Namespace) -> int:
    import json
    from dataclasses import replace

    from mpteleop.intent import IntentConfig, table3_lwpr
    from mpteleop.probe import ProbeConfig, format_probe, run_probe

    overrides = {}
    for item in args.set or []:
        key, _, value = item.partition("=")
        if key not in IntentConfig.field_names() or key in ("lwpr", "bases"):
            raise ValueError(f"--set: unknown or unsupported intent parameter {key!r}")
        overrides[key] = (
            None if value == "None" else type(getattr(IntentConfig(), key) or 0.0)(value)
        )
    lwpr = {
        "library": {},
        "table3": table3_lwpr(1.0),
        "table3-noprune": {**table3_lwpr(1.0), "w_prune": 1.0},
        "table3-noprune-lowpenalty": {**table3_lwpr(1.0), "w_prune": 1.0, "penalty": 1e-6},
    }[args.lwpr]
    bases = tuple(args.bases.split(",")) if args.bases else IntentConfig().bases
    intent = replace(IntentConfig(), lwpr=lwpr, bases=bases, **overrides)
    cfg = ProbeConfig(seed=args.seed, noise=args.noise, omega=args.omega)
    result = run_probe(cfg, intent, record=args.record)
    if args.json:
        print(json.dumps(result))
    else:
        print(format_probe(result))
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from mpteleop.figures.belief import draw_belief, draw_subsample
    from mpteleop.recording import load_run

    run = load_run(args.run)
    if args.what == "belief":
        out = draw_belief(run, args.times, Path(args.out), dim=args.dim)
    else:
        out = draw_subsample(run, Path(args.out))
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (every option has a help text; see tests/test_cli.py)."""
    parser = argparse.ArgumentParser(
        prog="mpteleop",
        description="Assistive teleoperation through motion primitives and intent inference.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "primitives",
        help="draw primitive libraries and a concatenated trajectory (paper Fig. 3)",
        description="Draw a ground and an air forward-arc library and a trajectory "
        "concatenated from selected primitives to a PNG.",
    )
    p.add_argument("--out", default="mpteleop-out/primitives.png", help="output PNG path")
    p.add_argument(
        "--n",
        type=_positive_int,
        default=21,
        help="grid values per axis to draw (Table 4 uses 101; 21 is readable)",
    )
    p.add_argument(
        "--steps",
        type=_positive_int,
        default=4,
        help="number of inputs in the concatenated trajectory (panel c)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the random stick sequence")
    p.set_defaults(func=_cmd_primitives)

    p = sub.add_parser(
        "probe",
        help="diagnose the adaptive policy on scripted operator streams",
        description="Drive the adaptive policy with a constant noisy intent, intent steps "
        "across the range and a forced uniform belief; print belief concentration, "
        "subsample size, executed vs raw std, retention time, agreement with direct and "
        "per-step timing.",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--seed", type=int, default=0, help="seed of the scripted streams and policy")
    p.add_argument(
        "--noise",
        type=float,
        default=0.15,
        help="stick noise σ of the constant stream, stick units",
    )
    p.add_argument("--omega", type=float, default=0.9, help="constant intent ω*, rad/s")
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="override an IntentConfig parameter, e.g. --set mode=global (repeatable)",
    )
    p.add_argument(
        "--lwpr",
        default="library",
        choices=("library", "table3", "table3-noprune", "table3-noprune-lowpenalty"),
        help="LWPR parameters: library defaults (DESIGN §8, the default), the "
        "paper's Table 3 with w_cutoff read as w_prune, without pruning, or "
        "without pruning and with the library penalty 1e-6",
    )
    p.add_argument(
        "--bases",
        default=None,
        help="comma-separated bases, e.g. smoothness,orthogonality (the paper's "
        "hindsight bases) or action (default: time,distance,action where they apply)",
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
        type=float,
        nargs="+",
        default=[0.0, 0.5, 5.0],
        help="times (s) of the belief panels (nearest inputs are used)",
    )
    p.add_argument("--dim", type=int, default=0, help="input dimension of the belief")
    p.add_argument("--out", default="mpteleop-out/plot.png", help="output PNG path")
    p.set_defaults(func=_cmd_plot)

    from mpteleop.study.cli import add_study_parser

    add_study_parser(sub)
    from mpteleop.biped.cli import add_humanoid_parser

    add_humanoid_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, OSError) as exc:
        print(f"mpteleop: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
