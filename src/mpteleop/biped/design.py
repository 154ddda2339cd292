"""The nominal straight gait.

task-space keyframes (linear inverted pendulum centre of mass, flat swing foot on a lifted path,
level pelvis) solved to joint angles by inverse kinematics, then fitted with Bézier polynomials in
the phase variable.

The keyframes are a starting point only: the gait's periodic orbit is then found on the
full multi-body model by the simulated step map (:mod:`mpteleop.biped.gait`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from mpteleop.biped.bezier import fit_bezier
from mpteleop.biped.dynamics import GRAVITY, LOCAL
from mpteleop.biped.hzd import StepGait, output_joints
from mpteleop.biped.model import FOOT_X, FOOT_Y, BipedModel, other
from mpteleop.biped.simulate import state_on_foot


@dataclass(frozen=True)
class GaitDesign:
    """Parameters of the nominal gait (left stance; the right-stance step is its mirror).

    The defaults are the result of :func:`mpteleop.biped.optimise.optimise` (the largest
    centre-of-pressure margin over the straight orbit and ±0.05 rad/step turns: 2.8 mm).

    Parameters
    ----------
    step_length : float, default=0.1532
        Forward distance between consecutive stance soles, m.
    step_width : float, default=0.1605
        Lateral distance between the soles, m.
    com_height : float, default=0.6356
        Centre-of-mass height above the ground, m (0.70 m with straight legs).
    step_time : float, default=0.4999
        Duration of the pendulum keyframes, s.
    clearance : float, default=0.0464
        Peak swing sole height, m.
    cop_x : float, default=0.0241
        Forward position of the pendulum's pivot in the sole frame, m (foot centre).
    cop_y : float, default=-0.0168
        Lateral position of the pivot in the left sole frame, m (negative: inner edge).
    degree : int, default=6
        Degree of the joint Bézier polynomials.
    n_samples : int, default=25
        Keyframes per step.
    """

    step_length: float = 0.1532
    step_width: float = 0.1605
    com_height: float = 0.6356
    step_time: float = 0.4999
    clearance: float = 0.0464
    cop_x: float = 0.0241
    cop_y: float = -0.0168
    degree: int = 6
    n_samples: int = 25

    def __post_init__(self) -> None:
        checks = {
            "step_length": 0.0 < self.step_length < 0.5,
            "step_width": 0.12 < self.step_width < 0.4,
            "com_height": 0.45 < self.com_height < 0.70,
            "step_time": 0.2 < self.step_time < 1.5,
            "clearance": 0.0 < self.clearance < 0.2,
            "cop_x": FOOT_X[0] < self.cop_x < FOOT_X[1],
            "cop_y": FOOT_Y[0] < self.cop_y < FOOT_Y[1],
            "degree": isinstance(self.degree, int) and 3 <= self.degree <= 12,
            "n_samples": isinstance(self.n_samples, int) and self.n_samples > self.degree,
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise ValueError(f"GaitDesign out of range: {bad} ({self})")


def keyframes(
    design: GaitDesign, t: float, beta: float = 0.0, start_yaw: float = 0.0
) -> dict[str, np.ndarray]:
    """Task targets at time ``t`` s of the left-stance step (stance sole at the origin).

    ``beta`` (rad) turns the swing sole to ``beta`` and the pelvis to ``beta/2`` by the end
    of the step; ``start_yaw`` (rad) is the swing sole's yaw relative to the stance sole
    at the start (the pelvis starts halfway). Both are blended with smooth ramps; the
    centre-of-mass path is the same.
    """
    w = np.sqrt(GRAVITY / design.com_height)
    big_t, half_l, half_w = design.step_time, 0.5 * design.step_length, 0.5 * design.step_width
    a = half_l / np.sinh(w * big_t / 2)
    b = (half_w + design.cop_y) / np.cosh(w * big_t / 2)
    tau = t / big_t
    com = np.array(
        [
            design.cop_x + a * np.sinh(w * (t - big_t / 2)),
            design.cop_y - b * np.cosh(w * (t - big_t / 2)),
            0.0,
        ]
    )
    com[2] = design.com_height
    com_dot_x = a * w * np.cosh(w * (t - big_t / 2))
    smooth = tau**3 * (10 - 15 * tau + 6 * tau**2)
    swing = np.array(
        [
            -design.step_length + 2 * design.step_length * smooth,
            -design.step_width,
            4 * design.clearance * tau * (1 - tau),
        ]
    )
    return {
        "com": com,
        "com_dot_x": np.array(com_dot_x),
        "swing": swing,
        "swing_yaw": np.array(start_yaw * (1 - smooth) + beta * smooth),
        "pelvis_yaw": np.array(0.5 * (start_yaw * (1 - smooth) + beta * smooth)),
    }


def _yaw(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def solve_ik(
    bm: BipedModel,
    data,
    com: np.ndarray,
    swing: np.ndarray,
    stance: str = "left",
    q0: np.ndarray | None = None,
    iters: int = 60,
    tol: float = 1e-10,
    swing_yaw: float = 0.0,
    pelvis_yaw: float = 0.0,
) -> np.ndarray:
    """Inverse kinematics of one keyframe.

    Configuration (nq,) with the stance sole at the origin (flat), the swing sole flat at
    ``swing`` (3,) m turned by ``swing_yaw`` rad, the centre of mass at ``com`` (3,) m and
    a level pelvis turned by ``pelvis_yaw`` rad; with the waist, the waist joints at zero
    (the torso upright on the pelvis, as in the 12-joint model that locks them there).

    Damped Gauss–Newton on the 18 task residuals (21 with the waist); RuntimeError if it
    does not converge.
    """
    model = bm.model
    q = pin.neutral(model) if q0 is None else q0.copy()
    if q0 is None:
        q[2] = 0.78
        for s in ("left", "right"):
            qi = bm.joint_q[s]
            q[qi[0]], q[qi[3]], q[qi[4]] = -0.3, 0.6, -0.3
    target_c = pin.SE3.Identity()
    target_s = pin.SE3(_yaw(swing_yaw), np.asarray(swing, dtype=float))
    pelvis_target = _yaw(pelvis_yaw)
    fc, fs = bm.sole[stance], bm.sole[other(stance)]
    for _ in range(iters):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        com_now = pin.centerOfMass(model, data, q)
        jcom = pin.jacobianCenterOfMass(model, data, q)
        rows, errs = [], []
        errs.append(pin.log6(target_c.actInv(data.oMf[fc])).vector)
        rows.append(pin.getFrameJacobian(model, data, fc, LOCAL))
        errs.append(pin.log6(target_s.actInv(data.oMf[fs])).vector)
        rows.append(pin.getFrameJacobian(model, data, fs, LOCAL))
        errs.append(com_now - com)
        rows.append(jcom)
        errs.append(pin.log3(pelvis_target.T @ data.oMi[1].rotation))
        rows.append(pin.getJointJacobian(model, data, 1, LOCAL)[3:])
        if len(bm.waist_q):
            errs.append(q[bm.waist_q])
            rows.append(np.eye(model.nv)[bm.waist_v])
        e = np.concatenate(errs)
        if np.linalg.norm(e) < tol:
            return q
        jac = np.vstack(rows)
        dq = np.linalg.solve(jac.T @ jac + 1e-10 * np.eye(model.nv), jac.T @ e)
        q = pin.integrate(model, q, -dq)
    raise RuntimeError(f"inverse kinematics did not converge (residual {np.linalg.norm(e):.2e})")


def design_gait(
    bm: BipedModel, design: GaitDesign | None = None, beta_step: float = 0.05
) -> StepGait:
    """The nominal :class:`StepGait` of the left-stance step (mirrored coordinates).

    The steering sensitivities are central differences of designs turned by ``±beta_step``
    rad: ``dalpha`` to the end yaw β and ``dalpha_start`` to the start yaw γ of the swing
    sole (so a step's constraints are ``α + β·dα/dβ + γ·dα/dγ``).
    """
    design = design or GaitDesign()
    base = _design(bm, design, 0.0, 0.0)
    d_end = _design(bm, design, beta_step, 0.0).alpha - _design(bm, design, -beta_step, 0.0).alpha
    d_start = _design(bm, design, 0.0, beta_step).alpha - _design(bm, design, 0.0, -beta_step).alpha
    d_end /= 2 * beta_step
    d_start /= 2 * beta_step
    d_end[:, :2] = d_start[:, :2] = 0.0  # the start of a step is anchored at the state
    return replace(base, dalpha=d_end, dalpha_start=d_start)


def _design(bm: BipedModel, design: GaitDesign, beta: float, start_yaw: float) -> StepGait:
    data = bm.data()
    times = np.linspace(0.0, design.step_time, design.n_samples)
    q = None
    thetas, joints, speeds = [], [], []
    for t in times:
        k = keyframes(design, float(t), beta, start_yaw)
        q = solve_ik(
            bm,
            data,
            k["com"],
            k["swing"],
            "left",
            q,
            swing_yaw=float(k["swing_yaw"]),
            pelvis_yaw=float(k["pelvis_yaw"]),
        )
        thetas.append(k["com"][0])
        speeds.append(float(k["com_dot_x"]))
        joints.append(bm.mirrored(q, "left", velocity=False))
    thetas = np.array(thetas)
    s = (thetas - thetas[0]) / (thetas[-1] - thetas[0])
    alpha = fit_bezier(s, np.array(joints)[:, output_joints(bm.n_joints)], design.degree)
    alpha_v = fit_bezier(s, np.array(speeds)[:, None], 4)[0]
    return StepGait(alpha, alpha_v, float(thetas[0]), float(thetas[-1]))


def initial_state(
    bm: BipedModel, design: GaitDesign | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """A start state on the designed keyframes.

    A start state (q, v) on the designed keyframes at t = 0 (velocity by a 0.1 ms
    finite difference of the inverse kinematics); the walker converges from it onto the
    periodic orbit.
    """
    design = design or GaitDesign()
    data = bm.data()
    h = 1e-4
    k0, k1 = keyframes(design, 0.0), keyframes(design, h)
    q0 = solve_ik(bm, data, k0["com"], k0["swing"])
    q1 = solve_ik(bm, data, k1["com"], k1["swing"], q0=q0)
    v = pin.difference(bm.model, q0, q1) / h

    return state_on_foot(
        bm, data, bm.mirrored(q0, "left", velocity=False), bm.mirror_matrix("left") @ v, "left"
    )
