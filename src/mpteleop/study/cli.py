"""``mpteleop study quadrotor``: the study's command line (thin over :func:`run_study`).

Wire it into the main parser with ``add_study_parser(subparsers)``; the registered
sub-command sets ``func`` to :func:`study_command`, which returns the exit status (0: all
trials finished, 1: some failed — they are listed in the report, 130: interrupted;
run the same command again to resume). Invalid names, values,
config files or output folders raise :class:`~mpteleop.study.config.StudyConfigError`
(a ``ValueError``) before any trial runs.

Precedence: defaults (or the ``--quick`` preset) < ``--config FILE`` < explicit options.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from mpteleop.study.config import (
    CONDITIONS,
    HUMANOID_SCENARIO_NAMES,
    LOWPASS_RATES,
    SCENARIO_NAMES,
    VEHICLES,
    StudyConfig,
)
from mpteleop.validators import names, positive_float, positive_int, seed

__all__ = ["FAMILIES", "add_study_parser", "config_from_args", "study_command"]

#: Experiment families: name → scenarios.
FAMILIES = {"quadrotor": SCENARIO_NAMES, "humanoid": HUMANOID_SCENARIO_NAMES}


def add_study_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``study`` sub-command on an ``argparse`` sub-parsers object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``.

    Returns
    -------
    argparse.ArgumentParser
        The ``study`` parser (its ``func`` default is :func:`study_command`).
    """
    p = subparsers.add_parser(
        "study",
        help="run the simulated-operator study and write a report (docs/study.md)",
        description="Run scenarios x operators x conditions x trials of simulated "
        "teleoperation in randomised order on all cores, write one JSON record per trial, "
        "trials.csv, study.json and report.md with figures. Interrupted studies resume.",
    )
    p.add_argument(
        "family",
        choices=sorted(FAMILIES),
        help="experiment family: 'quadrotor' = racetrack and lemniscate; 'humanoid' = "
        "circle and sinusoid with the walking biped",
    )
    p.add_argument(
        "--out",
        default=None,
        help="output folder (default mpteleop-out/study, or mpteleop-out/study-quick with --quick)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="smoke configuration: operator B, 2 trials, 45 s per trial "
        "(about 10-20 s with the report on 2 cores); humanoid: 1 trial, 30 s",
    )
    p.add_argument(
        "--trials",
        type=positive_int,
        default=None,
        help="trials per scenario x operator x condition (default 5)",
    )
    p.add_argument(
        "--operators",
        type=names,
        default=None,
        help="comma-separated operator presets (A,B,C practised; N1,N2,N3 novices) or "
        "plug-ins 'package.module:factory' (default: all six presets)",
    )
    p.add_argument(
        "--conditions",
        type=names,
        default=None,
        help=f"comma-separated conditions from {','.join(CONDITIONS)} (default all)",
    )
    p.add_argument(
        "--scenarios",
        type=names,
        default=None,
        help="comma-separated scenarios of the family (default: all of it)",
    )
    p.add_argument(
        "--vehicle",
        choices=VEHICLES,
        default=None,
        help="quadrotor (RotorPy, default) or kinematic (state = reference, fast); "
        "humanoid: biped (step-to-step map, default) or biped-full",
    )
    p.add_argument(
        "--model",
        choices=("map", "full"),
        default=None,
        help="humanoid only: walk on the tabulated step-to-step map (default) or run "
        "every step through the full hybrid simulation (slow)",
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="worker processes (default: os.cpu_count(); 1 runs in this process)",
    )
    p.add_argument(
        "--seed",
        type=seed,
        default=None,
        help="base seed of the trial seeds and of the randomised order (default 0)",
    )
    p.add_argument(
        "--lowpass-rate",
        choices=LOWPASS_RATES,
        default=None,
        help="run the low-pass filter at every 10 Hz tick (default) or on each input event only",
    )
    p.add_argument(
        "--max-duration",
        type=positive_float,
        default=None,
        help="time limit per trial in s (default: the scenario's, 2 x nominal lap)",
    )
    p.add_argument(
        "--config",
        metavar="FILE",
        default=None,
        help="JSON or TOML file with StudyConfig keys (options given here win)",
    )
    p.add_argument(
        "--resume",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="skip trials whose record in the output folder matches (default on);"
        " --no-resume runs every trial again",
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="show a progress bar on stderr (default on)",
    )
    p.set_defaults(func=study_command)
    return p


def config_from_args(args: argparse.Namespace) -> StudyConfig:
    """The :class:`StudyConfig` of parsed arguments (validated).

    Raises
    ------
    StudyConfigError
        For invalid names or values, or a malformed config file.
    """
    humanoid = args.family == "humanoid"
    family = {"vehicle": "biped", "scenarios": FAMILIES["humanoid"]} if humanoid else {}
    if humanoid:
        family["out"] = "mpteleop-out/study-humanoid" + ("-quick" if args.quick else "")
        if args.quick:  # 6 trials of 30 s: a smoke run of the whole pipeline
            family.update(trials=1, max_duration=30.0)
    base = StudyConfig.quick(**family) if args.quick else StudyConfig(**family)
    if args.config:
        base = StudyConfig.from_file(args.config, base=base)
    changes: dict[str, Any] = {}
    for key in (
        "out",
        "trials",
        "operators",
        "conditions",
        "scenarios",
        "vehicle",
        "workers",
        "seed",
        "max_duration",
    ):
        v = getattr(args, key)
        if v is not None:
            changes[key] = v
    if getattr(args, "model", None) is not None:
        if not humanoid:
            from mpteleop.study.config import StudyConfigError

            raise StudyConfigError("--model applies to the humanoid family only")
        changes["vehicle"] = "biped-full" if args.model == "full" else "biped"
    if args.lowpass_rate is not None:
        changes["lowpass_rate"] = args.lowpass_rate
    if args.scenarios is None and not args.config:
        changes["scenarios"] = FAMILIES[args.family]
    cfg = base.replace(**changes)
    bad = [s for s in cfg.scenarios if s not in FAMILIES[args.family]]
    if bad:
        from mpteleop.study.config import StudyConfigError

        raise StudyConfigError(
            f"scenario(s) {', '.join(bad)} are not in the {args.family!r} "
            f"family ({', '.join(FAMILIES[args.family])})"
        )
    return cfg


def study_command(args: argparse.Namespace) -> int:
    """Run the study of ``args``; print where the outputs are. Returns the exit status."""
    from mpteleop.study.runner import run_study

    cfg = config_from_args(args)
    t0 = time.perf_counter()
    print(
        f"mpteleop study {args.family}: {cfg.n_trials} trials on {cfg.n_workers} worker(s) "
        f"-> {cfg.out_dir}",
        file=sys.stderr,
    )
    try:
        run = run_study(cfg, resume=args.resume, progress=args.progress)
    except KeyboardInterrupt:
        done = len(list((cfg.out_dir / "trials").glob("*.json")))
        print(
            f"\ninterrupted: {done} trial record(s) in {cfg.out_dir / 'trials'}; run the "
            "same command again to resume",
            file=sys.stderr,
        )
        return 130
    wall = time.perf_counter() - t0
    print(
        f"{len(run.outcomes)} trials finished ({run.n_run} run, {run.n_skipped} resumed), "
        f"{len(run.failures)} failed, {wall:.1f} s wall"
    )
    for role in ("report", "csv", "summary"):
        if role in run.paths:
            print(f"wrote {run.paths[role]}")
    for f in run.failures:
        print(
            f"failed: {f['spec']['scenario']}/{f['spec']['operator']}/"
            f"{f['spec']['condition']}/trial {f['spec']['trial']} seed {f['spec']['seed']}: "
            f"{f.get('error', '')}",
            file=sys.stderr,
        )
    return 1 if run.failures else 0
