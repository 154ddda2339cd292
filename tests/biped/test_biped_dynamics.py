"""Model, constrained dynamics and impact map of the walker."""

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
from mpteleop.biped.dynamics import (  # noqa: E402
    angular_momentum_about,
    compute_terms,
    forward_dynamics,
    impact_map,
    kinetic_energy,
)
from mpteleop.biped.model import load_g1  # noqa: E402

#: Every test here runs on both model sizes (tests/biped/conftest.py).
BOTH_MODELS = True


def random_state(bm, rng):
    q = pin.neutral(bm.model)
    q[2] = 0.8
    q[7:] = rng.uniform(-0.3, 0.3, bm.n_joints)
    q[bm.joint_q["left"][3]] = q[bm.joint_q["right"][3]] = 0.5
    return q, rng.normal(0, 0.5, bm.nv)


def test_model_dimensions_and_mass(bm):
    n = bm.n_joints
    assert (bm.nq, bm.nv) == (7 + n, 6 + n)
    assert len(bm.lower) == len(bm.upper) == len(bm.effort) == n
    assert len(bm.waist_q) == len(bm.waist_v) == n - 12
    assert 33.0 < bm.mass < 33.7  # G1 with the upper body locked: whole robot's mass
    assert np.all(bm.lower < bm.upper)
    d = bm.data()
    q = pin.neutral(bm.model)
    pin.framesForwardKinematics(bm.model, d, q)
    left, right = (d.oMf[bm.sole[s]].translation for s in ("left", "right"))
    assert left[1] == pytest.approx(-right[1])  # symmetric
    assert left[2] == pytest.approx(-0.7919, abs=1e-3)  # hip-to-sole height of the G1


def test_mirror_roundtrip(bm):
    rng = np.random.default_rng(0)
    q, v = random_state(bm, rng)
    for stance in ("left", "right"):
        m = bm.mirrored(q, stance, velocity=False)
        out = q.copy()
        out[7:] = 0
        bm.unmirror_into(out, m, stance, velocity=False)
        np.testing.assert_allclose(out, q)
        np.testing.assert_allclose(
            bm.mirror_matrix(stance) @ v, bm.mirrored(v, stance, velocity=True)
        )


def test_the_mirror_is_a_symmetry_of_the_robot(bm):
    """The same stance/swing joints on either stance foot give mirror-image bodies: the
    centre of mass and the swing sole in the stance sole's frame have opposite y (the
    URDF's left and right sides differ by < 1 mm), the same x and z."""
    rng = np.random.default_rng(4)
    qm = bm.mirrored(random_state(bm, rng)[0], "left", velocity=False)
    d = bm.data()
    seen = {}
    for stance in ("left", "right"):
        q = pin.neutral(bm.model)
        bm.unmirror_into(q, qm, stance, velocity=False)
        pin.framesForwardKinematics(bm.model, d, q)
        c_m_s = d.oMf[bm.sole[stance]]
        com = c_m_s.actInv(pin.centerOfMass(bm.model, d, q))
        swing = c_m_s.actInv(d.oMf[bm.sole["right" if stance == "left" else "left"]])
        seen[stance] = (com, swing.translation, pin.rpy.matrixToRpy(swing.rotation))
    (cl, sl, rl), (cr, sr, rr) = seen["left"], seen["right"]
    np.testing.assert_allclose(cl * [1, -1, 1], cr, atol=1e-3)
    np.testing.assert_allclose(sl * [1, -1, 1], sr, atol=1e-3)
    np.testing.assert_allclose(rl * [-1, 1, -1], rr, atol=1e-6)  # roll and yaw flip


def test_joint_counts_other_than_12_or_15_are_refused():
    with pytest.raises(ValueError, match="12, 15"):
        load_g1(13)
    assert load_g1() is load_g1(15)  # one model per size, however it is asked for


def test_constrained_dynamics_keeps_the_foot_and_matches_kkt(bm):
    rng = np.random.default_rng(1)
    d = bm.data()
    q, v = random_state(bm, rng)
    t = compute_terms(bm, d, q, v, "left")
    v = v - np.linalg.pinv(t.Jc) @ (t.Jc @ v)  # consistent with the contact
    t = compute_terms(bm, d, q, v, "left")
    u = rng.normal(0, 20, bm.n_joints)
    qdd, lam = forward_dynamics(t, u)
    np.testing.assert_allclose(t.Jc @ qdd + t.dc, 0, atol=1e-9)
    tau = np.concatenate([np.zeros(6), u])
    np.testing.assert_allclose(t.M @ qdd + t.h, tau + t.Jc.T @ lam, atol=1e-8)
    # pinocchio's unconstrained ABA agrees with the KKT when the wrench is applied as a torque
    np.testing.assert_allclose(
        pin.aba(bm.model, d, q, v, tau + t.Jc.T @ lam), qdd, rtol=1e-7, atol=1e-7
    )


def test_drift_term_is_the_time_derivative_of_the_foot_velocity(bm):
    rng = np.random.default_rng(2)
    d = bm.data()
    q, v = random_state(bm, rng)
    a = rng.normal(0, 1, bm.nv)
    t0 = compute_terms(bm, d, q, v, "left")
    h = 1e-6
    q1 = pin.integrate(bm.model, q, h * v)
    t1 = compute_terms(bm, d, q1, v + h * a, "left")
    fd = (t1.Jc @ (v + h * a) - t0.Jc @ v) / h
    np.testing.assert_allclose(t0.Jc @ a + t0.dc, fd, atol=1e-4)
    fd_com = (t1.vcom - t0.vcom) / h
    np.testing.assert_allclose(t0.Jcom @ a + t0.acom0, fd_com, atol=1e-4)


@pytest.mark.parametrize("point", [False, True])
def test_impact_map_invariants(bm, point):
    rng = np.random.default_rng(3)
    d = bm.data()
    q, v = random_state(bm, rng)
    frame = bm.sole["right"]
    v_plus, impulse = impact_map(bm, d, q, v, frame, point=point)
    pin.computeJointJacobians(bm.model, d, q)
    pin.updateFramePlacements(bm.model, d)
    jac = pin.getFrameJacobian(bm.model, d, frame, pin.ReferenceFrame.LOCAL)
    rows = jac[:3] if point else jac
    np.testing.assert_allclose(rows @ v_plus, 0, atol=1e-10)  # the foot stops
    assert kinetic_energy(bm, d, q, v_plus) <= kinetic_energy(bm, d, q, v) + 1e-12
    # the momentum change is the impulse only: M Δq̇ = Jᵀ Λ
    mm = pin.crba(bm.model, d, q)
    mm = np.triu(mm) + np.triu(mm, 1).T
    np.testing.assert_allclose(mm @ (v_plus - v), rows.T @ impulse, atol=1e-9)
    # energy lost equals ½ Δq̇ᵀ M Δq̇ (plastic impact)
    loss = kinetic_energy(bm, d, q, v) - kinetic_energy(bm, d, q, v_plus)
    dv = v_plus - v
    assert loss == pytest.approx(0.5 * dv @ mm @ dv, rel=1e-8)
    if point:  # a pure force through the point: angular momentum about it is conserved
        p = d.oMf[frame].translation.copy()
        np.testing.assert_allclose(
            angular_momentum_about(bm, d, q, v_plus, p),
            angular_momentum_about(bm, d, q, v, p),
            atol=1e-9,
        )
