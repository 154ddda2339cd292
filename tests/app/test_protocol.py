"""The protocol in one TOML file: Latin square, practice, NASA-TLX, resume, pooled report."""

import itertools
import json

import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.app import tlx
from mpteleop.app.latin import balanced_latin_square
from mpteleop.app.protocol import load_protocol
from mpteleop.cli import main


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_balanced_latin_square(n):
    rows = balanced_latin_square(n)
    assert len(rows) == (2 * n if n % 2 and n > 1 else n)
    for row in rows:
        assert sorted(row) == list(range(n))
    for pos in range(n):  # every condition equally often in every position
        counts = [sum(r[pos] == c for r in rows) for c in range(n)]
        assert len(set(counts)) == 1
    pairs = [(r[i], r[i + 1]) for r in rows for i in range(n - 1)]
    want = [(a, b) for a, b in itertools.permutations(range(n), 2)]
    assert all(pairs.count(p) == pairs.count(want[0]) for p in want)  # carry-over balanced


PROTOCOL = """
[study]
out = "study"
platform = "kinematic"
seed = 3
participants = ["P1", "P2"]

[protocol]
scenarios = ["racetrack"]
conditions = ["none", "adaptive"]
trials = 1
practice = 1
max_duration = 0.3

[questionnaire]
kind = "nasa-tlx"
entry = "terminal"
"""


def test_a_short_protocol_with_questionnaires_a_resume_and_the_pooled_report(
    tmp_path, sdl, capsys, monkeypatch
):
    import mpteleop.cli.experiment as live_cli
    from mpteleop.app import window

    proto = tmp_path / "study.toml"
    proto.write_text(PROTOCOL)
    screens = []

    def press(lines, device=None, size=None, timeout=None, *, min_wait=0.0):
        screens.append(lines[0])
        return not (stop_at and len(screens) == stop_at)

    answers = iter([])
    monkeypatch.setattr(window, "message_screen", press)
    monkeypatch.setattr(live_cli, "END_PAUSE_S", 0.0)
    monkeypatch.setattr("builtins.input", lambda prompt="": next(answers))
    args = ["experiment", "--protocol", str(proto), "--device", "keyboard", "--size", "320x200"]
    # P1: practice, trial 1, questionnaire; Esc at block 2's first screen
    stop_at = 3
    answers = iter(["50", "oops", "20", "35", "40", "65", "10"])  # a bad answer is asked again
    assert main([*args, "--participant", "P1"]) == 0
    out = capsys.readouterr().out
    assert "stopped; run the same command again to resume" in out
    assert screens[:2] == ["practice (part 1 of 2) - racetrack", "trial 1 of 2 - racetrack"]
    folder = tmp_path / "study" / "participants" / "P1"
    (rating,) = (folder / "tlx").glob("*.json")
    stored = json.loads(rating.read_text())
    assert stored["scales"]["physical"] == 20 and stored["condition"] == "none"
    assert stored["raw_tlx"] == pytest.approx((50 + 20 + 35 + 40 + 65 + 10) / 6)
    # resume: block 2 (its practice, its trial, its questionnaire)
    screens.clear()
    stop_at = 0
    answers = iter(["30"] * 6)
    assert main([*args, "--participant", "P1"]) == 0
    out = capsys.readouterr().out
    assert "1 of 2 trials done" in out and screens[0] == "practice (part 2 of 2) - racetrack"
    assert len(list((folder / "tlx").glob("*.json"))) == 2
    assert len(list((folder / "practice").glob("*.mcap"))) == 2
    # P2 takes the second row of the square: adaptive first
    answers = iter(["70"] * 6 + ["40"] * 6)
    assert main([*args, "--participant", "P2", "--experimenter-view"]) == 0
    out = capsys.readouterr().out
    assert "order row 1: adaptive, none" in out and "condition adaptive" in out
    plan = json.loads((tmp_path / "study" / "participants" / "P2" / "plan.json").read_text())
    assert plan["block_order"] == ["adaptive", "none"]
    report = (tmp_path / "study" / "report" / "report.md").read_text()
    assert "P1, P2" in report and "adaptive − none" in report
    assert "workload, raw NASA-TLX" in report and "| **all 2** |" in report
    assert "study.json" not in report
    tlx_csv = (tmp_path / "study" / "report" / "tlx.csv").read_text().splitlines()
    assert len(tlx_csv) == 1 + 4
    # a participant not in the protocol is refused in one line
    assert main([*args, "--participant", "P9"]) == 2
    assert "not in the protocol's participants (P1, P2)" in capsys.readouterr().err


def test_the_window_questionnaire_reads_keys(sdl):
    sdl.display.set_mode((320, 200))
    for key in (
        [sdl.K_RIGHT, sdl.K_RETURN] + [sdl.K_LEFT, sdl.K_LEFT, sdl.K_RETURN] + [sdl.K_RETURN] * 4
    ):
        sdl.event.post(sdl.event.Event(sdl.KEYDOWN, key=key, mod=0))
    got = tlx.ask_window("P1", "none", 1, size=(320, 200), timeout=5.0)
    assert got.scales["mental"] == 55 and got.scales["physical"] == 40
    assert got.scales["frustration"] == 50 and got.entry == "window"
    sdl.event.post(sdl.event.Event(sdl.KEYDOWN, key=sdl.K_ESCAPE, mod=0))
    with pytest.raises(tlx.QuestionnaireStopped):
        tlx.ask_window("P1", "none", 1, size=(320, 200), timeout=5.0)


BAD = {
    "malformed": ("[study\n", "not valid TOML"),
    "unknown-key": ("[protocol]\ntrails = 5", "[protocol]: unknown key(s) trails"),
    "trials": ("[protocol]\ntrials = 0", "trials: expected an integer >= 1"),
    "condition": ("[protocol]\nconditions = ['max']", "conditions: 'max'"),
    "twice": ("[study]\nparticipants = ['P1', 'P1']", "an ID is listed twice"),
    "entry": ("[questionnaire]\nentry = 'paper'", "entry: 'paper'; valid: window, terminal"),
}


@pytest.mark.parametrize("text, message", BAD.values(), ids=BAD.keys())
def test_a_bad_protocol_file_is_one_line(tmp_path, capsys, text, message):
    proto = tmp_path / "bad.toml"
    proto.write_text(text)
    rc = main(["experiment", "--protocol", str(proto), "--participant", "P1"])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and "bad.toml" in err and err.count("\n") <= 2


def test_protocol_defaults_are_the_papers(tmp_path):
    proto = tmp_path / "p.toml"
    proto.write_text("")
    assert load_protocol(proto) == {}
