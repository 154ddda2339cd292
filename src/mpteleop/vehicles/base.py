"""The vehicle interface: ``reset`` to a start pose, ``step`` along a reference trajectory.

A vehicle is handed the executed trajectory (any
:class:`~mpteleop.primitives.reference.ReferenceTrajectory`: an object with a vectorised
``sample(times)``) and samples it where its controller needs it over the interval it steps.
The flat-output keys, shapes and units are defined once, in
:mod:`mpteleop.primitives.reference`. For tests and analytic references, vehicles also take
a callable ``reference(t) -> one flat-output sample`` or one sample dict (held over the
step); :func:`sample_reference` turns all three into arrays.

A vehicle that executes the primitives' commands but not their positions (a walker takes
one heading command per step and walks where its steps take it) sets the class attribute
``tracks_reference_pose = False``: :class:`~mpteleop.env.TeleopEnv` then re-seats the
executed trajectory at the vehicle's observed pose before every decision
(:meth:`~mpteleop.primitives.trajectory.Trajectory.relocate`), so policies reason from
where the vehicle is. Absent, it is True (the vehicle tracks the reference).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from mpteleop.primitives.reference import FLAT_OUTPUT_KEYS, ReferenceTrajectory

__all__ = [
    "FLAT_OUTPUT_KEYS",
    "Reference",
    "Vehicle",
    "VehicleFailure",
    "VehicleState",
    "sample_reference",
]


class VehicleFailure(RuntimeError):
    """A vehicle left the region where it can go on (e.g. a walking robot fell).

    :class:`~mpteleop.env.TeleopEnv` ends the episode with status ``failed`` and
    ``failure = str(exc)``; ``kind`` names the failure (e.g. ``"fell"``) and ``reason``
    details it.
    """

    def __init__(self, kind: str, reason: str = "") -> None:
        super().__init__(f"{kind}: {reason}" if reason else kind)
        self.kind = kind
        self.reason = reason


#: What a vehicle's ``step`` accepts as its reference.
Reference = ReferenceTrajectory | Callable[[float], Mapping[str, Any]] | Mapping[str, Any]


def sample_reference(reference: Reference, times: list[float]) -> list[Mapping[str, Any]]:
    """One flat-output sample per time in ``times`` (s).

    A trajectory is sampled once, vectorised; a callable is called at each time; a dict is
    repeated (zero-order hold). Values are not checked here (the vehicle checks what it
    uses).
    """
    if isinstance(reference, ReferenceTrajectory) and not isinstance(reference, Mapping):
        s = reference.sample(np.asarray(times, dtype=float))
        return [{k: v[i] for k, v in s.items()} for i in range(len(times))]
    if callable(reference):
        return [reference(t) for t in times]
    return [reference] * len(times)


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
    """Executes a reference trajectory; reports its own diagnostics."""

    def reset(self, position: np.ndarray, yaw: float, *, seed: int | None = None) -> VehicleState:
        """Place the vehicle at rest at ``position`` (3,) m with heading ``yaw`` rad."""
        ...

    def step(self, t: float, dt: float, reference: Reference) -> VehicleState:
        """Advance from ``t`` to ``t + dt`` (s) along ``reference``."""
        ...

    def diagnostics(self) -> dict[str, float]:
        """Vehicle-specific numbers since the reset (tracking error, saturation …)."""
        ...
