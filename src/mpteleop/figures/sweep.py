"""Figures of a sweep: the paired ``treatment − reference`` difference over swept parameters.

Every function takes the rows of :func:`mpteleop.study.sweep.paired.paired_table` (plain
dicts: the parameters' values, ``scenario``, ``operator``, ``mean_diff``, ``ci_low``,
``ci_high``), writes one PNG with matplotlib's Agg backend and returns its path.

* :func:`draw_paired_lines`: one swept parameter; one panel per scenario, one line per
  operator with its interval as a band, and the zero line.
* :func:`draw_paired_heatmap`: two swept parameters on a grid; one panel per scenario ×
  operator, the mean difference as colour (diverging, centred on 0) and each cell's mean
  and interval written in it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mpteleop.figures.study import _ordered, _pyplot, _save

__all__ = ["draw_paired_heatmap", "draw_paired_lines", "draw_paired_scatter"]


def _panels(rows: Sequence[dict]) -> tuple[list[str], list[str]]:
    return _ordered([r["scenario"] for r in rows], ()), _ordered([r["operator"] for r in rows], ())


def _sorted_values(values) -> list:
    vals = list(dict.fromkeys(values))
    try:
        return sorted(vals)
    except TypeError:
        return vals


def _finish(fig, axes, image, y: str, label: str, title: str, out) -> Path:
    """The y label, the colour bar (when something was drawn) and the title; save."""
    axes[0][0].set_ylabel(y)
    if image is not None:
        fig.colorbar(image, ax=list(axes[0]), label=label, shrink=0.9)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, Path(out))


def draw_paired_lines(
    rows: Sequence[dict], x: str, out: Path, *, label: str, title: str = ""
) -> Path:
    """The difference against parameter ``x``: a line and band per operator, a panel per scenario.

    ``label`` names the y axis (e.g. ``"steering entropy: adaptive − none"``).
    """
    plt = _pyplot()
    scenarios, operators = _panels(rows)
    fig, axes = plt.subplots(
        1, len(scenarios), figsize=(5.2 * len(scenarios), 3.8), squeeze=False, sharey=True
    )
    for ax, sc in zip(axes[0], scenarios, strict=True):
        for op in operators:
            sel = [r for r in rows if r["scenario"] == sc and r["operator"] == op]
            sel.sort(key=lambda r: r[x])
            xs = np.array([r[x] for r in sel], float)
            m = np.array([r["mean_diff"] for r in sel], float)
            lo = np.array([r["ci_low"] for r in sel], float)
            hi = np.array([r["ci_high"] for r in sel], float)
            (line,) = ax.plot(xs, m, "o-", label=f"operator {op}")
            ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
        ax.axhline(0.0, color="0.3", linewidth=0.8)
        ax.set_xlabel(x)
        ax.set_title(sc)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(label)
    axes[0][-1].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, Path(out))


def draw_paired_heatmap(
    rows: Sequence[dict], x: str, y: str, out: Path, *, label: str, title: str = ""
) -> Path:
    """The difference over parameters ``x`` × ``y``: a panel per scenario × operator.

    Each cell is coloured by its mean difference (one symmetric scale for all panels) and
    shows the mean and its interval; a cell without pairs is blank.
    """
    plt = _pyplot()
    scenarios, operators = _panels(rows)
    xs = _sorted_values(r[x] for r in rows)
    ys = _sorted_values(r[y] for r in rows)
    panels = [(sc, op) for sc in scenarios for op in operators]
    finite = [abs(r["mean_diff"]) for r in rows if math.isfinite(r["mean_diff"])]
    vmax = max(finite) if finite else 1.0
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(1.4 * len(xs) * len(panels) + 2.0, 0.8 * len(ys) + 2.0),
        squeeze=False,
        layout="constrained",
    )
    image = None
    for ax, (sc, op) in zip(axes[0], panels, strict=True):
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            if r["scenario"] != sc or r["operator"] != op:
                continue
            i, j = ys.index(r[y]), xs.index(r[x])
            grid[i, j] = r["mean_diff"]
            if math.isfinite(r["mean_diff"]):
                ax.text(
                    j,
                    i,
                    f"{r['mean_diff']:+.3f}\n[{r['ci_low']:+.3f}, {r['ci_high']:+.3f}]",
                    ha="center",
                    va="center",
                    fontsize=6.5,
                )
        image = ax.imshow(grid, cmap="RdBu_r", vmin=-vmax, vmax=vmax, origin="lower", aspect="auto")
        ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else v for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else v for v in ys])
        ax.set_xlabel(x)
        ax.set_title(f"{sc}, operator {op}", fontsize=9)
    return _finish(fig, axes, image, y, label, title, out)


def draw_paired_scatter(
    rows: Sequence[dict], x: str, y: str, out: Path, *, label: str, title: str = ""
) -> Path:
    """A random design over ``x`` × ``y``: each point coloured by its mean difference.

    One panel per scenario × operator; one symmetric colour scale for all panels.
    """
    plt = _pyplot()
    scenarios, operators = _panels(rows)
    panels = [(sc, op) for sc in scenarios for op in operators]
    finite = [abs(r["mean_diff"]) for r in rows if math.isfinite(r["mean_diff"])]
    vmax = max(finite) if finite else 1.0
    fig, axes = plt.subplots(
        1, len(panels), figsize=(4.2 * len(panels) + 1.0, 3.8), squeeze=False, layout="constrained"
    )
    image = None
    for ax, (sc, op) in zip(axes[0], panels, strict=True):
        sel = [r for r in rows if r["scenario"] == sc and r["operator"] == op]
        image = ax.scatter(
            [r[x] for r in sel],
            [r[y] for r in sel],
            c=[r["mean_diff"] for r in sel],
            cmap="RdBu_r",
            vmin=-vmax,
            vmax=vmax,
            edgecolors="0.3",
            s=60,
        )
        ax.set_xlabel(x)
        ax.set_title(f"{sc}, operator {op}", fontsize=9)
    return _finish(fig, axes, image, y, label, title, out)
