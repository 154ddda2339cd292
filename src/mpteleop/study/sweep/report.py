"""The sweep's report (``sweep.md``): the design, the paired table and the figure."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from mpteleop.atomic import atomic_write

__all__ = ["write_sweep_report"]


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


def write_sweep_report(run, path: Path) -> Path:
    """Write ``path`` from a :class:`~mpteleop.study.sweep.run.SweepRun`; returns it."""
    spec = run.spec
    n_trials = sum(s.config.n_trials for s in run.studies)
    n_run = sum(s.n_run for s in run.studies)
    lines = [
        f"# mpteleop sweep: {spec.metric}, {spec.treatment} − {spec.reference}",
        "",
        f"{spec.design} design, {len(run.points)} points over "
        + ", ".join(f"`{p.name}`" for p in spec.parameters)
        + (f" (seed {spec.seed})" if spec.design == "random" else "")
        + f"; {n_trials} trials ({n_run} run now, {n_trials - n_run} resumed, "
        f"{run.n_failed} failed).",
        "",
        "Each row pools the trial pairs (same scenario, operator, trial number and so the same "
        f"seed) of the points with those values; the difference is {spec.treatment} − "
        f"{spec.reference} of `{spec.metric}` per pair, its interval a 95 % percentile "
        "bootstrap of the mean over the pairs.",
        "",
    ]
    cols = [*run.axes, "scenario", "operator", "n_pairs", "mean_diff", "ci_low", "ci_high"]
    lines += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in run.paired:
        lines.append("| " + " | ".join(_fmt(r[c]) for c in cols) + " |")
    lines.append("")
    fig = run.paths.get("figure")
    if fig is not None:
        rel = Path(fig).relative_to(Path(path).parent)
        lines += [f"![paired difference]({rel.as_posix()})", ""]
    lines += [
        "Points: "
        + "; ".join(
            f"`{pt.point_id}` " + ", ".join(f"{k} = {_fmt(v)}" for k, v in pt.values)
            for pt in run.points
        ),
        "",
    ]
    with atomic_write(path) as f:
        f.write("\n".join(lines))
    return Path(path)
