"""Figures of primitive libraries and concatenated trajectories (the paper's Fig. 3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpteleop.assist.selector import select_per_axis
from mpteleop.primitives.kinematics import MotionState
from mpteleop.primitives.library import ForwardArcLibrary, air_library, ground_library
from mpteleop.primitives.trajectory import Trajectory
from mpteleop.validators import figure_path


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out: Path, name: str = "figure") -> Path:
    """Lay out, write ``fig`` as a PNG and close it; return the path written.

    ``out`` is a ``.png`` file name or a folder (then ``out/<name>.png``); folders are
    created. Any other path raises :class:`~mpteleop.validators.UsageError` (a
    ``ValueError``) and nothing is written.
    """
    import matplotlib.pyplot as plt

    try:
        path = figure_path(out, name)
        fig.tight_layout()
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110, format="png")
    finally:
        plt.close(fig)
    return path


def concatenated_trajectory(
    library: ForwardArcLibrary, stick_sequence: np.ndarray, period: float
) -> tuple[Trajectory, list[np.ndarray]]:
    """Drive ``library`` with one stick value (q,) per ``period`` s from rest at the origin.

    Returns the trajectory and, per step, the positions (N, M, 3) of the whole library
    offered at that switch (for drawing the alternatives).
    """
    start = MotionState.steady(
        library.commands(select_per_axis(library.space, stick_sequence[0]))[0]
    )
    traj = Trajectory(start, library.transition_time)
    offered = []
    for k, stick in enumerate(stick_sequence):
        t = k * period
        state = traj.state_at(t)
        offered.append(library.evaluate(state, None, order=0)["x"])
        idx = select_per_axis(library.space, stick)
        traj.switch(t, library.commands(idx)[0], idx)
    return traj, offered


def draw_primitives_figure(out: Path, n: int = 21, steps: int = 4, seed: int = 0) -> Path:
    """Write Fig. 3 to the PNG ``out`` and return the path written.

    Panels: (a) ground ω-library, (b) air (v_z, ω) library, (c) a trajectory over ``steps``
    switches with the selected primitives in red. ``out`` is a file name or a folder (see
    :func:`save_figure`).
    """
    out = figure_path(out, "primitives")  # refuse a bad path before drawing
    plt = _pyplot()
    rng = np.random.default_rng(seed)
    fig = plt.figure(figsize=(15, 4.8))

    ax = fig.add_subplot(1, 3, 1)
    ground = ground_library(n=n)
    arcs = ground.forward_arcs(np.zeros(3), 0.0, order=0)["x"]
    for path in arcs:
        ax.plot(path[:, 0], path[:, 1], color="tab:blue", lw=0.8)
    ax.set_title(f"(a) ground library: {n} values of ω, v = 0.5 m/s, T = {ground.duration} s")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")

    ax = fig.add_subplot(1, 3, 2, projection="3d")
    air = air_library(("v_z", "omega"), n=max(3, n // 3))
    arcs = air.forward_arcs(np.zeros(3), 0.0, order=0)["x"]
    for path in arcs:
        ax.plot(path[:, 0], path[:, 1], path[:, 2], color="tab:blue", lw=0.6)
    ax.set_title("(b) air library: ω × v_z")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")

    ax = fig.add_subplot(1, 3, 3)
    lib = ground_library(n=n)
    sticks = np.clip(np.cumsum(rng.normal(0.0, 0.5, size=(steps, 1)), axis=0), -1, 1)
    period = lib.duration
    traj, offered = concatenated_trajectory(lib, sticks, period)
    for paths in offered:
        for path in paths:
            ax.plot(path[:, 0], path[:, 1], color="0.75", lw=0.6)
    times = np.linspace(0.0, steps * period, 400)
    xs = traj.sample(times, order=0)["x"]
    ax.plot(xs[:, 0], xs[:, 1], color="tab:red", lw=2.0, label="selected primitives")
    switch = traj.sample(np.arange(steps) * period, order=0)["x"]
    ax.plot(switch[:, 0], switch[:, 1], "ko", ms=4, label="switches")
    ax.set_title(f"(c) trajectory over {steps} inputs (τ = {lib.transition_time} s blends)")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=8)

    return save_figure(fig, out)
