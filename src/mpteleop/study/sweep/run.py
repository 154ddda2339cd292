"""Run a sweep: each point's study in its own folder, one combined table, the paired figure.

Output folder layout (``spec.out``)::

    points/<point_id>/   one study folder per point (trials/, trials.csv, study.json;
                         report.md and figures/ when the spec says ``report = true``)
    sweep.csv            every trial of every point: ``point``, the parameters, the
                         trials.csv columns
    paired.csv           treatment − reference of the metric per point × scenario × operator
                         (figure's parameters), with its interval
    sweep.json           the spec, the points (ids, values, trial counts), timings
    sweep.md, figures/   the report: the paired table and the figure

Points run one after the other on one executor (its workers are kept across points).
**Resume**: a point's study resumes from its trial records (:func:`run_study`); a point
whose records are all there runs nothing, so an interrupted sweep run again goes on where
it stopped. A point's folder is named by its index and a hash of its values, so a changed
spec never reuses another point's trials.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mpteleop.study.executors import Executor
from mpteleop.study.executors.local import LocalExecutor
from mpteleop.study.runner import StudyRun, _write_csv, run_study
from mpteleop.study.sweep.paired import paired_table
from mpteleop.study.sweep.spec import Point, SweepSpec

__all__ = ["SweepRun", "figure_axes", "run_sweep"]


@dataclass
class SweepRun:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    spec : SweepSpec
    points : list of Point
    studies : list of StudyRun
        One per point, in order.
    rows : list of dict
        ``sweep.csv`` rows.
    paired : list of dict
        ``paired.csv`` rows.
    axes : tuple of str
        The parameters of the figure (one or two).
    paths : dict
        Written files by role (``csv``, ``paired``, ``summary``, ``report``, ``figure``).
    wall_time_s : float
        Wall time of the trials, s (all points).
    serial_time_s : float
        Wall time of the serial part here: tables, report and figures, s.
    """

    spec: SweepSpec
    points: list[Point]
    studies: list[StudyRun] = field(default_factory=list)
    rows: list[dict] = field(default_factory=list)
    paired: list[dict] = field(default_factory=list)
    axes: tuple[str, ...] = ()
    paths: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    serial_time_s: float = 0.0

    @property
    def n_failed(self) -> int:
        """Failed trials over all points."""
        return sum(len(s.failures) for s in self.studies)


def figure_axes(spec: SweepSpec, points: list[Point]) -> tuple[str, ...]:
    """The (up to two) parameters of the figure: those that take more than one value."""
    varying = [
        p.name for p in spec.parameters if len({repr(dict(pt.values)[p.name]) for pt in points}) > 1
    ]
    return tuple(varying[:2]) or (spec.parameters[0].name,)


def run_sweep(
    spec: SweepSpec,
    *,
    executor: Executor | None = None,
    resume: bool = True,
    progress: bool = True,
) -> SweepRun:
    """Run (or resume) every point of ``spec`` and write the sweep's tables and report.

    Parameters
    ----------
    spec : SweepSpec
    executor : Executor, optional
        Where the trials run, for every point (left running for the caller). Default:
        local processes (``spec.workers`` or ``os.cpu_count()``), started and stopped here.
    resume : bool, default=True
        Resume each point's study from its records.
    progress : bool, default=True
        A progress bar per point on stderr.

    Returns
    -------
    SweepRun
    """
    points = spec.points()
    run = SweepRun(spec, points, axes=figure_axes(spec, points))
    own = executor is None
    ex: Executor = executor if executor is not None else LocalExecutor(points[0].config.n_workers)
    t0 = time.perf_counter()
    try:
        ex.__enter__()
        for pt in points:
            run.studies.append(
                run_study(
                    pt.config, resume=resume, progress=progress, report=spec.report, executor=ex
                )
            )
    finally:
        if own:
            ex.__exit__(None, None, None)
    run.wall_time_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    _write_outputs(run)
    run.serial_time_s = time.perf_counter() - t1
    _write_summary(run)
    return run


def _rows_of(point: Point, study: StudyRun) -> list[dict]:
    values = {k: (",".join(v) if isinstance(v, tuple) else v) for k, v in point.values}
    return [{"point": point.point_id, **values, **row} for row in study.rows]


def _write_outputs(run: SweepRun) -> None:
    spec = run.spec
    out = Path(spec.out)
    out.mkdir(parents=True, exist_ok=True)
    for pt, study in zip(run.points, run.studies, strict=True):
        run.rows.extend(_rows_of(pt, study))
    run.paths["csv"] = out / "sweep.csv"
    _write_csv(run.paths["csv"], run.rows)
    run.paired = paired_table(
        run.rows,
        run.axes,
        metric=spec.metric,
        treatment=spec.treatment,
        reference=spec.reference,
        seed=spec.seed,
        order=[*run.points[0].config.scenarios, *run.points[0].config.operators],
    )
    run.paths["paired"] = out / "paired.csv"
    _write_csv(run.paths["paired"], run.paired)
    run.paths["figure"] = _draw(run, out / "figures")
    from mpteleop.study.sweep.report import write_sweep_report

    run.paths["report"] = write_sweep_report(run, out / "sweep.md")


def _draw(run: SweepRun, folder: Path) -> Path | None:
    from mpteleop.figures import sweep as figures

    spec = run.spec
    rows = [r for r in run.paired if r["n_pairs"] > 0]
    if not rows:
        return None
    label = f"{spec.metric}: {spec.treatment} − {spec.reference}"
    name = f"paired-{spec.metric}"
    if len(run.axes) == 1:
        if not all(isinstance(r[run.axes[0]], (int, float)) for r in rows):
            return None  # a line needs a numeric axis; the table has the values
        return figures.draw_paired_lines(rows, run.axes[0], folder / f"{name}.png", label=label)
    x, y = run.axes
    if spec.design == "grid":
        return figures.draw_paired_heatmap(rows, x, y, folder / f"{name}.png", label=label)
    return figures.draw_paired_scatter(rows, x, y, folder / f"{name}.png", label=label)


def _write_summary(run: SweepRun) -> None:
    from mpteleop.study.runner import _write_json

    def clean(v: Any) -> Any:
        return None if isinstance(v, float) and not math.isfinite(v) else v

    run.paths["summary"] = Path(run.spec.out) / "sweep.json"
    _write_json(
        run.paths["summary"],
        {
            "format": "mpteleop.sweep",
            "version": 1,
            "spec": run.spec.to_dict(),
            "axes": list(run.axes),
            "points": [
                {
                    "point": pt.point_id,
                    "values": {k: list(v) if isinstance(v, tuple) else v for k, v in pt.values},
                    "n_trials": st.config.n_trials,
                    "n_run": st.n_run,
                    "n_skipped": st.n_skipped,
                    "n_failed": len(st.failures),
                    "wall_time_s": st.wall_time_s,
                }
                for pt, st in zip(run.points, run.studies, strict=True)
            ],
            "paired": [{k: clean(v) for k, v in r.items()} for r in run.paired],
            "executor": run.studies[0].executor if run.studies else "",
            "n_workers": run.studies[0].n_workers if run.studies else 0,
            "wall_time_s": run.wall_time_s,
            "serial_time_s": run.serial_time_s,
        },
    )
