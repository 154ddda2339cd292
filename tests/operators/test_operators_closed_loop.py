"""Closed-loop plausibility: each preset drives an ideal unicycle one lap (docs/operators.md)."""

import numpy as np
import pytest

from mpteleop.diagnostics.plausibility import ideal_unicycle_trial
from mpteleop.operators import OPERATORS
from mpteleop.scenarios import get_scenario


@pytest.mark.parametrize("scenario", ["racetrack", "lemniscate"])
@pytest.mark.parametrize("name", sorted(OPERATORS))
def test_operator_completes_lap_close_to_path(scenario, name):
    sc = get_scenario(scenario)
    op = sc.make_operator(name)
    trial = ideal_unicycle_trial(sc, op, seed=0)
    assert trial.terminated and not trial.truncated
    novice = name.startswith("N")
    # one lap in about the nominal time (the unicycle runs at the scenario speed; a
    # weaving novice flies a longer path: N2 +15 % on the racetrack)
    assert trial.duration == pytest.approx(sc.nominal_duration, rel=0.25 if novice else 0.05)
    # plausibility bounds: a few tens of cm on average, never more than ~1.5 m
    assert trial.mean_distance < 0.3
    assert trial.max_distance < 1.5
    if not novice:  # regression bounds, ~3x the figures measured in docs/operators.md
        assert trial.mean_distance < 0.08
        assert trial.max_distance < 0.3
    # the operator actually steers, within the stick range, with intermittent decisions
    assert np.all(np.abs(trial.stick) <= 1.0)
    assert 0.1 < len(op.decisions_) / trial.duration < 1.0 / op.params.refractory
    # stick readings are held between decisions: not every 10 Hz read changes the value
    assert trial.change_rate < (10.0 if novice else 8.0)
