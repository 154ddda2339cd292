"""The probe's walk streams: the path preview on the humanoid's heading axis, open loop."""

import numpy as np
import pytest

from mpteleop.diagnostics.probe import ProbeConfig, format_walk, walk_streams
from mpteleop.intent.config import IntentConfig


def test_walk_streams_forecast_a_practised_walker_better_than_its_stick(bm):
    """A on the circle: the forecast beats its stick open loop (docs/intent.md, "On the
    humanoid")."""
    cfg = ProbeConfig(walk_scenarios=("circle",), preview_operators=("A",))
    rows = walk_streams(cfg, IntentConfig())["circle"]
    a = rows["A"]
    # read twice per step: the forecast starts after its 50 readings (≈ 12 s of 419 s)
    assert 0.9 < a["forecast_share"] < 1.0
    assert np.isfinite(a["raw"]) and a["raw"] > 0
    assert a["ratio"] < 0.9 and rows["mean_ratio"] == a["ratio"]
    # only the candidate delays that pair with a reading one or two back are ever chosen:
    # the shipped gait is read every 0.239 s, so 0.2 s and 0.4 s (0.2 s and 0.5 s at 0.265 s)
    assert a["lag_s"] in (0.2, 0.4)
    text = "\n".join(format_walk({"circle": rows}))
    assert "walk streams (circle" in text and "  A " in text


def test_walk_streams_need_humanoid_scenarios():
    with pytest.raises(ValueError, match="humanoid scenarios"):
        ProbeConfig(walk_scenarios=("racetrack",))
    assert walk_streams(ProbeConfig(), IntentConfig()) == {}
