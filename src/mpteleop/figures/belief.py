"""Belief over the library at chosen times (Fig. 6) and subsample size over time (Fig. 17)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpteleop.figures.primitives import _pyplot, save_figure
from mpteleop.validators import figure_path


def draw_belief(run: dict, times: list[float], out: Path, dim: int = 0) -> Path:
    """Belief w over dimension ``dim``'s grid at the inputs nearest to ``times`` (s).

    ``out`` is a ``.png`` file name or a folder (``out/belief.png``); returns the path
    written. ``ValueError`` if the run has no belief for ``dim``, no input with a belief,
    or ``times`` is empty or not finite.
    """
    out = figure_path(out, "belief")
    times = [float(x) for x in times]
    if not times or not all(np.isfinite(times)):
        raise ValueError(f"times must be one or more finite numbers, got {times}")
    key = f"belief_{dim}"
    if key not in run:
        raise ValueError(f"the run has no belief for dimension {dim}")
    plt = _pyplot()
    t, belief, grid = run["t"], run[key], run[f"grid_{dim}"]
    have = np.flatnonzero(np.all(np.isfinite(belief), axis=1))
    if have.size == 0:
        raise ValueError("the run has no belief (was it an adaptive run?)")
    fig, axes = plt.subplots(1, len(times), figsize=(4.2 * len(times), 3.2), squeeze=False)
    for ax, want in zip(axes[0], times, strict=False):
        k = have[np.argmin(np.abs(t[have] - want))]
        ax.bar(
            grid, belief[k], width=(grid[1] - grid[0]) if grid.size > 1 else 1.0, color="tab:blue"
        )
        if np.isfinite(run["stick"][k, dim]):
            ax.axvline(
                np.interp(run["stick"][k, dim], [-1, 1], [grid[0], grid[-1]]),
                color="tab:red",
                lw=1,
                label="raw input",
            )
        ax.set_title(f"t = {t[k]:.1f} s")
        ax.set_xlabel(str(run["names"][dim]))
        ax.set_ylabel("belief w")
        ax.legend(fontsize=7)
    return save_figure(fig, out)


def draw_subsample(run: dict, out: Path) -> Path:
    """Draw the distinct primitives offered at each input over time; return the path.

    ``out`` is a ``.png`` file name or a folder (then ``out/subsample.png``).
    """
    out = figure_path(out, "subsample")
    plt = _pyplot()
    t, n = run["t"], run["n_candidates"]
    mask = n > 0
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(t[mask], n[mask], ".-", ms=3)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("subsample size |Γ̄|")
    ax.set_title("subsampled primitives over time")
    return save_figure(fig, out)
