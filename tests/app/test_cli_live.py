"""The live commands end to end, headless; users' mistakes give one line (exit 2 or 1)."""

import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.cli import main


def test_drive_replay_analyze(tmp_path, sdl, capsys):
    log = tmp_path / "d.mcap"
    shot = tmp_path / "d.png"
    rc = main(
        [
            "drive",
            "--platform",
            "kinematic",
            "--device",
            "keyboard",
            "--frames",
            "40",
            "--size",
            "480x270",
            "--log",
            str(log),
            "--screenshot",
            str(shot),
        ]
    )
    assert rc == 0
    assert shot.read_bytes()[:4] == b"\x89PNG"
    assert main(["replay", str(log)]) == 0
    assert "every logged selection was reproduced" in capsys.readouterr().out
    assert main(["analyze", str(log), "--out", str(tmp_path / "an")]) == 0
    assert (tmp_path / "an" / "trials.csv").exists()
    assert (tmp_path / "an" / "report.md").exists()
    assert list((tmp_path / "an" / "figures").glob("*.png"))


def test_users_mistakes(tmp_path, sdl, capsys):
    junk = tmp_path / "junk.mcap"
    junk.write_text("not a log")
    assert main(["replay", str(junk)]) == 1
    err = capsys.readouterr().err
    assert "junk.mcap" in err and "not an MCAP file" in err and "Traceback" not in err
    assert main(["analyze", str(junk), "--out", str(tmp_path / "a")]) == 1
    assert "no usable session logs" in capsys.readouterr().err
    bad = tmp_path / "pad.toml"
    bad.write_text("[axes.omega]\naxis = 0\ndeadzone = 3\n")
    assert main(["drive", "--mapping", str(bad), "--frames", "1"]) == 1
    assert "deadzone" in capsys.readouterr().err
    assert main(["experiment", "--participant", "no good", "--out", str(tmp_path)]) == 2
    assert "participant ID" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:  # refused by the parser
        main(["drive", "--scenario", "moon", "--frames", "1"])
    assert exc.value.code == 2
    assert "unknown scenario 'moon'; valid: racetrack, lemniscate" in capsys.readouterr().err


def test_drive_with_the_foxglove_server(tmp_path, sdl, capsys):
    pytest.importorskip("foxglove")
    rc = main(
        [
            "drive",
            "--platform",
            "kinematic",
            "--device",
            "keyboard",
            "--frames",
            "5",
            "--size",
            "320x200",
            "--log",
            str(tmp_path / "f.mcap"),
            "--foxglove",
            "--foxglove-port",
            "0",
        ]
    )
    assert rc == 0
    assert "ws://127.0.0.1:" in capsys.readouterr().out


def test_experiment_report_only(tmp_path, capsys):
    rc = main(
        [
            "experiment",
            "--participant",
            "P9",
            "--out",
            str(tmp_path),
            "--report-only",
            "--scenarios",
            "racetrack",
            "--trials",
            "1",
        ]
    )
    assert rc == 0
    assert "0 of 3 trials done" in capsys.readouterr().out


def test_mapping_that_does_not_fit_the_gamepad(tmp_path, sdl, capsys):
    from mpteleop.devices import VirtualJoystick

    f = tmp_path / "pad.toml"
    f.write_text("[axes.omega]\naxis = 5\n")
    with VirtualJoystick(n_axes=2, n_buttons=2):
        rc = main(["drive", "--device", "gamepad", "--mapping", str(f), "--frames", "1"])
    err = capsys.readouterr().err
    assert rc == 1 and "axis 5" in err and "2 axes" in err and "Traceback" not in err


def test_experiment_runs_trials_in_windows_and_resumes(tmp_path, sdl, capsys, monkeypatch):
    import mpteleop.cli.experiment as live_cli
    from mpteleop.app import window

    starts = []

    def press_start(lines, device=None, size=None, timeout=None, *, min_wait=0.0):
        starts.append(lines[0])
        return len(starts) <= 2 or "All trials" in lines[0]  # Esc at the third break

    monkeypatch.setattr(window, "message_screen", press_start)
    monkeypatch.setattr(live_cli, "END_PAUSE_S", 0.0)
    args = [
        "experiment",
        "--participant",
        "P1",
        "--out",
        str(tmp_path),
        "--scenarios",
        "racetrack",
        "--trials",
        "1",
        "--platform",
        "kinematic",
        "--max-duration",
        "0.3",
        "--device",
        "keyboard",
        "--size",
        "320x200",
        "--questionnaire",
        "none",
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "stopped; run the same command again to resume" in out
    assert starts[:3] == [
        "trial 1 of 3 - racetrack",
        "trial 2 of 3 - racetrack",
        "trial 3 of 3 - racetrack",
    ]
    assert len(list((tmp_path / "participants" / "P1").glob("*.mcap"))) == 2
    starts.clear()
    assert main(args) == 0  # resume: only the third trial is left
    out = capsys.readouterr().out
    assert "2 of 3 trials done" in out and "pooled report over 3 trials" in out
    assert starts == ["trial 3 of 3 - racetrack", "All trials are done. Thank you!"]


def test_replay_of_a_truncated_log_warns_in_one_line(tmp_path, capsys):
    from mpteleop.app.session import Session, SessionConfig

    class Hold:
        def reset(self, *, seed=None):
            pass

        def act(self, t, state):
            return np.array([0.1])

    path = tmp_path / "crash.mcap"
    s = Session(
        SessionConfig("racetrack", "kinematic", "none", max_duration=3.0),
        Hold(),
        clock="sim",
        log_path=path,
    )
    s.start()
    for _ in range(12):
        s.step()
    s._writer.flush()
    s._writer._file.close()  # a crash: no summary, no outcome
    assert not path.exists()  # only a closed log has the final name
    assert main(["replay", f"{path}.partial"]) == 0
    captured = capsys.readouterr()
    assert "mpteleop: warning:" in captured.err and "ends early" in captured.err
    assert "12 ticks" in captured.out


def test_list_devices(sdl, capsys):
    from mpteleop.devices import VirtualJoystick

    assert main(["drive", "--list-devices"]) == 0
    assert "no gamepad found" in capsys.readouterr().out
    with VirtualJoystick(n_axes=3, n_buttons=5):
        assert main(["drive", "--list-devices"]) == 0
    assert "0: Virtual Controller (3 axes, 5 buttons)" in capsys.readouterr().out


def test_missing_extra_is_one_line(tmp_path, capsys, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_mcap(name, *args, **kwargs):
        if name.startswith("mcap"):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_mcap)
    assert main(["replay", str(tmp_path / "x.mcap")]) == 1
    err = capsys.readouterr().err
    assert "mpteleop[live]" in err and "Traceback" not in err
