"""A session drives TeleopEnv; its log replays to identical selections."""

import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra")

from mpteleop.app.replay import replay_log
from mpteleop.app.session import Session, SessionConfig
from mpteleop.logs import TruncatedLogWarning, read_session


class Wobble:
    """A scripted hand: a slow sine with noise, and a 1 s gap (no reading)."""

    def reset(self, *, seed=None):
        self.rng = np.random.default_rng(seed)

    def act(self, t, state):
        if 1.0 < t < 2.0:
            return None
        return np.array([0.4 * np.sin(1.3 * t) + 0.05 * self.rng.standard_normal()])


@pytest.mark.parametrize("condition", ["adaptive", "none"])
def test_logged_session_replays_to_identical_selections(tmp_path, condition):
    cfg = SessionConfig("racetrack", "kinematic", condition, seed=5, max_duration=4.0)
    path = tmp_path / "s.mcap"
    s = Session(cfg, Wobble(), clock="sim", log_path=path)
    s.run()
    assert s.error is None and s.done == "timeout"
    log = read_session(path)
    assert log.outcome["status"] == "timeout" and log.outcome["ticks"] == 40
    assert log.ticks["stale"].any()  # the gap commanded the stop primitive
    assert (log.ticks["index"] == -1).any()
    r = replay_log(log)
    assert r.ok, r.mismatches[:5]
    assert r.n_ticks == 40 and r.n_inputs > 10
    np.testing.assert_array_equal(r.index, log.ticks["index"])
    if condition == "adaptive":
        assert len(log.belief["t"]) > 0 and any(a["weights"].size for a in log.available)
    assert s.latest is not None and s.latest.fan.shape == (101, 12, 2)


def test_replay_detects_a_changed_selection(tmp_path):
    cfg = SessionConfig("racetrack", "kinematic", "none", seed=1, max_duration=2.0)
    path = tmp_path / "s.mcap"
    Session(cfg, Wobble(), clock="sim", log_path=path).run()
    log = read_session(path)
    log.ticks["index"][5] += 1  # as if the log said otherwise
    r = replay_log(log)
    assert not r.ok and r.mismatches[0][:2] == (5, "index")


def test_crashed_session_log_replays_its_complete_part(tmp_path):
    cfg = SessionConfig("racetrack", "kinematic", "none", seed=2, max_duration=3.0)
    path = tmp_path / "s.mcap"
    s = Session(cfg, Wobble(), clock="sim", log_path=path)
    s.start()
    for _ in range(25):
        s.step()
    s._writer.flush()  # the timer's flush, then a "crash": never closed
    with pytest.warns(TruncatedLogWarning):
        log = read_session(f"{path}.partial")
    assert len(log.ticks["t"]) == 25
    assert replay_log(log).ok
    s._writer._file.close()


def test_bad_config_names_the_value():
    with pytest.raises(ValueError, match="unknown scenario 'moon'"):
        SessionConfig(scenario="moon")
    with pytest.raises(ValueError, match="unknown condition"):
        SessionConfig(condition="max")
