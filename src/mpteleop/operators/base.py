"""The operator interface: anything that turns observed vehicle states into stick readings.

An operator is the human (or a model of one) plus the input device. It is defined
independently of the assistance and must be identical across the conditions of a study
(no assistance, low-pass filter, adaptive): it sees only the vehicle, never the belief, the
subsampled primitives or the condition's name.

Contract
--------
``reset(*, seed=None)``
    Start a new trial. Randomness must come only from ``numpy.random.Generator`` objects
    created here from ``seed`` via ``numpy.random.SeedSequence`` (Gymnasium-style: two
    operators reset with the same seed give identical readings for identical observations;
    ``seed=None`` keeps an existing generator, or draws fresh entropy on the first reset).
``act(t, state)``
    Called at the stick read rate (10 Hz in the paper's studies), with non-decreasing
    ``t`` (s) and the vehicle state observed at that time. Returns the stick reading as an
    array of shape (q,) in normalised stick units, each in [−1, 1] (q = 1 for the paper's
    yaw-rate-only experiments: stick = ω_cmd / ω_max), or ``None`` when the device gave no
    reading this period (the caller then holds the previous action).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from mpteleop.vehicles.base import VehicleState


@runtime_checkable
class Operator(Protocol):
    """A stick-producing operator; see the module docstring for the contract."""

    def reset(self, *, seed: int | None = None) -> None:
        """Start a new trial; seed all randomness from ``seed``."""
        ...

    def act(self, t: float, state: VehicleState) -> np.ndarray | None:
        """Stick reading (q,) in [−1, 1] at time ``t`` s given the observed ``state``."""
        ...


@runtime_checkable
class PathLike(Protocol):
    """What a path-following operator needs of a path (``mpteleop.scenarios.Path`` fits).

    Arc length ``s`` in m; closed paths wrap ``s``, open ones clamp it.
    """

    closed: bool
    length: float

    def point_at(self, s: np.ndarray | float) -> np.ndarray:
        """Point (3,) m at arc length ``s``."""
        ...

    def project(
        self,
        points: np.ndarray,
        s_hint: np.ndarray | float | None = None,
        window: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Closest arc lengths (T,) and distances (T,) of ``points`` (T, 3)."""
        ...
