"""Constrained single-support dynamics and the foot-strike impact map.

Single-support dynamics with the stance foot as a 6-D holonomic constraint, and the
impact map at foot strike from the impulse equations.

Single support (stance sole frame ``c`` fixed to the ground, wrench ``λ`` in its local frame)::

    M(q) q̈ + h(q, q̇) = Sᵀ u + J_c(q)ᵀ λ,        J_c q̈ + J̇_c q̇ = −2ζω J_c q̇ − ω² e_c

(the right-hand side is Baumgarte stabilisation of the constraint drift ``e_c``, the log of
the sole's pose error). Impact of the swing sole ``s`` (plastic, flat foot, 6-D impulse
``Λ``)::

    M (q̇⁺ − q̇⁻) = J_sᵀ Λ,        J_s q̇⁺ = 0.

Both are solved as KKT systems with NumPy. The constraint Jacobians are pinocchio's
``LOCAL`` frame Jacobians (rows: linear then angular velocity in the sole frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mpteleop.biped.model import BipedModel, other

LOCAL = pin.ReferenceFrame.LOCAL
BAUMGARTE_OMEGA = 20.0  # rad/s
GRAVITY = 9.81


@dataclass
class Terms:
    """Dynamics and kinematics terms at one state (all in pinocchio's velocity coordinates).

    Attributes
    ----------
    M : ndarray (nv, nv)       joint-space inertia, kg·m² / kg
    h : ndarray (nv,)          Coriolis, centrifugal and gravity terms
    Jc : ndarray (6, nv)       stance sole Jacobian, LOCAL
    dc : ndarray (6,)          J̇_c q̇ (stance sole spatial acceleration at q̈ = 0), LOCAL
    com, vcom, acom0 : ndarray (3,)  centre of mass position m, velocity m/s, and its
                               acceleration at q̈ = 0, m/s², world frame
    Jcom : ndarray (3, nv)     centre-of-mass Jacobian, world frame
    oMc, oMs : pinocchio.SE3   stance and swing sole placements in the world
    vs : ndarray (3,)          swing sole linear velocity, world frame, m/s
    v : ndarray (nv,)          the velocity the terms were computed at
    """

    M: np.ndarray
    h: np.ndarray
    Jc: np.ndarray
    dc: np.ndarray
    com: np.ndarray
    vcom: np.ndarray
    acom0: np.ndarray
    Jcom: np.ndarray
    oMc: object
    oMs: object
    vs: np.ndarray
    v: np.ndarray


def compute_terms(bm: BipedModel, data, q: np.ndarray, v: np.ndarray, stance: str) -> Terms:
    """Evaluate :class:`Terms` at ``(q, v)`` with ``stance`` ('left' or 'right') on the ground."""
    model = bm.model
    fc, fs = bm.sole[stance], bm.sole[other(stance)]
    pin.computeAllTerms(model, data, q, v)
    Mm = data.M.copy()
    Mm = np.triu(Mm) + np.triu(Mm, 1).T
    h = data.nle.copy()
    Jc = pin.getFrameJacobian(model, data, fc, LOCAL).copy()
    Jcom = data.Jcom.copy()
    a0 = np.zeros(model.nv)
    pin.centerOfMass(model, data, q, v, a0)  # second-order kinematics with q̈ = 0
    com, vcom, acom0 = data.com[0].copy(), data.vcom[0].copy(), data.acom[0].copy()
    pin.updateFramePlacements(model, data)
    dc = pin.getFrameAcceleration(model, data, fc, LOCAL).vector.copy()
    vs = pin.getFrameVelocity(model, data, fs, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
    return Terms(
        Mm,
        h,
        Jc,
        dc,
        com,
        vcom,
        acom0,
        Jcom,
        data.oMf[fc].copy(),
        data.oMf[fs].copy(),
        vs.copy(),
        np.array(v, dtype=float),
    )


def selection(bm: BipedModel) -> np.ndarray:
    """Actuation matrix Sᵀ (nv, n): torques act on the n actuated joints, not on the base."""
    n = bm.n_joints
    st = np.zeros((bm.nv, n))
    st[6:, :] = np.eye(n)
    return st


def constraint_error(terms: Terms, oMc_ref) -> np.ndarray:
    """Pose error (6,) of the stance sole w.r.t. its ground placement, LOCAL (m, rad)."""
    return pin.log6(oMc_ref.actInv(terms.oMc)).vector


def forward_dynamics(
    terms: Terms,
    u: np.ndarray,
    oMc_ref=None,
    omega: float = BAUMGARTE_OMEGA,
) -> tuple[np.ndarray, np.ndarray]:
    """Constrained forward dynamics: joint torques ``u`` (n,) N·m → (q̈ (nv,), λ (6,)).

    ``λ`` is the ground wrench on the stance sole in its frame (force N, then moment N·m).
    With ``oMc_ref`` (the sole's ground placement) the drift is Baumgarte-stabilised.
    """
    nv = terms.M.shape[0]
    kkt = np.zeros((nv + 6, nv + 6))
    kkt[:nv, :nv] = terms.M
    kkt[:nv, nv:] = -terms.Jc.T
    kkt[nv:, :nv] = terms.Jc
    rhs = np.empty(nv + 6)
    rhs[:nv] = -terms.h
    rhs[6:nv] += u
    gamma = -terms.dc
    if oMc_ref is not None:
        gamma = (
            gamma - 2.0 * omega * (terms.Jc @ terms.v) - omega**2 * constraint_error(terms, oMc_ref)
        )
    rhs[nv:] = gamma
    sol = np.linalg.solve(kkt, rhs)
    return sol[:nv], sol[nv:]


def impact_map(
    bm: BipedModel, data, q: np.ndarray, v_minus: np.ndarray, frame: int, *, point: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Plastic impact of a sole: pre-impact velocity (nv,) → (post-impact velocity, impulse).

    Solves ``[M −Jᵀ; J 0] [q̇⁺; Λ] = [M q̇⁻; 0]`` with ``J`` the frame's LOCAL Jacobian:
    the full 6-D Jacobian for a flat foot (default) or its 3 linear rows for a point
    contact (``point=True``). The impulse Λ is in the frame (N·s, then N·m·s).
    """
    model = bm.model
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, frame, LOCAL)
    if point:
        J = J[:3]
    Mm = pin.crba(model, data, q)
    Mm = np.triu(Mm) + np.triu(Mm, 1).T
    nv, nc = model.nv, J.shape[0]
    kkt = np.zeros((nv + nc, nv + nc))
    kkt[:nv, :nv] = Mm
    kkt[:nv, nv:] = -J.T
    kkt[nv:, :nv] = J
    rhs = np.concatenate([Mm @ v_minus, np.zeros(nc)])
    sol = np.linalg.solve(kkt, rhs)
    return sol[:nv], sol[nv:]


def kinetic_energy(bm: BipedModel, data, q: np.ndarray, v: np.ndarray) -> float:
    """Kinetic energy ½ q̇ᵀ M q̇, J."""
    return float(pin.computeKineticEnergy(bm.model, data, q, v))


def angular_momentum_about(bm: BipedModel, data, q, v, point: np.ndarray) -> np.ndarray:
    """Angular momentum (3,) about a world point, kg·m²/s: L_G + (c − p) × m v_c."""
    pin.computeCentroidalMomentum(bm.model, data, q, v)
    hg = data.hg
    c = data.com[0]
    return hg.angular + np.cross(c - point, hg.linear)
