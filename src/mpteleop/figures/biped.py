"""Figures of the walking biped.

gait-library primitives (paper Fig. 4), the per-heading table, and stick-figure frames of the
walker.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from mpteleop.biped.model import FOOT_X, FOOT_Y
from mpteleop.figures.primitives import _pyplot, save_figure
from mpteleop.vehicles.biped import BipedVehicle

#: Chains of frames drawn as the stick figure (the locked arms hang at their neutral pose).
CHAINS = (
    ("left_sole", "left_ankle_roll_link", "left_knee_link", "left_hip_pitch_link", "pelvis"),
    ("right_sole", "right_ankle_roll_link", "right_knee_link", "right_hip_pitch_link", "pelvis"),
    ("pelvis", "torso_link", "head_link"),
    ("left_wrist_yaw_link", "left_elbow_link", "left_shoulder_pitch_link", "torso_link"),
    ("right_wrist_yaw_link", "right_elbow_link", "right_shoulder_pitch_link", "torso_link"),
)


def _in_frame(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[2]), np.sin(pose[2])
    out = np.array(points, dtype=float)
    x, y = out[..., 0].copy(), out[..., 1].copy()
    out[..., 0] = pose[0] + c * x - s * y
    out[..., 1] = pose[1] + s * x + c * y
    return out


def _foot(ax, pose, color, sigma=1.0):
    corners = np.array(
        [
            [FOOT_X[0], FOOT_Y[0]],
            [FOOT_X[1], FOOT_Y[0]],
            [FOOT_X[1], FOOT_Y[1]],
            [FOOT_X[0], FOOT_Y[1]],
            [FOOT_X[0], FOOT_Y[0]],
        ]
    )
    pts = _in_frame(np.column_stack([corners, np.zeros(5)]), pose)
    ax.plot(pts[:, 0], pts[:, 1], color=color, lw=0.8)


def draw_library(library, out_dir: Path, n_show: int = 9, n_walk: int = 50, seed: int = 1):
    """Write three PNGs.

    primitives from the straight gait (Fig. 4a), a 50-step walk made of selected primitives (Fig.
    4b, map model, random headings) and the per-heading table. Returns their paths.
    """
    plt = _pyplot()
    out_dir = Path(out_dir)
    t = library.tables
    idx = np.unique(np.linspace(0, library.size - 1, n_show).round().astype(int))
    cmap = plt.get_cmap("coolwarm")

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11.0, 5.0), width_ratios=(1, 1.3))
    for k, i in enumerate(idx):
        col = cmap(k / max(len(idx) - 1, 1))
        feet, com = t["orbit_feet"][i], t["orbit_com"][i]
        c0, c1 = _in_frame(com[0], feet[0]), _in_frame(com[1], feet[1])
        ax.plot(c0[:, 0], c0[:, 1], color="tab:green", lw=0.8)  # left stance
        ax.plot(c1[:, 0], c1[:, 1], color="0.5", lw=0.8)  # right stance
        prim = t["step_com"][i, 0]  # left foot down, from the straight gait
        ax.plot(prim[:, 0], prim[:, 1], color=col, lw=1.8, label=f"ψ = {library.psi[i]:+.2f}")
        for j, f in enumerate(feet):
            _foot(ax, f, "tab:green" if j % 2 == 0 else "0.5")
        _foot(ax, t["step_foot"][i, 0], col)
        walk = BipedVehicle(library, "map")
        walk.reset(np.zeros(3), 0.0)
        pts = []
        for _ in range(24):
            walk._take_step(float(library.psi[i]))
            pts.append(walk._path[:, :2])
        pts = np.vstack(pts)
        ax2.plot(pts[:, 0], pts[:, 1], color=col, lw=1.2, label=f"ψ = {library.psi[i]:+.2f}")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        "one step from the straight gait (coloured: CoM with command ψ;\n"
        "green/grey: CoM of the turning gait, left/right stance; soles)",
        fontsize=8,
    )
    ax2.set_aspect("equal")
    ax2.set_xlabel("x [m]")
    ax2.set_title("pelvis over 24 steps at constant ψ (step map)", fontsize=8)
    ax2.legend(fontsize=6, loc="upper left")
    p1 = save_figure(fig, out_dir / "humanoid_primitives.png")

    veh = BipedVehicle(library, "map")
    veh.reset(np.zeros(3), 0.0)
    rng = np.random.default_rng(seed)
    pm = float(library.psi[-1])
    psi = np.clip(np.cumsum(rng.normal(0, 0.125 * pm, n_walk)), -pm, pm)  # a smooth stick
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    paths = []
    for p in psi:
        i = int(np.argmin(np.abs(library.psi - p)))
        veh._take_step(float(library.psi[i]))
        paths.append(veh._path.copy())
        st = veh.steps[-1]
        sigma = 1.0 if st["stance"] == "left" else -1.0
        pr = _in_frame(t["step_com"][i, 0 if sigma > 0 else 1], st["sole"])
        ax.plot(pr[:, 0], pr[:, 1], color="tab:red", lw=1.0)
        _foot(ax, st["sole"], "tab:green" if sigma > 0 else "0.5")
    allp = np.vstack(paths)
    ax.plot(allp[:, 0], allp[:, 1], color="k", lw=0.6, label="pelvis (executed)")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{n_walk} steps; red: the selected primitive's CoM path at each step", fontsize=8)
    ax.legend(fontsize=7)
    p2 = save_figure(fig, out_dir / "humanoid_walk50.png")

    s = library.summary()
    fig, axs = plt.subplots(2, 2, figsize=(8.0, 5.0), sharex=True)
    axs[0, 0].plot(s["psi"], s["heading_change"], ".-")
    axs[0, 0].set_ylabel("heading change / step [rad]")
    axs[0, 1].plot(s["psi"], s["step_length"], ".-", label="length [m]")
    axs[0, 1].plot(s["psi"], s["duration"], ".-", label="duration [s]")
    axs[0, 1].legend(fontsize=7)
    axs[1, 0].semilogy(s["psi"], np.maximum(s["spectral_radius"], 1e-16), ".-")
    axs[1, 0].set_ylabel("max |eig| (two-step map)")
    axs[1, 1].plot(s["psi"], 1000 * s["min_cop_margin"], ".-")
    axs[1, 1].set_ylabel("CoP margin [mm]")
    for a in axs[1]:
        a.set_xlabel("ψ [rad]")
    p3 = save_figure(fig, out_dir / "humanoid_library.png")
    return [p1, p2, p3]


def walker_configs(library, n_steps: int, psi: float, frames: int):
    """Configurations of the walker over some steps.

    Configurations (list of (nq,)) of ``n_steps`` full-simulation steps with command
    ``psi`` from the straight gait, ``frames`` per step, and the model.
    """
    veh = BipedVehicle(library, "full")
    veh.reset(np.zeros(3), 0.0)
    configs = []
    for _ in range(n_steps):
        veh._take_step(psi)
        res = veh.last_result
        pick = np.linspace(0, len(res.q_path) - 1, frames, endpoint=False).round().astype(int)
        configs.extend(res.q_path[pick])
    return configs, veh.bm


def _segments(bm, data, q):
    pin.framesForwardKinematics(bm.model, data, q)
    return [
        np.array([data.oMf[bm.model.getFrameId(n)].translation for n in chain]) for chain in CHAINS
    ]


def draw_walker_frames(
    library, out: Path, n_steps: int = 2, psi: float = 0.0, frames: int = 6, spacing: float = 0.45
):
    """A film strip of the stick-figure walker (full hybrid simulation from the straight gait).

    side views of ``frames`` instants per step, spread ``spacing`` m apart, with the feet's ground
    contacts, and a top view of the whole walk. Returns the PNG path.
    """
    plt = _pyplot()
    configs, bm = walker_configs(library, n_steps, psi, frames)
    data = bm.data()
    fig, (ax_s, ax_t) = plt.subplots(2, 1, figsize=(11.0, 5.5), height_ratios=(2.2, 1))
    cmap = plt.get_cmap("viridis")
    for k, q in enumerate(configs):
        col = cmap(k / max(len(configs) - 1, 1))
        segs = _segments(bm, data, q)
        x0 = q[0]
        for j, pts in enumerate(segs):
            lw = 2.0 if j < 2 else 1.4
            c = ("tab:green" if j == 0 else "0.4") if j < 2 else col
            ax_s.plot(pts[:, 0] - x0 + k * spacing, pts[:, 2], color=c, lw=lw)
            ax_t.plot(pts[:, 0], pts[:, 1], color=col, lw=0.6)
        ax_s.text(k * spacing, -0.08, f"{k}", ha="center", fontsize=6)
    ax_s.axhline(0.0, color="k", lw=0.8)
    ax_s.set_aspect("equal")
    ax_s.set_xticks([])
    ax_s.set_ylabel("z [m]")
    ax_s.set_title(
        f"G1-legged walker, {n_steps} steps with heading command ψ = {psi:+.2f} rad (full "
        f"hybrid simulation), {frames} frames per step (side view, frames spread "
        f"{spacing} m apart; green: left leg)",
        fontsize=8,
    )
    ax_t.set_aspect("equal")
    ax_t.set_xlabel("x [m]")
    ax_t.set_ylabel("y [m]")
    return save_figure(fig, Path(out))


def draw_walker_animation(library, out: Path, n_steps: int = 4, psi: float = 0.0, fps: int = 20):
    """An animated GIF of the stick-figure walker (perspective-free 3-D view)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    plt = _pyplot()
    configs, bm = walker_configs(library, n_steps, psi, 10)
    data = bm.data()
    fig = plt.figure(figsize=(5.0, 5.0))
    ax = fig.add_subplot(projection="3d")
    lines = [ax.plot([], [], [], lw=2.0)[0] for _ in CHAINS]
    xs = np.array([q[0] for q in configs])
    ax.set_xlim(xs.min() - 0.3, xs.max() + 0.3)
    ax.set_ylim(-0.5, 0.5)
    ax.set_zlim(0.0, 1.1)
    ax.set_box_aspect((max(xs.max() - xs.min() + 0.6, 0.6), 1.0, 1.1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")

    def frame(k):
        for line, pts in zip(lines, _segments(bm, data, configs[k]), strict=True):
            line.set_data(pts[:, 0], pts[:, 1])
            line.set_3d_properties(pts[:, 2])
        return lines

    anim = FuncAnimation(fig, frame, frames=len(configs), blit=False)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out
