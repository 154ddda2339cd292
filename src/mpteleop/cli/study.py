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
    add_executor,
    add_max_duration,
    add_out,
    add_scenarios,
    add_seed,
    add_trials,
    add_workers,
    check_choices,
    choice,
    condition_choices,
    executor_of,
    platform_choices,
    scenario_choices,
)
from mpteleop.platforms import PLATFORMS, get_platform
from mpteleop.study.config import LOWPASS_RATES, StudyConfig, StudyConfigError
from mpteleop.validators import names

__all__ = ["add_parser", "config_from_args", "run"]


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
    platforms = platform_choices()
    p.add_argument(
        "platform",
        type=choice("platform", platforms),
        choices=platforms,
        help="; ".join(f"{pl.name}: {pl.summary} ({', '.join(pl.scenarios)})" for pl in PLATFORMS),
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
    add_scenarios(p, scenario_choices(), None, "those of the platform (default: all of them)")
    models = tuple(dict.fromkeys(m for pl in PLATFORMS for m in pl.models))
    p.add_argument(
        "--model",
        type=choice("model", models),
        choices=models,
        default=None,
        help="the platform's vehicle model: "
        + "; ".join(
            f"{pl.name}: {' or '.join(pl.models)}" for pl in PLATFORMS if len(pl.models) > 1
        )
        + " (default: the first; the humanoid's full runs every step through the full hybrid "
        "simulation, slow)",
    )
    add_workers(p, None, "worker processes (default: os.cpu_count(); 1 runs in this process)")
    add_executor(p)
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
        For a scenario of another platform.
    """
    plat = get_platform(args.platform)
    scenarios = plat.all_scenarios
    where = f" of the {plat.name} platform"
    check_choices("scenario", args.scenarios or (), scenarios, where)
    if args.quick:
        base = StudyConfig.quick(platform=plat.name, scenarios=args.scenarios or None)
    else:
        base = StudyConfig(platform=plat.name)
    if args.config:
        base = StudyConfig.from_file(args.config, base=base)
        if base.platform != plat.name:
            raise StudyConfigError(
                f"config file {args.config} is for platform {base.platform!r}, "
                f"the command for {plat.name!r}"
            )
    changes: dict[str, Any] = {}
    for key in (
        "out",
        "trials",
        "operators",
        "conditions",
        "scenarios",
        "model",
        "workers",
        "seed",
        "max_duration",
        "lowpass_rate",
    ):
        v = getattr(args, key)
        if v is not None:
            changes[key] = v
    return base.replace(**changes)


def run(args: argparse.Namespace) -> int:
    """Run the study of ``args``; print where the outputs are. Returns the exit status."""
    from mpteleop.study.runner import run_study

    cfg = config_from_args(args)
    executor = executor_of(args, cfg.workers)
    t0 = time.perf_counter()
    where = (
        f"{cfg.n_workers} worker(s)"
        if executor is None
        else f"dask ({args.scheduler or f'LocalCluster of {cfg.n_workers}'})"
    )
    print(
        f"mpteleop study {args.platform}: {cfg.n_trials} trials on {where} -> {cfg.out_dir}",
        file=sys.stderr,
    )
    try:
        if executor is None:
            run = run_study(cfg, resume=args.resume, progress=args.progress)
        else:
            with executor:
                run = run_study(cfg, resume=args.resume, progress=args.progress, executor=executor)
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
