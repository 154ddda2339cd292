"""The study protocol for a person: condition blocks in a balanced Latin-square order.

The paper's protocol (Sect. 4.3): the three conditions (none, lowpass α = 0.5, adaptive),
5 trials each per scenario (racetrack, lemniscate), in a randomised order the operator does
not know. A workload questionnaire after each condition needs the conditions in blocks, so
a participant flies one block per condition:

* the blocks' order is row ``order_row`` of the balanced Latin square of the conditions
  (:func:`~mpteleop.app.latin.balanced_latin_square`: each condition equally often in each
  position and after each other one, over a full set of rows); a protocol file's
  participant list gives participant i row i, else the i-th participant folder created
  under ``out`` gets row i;
* a block starts with ``practice`` practice trials per scenario (logged apart, not
  analysed), then its ``trials`` × scenarios trials in an order drawn from
  ``default_rng(SeedSequence([seed, crc32(ID), block]))``;
* after a block, the NASA-TLX (:mod:`mpteleop.app.tlx`) unless ``questionnaire="none"``;
  between blocks a rest of at least ``rest_s`` s.

Layout under the output folder (``mpteleop-out/experiment`` by default)::

    participants/<ID>/plan.json                      the order (written once)
    participants/<ID>/<scenario>-<condition>-<NN>.mcap   one log per finished trial
    participants/<ID>/practice/…mcap                 practice trials
    participants/<ID>/tlx/block<B>-<condition>.json  the questionnaire after block B
    participants/<ID>/aborted/…                      logs of trials stopped before the end
    report/report.md, report/trials.csv, report/tlx.csv, report/figures/

A trial's seed is :func:`mpteleop.study.trial.trial_seed` of (seed, scenario, ID, trial
number): the same in every condition. A trial is done when its log says it ended
(completed, timeout, failed); a block's questionnaire is done when its file exists; a run
that was stopped (or crashed) resumes with the first step not done.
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

from mpteleop.app.analyze import ENDED
from mpteleop.app.latin import balanced_latin_square
from mpteleop.app.session import (
    ONE_AXIS,
    PRACTICE_BASE,
    Session,
    SessionConfig,
    session_conditions,
    session_platforms,
)
from mpteleop.app.tlx import TLXRating, load_rating, save_rating
from mpteleop.atomic import atomic_write
from mpteleop.conditions import paper_condition_names
from mpteleop.logs import LogError, partial_path, read_session
from mpteleop.platforms import get_platform
from mpteleop.study.trial import trial_seed

__all__ = [
    "Block",
    "Experiment",
    "ExperimentConfig",
    "ExperimentError",
    "PlannedTrial",
    "plan_trials",
    "pooled_report",
]

_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")
QUESTIONNAIRES = ("nasa-tlx", "none")
ENTRIES = ("window", "terminal")


class ExperimentError(ValueError):
    """Bad experiment settings, or a plan on disk that does not match them."""


def _int(name: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ExperimentError(f"{name} must be an integer >= {low}, got {value!r}")
    return value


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
        Trials per scenario and condition (the paper's 5).
    practice : int, default=0
        Practice trials per scenario at the start of each block (the paper reports none).
    seed : int, default=0
    platform : str, default="quadrotor"
        A platform the live window offers.
    max_duration : float or None, default=None
        Time limit per trial, s (None: the scenario's).
    out : str, default="mpteleop-out/experiment"
    order_row : int or None, default=None
        Row of the balanced Latin square (taken modulo the number of rows); None: the
        number of participants with a plan under ``out`` when this one's is made.
    questionnaire : {"nasa-tlx", "none"}, default="nasa-tlx"
    entry : {"window", "terminal"}, default="window"
        Where the questionnaire is answered.
    rest_s : float, default=0.0
        Least rest between blocks, s (the break screen waits that long).
    axes : tuple of str, default=("omega",)
        The input axes of every trial (:class:`~mpteleop.app.session.SessionConfig`).
    """

    participant: str
    scenarios: tuple[str, ...] = ("racetrack", "lemniscate")
    conditions: tuple[str, ...] | None = None
    trials: int = 5
    practice: int = 0
    seed: int = 0
    platform: str = "quadrotor"
    max_duration: float | None = None
    out: str = "mpteleop-out/experiment"
    order_row: int | None = None
    questionnaire: str = "nasa-tlx"
    entry: str = "window"
    rest_s: float = 0.0
    axes: tuple[str, ...] = ONE_AXIS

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
        _int("trials", self.trials, 1)
        _int("practice", self.practice, 0)
        _int("seed", self.seed, 0)
        if self.order_row is not None:
            _int("order_row", self.order_row, 0)
        for name, valid in (("questionnaire", QUESTIONNAIRES), ("entry", ENTRIES)):
            if getattr(self, name) not in valid:
                raise ExperimentError(f"{name} {getattr(self, name)!r}; valid: {', '.join(valid)}")
        r = self.rest_s
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not 0 <= r < 3600:
            raise ExperimentError(f"rest_s must be a number of seconds in [0, 3600), got {r!r}")
        for c in self.conditions:
            try:
                for s in self.scenarios:
                    SessionConfig(scenario=s, platform=self.platform, condition=c, axes=self.axes)
            except ValueError as exc:
                raise ExperimentError(str(exc)) from None
        SessionConfig(max_duration=self.max_duration)  # same check as a session's
        object.__setattr__(self, "axes", tuple(self.axes))

    @property
    def folder(self) -> Path:
        """The participant's folder."""
        return Path(self.out) / "participants" / self.participant

    def plan_settings(self) -> dict:
        """What the plan depends on (stored in ``plan.json``, compared on resume)."""
        skip = ("out", "order_row", "entry", "rest_s")
        return {k: v for k, v in asdict(self).items() if k not in skip}


@dataclass(frozen=True)
class PlannedTrial:
    """One trial of the plan: position in the order, and the session it runs.

    ``number`` counts the analysed trials from 1 (0 for a practice trial); ``block`` is
    the condition block from 1.
    """

    number: int
    scenario: str
    condition: str
    trial: int
    seed: int
    block: int = 1
    practice: bool = False

    @property
    def name(self) -> str:
        """File stem, e.g. ``racetrack-adaptive-03`` (``practice-…`` for practice)."""
        stem = f"{self.scenario}-{self.condition}-{self.trial % PRACTICE_BASE:02d}"
        return f"practice-{stem}" if self.practice else stem


@dataclass(frozen=True)
class Block:
    """One condition block: its trials (practice first) and its questionnaire file."""

    number: int
    condition: str
    trials: tuple[PlannedTrial, ...]


def block_order(cfg: ExperimentConfig, row: int) -> list[str]:
    """The conditions in the order of Latin-square row ``row`` (modulo the rows)."""
    rows = balanced_latin_square(len(cfg.conditions))
    return [cfg.conditions[i] for i in rows[row % len(rows)]]


def plan_trials(cfg: ExperimentConfig, row: int = 0) -> list[PlannedTrial]:
    """The participant's plan for Latin-square row ``row`` (see the module docstring)."""
    out: list[PlannedTrial] = []
    number = 0
    for b, condition in enumerate(block_order(cfg, row), start=1):
        for scenario in cfg.scenarios:
            for k in range(cfg.practice):
                seed = trial_seed(cfg.seed, scenario, cfg.participant, PRACTICE_BASE + k)
                out.append(PlannedTrial(0, scenario, condition, PRACTICE_BASE + k, seed, b, True))
        cells = [(s, k) for s in cfg.scenarios for k in range(cfg.trials)]
        key = [cfg.seed, zlib.crc32(cfg.participant.encode()), b]
        rng = np.random.default_rng(np.random.SeedSequence(key))
        for i in rng.permutation(len(cells)):
            scenario, k = cells[int(i)]
            number += 1
            seed = trial_seed(cfg.seed, scenario, cfg.participant, k)
            out.append(PlannedTrial(number, scenario, condition, k, seed, b))
    return out


class Experiment:
    """A participant's experiment on disk: the plan, what is done, the next step.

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
        folder = config.folder
        plan_file = folder / "plan.json"
        settings = json.loads(json.dumps(config.plan_settings()))
        if plan_file.exists():
            try:
                old = json.loads(plan_file.read_text())
            except (OSError, ValueError) as exc:
                raise ExperimentError(f"{plan_file}: unreadable plan: {exc}") from None
            try:
                row = int(old["order_row"])
            except (KeyError, TypeError, ValueError):
                raise ExperimentError(
                    f"{plan_file}: a plan without condition blocks (an older mpteleop's); "
                    "finish it with that version or use another --out folder"
                ) from None
            if settings != old.get("settings") or config.order_row not in (None, row):
                raise ExperimentError(
                    f"{plan_file}: participant {config.participant!r} already has a plan with "
                    f"other settings ({old.get('settings')}, order row {row}); use another ID "
                    "or --out folder"
                )
        else:
            row = config.order_row
            if row is None:  # enrolment order: the participants planned before this one
                row = len(list((Path(config.out) / "participants").glob("*/plan.json")))
        self.order_row = row
        self.plan = plan_trials(config, row)
        if not plan_file.exists():
            folder.mkdir(parents=True, exist_ok=True)
            data = {
                "settings": settings,
                "order_row": row,
                "block_order": block_order(config, row),
                "trials": [asdict(p) for p in self.plan],
            }
            with atomic_write(plan_file) as f:
                f.write(json.dumps(data, indent=1))
        self.n_trials = sum(not t.practice for t in self.plan)

    # ---------------------------------------------------------------- the plan on disk
    def blocks(self) -> list[Block]:
        """The condition blocks in order."""
        out: dict[int, list[PlannedTrial]] = {}
        for t in self.plan:
            out.setdefault(t.block, []).append(t)
        return [Block(b, ts[0].condition, tuple(ts)) for b, ts in out.items()]

    def log_path(self, trial: PlannedTrial) -> Path:
        """Where the trial's log goes."""
        folder = self.config.folder / ("practice" if trial.practice else "")
        return folder / f"{trial.name}.mcap"

    def rating_path(self, block: Block) -> Path:
        """Where the block's questionnaire is stored."""
        return self.config.folder / "tlx" / f"block{block.number}-{block.condition}.json"

    def is_done(self, trial: PlannedTrial) -> bool:
        """Whether the trial has a log that says it ended."""
        path = self.log_path(trial)
        if not path.exists():
            return False
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                log = read_session(path)
        except LogError:
            return False
        return (log.outcome or {}).get("status") in ENDED

    def rating_done(self, block: Block) -> bool:
        """Whether the block needs no questionnaire or has a valid one stored."""
        if self.config.questionnaire == "none":
            return True
        try:
            load_rating(self.rating_path(block))
        except ValueError:
            return False
        return True

    def pending(self) -> list[PlannedTrial]:
        """Trials not done yet, in plan order."""
        return [t for t in self.plan if not self.is_done(t)]

    def steps(self) -> list[tuple[str, Block, PlannedTrial | None]]:
        """What is left, in order: ``("trial", block, trial)`` and ``("rating", block, None)``."""
        out: list[tuple[str, Block, PlannedTrial | None]] = []
        for block in self.blocks():
            out += [("trial", block, t) for t in block.trials if not self.is_done(t)]
            if not self.rating_done(block):
                out.append(("rating", block, None))
        return out

    def save_rating(self, block: Block, rating: TLXRating) -> Path:
        """Store the block's questionnaire next to the logs."""
        return save_rating(rating, self.rating_path(block))

    # ---------------------------------------------------------------- sessions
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
            axes=c.axes,
        )

    def label(self, trial: PlannedTrial) -> str:
        """What the participant sees instead of the condition."""
        if trial.practice:
            return f"practice (part {trial.block} of {len(self.blocks())})"
        return f"trial {trial.number} of {self.n_trials}"

    def new_session(self, trial: PlannedTrial, device, *, clock: str = "wall", sinks=()):
        """The trial's :class:`~mpteleop.app.session.Session`, the condition hidden.

        A log of an earlier, unfinished attempt (also the ``.partial`` log of a crash) is
        moved to ``aborted/``.
        """
        path = self.log_path(trial)
        for old in (path, partial_path(path)):
            if old.exists():
                dest = self.config.folder / "aborted"
                dest.mkdir(parents=True, exist_ok=True)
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
    """The report over every participant's finished trials and questionnaires under ``out``."""
    from mpteleop.app.analyze import analyze_logs

    root = Path(out)
    logs = sorted((root / "participants").glob("*/*.mcap"))
    return analyze_logs(logs, root / "report", ratings=root / "participants")
