"""The first run: telling that numba's cache is cold, and compiling ahead."""

import logging
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import mpteleop
import mpteleop.warmup as warmup
from mpteleop.cli import main

SRC = Path(mpteleop.__file__).resolve().parents[1]
SMALL = ("mpteleop.geometry", "points_on_polyline")  # a kernel that compiles in about 1 s


def _python(code: str, cache: Path) -> str:
    env = {
        **os.environ,
        "NUMBA_CACHE_DIR": str(cache),
        "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]),
    }
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_cold_kernels_reads_numbas_on_disk_cache(tmp_path):
    cache = tmp_path / "numba"
    # an empty cache: every entry kernel is cold, and the notice says what and how long
    got = _python(
        """
        import mpteleop.warmup as w
        print(len(w.cold_kernels()), len(w.ENTRY_KERNELS))
        print(w.first_run_message())
        """,
        cache,
    ).splitlines()
    assert got[0].split()[0] == got[0].split()[1] == str(len(warmup.ENTRY_KERNELS))
    assert "compiling the numba kernels" in got[1] and "min" in got[1]
    assert "python -m mpteleop.warmup" in got[1]
    # once a kernel has been compiled, a new process finds it in the cache
    use_small = f"""
        import numpy as np
        import mpteleop.warmup as w
        from mpteleop.scenarios.tracks import racetrack
        w.ENTRY_KERNELS = ({SMALL!r},)
        print(w.cold_kernels())
        racetrack().point_at(np.array([0.0, 1.0]))
        """
    assert _python(use_small, cache) == f"['{SMALL[0]}.{SMALL[1]}']"
    assert _python(use_small, cache) == "[]"


def test_announce_first_run_logs_once_per_process(monkeypatch, caplog):
    monkeypatch.setattr(warmup, "_announced", False)
    monkeypatch.setattr(warmup, "cold_kernels", lambda: ["mpteleop.lwpr._kernels.update_one"])
    with caplog.at_level(logging.INFO, logger="mpteleop"):
        assert warmup.announce_first_run() is not None
        assert warmup.announce_first_run() is None
    assert [r.name for r in caplog.records] == ["mpteleop.warmup"]
    assert "compiling the numba kernels" in caplog.records[0].getMessage()


def test_announce_first_run_is_silent_when_warm(monkeypatch, caplog):
    monkeypatch.setattr(warmup, "_announced", False)
    monkeypatch.setattr(warmup, "cold_kernels", lambda: [])
    with caplog.at_level(logging.INFO, logger="mpteleop"):
        assert warmup.announce_first_run() is None
    assert not caplog.records


@pytest.mark.parametrize("cold", [True, False])
def test_cli_prints_the_notice_before_a_compiling_command(monkeypatch, capsys, tmp_path, cold):
    monkeypatch.setattr(warmup, "cold_kernels", lambda: ["k"] if cold else [])
    missing = str(tmp_path / "missing.toml")
    assert main(["study", "quadrotor", "--config", missing]) != 0
    err = capsys.readouterr().err.splitlines()
    notices = [line for line in err if "compiling the numba kernels" in line]
    assert len(notices) == (1 if cold else 0)
    if cold:
        assert err[0].startswith("mpteleop: compiling the numba kernels")
    assert main(["plot", "belief", missing]) != 0  # plotting compiles nothing: no notice
    assert "compiling" not in capsys.readouterr().err


def test_warm_up_leaves_the_cache_warm():
    seconds = warmup.warm_up(["kinematic"])
    assert seconds > 0
    assert warmup.cold_kernels() == []
