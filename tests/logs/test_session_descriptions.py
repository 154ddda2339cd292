"""Session logs with a bad description: the file is named, the other logs are analysed.

A complete log whose ``mpteleop.session`` metadata holds a description of the wrong shape
(``config`` a string, a bad seed, scenario, ``n_actions``, ``start_ns`` …) used to give
``internal error: AttributeError`` in ``replay`` and ``analyze`` (and ``analyze`` dropped
every other log of the batch), or an error that did not name the file.
"""

import json

import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.app.analyze import analyze_logs
from mpteleop.app.replay import replay_log
from mpteleop.app.session import Session, SessionConfig
from mpteleop.cli import main
from mpteleop.logs import LogError, read_session


class Hand:
    def reset(self, *, seed=None):
        self.rng = np.random.default_rng(seed)

    def act(self, t, state):
        return np.array([0.3 * np.sin(t) + 0.05 * self.rng.standard_normal()])


def rewrite(src, dst, session_text=None, outcome_text=None):
    """A copy of the log ``src`` with other metadata text (None: the same)."""
    from mcap.reader import make_reader

    from mpteleop.logs.copy import write_log_copy

    with open(src, "rb") as fh:
        reader = make_reader(fh)
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        messages = list(reader.iter_messages())
    if session_text is not None:
        meta["mpteleop.session"] = {"json": session_text}
    if outcome_text is not None:
        meta["mpteleop.outcome"] = {"json": outcome_text}
    write_log_copy(dst, messages, meta, library="test")
    return dst


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    path = tmp_path_factory.mktemp("logs") / "good.mcap"
    cfg = SessionConfig("racetrack", "kinematic", "none", seed=3, max_duration=2.0)
    Session(cfg, Hand(), clock="sim", log_path=path).run()
    return path


def _session(path):
    return read_session(path).session


def _edit(good, tmp_path, **changes):
    """``good`` with its description changed: ``config_<key>`` edits the config."""
    s = _session(good)
    for key, value in changes.items():
        if key.startswith("config_"):
            s["config"] = {**s["config"], key.removeprefix("config_"): value}
        else:
            s[key] = value
    return rewrite(good, tmp_path / "bad.mcap", json.dumps(s))


BAD = {
    "config-string": {"config": "racetrack"},
    "config-list": {"config": ["racetrack"]},
    "seed-negative": {"config_seed": -1},
    "seed-string": {"config_seed": "x"},
    "seed-float": {"config_seed": 1.5},
    "scenario-unknown": {"config_scenario": "moon"},
    "scenario-number": {"config_scenario": 7},
    "trial-string": {"config_trial": "x"},
    "participant-number": {"config_participant": 5},
    "n_actions-string": {"n_actions": "x"},
    "n_actions-zero": {"n_actions": 0},
    "n_actions-other": {"n_actions": 2},
    "start_ns-string": {"start_ns": "x"},
    "start_ns-negative": {"start_ns": -5},
    "start_ns-float": {"start_ns": 1e300},
    "input_rate-zero": {"input_rate_hz": 0},
    "input_rate-string": {"input_rate_hz": "fast"},
    "input_rate-huge-int": {"input_rate_hz": 10**400},  # no float: OverflowError before
    "max_duration-huge-int": {"config_max_duration": 10**400},
    "max_duration-string": {"config_max_duration": "long"},
}


@pytest.mark.parametrize("changes", BAD.values(), ids=BAD.keys())
def test_a_bad_description_is_refused_naming_the_file(good, tmp_path, changes):
    bad = _edit(good, tmp_path, **changes)
    with pytest.raises(LogError, match="bad.mcap"):
        replay_log(read_session(bad))
    res = analyze_logs([good, bad], tmp_path / "out", report=False)
    assert len(res.outcomes) == 1  # the good one is analysed
    assert [p for p, _ in res.skipped] == [str(bad)]
    assert res.skipped[0][1].startswith(f"{bad}: ")


@pytest.mark.parametrize(
    "session_text, outcome_text",
    [("[1, 2]", None), ('"a session"', None), ("{not json", None), (None, '"done"')],
    ids=["list", "string", "not-json", "outcome-string"],
)
def test_a_description_that_is_not_a_json_object_is_refused(
    good, tmp_path, session_text, outcome_text
):
    bad = rewrite(good, tmp_path / "bad.mcap", session_text, outcome_text)
    with pytest.raises(LogError, match="bad.mcap.*(JSON object|unreadable)"):
        read_session(bad)


def test_the_commands_name_the_file_and_analyze_the_others(good, tmp_path, capsys):
    bad = _edit(good, tmp_path, config="racetrack")
    assert main(["replay", str(bad)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "field 'config'" in err
    assert "internal error" not in err
    assert main(["analyze", str(bad), str(good), "--out", str(tmp_path / "an")]) == 0
    captured = capsys.readouterr()
    assert f"mpteleop: skipped {bad}: " in captured.err and "internal error" not in captured.err
    assert "1 sessions analysed" in captured.out
    assert main(["analyze", str(bad), "--out", str(tmp_path / "none")]) == 1
    err = capsys.readouterr().err
    assert f"skipped {bad}" in err and "no usable session logs" in err


def test_the_good_log_replays(good):
    assert replay_log(read_session(good)).ok
