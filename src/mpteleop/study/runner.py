"""Run a study: plan the trials in randomised order, fly them in parallel, collect, resume.

Output folder layout (``config.out``)::

    trials/<trial_id>.json   one record per trial (written by the worker when it ends)
    trials.csv               one row per trial, with the steering entropy (α per operator)
    study.json               config, the plan (order, seeds, spec hashes), α, timings, failures
    report.md, figures/*.png written by mpteleop.study.report

A record is either a finished trial (``"ok": true``: spec, spec hash, seeds, metrics and
the :class:`~mpteleop.metrics.TrialResult`) or a failure (``"ok": false``: spec, seed,
error and traceback). Records are written atomically (temporary file, then rename), so an
interrupted study leaves only complete records. **Resume** skips every planned trial whose
record is ``ok`` and whose spec hash matches the plan; failed trials are run again.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import tempfile
import time
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpteleop.atomic import atomic_write
from mpteleop.platforms import get_platform
from mpteleop.scenarios import get_scenario
from mpteleop.study.config import StudyConfig, StudyConfigError
from mpteleop.study.executors import Executor, TrialWork
from mpteleop.study.executors.local import LocalExecutor
from mpteleop.study.trial import (
    TrialOutcome,
    TrialSpec,
    _json_scalars,
    build_operator,
    run_trial,
    trial_seed,
)

__all__ = [
    "DamagedRecordWarning",
    "StudyRun",
    "check_output_dir",
    "collect_rows",
    "load_record",
    "plan_trials",
    "preflight",
    "replay_trial",
    "run_study",
    "trial_path",
    "trial_record",
    "write_record",
]

#: Extra entropy word for the order permutation (independent of the trial seeds).
_ORDER_KEY = 0x6F72646572  # "order"


def plan_trials(config: StudyConfig) -> list[TrialSpec]:
    """All trials of ``config`` in randomised order (a permutation seeded by ``config.seed``).

    Trial seeds come from :func:`~mpteleop.study.trial.trial_seed` and are the same for
    the conditions of one (scenario, operator, trial number).
    """
    specs = [
        TrialSpec(
            sc,
            op,
            cond,
            k,
            trial_seed(config.seed, sc, op, k),
            platform=config.platform,
            model=config.model,
            lowpass_rate=config.lowpass_rate,
            lowpass_alpha=config.lowpass_alpha,
            max_duration=config.max_duration,
            operator_params=config.operator_params,
            intent=config.intent,
        )
        for sc in config.scenarios
        for op in config.operators
        for cond in config.conditions
        for k in range(config.trials)
    ]
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, _ORDER_KEY]))
    return [specs[i] for i in rng.permutation(len(specs))]


def check_output_dir(path: str | os.PathLike) -> Path:
    """Create ``path`` (and ``trials/``) and check that files can be written there.

    Raises
    ------
    StudyConfigError
        If the folder cannot be created or written (the message says which and why).
    """
    p = Path(path)
    try:
        (p / "trials").mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=p / "trials")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise StudyConfigError(
            f"output folder {str(p)!r} is not writable: {exc.strerror or exc}"
        ) from None
    return p


def preflight(config: StudyConfig) -> None:
    """Checks that need more than the config's own values, run before any trial.

    The platform's extra must be installed (``Platform.requires``); every operator must be
    constructible for every scenario (a plug-in factory that raises is reported here, not
    once per trial).

    Raises
    ------
    StudyConfigError
    """
    plat = get_platform(config.platform)
    for module, extra in plat.missing():
        raise StudyConfigError(
            f"platform {plat.name!r} needs {module} (pip install 'mpteleop[{extra}]')"
        )
    libraries: dict[str, Any] = {}  # built once per scenario, not once per operator
    for sc in config.scenarios:
        for op in config.operators:
            spec = TrialSpec(sc, op, "none", 0, 0, platform=plat.name)
            try:
                scenario = get_scenario(sc)
                if sc not in libraries:
                    libraries[sc] = plat.build_library(scenario)
                build_operator(spec, scenario, libraries[sc])
            except Exception as exc:  # noqa: BLE001
                raise StudyConfigError(
                    f"operator {op!r} cannot be built for scenario "
                    f"{sc!r}: {type(exc).__name__}: {exc}"
                ) from None


def trial_path(out: str | os.PathLike, spec: TrialSpec) -> Path:
    """Where the record of ``spec`` goes."""
    return Path(out) / "trials" / f"{spec.trial_id}.json"


def _write_json(path: Path, data: Any) -> None:
    """Write atomically (:func:`mpteleop.atomic.atomic_write`)."""
    with atomic_write(path) as f:
        json.dump(data, f, allow_nan=False, separators=(",", ":"))


def load_record(path: str | os.PathLike) -> dict | None:
    """A trial record, or None if missing or unreadable (treated as not run)."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "spec" in data else None


class DamagedRecordWarning(UserWarning):
    """A trial record on disk could not be read back; the trial is run again."""


def _is_done(record: dict | None, spec: TrialSpec, spec_hash: str) -> bool:
    return bool(record and record.get("ok") and record.get("spec_hash") == spec_hash)


def _outcome_of(record: dict) -> TrialOutcome | str:
    """The outcome stored in a successful record, or why it cannot be rebuilt."""
    try:
        return TrialOutcome.from_dict(record)
    except Exception as exc:  # noqa: BLE001 - any damage to a file on disk
        return f"{type(exc).__name__}: {exc}"


def _resume_check(path: Path, spec: TrialSpec, spec_hash: str) -> bool:
    """Whether the trial at ``path`` is done.

    A record that exists but cannot be read back (not JSON, truncated, fields missing or
    malformed) is treated as not done, with a :class:`DamagedRecordWarning`; failed trials
    and records of another spec are re-run.
    """
    if not path.exists():
        return False
    record = load_record(path)
    why = None
    if record is None:
        why = "not a readable trial record"
    elif _is_done(record, spec, spec_hash):
        outcome = _outcome_of(record)
        if isinstance(outcome, TrialOutcome):
            return True
        why = outcome
    if why is not None:
        warnings.warn(
            f"trial record {path} is damaged ({why}); running the trial again",
            DamagedRecordWarning,
            stacklevel=3,
        )
    return False


def trial_record(spec: TrialSpec) -> dict[str, Any]:
    """Run ``spec`` and return its record (success or failure), without writing it."""
    t0 = time.perf_counter()
    try:
        return run_trial(spec).to_dict()
    except Exception as exc:  # noqa: BLE001 - a failing trial must not stop the rest
        return {
            "ok": False,
            "spec": spec.to_dict(),
            "spec_hash": spec.spec_hash(),
            "seeds": spec.child_seeds(),
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(),
            "wall_time_s": time.perf_counter() - t0,
        }


def write_record(spec: TrialSpec, record: dict[str, Any], out: str) -> dict[str, Any]:
    """Write the record of ``spec`` (from :func:`trial_record`); return a short status."""
    _write_json(trial_path(out, spec), record)
    if record.get("ok"):
        m = record["metrics"]
        status = {"ok": True, "sim_time_s": m["sim_time_s"], "wall_time_s": m["wall_time_s"]}
    else:
        status = {"ok": False, "error": record.get("error", "")}
    status["trial_id"] = spec.trial_id
    return status


def execute_trial(spec: TrialSpec, out: str) -> dict[str, Any]:
    """Run ``spec`` and write its record (success or failure); return a short status."""
    return write_record(spec, trial_record(spec), out)


def _warm_up() -> None:
    """Load the compiled kernels (numba's cache) before the first timed trial."""
    try:
        run_trial(TrialSpec("lemniscate", "B", "adaptive", 0, 0, max_duration=0.3))
    except Exception:  # noqa: BLE001 - warm-up only; a real trial reports the problem
        pass


@dataclass
class StudyRun:
    """What :func:`run_study` did.

    Attributes
    ----------
    config : StudyConfig
    plan : list of TrialSpec
        All planned trials, in run order.
    outcomes : list of TrialOutcome
        Finished trials (run now or resumed), in plan order.
    failures : list of dict
        Failure records (``spec``, ``seeds``, ``error``, ``traceback``).
    n_run, n_skipped : int
        Trials run now / skipped because a matching record existed.
    wall_time_s : float
        Wall time of the trial phase, s.
    rows : list of dict
        ``trials.csv`` rows (with steering entropy).
    alphas : dict
        ``(scenario, operator) -> (alpha, basis)``.
    paths : dict
        Written files by role (``csv``, ``summary``, ``report``).
    executor : str
        Where the trials ran (``local``, ``dask``).
    n_workers : int
        Workers of the executor.
    """

    config: StudyConfig
    plan: list[TrialSpec]
    outcomes: list[TrialOutcome] = field(default_factory=list)
    failures: list[dict] = field(default_factory=list)
    n_run: int = 0
    n_skipped: int = 0
    wall_time_s: float = 0.0
    rows: list[dict] = field(default_factory=list)
    alphas: dict = field(default_factory=dict)
    paths: dict = field(default_factory=dict)
    executor: str = "local"
    n_workers: int = 1


def _trial_work() -> TrialWork:
    """The trial functions of this module, looked up now (so a test can replace one)."""
    return TrialWork(
        execute=execute_trial,
        record=trial_record,
        write=write_record,
        crash=_record_crash,
        warm_up=_warm_up,
    )


def _run_pending(
    pending: list[TrialSpec], out: str, executor: Executor, progress: bool, n_done: int
) -> list[dict]:
    """Run ``pending`` on ``executor`` with a progress bar; the statuses as they finished."""
    from tqdm import tqdm

    statuses: list[dict] = []
    if not pending:
        return statuses
    with tqdm(
        total=n_done + len(pending),
        initial=n_done,
        desc="study",
        unit="trial",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
    ) as pbar:

        def done(got: list[dict]) -> None:
            statuses.extend(got)
            pbar.update(len(got))
            n_failed = sum(not s["ok"] for s in statuses)
            if n_failed:
                pbar.set_postfix(failed=n_failed)

        executor.run(pending, out, _trial_work(), done)
    return statuses


def _record_crash(spec: TrialSpec, out: str, message: str) -> dict:
    path = trial_path(out, spec)
    rec = load_record(path)
    if _is_done(rec, spec, spec.spec_hash()):
        return {"ok": True, "trial_id": spec.trial_id}
    _write_json(
        path,
        {
            "ok": False,
            "spec": spec.to_dict(),
            "spec_hash": spec.spec_hash(),
            "seeds": spec.child_seeds(),
            "error": message,
            "traceback": "",
            "wall_time_s": 0.0,
        },
    )
    return {"ok": False, "trial_id": spec.trial_id, "error": message}


def collect_rows(outcomes: list[TrialOutcome], failures: list[dict]) -> tuple[list[dict], dict]:
    """``trials.csv`` rows and α per (scenario, operator).

    α is the 90th percentile of the prediction error over that operator's ``none`` trials of
    the same scenario (docs/metrics.md). Without any ``none`` trial the operator's trials of all
    conditions are pooled instead (``alpha_basis = "all"``). Failed trials get a row with
    ``status = "error"`` and their seed.
    """
    from mpteleop.metrics import steering_alpha, steering_entropy

    alphas: dict[tuple[str, str], tuple[float, str]] = {}
    groups: dict[tuple[str, str], list[TrialOutcome]] = {}
    for o in outcomes:
        groups.setdefault((o.spec.scenario, o.spec.operator), []).append(o)
    for key, group in groups.items():
        base = [o for o in group if o.spec.condition == "none"]
        basis = "none"
        if not base:
            base, basis = group, "all"
        try:
            a = float(np.atleast_1d(steering_alpha([o.result.stick for o in base]))[0])
        except ValueError:
            a = math.nan
        alphas[key] = (a, basis)
    rows = []
    for o in outcomes:
        row = dict(o.metrics)
        a, basis = alphas[(o.spec.scenario, o.spec.operator)]
        row["entropy_alpha"] = a
        row["alpha_basis"] = basis
        try:
            h = steering_entropy(o.result.stick, a) if math.isfinite(a) else math.nan
            row["steering_entropy"] = float(np.atleast_1d(h)[0])
        except ValueError:
            row["steering_entropy"] = math.nan
        rows.append(row)
    for f in failures:
        spec = f["spec"]
        rows.append(
            {
                "trial_id": TrialSpec.from_dict(spec).trial_id,
                **spec,
                **{f"seed_{k}": v for k, v in f.get("seeds", {}).items()},
                "status": "error",
                "failure": f.get("error", ""),
            }
        )
    return rows, alphas


def _write_csv(path: Path, rows: list[dict]) -> None:
    keys: list[str] = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with atomic_write(path, newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, restval="")
        w.writeheader()
        for r in rows:
            w.writerow(
                {k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
            )


def run_study(
    config: StudyConfig,
    *,
    resume: bool = True,
    progress: bool = True,
    report: bool = True,
    executor: Executor | None = None,
) -> StudyRun:
    """Run (or resume) the study of ``config`` and write its outputs.

    Parameters
    ----------
    config : StudyConfig
        Validated on construction; the output folder is checked here, before any trial.
    resume : bool, default=True
        Skip trials whose record exists, is ``ok``, matches the spec hash and can be read
        back. A damaged record (not JSON, truncated, malformed) is run again, with a
        :class:`DamagedRecordWarning`.
    progress : bool, default=True
        Show a tqdm progress bar on stderr.
    report : bool, default=True
        Write ``report.md`` and the figures (:func:`mpteleop.study.report.write_report`).
    executor : Executor, optional
        Where the trials run (:mod:`mpteleop.study.executors`; started here, and left
        running for the caller to close). Default: local processes, ``config.n_workers``
        of them (started and stopped here). Records, resume and results do not depend on it.

    Returns
    -------
    StudyRun

    Raises
    ------
    StudyConfigError
        If the output folder is not writable (before any trial runs).
    ExecutorError
        If the executor cannot run the trials (an unreachable scheduler, a worker without
        a package the platform needs), before any trial runs.
    """
    preflight(config)
    out = check_output_dir(config.out_dir)
    plan = plan_trials(config)
    hashes = {s.trial_id: s.spec_hash() for s in plan}
    pending, n_skipped = [], 0
    for spec in plan:
        if resume and _resume_check(trial_path(out, spec), spec, hashes[spec.trial_id]):
            n_skipped += 1
        else:
            pending.append(spec)
    own = executor is None
    ex: Executor = LocalExecutor(config.n_workers) if executor is None else executor
    try:
        ex.__enter__()
        if pending:
            ex.check(get_platform(config.platform).requires)
        t0 = time.perf_counter()
        _run_pending(pending, str(out), ex, progress, n_skipped)
        wall = time.perf_counter() - t0
        n_workers = ex.n_workers
    finally:
        if own:
            ex.__exit__(None, None, None)

    run = StudyRun(
        config,
        plan,
        n_run=len(pending),
        n_skipped=n_skipped,
        wall_time_s=wall,
        executor=ex.name,
        n_workers=n_workers,
    )
    for spec in plan:  # read back in plan order: resumed and new trials alike
        rec = load_record(trial_path(out, spec))
        if rec is None or rec.get("spec_hash") != hashes[spec.trial_id]:
            run.failures.append(
                {
                    "spec": spec.to_dict(),
                    "seeds": spec.child_seeds(),
                    "error": "no record was written",
                    "traceback": "",
                }
            )
        elif rec.get("ok"):
            outcome = _outcome_of(rec)
            if isinstance(outcome, TrialOutcome):
                run.outcomes.append(outcome)
            else:
                run.failures.append(
                    {
                        "spec": spec.to_dict(),
                        "seeds": spec.child_seeds(),
                        "error": f"the record cannot be read back ({outcome})",
                        "traceback": "",
                    }
                )
        else:
            run.failures.append(rec)
    run.rows, run.alphas = collect_rows(run.outcomes, run.failures)
    run.paths["csv"] = out / "trials.csv"
    _write_csv(run.paths["csv"], run.rows)
    run.paths["summary"] = out / "study.json"
    _write_json(run.paths["summary"], _summary(run))
    if report:
        from mpteleop.study.report import write_report

        run.paths["report"] = write_report(run)
    return run


def _summary(run: StudyRun) -> dict[str, Any]:
    def clean(v):
        return None if isinstance(v, float) and not math.isfinite(v) else v

    return {
        "format": "mpteleop.study",
        "version": 1,
        "config": run.config.to_dict(),
        "executor": run.executor,
        "n_workers": run.n_workers,
        "cpu_count": os.cpu_count(),
        "n_planned": len(run.plan),
        "n_run": run.n_run,
        "n_skipped": run.n_skipped,
        "n_failed": len(run.failures),
        "wall_time_s": run.wall_time_s,
        "plan": [
            {
                "order": i,
                "trial_id": s.trial_id,
                "seed": s.seed,
                **s.child_seeds(),
                "spec_hash": s.spec_hash(),
            }
            for i, s in enumerate(run.plan)
        ],
        "alpha": [
            {"scenario": k[0], "operator": k[1], "alpha": clean(a), "basis": b}
            for k, (a, b) in run.alphas.items()
        ],
        "failures": [
            {
                "trial_id": TrialSpec.from_dict(f["spec"]).trial_id,
                "seed": f["spec"]["seed"],
                "error": f.get("error", ""),
            }
            for f in run.failures
        ],
        "timing": [
            {
                "trial_id": o.spec.trial_id,
                "sim_time_s": o.metrics["sim_time_s"],
                "wall_time_s": o.metrics["wall_time_s"],
                "sim_per_wall": o.metrics["sim_per_wall"],
            }
            for o in run.outcomes
        ],
    }


def replay_trial(record: str | os.PathLike | dict) -> tuple[TrialOutcome, bool]:
    """Re-run a trial from its record (file or dict) and compare with the stored numbers.

    Returns
    -------
    outcome : TrialOutcome
        The fresh run.
    identical : bool
        Whether every stored signal and every metric except the wall-clock timings equal
        the fresh run's exactly (NaN equals NaN).
    """
    rec = load_record(record) if not isinstance(record, dict) else record
    if rec is None:
        raise ValueError(f"no readable trial record at {record}")
    spec = TrialSpec.from_dict(rec["spec"])
    fresh = run_trial(spec)
    if not rec.get("ok"):
        return fresh, False
    stored = TrialOutcome.from_dict(rec)
    return fresh, outcomes_equal(stored, fresh)


_TIMING_KEYS = ("wall_time_s", "sim_per_wall")


def outcomes_equal(a: TrialOutcome, b: TrialOutcome) -> bool:
    """Exact equality of two outcomes' signals and metrics (timings excluded)."""
    da, db = a.result.to_dict(), b.result.to_dict()
    if json.dumps(da, sort_keys=True) != json.dumps(db, sort_keys=True):
        return False

    def norm(m: dict) -> str:
        kept = {k: v for k, v in _json_scalars(m).items() if k not in _TIMING_KEYS}
        return json.dumps(kept, sort_keys=True, default=str)

    return norm(a.metrics) == norm(b.metrics)
