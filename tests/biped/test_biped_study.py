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
    assert "humanoid (walking biped)" in report and "Falls per condition" in report


def test_study_config_rejects_mixed_families():
    from mpteleop.study.config import StudyConfig, StudyConfigError

    with pytest.raises(StudyConfigError, match="vehicle"):
        StudyConfig(scenarios=("circle",), vehicle="quadrotor")
    with pytest.raises(StudyConfigError, match="cannot share"):
        StudyConfig(scenarios=("circle", "racetrack"), vehicle="biped")
    assert StudyConfig(scenarios=("circle",), vehicle="biped-full").vehicle == "biped-full"
