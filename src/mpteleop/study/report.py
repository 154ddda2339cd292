"""The study report: ``report.md`` with PNG figures, tables and generated findings.

Everything in the report is computed from the trial records of the run; the "Findings"
section is assembled from the numbers by fixed, stated rules (no conclusion is written in
advance). The rule for calling a difference: the paired differences between a condition
and ``none`` over matching (operator, trial number) pairs — which share the operator's
noise — are "lower"/"higher" when their mean is more than two standard errors from zero,
and "no clear difference" otherwise.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import platform as _host
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mpteleop.atomic import atomic_write
from mpteleop.conditions import condition_names, get_condition
from mpteleop.figures import study as figs
from mpteleop.metrics import condition_table
from mpteleop.metrics.stats import linear_trend, paired_comparison
from mpteleop.platforms import get_platform
from mpteleop.scenarios import get_scenario
from mpteleop.study.trial import TrialSpec

__all__ = ["METRICS", "paired_difference", "write_report"]

#: Metrics tabulated per scenario: key, label, unit, decimals, omit NaN.
METRICS = (
    (
        "intent_error_executed_steps",
        "Intent error of the executed action (RMS)",
        "grid steps",
        2,
        False,
    ),
    ("intent_error_raw_steps", "Intent error of the raw stick (RMS)", "grid steps", 2, False),
    ("steering_entropy", "Steering entropy H", "-", 3, False),
    ("input_rate_hz", "Input frequency", "1/s", 2, False),
    ("path_distance_mean_m", "Mean distance to path", "m", 3, False),
    ("path_distance_max_m", "Max distance to path", "m", 3, False),
    ("completion_time_s", "Completion time (completed trials)", "s", 1, True),
    ("progress_fraction", "Progress (fraction of the task)", "-", 3, False),
    ("subsample_size_mean", "Primitives offered per input", "-", 1, False),
    ("assist_altered_fraction", "Inputs whose primitive was changed by the policy", "-", 3, False),
    ("assist_offset_mean_steps", "Mean |executed − nearest to input|", "grid steps", 2, False),
    ("tracking_rms_m", "Quadrotor tracking error RMS", "m", 4, False),
    ("collisions", "Collisions (starts of contact with an obstacle)", "-", 2, False),
    ("contact_time_s", "Time in contact", "s", 2, False),
    ("min_clearance_m", "Smallest clearance, footprint to obstacle", "m", 3, False),
    ("stops", "Stops commanded by the assistance", "-", 2, False),
    ("stopped_time_s", "Time at the stop command", "s", 1, False),
    ("halts", "Halts (the robot comes to rest)", "-", 2, False),
    ("rest_time_s", "Time at rest", "s", 1, False),
)


def paired_difference(
    rows: Sequence[dict], metric: str, treatment: str, reference: str = "none"
) -> dict[str, Any]:
    """Paired differences ``treatment − reference`` over (operator, trial) pairs.

    Returns
    -------
    dict
        ``n`` pairs, ``mean``, ``std`` (ddof=1), ``se``, ``n_lower`` (pairs where the
        treatment is lower), ``verdict`` in {"lower", "higher", "no clear difference",
        "too few pairs"} by the two-standard-error rule.
    """
    by = {}
    for r in rows:
        v = r.get(metric)
        if isinstance(v, (int, float)) and math.isfinite(float(v)):
            by[(r["operator"], r["trial"], r["condition"])] = float(v)
    d = [
        by[(o, k, treatment)] - by[(o, k, reference)]
        for (o, k, c) in list(by)
        if c == treatment and (o, k, reference) in by
    ]
    d = np.array(d, dtype=float)
    out: dict[str, Any] = {
        "n": int(d.size),
        "mean": math.nan,
        "std": math.nan,
        "se": math.nan,
        "n_lower": int(np.sum(d < 0)),
        "verdict": "too few pairs",
    }
    if d.size:
        out["mean"] = float(d.mean())
    if d.size >= 2:
        out["std"] = float(d.std(ddof=1))
        out["se"] = out["std"] / math.sqrt(d.size)
        if out["se"] == 0.0:
            out["verdict"] = (
                "no clear difference"
                if out["mean"] == 0
                else ("lower" if out["mean"] < 0 else "higher")
            )
        elif abs(out["mean"]) > 2 * out["se"]:
            out["verdict"] = "lower" if out["mean"] < 0 else "higher"
        else:
            out["verdict"] = "no clear difference"
    return out


def _fmt(x: float, p: int) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.{p}f}"


def _pct(x: float) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{100 * x:+.1f} %"


def _table(
    rows: list[dict], metric: str, precision: int, omit_nan: bool, conditions: list[str]
) -> list[str]:
    good = [r for r in rows if r.get("status") != "error" and metric in r]
    if not good:
        return ["(no values)"]
    vs_none = condition_table(good, metric, omit_nan=omit_nan)
    lp = (
        condition_table(good, metric, treatment="lowpass", omit_nan=omit_nan)
        if "lowpass" in conditions
        else None
    )
    head = ["operator"] + conditions
    if "adaptive" in conditions and "none" in conditions:
        head.append("adaptive vs none")
    if lp is not None and "none" in conditions:
        head.append("lowpass vs none")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i, t in enumerate(vs_none):
        cells = [str(t["operator"])]
        for c in conditions:
            m, s, n = t.get(f"{c}_mean", math.nan), t.get(f"{c}_std", math.nan), t.get(f"{c}_n", 0)
            cells.append(f"{_fmt(m, precision)} ± {_fmt(s, precision)} (n={n})" if n else "–")
        if "adaptive" in conditions and "none" in conditions:
            cells.append(_pct(t["relative_change"]))
        if lp is not None and "none" in conditions:
            cells.append(_pct(lp[i]["relative_change"]))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _mean(vals) -> float:
    v = np.array([x for x in vals if isinstance(x, (int, float)) and math.isfinite(x)], float)
    return float(v.mean()) if v.size else math.nan


def _findings(
    scenario: str, rows: list[dict], alphas: dict, grid_step: float, conditions: list[str]
) -> list[str]:
    """Generated findings of one scenario (bullet lines)."""
    good = [r for r in rows if r.get("status") != "error"]
    if "none" not in conditions:
        return ["- No `none` trials: nothing to compare against."]
    out: list[str] = []
    for treat in [c for c in ("adaptive", "lowpass") if c in conditions]:
        out += _comparison_findings(good, treat)
    ad = [r for r in good if r["condition"] == "adaptive"]
    if "adaptive" in conditions and ad:
        a_steps = _mean(a / grid_step for (s, _), (a, _) in alphas.items() if s == scenario)
        out += _adaptive_findings(good, ad, a_steps)
    return out


def _comparison_findings(good: list[dict], treat: str) -> list[str]:
    """``treat`` against ``none``: paired differences and the operators it lowered."""
    out: list[str] = []
    for metric, label, unit in (
        ("steering_entropy", "steering entropy", ""),
        ("input_rate_hz", "input frequency", " 1/s"),
        ("path_distance_mean_m", "mean distance to the path", " m"),
    ):
        pd = paired_difference(good, metric, treat)
        if pd["n"] == 0:
            continue
        rel = condition_table(good, metric, treatment=treat)[-1]["relative_change"]
        spread = (
            f"paired difference {pd['mean']:+.4g} ± {pd['std']:.2g}{unit} "
            f"(mean ± std over {pd['n']} pairs)"
            if pd["n"] >= 2
            else f"paired difference {pd['mean']:+.4g}{unit} (1 pair)"
        )
        out.append(
            f"- **{treat} vs none, {label}**: {pd['verdict']} — pooled relative "
            f"change {_pct(rel)}; {spread}; {treat} lower in {pd['n_lower']} of "
            f"{pd['n']} pairs."
        )
    ops = sorted({r["operator"] for r in good})
    lower = []
    for op in ops:
        a = _mean(
            r["steering_entropy"] for r in good if r["operator"] == op and r["condition"] == treat
        )
        n = _mean(
            r["steering_entropy"] for r in good if r["operator"] == op and r["condition"] == "none"
        )
        if math.isfinite(a) and math.isfinite(n) and a < n:
            lower.append(op)
    out.append(
        f"- {treat}: mean steering entropy below `none` for "
        f"{len(lower)} of {len(ops)} operators ({', '.join(lower) or 'none'})."
    )
    return out


def _adaptive_findings(good: list[dict], ad: list[dict], a_steps: float) -> list[str]:
    """What the adaptive policy did, and why it did not lower the entropy if it did not."""
    altered = _mean(r.get("assist_altered_fraction") for r in ad)
    offset = _mean(r.get("assist_offset_mean_steps") for r in ad)
    bstd = _mean(r.get("belief_std_mean_steps") for r in ad)
    frac = _mean(r.get("subsample_fraction_mean") for r in ad)
    out = [
        f"- **What the assistance did (adaptive trials)**: the policy executed a "
        f"primitive other than the one nearest to the raw input at "
        f"{_fmt(100 * altered, 1)} % of the inputs (mean |offset| "
        f"{_fmt(offset, 2)} grid steps); it offered {_fmt(100 * frac, 1)} % of the "
        f"library per input on average; the belief's std averaged "
        f"{_fmt(bstd, 1)} grid steps, against the operators' input prediction "
        f"error α (90th percentile, `none` trials) of {_fmt(a_steps, 1)} grid steps."
    ]
    hold = _mean(r.get("assist_holdback_fraction") for r in ad)
    first = [bool(r["first_input_altered"]) for r in ad if "first_input_altered" in r]
    lag = paired_difference(good, "intent_error_executed_steps", "adaptive")
    lag_text = {
        "higher": " and the executed action was further from the operators' intent "
        "than without assistance (the available set lagged their change of command)",
        "lower": ", yet the executed action was closer to the operators' intent "
        "than without assistance",
    }.get(lag["verdict"], "")
    out.append(
        f"- Of the inputs the policy overrode, {_fmt(100 * hold, 1)} % were moved "
        f"towards the previously executed primitive{lag_text}."
        + (
            f" The very first input (no evidence yet) "
            f"was overridden in {sum(first)} of {len(first)} adaptive trials."
            if first
            else ""
        )
    )
    if paired_difference(good, "steering_entropy", "adaptive")["verdict"] != "lower":
        why = _why_not_lower(good, altered, offset, hold, lag["verdict"], bstd, a_steps)
        out.append(
            "- **Why adaptation did not lower the entropy here** (from the "
            "numbers above): " + "; ".join(why) + "."
        )
    return out


def _why_not_lower(
    good: list[dict],
    altered: float,
    offset: float,
    hold: float,
    lag: str,
    bstd: float,
    a_steps: float,
) -> list[str]:
    """The reasons, read off the numbers, that the adaptive entropy was not lower."""
    rel = {
        m: condition_table(good, m)[-1]["relative_change"]
        for m in ("input_rate_hz", "path_distance_mean_m")
    }
    why = []
    if math.isfinite(altered) and altered < 0.25:
        why.append(
            "the executed commands were mostly those of no assistance: the "
            "subsampled set nearly always still held a primitive at the grid "
            "value nearest to the input, so the selector (Eq. 16) returned the "
            "direct choice"
        )
    elif math.isfinite(altered):
        part = (
            f"the policy overrode {_fmt(100 * altered, 1)} % of the inputs "
            f"(mean offset {_fmt(offset, 2)} grid steps)"
        )
        if math.isfinite(hold) and hold > 0.5:
            part += f", mostly ({_fmt(100 * hold, 1)} %) towards the previous action"
            if lag == "higher":
                part += ", so the executed yaw rate lagged the commanded one"
        d_rel, f_rel = rel["path_distance_mean_m"], rel["input_rate_hz"]
        if math.isfinite(d_rel) and d_rel > 0:
            part += (
                f"; the vehicle flew further from the path (mean distance "
                f"{_pct(d_rel)} against none)"
            )
        if math.isfinite(f_rel) and f_rel > 0:
            part += (
                f" and the operators, who steer by the vehicle's motion, "
                f"corrected more often (input frequency {_pct(f_rel)})"
            )
        why.append(part)
    few = math.isfinite(altered) and altered < 0.25
    if few and math.isfinite(bstd) and math.isfinite(a_steps) and bstd > a_steps:
        why.append(
            f"the belief ({_fmt(bstd, 1)} steps std) was wider than the "
            f"operators' own input variation ({_fmt(a_steps, 1)} steps): a belief "
            "wider than the stick noise leaves the available set dense around "
            "the input and cannot filter that noise"
        )
    if few and math.isfinite(bstd) and math.isfinite(a_steps) and bstd <= a_steps:
        why.append(
            f"the belief ({_fmt(bstd, 1)} steps std) was narrower than the "
            f"operators' input variation ({_fmt(a_steps, 1)} steps), so the "
            "subsampled set could constrain the commands, yet seldom did"
        )
    why.append(
        "the steering entropy is measured on the raw stick: the simulated "
        "operators' noise does not depend on the condition (common seeds), so "
        "the assistance can change the entropy only through the vehicle's motion "
        "that the operators react to"
    )
    return why


#: Metrics of the paired comparisons: key, label, decimals.
PAIRED_METRICS = (
    ("intent_error_executed_steps", "intent error of the executed action [grid steps]", 2),
    ("steering_entropy", "steering entropy", 3),
    ("input_rate_hz", "input frequency [1/s]", 2),
    ("path_distance_mean_m", "mean distance to path [m]", 3),
)

#: Paired metrics of worlds with obstacles, compared with each obstacle baseline.
OBSTACLE_PAIRED_METRICS = (
    ("collisions", "collisions", 2),
    ("stops", "stops commanded", 2),
    ("halts", "halts (the robot comes to rest)", 2),
    ("completion_time_s", "completion time [s]", 1),
    ("progress_fraction", "progress (fraction of the task)", 3),
    ("intent_error_executed_steps", "intent error of the executed action [grid steps]", 2),
    ("steering_entropy", "steering entropy", 3),
)


def _pairs(
    rows: list[dict], metric: str, treatment: str, operator: str | None, reference: str = "none"
):
    """(reference, treatment) values of the (operator, trial) pairs with both present."""
    by = {}
    for r in rows:
        v = r.get(metric)
        if r.get("status") == "error" or not isinstance(v, (int, float)):
            continue
        if operator is not None and r["operator"] != operator:
            continue
        by[(r["operator"], r["trial"], r["condition"])] = float(v)
    keys = sorted((o, k) for (o, k, c) in by if c == treatment and (o, k, reference) in by)
    return (
        np.array([by[(o, k, reference)] for o, k in keys]),
        np.array([by[(o, k, treatment)] for o, k in keys]),
    )


def _paired_section(
    rows: list[dict],
    conditions: list[str],
    operators,
    reference: str = "none",
    metrics=PAIRED_METRICS,
) -> list[str]:
    """Paired comparisons of every condition with ``reference``, per operator and pooled.

    Bootstrap 95 % intervals (10,000 resamples of the pairs, seed 0) and the Wilcoxon
    signed-rank test.
    """
    treats = [c for c in conditions if c != reference]
    if reference not in conditions or not treats:
        return []
    L = [
        f"### Paired comparisons with `{reference}` (common seeds)",
        "",
        (
            "Pairs are (operator, trial number), which share every seed. Difference = "
            f"condition − {reference}; intervals: 95 % percentile bootstrap over the pairs (10,000 "
            "resamples); p: two-sided Wilcoxon signed-rank test of the differences (zeros "
            "dropped). A difference is called lower/higher when its interval excludes 0."
        ),
        "",
    ]
    for key, label, prec in metrics:
        if not any(key in r for r in rows):
            continue
        L += [
            f"**{label}**",
            "",
            (
                f"| condition | operator | n | {reference} | condition | difference [95 % CI] | "
                "relative [95 % CI] | p (Wilcoxon) | lower / higher | call |"
            ),
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for c in treats:
            for op in [*operators, None]:
                a, b = _pairs(rows, key, c, op, reference)
                if a.size == 0:
                    continue
                pc = paired_comparison(a, b, seed=0)
                L.append(
                    f"| {c} | {op or 'all'} | {pc.n} | {_fmt(pc.reference_mean, prec)} | "
                    f"{_fmt(pc.treatment_mean, prec)} | {_fmt(pc.mean_diff, prec)} "
                    f"[{_fmt(pc.ci_low, prec)}, {_fmt(pc.ci_high, prec)}] | "
                    f"{_pct(pc.rel_change)} [{_pct(pc.rel_ci_low)}, {_pct(pc.rel_ci_high)}] | "
                    f"{_fmt(pc.p_value, 3)} | {pc.n_lower} / {pc.n_higher} | {pc.verdict} |"
                )
        L.append("")
    return L


#: Window of the input-frequency trend, s (non-overlapping).
TREND_WINDOW_S = 5.0


def _frequency_trend_section(outs, conditions: list[str]) -> list[str]:
    """Does the input frequency fall over a trial.

    Per trial, a least-squares line through the input frequency in non-overlapping 5 s
    windows; per condition, the mean of the per-trial slopes with a bootstrap interval and
    a signed-rank test against 0.
    """
    L = [
        "### Input frequency over time: fitted trend",
        "",
        (
            f"Per trial: input events per second in non-overlapping {TREND_WINDOW_S:g} s "
            "windows, a least-squares line through them; below, the mean slope over the "
            "trials (1/s per minute) with a 95 % bootstrap interval over the trials and a "
            "Wilcoxon signed-rank test of the slopes against 0. Negative: the operators give "
            "fewer inputs as the trial goes on."
        ),
        "",
        "| condition | trials | mean slope [1/s per min] [95 % CI] | p | falling / rising |",
        "|---|---|---|---|---|",
    ]
    for c in conditions:
        slopes = []
        for o in outs:
            if o.spec.condition != c:
                continue
            res = o.result
            t0, t1 = float(res.time[0]), float(res.time[-1])
            edges = np.arange(t0, t1 + 1e-9, TREND_WINDOW_S)
            if edges.size < 4:
                continue
            counts, _ = np.histogram(res.event_times, bins=edges)
            mid = 0.5 * (edges[:-1] + edges[1:])
            tr = linear_trend(mid, counts / TREND_WINDOW_S)
            if math.isfinite(tr.slope):
                slopes.append(60.0 * tr.slope)
        if not slopes:
            continue
        s = np.array(slopes)
        pc = paired_comparison(np.zeros_like(s), s, seed=0)
        L.append(
            f"| {c} | {s.size} | {_fmt(pc.mean_diff, 3)} [{_fmt(pc.ci_low, 3)}, "
            f"{_fmt(pc.ci_high, 3)}] | {_fmt(pc.p_value, 3)} | {pc.n_lower} / {pc.n_higher} |"
        )
    return [*L, ""]


def _summary_table(rows: list[dict], scenarios: Sequence[str], conditions: list[str]) -> list[str]:
    """Pooled mean ± std per scenario, metric and condition, with the change against none."""
    head = ["scenario", "metric"] + [
        c if c == "none" or "none" not in conditions else f"{c} (vs none)" for c in conditions
    ]
    L = [
        "## Summary (all operators pooled, mean ± std over trials)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for sc in scenarios:
        good = [r for r in rows if r.get("scenario") == sc and r.get("status") != "error"]
        if not good:
            continue
        for key, label, prec in (
            ("intent_error_executed_steps", "intent error, executed [grid steps]", 2),
            ("intent_error_raw_steps", "intent error, raw stick [grid steps]", 2),
            ("steering_entropy", "steering entropy", 3),
            ("input_rate_hz", "input frequency [1/s]", 2),
            ("path_distance_mean_m", "mean distance to path [m]", 3),
        ):
            cells = [sc, label]
            for c in conditions:
                t = condition_table(good, key, treatment=c, overall=True)[-1]
                m, sd, n = (
                    t.get(f"{c}_mean", math.nan),
                    t.get(f"{c}_std", math.nan),
                    t.get(f"{c}_n", 0),
                )
                cell = f"{_fmt(m, prec)} ± {_fmt(sd, prec)}" if n else "–"
                if c != "none" and "none" in conditions and n:
                    cell += f" ({_pct(t['relative_change'])})"
                cells.append(cell)
            L.append("| " + " | ".join(cells) + " |")
    return L + [
        "",
        "Per-operator tables, figures and the generated findings follow per scenario.",
        "",
    ]


def write_report(run) -> Path:
    """Write ``report.md`` and ``figures/*.png`` for a :class:`~mpteleop.study.runner.StudyRun`.

    Returns
    -------
    Path
        The report file.
    """
    cfg = run.config
    out = Path(cfg.out_dir)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    # a trial whose vehicle fell (a walker) gives no numbers: it is counted, not averaged
    used_rows = [r for r in run.rows if not r.get("fell")]
    conditions = [c for c in condition_names() if c in cfg.conditions]
    lines = _header(run) + _protocol(run)
    lines += _summary_table(used_rows, cfg.scenarios, conditions)
    for sc_name in cfg.scenarios:
        lines += _scenario_section(run, sc_name, used_rows, conditions, fig_dir)
    lines += _speed_section(run) + _failures_section(run) + _reproduce_section()
    path = out / "report.md"
    with atomic_write(path) as f:
        f.write("\n".join(lines))
    return path


def _header(run) -> list[str]:
    cfg = run.config
    plat = get_platform(cfg.platform)
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return [
        f"# mpteleop study: {plat.name} teleoperation with motion primitives",
        "",
        f"Generated {now} on {_host.node() or 'this machine'} "
        f"({os.cpu_count()} cores, {run.n_workers} {run.executor} workers, "
        f"Python {_host.python_version()}).",
        "",
    ]


def _protocol(run) -> list[str]:
    """The protocol as run: from the study config, the platform and the conditions."""
    cfg = run.config
    plat = get_platform(cfg.platform)
    library = plat.build_library(get_scenario(cfg.scenarios[0]))
    known = [name for name in cfg.scenarios if get_scenario(name).path_known]
    lines = [
        "## Protocol",
        "",
        f"- Scenarios: {', '.join(cfg.scenarios)}; operators: {', '.join(cfg.operators)}; "
        f"conditions: {', '.join(cfg.conditions)}; {cfg.trials} trial(s) each → "
        f"{len(run.plan)} trials, run in a randomised order (seeded by the base seed "
        f"{cfg.seed}; the order is in `study.json`).",
        f"- Platform: {plat.name} ({plat.vehicle_text(plat.model_of(cfg.model))}); "
        f"{plat.library_text(library)}; the stick read at "
        f"{plat.input_rate_hz(library):.3g} Hz.",
        f"- Low-pass: EMA α = {cfg.lowpass_alpha:g} on the raw input, run at every "
        + ("input tick of the loop" if cfg.lowpass_rate == "tick" else "input event")
        + " (see docs/study.md for why).",
        "- Conditions: "
        + "; ".join(f"{c}: {get_condition(c).summary}" for c in cfg.conditions)
        + ".",
        "- The known path (distance basis, and the path preview where the intent model "
        "has one) is given to the adaptive conditions on "
        + (", ".join(known) if known else "no scenario")
        + ".",
        "- Intent error: RMS over the ticks of executed − intent and of raw stick − intent, "
        "in grid steps; the intent is the operator's pure-pursuit wanted reading from its "
        "own perception, which no assistance but the oracle sees.",
        "- Every trial's seed is in its record and in `trials.csv`; all conditions "
        "of one (operator, trial number) share the seed, hence the operator's noise.",
        "- Steering entropy α per operator and scenario: 90th percentile of the prediction "
        "error over that operator's `none` trials.",
        f"- Trials: {len(run.outcomes)} finished ({run.n_run} run now, {run.n_skipped} "
        f"resumed from earlier records), {len(run.failures)} failed; wall time of the trial "
        f"phase {run.wall_time_s:.1f} s"
        + (f"; max duration {cfg.max_duration:g} s per trial" if cfg.max_duration else "")
        + ".",
        "",
    ]
    if cfg.max_duration:
        lines += [
            f"> Shortened trials (max duration {cfg.max_duration:g} s): a smoke "
            "configuration, not the study's numbers.",
            "",
        ]
    return lines


def _falls(run, sc_name: str) -> list[str]:
    """Falls per condition, for platforms whose trials report ``fell``."""
    falls: dict[str, list[int]] = {}
    for r in run.rows:
        if r.get("scenario") == sc_name and "fell" in r:
            f = falls.setdefault(r["condition"], [0, 0])
            f[0] += int(bool(r["fell"]))
            f[1] += 1
    if not falls:
        return []
    return [
        "Falls per condition (fallen trials are left out of every number): "
        + "; ".join(f"{c}: {f} of {n}" for c, (f, n) in sorted(falls.items()))
        + ".",
        "",
    ]


def _scenario_section(run, sc_name: str, used_rows, conditions, fig_dir: Path) -> list[str]:
    cfg = run.config
    sc = get_scenario(sc_name)
    lib = get_platform(cfg.platform).build_library(sc)
    grid_step = lib.space.grids[0].normalized_step
    op_rank = {op: i for i, op in enumerate(cfg.operators)}
    c_rank = {c: i for i, c in enumerate(conditions)}
    outs = sorted(
        (o for o in run.outcomes if o.spec.scenario == sc_name),
        key=lambda o: (op_rank.get(o.spec.operator, 99), o.spec.trial),
    )
    rows = sorted(
        (r for r in used_rows if r.get("scenario") == sc_name),
        key=lambda r: (op_rank.get(r["operator"], 99), c_rank.get(r["condition"], 99), r["trial"]),
    )
    lines = [f"## Scenario: {sc_name}", "", sc.description + ".", ""] + _falls(run, sc_name)
    if not outs:
        return lines + ["No finished trials.", ""]
    al = [
        f"{op}: {_fmt(run.alphas[(sc_name, op)][0], 4)} ({run.alphas[(sc_name, op)][1]})"
        for op in cfg.operators
        if (sc_name, op) in run.alphas
    ]
    lines += ["Entropy α (stick units, basis): " + "; ".join(al) + ".", ""]
    status: dict[str, dict[str, int]] = {}
    for r in rows:
        status.setdefault(r["condition"], {}).setdefault(r["status"], 0)
        status[r["condition"]][r["status"]] += 1
    lines += [
        "Trial endings: "
        + "; ".join(
            f"{c}: " + ", ".join(f"{n} {s}" for s, n in sorted(v.items()))
            for c, v in status.items()
        )
        + ".",
        "",
    ]
    lines += _scenario_figures(sc_name, sc, outs, rows, lib.size, fig_dir)
    lines += [
        "### Mean ± std per operator and condition",
        "",
        "Relative change = (mean(treatment) − mean(none)) / |mean(none)|; `all` pools "
        "the operators.",
        "",
    ]
    for key, label, unit, prec, omit in METRICS:
        if any(key in r for r in rows):
            lines += [f"**{label}** [{unit}]", ""] + _table(rows, key, prec, omit, conditions)
            lines += [""]
    lines += _paired_section(rows, conditions, cfg.operators)
    if sc.world is not None:
        for baseline in ("nearest-safe", "safety-scale"):
            lines += _paired_section(
                rows, conditions, cfg.operators, baseline, OBSTACLE_PAIRED_METRICS
            )
    lines += _frequency_trend_section(outs, conditions)
    findings = _findings(sc_name, rows, run.alphas, grid_step, conditions)
    return lines + ["### Findings", ""] + findings + [""]


def _scenario_figures(sc_name, sc, outs, rows, library_size: int, fig_dir: Path) -> list[str]:
    figures = [
        (
            "Odometry per operator and condition (paper Fig. 8/11)",
            figs.draw_odometry(outs, sc.path, fig_dir / f"{sc_name}_odometry.png"),
        ),
        (
            "Steering entropy per condition, mean ± std (paper Fig. 9a/10a)",
            figs.draw_entropy(rows, fig_dir / f"{sc_name}_entropy.png"),
        ),
        (
            "Input frequency over time, mean ± std over trials (paper Fig. 9b/10b)",
            figs.draw_input_frequency(outs, fig_dir / f"{sc_name}_input_frequency.png"),
        ),
        (
            "Raw input vs predicted mean ± 2 std, adaptive trials (paper Fig. 13)",
            figs.draw_prediction(outs, sc.path, fig_dir / f"{sc_name}_prediction.png"),
        ),
        (
            "Subsampled set size over time, adaptive trials (paper Fig. 17)",
            figs.draw_subsample(outs, library_size, fig_dir / f"{sc_name}_subsample.png"),
        ),
    ]
    lines: list[str] = []
    for caption, path in figures:
        if path is not None:
            lines += [f"### {caption}", "", f"![{caption}](figures/{path.name})", ""]
    return lines


def _speed_section(run) -> list[str]:
    lines = ["## Speed: simulated seconds per wall second, per trial", ""]
    if not run.outcomes:
        return lines
    ratios = np.array([o.metrics["sim_per_wall"] for o in run.outcomes], float)
    sim = sum(o.metrics["sim_time_s"] for o in run.outcomes)
    wall = sum(o.metrics["wall_time_s"] for o in run.outcomes)
    lines += [
        f"{sim:.0f} simulated s in {wall:.1f} s of trial wall time summed over workers "
        f"({sim / wall:.0f}× real time overall; per trial median "
        f"{np.median(ratios):.0f}×, min {ratios.min():.0f}×, max {ratios.max():.0f}×). "
        f"Study trial phase: {run.wall_time_s:.1f} s wall on {run.n_workers} {run.executor} workers"
        + (
            f" ({run.n_skipped} trials resumed, their times are from the earlier run)"
            if run.n_skipped
            else ""
        )
        + ".",
        "",
        "| trial | status | seed | sim s | wall s | sim-s/wall-s |",
        "|---|---|---|---|---|---|",
    ]
    for o in sorted(run.outcomes, key=lambda o: o.spec.trial_id):
        m = o.metrics
        lines.append(
            f"| {o.spec.trial_id} | {m['status']} | {o.spec.seed} | "
            f"{m['sim_time_s']:.1f} | {m['wall_time_s']:.2f} | {m['sim_per_wall']:.0f} |"
        )
    return lines + [""]


def _failures_section(run) -> list[str]:
    lines = ["## Failed trials", ""]
    if not run.failures:
        return lines + ["None.", ""]
    lines += ["| trial | seed | error | record |", "|---|---|---|---|"]
    for f in run.failures:
        spec = f["spec"]
        tid = TrialSpec.from_dict(spec).trial_id
        err = (
            str(f.get("error", "")).replace("|", "\\|").splitlines()[0][:160]
            if f.get("error")
            else ""
        )
        lines.append(f"| {tid} | {spec['seed']} | {err} | `trials/{tid}.json` |")
    return lines + [
        "",
        "Each record holds the full traceback. Failed trials are run again on resume.",
        "",
    ]


def _reproduce_section() -> list[str]:
    return [
        "## Reproduce",
        "",
        "Every trial is a pure function of its record's `spec` (its seed included):",
        "",
        "```python",
        "from mpteleop.study.runner import replay_trial",
        "outcome, identical = replay_trial('trials/<trial_id>.json')",
        "```",
        "",
        "Outputs: `trials/*.json` (one record per trial), `trials.csv` (one row per trial),"
        " `study.json` (config, plan, seeds, α, timings, failures).",
        "",
    ]
