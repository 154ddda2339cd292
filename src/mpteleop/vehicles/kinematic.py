"""A kinematic vehicle: it is exactly where the reference says (perfect tracking)."""

from __future__ import annotations

import numpy as np

from mpteleop.vehicles.base import Reference, VehicleState, sample_reference


class KinematicVehicle:
    """Executes the selected primitives exactly: its state is the reference itself.

    Use it for fast studies and tests. ``reference`` is the executed trajectory (sampled at
    ``t + dt``: the state after the step), a callable ``reference(t) -> flat-output dict``
    (evaluated at ``t + dt``) or a flat-output dict already evaluated at ``t + dt``. Ground
    robots and quadrotors alike (the reference is 3-D; ground robots keep z constant).
    """

    def __init__(self) -> None:
        self._state: VehicleState | None = None

    @property
    def state(self) -> VehicleState:
        """The current state (RuntimeError before :meth:`reset`)."""
        if self._state is None:
            raise RuntimeError("call reset() before using the vehicle")
        return self._state

    def reset(self, position: np.ndarray, yaw: float, *, seed: int | None = None) -> VehicleState:
        """Place the vehicle at rest at ``position`` (3,) m with heading ``yaw`` rad, t = 0.

        Returns the initial state; ``seed`` is unused (nothing is random).
        """
        position = np.asarray(position, dtype=float).reshape(3)
        if not np.all(np.isfinite(position)) or not np.isfinite(yaw):
            raise ValueError("start position and yaw must be finite")
        self._state = VehicleState(0.0, position.copy(), np.zeros(3), float(yaw), 0.0)
        return self._state

    def step(self, t: float, dt: float, reference: Reference) -> VehicleState:
        """Jump to the reference at ``t + dt``."""
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        (sample,) = sample_reference(reference, [t + dt])
        self._state = VehicleState(
            t + dt,
            np.array(sample["x"], dtype=float),
            np.array(sample["x_dot"], dtype=float),
            float(sample["yaw"]),
            float(sample["yaw_dot"]),
        )
        return self._state

    def diagnostics(self) -> dict[str, float]:
        """Perfect tracking by construction: zero error, no saturation."""
        return {"tracking_rms_m": 0.0, "tracking_max_m": 0.0, "saturated_steps": 0}
