"""`mpteleop study humanoid --quick` end to end (shipped gait library, step map)."""

import csv

import pytest

pytest.importorskip("pinocchio")

from mpteleop.biped.gait_library import PACKAGED
from mpteleop.cli import main


def test_quick_humanoid_study_runs_from_the_cli(bm, tmp_path):
    if not PACKAGED.exists():
        pytest.skip("the packaged gait library is not built")
    out = tmp_path / "study"
    code = main(["study", "humanoid", "--quick", "--out", str(out), "--workers", "2"])
    assert code == 0
    with open(out / "trials.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["scenario"] for r in rows} == {"circle", "sinusoid"}
    assert {r["condition"] for r in rows} == {"none", "lowpass", "adaptive"}
    for r in rows:
        assert float(r["inputs_per_step"]) <= 2.05
        assert r["fell"] in ("False", "True")
    report = (out / "report.md").read_text()
    assert "study: humanoid" in report and "Falls per condition" in report


def test_study_config_takes_only_the_platforms_scenarios():
    from mpteleop.study.config import StudyConfig, StudyConfigError

    with pytest.raises(StudyConfigError, match="unknown scenario 'circle'"):
        StudyConfig(scenarios=("circle",), platform="quadrotor")
    with pytest.raises(StudyConfigError, match="unknown scenario 'racetrack'"):
        StudyConfig(scenarios=("circle", "racetrack"), platform="humanoid")
    with pytest.raises(StudyConfigError, match="unknown model 'fast'"):
        StudyConfig(platform="humanoid", model="fast")
    cfg = StudyConfig(scenarios=("circle",), platform="humanoid", model="full")
    assert cfg.model == "full" and cfg.out == "mpteleop-out/study-humanoid"
