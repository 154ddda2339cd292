"""The report of a study with people, from its session logs and questionnaires alone.

Nothing but the logs (their descriptions and outcomes) and the stored questionnaires is
read: what ran, how each session ended, and the comparisons. Comparisons are paired within
participants: a participant's mean per condition (over the trials that ran to their end,
both scenarios pooled, and per scenario), the difference condition − reference per
participant, and over participants the mean difference with a 95 % percentile-bootstrap
interval (10,000 resamples of the participants, drawn from ``default_rng(seed)``) and the
Wilcoxon signed-rank p. Practice trials and sessions that did not end (``stopped``,
``crashed``) are counted, not compared.
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mpteleop.app.tlx import KEYS as TLX_KEYS
from mpteleop.atomic import atomic_write
from mpteleop.conditions import condition_names
from mpteleop.metrics.stats import paired_comparison

__all__ = ["METRICS", "participant_means", "write_pooled_report"]

#: (row key, label, digits) of the compared measures; ``raw_tlx`` from the questionnaires.
METRICS = (
    ("steering_entropy", "steering entropy", 3),
    ("input_rate_hz", "input frequency [1/s]", 2),
    ("path_distance_mean_m", "mean distance to the path [m]", 3),
    ("completion_time_s", "completion time [s]", 1),
    ("collisions", "collisions", 2),
    ("raw_tlx", "workload, raw NASA-TLX [0-100]", 1),
)
ENDED = ("completed", "timeout", "failed")


def _fmt(x, p: int) -> str:
    return "–" if x is None or not math.isfinite(float(x)) else f"{float(x):.{p}f}"


def participant_means(rows: Sequence[dict], metric: str, scenario: str | None = None) -> dict:
    """``{(participant, condition): mean}`` of ``metric`` over the rows (finite values)."""
    acc: dict[tuple[str, str], list[float]] = {}
    for r in rows:
        v = r.get(metric)
        if scenario is not None and r.get("scenario") != scenario:
            continue
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
            acc.setdefault((r["operator"], r["condition"]), []).append(float(v))
    return {k: float(np.mean(v)) for k, v in acc.items()}


def _compared(rows: Sequence[dict]) -> list[dict]:
    return [r for r in rows if r.get("status") in ENDED and not r.get("practice")]


def _paired_table(means: dict, participants, reference, treatment, prec, rng) -> list[str]:
    keys = [p for p in participants if (p, reference) in means and (p, treatment) in means]
    if not keys:
        return []
    a = np.array([means[(p, reference)] for p in keys])
    b = np.array([means[(p, treatment)] for p in keys])
    lines = [
        f"| {p} | {_fmt(x, prec)} | {_fmt(y, prec)} | {_fmt(y - x, prec)} |"
        for p, x, y in zip(keys, a, b, strict=True)
    ]
    if len(keys) >= 2:
        pc = paired_comparison(a, b, rng=rng)
        lines.append(
            f"| **all {pc.n}** | {_fmt(pc.reference_mean, prec)} | {_fmt(pc.treatment_mean, prec)} "
            f"| **{_fmt(pc.mean_diff, prec)}** [{_fmt(pc.ci_low, prec)}, {_fmt(pc.ci_high, prec)}]"
            f", p = {_fmt(pc.p_value, 3)}, lower in {pc.n_lower} of {pc.n} |"
        )
    return lines


def write_pooled_report(rows: list[dict], ratings: list, out: Path, *, seed: int = 0) -> Path:
    """Write ``report.md`` (and ``tlx.csv``, ``figures/``) to ``out``; returns the report.

    Parameters
    ----------
    rows : list of dict
        ``trials.csv`` rows of the logs (:func:`mpteleop.app.analyze.analyze_logs`).
    ratings : list of TLXRating
    out : Path
    seed : int, default=0
        Seed of the bootstrap's Generator.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    used = _compared(rows)
    participants = list(dict.fromkeys(r["operator"] for r in rows))
    order = {c: i for i, c in enumerate(condition_names())}  # the registry's order
    conditions = sorted(dict.fromkeys(r["condition"] for r in rows), key=lambda c: order.get(c, 99))
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    reference = "none" if "none" in conditions else (conditions[0] if conditions else "")
    tlx_rows = [
        {
            "operator": g.participant,
            "condition": g.condition,
            "block": g.block,
            "raw_tlx": g.raw_tlx,
            **g.scales,
            "entry": g.entry,
            "time": g.time,
        }
        for g in ratings
    ]
    _write_tlx_csv(out / "tlx.csv", tlx_rows)
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    L = [
        "# mpteleop user study: pooled report",
        "",
        f"Generated {now} from {len(rows)} session logs and {len(ratings)} questionnaires "
        "(nothing else is read).",
        "",
        "## What ran (from the logs)",
        "",
        f"- Participants: {', '.join(participants) or '–'}; scenarios: {', '.join(scenarios)}; "
        f"conditions: {', '.join(conditions)}; platform: "
        f"{', '.join(dict.fromkeys(str(r.get('platform')) for r in rows))}.",
        f"- Compared: the {len(used)} trials that ran to their end (completed, timeout, "
        "failed); practice trials and sessions that were stopped or crashed are counted below, "
        "not compared.",
        "- Steering entropy: α per participant and scenario is the 90th percentile of the "
        "prediction error over that participant's `none` trials of the scenario; "
        + _alpha_basis(rows),
        f"- Paired differences: condition − `{reference}`, per participant (their mean over "
        "trials) and over participants: mean [95 % percentile bootstrap over participants, "
        "10,000 resamples], Wilcoxon signed-rank p.",
        "",
        "| participant | condition | "
        + " | ".join(("completed", "timeout", "failed", "stopped", "crashed", "practice"))
        + " |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for p in participants:
        for c in conditions:
            mine = [r for r in rows if r["operator"] == p and r["condition"] == c]
            if not mine:
                continue
            real = [r for r in mine if not r.get("practice")]
            counts = [
                sum(r.get("status") == s for r in real)
                for s in ("completed", "timeout", "failed", "stopped", "crashed")
            ]
            counts.append(sum(bool(r.get("practice")) for r in mine))
            L.append(f"| {p} | {c} | " + " | ".join(map(str, counts)) + " |")
    L += ["", "## Means per condition (over participants' means)", ""]
    L += ["| measure | " + " | ".join(conditions) + " |", "|---|" + "---:|" * len(conditions)]
    for key, label, prec in METRICS:
        means = participant_means(tlx_rows if key == "raw_tlx" else used, key)
        if not means:
            continue
        cells = []
        for c in conditions:
            v = [m for (p, cc), m in means.items() if cc == c]
            cells.append(_fmt(np.mean(v), prec) if v else "–")
        L.append(f"| {label} | " + " | ".join(cells) + " |")
    L += ["", f"## Paired differences with `{reference}`", ""]
    for key, label, prec in METRICS:
        groups = (
            [(None, tlx_rows)]
            if key == "raw_tlx"
            else [(None, used)] + [(s, used) for s in scenarios if len(scenarios) > 1]
        )
        for scenario, source in groups:
            means = participant_means(source, key, scenario)
            for c in conditions:
                if c == reference:
                    continue
                table = _paired_table(means, participants, reference, c, prec, rng)
                if not table:
                    continue
                where = f", {scenario}" if scenario else ""
                L += [
                    f"**{label}{where}: {c} − {reference}**",
                    "",
                    f"| participant | {reference} | {c} | difference |",
                    "|---|---:|---:|---|",
                    *table,
                    "",
                ]
    L += _figures([r for r in rows if not r.get("practice")], scenarios, out)
    path = out / "report.md"
    with atomic_write(path) as f:
        f.write("\n".join(L) + "\n")
    return path


def _alpha_basis(rows) -> str:
    pairs = {(r["operator"], r["scenario"]): r.get("alpha_basis") for r in rows}
    n_all = sum(b == "all" for b in pairs.values())
    if not n_all:
        return "every participant had `none` trials."
    return (
        f"for {n_all} of {len(pairs)} participant-scenario pairs without `none` trials, "
        "all their trials are pooled instead."
    )


def _write_tlx_csv(path: Path, rows: list[dict]) -> None:
    keys = ["operator", "condition", "block", "raw_tlx", *TLX_KEYS, "entry", "time"]
    with atomic_write(path) as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def _figures(rows, scenarios, out: Path) -> list[str]:
    from mpteleop.figures import study as figs

    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    L = []
    for sc in scenarios:
        mine = [r for r in rows if r["scenario"] == sc]
        if not mine:
            continue
        path = figs.draw_entropy(mine, fig_dir / f"{sc}_entropy.png", title=sc)
        if path is not None:
            L += [
                f"### Steering entropy per participant and condition, {sc}",
                "",
                f"![{sc}](figures/{path.name})",
                "",
            ]
    return L
