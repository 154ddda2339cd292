import math
import types

import numpy as np

from mpteleop.app.hud import RunningMetrics


def _rec(stick, new):
    return types.SimpleNamespace(stick=np.array([stick]), new_input=new)


def test_input_rate_counts_the_last_five_seconds():
    m = RunningMetrics(None, 0.1)
    for k in range(100):  # 10 s, a new input every other tick (5 /s)
        m.update(k * 0.1, _rec(0.0, k % 2 == 0), np.zeros(3), None)
    assert m.values()["input_rate_hz"] == 5.0
    for k in range(100, 160):  # 6 s without inputs
        m.update(k * 0.1, _rec(0.0, False), np.zeros(3), None)
    v = m.values()
    assert v["input_rate_hz"] == 0.0 and math.isclose(v["lap_time_s"], 16.0)


def test_entropy_is_nan_for_a_still_stick_and_finite_for_a_moving_one():
    still = RunningMetrics(None, 0.1)
    moving = RunningMetrics(None, 0.1)
    rng = np.random.default_rng(0)
    for k in range(50):
        still.update(k * 0.1, _rec(0.3, False), np.zeros(3), None)
        moving.update(k * 0.1, _rec(float(rng.uniform(-1, 1)), True), np.zeros(3), None)
    assert math.isnan(still.values()["steering_entropy"])
    h = moving.values()["steering_entropy"]
    assert 0.0 < h <= 1.0
