"""``mpteleop experiment``: the study protocol for a participant."""

from __future__ import annotations

import argparse

from mpteleop.cli._live import (
    END_PAUSE_S,
    OUT,
    add_device_options,
    fail,
    live_scenarios,
    open_device,
    usage,
)
from mpteleop.cli.options import (
    add_command,
    add_out,
    add_scenarios,
    add_seed,
    add_trials,
    check_choices,
    scenario_choices,
)


def add_parser(sub) -> None:
    """Register ``experiment`` on ``sub``."""
    p = add_command(
        sub,
        "experiment",
        run,
        help="run the study protocol for a participant (randomised, hidden conditions)",
        description="Per scenario, 5 trials x 3 conditions in a randomised order with the "
        "condition names hidden and a break screen between trials; resumable; logs per "
        "participant; the study report pooled over all participants.",
    )
    p.add_argument("--participant", required=True, help="participant ID (letters, digits, _ -)")
    add_scenarios(p, live_scenarios(), "racetrack,lemniscate", "run in this order")
    add_trials(p, 5, "trials per scenario and condition (>= 1)")
    add_seed(p, 0, "base seed (order and trials), >= 0")
    add_out(p, f"{OUT}/experiment", "experiment folder")
    p.add_argument(
        "--report-only",
        action="store_true",
        help="only write the pooled report of the trials done so far",
    )
    add_device_options(p)


def run(args: argparse.Namespace) -> int:
    """Run the participant's pending trials and write the pooled report."""
    from mpteleop.devices import DeviceError

    scenarios = tuple(args.scenarios)  # a string default goes through the option's type too
    valid = scenario_choices(args.platform)
    check_choices("scenario", scenarios, valid, f" for the {args.platform}")
    try:
        return _experiment(args, scenarios)
    except (DeviceError, ImportError) as exc:
        return fail(str(exc))


def _experiment(args: argparse.Namespace, scenarios: tuple[str, ...]) -> int:
    from mpteleop.app.experiment import Experiment, ExperimentConfig, pooled_report
    from mpteleop.app.window import DriveWindow, message_screen

    cfg = usage(
        lambda: ExperimentConfig(
            participant=args.participant,
            scenarios=scenarios,
            trials=args.trials,
            seed=args.seed,
            platform=args.platform,
            max_duration=args.max_duration,
            out=args.out,
        )
    )
    exp = Experiment(cfg)
    pending = exp.pending()
    print(
        f"participant {cfg.participant}: {len(exp.plan) - len(pending)} of {len(exp.plan)} "
        "trials done"
    )
    if not args.report_only and pending:
        device = open_device(args, ("omega",))
        try:
            for trial in pending:
                lines = [
                    f"{exp.label(trial)} - {trial.scenario}",
                    "Take a break if you like.",
                    "Press Space or a gamepad button to start, Esc to stop (resume later).",
                ]
                if not message_screen(lines, device, args.size):
                    print("stopped; run the same command again to resume")
                    break
                session = exp.new_session(trial, device)
                window = DriveWindow(session, args.size, args.fps, quit_display=False)
                window.run(close_after_end=END_PAUSE_S)
                if session.error is not None:
                    return fail(f"the trial stopped: {session.error}")
                if session.done not in ("completed", "timeout", "failed"):
                    print("trial stopped before its end; it will be run again on resume")
                    break
            else:
                message_screen(["All trials are done. Thank you!"], device, args.size, 5.0)
        finally:
            device.close()
            from mpteleop.devices import require_pygame

            require_pygame().display.quit()
    result = pooled_report(cfg.out)
    if result.outcomes:
        print(f"pooled report over {len(result.outcomes)} trials: {result.paths['report']}")
    return 0
