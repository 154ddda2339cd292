"""``mpteleop drive --config FILE``: a validated TOML file; flags win over it."""

import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.app.drive_config import load_drive_config
from mpteleop.cli import main
from mpteleop.logs import read_session

GOOD = """
[session]
scenario = "lemniscate"
condition = "none"
platform = "kinematic"
seed = 4
max_duration = 0.4

[device]
kind = "keyboard"

[device.mapping.axes.omega]
axis = 0
invert = true

[log]
folder = "logs"

[window]
size = [320, 200]
fps = 30
stay = false

[foxglove]
enabled = false
host = "0.0.0.0"
port = 0
"""


def test_a_config_file_drives_a_session_and_flags_win(tmp_path, sdl, capsys):
    cfg = tmp_path / "drive.toml"
    cfg.write_text(GOOD)
    c = load_drive_config(cfg)
    assert c.size == (320, 200) and c.log_folder == str(tmp_path / "logs")
    assert c.foxglove_host == "0.0.0.0" and c.mapping_table["axes"]["omega"]["axis"] == 0
    assert main(["drive", "--config", str(cfg), "--frames", "2", "--seed", "7"]) == 0
    (log,) = (tmp_path / "logs").glob("lemniscate-none-*.mcap")
    config = read_session(log).session["config"]
    assert config["platform"] == "kinematic" and config["seed"] == 7  # the flag won


BAD = {
    "malformed": ("[session\nscenario = 1", "not valid TOML"),
    "unknown-table": ("[sesion]\nseed = 1", "unknown key(s) sesion"),
    "unknown-key": ("[session]\nsed = 1", "[session]: unknown key(s) sed"),
    "bad-seed": ("[session]\nseed = -1", "seed: expected an integer >= 0"),
    "bad-type": ("[session]\nmax_duration = 'long'", "max_duration: expected a positive"),
    "scenario": ("[session]\nscenario = 'moon'", "unknown scenario 'moon'"),
    "device": ("[device]\nkind = 'wheel'", "kind: 'wheel'; valid: auto, gamepad, keyboard"),
    "mapping": ("[device.mapping.axes.omega]\naxis = 0\ndeadzone = 2", "deadzone"),
    "size": ("[window]\nsize = [100, 100]", "size: expected [width, height]"),
    "host": ("[foxglove]\nhost = 'no such host!'", "host: not an IP address or host name"),
    "port": ("[foxglove]\nport = 70000", "port: expected an integer in 0..65535"),
}


@pytest.mark.parametrize("text, message", BAD.values(), ids=BAD.keys())
def test_a_bad_config_file_is_one_line_naming_the_key(tmp_path, capsys, text, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    assert main(["drive", "--config", str(cfg), "--frames", "1"]) == 2
    err = capsys.readouterr().err
    assert message in err and "bad.toml" in err and "Traceback" not in err
    assert err.splitlines()[0].startswith("mpteleop drive: error:")


def test_a_missing_config_file(tmp_path, capsys):
    assert main(["drive", "--config", str(tmp_path / "none.toml"), "--frames", "1"]) == 2
    assert "none.toml: no such drive config file" in capsys.readouterr().err
