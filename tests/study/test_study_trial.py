"""One trial: seeds shared across conditions, determinism, replay, and the fast loop."""

import numpy as np
import pytest

from mpteleop.study import StudyConfig, TrialSpec, plan_trials, run_trial, trial_seed
from mpteleop.study.runner import outcomes_equal


def test_plan_seeds_shared_across_conditions_and_order_randomised():
    cfg = StudyConfig()
    plan = plan_trials(cfg)
    assert len(plan) == 300 and len({s.trial_id for s in plan}) == 300
    seeds = {}
    for s in plan:
        seeds.setdefault((s.scenario, s.operator, s.trial), set()).add(s.seed)
    assert all(len(v) == 1 for v in seeds.values())
    assert len({next(iter(v)) for v in seeds.values()}) == 60  # distinct per trial number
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
            platform="kinematic",
            max_duration=3.0,
        )
        sticks.append(run_trial(spec).result.stick)
    assert sticks[0].shape[0] >= 30
    for s in sticks[1:]:
        np.testing.assert_array_equal(s, sticks[0])


def test_preset_operator_identical_until_the_conditions_diverge():
    """Same seed, two conditions: every signal is equal tick by tick until the executed
    action first differs, and the operator's observations differ only after that."""
    out = {
        c: run_trial(
            TrialSpec(
                "racetrack",
                "C",
                c,
                1,
                trial_seed(0, "racetrack", "C", 1),
                platform="kinematic",
                max_duration=30.0,
            )
        ).result
        for c in ("none", "adaptive")
    }
    a, b = out["none"], out["adaptive"]
    n = min(a.n_samples, b.n_samples)
    differ = np.flatnonzero(a.action[:n, 0] != b.action[:n, 0])
    assert differ.size > 0, "the adaptive condition never executed anything else"
    k = int(differ[0])
    assert k >= 1  # the first input is never overridden (whole library before evidence)
    # up to and including tick k the operator saw the same states and read the same stick
    np.testing.assert_array_equal(a.position[: k + 1], b.position[: k + 1])
    np.testing.assert_array_equal(a.stick[: k + 1], b.stick[: k + 1])
    np.testing.assert_array_equal(a.action[:k], b.action[:k])
    # the executed difference shows up in the vehicle state one tick later
    assert np.any(a.position[k + 1 : n] != b.position[k + 1 : n])


@pytest.mark.parametrize("condition", ["adaptive", "lowpass"])
def test_trial_is_a_pure_function_of_its_spec(condition):
    spec = TrialSpec("lemniscate", "B", condition, 0, 12345, max_duration=6.0)
    a, b = run_trial(spec), run_trial(spec)
    assert outcomes_equal(a, b)
    assert a.metrics["seed"] == 12345 and a.metrics["condition"] == condition
    c = run_trial(TrialSpec("lemniscate", "B", condition, 0, 12346, max_duration=6.0))
    assert not outcomes_equal(a, c)
