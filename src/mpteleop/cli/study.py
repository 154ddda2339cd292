"""``mpteleop study quadrotor|humanoid``: the study's command (thin over :func:`run_study`).

:func:`add_parser` registers it; the parsed arguments' ``func`` is :func:`run`, which
returns the exit status (0: all trials finished, 1: some failed — they are listed in the
report, 130: interrupted; run the same command again to resume). Invalid names, values,
config files or output folders raise :class:`~mpteleop.study.config.StudyConfigError`
(a ``ValueError``) or :class:`~mpteleop.validators.UsageError` before any trial runs.

Precedence: defaults (or the ``--quick`` preset) < ``--config FILE`` < explicit options.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from mpteleop.cli.options import (
    add_command,
    add_conditions,
    add_max_duration,
    add_out,
    add_scenarios,
    add_seed,
    add_trials,
    add_vehicle,
    add_workers,
    check_choices,
    choice,
    condition_choices,
    platform_choices,
    scenario_choices,
)
from mpteleop.study.config import LOWPASS_RATES, StudyConfig, StudyConfigError
from mpteleop.validators import names

__all__ = ["FAMILY_VEHICLES", "add_parser", "config_from_args", "family_scenarios", "run"]

#: Experiment families: name → the vehicle whose scenarios the family runs.
FAMILY_VEHICLES = {"humanoid": "biped", "quadrotor": "quadrotor"}
MODELS = ("map", "full")


def family_scenarios(family: str) -> tuple[str, ...]:
    """The scenarios of an experiment family."""
    return scenario_choices(FAMILY_VEHICLES[family])


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``study`` sub-command on ``subparsers``; returns its parser."""
    p = add_command(
        subparsers,
        "study",
        run,
        help="run the simulated-operator study and write a report (docs/study.md)",
        description="Run scenarios x operators x conditions x trials of simulated "
        "teleoperation in randomised order on all cores, write one JSON record per trial, "
        "trials.csv, study.json and report.md with figures. Interrupted studies resume.",
    )
    families = sorted(FAMILY_VEHICLES)
    p.add_argument(
        "family",
        type=choice("family", families),
        choices=families,
        help="experiment family: 'quadrotor' = racetrack and lemniscate; 'humanoid' = "
        "circle and sinusoid with the walking biped",
    )
    add_out(
        p,
        None,
        "output folder (default mpteleop-out/study, or mpteleop-out/study-quick with --quick)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="smoke configuration: operator B, 2 trials, 45 s per trial "
        "(about 10-20 s with the report on 2 cores); humanoid: 1 trial, 30 s",
    )
    add_trials(p, None, "trials per scenario x operator x condition, >= 1 (default 5)")
    p.add_argument(
        "--operators",
        type=names,
        default=None,
        help="comma-separated operator presets (A,B,C practised; N1,N2,N3 novices) or "
        "plug-ins 'package.module:factory' (default: all six presets)",
    )
    add_conditions(p, condition_choices(), "default: all")
    add_scenarios(p, scenario_choices(), None, "those of the family (default: all of it)")
    add_vehicle(
        p,
        platform_choices(),
        None,
        "quadrotor (RotorPy, default) or kinematic (state = reference, fast); "
        "humanoid: biped (step-to-step map, default) or biped-full",
    )
    p.add_argument(
        "--model",
        type=choice("model", MODELS),
        choices=MODELS,
        default=None,
        help="humanoid only: walk on the tabulated step-to-step map (default) or run "
        "every step through the full hybrid simulation (slow)",
    )
    add_workers(p, None, "worker processes (default: os.cpu_count(); 1 runs in this process)")
    add_seed(p, None, "base seed of the trial seeds and of the randomised order, >= 0 (default 0)")
    p.add_argument(
        "--lowpass-rate",
        type=choice("low-pass rate", LOWPASS_RATES),
        choices=LOWPASS_RATES,
        default=None,
        help="run the low-pass filter at every 10 Hz tick (default) or on each input event only",
    )
    add_max_duration(p, "time limit per trial in s (default: the scenario's, 2 x nominal lap)")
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
    return p


def config_from_args(args: argparse.Namespace) -> StudyConfig:
    """The :class:`StudyConfig` of parsed arguments (validated).

    Raises
    ------
    StudyConfigError
        For invalid names or values, or a malformed config file.
    UsageError
        For a scenario of another family (given here or in the config file).
    """
    humanoid = args.family == "humanoid"
    scenarios = family_scenarios(args.family)
    family: dict[str, Any] = {"vehicle": "biped", "scenarios": scenarios} if humanoid else {}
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
            raise StudyConfigError("--model applies to the humanoid family only")
        changes["vehicle"] = "biped-full" if args.model == "full" else "biped"
    if args.lowpass_rate is not None:
        changes["lowpass_rate"] = args.lowpass_rate
    if args.scenarios is None and not args.config:
        changes["scenarios"] = scenarios
    where = f" in the {args.family} family"
    check_choices("scenario", args.scenarios or (), scenarios, where)  # before the vehicle's
    cfg = base.replace(**changes)
    check_choices("scenario", cfg.scenarios, scenarios, where)  # also a config file's
    return cfg


def run(args: argparse.Namespace) -> int:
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
