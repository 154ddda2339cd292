"""Outputs stay valid and inputs stay bounded: probe JSON, study size."""

import json
import time

import pytest

from mpteleop.study.config import MAX_TRIALS, StudyConfig, StudyConfigError


def _strict(text):
    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_probe_json_is_valid_json_with_non_finite_figures(monkeypatch, capsys):
    from mpteleop.cli import main
    from mpteleop.cli.probe import json_safe
    from mpteleop.diagnostics import probe

    assert json_safe({"a": [1.0, float("inf"), (float("nan"),)], "b": "x"}) == {
        "a": [1.0, None, [None]],
        "b": "x",
    }
    fake = {"config": {"omega": 1e300}, "constant": {"std": float("inf")}, "x": float("nan")}
    monkeypatch.setattr(probe, "run_probe", lambda cfg, intent, record=None: fake)
    assert main(["probe", "--json", "--omega", "1e300"]) == 0
    out = _strict(capsys.readouterr().out)
    assert out["constant"]["std"] is None and out["x"] is None and out["config"]["omega"] == 1e300


def test_a_study_too_large_to_plan_is_refused_at_once(capsys):
    from mpteleop.cli import main

    t0 = time.perf_counter()
    with pytest.raises(StudyConfigError, match=r"trials in all; a study runs at most 1,000,000"):
        StudyConfig(trials=10**12)
    assert main(["study", "kinematic", "--trials", "1000000000000", "--out", "/nonexistent/x"]) == 2
    assert "at most 1,000,000" in capsys.readouterr().err
    assert time.perf_counter() - t0 < 5.0
    cfg = StudyConfig(platform="kinematic", trials=MAX_TRIALS // 60, operators=("A",) * 1)
    assert cfg.n_trials <= MAX_TRIALS
