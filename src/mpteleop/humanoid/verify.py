"""The biped's fast path against its full simulation: the same heading commands through both."""

from __future__ import annotations

import time

import numpy as np

from mpteleop.biped.gait_library import GaitLibrary
from mpteleop.vehicles.biped import BipedFell, BipedVehicle


def circle_command(pose: np.ndarray, radius: float, lookahead: float, psi_max: float) -> float:
    """Pure-pursuit heading command onto a circle.

    Heading command (rad) that steers a walker at pose (x, y, yaw) onto the
    counter-clockwise circle of ``radius`` about the origin: the bearing of the point
    ``lookahead`` m ahead on the circle, relative to the heading, clipped to ±psi_max.
    """
    x, y, yaw = pose
    ang = np.arctan2(y, x) + lookahead / radius
    gx, gy = radius * np.cos(ang), radius * np.sin(ang)
    bearing = np.arctan2(gy - y, gx - x) - yaw
    bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
    return float(np.clip(bearing, -psi_max, psi_max))


def compare_models(
    library: GaitLibrary, n_steps: int = 840, radius: float = 20.0, lookahead: float = 1.0
) -> dict[str, float]:
    """Compare the step map with the full simulation on a circle.

    Walk ``n_steps`` on a circle with the full model (pure pursuit of the pelvis on the
    circle gives the heading commands), replay the same commands through the step map, and
    compare the stance-sole poses. If the full model falls, the comparison covers the steps
    before the fall (``fell_at_step``, −1: no fall).

    Returns the largest position difference (m), heading difference (rad) and duration
    difference (s) over the walk, the final ones, and the wall time of each model.
    """
    psi_max = float(library.psi[-1])
    full, fast = BipedVehicle(library, "full"), BipedVehicle(library, "map")
    start = np.array([0.0, -radius, 0.0])
    full.reset(start, 0.0)
    fast.reset(start, 0.0)
    cmds = []
    fell_at = -1
    t0 = time.perf_counter()
    for k in range(n_steps):
        pelvis = full._path[-1]  # (x, y, z, yaw) at the end of the last step
        psi = circle_command(pelvis[[0, 1, 3]], radius, lookahead, psi_max)
        try:
            full._take_step(psi)
        except BipedFell:
            fell_at = k
            break
        cmds.append(psi)
    t_full = time.perf_counter() - t0
    t0 = time.perf_counter()
    for psi in cmds:
        fast._take_step(psi)
    t_fast = time.perf_counter() - t0
    a = np.array([s["next_sole"] for s in full.steps])
    b = np.array([s["next_sole"] for s in fast.steps])
    dpos = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])
    dyaw = np.abs((a[:, 2] - b[:, 2] + np.pi) % (2 * np.pi) - np.pi)
    dur = np.abs(
        np.array([s["duration"] for s in full.steps])
        - np.array([s["duration"] for s in fast.steps])
    )
    walked = float(np.sum(np.hypot(np.diff(a[:, 0]), np.diff(a[:, 1]))))
    return {
        "steps": len(cmds),
        "fell_at_step": fell_at,
        "sole_path_length_m": walked,  # sole to sole, including the step width
        "max_position_difference_m": float(dpos.max()),
        "final_position_difference_m": float(dpos[-1]),
        "max_heading_difference_rad": float(dyaw.max()),
        "max_duration_difference_s": float(dur.max()),
        "full_wall_s": t_full,
        "map_wall_s": t_fast,
        "full_s_per_step": t_full / max(len(cmds), 1),
    }
