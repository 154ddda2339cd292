"""The gait's design: a search over its keyframe numbers and the trajectory optimisation.

:func:`optimise_gait` runs the trajectory optimisation of the Bézier coefficients
(:mod:`mpteleop.biped.trajopt`) from the keyframe design: straight gait, steering, then
the straight gait's torque with the steering held (:func:`optimise_steered_gait`);
:class:`GaitRecipe` holds its settings, whose defaults make the gait the library uses
(``mpteleop humanoid optimise-gait``). :func:`optimise` is the earlier search over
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

from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from mpteleop.biped.design import GaitDesign, design_gait
from mpteleop.biped.gait import GaitFell, StepMap, fixed_point, settled_state
from mpteleop.biped.model import load_g1
from mpteleop.biped.simulate import SimConfig, Walker
from mpteleop.biped.sizes import DEFAULT_JOINTS, check_joints
from mpteleop.biped.trajopt import (
    TrajOptConfig,
    load_gait,
    optimise_steered,
    optimise_straight,
    optimise_turning,
    save_gait,
)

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
    gait = design_gait(bm, design)
    step = StepMap(Walker(bm, SimConfig(check_falls=False)), gait)
    xi = settled_state(bm, gait, design)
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
    xi = settled_state(bm, gait, design, dt)
    step = StepMap(Walker(bm, SimConfig(dt=dt)), gait)
    xi_star, _, res = fixed_point(step, xi, n_iter=1, newton=1)
    out = step(xi_star)
    target = (float(out.offset[0]), float(out.offset[1]), float(out.result.duration))
    return xi_star, res, target


def _straight_config() -> TrajOptConfig:
    return TrajOptConfig(min_margin=0.024, max_iter=20, cost_iter=15)


def _turning_config() -> TrajOptConfig:
    return TrajOptConfig(max_iter=16, cost_phase=False)


def _steered_config() -> TrajOptConfig:
    return TrajOptConfig(
        min_margin=0.015, solver="ipopt", cost_iter=40, step_bound=0.1, restore_iter=15
    )


@dataclass(frozen=True)
class GaitRecipe:
    """How the optimised gait is made: the settings of :func:`optimise_gait`.

    The defaults are those of ``mpteleop humanoid optimise-gait``, which made the gait
    shipped with the package.

    Parameters
    ----------
    straight : TrajOptConfig, default ``TrajOptConfig(min_margin=0.024, max_iter=20, cost_iter=15)``
        The straight gait's optimisation from the keyframe design: 20 SLSQP iterations of
        the margin phase, then 15 of the cost phase (SLSQP), which may lower the CoP margin
        to 24 mm (or to the margin phase's less 1 mm) and is kept only if feasible.
    turn : float, default=0.4
        Steady turn the steering direction is optimised for, rad per step (the gait
        library's range; 0: no steering optimisation).
    warm_turns : tuple of float, default=(0.15, 0.275)
        Smaller turns, increasing, whose steering is optimised first, each from the
        previous one's (continuation: from the keyframe design's steering the largest
        turn tips the foot); ``turn``'s starts from the last.
    turning : TrajOptConfig, default ``TrajOptConfig(max_iter=16, cost_phase=False)``
        Each steering optimisation's: 16 iterations of the margin phase only.
    design : GaitDesign
        The keyframe design (the start and the step length, width and duration kept).
    dt : float, default=0.005
        Integration step, s.
    joints : int, default=15
        The model's actuated joints (:func:`~mpteleop.biped.model.load_g1`): 15 (legs and
        waist, the waist's outputs starting at the keyframe design's upright torso) or 12
        (legs, waist locked upright).
    steered : TrajOptConfig or None, default: IPOPT, 40 iterations (below)
        After the steering, the *steered cost phase*: the straight coefficients
        re-optimised for least torque with every turn of the schedule held
        (:func:`~mpteleop.biped.trajopt.optimise_steered`), by default
        ``TrajOptConfig(min_margin=0.015, solver="ipopt", cost_iter=40, step_bound=0.1,
        restore_iter=15)``: 40 IPOPT iterations, every coefficient within 0.1 of the
        margin optimum's, every CoP row ≥ 15 mm, then up to 15 SLSQP iterations of
        restoration. None: not run (the gait is then the margin optimum). It needs a
        steering schedule (``turn`` > 0).
    """

    straight: TrajOptConfig = field(default_factory=_straight_config)
    turn: float = 0.4
    warm_turns: tuple[float, ...] = (0.15, 0.275)
    turning: TrajOptConfig = field(default_factory=_turning_config)
    design: GaitDesign = field(default_factory=GaitDesign)
    dt: float = 0.005
    joints: int = DEFAULT_JOINTS
    steered: TrajOptConfig | None = field(default_factory=_steered_config)

    def __post_init__(self) -> None:
        if not 0 <= self.turn < 0.6:
            raise ValueError(f"turn must be in [0, 0.6) rad per step, got {self.turn}")
        warm = self.warm_turns
        if not (isinstance(warm, tuple) and all(isinstance(t, float) for t in warm)):
            raise ValueError(f"warm_turns must be a tuple of floats, got {warm!r}")
        chain = (*warm, self.turn)
        increasing = all(a < b for a, b in zip(chain, chain[1:], strict=False))
        if warm and not (chain[0] > 0 and increasing):
            raise ValueError(
                f"warm_turns must increase from > 0 to below turn = {self.turn}, got {warm}"
            )
        if self.steered is not None and not self.turn > 0:
            raise ValueError("steered needs a steering schedule to hold (turn > 0)")
        if not self.dt > 0:
            raise ValueError("dt must be > 0")
        check_joints(self.joints)

    def settings(self) -> dict:
        """The recipe as the gait file's metadata records it (JSON-serialisable).

        ``joints`` is recorded only when it is not 12 (gaits were first made with 12
        only) and ``steered_config`` only when the steered cost phase runs, so earlier
        files and cache keys stay valid.
        """
        out = {
            "design": asdict(self.design),
            "dt": self.dt,
            "config": config_settings(self.straight),
            "turn": self.turn,
            "warm_turns": list(self.warm_turns),
            "turning_config": config_settings(self.turning),
        }
        if self.joints != 12:
            out["joints"] = self.joints
        if self.steered is not None:
            out["steered_config"] = config_settings(self.steered)
        return out

    def before_steered(self) -> GaitRecipe:
        """The recipe without its steered cost phase: the gait that phase starts from."""
        return replace(self, steered=None)


#: Settings added to :class:`TrajOptConfig` after gaits were first recorded, at the values
#: that run the original algorithm (SLSQP, no box, no restoration): recorded (and part of
#: the cache key) only when they differ, so earlier gait files and cache keys stay valid.
LATER_SETTINGS = {"solver": "slsqp", "step_bound": None, "restore_iter": 0}


def config_settings(cfg: TrajOptConfig) -> dict:
    """``cfg`` as a gait file records it (see :data:`LATER_SETTINGS`)."""
    out = asdict(cfg)
    for name, original in LATER_SETTINGS.items():
        if out[name] == original:
            del out[name]
    return out


def orbit_numbers(bm, gait, xi_star: np.ndarray, dt: float = 0.005) -> dict:
    """The straight orbit's step from ``xi_star``: what the gait file records of it.

    Smallest CoP margin (m), ``∫‖u‖² dt`` per metre (N²·m·s), landing tilt (rad), step
    length and lateral offset (m, the new sole in the old sole's frame), duration (s).
    """
    step = StepMap(Walker(bm, SimConfig(dt=dt, record_every=1, check_falls=False)), gait)
    out = step(xi_star)
    r = out.result
    n = len(r.torque_path)
    cost = float(np.sum(np.sum(r.torque_path**2, axis=1) * np.diff(r.t[: n + 1])))
    return {
        "min_cop_margin": float(r.min_cop_margin),
        "cost_per_metre": cost / float(out.offset[0]),
        "landing_tilt": float(r.landing_tilt),
        "step_length": float(out.offset[0]),
        "lateral_offset": float(out.offset[1]),
        "duration": float(r.duration),
    }


def steady_turns(
    gait, turns, n_steps: int = 8, bm=None, design: GaitDesign | None = None, dt: float = 0.005
) -> list[dict]:
    """Steady turns of ``gait`` in the full simulation, from its straight orbit.

    For each turn (rad per step) and direction (``"left"``: towards the first stance
    foot, the left; ``"right"``: away from it), ``n_steps`` steps with the steering
    alternating in stance/swing sign, falls not stopping the walk. Each row: ``turn``,
    ``direction``, the smallest CoP margin of the first step and of the later ones (m,
    negative: the foot tips), the largest landing tilt (rad), the integration steps with
    a saturated torque, and the mean heading change per step of the last two steps (rad,
    world sign).
    """
    if n_steps < 2:
        raise ValueError(f"n_steps must be >= 2 (a first and later steps), got {n_steps}")
    bm = bm or load_g1(gait.n_joints)
    xi_star, _, _ = orbit_of(gait, bm, design or GaitDesign(), dt)
    step = StepMap(Walker(bm, SimConfig(dt=dt, check_falls=False)), gait)
    rows = []
    for turn in turns:
        for direction, sign in (("left", 1.0), ("right", -1.0)):
            xi, margins, tilts, saturated, yaws = xi_star, [], [], 0, []
            for k in range(n_steps):
                stance = 1.0 if k % 2 == 0 else -1.0
                out = step(xi, sign * stance * float(turn))
                margins.append(out.result.min_cop_margin)
                tilts.append(out.result.landing_tilt)
                saturated += out.result.saturated
                yaws.append(stance * out.dyaw)
                xi = out.xi
            rows.append(
                {
                    "turn": float(turn),
                    "direction": direction,
                    "first_margin": float(margins[0]),
                    "later_margin": float(min(margins[1:])),
                    "max_tilt": float(max(tilts)),
                    "saturated": int(saturated),
                    "heading_change": float(np.mean(yaws[-2:])),
                }
            )
    return rows


def optimise_gait(
    recipe: GaitRecipe | None = None,
    log=None,
    start=None,
    straight_file: Path | None = None,
    workers: int = 1,
):
    """Trajectory optimisation of the straight gait, then of its steering (``recipe``).

    The keyframe design (:func:`~mpteleop.biped.design.design_gait`) is the start; the
    straight gait's coefficients are optimised on its simulated orbit
    (:func:`~mpteleop.biped.trajopt.optimise_straight`, ``recipe.straight``), then
    (``recipe.turn`` > 0 rad per step) the steering direction for a steady turn of
    ``turn`` (:func:`~mpteleop.biped.trajopt.optimise_turning`, ``recipe.turning``),
    then (``recipe.steered``) the steered cost phase (:func:`optimise_steered_gait`).
    Returns ``(gait, meta)``; the metadata holds :meth:`GaitRecipe.settings` and every
    optimisation's numbers. ``start`` (a :class:`~mpteleop.biped.hzd.StepGait`) is the
    straight phase's first iterate instead of the design. ``straight_file``: where the
    optimised straight gait is kept between the two optimisations (if it exists, the
    straight optimisation is not run again; the caller keys its name by the settings).
    ``workers``: processes simulating each Jacobian's candidates (the result does not
    depend on it).
    """
    recipe = recipe or GaitRecipe()
    design, cfg, dt, turn = recipe.design, recipe.straight, recipe.dt, recipe.turn
    log = log or (lambda text: None)
    bm = load_g1(recipe.joints)
    base = design_gait(bm, design)
    xi0, res0, target = orbit_of(base, bm, design, dt)
    log(f"designed gait: orbit residual {res0:.1e}; target {target}")
    if straight_file is not None and Path(straight_file).exists():
        gait, numbers = load_gait(Path(straight_file))
        log(f"straight gait from {straight_file}")
    else:
        straight = optimise_straight(bm, base, xi0, target, cfg, dt, log, start, workers)
        gait, numbers = straight.gait, straight.numbers
        if straight_file is not None:
            save_gait(Path(straight_file), gait, numbers)
    log(f"straight: {numbers}")
    try:
        xi_star, res, _ = orbit_of(gait, bm, design, dt)
    except GaitFell as e:
        r = e.result
        log(
            f"the optimised straight gait fell ({e.reason}): impulse {r.impulse}, landing "
            f"tilt {r.landing_tilt:.3g} rad, smallest CoP margin {r.min_cop_margin:.4g} m"
        )
        raise
    log(f"optimised straight orbit: fixed-point residual {res:.1e}")
    meta = {**recipe.settings(), "straight": numbers, "straight_residual": res}
    meta["orbit"] = orbit_numbers(bm, gait, xi_star, dt)
    log(f"optimised straight orbit: {meta['orbit']}")
    if turn > 0:
        meta["warm_turning"] = []
        for t in (*recipe.warm_turns, turn):
            turning = optimise_turning(
                bm, gait, xi_star, t, target, recipe.turning, dt, log, workers
            )
            log(f"turning {t} rad/step: {turning.numbers}")
            gait = turning.gait
            if t != turn:
                meta["warm_turning"].append({"turn": t, **turning.numbers})
        meta["turning"] = turning.numbers
    if recipe.steered is not None:
        return optimise_steered_gait(recipe, gait, meta, log, workers)
    return gait, meta


def optimise_steered_gait(recipe: GaitRecipe, gait, meta: dict, log=None, workers: int = 1):
    """The steered cost phase of ``recipe`` (:attr:`GaitRecipe.steered`) from ``gait``.

    ``gait`` and ``meta`` are what :func:`optimise_gait` makes of
    :meth:`GaitRecipe.before_steered`. Returns ``(gait, meta)``: ``meta`` with the recipe's
    settings, the phase's numbers (``"steered"``), the orbit before it
    (``"orbit_before_steered"``) and the new orbit (``"orbit"``).
    """
    if recipe.steered is None:
        raise ValueError("the recipe has no steered cost phase")
    log = log or (lambda text: None)
    bm = load_g1(recipe.joints)
    # the step held to the keyframe design's, as in the straight and turning phases
    target = orbit_of(design_gait(bm, recipe.design), bm, recipe.design, recipe.dt)[2]
    xi_star = orbit_of(gait, bm, recipe.design, recipe.dt)[0]
    steered = optimise_steered(bm, gait, xi_star, target, recipe.steered, recipe.dt, log, workers)
    log(f"steered: {steered.numbers}")
    xi_new, res, _ = orbit_of(steered.gait, bm, recipe.design, recipe.dt)
    log(f"steered straight orbit: fixed-point residual {res:.1e}")
    meta = {
        **meta,
        **recipe.settings(),
        "steered": steered.numbers,
        "steered_residual": res,
        "orbit_before_steered": meta.get("orbit"),
        "orbit": orbit_numbers(bm, steered.gait, xi_new, recipe.dt),
    }
    log(f"steered straight orbit: {meta['orbit']}")
    return steered.gait, meta
