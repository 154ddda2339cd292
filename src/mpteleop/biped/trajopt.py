"""Trajectory optimisation of the virtual constraints on the simulated step (SLSQP, IPOPT).

The decision variables are Bézier coefficients of the HZD outputs; every candidate is
evaluated by the full hybrid simulation (:class:`~mpteleop.biped.simulate.Walker`, every
integration step recorded), and the solver (``scipy.optimize.minimize(method="SLSQP")``,
or IPOPT through casadi, :mod:`mpteleop.biped._ipopt`) gets the objective and all
constraints with forward-difference Jacobians of the simulation.

* **Straight gait** (:func:`optimise_straight`): the coefficients 2…M of the 11 joint
  outputs and 1…4 of the speed output (the first ones are re-anchored at every step's
  post-impact state). Because the controller re-anchors, the step map is deadbeat in the
  joints (nearly: its Jacobian's eigenvalues are ≈ 1e-3 or less), so the constraints are
  imposed on the *third* simulated step from a state near the orbit, which is the
  candidate's periodic orbit to ≈ 1e-6 (its fixed-point residual is checked after the
  optimisation, not assumed).
* **Turning** (:func:`optimise_turning`): the steering direction ``D = ∂α/∂β − ∂α/∂γ``
  (coefficients 2…M) for the steady turn at ``turn`` rad per step, the step's offset there
  being ``turn·(D + ∂α/∂γ)``; in stance/swing coordinates a steady turn alternates the
  offsets at ``+turn`` and ``−turn``. Optimised at several turns, one after another, the
  offsets make the gait's steering schedule (:meth:`StepGait.steering_offset
  <mpteleop.biped.hzd.StepGait.steering_offset>`). The constraints are imposed on the steps
  of :func:`turn_steps`: a turn towards the stance side (entry from the straight gait and
  both steps of the steady turn) and the first two steps of one away from it.
* **Steered cost phase** (:func:`optimise_steered`): the straight coefficients of a gait
  with a steering schedule re-optimised for least torque, its offsets kept, with every
  turn of the schedule held to the turning rows (a gait that must steer: the straight
  torque optimum alone cannot).

Constraints (each a vector of ``≥ 0`` rows): the centre of pressure at least
``min_margin`` inside the support rectangle at every integration step; the friction cone
``μ f_z ≥ |f_t|``; the normal force ``≥ 20 %`` of the weight; ``|u_j| ≤ torque_fraction ×``
the URDF limit for every joint; the swing sole above the ground before 70 % of the step
and at least ``min_clearance`` high at mid-step; the ground's vertical impulse at
strike pushing up (at least ``MIN_STRIKE_SPEED`` times the mass); the step length, width
and duration within a tolerance of the design's (so the gait still walks at 0.3 m/s)
and, for a turn, the heading change per step within ``heading_tol`` of ``turn``.

Two phases from the keyframe design: (1) the *margin phase* (SLSQP) maximises the
smallest CoP margin t (an epigraph variable: every CoP row ≥ t) with every other row ≥ 0
— the design itself violates the torque rows, so this also makes it feasible; (2) the
*cost phase* (SLSQP or IPOPT, :attr:`TrajOptConfig.solver`) minimises the integral of the
squared joint torques per metre walked, ``∫‖u‖² dt / L`` (N²·m·s), with every CoP row ≥
min(``min_margin``, t − ``margin_slack``) and every other row ≥ 0, from the first phase's
point, optionally within a box of ``step_bound`` around it. Neither solver's iterates
need be feasible (SLSQP's leave the feasible set on this problem; IPOPT's approach it
from outside), so the cost phase's result is the least-cost candidate it simulated at
which every row holds within :data:`FEASIBILITY_TOL`, the first phase's point if none
is cheaper.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from mpteleop.biped.dynamics import GRAVITY
from mpteleop.biped.gait import StepMap
from mpteleop.biped.hzd import StepGait
from mpteleop.biped.model import FOOT_X, FOOT_Y, BipedModel
from mpteleop.biped.simulate import S_SCUFF, SIMULATION_ERRORS, SimConfig, Walker
from mpteleop.biped.sizes import check_joints

#: A candidate whose simulation raises one of ``SIMULATION_ERRORS`` is a penalty for
#: SLSQP (objective 1e3 and every row −1) and NaN for IPOPT.
PENALTY = 1e3

#: The cost phase's solvers (:attr:`TrajOptConfig.solver`).
SOLVERS = ("slsqp", "ipopt")

#: A candidate is feasible if no row is below its bound by more than this.
FEASIBILITY_TOL = 1e-5

#: An SLSQP phase ends "worse than it started" (and then keeps its best point) when its
#: last iterate's merit is below the start's by more than this (1 mm of CoP margin, or
#: 0.1 % on a normalised row): it catches a phase that stops on a candidate that tipped
#: over or failed, not the small trades of margin for a row's slack SLSQP makes on the way.
WORSE_TOL = 1e-3

#: Samples per step of the time-series constraints (every ≈ 5 ms).
N_SAMPLES = 100

#: The ground's vertical impulse at foot strike per unit mass at least this, m/s (the
#: simulation counts a strike whose impulse does not push up as a fall).
MIN_STRIKE_SPEED = 0.001


@dataclass(frozen=True)
class TrajOptConfig:
    """Settings of the gait optimisation.

    Parameters
    ----------
    min_margin : float, default=0.015
        Centre of pressure to the support rectangle's edge that the cost phase asks for
        (at most the margin phase's result less ``margin_slack``), m.
    mu : float, default=0.6
        Friction coefficient of the constraint (the simulation's slip check uses 0.8).
    torque_fraction : float, default=1.0
        Allowed fraction of the URDF torque limits (the simulation saturates at them).
    min_clearance : float, default=0.03
        Swing sole height at mid-step, m.
    length_tol, width_tol : float, default=0.003
        Step length and width (new sole in the old sole's frame) within this of the
        design's, m.
    duration_tol : float, default=0.03
        Step duration within this of the design's, s.
    heading_tol : float, default=0.003
        Heading change per step within this of the target's, rad.
    max_tilt : float, default=0.001
        Largest tilt of the landing sole at strike, rad (the landed sole then settles
        flat; a flat-footed gait should land flat).
    max_iter : int, default=15
        SLSQP iterations of the margin phase (and of the cost phase if ``cost_iter`` is
        None).
    cost_phase : bool, default=True
        Run the second (cost) phase.
    cost_iter : int or None, default=None
        SLSQP iterations of the cost phase (None: ``max_iter``).
    margin_slack : float, default=0.001
        The cost phase keeps the CoP margin within this of the margin phase's, m.
    fd_step : float, default=1e-4
        Forward-difference step in the coefficients (rad, m/s).
    solver : {"slsqp", "ipopt"}, default="slsqp"
        The cost phase's solver: SLSQP (scipy) or IPOPT's interior point (casadi, in the
        ``humanoid`` extra). The margin phase is SLSQP in both cases.
    step_bound : float or None, default=None
        The cost phase keeps every coefficient within this of its start (rad, m/s; None:
        unbounded).
    restore_iter : int, default=0
        SLSQP iterations of a restoration after the cost phase's solver, if its last
        iterate violates a row: from there, maximise the smallest row's slack. Without a
        cost phase, after the margin phase, if its result violates a row (every CoP row
        held to the cost phase's margin, :func:`_optimise`).
    """

    min_margin: float = 0.015
    mu: float = 0.6
    torque_fraction: float = 1.0
    min_clearance: float = 0.03
    length_tol: float = 0.003
    width_tol: float = 0.003
    duration_tol: float = 0.03
    heading_tol: float = 0.003
    max_tilt: float = 0.001
    max_iter: int = 15
    cost_phase: bool = True
    fd_step: float = 1e-4
    margin_slack: float = 0.001
    cost_iter: int | None = None
    solver: str = "slsqp"
    step_bound: float | None = None
    restore_iter: int = 0

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.step_bound is not None and not self.step_bound > 0:
            raise ValueError("step_bound must be None or > 0")
        if not (isinstance(self.restore_iter, int) and self.restore_iter >= 0):
            raise ValueError("restore_iter must be an integer >= 0")
        for name in ("mu", "torque_fraction", "min_clearance", "fd_step", "max_tilt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")
        for name in ("min_margin", "margin_slack"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be > 0")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise ValueError("max_iter must be an integer >= 1")
        if self.cost_iter is not None and not (
            isinstance(self.cost_iter, int) and self.cost_iter >= 1
        ):
            raise ValueError("cost_iter must be None or an integer >= 1")


def step_constraints(
    bm: BipedModel,
    result,
    offset: np.ndarray,
    dyaw: float,
    cfg: TrajOptConfig,
    target: tuple[float, float, float, float],
) -> tuple[float, np.ndarray]:
    """Torque-squared cost (N²·m²·s) and the constraint rows (``≥ 0``) of one step.

    ``target`` is ``(step length m, lateral offset m, duration s, heading change rad)``
    of the step, in stance/swing coordinates.
    """
    n = len(result.wrench_path)
    if n < 3:
        raise ValueError("the step was too short to evaluate")
    t = result.t[:n]
    cost = float(np.sum(np.sum(result.torque_path**2, axis=1) * np.diff(result.t[: n + 1])))
    # a fixed number of rows whatever the step's duration: resampled evenly in time
    grid = np.linspace(t[0], t[-1], N_SAMPLES)

    def resample(a):
        a = np.asarray(a, dtype=float).reshape(n, -1)
        return np.stack([np.interp(grid, t, a[:, k]) for k in range(a.shape[1])], axis=1)

    w = resample(result.wrench_path)
    z, s = resample(result.swing_z)[:, 0], resample(result.phase_path)[:, 0]
    u = result.torque_path
    fz = w[:, 2]
    cop_x, cop_y = -w[:, 4] / fz, w[:, 3] / fz
    m = cfg.min_margin
    rows: list = [
        cop_x - FOOT_X[0] - m,
        FOOT_X[1] - cop_x - m,
        cop_y - FOOT_Y[0] - m,
        FOOT_Y[1] - cop_y - m,
        (cfg.mu * fz - np.hypot(w[:, 0], w[:, 1])) / (bm.mass * GRAVITY),
        [np.min(fz) / (bm.mass * GRAVITY) - 0.2],
        cfg.torque_fraction - np.max(np.abs(u), axis=0) / bm.effort,
        [np.min(np.where(s < S_SCUFF, z, np.inf)) + 0.001],
        [np.max(np.where(np.abs(s - 0.5) < 0.1, z, -np.inf)) - cfg.min_clearance],
        [result.impulse[2] / bm.mass - MIN_STRIKE_SPEED],
    ]
    length, lateral, duration, turn = target
    geo = [
        cfg.max_tilt - result.landing_tilt,
        cfg.length_tol - abs(offset[0] - length),
        cfg.width_tol - abs(offset[1] - lateral),
        cfg.duration_tol - abs(result.duration - duration),
        cfg.heading_tol - abs(dyaw - turn),
    ]
    return cost, np.concatenate([np.ravel(r) for r in rows] + [geo])


_WORKER_EVALUATE = None
_NOT_RUN = object()  # a candidate not simulated yet (None is a failed simulation)


def _install_evaluate(evaluate) -> None:
    """A worker process's initializer: the candidate evaluation it runs."""
    global _WORKER_EVALUATE
    _WORKER_EVALUATE = evaluate


def _evaluate_in_worker(x: np.ndarray):
    assert _WORKER_EVALUATE is not None
    return _WORKER_EVALUATE(x)


class _Simulated:
    """Raw ``(cost, rows)`` of a coefficient vector, cached, and its Jacobian.

    ``evaluate(x)`` returns ``(cost, rows)``, or None if the simulation failed; a failed
    (or non-finite) candidate is ``(PENALTY, −1 …)``, or all NaN with ``nan_failures``
    (for IPOPT). The first candidate evaluated must not fail (it fixes the number of
    rows). ``observer(x, cost, rows)``, if set, sees every candidate that did not fail.
    The Jacobian is a forward difference (one simulation per coefficient; with
    ``nan_failures`` a backward one where the forward candidate failed), also cached.
    With ``workers`` > 1 the forward candidates of a Jacobian are simulated in that many
    forked processes (the same numbers as in one: every candidate is simulated alike);
    use it as a context manager, which shuts the processes down.
    """

    def __init__(
        self, evaluate, h: float, log=None, cop: np.ndarray | None = None, workers: int = 1
    ) -> None:
        self.evaluate = evaluate
        self.h = h
        self.log = log
        self.cop = cop
        self._pool = None
        if workers > 1:  # fork: the workers inherit ``evaluate`` (a closure) unpickled
            self._pool = ProcessPoolExecutor(
                max_workers=workers,
                mp_context=multiprocessing.get_context("fork"),
                initializer=_install_evaluate,
                initargs=(evaluate,),
            )
        self.nan_failures = False
        self.observer = None
        self.n_rows: int | None = None
        self._point = None
        self._jac = None
        self.n_evaluations = 0
        self.n_jacobians = 0

    def __enter__(self) -> _Simulated:
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def _run(self, x: np.ndarray, out=_NOT_RUN) -> tuple[float, np.ndarray]:
        """``(cost, rows)`` of ``x``; ``out``: its evaluation if already simulated."""
        if out is _NOT_RUN:
            out = self.evaluate(x)
        self.n_evaluations += 1
        if out is not None and np.isfinite(out[0]) and np.all(np.isfinite(out[1])):
            f, g = float(out[0]), np.asarray(out[1], dtype=float)
            if self.n_rows is None:
                self.n_rows = len(g)
            if self.observer is not None:
                self.observer(x, f, g)
            return f, g
        if self.n_rows is None:
            raise ValueError("the simulation of the first candidate failed")
        if self.nan_failures:
            return np.nan, np.full(self.n_rows, np.nan)
        return PENALTY, np.full(self.n_rows, -1.0)

    def at(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        if self._point is None or not np.array_equal(self._point[0], x):
            f, g = self._run(x)
            self._point = (x.copy(), f, g)
        return self._point[1], self._point[2]

    def jac(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._jac is None or not np.array_equal(self._jac[0], x):
            f0, g0 = self.at(x)
            jf, jg = np.empty(len(x)), np.empty((len(g0), len(x)))
            forward = [x + self.h * e for e in np.eye(len(x))]
            done = [_NOT_RUN] * len(x)
            if self._pool is not None:
                done = list(self._pool.map(_evaluate_in_worker, forward))
            for i in range(len(x)):
                xp = forward[i]
                f, g = self._run(xp, done[i])
                h = self.h
                if not np.isfinite(f):  # only with nan_failures: a backward difference
                    xp[i] = x[i] - self.h
                    f, g = self._run(xp)
                    h = -self.h
                jf[i], jg[:, i] = (f - f0) / h, (g - g0) / h
            self._jac = (x.copy(), jf, jg)
            self.n_jacobians += 1
            if self.log:
                if self.cop is None:
                    self.log(
                        f"  Jacobian {self.n_jacobians}: cost {f0:.5g}, smallest row "
                        f"{np.min(g0):.4g}"
                    )
                else:
                    self.log(
                        f"  Jacobian {self.n_jacobians}: cost {f0:.5g}, smallest CoP margin "
                        f"{np.min(g0[self.cop]) * 1000:.2f} mm, smallest other row "
                        f"{np.min(g0[~self.cop]):.4g}"
                    )
        return self._jac[1], self._jac[2]


def _margin_phase(sim: _Simulated, x0: np.ndarray, cop: np.ndarray, cfg: TrajOptConfig):
    """Phase 1: maximise the smallest CoP margin t (m), every other row ≥ 0.

    t is an epigraph variable appended to the coefficients; returns ``(x, t, result)``.
    """
    return _epigraph(sim, x0, cop, np.zeros(len(cop)), cfg.max_iter)


def _epigraph(sim: _Simulated, x0, which, lower, iterations: int, bounds=None):
    """SLSQP: maximise t with the rows ``which`` ≥ ``lower`` + t and the others ≥ ``lower``.

    t is an epigraph variable appended to the coefficients (``bounds``: the
    coefficients' (lo, hi) pairs, or None); returns ``(x, t, result)``: SLSQP's last
    iterate, unless it is worse than the start by more than :data:`WORSE_TOL` in the merit
    ``t − v`` (t the smallest slack of the rows ``which``, v the largest violation of the
    others; a failed simulation's rows are all −1): then the point of best merit SLSQP
    evaluated (its iterates and line-search trials; the start if none is better), t its
    smallest slack of the rows ``which``, and the result's message says so.
    """

    def split(z):
        return z[:-1], z[-1]

    def fun(z):
        return -100.0 * z[-1]

    def grad(z):
        out = np.zeros(len(z))
        out[-1] = -100.0
        return out

    def merit(slack):
        other = slack[~which]
        violation = max(0.0, -float(np.min(other))) if other.size else 0.0
        return float(np.min(slack[which])) - violation

    g0 = sim.at(x0)[1] - lower
    start = merit(g0)
    best = [start, x0.copy()]

    def cons(z):
        x, t = split(z)
        g = sim.at(x)[1] - lower
        if (m := merit(g)) > best[0]:  # every point SLSQP evaluates (not the differences)
            best[:] = [m, x.copy()]
        g[which] -= t
        return g

    def cons_jac(z):
        x, _ = split(z)
        jg = sim.jac(x)[1]
        col = np.where(which, -1.0, 0.0)[:, None]
        return np.hstack([jg, col])

    z0 = np.append(x0, np.min(g0[which]))
    res = minimize(
        fun,
        z0,
        jac=grad,
        constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
        bounds=None if bounds is None else [*bounds, (None, None)],
        method="SLSQP",
        options={"maxiter": iterations, "ftol": 1e-6},
    )
    x, t = res.x[:-1], float(res.x[-1])
    if merit(sim.at(x)[1] - lower) < start - WORSE_TOL:
        x = best[1]
        t = float(np.min((sim.at(x)[1] - lower)[which]))
        res.message = f"{res.message}; its last iterate was worse than the start: the best kept"
    return x, t, res


class _BestFeasible:
    """The least-cost candidate with every CoP row ≥ ``margin`` and every other ≥ 0."""

    def __init__(self, cop: np.ndarray, margin: float) -> None:
        self.lower = np.where(cop, margin, 0.0)
        self.x: np.ndarray | None = None
        self.cost = np.inf

    def offer(self, x: np.ndarray, cost: float, rows: np.ndarray) -> None:
        if cost < self.cost and np.min(rows - self.lower) >= -FEASIBILITY_TOL:
            self.x, self.cost = x.copy(), cost


def _cost_phase(sim: _Simulated, x0: np.ndarray, cop: np.ndarray, margin: float, cfg):
    """Phase 2: least cost with every CoP row ≥ ``margin`` m and every other row ≥ 0.

    ``cfg.solver`` picks SLSQP or IPOPT. If the solver's last iterate is not feasible,
    ``cfg.restore_iter`` SLSQP iterations from it maximise the smallest row's slack t
    (every row ≥ its bound + t, in the same box). Returns ``(x, message)`` with the
    solver's message and as ``x``: with IPOPT or a restoration (whose iterates approach
    the feasible set from outside), the least-cost feasible candidate simulated (iterates,
    line-search trials and difference points alike); with SLSQP alone (the original
    algorithm), its last iterate if feasible; otherwise ``x0``.
    """
    cost0, rows0 = sim.at(x0)
    scale = cost0
    best = _BestFeasible(cop, margin)
    best.offer(x0, cost0, rows0)
    iterations = cfg.max_iter if cfg.cost_iter is None else cfg.cost_iter
    bound = np.inf if cfg.step_bound is None else cfg.step_bound
    box = None if cfg.step_bound is None else [(a - bound, a + bound) for a in x0]
    sim.observer = best.offer
    try:
        if cfg.solver == "ipopt":
            from mpteleop.biped._ipopt import minimise

            sim.nan_failures = True
            last, message = minimise(
                lambda x: (sim.at(x)[0] / scale, sim.at(x)[1]),
                lambda x: (sim.jac(x)[0] / scale, sim.jac(x)[1]),
                x0,
                best.lower,
                (x0 - bound, x0 + bound),
                iterations,
                verbose=sim.log is not None,
            )
        else:

            def cons(x):
                g = sim.at(x)[1].copy()
                g[cop] -= margin
                return g

            res = minimize(
                lambda x: sim.at(x)[0] / scale,
                x0,
                jac=lambda x: sim.jac(x)[0] / scale,
                constraints=[{"type": "ineq", "fun": cons, "jac": lambda x: sim.jac(x)[1]}],
                bounds=box,
                method="SLSQP",
                options={"maxiter": iterations, "ftol": 1e-4},
            )
            last, message = res.x, str(res.message)
        sim.nan_failures = False
        rows_last = sim.at(last)[1]
        slack = np.min(rows_last - best.lower)
        if cfg.restore_iter:  # its candidates are offered to ``best``; its result is not used
            message += _restore(sim, last, rows_last, best.lower, cfg.restore_iter, box)[1]
    finally:
        sim.observer = None
        sim.nan_failures = False
    if cfg.solver == "slsqp" and not cfg.restore_iter:
        return (last if slack >= -FEASIBILITY_TOL else x0), message
    return (x0 if best.x is None else best.x), message


def _optimise(evaluate, x0: np.ndarray, cop: np.ndarray, cfg: TrajOptConfig, log, workers=1):
    """Both phases; ``(x, result numbers)``.

    The cost phase asks for ``min(cfg.min_margin, t* − margin_slack)`` of CoP margin, t*
    the first phase's margin; the result is the least-cost candidate it simulated where
    every row holds (the first phase's point if none of lower cost does). ``workers``:
    processes simulating each Jacobian's candidates.
    """
    with _Simulated(evaluate, cfg.fd_step, log, cop, workers) as sim:
        return _two_phases(sim, x0, cop, cfg, log)


def _two_phases(sim: _Simulated, x0: np.ndarray, cop: np.ndarray, cfg: TrajOptConfig, log):
    cost0, rows0 = sim.at(x0)
    x1, _, r1 = _margin_phase(sim, x0, cop, cfg)
    cost1, rows1 = sim.at(x1)
    t1 = float(np.min(rows1[cop]))  # the margin reached (not SLSQP's epigraph value)
    if log:
        log(f"margin phase: smallest CoP margin {t1 * 1000:.2f} mm ({r1.message})")
    req = min(cfg.min_margin, t1 - cfg.margin_slack)
    margin_message = str(r1.message)
    if cfg.cost_phase:
        x2, message2 = _cost_phase(sim, x1, cop, req, cfg)
    else:
        x2, message2 = x1, "not run"
        if cfg.restore_iter:
            x2, restored = _restore(sim, x1, rows1, np.where(cop, req, 0.0), cfg.restore_iter)
            margin_message += restored
            if log and restored:
                log(f"margin phase{restored}")
    ok = cfg.cost_phase and not np.array_equal(x2, x1)  # the cost phase's result is kept
    x = x2
    cost, rows = sim.at(x)
    if log:
        log(f"cost phase ({cfg.solver}): cost {cost1:.5g} -> {cost:.5g} ({message2}); kept: {ok}")
    return x, {
        "cost0": float(cost0),
        "cost": float(cost),
        "min_cop_margin0": float(np.min(rows0[cop])),
        "min_cop_margin": float(np.min(rows[cop])),
        "required_margin": float(req),
        "min_other_row0": float(np.min(rows0[~cop])),
        "min_other_row": float(np.min(rows[~cop])),
        "margin_phase": margin_message,
        "cost_phase": message2,
        "cost_phase_solver": cfg.solver if cfg.cost_phase else "none",
        "cost_phase_kept": bool(ok),
        "n_evaluations": sim.n_evaluations,
    }


def _restore(
    sim: _Simulated,
    x: np.ndarray,
    rows: np.ndarray,
    lower: np.ndarray,
    iterations: int,
    bounds=None,
):
    """A restoration from ``x`` if a row is below its ``lower`` bound: ``(x, message)``.

    ``iterations`` SLSQP iterations (in the box ``bounds``, or None) maximise the smallest
    slack of every row (``rows`` at ``x``); the result is the restoration's point (or
    ``x`` if it ends worse, see :func:`_epigraph`); the message is empty when ``x`` needed
    none.
    """
    slack = float(np.min(rows - lower))
    if slack >= -FEASIBILITY_TOL:
        return x, ""
    every = np.ones(len(rows), dtype=bool)
    restored, t, res = _epigraph(sim, x, every, lower, iterations, bounds)
    return restored, f"; restoration from a slack of {slack:.3g}: {t:.3g} ({res.message})"


def _free_walker(bm: BipedModel, dt: float) -> Walker:
    return Walker(bm, SimConfig(dt=dt, record_every=1, check_falls=False))


@dataclass
class OptimisedGait:
    """Result of an optimisation.

    Attributes
    ----------
    gait : StepGait
        The optimised constraints.
    numbers : dict
        Cost (``∫‖u‖² dt`` per metre, N²·m·s) and smallest CoP margin (m) and smallest
        other constraint row before and after, the margin the cost phase required,
        SLSQP's messages, and the number of simulated candidates.
    """

    gait: StepGait
    numbers: dict


def _straight_gait(base: StepGait, x: np.ndarray) -> StepGait:
    n, m1 = base.alpha.shape
    alpha = base.alpha.copy()
    alpha[:, 2:] += x[: n * (m1 - 2)].reshape(n, m1 - 2)
    alpha_v = base.alpha_v.copy()
    alpha_v[1:] += x[n * (m1 - 2) :]
    return replace(base, alpha=alpha, alpha_v=alpha_v)


def _cop_mask(n_rows_per_step: list[int]) -> np.ndarray:
    """Which rows of the concatenated steps are CoP rows (the first 4·N of each step)."""
    parts = []
    for n in n_rows_per_step:
        m = np.zeros(n, dtype=bool)
        m[: 4 * N_SAMPLES] = True
        parts.append(m)
    return np.concatenate(parts)


def optimise_straight(
    bm: BipedModel,
    base: StepGait,
    xi_start: np.ndarray,
    target: tuple[float, float, float],
    cfg: TrajOptConfig | None = None,
    dt: float = 0.005,
    log=None,
    start: StepGait | None = None,
    workers: int = 1,
) -> OptimisedGait:
    """Optimise the straight gait (see the module docstring).

    ``xi_start`` is a post-impact state near the orbit (24,), ``target`` the design's
    ``(step length m, lateral offset m, duration s)``; ``start`` (default ``base``) is
    the first iterate (a gait with ``base``'s shape, e.g. an earlier optimum);
    ``workers`` processes simulate each Jacobian's candidates (the same result).
    """
    cfg = cfg or TrajOptConfig()
    free = replace(cfg, min_margin=0.0)  # the CoP rows are the raw margins here
    walker = _free_walker(bm, dt)

    def evaluate(x):
        step = StepMap(walker, _straight_gait(base, x))
        try:
            out = step(step(step(xi_start).xi).xi)
            cost, rows = step_constraints(
                bm, out.result, out.offset, out.dyaw, free, (*target, 0.0)
            )
        except SIMULATION_ERRORS:
            return None
        return cost / target[0], rows

    x0 = np.zeros(_n_straight(base))
    if start is not None:
        x0 = np.concatenate(
            [(start.alpha - base.alpha)[:, 2:].ravel(), (start.alpha_v - base.alpha_v)[1:]]
        )
    first = evaluate(x0)
    if first is None:
        raise ValueError("the start gait's simulation failed")
    x, numbers = _optimise(evaluate, x0, _cop_mask([len(first[1])]), cfg, log, workers)
    return OptimisedGait(_straight_gait(base, x), numbers)


def _turning_gait(base: StepGait, d_start: np.ndarray, x: np.ndarray, turn: float) -> StepGait:
    """``base`` steered at ``turn`` along the direction D (coefficients 2…M) ``x``.

    The step's offset at ``turn`` is ``turn·(D + dα/dγ)``. Without a steering schedule in
    ``base`` (the first turn optimised) that is the linear sensitivity ``dalpha`` and the
    schedule's first node; otherwise ``turn`` is appended to ``base``'s schedule, whose
    turns below it keep their offsets.
    """
    n, m1 = base.alpha.shape
    d = np.zeros((n, m1))
    d[:, 2:] = x.reshape(n, m1 - 2)
    direction = d + d_start
    if base.steer_turns is None:
        return replace(
            base,
            dalpha=direction,
            dalpha_start=d_start,
            steer_turns=np.array([turn]),
            steer_offsets=(turn * direction)[None],
        )
    return replace(
        base,
        steer_turns=np.append(base.steer_turns, turn),
        steer_offsets=np.concatenate([base.steer_offsets, (turn * direction)[None]]),
    )


def turn_steps(step: StepMap, xi_star: np.ndarray, turn: float) -> list:
    """The steps a steering direction is held to, from the straight orbit's state ``xi_star``.

    A turn towards the stance side (``+turn`` first: its entry step, then both steps of
    the steady turn) and one away from it (``−turn`` first: its first two steps, where a
    turn's margin is least). ``[(MapOutput, sign, steady)]``: ``sign × turn`` is the
    step's heading change in stance/swing coordinates; ``steady`` marks the steady turn's
    steps (held also to its heading change and duration).
    """
    entry = step(xi_star, turn)
    away = step(entry.xi, -turn)
    toward = step(away.xi, turn)
    entry_away = step(xi_star, -turn)
    second_away = step(entry_away.xi, turn)
    return [
        (entry, 1.0, False),
        (away, -1.0, True),
        (toward, 1.0, True),
        (entry_away, -1.0, False),
        (second_away, 1.0, False),
    ]


def turn_rows(
    bm: BipedModel,
    step: StepMap,
    xi_star: np.ndarray,
    turn: float,
    duration: float,
    cfg: TrajOptConfig,
) -> tuple[float, list[np.ndarray]]:
    """Torque-squared cost of the steady turn's two steps (N²·m²·s) and each step's rows.

    The steps of :func:`turn_steps` from ``xi_star``: every step's CoP, force, torque,
    clearance, impulse and landing-tilt rows of :func:`step_constraints`; the steady
    steps' also their ``duration`` (s) and a heading change of ``±turn``. Raises one of
    ``SIMULATION_ERRORS`` if a step fails.
    """
    n_geo = 5
    rows, cost = [], 0.0
    for out, sign, steady in turn_steps(step, xi_star, turn):
        c, r = step_constraints(
            bm, out.result, out.offset, out.dyaw, cfg, (0.0, 0.0, duration, sign * turn)
        )
        if steady:
            cost += c
            r = np.concatenate([r[: 1 - n_geo], r[-2:]])  # tilt, duration, heading
        else:
            r = r[: 1 - n_geo]  # a step entering the turn: of the geometry rows the tilt
        rows.append(r)
    return cost, rows


def optimise_turning(
    bm: BipedModel,
    base: StepGait,
    xi_star: np.ndarray,
    turn: float,
    target: tuple[float, float, float],
    cfg: TrajOptConfig | None = None,
    dt: float = 0.005,
    log=None,
    workers: int = 1,
) -> OptimisedGait:
    """Optimise the steering direction for a steady turn of ``turn`` rad per step.

    ``base`` must carry the designed sensitivities (its ``dalpha_start`` is kept);
    ``xi_star`` is its straight fixed point and ``target`` the design's
    ``(step length, lateral offset, duration)``. Every step of :func:`turn_steps` is held
    to the CoP, force, torque, clearance and landing-tilt rows; the two steady steps also
    to the duration and to a heading change of ``±turn`` within ``heading_tol``. Without a
    steering schedule in ``base`` the result's schedule is this one turn (and its
    ``dalpha`` the direction found); otherwise ``turn`` (larger than the schedule's turns)
    is appended, starting from the direction of the schedule's last turn.
    """
    if not 0 < turn < 0.6:
        raise ValueError(f"turn must be in (0, 0.6) rad per step, got {turn}")
    if base.dalpha is None or base.dalpha_start is None:
        raise ValueError("the base gait needs its designed steering sensitivities")
    if base.steer_turns is not None and not turn > base.steer_turns[-1]:
        raise ValueError(
            f"turn {turn} must exceed the turns already optimised, {base.steer_turns.tolist()}"
        )
    cfg = cfg or TrajOptConfig()
    free = replace(cfg, min_margin=0.0)
    walker = _free_walker(bm, dt)
    d_start = base.dalpha_start
    sizes: list[int] = []

    def evaluate(x):
        step = StepMap(walker, _turning_gait(base, d_start, x, turn))
        try:
            cost, rows = turn_rows(bm, step, xi_star, turn, target[2], free)
        except SIMULATION_ERRORS:
            return None
        if not sizes:
            sizes.extend(len(r) for r in rows)
        return cost / (2 * target[0]), np.concatenate(rows)

    if base.steer_offsets is None:
        direction = base.dalpha
    else:  # continuation: from the largest turn optimised so far
        direction = base.steer_offsets[-1] / base.steer_turns[-1]
    x0 = (direction - d_start)[:, 2:].ravel().copy()
    if evaluate(x0) is None:
        raise ValueError(f"the start of the {turn} rad/step turn's simulation failed")
    x, numbers = _optimise(evaluate, x0, _cop_mask(sizes), cfg, log, workers)
    return OptimisedGait(_turning_gait(base, d_start, x, turn), numbers)


def optimise_steered(
    bm: BipedModel,
    gait: StepGait,
    xi_start: np.ndarray,
    target: tuple[float, float, float],
    cfg: TrajOptConfig,
    dt: float = 0.005,
    log=None,
    workers: int = 1,
) -> OptimisedGait:
    """Least torque of a steered gait's straight walk with every turn of its schedule held.

    The decision variables are those of :func:`optimise_straight` (the coefficients 2…M
    of the joint outputs, 1…4 of the speed output), from ``gait`` itself; its steering
    schedule's offsets are kept, so each turn's coefficients move with the straight
    ones. The cost is the straight step's ``∫‖u‖² dt`` per metre (N²·m·s). The rows are
    the straight step's (the third from ``xi_start``, as :func:`optimise_straight`) and,
    for every turn of the schedule, those of :func:`turn_rows` from the end of that step
    (the candidate's straight orbit to ≈ 1e-6). Each row is held to its bound (CoP:
    ``cfg.min_margin``; others: 0) or to its value at ``gait`` where that is already
    below: the start is feasible and no row ends worse than it began. One cost phase
    (:func:`_cost_phase`: ``cfg.solver``, ``cfg.step_bound``, ``cfg.restore_iter``);
    the result is the least-cost candidate simulated where every row holds, ``gait`` if
    none is cheaper. ``numbers`` also has the turns' steady-step cost per metre before and
    after (``turn_costs0``, ``turn_costs``), the rows held at their start value and the
    smallest CoP margin of the turns.
    """
    if gait.steer_turns is None:
        raise ValueError("the gait has no steering schedule to hold")
    free = replace(cfg, min_margin=0.0)
    walker = _free_walker(bm, dt)
    length, _, duration = target
    turns = [float(t) for t in gait.steer_turns]

    def simulate(x):
        step = StepMap(walker, _straight_gait(gait, x))
        straight = step(step(step(xi_start).xi).xi)
        cost, rows = step_constraints(
            bm, straight.result, straight.offset, straight.dyaw, free, (*target, 0.0)
        )
        parts, turn_costs = [rows], []
        for turn in turns:
            c, r = turn_rows(bm, step, straight.xi, turn, duration, free)
            parts.extend(r)
            turn_costs.append(c / (2 * length))
        return cost / length, parts, turn_costs

    x0 = np.zeros(_n_straight(gait))
    try:
        cost0, parts0, turn_costs0 = simulate(x0)
    except SIMULATION_ERRORS as exc:
        raise ValueError(f"the start gait's straight walk or a turn failed: {exc}") from None
    cop = _cop_mask([len(r) for r in parts0])
    rows0 = np.concatenate(parts0)
    bound = np.where(cop, cfg.min_margin, 0.0)
    lower = held_bounds(rows0, bound)
    shift = lower - bound  # the solver sees ``rows − shift ≥ bound``

    def evaluate(x):
        try:
            cost, parts, _ = simulate(x)
        except SIMULATION_ERRORS:
            return None
        return cost, np.concatenate(parts) - shift

    with _Simulated(evaluate, cfg.fd_step, log, cop, workers) as sim:
        x, message = _cost_phase(sim, x0, cop, cfg.min_margin, cfg)
        n_evaluations = sim.n_evaluations
    cost, parts, turn_costs = simulate(x)
    rows = np.concatenate(parts)
    n_straight_rows = len(parts0[0])
    turning = np.arange(len(rows)) >= n_straight_rows
    held = lower < bound
    numbers = {
        "cost0": float(cost0),
        "cost": float(cost),
        "turns": turns,
        "turn_costs0": [float(c) for c in turn_costs0],
        "turn_costs": [float(c) for c in turn_costs],
        "min_cop_margin0": float(np.min(rows0[cop & ~turning])),
        "min_cop_margin": float(np.min(rows[cop & ~turning])),
        "min_turn_cop_margin0": float(np.min(rows0[cop & turning])),
        "min_turn_cop_margin": float(np.min(rows[cop & turning])),
        "required_margin": float(cfg.min_margin),
        "rows_held_at_start": int(np.count_nonzero(held)),
        "min_other_row0": float(np.min(rows0[~cop])),
        "min_other_row": float(np.min(rows[~cop])),
        "smallest_slack": float(np.min(rows - lower)),
        "cost_phase": message,
        "cost_phase_solver": cfg.solver,
        "cost_phase_kept": bool(np.any(x != 0.0)),
        "n_evaluations": n_evaluations,
    }
    if log:
        log(f"steered cost phase ({cfg.solver}): cost {cost0:.5g} -> {cost:.5g} ({message})")
    return OptimisedGait(_straight_gait(gait, x), numbers)


def held_bounds(rows0: np.ndarray, bound: np.ndarray) -> np.ndarray:
    """Each row's lower bound: ``bound``, or the row's start value ``rows0`` if lower.

    A row the start already violates is held to its value (it may not get worse), so the
    start is feasible and the result no worse than it in any row. Shapes ``(n_rows,)``.
    """
    return np.minimum(bound, rows0)


def _n_straight(base: StepGait) -> int:
    """The number of straight coefficients optimised (:func:`_straight_gait`)."""
    return base.alpha.shape[0] * (base.alpha.shape[1] - 2) + len(base.alpha_v) - 1


#: The optimised gait shipped with the package, the library's: the 15-joint model's
#: (made by ``mpteleop humanoid optimise-gait --package``).
PACKAGED_GAIT = Path(__file__).parent / "data" / "optimised_gait.npz"
#: The same recipe's gait on the 12-joint model (waist locked), shipped as an option
#: (``optimise-gait --joints 12``).
PACKAGED_LOCKED_WAIST_GAIT = Path(__file__).parent / "data" / "optimised_gait_12.npz"


def packaged_gait(joints: int) -> Path:
    """The shipped gait file of the ``joints``-joint model (15: the library's; 12)."""
    return PACKAGED_GAIT if check_joints(joints) == 15 else PACKAGED_LOCKED_WAIST_GAIT


GAIT_FIELDS = ("alpha", "alpha_v", "theta0", "theta1", "dalpha", "dalpha_start")
#: Written and hashed only when present (gaits without a steering schedule).
SCHEDULE_FIELDS = ("steer_turns", "steer_offsets")


def _fields(gait: StepGait) -> tuple[str, ...]:
    return GAIT_FIELDS + tuple(k for k in SCHEDULE_FIELDS if getattr(gait, k) is not None)


def save_gait(path: Path, gait: StepGait, meta: dict) -> None:
    """Write a gait's coefficients and ``meta`` (JSON-serialisable) to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {k: np.asarray(getattr(gait, k), dtype=float) for k in _fields(gait)}
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, meta_json=np.array(json.dumps(meta, sort_keys=True)), **arrays)
    os.replace(tmp, path)


def load_gait(path: Path) -> tuple[StepGait, dict]:
    """The gait and the metadata of a file written by :func:`save_gait`."""
    with np.load(path) as f:
        meta = json.loads(str(f["meta_json"]))
        gait = StepGait(
            f["alpha"].copy(),
            f["alpha_v"].copy(),
            float(f["theta0"]),
            float(f["theta1"]),
            f["dalpha"].copy(),
            f["dalpha_start"].copy(),
            *(f[k].copy() if k in f.files else None for k in SCHEDULE_FIELDS),
        )
    return gait, meta


def gait_digest(gait: StepGait) -> str:
    """A short hash of a gait's coefficients (part of the gait library's cache key)."""
    h = hashlib.sha256()
    for k in _fields(gait):
        h.update(np.ascontiguousarray(np.asarray(getattr(gait, k), dtype=float)).tobytes())
    return h.hexdigest()[:16]
