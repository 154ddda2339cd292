"""Trials record the operator's intent and report the intent errors; new conditions run."""

import math

import numpy as np
import pytest

from mpteleop.study.trial import (
    IntentRecordingOperator,
    TrialSpec,
    intent_errors,
    run_trial,
    trial_seed,
)


@pytest.mark.parametrize("condition", ["none", "oracle", "adaptive-paper"])
def test_trial_records_intent_and_errors(condition):
    spec = TrialSpec(
        "lemniscate",
        "N3",
        condition,
        0,
        trial_seed(0, "lemniscate", "N3", 0),
        platform="kinematic",
        max_duration=8.0,
    )
    out = run_trial(spec)
    intent = out.result.signals["intent"]
    assert intent.shape == out.result.time.shape and np.all(np.isfinite(intent))
    m = out.metrics
    assert m["intent_error_executed_steps"] >= 0 and m["intent_error_raw_steps"] >= 0
    if condition == "oracle":  # the executed action is never more than 2 steps off
        assert m["intent_error_executed_steps"] <= 2.0 + 1e-9 + 0.5


def test_common_intent_across_conditions_and_error_definition():
    seed = trial_seed(0, "lemniscate", "B", 1)
    a, b = (
        run_trial(TrialSpec("lemniscate", "B", c, 1, seed, platform="kinematic", max_duration=5.0))
        for c in ("none", "lowpass")
    )
    # the operator reads the same states until the conditions diverge: same first intent
    assert a.result.signals["intent"][0] == b.result.signals["intent"][0]
    r = a.result
    step = 0.02
    e = intent_errors(r, step, 3.0)
    ok = r.time >= r.event_times[0]
    expect = np.sqrt(np.mean((r.action[ok, 0] / 3.0 - r.signals["intent"][ok]) ** 2)) / step
    assert e["intent_error_executed_steps"] == pytest.approx(expect)


def test_recording_wrapper_without_intent():
    class Plain:
        def reset(self, *, seed=None):
            pass

        def act(self, t, state):
            return np.zeros(1)

    w = IntentRecordingOperator(Plain())
    w.reset(seed=0)
    w.act(0.0, None)
    assert w.current() is None and math.isnan(w.intents[0][0])


@pytest.mark.parametrize(
    ("adaptive_error", "says"),
    [
        (2.0, "further from the operators' intent"),
        (0.5, "closer to the operators' intent"),
        (1.0, "towards the previously executed primitive."),  # no clear difference
    ],
)
def test_findings_say_lag_only_when_the_intent_error_rose(adaptive_error, says):
    """'The available set lagged' is claimed only when the executed action was further
    from the intent than with `none`; the share moved towards the previous action alone
    does not show it."""
    from mpteleop.study.report import _findings

    rows = []
    for trial in range(4):
        for cond, err in (
            ("none", 1.0 + 0.01 * trial),
            ("adaptive", adaptive_error + 0.01 * (-1) ** trial),
        ):
            rows.append(
                {
                    "operator": "B",
                    "trial": trial,
                    "condition": cond,
                    "status": "completed",
                    "steering_entropy": 0.4 + 0.01 * trial + (0.05 if cond == "adaptive" else 0),
                    "input_rate_hz": 2.0,
                    "path_distance_mean_m": 0.03,
                    "intent_error_executed_steps": err + 0.02 * trial,
                    "assist_altered_fraction": 0.4 if cond == "adaptive" else 0.0,
                    "assist_offset_mean_steps": 1.2,
                    "assist_holdback_fraction": 0.9,
                    "belief_std_mean_steps": 10.0,
                    "subsample_fraction_mean": 0.2,
                    "first_input_altered": False,
                }
            )
    text = "\n".join(_findings("racetrack", rows, {}, 0.06, ["none", "adaptive"]))
    assert says in text
    if adaptive_error == 1.0:
        assert "intent" not in text.split("towards the previously executed primitive")[1][:3]
    assert ("lagged the commanded one" in text) == (adaptive_error > 1.5)
    assert ("the available set lagged" in text) == (adaptive_error > 1.5)
