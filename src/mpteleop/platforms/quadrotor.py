"""The quadrotor: RotorPy's Crazyflie under a geometric SE(3) controller (``quadrotor`` extra)."""

from __future__ import annotations

from mpteleop.platforms._arcs import OBSTACLE_SCENARIOS, arc_library_text, scenario_library
from mpteleop.platforms.base import Platform

CONTROL_RATE_HZ = 100.0


def build_vehicle(library, model: str):
    """RotorPy Crazyflie (drag on) with the SE(3) controller at 100 Hz."""
    from mpteleop.vehicles.quadrotor import QuadrotorVehicle  # the quadrotor extra

    return QuadrotorVehicle(control_rate_hz=CONTROL_RATE_HZ)


PLATFORM = Platform(
    name="quadrotor",
    summary="RotorPy Crazyflie, SE(3) controller at 100 Hz, flying at 1 m",
    scenarios=("racetrack", "lemniscate"),
    build_library=scenario_library,
    build_vehicle=build_vehicle,
    requires=(("rotorpy", "quadrotor"),),
    vehicle_text=lambda model: (
        f"RotorPy Crazyflie, drag on, SE(3) controller at {CONTROL_RATE_HZ:g} Hz"
    ),
    library_text=arc_library_text,
    quick={"max_duration": 45.0},
    flies=True,
    obstacle_scenarios=OBSTACLE_SCENARIOS,
    footprint_radius=0.1,
    safety_margin=0.1,
)
