"""Sessions that end: drive exits, logs close atomically, a kill loses at most a second."""

import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.app.analyze import analyze_logs
from mpteleop.app.session import Session, SessionConfig
from mpteleop.cli import main
from mpteleop.logs import TruncatedLogWarning, read_session

SRC = str(Path(__file__).resolve().parents[2] / "src")

#: The child: a wall-clock session that prints each tick's time once the tick is logged.
CHILD = """
import sys
import numpy as np
from mpteleop.app.session import Session, SessionConfig

class Hand:
    def reset(self, *, seed=None):
        pass
    def act(self, t, state):
        return np.array([0.4 * np.sin(t)])

s = Session(SessionConfig("racetrack", "kinematic", "none", max_duration=60.0), Hand(),
            clock="wall", log_path=sys.argv[1])
s.start()
print("started", flush=True)
while not s.step():
    print(f"{s.env.time - s.env.tick:.3f}", flush=True)
"""


class Hand:
    def reset(self, *, seed=None):
        pass

    def act(self, t, state):
        return np.array([0.3])


def test_killed_session_loses_at_most_its_last_second(tmp_path):
    """SIGKILL (kill -9) of a session process: the log keeps all but its last second."""
    log = tmp_path / "killed.mcap"
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(log)], stdout=subprocess.PIPE, text=True, env=env
    )
    try:
        deadline = time.monotonic() + 120.0
        # kill at a tick time that falls late in a flush interval: 2.45 s of session
        for line in child.stdout:
            if line.strip() != "started" and float(line) >= 2.45:
                break
            assert time.monotonic() < deadline, "the child session did not start"
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
    printed = [float(x) for x in child.stdout.read().split()] or [float(line)]
    last_done = max(printed[-1], float(line))
    assert not log.exists()  # never closed: only the .partial file
    with pytest.warns(TruncatedLogWarning):
        got = read_session(f"{log}.partial")
    assert got.outcome is None
    lost = last_done - float(got.ticks["t"][-1])
    assert 0.0 <= lost <= 1.0, f"lost {lost:.2f} s of log"


def test_log_has_its_final_name_only_when_closed(tmp_path):
    path = tmp_path / "s.mcap"
    s = Session(
        SessionConfig("racetrack", "kinematic", "none", max_duration=1.0),
        Hand(),
        clock="sim",
        log_path=path,
    )
    s.start()
    s.step()
    assert not path.exists() and Path(f"{path}.partial").exists()
    s.run()
    assert path.exists() and not Path(f"{path}.partial").exists()
    assert read_session(path).outcome["status"] == "timeout"


def test_analyze_reads_each_status_from_the_log_and_ids_are_unique(tmp_path):
    runs = []
    for name, ticks in (("a", None), ("b", None), ("stopped", 5)):
        cfg = SessionConfig("racetrack", "kinematic", "none", max_duration=1.0)
        s = Session(cfg, Hand(), clock="sim", log_path=tmp_path / f"{name}.mcap")
        if ticks is None:
            s.run()
        else:
            s.start()
            for _ in range(ticks):
                s.step()
            s.close()  # the person closed the window
        runs.append(s)
        time.sleep(0.002)  # distinct start times (ms)
    crashed = Session(
        SessionConfig("racetrack", "kinematic", "none", max_duration=1.0),
        Hand(),
        clock="sim",
        log_path=tmp_path / "crashed.mcap",
    )
    crashed.start()
    for _ in range(3):
        crashed.step()
    crashed._writer.flush()
    crashed._writer._file.close()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = analyze_logs([tmp_path], tmp_path / "an", report=False)
    status = {Path(r["log"]).name: r["status"] for r in res.rows}
    assert status == {
        "a.mcap": "timeout",
        "b.mcap": "timeout",
        "stopped.mcap": "stopped",
        "crashed.mcap.partial": "crashed",
    }
    ids = [r["trial_id"] for r in res.rows]
    assert len(set(ids)) == 4 and all(i.startswith("drive-racetrack-none-s-") for i in ids)


def test_drive_exits_when_its_session_ends(tmp_path, sdl, capsys, monkeypatch):
    import mpteleop.cli.drive as drive_cli

    monkeypatch.setattr(drive_cli, "END_PAUSE_S", 0.1)
    log = tmp_path / "d.mcap"
    args = ["drive", "--platform", "kinematic", "--device", "keyboard", "--size", "320x200"]
    # no --frames, no key: it returns because the session ended (it stayed open before)
    assert main([*args, "--max-duration", "0.5", "--log", str(log)]) == 0
    assert "session timeout after 0.5 s" in capsys.readouterr().out
    assert read_session(log).outcome["status"] == "timeout"


def test_unwritable_paths_and_a_busy_port_fail_before_the_session(tmp_path, sdl, capsys):
    import socket

    args = ["drive", "--platform", "kinematic", "--device", "keyboard", "--frames", "3"]
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main([*args, "--screenshot", str(blocker / "x.png")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--screenshot" in err and "cannot be written" in err
    assert main([*args, "--log", str(tmp_path)]) == 1
    assert "is a folder" in capsys.readouterr().err
    pytest.importorskip("foxglove")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        rc = main(
            [*args, "--log", str(tmp_path / "f.mcap"), "--foxglove", "--foxglove-port", str(port)]
        )
    err = capsys.readouterr().err
    assert rc == 1 and err.count("\n") == 1
    assert f"port {port}" in err and "--foxglove-port" in err and "internal" not in err
    assert not (tmp_path / "f.mcap").exists()
