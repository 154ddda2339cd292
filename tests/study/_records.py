"""Digests of study trials, to check that a refactor reproduces them bit for bit.

``python tests/study/_records.py`` rewrites ``tests/study/data/trial_records.json`` from the
code as it is (run it only when a change of results is intended, and say why in the commit).
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data" / "trial_records.json"

#: (spec fields) of the recorded trials: every platform and every condition at least once.
CASES = [
    dict(scenario="racetrack", operator="A", condition="adaptive", trial=0, seed=11),
    dict(scenario="racetrack", operator="N1", condition="oracle", trial=1, seed=12),
    dict(scenario="lemniscate", operator="B", condition="adaptive-paper", trial=0, seed=13),
    dict(
        scenario="lemniscate",
        operator="C",
        condition="lowpass",
        trial=2,
        seed=14,
        lowpass_rate="input",
    ),
    dict(
        scenario="racetrack", operator="N2", condition="none", trial=0, seed=15, vehicle="kinematic"
    ),
    dict(scenario="circle", operator="B", condition="adaptive", trial=0, seed=16, vehicle="biped"),
    dict(scenario="sinusoid", operator="N3", condition="oracle", trial=0, seed=17, vehicle="biped"),
]
DURATION = 12.0


def digest(x) -> str:
    x = np.ascontiguousarray(np.asarray(x, dtype=float))
    return hashlib.sha256(x.tobytes()).hexdigest() + f":{x.shape}"


def summary(outcome) -> dict:
    """Status, duration, digests of every array and signal, and the metrics (no wall times)."""
    r = outcome.result
    metrics = json.loads(json.dumps(outcome.metrics, default=lambda v: v.item()))
    for key in ("wall_time_s", "sim_per_wall"):
        metrics.pop(key, None)
    return {
        "status": r.status.value,
        "duration": r.duration,
        "arrays": {
            k: digest(getattr(r, k))
            for k in ("time", "stick", "action", "position", "event_times", "subsample_size")
        },
        "signals": {k: digest(v) for k, v in sorted(r.signals.items())},
        "metrics": {
            k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in metrics.items()
        },
    }


def run_case(case: dict, spec_factory, run_trial) -> dict:
    return summary(run_trial(spec_factory(case)))


if __name__ == "__main__":
    from mpteleop.study.trial import TrialSpec, run_trial

    out = []
    for case in CASES:
        spec = TrialSpec(**case, max_duration=DURATION)
        out.append({"case": case, **summary(run_trial(spec))})
        print(spec.trial_id, out[-1]["status"], out[-1]["duration"])
    DATA.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
