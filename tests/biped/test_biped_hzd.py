"""HZD controller, hybrid steps, leg swap and the straight periodic orbit."""

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from mpteleop.biped.bezier import bezier, fit_bezier  # noqa: E402
from mpteleop.biped.design import GaitDesign  # noqa: E402
from mpteleop.biped.dynamics import compute_terms, forward_dynamics  # noqa: E402
from mpteleop.biped.gait import StepMap, reduced_state  # noqa: E402
from mpteleop.biped.hzd import control  # noqa: E402
from mpteleop.biped.simulate import SimConfig, Walker, state_on_foot  # noqa: E402

#: Every test here runs on both model sizes (tests/biped/conftest.py).
BOTH_MODELS = True


def test_bezier_derivatives_and_fit():
    rng = np.random.default_rng(0)
    alpha = rng.normal(size=(3, 6))
    s, h = 0.37, 1e-6
    _, d1, d2 = bezier(alpha, s)
    vp, d1p, _ = bezier(alpha, s + h)
    vm, d1m, _ = bezier(alpha, s - h)
    np.testing.assert_allclose(d1, (vp - vm) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(d2, (d1p - d1m) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(bezier(alpha, 0.0)[0], alpha[:, 0])
    np.testing.assert_allclose(bezier(alpha, 1.0)[0], alpha[:, -1])
    ss = np.linspace(0, 1, 30)
    samples = np.stack([bezier(alpha, x)[0] for x in ss])
    np.testing.assert_allclose(fit_bezier(ss, samples, 5), alpha, atol=1e-9)  # exact family


def test_io_linearisation_is_exact_on_the_constrained_model(bm, gait, orbit_state):
    """The plant's acceleration under the controller's torque is the designed one, so the
    outputs obey ÿ = −Kp y − Kd ẏ."""
    d = bm.data()
    xi = orbit_state.copy()
    n = bm.n_joints
    xi[n:] += np.random.default_rng(1).normal(0, 0.2, n)  # off the surface
    q, v = state_on_foot(bm, d, xi[:n], xi[n:], "left")
    walker = Walker(bm)
    t = compute_terms(bm, d, q, v, "left")
    ctl = control(bm, t, q, "left", gait, walker.config.gains, bm.mirror_matrix("left"))
    qdd, wrench = forward_dynamics(t, ctl.u)
    np.testing.assert_allclose(qdd, ctl.qdd, atol=1e-7)
    np.testing.assert_allclose(wrench, ctl.wrench, atol=1e-6)


def test_outputs_converge_to_the_zero_dynamics_surface(bm, gait, orbit_state):
    """Started off the surface with the nominal (not re-anchored) constraints, every output
    follows the closed form of ÿ = −ω² y − 2ω ẏ: y(t) = (y₀ + (ẏ₀ + ω y₀) t) e^{−ωt}."""
    d = bm.data()
    xi = orbit_state.copy()
    rng = np.random.default_rng(2)
    n = bm.n_joints
    xi[[1, 2, 6, 8, 9]] += rng.uniform(-0.03, 0.03, 5)  # hip roll/yaw, swing leg joints
    xi[12:n] += rng.uniform(-0.03, 0.03, n - 12)  # the waist (if any)
    xi[n:] += rng.normal(0, 0.05, n)
    q, v = state_on_foot(bm, d, xi[:n], xi[n:], "left")
    walker = Walker(bm, SimConfig(check_falls=False, anchor=False, record_every=1))
    t0 = compute_terms(bm, d, q, v, "left")
    c0 = control(bm, t0, q, "left", gait, walker.config.gains, bm.mirror_matrix("left"))
    res = walker.step(q, v, "left", gait)
    assert res.saturated == 0
    w = walker.config.gains.omega
    t = res.t[: len(res.y_norm) - 1]
    pred = np.abs(
        (c0.y[None, :] + (c0.dy[None, :] + w * c0.y[None, :]) * t[:, None])
        * np.exp(-w * t)[:, None]
    ).max(axis=1)
    assert pred[0] > 0.01  # really off the surface
    np.testing.assert_allclose(res.y_norm[:-1], pred, atol=1e-6)
    assert res.y_norm[-2] < 0.01 * pred[0]  # on the surface by the end of the step


def test_step_impact_and_leg_swap(bm, gait, orbit_state):
    d = bm.data()
    n = bm.n_joints
    q, v = state_on_foot(bm, d, orbit_state[:n], orbit_state[n:], "left")
    res = Walker(bm).step(q, v, "left", gait)
    assert res.status == "ok", res.reason
    assert res.energy_after < res.energy_before  # plastic impact dissipates
    assert res.impulse[2] > 0  # the ground pushes up
    pin.computeJointJacobians(bm.model, d, res.q)
    pin.updateFramePlacements(bm.model, d)
    jr = pin.getFrameJacobian(bm.model, d, bm.sole["right"], pin.ReferenceFrame.LOCAL)
    np.testing.assert_allclose(jr @ res.v, 0, atol=1e-9)  # the new stance foot is at rest
    pin.forwardKinematics(bm.model, d, res.q, res.v)
    pin.updateFramePlacements(bm.model, d)
    vl = pin.getFrameVelocity(bm.model, d, bm.sole["left"], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    # the old stance foot leaves the ground flat and nearly at rest: the impact leaves it
    # a vertical speed of about +1 mm/s (12 joints) or −1 mm/s (15), not a push into the
    # ground; the controller then lifts it (the next steps do not scuff: the fixed point)
    assert vl.linear[2] > -5e-3
    res_next = Walker(bm).step(res.q, res.v, "right", gait)
    assert res_next.status == "ok", res_next.reason
    assert abs(d.oMf[bm.sole["right"]].translation[2]) < 1e-6  # strike on the ground
    assert res.min_cop_margin > 0 and res.min_normal > 0.5 * bm.mass * 9.81


def test_straight_gait_is_a_fixed_point_of_the_simulated_map(bm, gait, orbit_state):
    step = StepMap(Walker(bm), gait)
    out = step(orbit_state)
    np.testing.assert_allclose(out.xi, orbit_state, atol=1e-7)
    design = GaitDesign()
    assert abs(out.dyaw) < 1e-7
    np.testing.assert_allclose(out.offset, [design.step_length, -design.step_width], atol=2e-3)


def test_right_stance_step_is_the_mirror_of_the_left(bm, gait, orbit_state):
    d = bm.data()
    walker = Walker(bm)
    out = {}
    n = bm.n_joints
    for stance in ("left", "right"):
        q, v = state_on_foot(bm, d, orbit_state[:n], orbit_state[n:], stance)
        res = walker.step(q, v, stance, gait, 0.03)
        nxt = "right" if stance == "left" else "left"
        out[stance] = (reduced_state(bm, res.q, res.v, nxt), res.next_stance_pose, res.duration)
    # the G1's legs are mirror images up to small differences of the URDF's inertias:
    # angles agree to 1e-5 rad, rates to 1e-3 rad/s, placements to 1e-5 m
    np.testing.assert_allclose(out["left"][0][:n], out["right"][0][:n], atol=1e-5)
    np.testing.assert_allclose(out["left"][0][n:], out["right"][0][n:], atol=1e-3)
    pl, pr = out["left"][1].translation, out["right"][1].translation
    np.testing.assert_allclose([pl[0], pl[1]], [pr[0], -pr[1]], atol=1e-5)
    assert abs(out["left"][2] - out["right"][2]) < 1e-4
