"""``mpteleop replay``: re-run a logged session and check its selections."""

from __future__ import annotations

import argparse
import sys

from mpteleop.cli._live import needs_extra
from mpteleop.cli.options import add_command


def add_parser(sub) -> None:
    """Register ``replay`` on ``sub``."""
    p = add_command(
        sub,
        "replay",
        needs_extra(run),
        help="re-run a logged session from its inputs and check its selections",
        description="Rebuild the session's environment from the log, feed it the logged "
        "readings and compare every tick's selected primitive with the log.",
    )
    p.add_argument("log", help="session log (.mcap)")


def run(args: argparse.Namespace) -> int:
    """Replay the log; 0 if every selection was reproduced, else 1."""
    import warnings

    from mpteleop.app.replay import replay_log
    from mpteleop.logs import read_session

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = read_session(args.log)
    for w in caught:
        print(f"mpteleop: warning: {w.message}", file=sys.stderr)
    result = replay_log(log)
    print(f"{args.log}: {result.n_ticks} ticks, {result.n_inputs} inputs replayed")
    if result.ok:
        print("every logged selection was reproduced")
        return 0
    for k, what, logged, got in result.mismatches[:10]:
        print(f"  tick {k}: {what} logged {logged}, replayed {got}")
    print(f"{len(result.mismatches)} mismatches", file=sys.stderr)
    return 1
