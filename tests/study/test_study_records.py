"""Study trials on every platform and condition reproduce their recorded digests bit for bit.

The records (tests/study/data/trial_records.json) hold, per trial, the status, the duration,
a SHA-256 of every per-tick array and signal and the metric row (wall times aside). A
change of the code that builds or runs a trial must leave them as they are; a change that
means to alter results rewrites them with ``python tests/study/_records.py``.
"""

import json
import math

import pytest
from _records import CASES, DATA, DURATION, summary

RECORDS = json.loads(DATA.read_text())


def _spec(case):
    from mpteleop.study.trial import TrialSpec

    return TrialSpec(**case, max_duration=DURATION)


@pytest.mark.parametrize(
    "index", range(len(CASES)), ids=[f"{c['scenario']}-{c['condition']}" for c in CASES]
)
def test_trial_reproduces_its_record(index):
    from mpteleop.study.trial import run_trial

    want = RECORDS[index]
    assert want["case"] == CASES[index]
    got = summary(run_trial(_spec(CASES[index])))
    assert got["status"] == want["status"] and got["duration"] == want["duration"]
    assert got["arrays"] == want["arrays"]
    assert got["signals"] == want["signals"]
    for key, value in want["metrics"].items():
        have = got["metrics"][key]
        if value is None:
            assert have is None or (isinstance(have, float) and math.isnan(have)), key
        else:
            assert have == value, (key, have, value)
