"""The gait's design: a search over its keyframe numbers and the trajectory optimisation.

:func:`optimise_gait` runs the trajectory optimisation of the Bézier coefficients
(:mod:`mpteleop.biped.trajopt`) from the keyframe design; it makes the gait the library
uses (``mpteleop humanoid optimise-gait``). :func:`optimise` is the earlier search over
the seven keyframe numbers (``mpteleop humanoid search-design``), whose result are the
defaults of :class:`~mpteleop.biped.design.GaitDesign`:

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
from mpteleop.biped.gait import GaitFell, StepMap, fixed_point, reduced_state
from mpteleop.biped.model import load_g1
from mpteleop.biped.simulate import SimConfig, Walker
from mpteleop.biped.trajopt import TrajOptConfig, optimise_straight, optimise_turning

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


def orbit_of(gait, bm, design: GaitDesign, dt: float = 0.005):
    """Straight fixed point of ``gait`` from the design's keyframe start.

    ``(ξ*, residual, (step length m, lateral offset m, duration s))``: three steps
    without the validity checks, one iteration and one Newton step (as the library).
    """
    q, v = initial_state(bm, design)
    xi = reduced_state(bm, q, v, "left")
    warm = StepMap(Walker(bm, SimConfig(dt=dt, check_falls=False)), gait)
    for _ in range(3):
        xi = warm(xi).xi
    step = StepMap(Walker(bm, SimConfig(dt=dt)), gait)
    xi_star, _, res = fixed_point(step, xi, n_iter=1, newton=1)
    out = step(xi_star)
    target = (float(out.offset[0]), float(out.offset[1]), float(out.result.duration))
    return xi_star, res, target


def optimise_gait(
    design: GaitDesign | None = None,
    turn: float = 0.0,
    cfg: TrajOptConfig | None = None,
    dt: float = 0.005,
    log=None,
    start=None,
):
    """Trajectory optimisation of the straight gait, then of its steering for ``turn``.

    The keyframe design (:func:`~mpteleop.biped.design.design_gait`) is the start; the
    straight gait's coefficients are optimised on its simulated orbit
    (:func:`~mpteleop.biped.trajopt.optimise_straight`), then (``turn`` > 0 rad per
    step) the steering direction for a steady turn of ``turn``
    (:func:`~mpteleop.biped.trajopt.optimise_turning`). Returns ``(gait, meta)``; the
    metadata records the design, the settings and both optimisations' numbers.
    ``start`` (a :class:`~mpteleop.biped.hzd.StepGait`) is the straight phase's first
    iterate instead of the design.
    """
    design = design or GaitDesign()
    cfg = cfg or TrajOptConfig()
    log = log or (lambda text: None)
    bm = load_g1()
    base = design_gait(bm, design)
    xi0, res0, target = orbit_of(base, bm, design, dt)
    log(f"designed gait: orbit residual {res0:.1e}; target {target}")
    straight = optimise_straight(bm, base, xi0, target, cfg, dt, log, start)
    log(f"straight: {straight.numbers}")
    gait = straight.gait
    xi_star, res, _ = orbit_of(gait, bm, design, dt)
    log(f"optimised straight orbit: fixed-point residual {res:.1e}")
    meta = {
        "design": asdict(design),
        "dt": dt,
        "config": asdict(cfg),
        "turn": turn,
        "straight": straight.numbers,
        "straight_residual": res,
    }
    if turn > 0:
        turning = optimise_turning(bm, gait, xi_star, turn, target, cfg, dt, log)
        log(f"turning {turn} rad/step: {turning.numbers}")
        gait = turning.gait
        meta["turning"] = turning.numbers
    return gait, meta
