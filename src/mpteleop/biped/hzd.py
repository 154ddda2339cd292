"""Hybrid-zero-dynamics gait controller.

Bézier virtual constraints enforced by input–output linearisation.

Phase variable: ``θ = e_x · (c − p_st)``, the forward position (m) of the centre of mass
relative to the stance sole along the stance foot's heading, normalised to
``s = (θ − θ⁺)/(θ⁻ − θ⁺) ∈ [0, 1]`` over a step. Outputs (n = number of actuators, 12
or 15 with the waist):

* n − 1 of relative degree 2: ``y_i = q_i − h_i(s)``, the stance/swing-ordered joints
  (legs, then the waist: the torso's attitude on the pelvis) except the stance ankle
  pitch (which the phase variable replaces), ``h`` Bézier polynomials of degree M;
* 1 of relative degree 1: ``y_v = θ̇ − v_d(s)``, the forward speed of the centre of mass.

The controller picks the joint accelerations that give ``ÿ = −K_p y − K_d ẏ`` and
``ẏ_v = −k_v y_v`` under the stance-foot constraint (an (n + 6) × (n + 6) linear system:
6 contact rows, 1 phase row, n − 1 output rows: the decoupling matrix), then the torques
by inverse dynamics with the contact wrench (exact feedback linearisation of the
constrained model).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from mpteleop.biped.bezier import bezier_with, derivative_coefficients
from mpteleop.biped.dynamics import Terms
from mpteleop.biped.model import BipedModel
from mpteleop.biped.sizes import JOINT_COUNTS

#: Stance/swing-ordered index of the stance ankle pitch (the one joint not an output).
STANCE_ANKLE_PITCH = 4


def output_joints(n_joints: int) -> np.ndarray:
    """Stance/swing-ordered joints (n − 1,) used as relative-degree-2 outputs.

    All but the stance ankle pitch; ``n_joints`` is 12 (legs) or 15 (legs and waist).
    """
    if n_joints not in _OUTPUTS:
        raise ValueError(f"the model has 12 or 15 actuated joints, not {n_joints}")
    return _OUTPUTS[n_joints]


_OUTPUTS = {n: np.delete(np.arange(n), STANCE_ANKLE_PITCH) for n in JOINT_COUNTS}
for _out in _OUTPUTS.values():
    _out.flags.writeable = False


@dataclass(frozen=True)
class Gains:
    """Output feedback gains.

    Parameters
    ----------
    omega : float, default=20.0
        Natural frequency of the relative-degree-2 output error dynamics, rad/s
        (``K_p = ω²``, ``K_d = 2ζω``).
    zeta : float, default=1.0
        Damping ratio.
    k_v : float, default=10.0
        Rate of the velocity output, 1/s.
    """

    omega: float = 20.0
    zeta: float = 1.0
    k_v: float = 10.0

    def __post_init__(self) -> None:
        for name in ("omega", "zeta", "k_v"):
            val = getattr(self, name)
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be > 0, got {val}")


@dataclass(frozen=True)
class StepGait:
    """The virtual constraints of one step.

    Attributes
    ----------
    alpha : ndarray (n − 1, M + 1)
        Bézier coefficients of the joint outputs, rad (rows follow :func:`output_joints`;
        11 rows for the 12-joint model, 14 with the waist).
    alpha_v : ndarray (Mv + 1,)
        Bézier coefficients of the desired forward speed ``v_d(s)``, m/s.
    theta0, theta1 : float
        Phase variable at the start and end of the step, m.
    dalpha : ndarray (n − 1, M + 1) or None
        Sensitivity of ``alpha`` to the steering parameter β, rad/rad (None: no steering).
    dalpha_start : ndarray (n − 1, M + 1) or None
        Sensitivity of ``alpha`` to the swing sole's yaw relative to the stance sole at
        the start of the step, rad/rad.
    steer_turns : ndarray (k,) or None
        Steering schedule: increasing turns β_1 < … < β_k > 0, rad, at which the
        coefficient offsets of a steered step were optimised (None: the offset is
        ``β·dalpha`` for every β).
    steer_offsets : ndarray (k, n − 1, M + 1) or None
        The offsets ``δα(β_i)`` at those turns, rad; ``steer_offsets[0]`` is
        ``β_1·dalpha``.
    """

    alpha: np.ndarray
    alpha_v: np.ndarray
    theta0: float
    theta1: float
    dalpha: np.ndarray | None = None
    dalpha_start: np.ndarray | None = None
    steer_turns: np.ndarray | None = None
    steer_offsets: np.ndarray | None = None

    def __post_init__(self) -> None:
        if (self.steer_turns is None) != (self.steer_offsets is None):
            raise ValueError("steer_turns and steer_offsets come together")
        if self.steer_turns is not None:
            if self.dalpha is None:
                raise ValueError("a steering schedule needs the sensitivity dalpha")
            turns = np.array(self.steer_turns, dtype=float)
            offsets = np.array(self.steer_offsets, dtype=float)
            dalpha = np.asarray(self.dalpha, dtype=float)
            if (
                turns.ndim != 1
                or len(turns) == 0
                or not (np.all(np.isfinite(turns)) and turns[0] > 0 and np.all(np.diff(turns) > 0))
            ):
                raise ValueError(f"steer_turns must increase from > 0, got {turns}")
            if offsets.shape != (len(turns), *dalpha.shape):
                raise ValueError(
                    f"steer_offsets must have shape {(len(turns), *dalpha.shape)}, "
                    f"got {offsets.shape}"
                )
            if not np.all(np.isfinite(offsets)):
                raise ValueError("steer_offsets must be finite")
            # continuity at the first turn: below it the offset is β·dalpha
            if not np.allclose(offsets[0], turns[0] * dalpha, rtol=1e-9, atol=1e-12):
                raise ValueError("steer_offsets[0] must be steer_turns[0] * dalpha")
            object.__setattr__(self, "steer_turns", turns)
            object.__setattr__(self, "steer_offsets", offsets)

    def steering_offset(self, beta_m: float) -> np.ndarray:
        """``δα(β)`` (n − 1, M + 1), rad, the coefficient offset of a step steered by β rad.

        Without a schedule ``β·dalpha``. With one (a gait library's gait, optimised at
        several turns) it is odd in β and piecewise linear in |β| through the optimised
        offsets: ``β·dalpha`` up to ``β_1``, linear interpolation between ``δα(β_i)`` and
        ``δα(β_{i+1})``, and the last turn's direction scaled beyond ``β_k``. It is
        continuous in β and equals each optimised offset at its turn. ValueError for a
        non-finite β (the walker counts that step as a fall).
        """
        if self.dalpha is None:
            raise ValueError("this gait has no steering sensitivity (dalpha)")
        if not np.isfinite(beta_m):
            raise ValueError(f"the steering must be finite, got {beta_m}")
        b = abs(beta_m)
        turns = self.steer_turns
        if turns is None or b <= turns[0]:
            return beta_m * self.dalpha
        offsets = self.steer_offsets
        assert offsets is not None
        if b >= turns[-1]:
            offset = offsets[-1] * (b / turns[-1])
        else:
            k = int(np.searchsorted(turns, b))
            w = (b - turns[k - 1]) / (turns[k] - turns[k - 1])
            offset = (1.0 - w) * offsets[k - 1] + w * offsets[k]
        return offset if beta_m > 0 else -offset

    @cached_property
    def _derivatives(self):
        return derivative_coefficients(self.alpha), derivative_coefficients(self.alpha_v)

    def outputs_at(self, s: float):
        """Desired joint outputs and v_d at phase s: ``(h, h', h'', v_d, v_d')``."""
        (d1, d2), (v1, v2) = self._derivatives
        h, dh, ddh = bezier_with(self.alpha, d1, d2, s)
        vd, dvd, _ = bezier_with(self.alpha_v[None, :], v1, v2, s)
        return h, dh, ddh, vd[0], dvd[0]

    @property
    def n_joints(self) -> int:
        """Actuated joints of the model these constraints are for (``alpha``'s rows + 1)."""
        return self.alpha.shape[0] + 1

    @property
    def outputs(self) -> np.ndarray:
        """The stance/swing-ordered joints (n − 1,) that ``alpha``'s rows constrain."""
        return output_joints(self.n_joints)

    @property
    def span(self) -> float:
        """θ⁻ − θ⁺, m."""
        return self.theta1 - self.theta0

    def steered(self, beta_m: float, start_yaw: float = 0.0) -> StepGait:
        """The constraints of a steered step.

        The constraints of a step steered by ``beta_m`` rad (stance/swing coordinates)
        that starts with the swing sole at yaw ``start_yaw`` rad relative to the stance
        sole: ``α + δα(β) + γ·dα/dγ`` (:meth:`steering_offset`; ``δα(β) = β·dα/dβ``
        without a steering schedule).
        """
        alpha = self.alpha
        if beta_m != 0.0:
            alpha = alpha + self.steering_offset(beta_m)
        if start_yaw != 0.0 and self.dalpha_start is not None:
            alpha = alpha + start_yaw * self.dalpha_start
        return replace(self, alpha=alpha)

    def started_at(self, qm: np.ndarray, qdm: np.ndarray, theta: float, theta_dot: float):
        """The constraints re-anchored at the actual start of a step.

        The first two coefficients of every output are set so that the outputs and their
        derivatives are zero at the post-impact state (stance/swing joints ``qm``, rates
        ``qdm``, phase ``theta`` m and rate ``theta_dot`` m/s); ``v_d`` starts at
        ``theta_dot``. The later coefficients (the gait) are kept.
        """
        if not theta_dot > 0:
            raise ValueError(
                f"the phase variable must increase at the start of a step, θ̇={theta_dot}"
            )
        m = self.alpha.shape[1] - 1
        span = self.theta1 - theta
        alpha = self.alpha.copy()
        outputs = self.outputs
        alpha[:, 0] = qm[outputs]
        alpha[:, 1] = alpha[:, 0] + span * qdm[outputs] / (m * theta_dot)
        alpha_v = self.alpha_v.copy()
        alpha_v[0] = theta_dot
        return replace(self, alpha=alpha, alpha_v=alpha_v, theta0=float(theta))


@dataclass
class ControlOutput:
    """What the controller computed at one instant."""

    u: np.ndarray  # (n,) N·m, pinocchio joint order
    qdd: np.ndarray  # (nv,) designed acceleration
    wrench: np.ndarray  # (6,) predicted stance wrench
    s: float
    theta: float
    theta_dot: float
    y: np.ndarray  # (n − 1,) rad
    dy: np.ndarray  # (n − 1,) rad/s
    y_v: float  # m/s


def phase(terms: Terms) -> tuple[float, float, np.ndarray, float, np.ndarray]:
    """Phase variable θ (m), θ̇ (m/s), its Jacobian (nv,), drift (m/s²) and the heading (3,)."""
    rot = terms.oMc.rotation
    fwd = np.array([rot[0, 0], rot[1, 0], 0.0])
    fwd /= np.linalg.norm(fwd)
    theta = float(fwd @ (terms.com - terms.oMc.translation))
    return theta, float(fwd @ terms.vcom), fwd @ terms.Jcom, float(fwd @ terms.acom0), fwd


def control(
    bm: BipedModel,
    terms: Terms,
    q: np.ndarray,
    stance: str,
    gait: StepGait,
    gains: Gains,
    mirror: np.ndarray,
) -> ControlOutput:
    """Input–output linearising torques at one state (``mirror``: ``bm.mirror_matrix``)."""
    v = terms.v
    theta, theta_dot, j_theta, d_theta, _ = phase(terms)
    span = gait.span
    s = (theta - gait.theta0) / span
    sd = theta_dot / span
    h, dh, ddh, vd, dvd = gait.outputs_at(s)
    y_v = theta_dot - vd
    theta_dd = dvd * sd - gains.k_v * y_v
    qm = bm.mirrored(q, stance, velocity=False)
    qdm = mirror @ v
    outputs = output_joints(len(qm))
    if len(outputs) != len(h):
        raise ValueError(
            f"the gait constrains {len(h)} outputs, the model has {len(outputs)} ({len(qm)} joints)"
        )
    y = qm[outputs] - h
    dy = qdm[outputs] - dh * sd
    kp, kd = gains.omega**2, 2.0 * gains.zeta * gains.omega
    out_dd = ddh * sd**2 + dh * theta_dd / span - kp * y - kd * dy
    nv = bm.nv
    a = np.empty((nv, nv))
    b = np.empty(nv)
    a[:6] = terms.Jc
    b[:6] = -terms.dc
    a[6] = j_theta
    b[6] = theta_dd - d_theta
    a[7:] = mirror[outputs]
    b[7:] = out_dd
    qdd = np.linalg.solve(a, b)
    tau = terms.M @ qdd + terms.h
    wrench = np.linalg.solve(terms.Jc[:, :6].T, tau[:6])
    u = tau[6:] - terms.Jc[:, 6:].T @ wrench
    return ControlOutput(u, qdd, wrench, float(s), theta, theta_dot, y, dy, float(y_v))
