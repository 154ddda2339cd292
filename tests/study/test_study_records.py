"""Study trials on every platform and condition reproduce their records bit for bit.

The records (tests/study/data/trial_records.{json,npz}, made by ``tests/study/_records.py``)
hold every per-tick array and signal, the status, the duration and the metric row of eight
trials. On the numerical stack they were made on, a trial must reproduce them exactly; on
another stack, floats to 1e-9 relative and everything discrete exactly (see _records.py).
"""

import math

import numpy as np
import pytest
from _records import CASES, fingerprint, load, spec_of, summary

DOC, ARRAYS = load()
SAME_STACK = DOC["stack"] == fingerprint()
#: Arrays whose values are decisions or counts: exact on any stack.
DISCRETE = (
    "event_times",
    "subsample_size",
    "stick",
    "signals.new_input",
    "signals.n_candidates",
    "signals.direct_index",
    "signals.executed_index",
    "signals.previous_index",
)


def _same(a, b, exact: bool) -> bool:
    if a.shape != b.shape:
        return False
    if exact:
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.allclose(a, b, rtol=1e-9, atol=1e-12, equal_nan=True))


@pytest.mark.parametrize(
    "index", range(len(CASES)), ids=[f"{c['scenario']}-{c['condition']}" for c in CASES]
)
def test_trial_reproduces_its_record(index):
    from mpteleop.study.trial import run_trial

    want = DOC["trials"][index]
    assert want["case"] == CASES[index]
    got, arrays = summary(run_trial(spec_of(CASES[index])))
    assert got["status"] == want["status"]
    assert math.isclose(got["duration"], want["duration"], rel_tol=0 if SAME_STACK else 1e-12)
    names = {k.split("/", 1)[1] for k in ARRAYS if k.startswith(f"{index}/")}
    assert names == set(arrays)
    for name in sorted(names):
        exact = SAME_STACK or name in DISCRETE
        assert _same(arrays[name], ARRAYS[f"{index}/{name}"], exact), name
    assert set(got["metrics"]) >= set(want["metrics"])
    for key, value in want["metrics"].items():
        have = got["metrics"][key]
        if isinstance(value, float) and not SAME_STACK:
            assert isinstance(have, float) and math.isclose(have, value, rel_tol=1e-9), key
        else:
            assert have == value, (key, have, value)
