"""``mpteleop experiment``: the study protocol for a participant."""

from __future__ import annotations

import argparse

from mpteleop.cli._live import (
    END_PAUSE_S,
    OUT,
    add_device_options,
    add_foxglove_options,
    fail,
    live_scenarios,
    open_device,
    start_live_view,
    usage,
)
from mpteleop.cli.options import (
    add_command,
    add_conditions,
    add_out,
    add_scenarios,
    add_seed,
    add_trials,
    check_choices,
    choice,
    condition_choices,
    scenario_choices,
)
from mpteleop.validators import UsageError, nonnegative_float, nonnegative_int


def add_parser(sub) -> None:
    """Register ``experiment`` on ``sub``."""
    p = add_command(
        sub,
        "experiment",
        run,
        help="run the study protocol for a participant (counterbalanced, blinded conditions)",
        description="One block per condition in a balanced Latin-square order, per block "
        "practice trials then trials x scenarios in a seeded random order, the condition "
        "hidden, a NASA-TLX questionnaire after each block; resumable; logs per participant; "
        "the report pooled over all participants.",
    )
    p.add_argument("--participant", required=True, help="participant ID (letters, digits, _ -)")
    p.add_argument(
        "--protocol",
        dest="config",
        default=None,
        help="protocol file (TOML: study, protocol, breaks, questionnaire; see docs/drive.md); "
        "options given here win over it",
    )
    p.set_defaults(config_loader=_protocol_defaults, command_parser=p, participants=None)
    add_scenarios(p, live_scenarios(), "racetrack,lemniscate", "run in this order")
    add_conditions(p, condition_choices(live=True), "default: the paper's three")
    add_trials(p, 5, "trials per scenario and condition (>= 1)")
    p.add_argument(
        "--practice",
        type=nonnegative_int,
        default=0,
        help="practice trials per scenario at the start of each block (>= 0; not analysed)",
    )
    add_seed(p, 0, "base seed (orders within blocks and trial seeds), >= 0")
    add_out(p, f"{OUT}/experiment", "experiment folder")
    p.add_argument(
        "--questionnaire",
        type=choice("questionnaire", ("nasa-tlx", "none")),
        default="nasa-tlx",
        help="after each block: nasa-tlx (default) or none",
    )
    p.add_argument(
        "--entry",
        type=choice("entry", ("window", "terminal")),
        default="window",
        help="where the questionnaire is answered: window (default) or terminal",
    )
    p.add_argument(
        "--rest",
        dest="rest_s",
        type=nonnegative_float,
        default=0.0,
        help="least rest between blocks, s (the break screen waits that long)",
    )
    p.add_argument(
        "--experimenter-view",
        action="store_true",
        help="print each trial's condition and outcome in this terminal (for the experimenter; "
        "the participant's window stays blinded)",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="only write the pooled report of the trials done so far",
    )
    add_foxglove_options(p)
    add_device_options(p)


def _protocol_defaults(path: str) -> dict:
    from mpteleop.app.protocol import load_protocol

    return load_protocol(path)


def run(args: argparse.Namespace) -> int:
    """Run the participant's pending steps and write the pooled report."""
    from mpteleop.app.live import LiveViewError
    from mpteleop.app.preflight import PreflightError
    from mpteleop.devices import DeviceError

    scenarios = tuple(args.scenarios)  # a string default goes through the option's type too
    valid = scenario_choices(args.platform)
    check_choices("scenario", scenarios, valid, f" for the {args.platform}")
    try:
        return _experiment(args, scenarios)
    except (DeviceError, ImportError, PreflightError, LiveViewError) as exc:
        return fail(str(exc))


def _config(args, scenarios):
    from mpteleop.app.experiment import ExperimentConfig

    row = None
    if args.participants is not None:
        if args.participant not in args.participants:
            raise UsageError(
                f"participant {args.participant!r} is not in the protocol's participants "
                f"({', '.join(args.participants)})"
            )
        row = args.participants.index(args.participant)
    return usage(
        lambda: ExperimentConfig(
            participant=args.participant,
            scenarios=scenarios,
            conditions=None if args.conditions is None else tuple(args.conditions),
            trials=args.trials,
            practice=args.practice,
            seed=args.seed,
            platform=args.platform,
            max_duration=args.max_duration,
            out=args.out,
            order_row=row,
            questionnaire=args.questionnaire,
            entry=args.entry,
            rest_s=args.rest_s,
            axes=tuple(args.axes),
        )
    )


def _experiment(args: argparse.Namespace, scenarios: tuple[str, ...]) -> int:
    from mpteleop.app.experiment import Experiment, pooled_report
    from mpteleop.app.preflight import check_writable

    cfg = _config(args, scenarios)
    check_writable(cfg.folder / "plan.json", "--out")
    exp = Experiment(cfg)
    steps = exp.steps()
    done = sum(not t.practice for t in exp.plan) - sum(
        1 for kind, _, t in steps if kind == "trial" and t is not None and not t.practice
    )
    print(
        f"participant {cfg.participant}: {done} of {exp.n_trials} trials done "
        f"(order row {exp.order_row}: {', '.join(b.condition for b in exp.blocks())})"
        if args.experimenter_view
        else f"participant {cfg.participant}: {done} of {exp.n_trials} trials done"
    )
    if not args.report_only and steps:
        error = _run_steps(args, exp, steps)
        if error:
            return fail(error)
    result = pooled_report(cfg.out)
    if result.outcomes:
        print(f"pooled report over {len(result.outcomes)} trials: {result.paths['report']}")
    return 0


def _run_steps(args, exp, steps) -> str:
    """Run the steps until the end or a stop; returns an error message or ""."""
    from mpteleop.app import tlx
    from mpteleop.app.window import DriveWindow, message_screen

    cfg = exp.config
    live = start_live_view(args) if args.foxglove else None  # the experimenter's view
    sinks = (live,) if live is not None else ()
    try:
        device = open_device(args, cfg.axes)
    except BaseException:
        if live is not None:
            live.close()
        raise
    last_block = None
    try:
        for kind, block, trial in steps:
            if kind == "rating":
                ask = tlx.ask_window if cfg.entry == "window" else tlx.ask_terminal
                kw = {"device": device, "size": args.size} if cfg.entry == "window" else {}
                try:
                    rating = ask(cfg.participant, block.condition, block.number, **kw)
                except tlx.QuestionnaireStopped:
                    print("stopped at the questionnaire; run the same command again to resume")
                    return ""
                exp.save_rating(block, rating)
                if args.experimenter_view:
                    print(f"[experimenter] block {block.number} raw TLX {rating.raw_tlx:.1f}")
                continue
            first = last_block is not None and block.number != last_block
            last_block = block.number
            lines = [
                f"{exp.label(trial)} - {trial.scenario}",
                "Take a break if you like." if not first else "A new part begins: rest now.",
                "Press Space or a gamepad button to start, Esc to stop (resume later).",
            ]
            rest = cfg.rest_s if first else 0.0
            if not message_screen(lines, device, args.size, min_wait=rest):
                print("stopped; run the same command again to resume")
                return ""
            session = exp.new_session(trial, device, sinks=sinks)
            if args.experimenter_view:
                print(
                    f"[experimenter] {exp.label(trial)}: block {block.number}, {trial.scenario}, "
                    f"condition {trial.condition}, seed {trial.seed}"
                )
            window = DriveWindow(session, args.size, args.fps, quit_display=False)
            window.run(close_after_end=END_PAUSE_S)
            if session.error is not None:
                return f"the trial stopped: {session.error}"
            if args.experimenter_view:
                out = session.outcome()
                print(f"[experimenter]   ended {out['status']} after {out['duration_s']:.1f} s")
            if session.done not in ("completed", "timeout", "failed"):
                print("trial stopped before its end; it will be run again on resume")
                return ""
        message_screen(["All trials are done. Thank you!"], device, args.size, 5.0)
        return ""
    finally:
        device.close()
        if live is not None:
            live.close()
        from mpteleop.devices import require_pygame

        require_pygame().display.quit()
