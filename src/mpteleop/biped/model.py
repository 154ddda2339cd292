"""The multi-body model of the walker: the Unitree G1 legs on a floating base (pinocchio).

The masses, inertias, lengths and joint limits are those of the Unitree G1 humanoid
(``g1_29dof_rev_1_0.urdf`` of the PyPI package ``example-robot-data``; 33.3 kg, leg length
0.79 m from hip to sole). Both arms (7 joints each) are locked at their neutral angles
with :func:`pinocchio.buildReducedModel`. Two model sizes (``sizes.JOINT_COUNTS``): 12
actuated joints (the legs; the waist's 3 joints locked too) or 15 (the legs and the
waist: yaw, roll, pitch; the paper's 6-DoF base and 15 actuated joints, the default), on a
floating base (R³ × SO(3)). Each foot gets a *sole* frame on the ground plane of
its contact points (0.035 m below the ankle roll axis) and a flat rectangular support
``x ∈ [−0.05, 0.12] m, y ∈ [−0.025, 0.025] m`` in that frame (the URDF's four contact spheres).

Joint coordinates are also used in *stance/swing order* ("mirrored"): the six stance-leg
joints then the six swing-leg joints, each ``(hip pitch, hip roll, hip yaw, knee, ankle
pitch, ankle roll)``, with roll and yaw angles negated when the right leg is the stance leg,
so that a right-stance step is described exactly like a left-stance step. With the
waist, its three joints ``(yaw, roll, pitch)`` follow, yaw and roll negated likewise.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from functools import cache

import numpy as np

try:
    import pinocchio as pin
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("the humanoid needs pinocchio: pip install 'mpteleop[humanoid]'") from exc

from mpteleop.biped.sizes import DEFAULT_JOINTS, check_joints

LEG_JOINTS = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
SIDES = ("left", "right")
#: Sign of each leg joint under the left/right mirror (roll and yaw flip).
MIRROR_SIGN = np.array([1.0, -1.0, -1.0, 1.0, 1.0, -1.0])
WAIST_JOINTS = ("waist_yaw", "waist_roll", "waist_pitch")
#: Sign of each waist joint under the mirror (yaw and roll flip).
WAIST_MIRROR_SIGN = np.array([-1.0, -1.0, 1.0])
SOLE_OFFSET = 0.035  # m, ankle roll axis to the plane of the contact spheres' bottoms
FOOT_X = (-0.05, 0.12)  # m, support rectangle in the sole frame
FOOT_Y = (-0.025, 0.025)
URDF_NAME = "g1_29dof_rev_1_0.urdf"


def find_g1_urdf() -> str:
    """Path of the G1 URDF installed by ``example-robot-data``; FileNotFoundError if absent."""
    rel = os.path.join(
        "cmeel.prefix", "share", "example-robot-data", "robots", "g1_description", "urdf"
    )
    for root in sys.path:
        path = os.path.join(root, rel, URDF_NAME)
        if os.path.isfile(path):
            return path
    raise FileNotFoundError(
        f"{URDF_NAME} not found; install the humanoid extra: pip install 'mpteleop[humanoid]'"
    )


@dataclass(frozen=True)
class BipedModel:
    """The reduced pinocchio model and the index bookkeeping of the walker.

    Attributes
    ----------
    model : pinocchio.Model
        nq = 7 + n (base position, base quaternion xyzw, n joints), nv = 6 + n, for
        ``n = n_joints`` (12 or 15).
    sole : dict
        Frame id of each side's sole frame.
    joint_q : dict
        Side → indices (6,) of that leg's joints in ``q`` (order of :data:`LEG_JOINTS`).
    joint_v : dict
        Side → indices (6,) in the velocity vector.
    lower, upper : ndarray of shape (n,)
        Joint limits, rad, in pinocchio order of the n actuated joints.
    effort : ndarray of shape (n,)
        Torque limits, N·m.
    mass : float
        Total mass, kg.
    waist_q, waist_v : ndarray of shape (3,) or (0,)
        Indices of the waist joints (order of :data:`WAIST_JOINTS`) in ``q`` and in the
        velocity vector; empty when the waist is locked.
    """

    model: object
    sole: dict
    joint_q: dict
    joint_v: dict
    lower: np.ndarray
    upper: np.ndarray
    effort: np.ndarray
    mass: float
    waist_q: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    waist_v: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @property
    def nq(self) -> int:
        """Configuration size (7 + n_joints)."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Velocity size (6 + n_joints)."""
        return self.model.nv

    @property
    def n_joints(self) -> int:
        """Actuated joints (12: legs; 15: legs and waist)."""
        return self.model.nv - 6

    def data(self):
        """A fresh pinocchio Data for this model (one per simulator; not thread-safe)."""
        return self.model.createData()

    # -- stance/swing ("mirrored") joint coordinates ------------------------------------
    def mirrored(self, vec_q_or_v: np.ndarray, stance: str, *, velocity: bool) -> np.ndarray:
        """Joints of a configuration (nq,) or velocity (nv,) in stance/swing order (n,)."""
        idx = self.joint_v if velocity else self.joint_q
        st, sw = stance, other(stance)
        right = stance == "right"
        sign = MIRROR_SIGN if right else np.ones(6)
        parts = [vec_q_or_v[idx[st]] * sign, vec_q_or_v[idx[sw]] * sign]
        if len(self.waist_q):
            waist = self.waist_v if velocity else self.waist_q
            parts.append(vec_q_or_v[waist] * (WAIST_MIRROR_SIGN if right else 1.0))
        return np.concatenate(parts)

    def unmirror_into(self, out: np.ndarray, m: np.ndarray, stance: str, *, velocity: bool):
        """Write stance/swing-ordered joints ``m`` (n,) into ``out`` (nq or nv) in place."""
        idx = self.joint_v if velocity else self.joint_q
        right = stance == "right"
        sign = MIRROR_SIGN if right else np.ones(6)
        out[idx[stance]] = m[:6] * sign
        out[idx[other(stance)]] = m[6:12] * sign
        if len(self.waist_q):
            waist = self.waist_v if velocity else self.waist_q
            out[waist] = m[12:15] * (WAIST_MIRROR_SIGN if right else 1.0)
        return out

    def mirror_matrix(self, stance: str) -> np.ndarray:
        """Matrix (n, nv) mapping a velocity (or acceleration) to stance/swing joint order."""
        mat = np.zeros((self.n_joints, self.nv))
        right = stance == "right"
        sign = MIRROR_SIGN if right else np.ones(6)
        for k in range(6):
            mat[k, self.joint_v[stance][k]] = sign[k]
            mat[6 + k, self.joint_v[other(stance)][k]] = sign[k]
        waist_sign = WAIST_MIRROR_SIGN if right else np.ones(3)
        for k, col in enumerate(self.waist_v):
            mat[12 + k, col] = waist_sign[k]
        return mat


def other(side: str) -> str:
    """The other leg."""
    if side not in SIDES:
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return "right" if side == "left" else "left"


def load_g1(joints: int = DEFAULT_JOINTS) -> BipedModel:
    """The reduced G1 model with sole frames, built once per process and size.

    ``joints``: 12 (the legs; waist and arms locked) or 15 (the legs and the waist; arms
    locked); see :data:`~mpteleop.biped.sizes.JOINT_COUNTS`. ``load_g1()`` is the default model
    (:data:`DEFAULT_JOINTS`), the same object as ``load_g1(15)``.
    """
    return _build_g1(check_joints(joints))


@cache
def _build_g1(joints: int) -> BipedModel:
    full = pin.buildModelFromUrdf(find_g1_urdf(), pin.JointModelFreeFlyer())
    keep = {f"{s}_{j}_joint" for s in SIDES for j in LEG_JOINTS}
    if joints == 15:
        keep |= {f"{j}_joint" for j in WAIST_JOINTS}
    lock = [i for i, n in enumerate(full.names) if i > 1 and n not in keep]
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    sole = {}
    for s in SIDES:
        parent_frame = model.getFrameId(f"{s}_ankle_roll_link")
        f = model.frames[parent_frame]
        placement = f.placement * pin.SE3(np.eye(3), np.array([0.0, 0.0, -SOLE_OFFSET]))
        sole[s] = model.addFrame(
            pin.Frame(f"{s}_sole", f.parentJoint, parent_frame, placement, pin.FrameType.OP_FRAME)
        )
    joint_q, joint_v = {}, {}
    for s in SIDES:
        jids = [model.getJointId(f"{s}_{j}_joint") for j in LEG_JOINTS]
        joint_q[s] = np.array([model.joints[j].idx_q for j in jids])
        joint_v[s] = np.array([model.joints[j].idx_v for j in jids])
    wids = [model.getJointId(f"{j}_joint") for j in WAIST_JOINTS] if joints == 15 else []
    waist_q = np.array([model.joints[j].idx_q for j in wids], dtype=int)
    waist_v = np.array([model.joints[j].idx_v for j in wids], dtype=int)
    qidx = np.arange(7, model.nq)
    lower = np.asarray(model.lowerPositionLimit)[qidx].copy()
    upper = np.asarray(model.upperPositionLimit)[qidx].copy()
    effort = np.asarray(model.effortLimit)[6:].copy()
    mass = float(pin.computeTotalMass(model))
    return BipedModel(model, sole, joint_q, joint_v, lower, upper, effort, mass, waist_q, waist_v)
