"""Study metrics and the study report from session logs (people's trials).

Each log becomes a study :class:`~mpteleop.study.trial.TrialOutcome` — the same per-tick
signals (:class:`~mpteleop.metrics.TrialResult`) and metric row
(:func:`~mpteleop.study.trial.trial_metrics`) as a simulated trial, with the participant as
the operator — and the logs together go through the study's own steering-entropy scale
(per participant and scenario, over their unassisted trials; the row's ``alpha_basis``
says when all their trials were pooled instead) and the pooled report of a study with
people (:func:`mpteleop.app.pooled.write_pooled_report`), with the questionnaires found.
"""

from __future__ import annotations

import math
import os
import types
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mpteleop.app.pooled import write_pooled_report
from mpteleop.app.session import PRACTICE_BASE, SessionConfig, build_env
from mpteleop.app.tlx import load_rating
from mpteleop.logs import PARTIAL_SUFFIX, LogError, TruncatedLogWarning, read_session
from mpteleop.metrics import TrialResult, TrialStatus
from mpteleop.study.runner import _write_csv, collect_rows
from mpteleop.study.trial import TrialOutcome, TrialSpec, _input_events, trial_metrics

__all__ = ["ENDED", "AnalysisResult", "analyze_logs", "outcome_from_log", "session_status"]

#: How a session ended (its log's outcome) → the status of the signals' TrialResult (the
#: metrics code knows these three). The row's ``status`` is the log's own: ``completed``,
#: ``timeout``, ``failed``, ``stopped`` (closed before its end) or ``crashed`` (no outcome:
#: the process died; a ``.partial`` log).
_STATUS = {"completed": "completed", "timeout": "timeout", "failed": "failed"}
#: Statuses of a session that ran to its end (a trial of the protocol counts only these).
ENDED = ("completed", "timeout", "failed")


def session_status(log) -> str:
    """How the session of ``log`` ended, from the log's own outcome (``crashed``: none)."""
    status = (log.outcome or {}).get("status")
    return str(status) if isinstance(status, str) and status else "crashed"


def trial_id(log, config) -> str:
    """A trial id unique per session: participant, session (scenario, condition, trial), start.

    E.g. ``P03-racetrack-adaptive-02-20261223T101502.123``; ``drive`` for no participant
    and ``s`` for a session outside a protocol. The start is the log's wall-clock start
    (UTC, ms).
    """
    import datetime as _dt

    start_ns = int(log.session.get("start_ns", 0))
    start = _dt.datetime.fromtimestamp(start_ns / 1e9, _dt.UTC).strftime("%Y%m%dT%H%M%S.%f")[:-3]
    who = "".join(c if c.isalnum() or c in "_-" else "_" for c in config.participant or "drive")
    trial = f"{config.trial:02d}" if config.trial >= 0 else "s"
    return f"{who}-{config.scenario}-{config.condition}-{trial}-{start}"


def outcome_from_log(log):
    """The study outcome of one session log.

    Parameters
    ----------
    log : mpteleop.logs.SessionLog

    Returns
    -------
    mpteleop.study.trial.TrialOutcome
    """
    config = SessionConfig.from_log(log)
    env = build_env(config, clock="sim")  # library and scenario exactly as the session had
    space = env.library.space
    scenario = env.scenario
    ticks = log.ticks
    n = len(ticks["t"])
    if n == 0:
        raise ValueError(f"{log.path}: the log has no ticks")
    n_primitives = env.library.size
    if np.any((ticks["index"] < -2) | (ticks["index"] >= n_primitives)):
        raise ValueError(
            f"{log.path}: a tick's index is not one of the library's {n_primitives} "
            "primitives (or -1 stop, -2 initial): the log is not of this session's library"
        )
    # the belief logged at a new input, keyed by tick time
    belief = {
        round(float(t), 6): (m, s)
        for t, m, s in zip(log.belief["t"], log.belief["mean"], log.belief["std"], strict=False)
    }
    records = []
    for k in range(n):
        info = {}
        key = round(float(ticks["t"][k]), 6)
        if ticks["new_input"][k] and key in belief:
            m, s = belief[key]
            info = {"belief_mean": np.asarray(m), "belief_var": np.asarray(s) ** 2}
        records.append(
            types.SimpleNamespace(
                new_input=bool(ticks["new_input"][k]),
                stick=ticks["stick"][k],
                index=int(ticks["index"][k]),
                info=info,
            )
        )
    events = _input_events(records, space)
    index = ticks["index"]
    action = np.zeros((n, space.ndim))
    ok = index >= 0
    if ok.any():
        action[ok] = space.values(index[ok])
    stick = np.where(np.isfinite(ticks["stick"]), ticks["stick"], 0.0)
    new_input = ticks["new_input"]
    status_name = session_status(log)
    status = TrialStatus(_STATUS.get(status_name, "timeout"))
    t = ticks["t"]
    tick = 1.0 / float(log.session.get("input_rate_hz", 10.0))
    duration = float(t[-1] - t[0] + tick)
    participant = config.participant or "drive"
    trial = max(int(config.trial), 0)
    spec = TrialSpec(
        config.scenario,
        participant,
        config.condition,
        trial,
        int(config.seed),
        platform=config.platform,
    )
    position = log.pose["position"][:n]
    result = TrialResult(
        time=t,
        stick=stick,
        action=action,
        position=position,
        event_times=t[new_input],
        subsample_size=ticks["n_candidates"][new_input],
        status=status,
        duration=duration,
        metadata={**spec.result_metadata(), "axes": tuple(space.names)},
        signals={
            "yaw": log.pose["yaw"][:n],
            "new_input": new_input.astype(float),
            "n_candidates": ticks["n_candidates"].astype(float),
            **events,
        },
    )
    metrics = trial_metrics(spec, result, scenario, env.library)
    metrics["trial_id"] = trial_id(log, config)
    metrics["practice"] = config.trial >= PRACTICE_BASE
    metrics["log"] = str(log.path)
    metrics["status"] = status_name
    metrics["session_end"] = status_name
    metrics["failure"] = (log.outcome or {}).get("failure", "")
    metrics["task_completed"] = status is TrialStatus.COMPLETED
    metrics["completion_time_s"] = duration if status is TrialStatus.COMPLETED else math.nan
    metrics["n_switches"] = int(np.sum(ticks["switched"]))
    metrics["overrun_p99_s"] = float(np.percentile(ticks["overrun_s"], 99))
    metrics["sim_time_s"] = duration
    metrics["wall_time_s"] = duration if log.session.get("clock") == "wall" else math.nan
    metrics["sim_per_wall"] = 1.0 if log.session.get("clock") == "wall" else math.nan
    return TrialOutcome(spec, result, metrics)


def _steering_per_axis(outcomes, rows) -> None:
    """Steering entropy per axis of several-axis logs; ``steering_entropy`` is ω's.

    The study's rows take the first stick dimension; a three-axis session's first axis is
    v_x. Each axis gets ``steering_entropy_<axis>`` with α over the participant's ``none``
    trials of the scenario and that axis (all their trials without any), as the study does.
    """
    from mpteleop.metrics import steering_alpha, steering_entropy

    for o, row in zip(outcomes, rows, strict=True):
        names = o.result.metadata.get("axes") or ()
        if len(names) < 2:
            continue
        group = [
            g
            for g in outcomes
            if (g.spec.scenario, g.spec.operator) == (o.spec.scenario, o.spec.operator)
            and tuple(g.result.metadata.get("axes") or ()) == tuple(names)
        ]
        base = [g for g in group if g.spec.condition == "none"] or group
        for d, name in enumerate(names):
            try:
                a = float(np.atleast_1d(steering_alpha([g.result.stick[:, d] for g in base]))[0])
                h = float(np.atleast_1d(steering_entropy(o.result.stick[:, d], a))[0])
            except ValueError:
                h = math.nan
            row[f"steering_entropy_{name}"] = h
        row["steering_entropy"] = row.get("steering_entropy_omega", math.nan)


@dataclass
class AnalysisResult:
    """What :func:`analyze_logs` produced.

    Attributes
    ----------
    outcomes : list of TrialOutcome
    rows : list of dict
        ``trials.csv`` rows (with the steering entropy).
    skipped : list of (str, str)
        Logs (and questionnaire files) that could not be used: (path, reason).
    ratings : list of TLXRating
        The questionnaires found.
    paths : dict
        Written files (``csv``, ``report``).
    """

    outcomes: list = field(default_factory=list)
    rows: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    ratings: list = field(default_factory=list)
    paths: dict = field(default_factory=dict)


def analyze_logs(
    paths: list[str | os.PathLike],
    out: str | os.PathLike,
    *,
    report: bool = True,
    ratings: str | os.PathLike | None = None,
) -> AnalysisResult:
    """Metrics (``trials.csv``) and the pooled report of session logs.

    Parameters
    ----------
    paths : list of path-like
        Log files or folders (searched for ``*.mcap`` and ``*.mcap.partial``).
    out : path-like
        Output folder.
    report : bool, default=True
        Also write ``report.md``, ``tlx.csv`` and figures
        (:func:`mpteleop.app.pooled.write_pooled_report`).
    ratings : path-like, optional
        A folder searched for questionnaires (``tlx/*.json``); None: the folders in
        ``paths`` are.

    Returns
    -------
    AnalysisResult
        Unreadable logs are listed in ``skipped`` (with the reason), not raised.
    """
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():  # finished logs and those of sessions whose process died
            files += sorted([*p.rglob("*.mcap"), *p.rglob(f"*.mcap{PARTIAL_SUFFIX}")])
        else:
            files.append(p)
    res = AnalysisResult()
    for f in files:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TruncatedLogWarning)
                log = read_session(f)
            res.outcomes.append(outcome_from_log(log))
        except (LogError, ValueError) as exc:  # (a LogError is a ValueError)
            reason = str(exc)
            res.skipped.append((str(f), reason if reason.startswith(str(f)) else f"{f}: {reason}"))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    res.rows, _alphas = collect_rows(res.outcomes, [])
    _steering_per_axis(res.outcomes, res.rows)
    res.paths["csv"] = out / "trials.csv"
    _write_csv(res.paths["csv"], res.rows)
    folders = (
        [Path(ratings)] if ratings is not None else [p for p in map(Path, paths) if p.is_dir()]
    )
    for folder in folders:
        for f in sorted(folder.rglob("tlx/*.json")):
            try:
                res.ratings.append(load_rating(f))
            except ValueError as exc:
                res.skipped.append((str(f), str(exc)))
    if report and res.outcomes:
        res.paths["report"] = write_pooled_report(res.rows, res.ratings, out)
        res.paths["tlx"] = out / "tlx.csv"
    return res
