"""The full hybrid simulation of walking steps.

single support integrated with RK4 under the HZD controller, foot-strike detection, the impact map
and the leg swap.

A step *falls* (status ``"fell"``) when it leaves the region where the gait controller is
valid; the reasons are checked at every integration step:

* ``"foot_tilt"``: the stance wrench's centre of pressure leaves the support rectangle
  (the foot would roll about an edge);
* ``"lift_off"``: the normal contact force drops below 5 % of the weight;
* ``"slip"``: the tangential force exceeds μ = 0.8 times the normal force;
* ``"joint_limit"``: a leg joint leaves its URDF range;
* ``"scuff"``: the swing sole goes below the ground before 70 % of the step;
* ``"no_touchdown"``: the swing sole has not reached the ground by s = 1.3 or 2.5 s;
* ``"stall"``: the centre of mass stops moving forward;
* ``"impact"``: the ground impulse at foot strike does not push up, or the landing sole
  is tilted by more than 0.1 rad.

Torques are saturated at the URDF effort limits (the plant then differs from the
controller's model; the saturation count is reported).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from mpteleop.biped.dynamics import (
    GRAVITY,
    LOCAL,
    compute_terms,
    forward_dynamics,
    impact_map,
    kinetic_energy,
)
from mpteleop.biped.hzd import Gains, StepGait, control, phase
from mpteleop.biped.model import FOOT_X, FOOT_Y, BipedModel, other

#: What a step's simulation raises when it leaves the model's domain without the validity
#: checks (a singular constrained system, a non-finite state): callers that simulate
#: without them (the trajectory optimisation, the step table) count it as a failed step.
SIMULATION_ERRORS = (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError)

MU = 0.8
MIN_NORMAL = 0.05
S_SCUFF = 0.7
S_MAX = 1.3
T_MAX = 2.5


@dataclass(frozen=True)
class SimConfig:
    """Integration settings.

    Parameters
    ----------
    dt : float, default=0.005
        RK4 step, s (0.002 s changes a step's end state by < 1e-6).
    gains : Gains
        Output feedback gains.
    record_every : int, default=5
        Keep every n-th integration step in the recorded path.
    check_falls : bool, default=True
        Stop a step when it leaves the controller's region of validity (False: only for
        diagnostics and for the gait search, which measures the margins instead).
    anchor : bool, default=True
        Re-anchor the first two Bézier coefficients at each post-impact state (outputs and
        their rates start at zero). False keeps the nominal coefficients: the outputs then
        start off the zero-dynamics surface and converge to it under the PD feedback.
    cop_shaping : bool, default=True
        At each step start, change the third Bézier coefficients (least norm) so that the
        initial centre of pressure is at the foot's centre (the impact leaves the
        velocities, and with them the initial accelerations, off the nominal ones).
    settle : bool, default=True
        The landed flat foot settles flat: the post-impact state is re-seated with the new
        stance sole flat on the ground at its landed position and yaw (same joint angles
        and rates; the step falls with ``"impact"`` if the sole lands tilted > 0.1 rad).
        This is the reduced step map's state (:func:`state_on_foot`), so the full
        simulation and the map agree; without it a landing tilt would be carried into the
        next step and accumulate.
    """

    dt: float = 0.005
    gains: Gains = field(default_factory=Gains)
    record_every: int = 5
    check_falls: bool = True
    anchor: bool = True
    cop_shaping: bool = True
    settle: bool = True

    def __post_init__(self) -> None:
        if not (np.isfinite(self.dt) and 0 < self.dt <= 0.01):
            raise ValueError(f"dt must be in (0, 0.01] s, got {self.dt}")
        if not (isinstance(self.record_every, int) and self.record_every >= 1):
            raise ValueError("record_every must be an integer >= 1")


@dataclass
class StepResult:
    """One simulated step (from just after one impact to just after the next).

    Attributes
    ----------
    status : str
        ``"ok"`` or ``"fell"``; ``reason`` says why it fell ("" if ok).
    stance : str
        Stance leg of the step; the next step's stance leg is the other one.
    duration : float
        Time from the start of the step to foot strike, s.
    q, v : ndarray (nq,), (nv,)
        Post-impact state (the start of the next step); pre-impact velocity in ``v_minus``.
    t, com, base : ndarray (n,), (n, 3), (n, 7)
        Recorded times (from the step start, s), centre of mass (m) and base pose
        (position m, quaternion xyzw).
    stance_pose, next_stance_pose : pinocchio.SE3
        World placements of the stance sole and of the new stance sole at strike.
    impulse : ndarray (6,)
        Ground impulse on the new stance sole, its frame (N·s, N·m·s).
    min_normal, min_cop_margin, max_output_error : float
        Smallest normal force (N), smallest distance (m) of the centre of pressure to the
        support rectangle's edge, largest |y| (rad) over the step.
    saturated : int
        Integration steps with a saturated torque.
    energy_before, energy_after : float
        Kinetic energy at strike before and after the impact, J.
    y_norm : ndarray (n,)
        ``max_i |y_i|`` (rad) at the recorded times.
    q_path : ndarray (n, nq)
        Configurations at the recorded times (the last one is pre-impact).
    wrench_path : ndarray (n − 1, 6)
        Stance wrench in the sole frame (N, N·m) at the recorded times before strike.
    torque_path : ndarray (n − 1, n_joints)
        Applied (saturated) joint torques, N·m, pinocchio order, same times.
    swing_z : ndarray (n − 1,)
        Height of the swing sole, m, same times.
    phase_path : ndarray (n − 1,)
        Normalised phase s at the same times.
    landing_tilt : float
        Tilt of the swing sole at strike, rad (before it settles flat).
    """

    status: str
    reason: str
    stance: str
    duration: float
    q: np.ndarray
    v: np.ndarray
    v_minus: np.ndarray
    t: np.ndarray
    com: np.ndarray
    base: np.ndarray
    stance_pose: object
    next_stance_pose: object
    impulse: np.ndarray
    min_normal: float
    min_cop_margin: float
    max_output_error: float
    saturated: int
    energy_before: float
    energy_after: float
    y_norm: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 19)))
    wrench_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    torque_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 12)))
    swing_z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    phase_path: np.ndarray = field(default_factory=lambda: np.zeros(0))
    landing_tilt: float = float("nan")


class Walker:
    """Simulates steps of the biped (one pinocchio Data, not thread-safe)."""

    def __init__(self, bm: BipedModel, config: SimConfig | None = None) -> None:
        self.bm = bm
        self.config = config or SimConfig()
        self.data = bm.data()
        self._mirror = {s: bm.mirror_matrix(s) for s in ("left", "right")}
        self.n_evaluations = 0

    # -- one right-hand side evaluation --------------------------------------------------
    def _rhs(self, q, v, stance, gait, oMc):
        bm = self.bm
        terms = compute_terms(bm, self.data, q, v, stance)
        ctl = control(bm, terms, q, stance, gait, self.config.gains, self._mirror[stance])
        u = np.clip(ctl.u, -bm.effort, bm.effort)
        qdd, wrench = forward_dynamics(terms, u, oMc)
        self.n_evaluations += 1
        self._u = u
        return qdd, wrench, terms, ctl, bool(np.any(u != ctl.u))

    def start_gait(self, q, v, stance, gait: StepGait, beta_m: float) -> StepGait:
        """The step's constraints: ``gait`` steered by ``beta_m`` and anchored at (q, v)."""
        terms = compute_terms(self.bm, self.data, q, v, stance)
        theta, theta_dot, *_ = phase(terms)
        qm = self.bm.mirrored(q, stance, velocity=False)
        qdm = self._mirror[stance] @ v
        rel = terms.oMc.rotation.T @ terms.oMs.rotation
        start_yaw = float(np.arctan2(rel[1, 0], rel[0, 0]))
        if stance == "right":
            start_yaw = -start_yaw  # stance/swing (mirrored) sign
        g = gait.steered(beta_m, start_yaw).started_at(qm, qdm, theta, theta_dot)
        if self.config.cop_shaping:
            g = self._shape_start(terms, q, stance, g)
        return g

    def _cop(self, terms, q, stance, g) -> np.ndarray:
        ctl = control(self.bm, terms, q, stance, g, self.config.gains, self._mirror[stance])
        w = ctl.wrench
        return np.array([-w[4] / w[2], w[3] / w[2]])

    def _shape_start(self, terms, q, stance, g: StepGait) -> StepGait:
        """Shape the start of a step so its initial CoP is centred.

        Least-norm change of the third Bézier coefficients (the outputs' curvature at
        s = 0) that puts the initial centre of pressure at the support's centre.
        """
        target = np.array([0.5 * (FOOT_X[0] + FOOT_X[1]), 0.5 * (FOOT_Y[0] + FOOT_Y[1])])
        c0 = self._cop(terms, q, stance, g)
        h = 1e-3
        cols = []
        for i in range(g.alpha.shape[0]):
            a = g.alpha.copy()
            a[i, 2] += h
            cols.append((self._cop(terms, q, stance, replace(g, alpha=a)) - c0) / h)
        jac = np.stack(cols, axis=1)  # (2, n − 1)
        step = np.linalg.lstsq(jac, target - c0, rcond=None)[0]
        a = g.alpha.copy()
        a[:, 2] += step
        return replace(g, alpha=a)

    def step(
        self,
        q0: np.ndarray,
        v0: np.ndarray,
        stance: str,
        gait: StepGait,
        beta_m: float = 0.0,
        oMc=None,
    ) -> StepResult:
        """Simulate one step from a post-impact state with ``stance`` on the ground.

        ``beta_m`` is the steering parameter in stance/swing coordinates (rad; the swing
        foot lands turned by about this much). ``oMc`` is the stance sole's ground
        placement (default: its placement at ``q0``).
        """
        bm, model, cfg = self.bm, self.bm.model, self.config
        swing = other(stance)
        if oMc is None:
            pin.framesForwardKinematics(model, self.data, q0)
            oMc = self.data.oMf[bm.sole[stance]].copy()
        try:
            if cfg.anchor:
                g = self.start_gait(q0, v0, stance, gait, beta_m)
            else:
                g = gait.steered(beta_m)
        except ValueError:
            return self._fell("stall", stance, q0, v0, oMc)
        weight = bm.mass * GRAVITY
        q, v, t = q0.copy(), v0.copy(), 0.0
        dt = cfg.dt
        ts, coms, bases, ys, qs = [], [], [], [], []
        wrenches, torques, swing_zs, phases = [], [], [], []
        min_n, min_margin, max_y, sat = np.inf, np.inf, 0.0, 0
        k = 0
        reason = ""
        prev = None
        while True:
            qdd1, wrench, terms, ctl, s1 = self._rhs(q, v, stance, g, oMc)
            # validity checks at the start of each integration step
            fz = wrench[2]
            min_n = min(min_n, fz)
            if fz < MIN_NORMAL * weight:
                reason = "lift_off"
            else:
                cop = np.array([-wrench[4] / fz, wrench[3] / fz])
                margin = min(
                    cop[0] - FOOT_X[0], FOOT_X[1] - cop[0], cop[1] - FOOT_Y[0], FOOT_Y[1] - cop[1]
                )
                min_margin = min(min_margin, margin)
                if margin < 0:
                    reason = "foot_tilt"
                elif np.hypot(wrench[0], wrench[1]) > MU * fz:
                    reason = "slip"
            qj = q[7:]
            if np.any(qj < bm.lower) or np.any(qj > bm.upper):
                reason = reason or "joint_limit"
            z_sw = terms.oMs.translation[2]
            if ctl.s < S_SCUFF and z_sw < -0.002:
                reason = reason or "scuff"
            if ctl.s > S_MAX or t > T_MAX:
                reason = reason or "no_touchdown"
            if ctl.theta_dot <= 0.0:
                reason = reason or "stall"
            max_y = max(max_y, float(np.max(np.abs(ctl.y))))
            sat += s1
            if k % cfg.record_every == 0:
                ts.append(t)
                coms.append(terms.com.copy())
                bases.append(q[:7].copy())
                ys.append(float(np.max(np.abs(ctl.y))))
                qs.append(q.copy())
                wrenches.append(wrench.copy())
                torques.append(self._u.copy())
                swing_zs.append(float(z_sw))
                phases.append(float(ctl.s))
            if reason and not cfg.check_falls:
                reason = (
                    "" if reason in ("lift_off", "foot_tilt", "slip", "joint_limit") else reason
                )
            if reason:
                return self._fell(reason, stance, q, v, oMc, t, ts, coms, bases)
            if ctl.s >= S_SCUFF and z_sw <= 0.0 and terms.vs[2] < 0.0 and prev is not None:
                break
            prev = (q.copy(), v.copy(), t, z_sw, qdd1)
            q, v = self._rk4(q, v, qdd1, dt, stance, g, oMc)
            t += dt
            k += 1
        # foot strike between prev (z > 0) and now (z <= 0): secant refinement of the time
        q_p, v_p, t_p, z_p, qdd_p = prev
        z_n, h = z_sw, dt
        for _ in range(3):
            h = h * z_p / (z_p - z_n) if z_p != z_n else h
            q, v = self._rk4(q_p, v_p, qdd_p, h, stance, g, oMc)
            pin.framesForwardKinematics(model, self.data, q)
            z_n = self.data.oMf[bm.sole[swing]].translation[2]
            if abs(z_n) < 1e-9:
                break
        t = t_p + h
        ts.append(t)
        pin.centerOfMass(model, self.data, q)
        coms.append(self.data.com[0].copy())
        bases.append(q[:7].copy())
        ys.append(ys[-1] if ys else 0.0)
        qs.append(q.copy())
        pin.framesForwardKinematics(model, self.data, q)
        oMs = self.data.oMf[bm.sole[swing]].copy()
        tilt = np.arccos(np.clip(oMs.rotation[2, 2], -1.0, 1.0))
        v_plus, impulse = impact_map(bm, self.data, q, v, bm.sole[swing])
        e_b = kinetic_energy(bm, self.data, q, v)
        e_a = kinetic_energy(bm, self.data, q, v_plus)
        status, reason = "ok", ""
        if cfg.check_falls and (impulse[2] <= 0.0 or tilt > 0.1):
            status, reason = "fell", "impact"
        q_next, v_next = q, v_plus
        if cfg.settle and tilt <= 0.1:
            q_next, v_next, oMs = self._settle(q, v_plus, swing, oMs)
        return StepResult(
            status,
            reason,
            stance,
            t,
            q_next,
            v_next,
            v,
            np.array(ts),
            np.array(coms),
            np.array(bases),
            oMc,
            oMs,
            impulse,
            float(min_n),
            float(min_margin),
            max_y,
            sat,
            e_b,
            e_a,
            np.array(ys),
            np.array(qs),
            np.array(wrenches).reshape(-1, 6),
            np.array(torques).reshape(-1, self.bm.n_joints),
            np.array(swing_zs),
            np.array(phases),
            float(tilt),
        )

    def _settle(self, q, v, new_stance: str, oMs):
        """The post-impact state with the new stance sole flat on the ground.

        Same joint angles and rates, the sole at its landed position and yaw with zero
        roll and pitch, the base pose and velocity from the stance constraint.
        """
        bm = self.bm
        yaw = float(np.arctan2(oMs.rotation[1, 0], oMs.rotation[0, 0]))
        c, s = np.cos(yaw), np.sin(yaw)
        flat = pin.SE3(
            np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
            np.array([oMs.translation[0], oMs.translation[1], 0.0]),
        )
        qm = bm.mirrored(q, new_stance, velocity=False)
        qdm = self._mirror[new_stance] @ v
        q2, v2 = state_on_foot(bm, self.data, qm, qdm, new_stance, flat)
        return q2, v2, flat

    def _rk4(self, q, v, a1, h, stance, g, oMc):
        model = self.bm.model
        q2 = pin.integrate(model, q, 0.5 * h * v)
        v2 = v + 0.5 * h * a1
        a2 = self._rhs(q2, v2, stance, g, oMc)[0]
        q3 = pin.integrate(model, q, 0.5 * h * v2)
        v3 = v + 0.5 * h * a2
        a3 = self._rhs(q3, v3, stance, g, oMc)[0]
        q4 = pin.integrate(model, q, h * v3)
        v4 = v + h * a3
        a4 = self._rhs(q4, v4, stance, g, oMc)[0]
        dq = h / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
        dv = h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        return pin.integrate(model, q, dq), v + dv

    def _fell(self, reason, stance, q, v, oMc, t=0.0, ts=(), coms=(), bases=()):
        nan = float("nan")
        return StepResult(
            "fell",
            reason,
            stance,
            t,
            q,
            v,
            v,
            np.array(ts),
            np.array(coms).reshape(-1, 3),
            np.array(bases).reshape(-1, 7),
            oMc,
            None,
            np.full(6, nan),
            nan,
            nan,
            nan,
            0,
            nan,
            nan,
        )


def state_on_foot(
    bm: BipedModel, data, qm: np.ndarray, qdm: np.ndarray, stance: str, oMc=None
) -> tuple[np.ndarray, np.ndarray]:
    """Full state from stance/swing joint coordinates.

    Full state (q, v) from stance/swing joints ``qm``, rates ``qdm`` (n,) with the stance
    sole at ``oMc`` (default: flat at the origin) and at rest on the ground.
    """
    model = bm.model
    oMc = pin.SE3.Identity() if oMc is None else oMc
    q = pin.neutral(model)
    bm.unmirror_into(q, qm, stance, velocity=False)
    pin.framesForwardKinematics(model, data, q)
    bMc = data.oMf[bm.sole[stance]]
    oMb = oMc * bMc.inverse()
    q[:3] = oMb.translation
    q[3:7] = pin.Quaternion(oMb.rotation).coeffs()
    v = np.zeros(model.nv)
    bm.unmirror_into(v, qdm, stance, velocity=True)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    jc = pin.getFrameJacobian(model, data, bm.sole[stance], LOCAL)
    v[:6] = -np.linalg.solve(jc[:, :6], jc[:, 6:] @ v[6:])
    return q, v
