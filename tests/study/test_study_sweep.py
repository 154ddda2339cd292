"""``mpteleop sweep``: a grid end to end on either executor, resume after an interruption, a
seeded random design, and specs that fail before any trial."""

import csv
import json

import pytest

import mpteleop.study.runner as runner
from mpteleop.cli import main as cli_main
from mpteleop.study.sweep import SweepSpec, SweepSpecError, run_sweep

TIMING = {"wall_time_s", "sim_per_wall"}

SPEC = """
metric = "steering_entropy"
[study]
platform = "kinematic"
scenarios = ["lemniscate"]
operators = ["N1"]
conditions = ["none", "adaptive"]
trials = 1
max_duration = 3.0
[parameters]
"operator.delay" = [0.1, 0.3]
"""


def _spec_file(tmp_path, text=SPEC, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _table(path):
    rows = list(csv.DictReader(open(path)))
    return sorted(
        ({k: v for k, v in r.items() if k not in TIMING} for r in rows),
        key=lambda r: (r["point"], r["trial_id"]),
    )


def test_grid_sweep_end_to_end_and_again_resumed(tmp_path, capsys):
    spec = _spec_file(tmp_path)
    out = tmp_path / "out"
    argv = ["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress"]
    assert cli_main(argv) == 0
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert len(rows) == 4 and {r["operator.delay"] for r in rows} == {"0.1", "0.3"}
    assert all(r["point"] for r in rows)
    paired = list(csv.DictReader(open(out / "paired.csv")))
    assert [p["operator.delay"] for p in paired] == ["0.1", "0.3"]
    assert all(int(p["n_pairs"]) == 1 and p["contrast"] == "adaptive - none" for p in paired)
    assert (out / "figures" / "paired-steering_entropy.png").stat().st_size > 0
    assert "| operator.delay | scenario |" in (out / "sweep.md").read_text()
    points = sorted(p.name for p in (out / "points").iterdir())
    assert len(points) == 2 and all((out / "points" / p / "trials.csv").exists() for p in points)
    summary = json.loads((out / "sweep.json").read_text())
    assert [p["n_run"] for p in summary["points"]] == [2, 2]
    capsys.readouterr()
    assert cli_main(argv) == 0
    assert "(0 run, 4 resumed)" in capsys.readouterr().out
    assert _table(out / "sweep.csv") == sorted(
        ({k: v for k, v in r.items() if k not in TIMING} for r in rows),
        key=lambda r: (r["point"], r["trial_id"]),
    )


def test_a_sweep_runs_the_same_on_a_local_cluster(dask_cluster, tmp_path):
    ex, _ = dask_cluster
    local = run_sweep(
        SweepSpec.from_file(_spec_file(tmp_path), out=str(tmp_path / "a"), workers=1),
        progress=False,
    )
    remote = run_sweep(
        SweepSpec.from_file(_spec_file(tmp_path), out=str(tmp_path / "b")),
        executor=ex,
        progress=False,
    )
    assert remote.studies[0].executor == "dask" and not remote.n_failed
    assert _table(tmp_path / "a" / "sweep.csv") == _table(tmp_path / "b" / "sweep.csv")
    assert local.paired == remote.paired


def test_an_interrupted_sweep_resumes_where_it_stopped(tmp_path, monkeypatch, capsys):
    spec = _spec_file(tmp_path)
    out = tmp_path / "out"
    argv = ["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress"]
    real, calls = runner.execute_trial, []

    def interrupt_after_three(spec, out):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(spec.trial_id)
        return real(spec, out)

    monkeypatch.setattr(runner, "execute_trial", interrupt_after_three)
    assert cli_main(argv) == 130
    assert "run the same command again to resume" in capsys.readouterr().err
    assert not (out / "sweep.csv").exists()
    monkeypatch.setattr(runner, "execute_trial", real)
    assert cli_main(argv) == 0
    assert "(1 run, 3 resumed)" in capsys.readouterr().out


def test_a_random_design_is_seeded_and_stays_in_its_ranges():
    data = {
        "study": {"platform": "kinematic", "operators": ["B"], "conditions": ["none", "adaptive"]},
        "design": {"kind": "random", "samples": 6, "seed": 3},
        "parameters": {
            "operator.delay": {"low": 0.1, "high": 0.3},
            "trials": {"low": 1, "high": 3},
            "scenarios": ["racetrack", "lemniscate"],
        },
    }
    a, b = SweepSpec.from_mapping(data).points(), SweepSpec.from_mapping(data).points()
    assert [p.values for p in a] == [p.values for p in b]
    other = SweepSpec.from_mapping({**data, "design": {**data["design"], "seed": 4}}).points()
    assert [p.values for p in a] != [p.values for p in other]
    for p in a:
        v = dict(p.values)
        assert 0.1 <= v["operator.delay"] <= 0.3 and v["trials"] in (1, 2, 3)
        assert p.config.trials == v["trials"] and p.config.scenarios == (v["scenarios"],)
        assert p.config.operator_params == (("delay", v["operator.delay"]),)
    assert len({p.point_id for p in a}) == 6


BASE = {"study": {"platform": "kinematic", "conditions": ["none", "adaptive"]}}


@pytest.mark.parametrize(
    "data, needle",
    [
        ({**BASE, "parameters": {"trials": [1]}, "metrc": "x"}, "unknown sweep key(s) metrc"),
        ({**BASE, "parameters": {"trials": [1]}, "design": {"knd": "grid"}}, "unknown [design]"),
        ({**BASE, "parameters": {"speed": [1]}}, "unknown parameter 'speed'"),
        ({**BASE, "parameters": {"operator.delay": []}}, "has no values (an empty list)"),
        (
            {**BASE, "parameters": {"operator.delay": {"low": 0.3, "high": 0.1, "num": 2}}},
            "empty range, low 0.3 > high 0.1",
        ),
        ({**BASE, "parameters": {"operator.delay": {"low": 0.1, "high": 0.3}}}, "needs num"),
        (
            {**BASE, "parameters": {"operator.delay": {"low": 0.1, "high": 0.3, "num": 0}}},
            "num must be an integer >= 1",
        ),
        (
            {**BASE, "parameters": {"operator.delay": {"low": 0.1, "hi": 0.3}}},
            "unknown key(s) hi",
        ),
        ({**BASE, "parameters": {}}, "at least one parameter"),
        ({**BASE, "parameters": {"trials": [1]}, "design": {"kind": "random"}}, "needs samples"),
        ({"study": {"platfrm": "kinematic"}, "parameters": {"trials": [1]}}, "unknown [study]"),
        ({**BASE, "parameters": {"operator.dlay": [0.1]}}, "unknown operator parameter(s) dlay"),
        ({**BASE, "parameters": {"conditions": [["none", "lowpass"]]}}, "treatment 'adaptive'"),
    ],
)
def test_bad_specs_fail_before_any_trial(data, needle):
    with pytest.raises(SweepSpecError) as info:
        SweepSpec.from_mapping(data)
    assert needle in str(info.value)


def test_a_bad_spec_file_is_one_usage_line(tmp_path, capsys):
    spec = _spec_file(
        tmp_path, SPEC.replace('"operator.delay" = [0.1, 0.3]', '"operator.delay" = []')
    )
    assert cli_main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "mpteleop sweep: error: sweep spec" in err and "has no values" in err
    assert not (tmp_path / "o").exists()
    broken = _spec_file(tmp_path, "[study\n", "broken.toml")
    assert cli_main(["sweep", str(broken)]) == 2
    assert "is malformed" in capsys.readouterr().err
