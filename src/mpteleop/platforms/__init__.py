"""The registry of platforms: the robots an env can be built for.

``quadrotor`` (RotorPy Crazyflie), ``kinematic`` (state = reference, on the quadrotor's
tracks) and ``humanoid`` (the G1-legged walker). Each is one module of this package
exporting ``PLATFORM`` (a :class:`Platform`); the registry lists the modules.
"""

from __future__ import annotations

from mpteleop.platforms.base import Platform, TrialSignals
from mpteleop.registry import Registry, UnknownNameError

__all__ = [
    "PLATFORMS",
    "Platform",
    "TrialSignals",
    "UnknownNameError",
    "get_platform",
    "live_platform_names",
    "platform_names",
    "platform_of_vehicle",
]

#: Every platform, in the order of help texts.
PLATFORMS: Registry[Platform] = Registry(
    "platform",
    "PLATFORM",
    (
        "mpteleop.platforms.quadrotor",
        "mpteleop.platforms.kinematic",
        "mpteleop.platforms.humanoid",
    ),
)


def get_platform(name: str) -> Platform:
    """The platform called ``name`` (:class:`UnknownNameError` lists the valid ones)."""
    return PLATFORMS.get(name)


def platform_names() -> tuple[str, ...]:
    """The platform names in registry order."""
    return PLATFORMS.names()


def live_platform_names() -> tuple[str, ...]:
    """The platforms the live window and the experiment mode offer."""
    return tuple(p.name for p in PLATFORMS if p.live)


def platform_of_vehicle(vehicle: str) -> tuple[Platform, str]:
    """(platform, model) of a vehicle label of trial records (e.g. ``"biped-full"``)."""
    for p in PLATFORMS:
        for model in p.models:
            if p.vehicle_id(model) == vehicle:
                return p, model
    valid = [p.vehicle_id(m) for p in PLATFORMS for m in p.models]
    raise UnknownNameError(f"unknown vehicle {vehicle!r}; valid: {', '.join(valid)}")
