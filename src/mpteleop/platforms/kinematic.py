"""The kinematic vehicle: its state is the reference (fast; smoke runs and ground robots)."""

from __future__ import annotations

from mpteleop.platforms._arcs import OBSTACLE_SCENARIOS, arc_library_text, scenario_library
from mpteleop.platforms.base import Platform
from mpteleop.vehicles.kinematic import KinematicVehicle

PLATFORM = Platform(
    name="kinematic",
    summary="kinematic vehicle (state = reference) on the quadrotor's tracks; fast",
    scenarios=("racetrack", "lemniscate"),
    build_library=scenario_library,
    build_vehicle=lambda library, model: KinematicVehicle(),
    vehicle_text=lambda model: "kinematic: state = reference",
    library_text=arc_library_text,
    study_out="mpteleop-out/study-kinematic",
    quick={"max_duration": 45.0},
    obstacle_scenarios=OBSTACLE_SCENARIOS,
    footprint_radius=0.2,
    safety_margin=0.05,
)
