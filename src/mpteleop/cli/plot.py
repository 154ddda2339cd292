"""``mpteleop plot``: figures from a recorded run."""

from __future__ import annotations

import argparse

from mpteleop.cli.options import add_command, add_out, choice
from mpteleop.validators import finite_float, nonnegative_int

FIGURES = ("belief", "subsample")


def add_parser(sub) -> None:
    """Register ``plot`` on ``sub``."""
    p = add_command(
        sub,
        "plot",
        run,
        help="figures from a recorded run: belief at chosen times, subsample size",
        description="Draw the belief over the library at chosen times (like the paper's "
        "Fig. 6) or the subsample size over time (Fig. 17) from a run saved with "
        "--record or by a study.",
    )
    p.add_argument("what", type=choice("figure", FIGURES), choices=FIGURES, help="which figure")
    p.add_argument("run", help="run file (.npz) written by mpteleop.recording.save_run")
    p.add_argument(
        "--times",
        type=finite_float,
        nargs="+",
        default=[0.0, 0.5, 5.0],
        help="times (s) of the belief panels (nearest inputs are used)",
    )
    p.add_argument(
        "--dim", type=nonnegative_int, default=0, help="input dimension of the belief (>= 0)"
    )
    add_out(
        p,
        "mpteleop-out/plot.png",
        "output .png file, or a folder (then FOLDER/belief.png or FOLDER/subsample.png)",
    )


def run(args: argparse.Namespace) -> int:
    """Draw the figure of a run file; print where it went."""
    from mpteleop.figures.belief import draw_belief, draw_subsample
    from mpteleop.recording import load_run
    from mpteleop.validators import figure_path

    figure_path(args.out, args.what)  # a bad --out is a usage error, found before reading
    recorded = load_run(args.run)
    if args.what == "belief":
        out = draw_belief(recorded, args.times, args.out, dim=args.dim)
    else:
        out = draw_subsample(recorded, args.out)
    print(f"wrote {out}")
    return 0
