import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.app.experiment import (
    Experiment,
    ExperimentConfig,
    ExperimentError,
    plan_trials,
    pooled_report,
)


class Hand:
    def reset(self, *, seed=None):
        self.rng = np.random.default_rng(seed)

    def act(self, t, state):
        return np.array([0.3 * np.sin(2 * t) + 0.05 * self.rng.standard_normal()])


def _cfg(pid, tmp_path, **kw):
    base = {
        "scenarios": ("racetrack",),
        "trials": 2,
        "platform": "kinematic",
        "max_duration": 1.0,
        "questionnaire": "none",
    }
    base.update(kw)
    return ExperimentConfig(pid, out=str(tmp_path), **base)


def test_plan_is_blocks_in_latin_square_order_randomised_within(tmp_path):
    full = plan_trials(ExperimentConfig("P01", out=str(tmp_path)), row=0)
    assert len(full) == 2 * 5 * 3
    blocks = [[p for p in full if p.block == b] for b in (1, 2, 3)]
    assert [b[0].condition for b in blocks] == ["none", "lowpass", "adaptive"]  # row 0
    for b in blocks:
        assert len({p.condition for p in b}) == 1
        cells = sorted((p.scenario, p.trial) for p in b)
        assert cells == sorted((s, k) for s in ("racetrack", "lemniscate") for k in range(5))
    assert [p.number for p in full] == list(range(1, 31))
    again = plan_trials(ExperimentConfig("P01", out=str(tmp_path)), row=0)
    other = plan_trials(ExperimentConfig("P02", out=str(tmp_path)), row=0)
    assert full == again and [(p.scenario, p.trial) for p in full] != [
        (p.scenario, p.trial) for p in other
    ]
    row1 = plan_trials(ExperimentConfig("P01", out=str(tmp_path)), row=1)
    assert [row1[i].condition for i in (0, 10, 20)] == ["lowpass", "adaptive", "none"]
    # the trial seed does not depend on the condition
    seeds = {(p.scenario, p.trial): set() for p in full}
    for p in full:
        seeds[(p.scenario, p.trial)].add(p.seed)
    assert all(len(s) == 1 for s in seeds.values())


def test_practice_trials_open_each_block(tmp_path):
    plan = plan_trials(ExperimentConfig("P01", out=str(tmp_path), practice=1), row=0)
    assert len(plan) == 30 + 3 * 2
    for b in (1, 2, 3):
        block = [p for p in plan if p.block == b]
        assert [p.practice for p in block[:2]] == [True, True]
        assert not any(p.practice for p in block[2:])
    assert plan[0].name == "practice-racetrack-none-00" and plan[0].number == 0


def test_trials_hide_the_condition_resume_and_pool(tmp_path):
    ex = Experiment(_cfg("P01", tmp_path))
    first = ex.pending()
    assert len(first) == 6
    s = ex.new_session(first[0], Hand(), clock="sim")
    s.run()
    assert s.latest.hud["label"] == "trial 1 of 6" and "condition" not in s.latest.hud
    assert first[0].condition not in str(s.latest.hud)
    # a trial stopped before its end is not done and is run again (old log kept aside)
    s2 = ex.new_session(first[1], Hand(), clock="sim")
    s2.start()
    s2.step()
    s2.close()
    again = Experiment(_cfg("P01", tmp_path))
    assert [t.number for t in again.pending()] == [t.number for t in first[1:]]
    for t in again.pending():
        again.new_session(t, Hand(), clock="sim").run()
    assert (tmp_path / "participants" / "P01" / "aborted").is_dir()
    assert Experiment(_cfg("P01", tmp_path)).pending() == []
    p2 = Experiment(_cfg("P02", tmp_path))
    for t in p2.pending():
        p2.new_session(t, Hand(), clock="sim").run()
    result = pooled_report(tmp_path)
    assert len(result.outcomes) == 12 and not result.skipped
    text = result.paths["report"].read_text()
    assert "P01" in text and "P02" in text
    ops = {r["operator"] for r in result.rows}
    assert ops == {"P01", "P02"}
    assert all(np.isfinite(r["steering_entropy"]) for r in result.rows)


def test_other_settings_for_an_existing_participant_are_refused(tmp_path):
    Experiment(_cfg("P01", tmp_path))
    with pytest.raises(ExperimentError, match="already has a plan"):
        Experiment(_cfg("P01", tmp_path, trials=3))
    plan = tmp_path / "participants" / "P01" / "plan.json"
    plan.write_text('{"settings": {}, "trials": []}')  # an older version's plan
    with pytest.raises(ExperimentError, match="without condition blocks"):
        Experiment(_cfg("P01", tmp_path))


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"participant": "bad id!"}, "participant ID"),
        ({"participant": "P1", "scenarios": ("moon",)}, "scenarios"),
        ({"participant": "P1", "trials": 0}, "trials"),
    ],
)
def test_bad_settings(kw, match, tmp_path):
    with pytest.raises(ExperimentError, match=match):
        ExperimentConfig(out=str(tmp_path), **kw)


def test_break_screen_waits_for_a_key(sdl):
    from mpteleop.app.window import message_screen

    sdl.display.set_mode((320, 200))
    sdl.event.post(sdl.event.Event(sdl.KEYDOWN, key=sdl.K_SPACE, mod=0))
    assert message_screen(["trial 1 of 6"], size=(320, 200), timeout=2.0)
    sdl.event.post(sdl.event.Event(sdl.KEYDOWN, key=sdl.K_ESCAPE, mod=0))
    assert not message_screen(["trial 1 of 6"], size=(320, 200), timeout=2.0)
    assert not message_screen(["trial 1 of 6"], size=(320, 200), timeout=0.1)


def test_a_crashed_trial_is_run_again_on_resume(tmp_path):
    ex = Experiment(_cfg("P01", tmp_path))
    first = ex.pending()[0]
    s = ex.new_session(first, Hand(), clock="sim")
    s.start()
    for _ in range(3):
        s.step()
    s._writer.flush()
    s._writer._file.close()  # the process died: only the .partial log is left
    again = Experiment(_cfg("P01", tmp_path))
    assert again.pending()[0] == first  # not done
    again.new_session(first, Hand(), clock="sim").run()
    aborted = list((tmp_path / "participants" / "P01" / "aborted").glob("*.mcap"))
    assert [p.name for p in aborted] == [f"{first.name}.attempt1.mcap"]
    assert Experiment(_cfg("P01", tmp_path)).pending()[0] != first
