"""One trial: seeds shared across conditions, determinism, replay, and the fast loop."""

import numpy as np
import pytest

from mpteleop.study import StudyConfig, TrialSpec, plan_trials, run_trial, trial_seed
from mpteleop.study.runner import outcomes_equal


def test_plan_seeds_shared_across_conditions_and_order_randomised():
    cfg = StudyConfig()
    plan = plan_trials(cfg)
    assert len(plan) == 90 and len({s.trial_id for s in plan}) == 90
    seeds = {}
    for s in plan:
        seeds.setdefault((s.scenario, s.operator, s.trial), set()).add(s.seed)
    assert all(len(v) == 1 for v in seeds.values())
    assert len({next(iter(v)) for v in seeds.values()}) == 30  # distinct per trial number
    again = plan_trials(cfg)
    assert [s.trial_id for s in again] == [s.trial_id for s in plan]
    other = plan_trials(cfg.replace(seed=1))
    assert [s.trial_id for s in other] != [s.trial_id for s in plan]
    nested = [
        s.trial_id
        for s in sorted(plan, key=lambda s: (s.scenario, s.operator, s.condition, s.trial))
    ]
    assert [s.trial_id for s in plan] != nested
    s0 = plan[0]
    for cond in ("none", "lowpass", "adaptive"):
        twin = TrialSpec(s0.scenario, s0.operator, cond, s0.trial, s0.seed)
        assert twin.child_seeds() == s0.child_seeds()


def test_same_operator_noise_in_every_condition():
    """A noise-only operator gives the identical stick sequence in all three conditions."""
    sticks = []
    for cond in ("none", "lowpass", "adaptive"):
        spec = TrialSpec(
            "lemniscate",
            "_study_hooks:noise_operator",
            cond,
            0,
            trial_seed(0, "lemniscate", "_study_hooks:noise_operator", 0),
            vehicle="kinematic",
            max_duration=3.0,
        )
        sticks.append(run_trial(spec).result.stick)
    assert sticks[0].shape[0] >= 30
    for s in sticks[1:]:
        np.testing.assert_array_equal(s, sticks[0])


def test_preset_operator_identical_until_the_conditions_diverge():
    out = {
        c: run_trial(
            TrialSpec(
                "racetrack",
                "C",
                c,
                1,
                trial_seed(0, "racetrack", "C", 1),
                vehicle="kinematic",
                max_duration=2.0,
            )
        )
        for c in ("none", "adaptive")
    }
    # first reading at t = 0 sees the same state and the same noise
    assert out["none"].result.stick[0, 0] == out["adaptive"].result.stick[0, 0]


@pytest.mark.parametrize("condition", ["adaptive", "lowpass"])
def test_trial_is_a_pure_function_of_its_spec(condition):
    spec = TrialSpec("lemniscate", "B", condition, 0, 12345, max_duration=6.0)
    a, b = run_trial(spec), run_trial(spec)
    assert outcomes_equal(a, b)
    assert a.metrics["seed"] == 12345 and a.metrics["condition"] == condition
    c = run_trial(TrialSpec("lemniscate", "B", condition, 0, 12346, max_duration=6.0))
    assert not outcomes_equal(a, c)


def test_fast_loop_matches_the_reference_closed_loop():
    """Per-tick Trajectory.sample == run_closed_loop's flat_output per controller step."""
    from mpteleop.assist import DirectPolicy
    from mpteleop.primitives import MotionState
    from mpteleop.scenarios import get_scenario
    from mpteleop.simulate import run_closed_loop
    from mpteleop.study.trial import build_library
    from mpteleop.teleop import TeleopLoop
    from mpteleop.vehicles import QuadrotorVehicle

    spec = TrialSpec("lemniscate", "B", "none", 0, 99, max_duration=4.0)
    fast = run_trial(spec)
    sc = get_scenario("lemniscate")
    lib = build_library(sc)
    seeds = spec.child_seeds()
    op = sc.make_operator("B")
    op.reset(seed=seeds["operator"])
    loop = TeleopLoop(lib, DirectPolicy())
    start = MotionState.at_rest(sc.start_position, sc.start_yaw)
    log = run_closed_loop(
        loop, QuadrotorVehicle(seed=seeds["vehicle"]), op.act, start, 4.0, seed=seeds["policy"]
    )
    n = fast.result.n_samples - 1
    # the fast loop records the position the operator observed at each tick (t = k/10 s)
    np.testing.assert_allclose(fast.result.position[1:], log.position[9::10][:n], atol=1e-9)
    np.testing.assert_array_equal(fast.result.stick[:, 0], log.loop["stick"][: n + 1, 0])
