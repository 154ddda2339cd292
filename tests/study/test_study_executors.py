"""Executors: local processes and a dask LocalCluster give the same records; a lost worker's
trial is run again and recorded once; bad input (no scheduler, a worker without a package,
no distributed) fails with one clear line before any trial."""

import csv
import sys
import time

import pytest

import mpteleop.study.runner as runner
from mpteleop.cli import main as cli_main
from mpteleop.study import StudyConfig, run_study
from mpteleop.study.executors import ExecutorError, make_executor
from mpteleop.study.executors.dask_cluster import DaskExecutor, import_distributed

pytest.importorskip("distributed", reason="needs the dask extra")

TIMING = {"wall_time_s", "sim_per_wall"}


def _config(out, **kw):
    base = dict(
        scenarios=("lemniscate",),
        operators=("B",),
        conditions=("none", "adaptive"),
        trials=2,
        platform="kinematic",
        max_duration=4.0,
        workers=2,
        out=str(out),
    )
    base.update(kw)
    return StudyConfig(**base)


def _rows(path):
    rows = list(csv.DictReader(open(path)))
    return sorted(
        ({k: v for k, v in r.items() if k not in TIMING} for r in rows), key=lambda r: r["trial_id"]
    )


def test_dask_and_local_give_identical_trials_and_resume_each_other(dask_cluster, tmp_path):
    ex, _ = dask_cluster
    local = run_study(_config(tmp_path / "local", workers=1), progress=False, report=False)
    remote = run_study(_config(tmp_path / "dask"), progress=False, report=False, executor=ex)
    assert local.executor == "local" and remote.executor == "dask" and remote.n_workers == 2
    assert not local.failures and not remote.failures
    a, b = _rows(tmp_path / "local" / "trials.csv"), _rows(tmp_path / "dask" / "trials.csv")
    assert len(a) == 4 and a == b
    # the records of one executor resume under the other
    again = run_study(_config(tmp_path / "local"), progress=False, report=False, executor=ex)
    assert (again.n_run, again.n_skipped) == (0, 4)
    back = run_study(_config(tmp_path / "dask", workers=1), progress=False, report=False)
    assert (back.n_run, back.n_skipped) == (0, 4)


def test_a_lost_worker_trial_runs_again_and_is_recorded_once(dask_cluster, tmp_path, monkeypatch):
    ex, marker = dask_cluster
    written = []
    real = runner.write_record

    def counting(spec, record, out):
        written.append(spec.trial_id)
        return real(spec, record, out)

    monkeypatch.setattr(runner, "write_record", counting)
    cfg = _config(tmp_path / "kill", operators=("_study_hooks:killing_operator",), trials=3)
    run = run_study(cfg, progress=False, report=False, executor=ex)
    assert marker.exists(), "no worker was killed"
    assert not run.failures and len(run.outcomes) == 6
    assert sorted(written) == sorted(s.trial_id for s in run.plan)  # each trial once
    assert len(list((tmp_path / "kill" / "trials").glob("*.json"))) == 6


def test_a_worker_without_a_package_is_named(dask_cluster):
    ex, _ = dask_cluster
    needle = r"cannot import 'no_such_pkg_4711'.*mpteleop\[quadrotor\]"
    with pytest.raises(ExecutorError, match=needle):
        ex.check([("no_such_pkg_4711", "quadrotor")])
    ex.check([("numpy", "")])  # what is there passes


def test_an_unreachable_scheduler_fails_within_its_timeout(tmp_path, capsys):
    t0 = time.perf_counter()
    argv = ["study", "kinematic", "--quick", "--out", str(tmp_path / "x"), "--no-progress"]
    argv += ["--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "1"]
    assert cli_main(argv) == 1
    assert time.perf_counter() - t0 < 30
    err = capsys.readouterr().err
    assert "cannot reach the dask scheduler at 'tcp://127.0.0.1:9' within 1 s" in err
    assert not (tmp_path / "x" / "trials.csv").exists()


def test_without_distributed_the_error_names_the_extra(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ExecutorError, match=r"needs the package 'distributed'.*mpteleop\[dask\]"):
        import_distributed()
    argv = ["study", "kinematic", "--quick", "--out", str(tmp_path / "y"), "--no-progress"]
    assert cli_main([*argv, "--executor", "dask"]) == 1
    assert "mpteleop[dask]" in capsys.readouterr().err


def test_a_scheduler_needs_the_dask_executor(tmp_path, capsys):
    argv = ["study", "kinematic", "--quick", "--out", str(tmp_path / "z"), "--no-progress"]
    assert cli_main([*argv, "--executor", "local", "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "--scheduler needs --executor dask" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown executor"):
        make_executor("ray")


def test_a_scheduler_without_workers_is_named():
    import distributed

    with distributed.LocalCluster(
        n_workers=0, processes=False, dashboard_address=":0", silence_logs=50
    ) as empty:
        with DaskExecutor(1, scheduler=empty.scheduler_address, timeout=1) as ex:
            with pytest.raises(ExecutorError, match="has no worker"):
                ex.check([])
