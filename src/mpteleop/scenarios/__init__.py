"""Scenarios: track geometry (:class:`Path`), the paper's tracks, and scenario definitions.

- :class:`Path`: immutable polyline with arc-length queries and exact projection.
- Tracks: :func:`racetrack`, :func:`lemniscate` (quadrotor), :func:`circle`,
  :func:`sinusoid` (humanoid; paths only), by name via :func:`get_path`.
- :class:`Scenario` / :func:`get_scenario`: ``"racetrack"`` and ``"lemniscate"``, with
  the lap / time-limit rule applied by :class:`LapTracker`.
"""

from mpteleop.scenarios.path import Path
from mpteleop.scenarios.scenario import SCENARIOS, LapTracker, Scenario, get_scenario
from mpteleop.scenarios.tracks import PATHS, circle, get_path, lemniscate, racetrack, sinusoid

__all__ = [
    "PATHS",
    "SCENARIOS",
    "LapTracker",
    "Path",
    "Scenario",
    "circle",
    "get_path",
    "get_scenario",
    "lemniscate",
    "racetrack",
    "sinusoid",
]
