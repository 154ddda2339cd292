"""The node as a person drives it: input latency, quiet diagnostics, live parameters.

Each scenario runs in its own loopback-only network namespace (``_ros2_harness``). The
bounds leave slack for a loaded 2-core machine: the benchmark (benchmarks/bench_ros2.py)
gives the figures.
"""

from __future__ import annotations

import numpy as np
import pytest
from _ros2_harness import run_scenario, skip_reason

pytestmark = pytest.mark.skipif(skip_reason() is not None, reason=str(skip_reason()))

PARAMS = {"condition": "adaptive", "library.n": 51, "control_rate_hz": 50.0}


@pytest.fixture(scope="module")
def live_run(tmp_path_factory, warm_jit):
    return run_scenario("live", tmp_path_factory.mktemp("ros2_live"), params=PARAMS, steps=12)


def test_a_joy_is_decided_on_arrival_not_at_the_next_input_tick(live_run):
    lat = [x for x in live_run["latencies"] if x is not None]
    assert len(lat) >= 10, live_run["latencies"]
    # polling at 10 Hz and showing the switch a control period later cannot beat half an
    # input period plus a control period at the median (70 ms); decided on arrival, the
    # first changed command comes within a few ms on an idle machine (45 ms: load slack)
    assert float(np.median(lat)) < 0.045, lat
    # nearly all within a control period plus slack (a stalled process may lose one step)
    assert sum(x < 0.1 for x in lat) >= len(lat) - 2, lat


def test_stale_input_does_not_flood_diagnostics_or_the_log(live_run):
    m = live_run["marks"]
    diags = [d for d in live_run["diags"] if m["stale"] + 0.7 < d["t"] < m["stale_end"]]
    assert 1 <= len(diags) <= 4, [d["t"] for d in diags]  # 1 Hz (2.3 s), not 43 Hz
    assert all("stale input" in d["message"] for d in diags)
    assert live_run["log"].count("stale input") == 1, live_run["log"]
    assert "deprecated" not in live_run["log"]  # no third-party DeprecationWarning


def test_a_parameter_set_at_runtime_is_applied_or_refused_with_the_reason(live_run):
    m = live_run["marks"]
    scale, read_only, invalid, unknown = m["set"]
    assert scale == [True, ""]
    assert not read_only[0] and "read-only" in read_only[1].lower()
    assert not invalid[0] and "joy_timeout_s" in invalid[1]
    assert not unknown[0]
    omega = [w for t, _, w, *_ in live_run["twists"] if m["scaled"] + 0.8 < t < m["scaled_end"]]
    # stick 0.6 at the new 0.75 rad/s scale: 0.45 rad/s (the nearest of the 51 grid values)
    assert omega and abs(float(np.median(omega)) - 0.45) < 0.07, omega
    assert "parameters changed: scale_angular.yaw" in live_run["log"]


def test_the_belief_is_kept_across_engagements_until_reset(live_run):
    m = live_run["marks"]
    # the stick came back after the stale stop: a second engagement, on the learnt belief
    second = [d["values"] for d in live_run["diags"] if m["scaled"] < d["t"] < m["scaled_end"]]
    assert second and int(second[-1]["engagements"]) >= 2
    assert int(second[-1]["belief_inputs"]) > int(second[-1]["loop.inputs"]) > 0
    assert m["reset"] == [True, "the learnt intent starts afresh"]
    last = live_run["diags"][-1]["values"]
    assert last["belief_resets"] == "1" and last["keep_belief"] == "True"
    assert int(last["belief_inputs"]) <= int(last["loop.inputs"])


def test_an_unknown_parameter_is_a_usage_error_naming_the_closest(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("mpteleop:\n  ros__parameters:\n    polcy: direct\n")
    run = run_scenario(
        "bad_param", tmp_path, ros_args=["--params-file", str(path), "-p", "no_such:=1"]
    )
    assert run["exit_code"] == 2, run["log"]
    errors = [line for line in run["log"].splitlines() if "error" in line.lower()]
    assert len(errors) == 1, run["log"]
    assert "'no_such'" in errors[0] and "'polcy' (did you mean 'condition'?)" in errors[0]
    assert "Traceback" not in run["log"]
