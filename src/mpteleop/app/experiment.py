"""The paper's protocol for a person: per scenario 5 trials × 3 conditions in random order.

Layout under the output folder (``mpteleop-out/experiment`` by default)::

    participants/<ID>/plan.json                 the participant's trial order (written once)
    participants/<ID>/<scenario>-<condition>-<NN>.mcap   one session log per finished trial
    participants/<ID>/aborted/…                 logs of trials stopped before the end
    report/report.md, report/trials.csv, report/figures/  pooled over all participants

The order is drawn per participant and scenario from ``SeedSequence([seed, crc32(ID),
crc32(scenario)])`` (scenarios in the given order, each a block of trials). A trial's
seed is :func:`mpteleop.study.trial.trial_seed` of (seed, scenario, ID, trial number): it
does not depend on the condition. The participant never sees a condition's name: the
window shows "trial i of N". A trial counts as done when its log exists and says how the
trial ended (completed, timeout, failed); a run that was stopped resumes with the first
trial not done.
"""

from __future__ import annotations

import json
import os
import re
import warnings
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from mpteleop.app.analyze import analyze_logs
from mpteleop.app.session import Session, SessionConfig, session_conditions, session_platforms
from mpteleop.atomic import atomic_write
from mpteleop.conditions import paper_condition_names
from mpteleop.logs import LogError, partial_path, read_session
from mpteleop.platforms import get_platform
from mpteleop.study.trial import trial_seed

__all__ = ["Experiment", "ExperimentConfig", "ExperimentError", "PlannedTrial"]

_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")
_DONE = ("completed", "timeout", "failed")


class ExperimentError(ValueError):
    """Bad experiment settings, or a plan on disk that does not match them."""


@dataclass(frozen=True)
class ExperimentConfig:
    """A participant's experiment.

    Parameters
    ----------
    participant : str
        ID: letters, digits, ``_`` and ``-`` (at most 64), used in file names.
    scenarios : tuple of str, default=("racetrack", "lemniscate")
    conditions : tuple of str, default: the paper's three (none, lowpass, adaptive)
    trials : int, default=5
        Trials per scenario and condition.
    seed : int, default=0
    platform : str, default="quadrotor"
        A platform the live window offers.
    max_duration : float or None, default=None
        Time limit per trial, s (None: the scenario's).
    out : str, default="mpteleop-out/experiment"
    """

    participant: str
    scenarios: tuple[str, ...] = ("racetrack", "lemniscate")
    conditions: tuple[str, ...] | None = None
    trials: int = 5
    seed: int = 0
    platform: str = "quadrotor"
    max_duration: float | None = None
    out: str = "mpteleop-out/experiment"

    def __post_init__(self) -> None:
        if not isinstance(self.participant, str) or not _ID.match(self.participant):
            raise ExperimentError(
                f"participant ID {self.participant!r}: use 1-64 letters, digits, '_' or '-'"
            )
        if self.platform not in session_platforms():
            raise ExperimentError(
                f"unknown platform {self.platform!r}; valid: {', '.join(session_platforms())}"
            )
        if self.conditions is None:
            object.__setattr__(self, "conditions", paper_condition_names())
        scenarios = get_platform(self.platform).all_scenarios
        for name, valid in (("scenarios", scenarios), ("conditions", session_conditions())):
            values = tuple(getattr(self, name))
            bad = [v for v in values if v not in valid]
            if bad or not values or len(set(values)) != len(values):
                raise ExperimentError(
                    f"{name}: {', '.join(map(repr, bad)) or 'empty or repeated'}; valid: "
                    f"{', '.join(valid)}"
                )
            object.__setattr__(self, name, values)
        if isinstance(self.trials, bool) or not isinstance(self.trials, int) or self.trials < 1:
            raise ExperimentError(f"trials must be an integer >= 1, got {self.trials!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ExperimentError(f"seed must be an integer >= 0, got {self.seed!r}")
        SessionConfig(max_duration=self.max_duration)  # same check as a session's

    @property
    def folder(self) -> Path:
        """The participant's folder."""
        return Path(self.out) / "participants" / self.participant


@dataclass(frozen=True)
class PlannedTrial:
    """One trial of the plan: position in the order, and the session it runs."""

    number: int
    scenario: str
    condition: str
    trial: int
    seed: int

    @property
    def name(self) -> str:
        """File stem, e.g. ``racetrack-adaptive-03``."""
        return f"{self.scenario}-{self.condition}-{self.trial:02d}"


def plan_trials(cfg: ExperimentConfig) -> list[PlannedTrial]:
    """The participant's randomised order (see the module docstring)."""
    out: list[PlannedTrial] = []
    for scenario in cfg.scenarios:
        cells = [(c, k) for k in range(cfg.trials) for c in cfg.conditions]
        key = [cfg.seed, zlib.crc32(cfg.participant.encode()), zlib.crc32(scenario.encode())]
        order = np.random.default_rng(np.random.SeedSequence(key)).permutation(len(cells))
        for i in order:
            c, k = cells[int(i)]
            seed = trial_seed(cfg.seed, scenario, cfg.participant, k)
            out.append(PlannedTrial(len(out) + 1, scenario, c, k, seed))
    return out


class Experiment:
    """A participant's experiment on disk: the plan, what is done, the next trial.

    Parameters
    ----------
    config : ExperimentConfig

    Raises
    ------
    ExperimentError
        If the participant's folder has a plan made with other settings.
    """

    def __init__(self, config: ExperimentConfig) -> None:
        self.config = config
        self.plan = plan_trials(config)
        folder = config.folder
        folder.mkdir(parents=True, exist_ok=True)
        plan_file = folder / "plan.json"
        settings = {k: v for k, v in asdict(config).items() if k != "out"}
        data = {"settings": settings, "trials": [asdict(p) for p in self.plan]}
        if plan_file.exists():
            try:
                old = json.loads(plan_file.read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise ExperimentError(f"{plan_file}: unreadable plan: {exc}") from None
            if json.loads(json.dumps(settings)) != old.get("settings"):
                raise ExperimentError(
                    f"{plan_file}: participant {config.participant!r} already has a plan with "
                    f"other settings ({old.get('settings')}); use another ID or --out folder"
                )
        else:
            with atomic_write(plan_file) as f:
                f.write(json.dumps(data, indent=1))

    def log_path(self, trial: PlannedTrial) -> Path:
        """Where the trial's log goes."""
        return self.config.folder / f"{trial.name}.mcap"

    def is_done(self, trial: PlannedTrial) -> bool:
        """Whether the trial has a log that says how it ended."""
        path = self.log_path(trial)
        if not path.exists():
            return False
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                log = read_session(path)
        except LogError:
            return False
        return (log.outcome or {}).get("status") in _DONE

    def pending(self) -> list[PlannedTrial]:
        """Trials not done yet, in plan order."""
        return [t for t in self.plan if not self.is_done(t)]

    def session_config(self, trial: PlannedTrial) -> SessionConfig:
        """The session a trial runs."""
        c = self.config
        return SessionConfig(
            scenario=trial.scenario,
            platform=c.platform,
            condition=trial.condition,
            seed=trial.seed,
            max_duration=c.max_duration,
            participant=c.participant,
            trial=trial.trial,
        )

    def label(self, trial: PlannedTrial) -> str:
        """What the participant sees instead of the condition."""
        return f"trial {trial.number} of {len(self.plan)}"

    def new_session(self, trial: PlannedTrial, device, *, clock: str = "wall", sinks=()):
        """The trial's :class:`~mpteleop.app.session.Session`, the condition hidden.

        A log of an earlier, unfinished attempt (also the ``.partial`` log of a crash) is
        moved to ``aborted/``.
        """
        path = self.log_path(trial)
        for old in (path, partial_path(path)):
            if old.exists():
                dest = self.config.folder / "aborted"
                dest.mkdir(exist_ok=True)
                n = len(list(dest.glob(f"{trial.name}*.mcap")))
                os.replace(old, dest / f"{trial.name}.attempt{n + 1}.mcap")
        return Session(
            self.session_config(trial),
            device,
            clock=clock,
            log_path=path,
            show_condition=False,
            sinks=sinks,
            label=self.label(trial),
        )


def pooled_report(out: str | os.PathLike):
    """The study report over every participant's finished trials under ``out``."""
    root = Path(out)
    logs = sorted((root / "participants").glob("*/*.mcap"))
    return analyze_logs(logs, root / "report")
