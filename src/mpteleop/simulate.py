"""Closed-loop simulation: operator → loop → reference trajectory → vehicle.

The operator is read at the loop's input rate; the vehicle is stepped at the control rate
on the reference trajectory (evaluated where the vehicle needs it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mpteleop.primitives.kinematics import MotionState
from mpteleop.teleop import TeleopLoop


@dataclass
class SimulationLog:
    """Signals of a closed-loop run.

    Attributes
    ----------
    t : ndarray (S,)
        Vehicle sample times (control rate), s.
    position : ndarray (S, 3)
        Vehicle positions, m.
    yaw : ndarray (S,)
        Vehicle yaw, rad.
    reference : ndarray (S, 3)
        Reference positions at the same times, m.
    loop : dict
        :meth:`TeleopLoop.log` of the input ticks.
    stopped_early : bool
        Whether ``done`` ended the run before ``duration``.
    """

    t: np.ndarray
    position: np.ndarray
    yaw: np.ndarray
    reference: np.ndarray
    loop: dict
    stopped_early: bool


def run_closed_loop(
    loop: TeleopLoop,
    vehicle,
    read_stick: Callable[[float, object], np.ndarray | None],
    start: MotionState,
    duration: float,
    control_rate_hz: float = 100.0,
    seed: int | None = None,
    done: Callable[[float, object], bool] | None = None,
) -> SimulationLog:
    """Run ``duration`` s; ``read_stick(t, vehicle_state)`` is called at the input rate.

    ``done(t, vehicle_state)`` may end the run early (checked at input ticks).
    """
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0 s, got {duration}")
    ratio = control_rate_hz / loop.config.input_rate_hz
    sub = int(round(ratio))
    if sub < 1 or abs(ratio - sub) > 1e-9:
        raise ValueError("control_rate_hz must be an integer multiple of the input rate")
    dt = 1.0 / control_rate_hz
    loop.reset(start, seed=seed)
    vstate = vehicle.reset(start.position, start.yaw, seed=seed)
    traj = loop.trajectory
    n_ticks = int(np.ceil(duration * loop.config.input_rate_hz - 1e-9))
    ts, pos, yaw, ref = [], [], [], []
    stopped = False
    step = 0
    for tick in range(n_ticks):
        t = start.t + tick / loop.config.input_rate_hz
        if done is not None and done(t, vstate):
            stopped = True
            break
        loop.step(t, read_stick(t, vstate), vstate)
        for _ in range(sub):
            tc = start.t + step * dt
            vstate = vehicle.step(tc, dt, traj.flat_output)
            step += 1
            ts.append(tc + dt)
            pos.append(vstate.position)
            yaw.append(vstate.yaw)
            ref.append(traj.flat_output(tc + dt)["x"])
    return SimulationLog(
        np.array(ts),
        np.array(pos).reshape(-1, 3),
        np.array(yaw),
        np.array(ref).reshape(-1, 3),
        loop.log(),
        stopped,
    )
