"""The forward-arc library of the quadrotor scenarios (shared by the arc platforms)."""

from __future__ import annotations

from mpteleop.primitives import ForwardArcLibrary, air_library
from mpteleop.scenarios.scenario import Scenario

#: The worlds with obstacles the arc platforms run.
OBSTACLE_SCENARIOS = ("forest", "forest-tight", "warehouse", "warehouse-tight")


def scenario_library(scenario: Scenario) -> ForwardArcLibrary:
    """101 ω primitives (Table 4, [−3, 3] rad/s) at the scenario's v_x, with v_z = 0."""
    return air_library(channels=("omega",), fixed={"v_x": scenario.forward_speed, "v_z": 0.0})


def arc_library_text(library) -> str:
    """What a report says of an arc library: its size, axis and fixed speed."""
    grid = library.space.grids[0]
    return (
        f"{library.size} {grid.name} primitives in [{grid.low:g}, {grid.high:g}] {grid.unit}"
        f" at v_x = {library.fixed['v_x']:g} m/s"
    )
