"""The one closed loop (:class:`TeleopEnv`), its clocks, and thin drivers over it."""

from mpteleop.env.clock import Clock, SimClock, WallClock, make_clock
from mpteleop.env.core import SEED_NAMES, TeleopEnv, child_seeds
from mpteleop.env.episode import (
    EpisodeRecorder,
    IntentRecordingOperator,
    ScriptedOperator,
    run_episode,
)

__all__ = [
    "SEED_NAMES",
    "Clock",
    "EpisodeRecorder",
    "IntentRecordingOperator",
    "ScriptedOperator",
    "SimClock",
    "TeleopEnv",
    "WallClock",
    "child_seeds",
    "make_clock",
    "run_episode",
]
