"""Vehicles that execute a reference trajectory built from motion primitives."""

from mpteleop.vehicles.base import FLAT_OUTPUT_KEYS, Vehicle, VehicleState
from mpteleop.vehicles.kinematic import KinematicVehicle
from mpteleop.vehicles.quadrotor import QuadrotorConfig, QuadrotorVehicle, TrackingSummary

__all__ = [
    "FLAT_OUTPUT_KEYS",
    "KinematicVehicle",
    "QuadrotorConfig",
    "QuadrotorVehicle",
    "TrackingSummary",
    "Vehicle",
    "VehicleState",
]
