"""Runner and CLI: quick study end to end, resume, failures, errors before any trial."""

import argparse
import csv
import json

import pytest

import mpteleop.study.runner as runner
from mpteleop.cli.study import add_parser as add_study_parser
from mpteleop.study import StudyConfig, StudyConfigError, run_study


def _parser():
    p = argparse.ArgumentParser(prog="mpteleop")
    add_study_parser(p.add_subparsers(dest="command", required=True))
    return p


def _main(argv):
    args = _parser().parse_args(argv)
    return args.func(args)


def _small(tmp_path, **kw):
    base = dict(
        scenarios=("lemniscate",),
        operators=("B",),
        trials=1,
        platform="kinematic",
        max_duration=4.0,
        workers=1,
        out=str(tmp_path / "out"),
    )
    base.update(kw)
    return StudyConfig(**base)


def test_every_option_is_documented():
    p = _parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    study = sub.choices["study"]
    for action in study._actions:
        if action.dest != "help":
            assert action.help, action.option_strings or action.dest


def test_quick_study_end_to_end(tmp_path):
    # (its wall time is measured by benchmarks/bench_study.py --quick, not here)
    out = tmp_path / "quick"
    assert _main(["study", "quadrotor", "--quick", "--out", str(out), "--no-progress"]) == 0
    report = (out / "report.md").read_text()
    for needle in (
        "## Scenario: racetrack",
        "## Scenario: lemniscate",
        "### Findings",
        "sim-s/wall-s",
        "adaptive vs none",
        "given to the adaptive conditions on racetrack.",  # not lemniscate
    ):
        assert needle in report
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(figures) == 10, figures
    rows = list(csv.DictReader(open(out / "trials.csv")))
    assert len(rows) == 12
    assert {r["condition"] for r in rows} == {"none", "lowpass", "adaptive"}
    assert all(r["seed"] and float(r["sim_per_wall"]) > 0 for r in rows)
    assert all(r["steering_entropy"] != "" for r in rows)
    summary = json.loads((out / "study.json").read_text())
    assert summary["n_planned"] == 12 and summary["n_failed"] == 0
    assert len(list((out / "trials").glob("*.json"))) == 12
    # a trial replays from its record to the same numbers
    one = sorted((out / "trials").glob("lemniscate-B-adaptive-*.json"))[0]
    _, identical = runner.replay_trial(one)
    assert identical


def test_resume_skips_finished_trials(tmp_path):
    cfg = _small(tmp_path, conditions=("none", "lowpass", "adaptive"), trials=2)
    first = run_study(cfg, progress=False, report=False)
    assert (first.n_run, first.n_skipped, len(first.failures)) == (6, 0, 0)
    records = sorted((cfg.out_dir / "trials").glob("*.json"))
    mtimes = {p: p.stat().st_mtime_ns for p in records}
    again = run_study(cfg, progress=False, report=False)
    assert (again.n_run, again.n_skipped) == (0, 6)
    assert {p: p.stat().st_mtime_ns for p in records} == mtimes
    entropy = [r["steering_entropy"] for r in first.rows]
    assert [r["steering_entropy"] for r in again.rows] == entropy
    # an interrupted study: one record missing, one truncated mid-write
    records[0].unlink()
    records[1].write_text('{"ok": true, "spec": ')
    third = run_study(cfg, progress=False, report=False)
    assert (third.n_run, third.n_skipped) == (2, 4)
    # a changed spec (filter rate) re-runs only the affected trials
    fourth = run_study(cfg.replace(lowpass_rate="input"), progress=False, report=False)
    assert (fourth.n_run, fourth.n_skipped) == (2, 4)
    # --no-resume runs everything
    assert run_study(cfg, resume=False, progress=False, report=False).n_run == 6


@pytest.mark.parametrize("workers", [1, 2])
def test_failed_trial_is_recorded_and_the_rest_continue(tmp_path, workers):
    cfg = _small(
        tmp_path,
        operators=("B", "_study_hooks:raising_operator"),
        conditions=("none", "adaptive"),
        workers=workers,
    )
    run = run_study(cfg, progress=False)
    assert len(run.outcomes) == 2 and len(run.failures) == 2
    for f in run.failures:
        assert "injected operator failure" in f["error"]
        assert "Traceback" in f["traceback"] and f["spec"]["seed"] == f["spec"]["seed"]
        assert isinstance(f["spec"]["seed"], int)
    report = (cfg.out_dir / "report.md").read_text()
    assert "injected operator failure" in report
    rows = list(csv.DictReader(open(cfg.out_dir / "trials.csv")))
    assert sorted(r["status"] for r in rows) == ["error", "error", "timeout", "timeout"]
    # failed trials are retried on resume, finished ones are not
    again = run_study(cfg, progress=False, report=False)
    assert (again.n_run, again.n_skipped) == (2, 2)
    # the CLI signals failures with exit status 1
    argv = [
        "study",
        "kinematic",
        "--scenarios",
        "lemniscate",
        "--operators",
        "_study_hooks:raising_operator",
        "--conditions",
        "none",
        "--trials",
        "1",
        "--workers",
        "1",
        "--out",
        str(tmp_path / "cli"),
        "--no-progress",
    ]
    assert _main(argv) == 1


def test_errors_before_any_trial(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(runner, "run_trial", lambda spec: calls.append(spec))
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    with pytest.raises(StudyConfigError, match="not writable"):
        run_study(_small(tmp_path, out=str(blocker / "sub")), progress=False)
    with pytest.raises(StudyConfigError, match="cannot build this operator"):
        run_study(
            _small(
                tmp_path, operators=("_study_hooks:broken_factory",), out=str(tmp_path / "never")
            ),
            progress=False,
        )
    bad_config = tmp_path / "bad.json"
    bad_config.write_text('{"trials": 1, "speed": 3}')
    cases = [
        ["--operators", "A,Q"],
        ["--scenarios", "circle"],  # a scenario of the other family
        ["--config", str(bad_config)],
        ["--config", str(tmp_path / "missing.toml")],
        ["--out", str(blocker / "sub")],
    ]
    for extra in cases:
        with pytest.raises(ValueError):
            _main(
                [
                    "study",
                    "quadrotor",
                    "--workers",
                    "1",
                    "--no-progress",
                    "--out",
                    str(tmp_path / "never"),
                ]
                + extra
            )
    for extra in (
        ["--model", "boat"],
        ["--trials", "0"],
        ["--bogus"],
        ["--conditions", "none,magic"],
        ["--scenarios", "moon"],
    ):
        with pytest.raises(SystemExit):
            _parser().parse_args(["study", "quadrotor"] + extra)
    with pytest.raises(SystemExit):
        _parser().parse_args(["study", "hexapod"])
    assert calls == []
    assert not (tmp_path / "never").exists()


def test_interrupted_study_resumes_without_redoing_finished_trials(tmp_path, monkeypatch):
    cfg = _small(tmp_path, conditions=("none", "lowpass", "adaptive"))
    real = runner.execute_trial
    done = []

    def interrupt_after_two(spec, out):
        if len(done) == 2:
            raise KeyboardInterrupt
        done.append(spec.trial_id)
        return real(spec, out)

    monkeypatch.setattr(runner, "execute_trial", interrupt_after_two)
    with pytest.raises(KeyboardInterrupt):
        run_study(cfg, progress=False)
    assert sorted(p.stem for p in (cfg.out_dir / "trials").glob("*.json")) == sorted(done)
    monkeypatch.setattr(runner, "execute_trial", real)
    resumed = run_study(cfg, progress=False, report=False)
    assert (resumed.n_run, resumed.n_skipped, len(resumed.outcomes)) == (1, 2, 3)


def test_config_file_and_options_precedence(tmp_path):
    from mpteleop.cli.study import config_from_args

    f = tmp_path / "s.toml"
    f.write_text('trials = 3\noperators = ["A", "C"]\nseed = 4\n')
    args = _parser().parse_args(
        ["study", "quadrotor", "--config", str(f), "--trials", "2", "--out", str(tmp_path / "o")]
    )
    cfg = config_from_args(args)
    assert (cfg.trials, cfg.operators, cfg.seed, cfg.out) == (2, ("A", "C"), 4, str(tmp_path / "o"))
    quick = config_from_args(_parser().parse_args(["study", "quadrotor", "--quick"]))
    assert quick == StudyConfig.quick()


def test_preflight_names_the_missing_extra(monkeypatch):
    """Without pinocchio a humanoid study stops before any trial, naming the extra."""
    import importlib.util

    from mpteleop.study.config import StudyConfig, StudyConfigError
    from mpteleop.study.runner import preflight

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "pinocchio" else real(name)
    )
    cfg = StudyConfig(platform="humanoid", operators=("B",))
    with pytest.raises(StudyConfigError, match=r"mpteleop\[humanoid\]"):
        preflight(cfg)
