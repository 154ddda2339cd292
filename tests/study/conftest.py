"""A dask LocalCluster of 2 processes shared by the executor and sweep tests (always closed)."""

import os
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
SRC = HERE.parents[1] / "src"


@pytest.fixture(scope="session")
def dask_cluster(tmp_path_factory):
    """``(DaskExecutor, kill marker)``: the workers import this checkout and the test hooks."""
    pytest.importorskip("distributed", reason="needs the dask extra")
    from mpteleop.study.executors.dask_cluster import DaskExecutor

    marker = tmp_path_factory.mktemp("kill") / "killed"
    saved = {k: os.environ.get(k) for k in ("PYTHONPATH", "MPTELEOP_TEST_KILL_MARKER")}
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(SRC), str(HERE)] + ([saved["PYTHONPATH"]] if saved["PYTHONPATH"] else [])
    )
    os.environ["MPTELEOP_TEST_KILL_MARKER"] = str(marker)
    ex = DaskExecutor(2, timeout=60)
    try:
        ex.start()
        yield ex, marker
    finally:
        ex.close()
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
