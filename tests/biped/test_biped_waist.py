"""The 15-joint model (legs and waist: the paper's 6-DoF base and 15 actuated joints):
its keyframe design, its outputs and its trajectory-optimisation rows."""

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from mpteleop.biped.design import design_gait, initial_state  # noqa: E402
from mpteleop.biped.dynamics import compute_terms  # noqa: E402
from mpteleop.biped.gait import StepMap, reduced_state  # noqa: E402
from mpteleop.biped.hzd import control, output_joints  # noqa: E402
from mpteleop.biped.model import load_g1  # noqa: E402
from mpteleop.biped.simulate import SimConfig, Walker  # noqa: E402
from mpteleop.biped.trajopt import N_SAMPLES, TrajOptConfig, step_constraints  # noqa: E402


@pytest.fixture(scope="module")
def models():
    try:
        return load_g1(12), load_g1(15)
    except FileNotFoundError:
        pytest.skip("example-robot-data (the humanoid extra) is not installed")


def test_outputs_are_every_joint_but_the_stance_ankle_pitch():
    for n in (12, 15):
        out = output_joints(n)
        assert len(out) == n - 1 and 4 not in out and set(out) | {4} == set(range(n))
        with pytest.raises(ValueError):
            out[0] = 1  # shared, read-only
    with pytest.raises(ValueError, match="12 or 15"):
        output_joints(13)


def test_the_waist_design_is_the_leg_design_with_an_upright_torso(models):
    """The keyframes hold the waist at zero, so the 15-joint design's leg outputs and
    steering sensitivities are the 12-joint model's (which locks the waist there) and its
    waist outputs are zero."""
    small, waist = models
    a, b = design_gait(small), design_gait(waist)
    assert (a.alpha.shape, b.alpha.shape) == ((11, 7), (14, 7))
    assert (a.n_joints, b.n_joints) == (12, 15)
    np.testing.assert_allclose(b.alpha[:11], a.alpha, atol=1e-9)
    np.testing.assert_allclose(b.alpha[11:], 0.0, atol=1e-9)
    np.testing.assert_allclose(b.dalpha[:11], a.dalpha, atol=1e-7)
    np.testing.assert_allclose(b.dalpha[11:], 0.0, atol=1e-7)
    np.testing.assert_allclose(b.alpha_v, a.alpha_v, atol=1e-9)


def test_a_gait_of_the_other_model_is_refused(models):
    small, waist = models
    q, v = initial_state(waist)
    terms = compute_terms(waist, waist.data(), q, v, "left")
    with pytest.raises(ValueError, match="11 outputs, the model has 14"):
        control(
            waist,
            terms,
            q,
            "left",
            design_gait(small),
            Walker(waist).config.gains,
            waist.mirror_matrix("left"),
        )
    with pytest.raises(ValueError, match="shape \\(30,\\)"):
        StepMap(Walker(waist), design_gait(waist))(np.zeros(24))


def test_the_waist_walks_and_is_held_by_its_outputs(models):
    """Three steps of the designed gait on the 15-joint model: the waist starts each step
    with the impact's rates and its outputs bring it back (|waist| < 0.02 rad); the
    trajectory optimisation's rows have one torque row per joint and are finite."""
    _, waist = models
    gait = design_gait(waist)
    q, v = initial_state(waist)
    walker = Walker(waist, SimConfig(check_falls=False, record_every=1))
    step = StepMap(walker, gait)
    xi = reduced_state(waist, q, v, "left")
    for _ in range(3):
        out = step(xi)
        assert out.result.status == "ok"
        xi = out.xi
    path = out.result.q_path
    assert np.max(np.abs(path[:, waist.waist_q])) < 0.02
    cfg = TrajOptConfig()
    target = (0.153, -0.1605, 0.5, 0.0)
    cost, rows = step_constraints(waist, out.result, out.offset, out.dyaw, cfg, target)
    n_rows_12 = 5 * N_SAMPLES + 1 + 12 + 3 + 5
    assert len(rows) == n_rows_12 + 3 and np.all(np.isfinite(rows)) and cost > 0
    torque_rows = rows[5 * N_SAMPLES + 1 : 5 * N_SAMPLES + 1 + 15]
    np.testing.assert_allclose(
        torque_rows,
        cfg.torque_fraction - np.max(np.abs(out.result.torque_path), axis=0) / waist.effort,
    )
