"""Recorded study trials, to check that a change of the code reproduces them bit for bit.

``python tests/study/_records.py`` rewrites ``tests/study/data/trial_records.{json,npz}``
from the code as it is: run it only when a change of results is intended, and say why in
the commit. The records hold every per-tick array and signal (npz), the status, duration
and metric row (json), and the numerical stack they were made on (:func:`fingerprint`).
On the same stack a trial must reproduce them exactly; on another (other NumPy, SciPy or
numba versions, or a CPU whose SIMD kernels sum in another order) floats may differ in
their last bits, so they are compared to 1e-9 relative instead, and everything discrete
(status, input events, selected indices) still exactly.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1]))  # tests/
from _numerical_stack import numerical_stack  # noqa: E402

DATA = Path(__file__).parent / "data"
JSON, NPZ = DATA / "trial_records.json", DATA / "trial_records.npz"

#: Spec fields of the recorded trials: every platform and every condition at least once.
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
        scenario="racetrack",
        operator="N2",
        condition="none",
        trial=0,
        seed=15,
        platform="kinematic",
    ),
    dict(
        scenario="lemniscate",
        operator="B",
        condition="adaptive",
        trial=1,
        seed=18,
        platform="kinematic",
        max_duration=None,
    ),
    dict(
        scenario="circle", operator="B", condition="adaptive", trial=0, seed=16, platform="humanoid"
    ),
    dict(
        scenario="sinusoid",
        operator="N3",
        condition="oracle",
        trial=0,
        seed=17,
        platform="humanoid",
    ),
]
#: Time limit of the cases that do not set one, s.
DURATION = 12.0
#: Arrays of a TrialResult that are recorded.
ARRAYS = ("time", "stick", "action", "position", "event_times", "subsample_size")


def spec_of(case: dict):
    from mpteleop.study.trial import TrialSpec

    return TrialSpec.from_dict({"max_duration": DURATION, **case})


def fingerprint() -> dict:
    """The numerical stack (``tests/_numerical_stack.py``)."""
    return numerical_stack()


def summary(outcome) -> tuple[dict, dict]:
    """(json part, arrays) of a trial outcome; wall times left out."""
    r = outcome.result
    metrics = json.loads(json.dumps(outcome.metrics, default=lambda v: v.item()))
    for key in ("wall_time_s", "sim_per_wall"):
        metrics.pop(key, None)
    metrics = {
        k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in metrics.items()
    }
    arrays = {k: np.asarray(getattr(r, k), dtype=float) for k in ARRAYS}
    arrays.update({f"signals.{k}": np.asarray(v, dtype=float) for k, v in r.signals.items()})
    return {"status": r.status.value, "duration": r.duration, "metrics": metrics}, arrays


def load() -> tuple[dict, dict]:
    """The recorded (json document, arrays by "index/name")."""
    with np.load(NPZ) as z:
        arrays = {k: z[k] for k in z.files}
    return json.loads(JSON.read_text()), arrays


if __name__ == "__main__":
    from mpteleop.study.trial import run_trial

    records, arrays = [], {}
    for i, case in enumerate(CASES):
        outcome = run_trial(spec_of(case))
        doc, arr = summary(outcome)
        records.append({"case": case, **doc})
        arrays.update({f"{i}/{k}": v for k, v in arr.items()})
        print(outcome.spec.trial_id, doc["status"], doc["duration"])
    JSON.write_text(
        json.dumps({"stack": fingerprint(), "trials": records}, indent=1, sort_keys=True) + "\n"
    )
    np.savez_compressed(NPZ, **arrays)
