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
    p.add_argument("--n", type=_positive_int, default=21,
                   help="grid values per axis to draw (Table 4 uses 101; 21 is readable)")
    p.add_argument("--steps", type=_positive_int, default=4,
                   help="number of inputs in the concatenated trajectory (panel c)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random stick sequence")
    p.set_defaults(func=_cmd_primitives)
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
