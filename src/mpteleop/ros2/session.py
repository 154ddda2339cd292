"""The assistance session the node runs: input gating, the environment, the command out.

No ROS import: the node calls :meth:`AssistSession.on_input` for each operator message and
:meth:`AssistSession.tick` from its control timer with its clock's time (s). The closed
loop itself is :class:`mpteleop.env.TeleopEnv`; the node's clock drives it (episode time =
node time − the session's first engagement).

Input as events
---------------
An input is decided when it arrives: :meth:`AssistSession.on_input` steps the environment
at the message's time when the loop would take the reading as a new input there
(:meth:`mpteleop.teleop.TeleopLoop.accepts`: changed, and at least ``1 / input_rate_hz``
after the previous new input), and returns the first command to publish. Otherwise the
reading waits for the next step: the control tick at which ``1 / input_rate_hz`` has passed
since the previous step (a held stick, a reading deferred by the rate bound, or no reading
at all) steps the environment at that tick's time. So decisions are never closer than the
input period, and never wait for a polling tick. With obstacles (a ``world.*_topic``)
inputs are decided at those steps only, and commands are the velocity at the tick's
time: with either change, the robot of ``bench_ros2.py --scan-steps`` (nearest-safe) did
not resume after a blocking scan had cleared (not yet understood).

Without obstacles each command is the executed trajectory's velocity half a control
period ahead (``0.5 / control_rate_hz``): the middle of the time the robot holds it. The adaptive
policy learns after the command of its decision is out (:meth:`AssistSession.settle`).

Engagement
----------
The session is *engaged* while the operator's input is fresh and enabled. It engages at
the first fresh, valid, enabled input: the environment is reset with the robot's
odometry pose (at rest) as the start, so primitives start from the robot's real state.
It disengages when

* the enable button is released (``reason = "enable button released"``), or
* no valid input arrived for more than ``joy_timeout_s`` (``reason = "stale input ..."``),

and the tick that disengages returns a zero command to publish once; no command is
published until the next engagement. Each engagement starts a new episode at the robot's
pose; with ``keep_belief`` (the default) the policy's learned intent carries over
(:meth:`mpteleop.teleop.TeleopLoop.reset` with ``keep_policy``), and
:meth:`AssistSession.reset_belief` starts it afresh.

The loop bounds its own memory (``LoopConfig.max_records``, ``history_s``), so one
engagement may last for hours.

Reference path
--------------
:meth:`AssistSession.set_reference_path` gives the adaptive policy the path the robot is
meant to follow (world frame); it takes effect at the next engagement (the policy's
episode starts there), and turns on the distance basis and the path-preview forecast
(``IntentConfig.preview.enabled``). A path whose last point is within ``CLOSE_TOLERANCE`` of its
first is a loop.

Obstacles
---------
With a ``world.map_topic`` or ``world.scan_topic``, :attr:`AssistSession.world` holds the
node's layers (:mod:`mpteleop.ros2.world`) and :attr:`AssistSession.pruner` is the pruner
of the condition's policy. Every tick first hands the pruner the world's fresh view, or
None (nothing is safe: the pruning policies stop) while a source has no data yet, was
refused or is stale; the env's next input tick prunes against it. Pruning checks the
executed trajectory, which starts at the odometry pose, so a session that prunes engages
only with fresh odometry, and nothing is safe while odometry is stale.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from mpteleop.actions import table4_space
from mpteleop.assist.adaptive import AdaptivePolicy
from mpteleop.conditions import ConditionContext, make_policy
from mpteleop.env.factory import build_env
from mpteleop.primitives.kinematics import MotionState
from mpteleop.primitives.library import ForwardArcLibrary, LibraryConfig
from mpteleop.ros2.inputs import InputSample, to_stick
from mpteleop.ros2.params import NodeConfig
from mpteleop.ros2.reporting import kind
from mpteleop.ros2.vehicle import OdometryVehicle
from mpteleop.ros2.world import WorldMonitor, WorldSettings, WorldView
from mpteleop.teleop import LoopConfig
from mpteleop.world.grid import grid_from_array
from mpteleop.world.pruning import Pruner

#: A reference path whose end is this close to its start (m) is closed (a loop).
CLOSE_TOLERANCE = 0.05
#: Why a session with obstacles does not engage, or prunes nothing, without odometry.
NO_POSE = "no fresh odometry: with obstacles the robot's pose must be known"
#: Diagnostic levels, least severe first.
_SEVERITY = ("ok", "warn", "error")


def build_library(config: NodeConfig) -> ForwardArcLibrary:
    """The library of ``library.*`` parameters (air if ``v_z`` is a channel, else ground)."""
    channels = config.channels
    kind = "air" if "v_z" in channels else "ground"
    fixed = {} if "v_x" in channels else {"v_x": config["library.v_x"]}
    lib_cfg = LibraryConfig(
        duration=config["library.duration_s"], transition_time=config["library.transition_time_s"]
    )
    return ForwardArcLibrary(table4_space(*channels, n=config["library.n"]), kind, fixed, lib_cfg)


def condition_context(config: NodeConfig) -> ConditionContext:
    """The context of the ``condition`` parameter's policy (no path until one arrives)."""
    return ConditionContext(
        lowpass_alpha=config["lowpass.alpha"],
        lowpass_rate=config["lowpass.rate"],
        intent=config.intent,
    )


def build_policy(config: NodeConfig):
    """The policy of the ``condition`` parameter (:func:`mpteleop.conditions.make_policy`)."""
    return make_policy(config["condition"], condition_context(config))


@dataclass(frozen=True)
class TickOutput:
    """What the node publishes after a control tick.

    Attributes
    ----------
    command : ndarray of shape (3,) or None
        Body-frame ``(v_x, omega, v_z)`` (m/s, rad/s, m/s) to publish; None: publish nothing.
    stepped : int
        Input ticks (environment steps) taken during this control tick.
    reason : str
        Why the session is not engaged ("" while engaged).
    """

    command: np.ndarray | None
    stepped: int = 0
    reason: str = ""


@dataclass
class _Status:
    engaged: bool = False
    reason: str = "no input yet"
    level: str = "warn"
    problem: str = ""
    engagements: int = 0
    belief_resets: int = 0
    belief_inputs: int = 0
    zero_commands: int = 0
    zero_sent: bool = False
    invalid_inputs: int = 0
    path_points: int = 0
    path_problem: str = ""
    last_record: object = None
    belief_std: np.ndarray | None = None
    stop_reason: str = ""
    world_problem: str = ""
    world_level: str = "ok"
    received: deque = field(default_factory=lambda: deque(maxlen=1000))


class AssistSession:
    """Runs the assistance for one node.

    Parameters
    ----------
    config : NodeConfig
    vehicle : OdometryVehicle
        Reports the robot's odometry (or dead-reckons).
    world : WorldMonitor, optional
        The obstacle layers to use (a session rebuilt at runtime keeps the node's);
        default: new ones when a ``world.*_topic`` is set.

    Attributes
    ----------
    library : ForwardArcLibrary
    env : mpteleop.env.TeleopEnv
        The closed loop; ``env.loop.trajectory`` is the executed trajectory of the
        current episode.
    world : WorldMonitor or None
        The obstacle layers (None: no ``world.*_topic`` set).
    pruner : Pruner or None
        The pruner the condition's policy is given (None without a world).
    prunes : bool
        Whether the condition's policy uses the pruner (``none`` and ``lowpass`` do not).
    """

    def __init__(
        self, config: NodeConfig, vehicle: OdometryVehicle, world: WorldMonitor | None = None
    ) -> None:
        self.config = config
        self.vehicle = vehicle
        self.library = build_library(config)
        loop_config = LoopConfig(
            input_rate_hz=config["input_rate_hz"],
            stale_timeout_s=config["joy_timeout_s"],
            change_threshold=config["change_threshold"],
        )
        ctx = condition_context(config)
        settings = WorldSettings.from_config(config)
        if world is None and settings is not None:
            world = WorldMonitor(settings)
        self.world = world if settings is not None else None
        self.pruner = Pruner(None, settings.safety) if settings is not None else None
        self.env = build_env(
            None,
            config["condition"],
            library=self.library,
            vehicle=vehicle,
            loop_config=loop_config,
            lowpass_alpha=ctx.lowpass_alpha,
            lowpass_rate=ctx.lowpass_rate,
            intent=ctx.intent,
            pruner=self.pruner,
        )
        self.policy = self.env.loop.policy
        if isinstance(self.policy, AdaptivePolicy):  # learn after the command is out
            self.policy.defer_update = True
        self.prunes = (
            self.pruner is not None and getattr(self.policy, "pruner", None) is self.pruner
        )
        self.status = _Status()
        self._sample: InputSample | None = None
        self._valid_time = -math.inf
        self._fresh = False
        self._t0 = 0.0  # node time of the first engagement, s
        self._t_end = 0.0  # episode time of the last stop, s
        self._fresh_belief = False
        # half a control period ahead; not with obstacles (with it the scan benchmark's
        # nearest-safe robot did not resume after a blocking scan; not yet understood)
        self._lead = 0.5 / config["control_rate_hz"] if self.world is None else 0.0
        self._last_pose: tuple[np.ndarray, float] = (np.zeros(3), 0.0)

    def warm_up(self) -> None:
        """Run one throwaway episode, so JIT compilation happens before the first input.

        A cold compilation cache costs seconds. With a world, the pruning runs on a free
        throwaway grid. The session state is left as new.
        """
        self.env.reset(seed=self.config["seed"], options={"start": MotionState.at_rest()})
        if self.pruner is not None:
            frame = self.config["world_frame"]
            free = grid_from_array(np.zeros((8, 8), bool), 1.0, (-4.0, -4.0, 0.0), frame=frame)
            self.pruner.update(WorldView((free,)))  # type: ignore[arg-type]
        q = self.library.space.ndim
        for reading in (np.zeros(q), np.full(q, 0.5), None):
            self.env.step(reading)
        if self.pruner is not None:
            self.pruner.update(None)
        self.status.engaged = True
        self.visual(self.env.time, 10)
        self.status = _Status()
        self.env.reset(seed=self.config["seed"], options={"start": MotionState.at_rest()})

    # ------------------------------------------------------------------ path
    def set_reference_path(self, points, frame: str = "") -> str:
        """Give the policy the reference path ``points`` (N, 3), m, in ``frame``.

        ``frame`` must be ``world_frame`` ("" is taken as that). Takes effect at the next
        engagement. Returns "" when the path was taken, else why it was refused (another
        frame, non-finite values, fewer than 2 points, zero length, or a policy without a
        path); a refused path leaves the previous one in place.
        """
        from mpteleop.scenarios.path import Path

        problem = ""
        pts = np.asarray(points, dtype=float)
        world = self.config["world_frame"]
        if frame and frame != world:
            problem = f"frame {frame!r} is not world_frame {world!r}"
        elif not hasattr(self.policy, "reference_path"):
            problem = f"policy {self.config['condition']!r} does not use a path"
        elif pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            problem = f"a path needs at least 2 points (N, 3), got shape {pts.shape}"
        elif not np.all(np.isfinite(pts)):
            problem = "the path has non-finite coordinates"
        elif float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))) <= 0.0:
            problem = "the path has zero length"
        self.status.path_problem = problem
        if problem:
            return problem
        closed = len(pts) > 2 and float(np.linalg.norm(pts[-1] - pts[0])) <= CLOSE_TOLERANCE
        path = Path(pts[:-1] if closed else pts, closed=closed)
        self.policy.reference_path = path
        self.status.path_points = len(pts)
        return ""

    # ------------------------------------------------------------------ input
    def on_input(self, sample: InputSample, now: float) -> TickOutput:
        """Handle an operator input received at ``now`` (s): decide on it if it is one.

        Returns what to publish at once: the first command of a decision taken now (or the
        zero command of a stop, e.g. the enable button released); ``command`` None when
        the reading waits for the next step (unchanged, or within the input period).
        """
        self._sample, self._fresh = sample, True
        self.status.received.append(now)
        if sample.valid:
            self._valid_time = now
            self.status.problem = ""
        else:
            self.status.invalid_inputs += 1
            self.status.problem = sample.problem
        return self.tick(now, event=True)

    def reset_belief(self) -> None:
        """Start the policy's learnt intent afresh (at once, also while engaged)."""
        self._fresh_belief = True
        if self.status.engaged:
            self.policy.reset(self.library, seed=self.env.seeds.get("policy"))
            self._fresh_belief = False
        self.status.belief_resets += 1
        self.status.belief_inputs = 0

    def input_rate(self, now: float, window: float = 1.0) -> float:
        """Operator messages per second over the last ``window`` s."""
        return sum(1 for t in self.status.received if now - t <= window) / window

    def input_age(self, now: float) -> float:
        """Seconds since the last valid input (inf before any)."""
        return now - self._valid_time

    # ------------------------------------------------------------------ ticks
    def tick(self, now: float, *, event: bool = False) -> TickOutput:
        """One control tick at node time ``now`` (s, non-decreasing).

        ``event``: called for an input's arrival (:meth:`on_input`); a command is then
        returned only when something was decided or stopped.
        """
        st = self.status
        self._refresh_world(now)
        age = self.input_age(now)
        stale = age > self.config["joy_timeout_s"]
        enabled = self._sample is not None and self._sample.enabled
        if not st.engaged:
            if self._sample is None:
                return TickOutput(None, reason=st.reason)
            if stale:
                st.reason, st.level = self._stale_reason(age), "warn"
            elif not enabled:
                if not st.reason.startswith("enable button released"):
                    st.reason = "enable button not pressed"
                st.level = "ok"
            elif self.prunes and self.vehicle.latest_pose() is None:
                st.reason, st.level = NO_POSE, "warn"
            else:
                self._engage(now)
        if st.engaged and (stale or not enabled):
            reason = self._stale_reason(age) if stale else "enable button released"
            return self._disengage(now, reason, "warn" if stale else "ok")
        if not st.engaged:
            return TickOutput(None, reason=st.reason)
        t_rel = self._episode_time(now)
        reading = None
        if self._fresh and self._sample is not None:
            reading = to_stick(self._sample.command, self.library)
        due = self.env.time <= t_rel + 1e-9  # the input period has passed since the last step
        # with obstacles, inputs wait for the next step: a decision on arrival can run on
        # the layer of an older scan and then hold a slow override (see docs/ros2.md)
        on_arrival = self.world is None and reading is not None
        if not (due or (on_arrival and self.env.loop.accepts(t_rel, reading))):
            return TickOutput(None if event else self.command_at(t_rel + self._lead), 0)
        self._fresh = False
        *_, info = self.env.step(reading, t=t_rel)
        self._note(info)
        return TickOutput(self.command_at(t_rel + self._lead), 1)

    def settle(self) -> None:
        """Run the policy's work left after a decision (call once its command is out).

        The adaptive policy selects at once and learns afterwards
        (:attr:`~mpteleop.assist.adaptive.AdaptivePolicy.defer_update`), so the command of
        a decision is not delayed by the learning; its next call would run it anyway.
        """
        policy = self.policy
        if isinstance(policy, AdaptivePolicy) and policy.pending:
            policy.finish()
            self._note({"record": self.status.last_record})

    def _episode_time(self, now: float) -> float:
        """Episode time at node time ``now``, s (a clock set back waits for the last step)."""
        loop = self.env.loop
        return max(now - self._t0, self.env.trajectory.state.t, loop.last_time)

    def _refresh_world(self, now: float) -> None:
        """Hand the pruner the world's fresh view at ``now`` s, or None (nothing is safe)."""
        if self.world is None or self.pruner is None:
            return
        view, problem, level = self.world.status(now)
        if not problem and self.status.engaged and self.vehicle.latest_pose() is None:
            view, problem, level = None, NO_POSE, "warn"
        self.pruner.update(view)  # type: ignore[arg-type]
        self.status.world_problem, self.status.world_level = problem, level

    def _stale_reason(self, age: float) -> str:
        if math.isinf(age):
            return "no valid input yet"
        return (
            f"stale input: none for {age:.2f} s (> joy_timeout_s {self.config['joy_timeout_s']} s)"
        )

    def _engage(self, now: float) -> None:
        pose = self.vehicle.latest_pose()
        if pose is not None:
            self._last_pose = pose
        position, yaw = self._last_pose
        st = self.status
        if st.engagements == 0:
            self._t0 = now
        t_start = max(now - self._t0, self._t_end)
        start = MotionState.at_rest(position, yaw, t=t_start)
        keep = st.engagements > 0 and self.config["keep_belief"] and not self._fresh_belief
        if not keep:
            st.belief_inputs = 0
        self.env.reset(
            seed=self.config["seed"], options={"start": start, "keep_policy": bool(keep)}
        )
        self._fresh_belief = False
        self._fresh = self._sample is not None and self._sample.valid
        st = self.status
        st.engaged, st.reason, st.level, st.zero_sent = True, "", "ok", False
        st.stop_reason = ""
        st.engagements += 1

    def _disengage(self, now: float, reason: str, level: str) -> TickOutput:
        st = self.status
        traj = self.env.loop.trajectory
        t_rel = self._episode_time(now)
        ref = traj.flat_output(t_rel)  # where the episode left the robot: the next start
        self._last_pose = (np.array(ref["x"], dtype=float), float(ref["yaw"]))
        self._t_end = t_rel
        st.engaged, st.reason, st.level, st.zero_sent = False, reason, level, True
        st.zero_commands += 1
        return TickOutput(np.zeros(3), reason=reason)

    def _note(self, info: dict) -> None:
        record = info.get("record")
        if record is None:
            return
        if record is not self.status.last_record and record.new_input:
            self.status.belief_inputs += 1
        self.status.last_record = record
        if record.info and "stop_reason" in record.info:
            self.status.stop_reason = str(record.info["stop_reason"])
        var = record.info.get("belief_var") if record.info else None
        if var is not None:
            half = np.array([(g.high - g.low) / 2 for g in self.library.space.grids])
            self.status.belief_std = np.sqrt(np.asarray(var, dtype=float)) * half

    # ---------------------------------------------------------------- outputs
    def command_at(self, t_rel: float) -> np.ndarray:
        """Body-frame ``(v_x, omega, v_z)`` of the executed trajectory at episode time t_rel."""
        ref = self.env.loop.trajectory.flat_output(t_rel)
        yaw = float(ref["yaw"])
        v = np.asarray(ref["x_dot"], dtype=float)
        return np.array([math.cos(yaw) * v[0] + math.sin(yaw) * v[1], float(ref["yaw_dot"]), v[2]])

    def visual(self, now: float, max_primitives: int, n_times: int = 20):
        """The selected primitive and the available set, drawn from the robot's pose.

        Returns
        -------
        tuple or None
            ``(positions (M, 3), yaws (M,), candidate paths (K, M', 3))`` in the world
            frame, or None when not engaged or nothing is selected yet.
        """
        if not self.status.engaged or self.env.loop.index < 0:
            return None
        state = self.env.loop.trajectory.state_at(self._episode_time(now))
        pose = self.vehicle.latest_pose()
        if pose is not None:  # the same command state, anchored at the robot's real pose
            state = MotionState(state.t, pose[0], pose[1], state.command, state.pending)
        lib = self.library
        times = np.linspace(0.0, lib.duration, n_times)
        sel = lib.evaluate(state, np.array([self.env.loop.index]), times, order=0)
        cand = self.available_sample(max_primitives)
        paths = lib.evaluate(state, cand, times[:: max(1, n_times // 10)], order=0)["x"]
        return sel["x"][0], sel["yaw"][0], paths

    def available_axes(self) -> list[np.ndarray]:
        """Per-axis grid indices of the set the policy offers next.

        The available set is their product. Policies without an available set offer
        every grid index.
        """
        available = getattr(self.policy, "available", None)
        grids = self.library.space.grids
        if not available:
            return [np.arange(g.n) for g in grids]
        return [np.unique(np.asarray(a, dtype=np.intp)) for a in available]

    def n_available(self) -> int:
        """Size of the available set (not enumerated: a 101³ product stays cheap)."""
        return int(np.prod([a.size for a in self.available_axes()]))

    def available_sample(self, max_primitives: int) -> np.ndarray:
        """At most ``max_primitives`` flat indices spread over the available set.

        Each axis contributes evenly spaced members of its index set; the result is
        their product.
        """
        axes = self.available_axes()
        per_axis = max(1, math.floor(max_primitives ** (1.0 / len(axes)) + 1e-9))
        picked = [
            a if a.size <= per_axis else a[np.linspace(0, a.size - 1, per_axis).round().astype(int)]
            for a in axes
        ]
        mesh = np.meshgrid(*picked, indexing="ij")
        return self.library.space.ravel(np.stack([m.ravel() for m in mesh], axis=-1)).reshape(-1)

    def state_key(self) -> tuple:
        """The session's state without numbers (:func:`mpteleop.ros2.reporting.kind`).

        It changes when the reason for (not) commanding does, not with an age.
        """
        st = self.status
        world = kind(st.world_problem) if self.prunes else ""
        stop = kind(st.stop_reason) if self.prunes and st.engaged else ""
        return (
            st.engaged,
            kind(st.reason),
            st.zero_sent,
            kind(st.problem),
            world,
            stop,
            st.belief_resets,
        )

    def diagnostics(self, now: float) -> tuple[str, str, dict[str, object]]:
        """``(level, message, values)`` for the node's DiagnosticStatus."""
        self.settle()
        st = self.status
        record = st.last_record
        level = "error" if st.problem else st.level
        if st.engaged:
            message = f"assisting ({self.config['condition']})"
        else:
            message = st.reason + (" (zero command sent)" if st.zero_sent else "")
        if st.problem:
            message = f"{message}; invalid input: {st.problem}"
        if self.prunes and st.world_problem:
            message = f"{message}; nothing is safe: {st.world_problem}"
            level = max(level, st.world_level, key=_SEVERITY.index)
        elif self.prunes and st.engaged and st.stop_reason:
            message = f"{message}; stopped: {st.stop_reason}"
        loop_counts = (
            self.env.loop.counts if st.engaged and hasattr(self.env.loop, "counts") else {}
        )
        values: dict[str, object] = {
            "engaged": st.engaged,
            "reason": st.reason,
            "message_rate_hz": self.input_rate(now),
            "input_age_s": float(min(self.input_age(now), 1e9)),
            "stale": self.input_age(now) > self.config["joy_timeout_s"],
            "condition": self.config["condition"],
            "selected_index": record.index if record is not None else -2,
            "n_available": self.n_available(),
            "invalid_inputs": st.invalid_inputs,
            "zero_commands": st.zero_commands,
            "engagements": st.engagements,
            "belief_resets": st.belief_resets,
            "belief_inputs": st.belief_inputs,
            "keep_belief": bool(self.config["keep_belief"]),
            "odometry": self.vehicle.source,
            "odometry_age_s": float(min(self.vehicle.odometry_age(), 1e9)),
            "reference_path_points": st.path_points,
            "reference_path_problem": st.path_problem,
            "preview": getattr(self.policy, "preview", None) is not None,
        }
        for d, g in enumerate(self.library.space.grids):
            width = st.belief_std[d] if st.belief_std is not None else float("nan")
            values[f"belief_std.{g.name}"] = float(width)
        for k, v in loop_counts.items():
            values[f"loop.{k}"] = v
        if self.world is not None:
            values.update(self.world_values(now))
        return level, message, values

    def world_values(self, now: float) -> dict[str, object]:
        """The ``world.*`` diagnostics: layers, pruning, clearance (m), why it stopped."""
        assert self.world is not None
        st = self.status
        last = getattr(self.policy, "last", None)  # the latest PruneResult of a SafePolicy
        values = self.world.diagnostics(now)
        values.update(
            {
                "world.problem": st.world_problem,
                "world.pruning": self.prunes,
                "world.n_safe": last.n_safe if st.engaged and last is not None else -1,
                "world.n_primitives": self.library.size,
                "world.clearance_m": self.clearance(now),
                "world.stop_reason": st.stop_reason if st.engaged else "",
            }
        )
        return values

    def clearance(self, now: float) -> float:
        """The robot's clearance on the world, m (nan unless every layer is fresh).

        At the odometry pose when it is fresh, else at the executed trajectory's state.
        """
        grid = self.pruner.grid if self.pruner is not None else None
        if grid is None or self.status.world_problem:
            return float("nan")
        pose = self.vehicle.latest_pose()
        if pose is not None:
            position = pose[0]
        elif self.status.engaged:
            traj = self.env.loop.trajectory
            position = np.asarray(traj.flat_output(self._episode_time(now))["x"])
        else:
            position = self._last_pose[0]
        return float(grid.clearance(np.asarray(position, dtype=float)[None])[0])
