"""The fast path: the closed-loop step-to-step map tabulated from the full simulation.

The HZD controller re-anchors its virtual constraints at every step start and then
tracks them exactly, so a step's outcome depends on the state it starts from only through
the swing sole's start yaw γ (the previous step's steering) and on its own steering β
(both in stance/swing coordinates, rad). The table holds, on a G × G grid of (γ, β) in
``[−β_max, β_max]²``, the full-simulation outcome of one step: the new stance sole's
offset (m) and yaw (rad) in the old sole's frame, the duration (s), the smallest
centre-of-pressure margin (m, negative when the full simulation falls), the next reduced state
ξ and the base path (x, y, z m, yaw rad, in the sole frame, at N evenly spaced times).
Between grid points it is interpolated with cubic splines, exact at the grid points.

How well this matches the full hybrid simulation over a lap is measured (not assumed)
by ``mpteleop humanoid verify-fast-path`` and a test over a shorter walk.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from scipy.sparse.linalg import spsolve

from mpteleop.biped.gait import GaitFell, StepMap
from mpteleop.biped.model import BipedModel
from mpteleop.biped.simulate import SIMULATION_ERRORS

N_BASE = 25


def base_path(bm: BipedModel, result) -> np.ndarray:
    """Base positions and yaws (N_BASE, 4) at evenly spaced times of a step result."""
    t = result.t
    u = np.linspace(t[0], t[-1], N_BASE)
    out = np.empty((N_BASE, 4))
    for k in range(3):
        out[:, k] = np.interp(u, t, result.base[:, k])
    out[:, 3] = np.interp(u, t, np.unwrap(quat_yaw(result.base[:, 3:7])))
    return out


def quat_yaw(quat_xyzw: np.ndarray) -> np.ndarray:
    """Yaw (rad) of quaternions (n, 4) in pinocchio's (x, y, z, w) order."""
    x, y, z, w = np.moveaxis(np.asarray(quat_xyzw, dtype=float), -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def build_step_table(
    step: StepMap, xi_star: np.ndarray, beta_max: float, n_grid: int = 7, policy_k=None
) -> dict[str, np.ndarray]:
    """Tabulate one step's outcome over (γ, β) (see the module docstring).

    ``policy_k`` is the state-feedback part of the steering (ξ ↦ added β), ignored here:
    the table is indexed by the β actually applied.
    """
    grid = np.linspace(-beta_max, beta_max, n_grid)
    g = len(grid)
    offset = np.empty((g, g, 2))
    dyaw = np.empty((g, g))
    duration = np.empty((g, g))
    xi = np.empty((g, g, len(xi_star)))
    base = np.empty((g, g, N_BASE, 4))
    margin = np.empty((g, g))
    for i, gamma in enumerate(grid):
        start = step(xi_star, float(gamma)).xi  # a state whose swing sole starts at yaw γ
        for j, beta in enumerate(grid):
            try:
                out = step(start, float(beta))
            except (GaitFell, *SIMULATION_ERRORS):  # fell another way, or left the model's
                # domain (a singular constrained system): no outcome
                offset[i, j], dyaw[i, j], duration[i, j] = np.nan, np.nan, np.nan
                xi[i, j], base[i, j], margin[i, j] = np.nan, np.nan, -1.0
                continue
            offset[i, j] = out.offset
            dyaw[i, j] = out.dyaw
            duration[i, j] = out.result.duration
            xi[i, j] = out.xi
            base[i, j] = base_path(step.bm, out.result)
            margin[i, j] = out.result.min_cop_margin
    # cells without an outcome take their β-neighbour's (their margin marks the fall)
    for arr in (offset, dyaw, duration, xi, base):
        for i in range(g):
            for j in range(g):
                if np.isnan(arr[i, j]).any():
                    ok = [jj for jj in range(g) if not np.isnan(arr[i, jj]).any()]
                    if ok:
                        arr[i, j] = arr[i, min(ok, key=lambda jj: abs(jj - j))]
    return {
        "table_grid": grid,
        "table_offset": offset,
        "table_dyaw": dyaw,
        "table_duration": duration,
        "table_xi": xi,
        "table_base": base,
        "table_margin": margin,
    }


class StepTable:
    """Cubic interpolation of a step table (arrays of :func:`build_step_table`)."""

    def __init__(self, tables: dict[str, np.ndarray]) -> None:
        grid = np.asarray(tables["table_grid"])
        self.beta_max = float(grid[-1])
        pts = (grid, grid)
        g = len(grid)
        method = "cubic" if g >= 4 else "linear"
        flat = np.concatenate(
            [
                tables["table_offset"].reshape(g, g, -1),
                tables["table_dyaw"].reshape(g, g, 1),
                tables["table_duration"].reshape(g, g, 1),
                tables["table_margin"].reshape(g, g, 1),
                tables["table_xi"].reshape(g, g, -1),
                tables["table_base"].reshape(g, g, -1),
            ],
            axis=2,
        )
        self._nxi = tables["table_xi"].shape[2]
        # the spline's coefficients by a direct solve: SciPy's default iterative solver
        # (gcrotmk) leaves ≈ 1e-6 of error at the nodes, which the walk sums step by step
        solver = {"solver": spsolve} if method == "cubic" else {}
        self._interp = RegularGridInterpolator(pts, flat, method=method, **solver)

    def __call__(self, gamma: float, beta: float) -> dict[str, np.ndarray]:
        """Interpolated outcome of one step.

        Outcome of a step with start yaw ``gamma`` and steering ``beta`` (clamped to the
        table's range): ``offset`` (2,), ``dyaw``, ``duration``, ``margin`` (the
        centre-of-pressure margin, m; < 0: the step falls), ``xi`` (24,), ``base``
        (N_BASE, 4).
        """
        lo, hi = -self.beta_max, self.beta_max
        v = self._interp([[np.clip(gamma, lo, hi), np.clip(beta, lo, hi)]])[0]
        n = self._nxi
        return {
            "offset": v[0:2],
            "dyaw": float(v[2]),
            "duration": float(v[3]),
            "margin": float(v[4]),
            "xi": v[5 : 5 + n],
            "base": v[5 + n :].reshape(N_BASE, 4),
        }

    def margins(self, gamma: float, betas: np.ndarray) -> np.ndarray:
        """Predicted centre-of-pressure margins of steps.

        Predicted CoP margins (m) of steps with start yaw ``gamma`` and steerings
        ``betas`` (clamped to the table's range).
        """
        lo, hi = -self.beta_max, self.beta_max
        b = np.clip(np.asarray(betas, dtype=float), lo, hi)
        pts = np.column_stack([np.full(len(b), np.clip(gamma, lo, hi)), b])
        return self._interp(pts)[:, 4]

    def safe_beta(self, gamma: float, beta: float, margin: float, n: int = 41) -> float:
        """The nearest steering predicted to keep the CoP margin.

        ``beta`` if its predicted margin is ≥ ``margin`` m, else the nearest of ``n``
        values in the range that is; ``beta`` if none is.
        """
        if self.margins(gamma, np.array([beta]))[0] >= margin:
            return float(beta)
        cand = np.linspace(-self.beta_max, self.beta_max, n)
        ok = cand[self.margins(gamma, cand) >= margin]
        if ok.size == 0:
            return float(beta)
        return float(ok[np.argmin(np.abs(ok - beta))])
