"""The probe's walk streams: the path preview on the humanoid's heading axis, open loop."""

import numpy as np
import pytest

from mpteleop.diagnostics.probe import ProbeConfig, format_walk, walk_streams
from mpteleop.intent.config import IntentConfig


def test_walk_streams_forecast_a_practised_walker_better_than_its_stick(bm):
    cfg = ProbeConfig(walk_scenarios=("sinusoid",), preview_operators=("A",))
    rows = walk_streams(cfg, IntentConfig())["sinusoid"]
    a = rows["A"]
    # read twice per step: the forecast starts after its 50 readings (≈ 13 s of 60 s)
    assert 0.6 < a["forecast_share"] < 0.9
    assert np.isfinite(a["raw"]) and a["raw"] > 0
    assert a["ratio"] < 0.9 and rows["mean_ratio"] == a["ratio"]
    # only the candidate delays that pair with a reading one or two back are ever chosen
    assert a["lag_s"] in (0.2, 0.5)
    text = "\n".join(format_walk({"sinusoid": rows}))
    assert "walk streams (sinusoid" in text and "  A " in text


def test_walk_streams_need_humanoid_scenarios():
    with pytest.raises(ValueError, match="humanoid scenarios"):
        ProbeConfig(walk_scenarios=("racetrack",))
    assert walk_streams(ProbeConfig(), IntentConfig()) == {}
