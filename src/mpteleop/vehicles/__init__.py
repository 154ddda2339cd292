"""Vehicles that execute a reference trajectory built from motion primitives."""

from mpteleop.vehicles.base import FLAT_OUTPUT_KEYS, Vehicle, VehicleState
from mpteleop.vehicles.kinematic import KinematicVehicle

__all__ = ["FLAT_OUTPUT_KEYS", "KinematicVehicle", "Vehicle", "VehicleState"]
