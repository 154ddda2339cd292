"""The vehicle interface: ``reset`` to a start pose, ``step`` towards a flat-output reference.

A reference ("flat output", RotorPy's naming) is a dict of NumPy arrays in the world frame:

=========== ======= ====== =============================================
key         shape   unit   meaning
=========== ======= ====== =============================================
``x``       (3,)    m      position
``x_dot``   (3,)    m/s    velocity
``x_ddot``  (3,)    m/s²   acceleration
``x_dddot`` (3,)    m/s³   jerk
``x_ddddot``(3,)    m/s⁴   snap
``yaw``     ()      rad    yaw (= heading for forward-arc primitives)
``yaw_dot`` ()      rad/s  yaw rate
``yaw_ddot``()      rad/s² yaw acceleration
=========== ======= ====== =============================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

FLAT_OUTPUT_KEYS = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot", "yaw", "yaw_dot", "yaw_ddot")


@dataclass(frozen=True)
class VehicleState:
    """What an observer (operator, intent model) sees of a vehicle at time ``t``.

    Attributes
    ----------
    t : float
        Time, s.
    position : ndarray of shape (3,)
        World-frame position, m.
    velocity : ndarray of shape (3,)
        World-frame velocity, m/s.
    yaw : float
        Heading / yaw angle, rad (not wrapped).
    yaw_rate : float
        rad/s.
    extra : dict
        Vehicle-specific signals (e.g. rotor speeds, attitude quaternion).
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    yaw: float
    yaw_rate: float
    extra: dict = field(default_factory=dict)


@runtime_checkable
class Vehicle(Protocol):
    """Executes a flat-output reference; see the module docstring for the dict layout."""

    def reset(self, position: np.ndarray, yaw: float, *, seed: int | None = None) -> VehicleState:
        """Place the vehicle at rest at ``position`` (3,) m with heading ``yaw`` rad."""
        ...

    def step(self, t: float, dt: float, reference: dict[str, np.ndarray]) -> VehicleState:
        """Advance from ``t`` to ``t + dt`` (s) tracking ``reference`` (evaluated at ``t``)."""
        ...
