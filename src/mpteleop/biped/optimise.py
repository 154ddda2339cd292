"""Trajectory optimisation of the gait's design parameters on the simulated periodic orbit.

Decision variables: the seven numbers of :class:`~mpteleop.biped.design.GaitDesign`
(step length and width, centre-of-mass height, step time, pendulum pivot x/y, swing
clearance). For each candidate the virtual constraints are designed, the walker is run
from the keyframes onto its periodic orbit (3 steps) and then through steady turns of
``±turn`` rad per step (alternating stance/swing signs, 4 steps each way). The objective
is the smallest centre-of-pressure margin to the foot's edge over those steps (maximised)
with penalties on torque saturation and on a step width below 0.16 m or a step length
below 0.14 m (the feet would collide / the walk would crawl). Nelder–Mead (scipy), since
the margin is a min over time (not smooth).

The defaults of :class:`GaitDesign` are the result of this search (90 evaluations, best
margin 2.8 mm) from ``(0.15, 0.167, 0.647, 0.504, 0.0235, −0.0163, 0.0455)``, itself the
result of shorter searches from hand-made LIP keyframes, with ``turn = 0.05``.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
from scipy.optimize import minimize

from mpteleop.biped.design import GaitDesign, design_gait, initial_state
from mpteleop.biped.gait import GaitFell, StepMap, reduced_state
from mpteleop.biped.model import load_g1
from mpteleop.biped.simulate import SimConfig, Walker

NAMES = (
    "step_length",
    "step_width",
    "com_height",
    "step_time",
    "cop_x",
    "cop_y",
    "clearance",
)


def evaluate_design(design: GaitDesign, turn: float = 0.05) -> tuple[float, int]:
    """(smallest CoP margin m, saturated integration steps) of the orbit and turns."""
    bm = load_g1()
    step = StepMap(Walker(bm, SimConfig(check_falls=False)), design_gait(bm, design))
    q, v = initial_state(bm, design)
    xi = reduced_state(bm, q, v, "left")
    for _ in range(3):
        xi = step(xi).xi
    out = step(xi)
    margins, sat = [out.result.min_cop_margin], out.result.saturated
    for sign in (1.0, -1.0):
        x = xi
        for k in range(4):
            out = step(x, sign * turn * (1.0 if k % 2 == 0 else -1.0))
            x = out.xi
            if k >= 1:
                margins.append(out.result.min_cop_margin)
                sat += out.result.saturated
    return float(min(margins)), int(sat)


def objective(x: np.ndarray, turn: float) -> float:
    """Negative smallest CoP margin of design numbers ``x`` plus penalties (1 if invalid)."""
    try:
        design = GaitDesign(**dict(zip(NAMES, (float(v) for v in x), strict=True)))
        margin, sat = evaluate_design(design, turn)
    except (ValueError, RuntimeError, GaitFell):
        return 1.0
    return -margin + 5e-4 * sat + 10 * max(0.0, 0.16 - x[1]) + 10 * max(0.0, 0.14 - x[0])


def optimise(start: GaitDesign | None = None, turn: float = 0.05, max_evals: int = 120):
    """Run the search; returns ``(best GaitDesign, best margin m, scipy result)``."""
    start = start or GaitDesign()
    x0 = np.array([getattr(start, n) for n in NAMES], dtype=float)
    res = minimize(objective, x0, args=(turn,), method="Nelder-Mead", options={"maxfev": max_evals})
    best = GaitDesign(**{**asdict(start), **dict(zip(NAMES, map(float, res.x), strict=True))})
    return best, -float(res.fun), res
