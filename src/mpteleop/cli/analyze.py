"""``mpteleop analyze``: the study metrics and report from session logs."""

from __future__ import annotations

import argparse
import sys

from mpteleop.cli._live import OUT, fail, needs_extra
from mpteleop.cli.options import add_command, add_out


def add_parser(sub) -> None:
    """Register ``analyze`` on ``sub``."""
    p = add_command(
        sub,
        "analyze",
        needs_extra(run),
        help="study metrics and the study report from session logs",
        description="Compute the study metrics of session logs (per participant and "
        "condition) and write trials.csv, report.md and the figures.",
    )
    p.add_argument("logs", nargs="+", help="session logs (.mcap) or folders of them")
    add_out(p, f"{OUT}/analysis", "output folder")


def run(args: argparse.Namespace) -> int:
    """Analyse the logs; print what was written.

    A log that cannot be used is named on stderr (``mpteleop: skipped FILE: reason``) and
    the others are analysed: exit status 0 if at least one was, else 1 (no usable logs).
    """
    from mpteleop.app.analyze import analyze_logs

    result = analyze_logs(args.logs, args.out)
    for _path, reason in result.skipped:  # (the reason starts with the file's name)
        print(f"mpteleop: skipped {reason}", file=sys.stderr)
    if not result.outcomes:
        return fail("no usable session logs")
    print(f"{len(result.outcomes)} sessions analysed")
    for role, path in result.paths.items():
        print(f"wrote {role}: {path}")
    return 0
