"""A vehicle for the environment that reports the robot's odometry (dead reckoning without).

The node feeds every ``nav_msgs/Odometry`` message to :meth:`OdometryVehicle.observe`;
the environment steps the vehicle as any other (:class:`mpteleop.vehicles.base.Vehicle`).
While odometry is fresh (younger than ``timeout_s`` by the node's clock) the observed
state is the robot's; otherwise it is *dead reckoning*: the executed primitive itself,
as a kinematic vehicle would follow it. The environment's world frame is the odometry
frame: the node starts each episode at the robot's odometry pose.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mpteleop.vehicles.base import Reference, VehicleState, sample_reference


class OdometryVehicle:
    """Vehicle protocol over odometry messages.

    Parameters
    ----------
    clock : callable () -> float
        The node's clock, s (odometry age is measured on it at reception, so robots whose
        stamps come from another clock still work).
    timeout_s : float, default=0.5
        Odometry older than this is not used, s.
    """

    def __init__(self, clock: Callable[[], float], timeout_s: float = 0.5) -> None:
        if not (np.isfinite(timeout_s) and timeout_s > 0):
            raise ValueError(f"timeout_s must be > 0, got {timeout_s}")
        self.clock = clock
        self.timeout_s = float(timeout_s)
        self._odom: tuple[float, np.ndarray, float, np.ndarray, float] | None = None
        self._state: VehicleState | None = None
        self.n_odometry = 0
        self.n_dead_reckoning = 0
        self.source = "none"

    def observe(
        self, position: np.ndarray, yaw: float, velocity_body: np.ndarray, yaw_rate: float
    ) -> None:
        """Record one odometry message, received now.

        Parameters
        ----------
        position : ndarray of shape (3,)
            World position, m.
        yaw : float
            Heading, rad.
        velocity_body : ndarray of shape (3,)
            Body-frame linear velocity, m/s.
        yaw_rate : float
            rad/s.
        """
        self._odom = (
            self.clock(),
            np.asarray(position, dtype=float).reshape(3).copy(),
            float(yaw),
            np.asarray(velocity_body, dtype=float).reshape(3).copy(),
            float(yaw_rate),
        )

    def odometry_age(self) -> float:
        """Seconds since the last odometry message (inf if none)."""
        return np.inf if self._odom is None else self.clock() - self._odom[0]

    def latest_pose(self) -> tuple[np.ndarray, float] | None:
        """The robot's position (3,) and yaw from fresh odometry, or None."""
        if self._odom is None or self.odometry_age() > self.timeout_s:
            return None
        return self._odom[1].copy(), self._odom[2]

    def _odometry_state(self, t: float) -> VehicleState | None:
        if self._odom is None or self.odometry_age() > self.timeout_s:
            return None
        _, position, yaw, v_body, yaw_rate = self._odom
        c, s = np.cos(yaw), np.sin(yaw)
        velocity = np.array(
            [c * v_body[0] - s * v_body[1], s * v_body[0] + c * v_body[1], v_body[2]]
        )
        return VehicleState(t, position.copy(), velocity, yaw, yaw_rate, {"source": 1.0})

    def reset(self, position: np.ndarray, yaw: float, *, seed: int | None = None) -> VehicleState:
        """Start at ``position`` (3,) m and ``yaw`` rad (the odometry's state if fresh)."""
        position = np.asarray(position, dtype=float).reshape(3)
        if not (np.all(np.isfinite(position)) and np.isfinite(yaw)):
            raise ValueError("start position and yaw must be finite")
        self._state = self._odometry_state(0.0) or VehicleState(
            0.0, position.copy(), np.zeros(3), float(yaw), 0.0, {"source": 0.0}
        )
        return self._state

    def step(self, t: float, dt: float, reference: Reference) -> VehicleState:
        """State at ``t + dt``: the odometry if fresh, else the reference there."""
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        state = self._odometry_state(t + dt)
        if state is None:
            (ref,) = sample_reference(reference, [t + dt])
            state = VehicleState(
                t + dt,
                np.array(ref["x"], dtype=float),
                np.array(ref["x_dot"], dtype=float),
                float(ref["yaw"]),
                float(ref["yaw_dot"]),
                {"source": 0.0},
            )
            self.n_dead_reckoning += 1
            self.source = "dead reckoning"
        else:
            self.n_odometry += 1
            self.source = "odometry"
        self._state = state
        return state

    def diagnostics(self) -> dict[str, float]:
        """Steps on odometry and on dead reckoning, and the odometry age (s)."""
        return {
            "odometry_steps": float(self.n_odometry),
            "dead_reckoning_steps": float(self.n_dead_reckoning),
            "odometry_age_s": float(self.odometry_age()),
        }
