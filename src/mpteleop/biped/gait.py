"""Poincaré maps of the simulated walker and the DLQR heading controller.

Step-to-step (Poincaré) maps of the simulated walker, their fixed points, numerical
linearisation and the DLQR heading controller.

The Poincaré section is the instant just after foot strike. Its reduced state is
``ξ = (q_m, q̇_m) ∈ R²ⁿ``: the n actuated joints and rates in stance/swing order (n = 12,
ξ ∈ R²⁴; with the waist n = 15, ξ ∈ R³⁰; the stance sole then fixes the base pose and
velocity; :func:`~mpteleop.biped.simulate.state_on_foot`).
Because the model is left/right symmetric, a step in stance/swing coordinates does not
depend on which leg stands, so a straight gait is a fixed point of one step.

Heading. The stance sole's yaw ``φ`` is the robot's heading. In stance/swing coordinates
the heading error is ``e_m = σ (φ − φ_d)`` with σ = +1 on the left foot and −1 on the
right, and one step maps ``(e_m, ξ) → (−(e_m + Δ_m(ξ, β_m)), P(ξ, β_m))`` where ``Δ_m`` is
the (mirrored) yaw change of the stance sole and ``β_m`` the steering parameter. The
linearisation ``A, B`` of this map at the straight gait is obtained by finite differences of
the full hybrid simulation, and the DLQR gain ``K`` from ``scipy.linalg.solve_discrete_are``;
the step controller is ``β_m[k] = −K (z[k] − z*)``, i.e. ``β[k] = −K_δ (x[k] − x(ψ[k]))``
with ``x(ψ)`` the straight gait at the desired heading.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import solve_discrete_are

from mpteleop.biped.design import GaitDesign, initial_state
from mpteleop.biped.hzd import StepGait
from mpteleop.biped.model import BipedModel
from mpteleop.biped.simulate import SimConfig, StepResult, Walker, state_on_foot


def reduced_state(bm: BipedModel, q: np.ndarray, v: np.ndarray, stance: str) -> np.ndarray:
    """ξ (2n,) of a state with ``stance`` on the ground."""
    mat = bm.mirror_matrix(stance)
    return np.concatenate([bm.mirrored(q, stance, velocity=False), mat @ v])


def sole_yaw(oMc) -> float:
    """Yaw (rad) of a sole placement: the heading of its x axis in the ground plane."""
    rot = oMc.rotation
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


@dataclass
class MapOutput:
    """One step of the reduced map."""

    xi: np.ndarray  # (2n,) next reduced state
    dyaw: float  # rad, yaw change of the stance sole, stance/swing (mirrored) sign
    offset: np.ndarray  # (2,) m, new stance sole in the old sole's frame (mirrored y sign)
    result: StepResult


class StepMap:
    """``ξ ↦ P(ξ, β_m)``: one full hybrid step from a left-stance post-impact state.

    Parameters
    ----------
    walker : Walker
        The simulator (its config decides whether falls stop a step).
    gait : StepGait
        The nominal virtual constraints.
    """

    def __init__(self, walker: Walker, gait: StepGait) -> None:
        self.walker = walker
        self.gait = gait
        self.bm = walker.bm
        self._data = walker.bm.data()
        self.n_steps = 0

    def __call__(self, xi: np.ndarray, beta_m: float = 0.0) -> MapOutput:
        """One step from ξ (2n,) with steering ``beta_m`` rad; GaitFell if it falls."""
        bm = self.bm
        xi = np.asarray(xi, dtype=float)
        n = bm.n_joints
        if xi.shape != (2 * n,):
            raise ValueError(f"reduced state must have shape ({2 * n},), got {xi.shape}")
        q, v = state_on_foot(bm, self._data, xi[:n], xi[n:], "left")
        res = self.walker.step(q, v, "left", self.gait, float(beta_m), pin.SE3.Identity())
        self.n_steps += 1
        if res.status != "ok":
            raise GaitFell(res.reason, res)
        nxt = reduced_state(bm, res.q, res.v, "right")
        new = res.next_stance_pose
        return MapOutput(nxt, sole_yaw(new), new.translation[:2].copy(), res)


class GaitFell(RuntimeError):
    """A step of a map evaluation fell (``reason`` as in :mod:`mpteleop.biped.simulate`)."""

    def __init__(self, reason: str, result: StepResult) -> None:
        super().__init__(f"the step fell: {reason}")
        self.reason = reason
        self.result = result


def settled_state(
    bm: BipedModel,
    gait: StepGait,
    design: GaitDesign | None = None,
    dt: float = 0.005,
    steps: int = 3,
) -> np.ndarray:
    """ξ (2n,), left stance: the design's keyframe start after ``steps`` straight steps.

    The keyframe start is off the periodic orbit; its transient dies out over the steps,
    which run without the validity checks (``check_falls=False``), so the state is near
    the orbit and a fixed-point search with the checks can start from it.
    """
    q, v = initial_state(bm, design)
    xi = reduced_state(bm, q, v, "left")
    warm = StepMap(Walker(bm, SimConfig(dt=dt, check_falls=False)), gait)
    for _ in range(steps):
        xi = warm(xi).xi
    return xi


def fixed_point(
    step: StepMap,
    xi0: np.ndarray,
    policy=None,
    period: int = 1,
    n_iter: int = 6,
    newton: int = 1,
    h: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Fixed point of the ``period``-step closed-loop map.

    ``policy(k, ξ) → β_m`` gives the steering parameter of step k of the period (default 0).
    Iterates the map ``n_iter`` times (it is contracting), then takes ``newton`` Newton
    steps with a forward-difference Jacobian (step ``h``). Returns ``(ξ*, J, residual)``:
    the Jacobian (2n, 2n) of the period map at the last Newton point and
    ``‖P(ξ*) − ξ*‖∞``.
    """
    policy = policy or (lambda k, xi: 0.0)

    def period_map(xi):
        for k in range(period):
            xi = step(xi, policy(k, xi)).xi
        return xi

    xi = np.asarray(xi0, dtype=float).copy()
    for _ in range(n_iter):
        xi = period_map(xi)
    nx = len(xi)
    jac = np.eye(nx)
    for _ in range(newton):
        base = period_map(xi)
        jac = jacobian(period_map, xi, base, h)
        xi = xi - np.linalg.solve(jac - np.eye(nx), base - xi)
    res = float(np.max(np.abs(period_map(xi) - xi)))
    return xi, jac, res


def jacobian(fun, x: np.ndarray, fx: np.ndarray, h: float) -> np.ndarray:
    """Forward-difference Jacobian of ``fun`` at ``x`` (``fx = fun(x)``), step ``h``."""
    cols = []
    for i in range(len(x)):
        dx = np.zeros_like(x)
        dx[i] = h
        cols.append((fun(x + dx) - fx) / h)
    return np.stack(cols, axis=1)


@dataclass(frozen=True)
class HeadingController:
    """The DLQR step-to-step heading controller.

    Attributes
    ----------
    xi_star : ndarray (2n,)
        Straight-gait fixed point.
    A, B : ndarray (2n + 1, 2n + 1), (2n + 1, 1)
        Linearised map of ``z = (e_m, ξ)`` at the straight gait.
    K : ndarray (1, 2n + 1)
        DLQR gain.
    beta_max : float
        Saturation of the steering parameter, rad.
    """

    xi_star: np.ndarray
    A: np.ndarray
    B: np.ndarray
    K: np.ndarray
    beta_max: float

    def beta_m(self, heading_error_m: float, xi: np.ndarray) -> float:
        """Steering parameter (stance/swing sign, rad) for mirrored heading error (rad)."""
        z = np.concatenate([[heading_error_m], np.asarray(xi) - self.xi_star])
        return float(np.clip(-(self.K @ z)[0], -self.beta_max, self.beta_max))


def linearise(step: StepMap, xi_star: np.ndarray, h: float = 1e-6, h_beta: float = 1e-4):
    """Numerical linearisation of the heading-augmented step map.

    ``(A, B)`` of the heading-augmented map at the straight fixed point (finite
    differences of the simulated step; the heading row follows the module docstring).
    """
    base = step(xi_star, 0.0)

    def f(x):
        out = step(x, 0.0)
        return np.concatenate([[out.dyaw], out.xi])

    fx = np.concatenate([[base.dyaw], base.xi])
    jx = jacobian(f, xi_star, fx, h)  # (2n + 1, 2n)
    ob = step(xi_star, h_beta)
    jb = (np.concatenate([[ob.dyaw], ob.xi]) - fx) / h_beta
    nx = len(xi_star)
    a = np.zeros((nx + 1, nx + 1))
    a[0, 0] = -1.0
    a[0, 1:] = -jx[0]
    a[1:, 1:] = jx[1:]
    b = np.zeros((nx + 1, 1))
    b[0, 0] = -jb[0]
    b[1:, 0] = jb[1:]
    return a, b


def dlqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Discrete LQR gain ``K = (R + BᵀPB)⁻¹ BᵀPA`` from the discrete algebraic Riccati eq."""
    p = solve_discrete_are(a, b, q, r)
    return np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
