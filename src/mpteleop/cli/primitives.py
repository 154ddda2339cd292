"""``mpteleop primitives``: draw primitive libraries and a concatenated trajectory."""

from __future__ import annotations

import argparse

from mpteleop.cli.options import add_command, add_out, add_seed
from mpteleop.validators import positive_int


def add_parser(sub) -> None:
    """Register ``primitives`` on ``sub``."""
    p = add_command(
        sub,
        "primitives",
        run,
        help="draw primitive libraries and a concatenated trajectory (paper Fig. 3)",
        description="Draw a ground and an air forward-arc library and a trajectory "
        "concatenated from selected primitives to a PNG.",
    )
    add_out(
        p,
        "mpteleop-out/primitives.png",
        "output .png file, or a folder (then FOLDER/primitives.png)",
    )
    p.add_argument(
        "--n",
        type=positive_int,
        default=21,
        help="grid values per axis to draw (Table 4 uses 101; 21 is readable)",
    )
    p.add_argument(
        "--steps",
        type=positive_int,
        default=4,
        help="number of inputs in the concatenated trajectory (panel c)",
    )
    add_seed(p, 0, "seed of the random stick sequence (>= 0)")


def run(args: argparse.Namespace) -> int:
    """Draw the figure; print where it went."""
    from mpteleop.figures.primitives import draw_primitives_figure

    out = draw_primitives_figure(args.out, n=args.n, steps=args.steps, seed=args.seed)
    print(f"wrote {out}")
    return 0
