"""`TeleopEnv`: the one closed loop, in the Gymnasium shape.

One :meth:`TeleopEnv.step` is one input tick (``1 / input_rate_hz``, 0.1 s by default):

1. the clock lets the tick run (simulated time: at once; wall time: at its deadline);
2. the reading goes through the :class:`~mpteleop.teleop.TeleopLoop` (policy, primitive
   switch, bad-input rules, stale-input stop);
3. the vehicle is stepped over ``[t, t + tick)`` on the executed trajectory;
4. the scenario's lap rule decides *terminated* (task done) and its time limit
   *truncated*; a diverging vehicle (``FloatingPointError``) or one that raises
   :class:`~mpteleop.vehicles.base.VehicleFailure` (a walker that fell) terminates the
   episode with status ``failed`` and the message in ``info["failure"]``.

A driver whose input arrives as events (the ROS 2 node) passes the event's time:
``step(reading, t=t_event)`` runs the tick at ``t_event`` (not before the previous tick)
instead of at :attr:`TeleopEnv.time`; the next tick's time is then ``t_event + tick``.
The loop's rate bound still keeps new inputs ``1 / input_rate_hz`` apart. The vehicle
continues from where the previous tick left it (:attr:`TeleopEnv.time` before the call) to
``t_event + tick``; when ``t_event`` is earlier than that, the vehicle already executed
the stretch after ``t_event`` on the previous plan, as a moving robot does.

Every driver is a few lines over this object: the study trial, the probe, the operator
plausibility check, the live window and the ROS 2 node::

    obs, info = env.reset(seed=seed)
    operator.reset(seed=env.seeds["operator"])
    while True:
        reading = operator.act(env.time, env.state)
        obs, reward, terminated, truncated, info = env.step(reading)
        if terminated or truncated:
            break

Seeding
-------
``reset(seed=s)`` spawns three child seeds from ``numpy.random.SeedSequence(s)``, named
``operator``, ``vehicle`` and ``policy`` in that order (:attr:`TeleopEnv.seeds`). The env
seeds the vehicle and the policy; the driver seeds the operator. The study's trial seed
does not depend on the condition, so all conditions of a trial see the same operator noise.

Observation (what an operator may see)
--------------------------------------
=================== ======= ====== ============================================
key                 shape   unit   meaning
=================== ======= ====== ============================================
``position``        (3,)    m      vehicle position, world frame
``velocity``        (3,)    m/s    vehicle velocity, world frame
``yaw``             (1,)    rad    heading (not wrapped)
``yaw_rate``        (1,)    rad/s  heading rate
``path_ahead``      (P, 2)  m      only when the scenario shows its path
                                   (``path_known``): P points of the path
                                   ahead, every ``path_spacing`` m from the
                                   vehicle's progress, in the body frame (x
                                   forward, y left)
``clearance_patch`` (N, N)  m      only when the scenario has a world: the
                                   map's clearance at N × N body-frame points
                                   around the vehicle (:mod:`mpteleop.env.patch`)
=================== ======= ====== ============================================

Reward: minus the vehicle's distance to the scenario path after the tick, m (0 without a
scenario). It is a convenience for learning; the study's metrics do not use it.

Contacts
--------
With a world and a ``footprint_radius``, the footprint disc is checked against the true
shapes after every tick (and at the reset): ``info["collided"]`` says whether it overlaps
one, ``info["collisions"]`` counts the contacts so far (starts of runs of overlapping
ticks, as :func:`mpteleop.metrics.obstacles.collision_metrics` counts them).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from mpteleop.assist.base import AssistPolicy
from mpteleop.env import patch as _patch
from mpteleop.env.clock import Clock, make_clock
from mpteleop.metrics import TrialStatus
from mpteleop.primitives.kinematics import MotionState
from mpteleop.primitives.library import PrimitiveLibrary
from mpteleop.primitives.trajectory import Trajectory
from mpteleop.scenarios.scenario import LapTracker, Scenario
from mpteleop.teleop import LoopConfig, StepRecord, TeleopLoop
from mpteleop.vehicles.base import Vehicle, VehicleFailure, VehicleState

#: Names of the child seeds spawned by :meth:`TeleopEnv.reset`, in spawn order.
SEED_NAMES = ("operator", "vehicle", "policy")


def child_seeds(seed: int | None) -> dict[str, int]:
    """The operator, vehicle and policy seeds spawned from ``seed`` (None: fresh entropy)."""
    kids = np.random.SeedSequence(seed).spawn(len(SEED_NAMES))
    return {n: int(k.generate_state(1)[0]) for n, k in zip(SEED_NAMES, kids, strict=True)}


class TeleopEnv:
    """Operator reading → loop → trajectory → vehicle → lap rule, one input tick per step.

    Parameters
    ----------
    library : PrimitiveLibrary
        The primitive library the policy selects from.
    policy : AssistPolicy
        ``direct``, ``lowpass``, ``adaptive`` or any policy of the protocol.
    vehicle : Vehicle
        Executes the trajectory (kinematic, quadrotor, …).
    scenario : Scenario, optional
        Start pose, path, lap rule and time limit. None: free driving from the origin (or
        ``options["start"]``), never terminated, truncated only at ``max_duration``.
    loop_config : LoopConfig, optional
        Input rate bound (the tick rate), stale-input timeout, change threshold.
    clock : {"sim", "wall"} or Clock, default="sim"
        Simulated time (as fast as possible) or wall time (sleep to each tick, report
        overruns in ``info["timing"]["overrun_s"]``).
    max_duration : float, optional
        Time limit, s; None: the scenario's (none without a scenario).
    record_candidates : bool, default=False
        Keep each step's candidate indices in the step records.
    path_points : int, default=8
        P, points of ``path_ahead`` in the observation.
    path_spacing : float, default=0.5
        Spacing of ``path_ahead`` along the path, m.
    footprint_radius : float or None, default=None
        Radius of the disc checked against the world's shapes for contacts, m (None: no
        contacts are checked; :func:`~mpteleop.env.factory.build_env` gives the
        platform's).
    patch_points : int, default=16
        N, points along each side of ``clearance_patch``.
    patch_size : float, default=4.0
        Side of ``clearance_patch``'s square, m.

    Attributes
    ----------
    time : float
        Time of the next tick, s; the operator reads :attr:`state` observed then.
    state : VehicleState
        Vehicle state at :attr:`time`.
    seeds : dict
        Child seeds of the last reset (see the module docstring).
    status : TrialStatus or None
        How the episode ended (None while it runs).
    collisions : int
        Contacts with the world's shapes so far (see the module docstring).
    """

    def __init__(
        self,
        library: PrimitiveLibrary,
        policy: AssistPolicy,
        vehicle: Vehicle,
        scenario: Scenario | None = None,
        *,
        loop_config: LoopConfig | None = None,
        clock: str | Clock = "sim",
        max_duration: float | None = None,
        record_candidates: bool = False,
        path_points: int = 8,
        path_spacing: float = 0.5,
        footprint_radius: float | None = None,
        patch_points: int = _patch.PATCH_POINTS,
        patch_size: float = _patch.PATCH_SIZE,
    ) -> None:
        if max_duration is not None and not (math.isfinite(max_duration) and max_duration > 0):
            raise ValueError(f"max_duration must be > 0 s, got {max_duration!r}")
        if int(path_points) != path_points or path_points < 1:
            raise ValueError(f"path_points must be a positive integer, got {path_points!r}")
        if not (math.isfinite(path_spacing) and path_spacing > 0):
            raise ValueError(f"path_spacing must be > 0 m, got {path_spacing!r}")
        r = footprint_radius
        if r is not None and not (math.isfinite(r) and r >= 0):
            raise ValueError(f"footprint_radius must be >= 0 m or None, got {r!r}")
        self.library = library
        self.policy = policy
        self.vehicle = vehicle
        self.scenario = scenario
        self.loop = TeleopLoop(library, policy, loop_config, record_candidates=record_candidates)
        self.clock = make_clock(clock)
        limit = max_duration
        if limit is None and scenario is not None:
            limit = scenario.max_duration
        self.max_duration: float | None = None if limit is None else float(limit)
        self.path_points = int(path_points)
        self.path_spacing = float(path_spacing)
        self.tick = 1.0 / self.loop.config.input_rate_hz
        self.shows_path = scenario is not None and scenario.path_known
        self.world = scenario.world if scenario is not None else None
        self.map = scenario.map if scenario is not None else None
        self.shows_map = self.map is not None
        self.footprint_radius = None if r is None else float(r)
        self.patch = _patch.patch_points(patch_points, patch_size)  # (N, N, 2) body frame, m
        self.patch.setflags(write=False)
        self.collisions = 0
        self.collided = False
        self.tracker: LapTracker | None = None
        self.status: TrialStatus | None = None
        self.failure = ""
        self.seeds: dict[str, int] = {}
        self._state: VehicleState | None = None
        self._k = 0
        self._anchor: tuple[float, int] = (0.0, 0)  # (time, tick count) of the tick grid
        self._evented = False  # a tick ran at an event's time since the reset
        self._last_t = -math.inf

    # ------------------------------------------------------------------ episode

    @property
    def trajectory(self) -> Trajectory:
        """The executed trajectory of the episode."""
        if self.loop.trajectory is None:
            raise RuntimeError("call reset() before using the env")
        return self.loop.trajectory

    @property
    def state(self) -> VehicleState:
        """Vehicle state observed at :attr:`time`."""
        if self._state is None:
            raise RuntimeError("call reset() before using the env")
        return self._state

    @property
    def time(self) -> float:
        """Time of the next tick, s: ``start.t + k · tick``.

        After an event tick at ``t_event`` the grid restarts there: ``t_event + tick``.
        """
        if self._state is None:
            raise RuntimeError("call reset() before using the env")
        t_anchor, k_anchor = self._anchor
        return t_anchor + (self._k - k_anchor) * self.tick

    @property
    def n_ticks(self) -> int:
        """Ticks stepped since the reset."""
        return self._k

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode.

        Parameters
        ----------
        seed : int, optional
            Episode seed; the child seeds are in :attr:`seeds`.
        options : dict, optional
            ``"start"``: a :class:`MotionState` to start from (default: at rest at the
            scenario's start pose, or at the origin heading +x without a scenario).
            ``"keep_policy"``: True keeps the policy's learnt state (a policy with a
            ``resume`` method; :meth:`mpteleop.teleop.TeleopLoop.reset`).

        Returns
        -------
        observation : dict
        info : dict
            ``t``, ``state``, ``seeds``.
        """
        options = dict(options or {})
        unknown = set(options) - {"start", "keep_policy"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; valid: ['keep_policy', 'start']"
            )
        keep_policy = options.get("keep_policy", False)
        if not isinstance(keep_policy, bool):
            raise ValueError(f"options['keep_policy'] must be a bool, got {keep_policy!r}")
        start = options.get("start")
        if start is None:
            if self.scenario is not None:
                start = MotionState.at_rest(self.scenario.start_position, self.scenario.start_yaw)
            else:
                start = MotionState.at_rest()
        elif not isinstance(start, MotionState):
            raise ValueError(f"options['start'] must be a MotionState, got {type(start).__name__}")
        self.seeds = child_seeds(seed)
        self._start = start
        self._k = 0
        self._anchor, self._evented = (start.t, 0), False
        self._last_t = -math.inf
        self.status = None
        self.failure = ""
        self.loop.reset(start, seed=self.seeds["policy"], keep_policy=keep_policy)
        self._state = self.vehicle.reset(start.position, start.yaw, seed=self.seeds["vehicle"])
        self.tracker = self.scenario.lap_tracker() if self.scenario is not None else None
        self._max_ticks = (
            math.ceil(self.max_duration * self.loop.config.input_rate_hz - 1e-9) + 1
            if self.max_duration is not None
            else None
        )
        self.clock.start(start.t)
        self.collided = self._in_contact(self._state)
        self.collisions = int(self.collided)
        info = {"t": start.t, "state": self._state, "seeds": dict(self.seeds)}
        return self._observation(), info

    def wait_for_tick(self) -> float:
        """Block until the next tick may run (wall clock); returns the overrun, s.

        :meth:`step` calls it too; a driver that reads a device calls it first so the
        reading is fresh when the tick runs.
        """
        return self.clock.wait_until(self.time)

    def step(
        self, reading: np.ndarray | None, *, t: float | None = None
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Run one input tick with the operator's ``reading`` (q,) stick units, or None.

        Parameters
        ----------
        reading : ndarray of shape (q,) or None
        t : float, optional
            Run the tick at this episode time, s (an input event), not at :attr:`time`:
            finite and not before the previous tick's time. None: at :attr:`time`.

        Returns
        -------
        observation : dict
        reward : float
            Minus the distance to the path after the tick, m (0 without a scenario).
        terminated : bool
            Lap rule met, or the vehicle failed (``info["status"]``).
        truncated : bool
            Time limit reached.
        info : dict
            ``t`` (tick time, s), ``record`` (the loop's :class:`StepRecord`), ``state``
            (vehicle after the tick), ``observed`` (the state the reading was made on),
            ``reference`` (reference position at ``t``, (3,) m), ``distance`` (m, NaN
            without a scenario), ``status``, ``failure``, ``collided`` (the footprint
            overlaps a shape after the tick), ``collisions`` (so far), ``timing``
            (``policy_s``, ``vehicle_s``, ``overrun_s``).
        """
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        if self.status is not None:
            raise RuntimeError(f"the episode has ended ({self.status.value}); call reset()")
        vehicle_t = self.time  # where the previous tick left the vehicle
        if t is None:
            t = vehicle_t
        else:
            t = float(t)
            if not (math.isfinite(t) and t >= self._last_t):
                raise ValueError(
                    f"t must be finite and not before the previous tick ({self._last_t} s), "
                    f"got {t!r}"
                )
        overrun = self.clock.wait_until(t)
        observed = self._state
        c0 = time.perf_counter()
        if not getattr(self.vehicle, "tracks_reference_pose", True):
            self.trajectory.relocate(t, observed.position, observed.yaw)
        record: StepRecord = self.loop.step(t, reading)
        c1 = time.perf_counter()
        trajectory = self.trajectory
        reference = trajectory.sample(np.array([t]), order=0)["x"][0]
        terminated = truncated = False
        try:
            if t == vehicle_t:
                self._state = self.vehicle.step(t, self.tick, trajectory)
            elif t + self.tick > vehicle_t:  # an event tick at t: the vehicle on to t + tick
                self._state = self.vehicle.step(vehicle_t, t + self.tick - vehicle_t, trajectory)
        except (FloatingPointError, VehicleFailure) as exc:
            self.status, self.failure = TrialStatus.FAILED, str(exc)
            terminated = True
        c2 = time.perf_counter()
        if t != vehicle_t:
            self._anchor, self._evented = (t, self._k), True
        self._k += 1
        self._last_t = t
        contact = self._in_contact(self._state)
        self.collisions += int(contact and not self.collided)
        self.collided = contact
        distance = math.nan
        if not terminated:
            t_end = t + self.tick
            if self.tracker is not None:
                terminated, truncated = self.tracker.update(t_end, self._state.position)
                distance = self.tracker.distance
            elif self.max_duration is not None:
                truncated = t_end >= self.max_duration
            if self._max_ticks is not None and self._k >= self._max_ticks and not self._evented:
                truncated = not terminated
            elif self._evented and self.max_duration is not None:
                truncated = truncated or (not terminated and t_end >= self.max_duration)
            if terminated:
                self.status = TrialStatus.COMPLETED
            elif truncated:
                self.status = TrialStatus.TIMEOUT
        reward = -distance if math.isfinite(distance) else 0.0
        info = {
            "t": t,
            "record": record,
            "state": self._state,
            "observed": observed,
            "reference": reference,
            "distance": distance,
            "status": self.status,
            "failure": self.failure,
            "collided": self.collided,
            "collisions": self.collisions,
            "timing": {"policy_s": c1 - c0, "vehicle_s": c2 - c1, "overrun_s": overrun},
        }
        return self._observation(), reward, terminated, truncated, info

    def close(self) -> None:
        """Nothing to release; safe to call any number of times."""

    # ------------------------------------------------------------------ observation

    def _observation(self) -> dict[str, np.ndarray]:
        s = self.state
        obs = {
            "position": np.asarray(s.position, dtype=float).copy(),
            "velocity": np.asarray(s.velocity, dtype=float).copy(),
            "yaw": np.array([s.yaw], dtype=float),
            "yaw_rate": np.array([s.yaw_rate], dtype=float),
        }
        if self.shows_path:
            obs["path_ahead"] = self._path_ahead(s)
        if self.map is not None:
            obs["clearance_patch"] = _patch.clearance_patch(self.map, s.position, s.yaw, self.patch)
        return obs

    def _in_contact(self, s: VehicleState) -> bool:
        """Whether the footprint at ``s`` overlaps a shape of the world."""
        if self.world is None or self.footprint_radius is None:
            return False
        return bool(self.world.distance(s.position[None])[0] < self.footprint_radius)

    def _path_ahead(self, s: VehicleState) -> np.ndarray:
        assert self.scenario is not None and self.tracker is not None
        path = self.scenario.path
        arc = self.tracker.progress + self.path_spacing * np.arange(1, self.path_points + 1)
        if not path.closed:
            arc = np.minimum(arc, path.length)
        pts = np.asarray(path.point_at(arc), dtype=float)[:, :2] - s.position[:2]
        c, sn = math.cos(s.yaw), math.sin(s.yaw)
        return np.column_stack((c * pts[:, 0] + sn * pts[:, 1], -sn * pts[:, 0] + c * pts[:, 1]))
