"""Re-running a logged session from its logged readings, and checking its selections.

The session's env is rebuilt from the log's description (scenario, vehicle, condition,
seed, time limit) with the simulated clock, driven by the readings the loop was given
(``/teleop/tick``: float64, exact; ``None`` where there was none), and every tick's
executed library index, new-input flag and stop flag is compared with the log.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpteleop.app.session import SessionConfig, build_env

__all__ = ["LoggedReadings", "ReplayResult", "replay_log"]


class LoggedReadings:
    """An operator that returns the logged readings in order (None past the end)."""

    def __init__(self, readings: list[np.ndarray | None]) -> None:
        self.readings = list(readings)
        self._k = 0

    def reset(self, *, seed: int | None = None) -> None:
        """Back to the first reading."""
        self._k = 0

    def act(self, t: float, state) -> np.ndarray | None:
        """The next logged reading."""
        if self._k >= len(self.readings):
            return None
        r = self.readings[self._k]
        self._k += 1
        return None if r is None else r.copy()


@dataclass(frozen=True)
class ReplayResult:
    """Outcome of a replay.

    Attributes
    ----------
    n_ticks : int
        Ticks replayed (= ticks logged).
    n_inputs : int
        New inputs among them.
    mismatches : list of tuple
        ``(tick, what, logged, replayed)`` for every tick that differs.
    index : ndarray (T,)
        Replayed executed library indices.
    """

    n_ticks: int
    n_inputs: int
    mismatches: list
    index: np.ndarray

    @property
    def ok(self) -> bool:
        """Whether every logged selection was reproduced."""
        return not self.mismatches


def replay_log(log) -> ReplayResult:
    """Replay a :class:`~mpteleop.logs.SessionLog`; see the module docstring."""
    config = SessionConfig.from_log(log)
    env = build_env(config, clock="sim")
    operator = LoggedReadings(log.readings())
    ticks = log.ticks
    n = len(ticks["t"])
    env.reset(seed=config.seed)
    operator.reset(seed=env.seeds["operator"])
    index = np.empty(n, dtype=int)
    mismatches = []
    for k in range(n):
        reading = operator.act(env.time, env.state)
        _, _, terminated, truncated, info = env.step(reading)
        rec = info["record"]
        index[k] = rec.index
        for what, logged, got in (
            ("t", float(ticks["t"][k]), float(info["t"])),
            ("index", int(ticks["index"][k]), int(rec.index)),
            ("new_input", bool(ticks["new_input"][k]), bool(rec.new_input)),
            ("stale", bool(ticks["stale"][k]), bool(rec.stale)),
        ):
            if (what == "t" and abs(logged - got) > 1e-9) or (what != "t" and logged != got):
                mismatches.append((k, what, logged, got))
        if (terminated or truncated) and k < n - 1:
            mismatches.append((k, "ended", "running", info["status"].value))
            index = index[: k + 1]
            break
    return ReplayResult(n, int(ticks["new_input"].sum()), mismatches, index)
