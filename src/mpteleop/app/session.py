"""One driving session: a device drives :class:`~mpteleop.env.TeleopEnv`, logged and shown.

:class:`Session` is a thin driver of the env (the same closed loop as the simulated study):
at every input tick it waits for the tick's deadline (wall clock), reads the device,
steps the env, writes the tick to the session log and publishes an immutable
:class:`~mpteleop.app.snapshot.Snapshot` for the window. It runs in the control thread;
the window only reads :attr:`Session.latest`.

The environment of a session is built from a :class:`SessionConfig` by :func:`build_env`,
with the study's library (101 ω primitives at the scenario's forward speed), the study's
policies and the study's vehicles, so a session of a person is a trial of the study with a
person as the operator. :func:`mpteleop.app.replay.replay_log` builds the same env from a
log and re-runs it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mpteleop.app.blind import blind_snapshot
from mpteleop.app.hud import RunningMetrics
from mpteleop.app.obstacles import SafetyView, obstacle_layer
from mpteleop.app.snapshot import Scene, Snapshot, take_snapshot
from mpteleop.conditions import condition_names, get_condition
from mpteleop.env import factory
from mpteleop.logs import LogError, SessionLog
from mpteleop.platforms import get_platform, live_platform_names, platform_of_vehicle
from mpteleop.scenarios import SCENARIOS, get_scenario
from mpteleop.validators import real_scalar

__all__ = ["Session", "SessionConfig", "build_env", "session_conditions", "session_platforms"]

#: The input axes a session can be driven with.
ONE_AXIS = ("omega",)
THREE_AXES = ("v_x", "v_z", "omega")
AXES = (ONE_AXIS, THREE_AXES)
#: Values per axis of the three-axis library (the paper's Table 4 grids).
THREE_AXIS_N = 101

#: Trial numbers from here are practice trials of an experiment (logged, not analysed).
PRACTICE_BASE = 1000

#: Wall time between flushes of a session's log, s: a killed session loses at most this plus
#: one tick (0.1 s) and its lateness, within the promised last second.
LOG_FLUSH_S = 0.5


def session_conditions() -> tuple[str, ...]:
    """Conditions a person can drive (the registered ``product`` conditions)."""
    return condition_names("product")


def session_platforms() -> tuple[str, ...]:
    """Platforms the live window offers."""
    return live_platform_names()


@dataclass(frozen=True)
class SessionConfig:
    """What a session drives.

    Parameters
    ----------
    scenario : str, default="racetrack"
        Scenario name, among the platform's scenarios (those with obstacles included).
    platform : str, default="quadrotor"
        A platform the live window offers (:func:`session_platforms`).
    condition : str, default="adaptive"
        A condition a person can drive (:func:`session_conditions`); one that needs a
        world only in a scenario with one.
    seed : int, default=0
        Episode seed (the env spawns the vehicle's and the policy's seeds from it).
    max_duration : float or None, default=None
        Time limit, s (None: the scenario's).
    participant : str, default=""
        Participant ID (study mode).
    trial : int, default=-1
        Trial number within scenario × condition (study mode; −1 outside it; from
        :data:`PRACTICE_BASE` a practice trial).
    axes : tuple of str, default=("omega",)
        The input axes: ``("omega",)``, the study's library (101 ω primitives at the
        scenario's speed), or :data:`THREE_AXES` ``("v_x", "v_z", "omega")``, the paper's
        three-dimensional library (101 values per axis, Table 4) with the factorised
        inference of the adaptive condition (a flying platform; among obstacles the
        safety layer prunes it by its 101² (v_x, ω) pairs).
    """

    scenario: str = "racetrack"
    platform: str = "quadrotor"
    condition: str = "adaptive"
    seed: int = 0
    max_duration: float | None = None
    participant: str = ""
    trial: int = -1
    axes: tuple[str, ...] = ONE_AXIS

    def __post_init__(self) -> None:
        axes = self.axes
        if isinstance(axes, str):
            axes = tuple(a.strip() for a in axes.split(","))
        if not isinstance(axes, (tuple, list)) or tuple(axes) not in AXES:
            valid = "; ".join(",".join(a) for a in AXES)
            raise ValueError(f"axes must be one of {valid}, got {self.axes!r:.60}")
        object.__setattr__(self, "axes", tuple(axes))
        if self.platform not in session_platforms():
            raise ValueError(
                f"unknown platform {self.platform!r}; valid: {', '.join(session_platforms())}"
            )
        valid = [n for n in get_platform(self.platform).all_scenarios if n in SCENARIOS]
        if self.scenario not in valid:
            raise ValueError(f"unknown scenario {self.scenario!r}; valid: {', '.join(valid)}")
        if self.condition not in session_conditions():
            raise ValueError(
                f"unknown condition {self.condition!r}; valid: {', '.join(session_conditions())}"
            )
        if get_condition(self.condition).needs_world and get_scenario(self.scenario).world is None:
            with_world = ", ".join(get_platform(self.platform).obstacle_scenarios)
            raise ValueError(
                f"condition {self.condition!r} needs a scenario with obstacles ({with_world}), "
                f"not {self.scenario!r}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.axes == THREE_AXES:
            if not get_platform(self.platform).flies:
                raise ValueError(
                    f"three axes (v_x, v_z, omega) need a flying platform, not {self.platform!r}"
                )
        m = self.max_duration
        if m is not None and not real_scalar("max_duration", m) > 0:
            raise ValueError(f"max_duration must be > 0 s or None, got {m!r}")
        if not isinstance(self.participant, str):
            raise ValueError(f"participant must be a string, got {self.participant!r}")
        t = self.trial
        if isinstance(t, bool) or not isinstance(t, int) or t < -1:
            raise ValueError(f"trial must be an integer >= -1, got {t!r}")

    def to_dict(self) -> dict[str, Any]:
        """As a JSON-ready dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SessionConfig:
        """From :meth:`to_dict` (unknown keys ignored; a ``vehicle`` label names the platform).

        Raises ``ValueError`` naming the field for a value of the wrong type or out of range,
        or if ``data`` is not a mapping.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"a session config must be a mapping, got {data!r:.60}")
        keys = cls.__dataclass_fields__
        data = dict(data)
        if "platform" not in data and isinstance(data.get("vehicle"), str):
            data["platform"] = platform_of_vehicle(data["vehicle"])[0].name
        return cls(**{k: v for k, v in data.items() if k in keys})

    @classmethod
    def from_log(cls, log: SessionLog) -> SessionConfig:
        """The config a session log's description holds (its ``config``).

        Raises :class:`~mpteleop.logs.LogError` naming the file and the field if it is not
        a valid config (an unknown scenario, a bad seed, …).
        """
        try:
            return cls.from_dict(log.session.get("config", {}))
        except (TypeError, ValueError) as exc:
            raise LogError(f"{log.path}: session description: field 'config': {exc}") from None


def build_env(config: SessionConfig, clock="wall"):
    """The :class:`~mpteleop.env.TeleopEnv` of a session (clock ``"wall"`` or ``"sim"``).

    Built as the study builds a trial's (:func:`mpteleop.env.factory.build_env`), keeping
    the belief and the offered sets for the window; with :data:`THREE_AXES` the library is
    ``air_library(THREE_AXES, n=101)``.
    """
    library = None
    if config.axes == THREE_AXES:
        from mpteleop.primitives import air_library

        library = air_library(THREE_AXES, n=THREE_AXIS_N)
    return factory.build_env(
        config.platform,
        config.condition,
        config.scenario,
        library=library,
        max_duration=config.max_duration,
        record_belief=True,
        clock=clock,
        record_candidates=True,
    )


def fan_indices(space, index: int) -> np.ndarray | None:
    """The primitives the window draws: all (None) for one axis, else the ω slice.

    For several axes the fan is the ω grid at the executing primitive's other values (at
    the grids' middle while stopped or before the first selection).
    """
    if space.ndim == 1:
        return None
    k = space.names.index("omega")
    base = space.unravel(index)[0] if index >= 0 else np.array([n // 2 for n in space.shape])
    multi = np.repeat(base[None, :], space.shape[k], axis=0)
    multi[:, k] = np.arange(space.shape[k])
    return space.ravel(multi)


def scene_of(env, platform: str) -> Scene:
    """The static view of an env's scenario on ``platform`` (its obstacles, if any)."""
    sc = env.scenario
    return Scene(
        path=np.asarray(sc.path.vertices, dtype=float),
        closed=bool(sc.path.closed),
        target_height=float(sc.start_position[2]),
        vehicle=platform,
        altitude=get_platform(platform).flies,
        title=sc.name,
        obstacles=obstacle_layer(sc),
        footprint_radius=float(env.footprint_radius or 0.0),
    )


class Session:
    """A device drives the env; ticks are logged and published as snapshots.

    Parameters
    ----------
    config : SessionConfig
    device : Operator
        ``act(t, state)`` → reading (q,) or None; optional ``status`` (a
        :class:`~mpteleop.devices.DeviceStatus`) and ``raw`` (axes, buttons) for the log.
    clock : {"wall", "sim"}, default="wall"
    log_path : path-like, optional
        Session log (MCAP); None: no log.
    show_condition : bool, default=True
        Show what the condition does: its name in the HUD, the offered set coloured by
        belief and, among obstacles, the policy's own safe set. False in study mode: the
        blinded view of :mod:`mpteleop.app.blind` (the same for every condition; the safe
        set is the map's check, :class:`~mpteleop.app.obstacles.SafetyView`).
    sinks : sequence of callable, optional
        Extra receivers of every logged message (the Foxglove live view).
    label : str, optional
        What the HUD shows instead of the condition when it is hidden (e.g. "trial 3/15").

    Attributes
    ----------
    latest : Snapshot or None
        The latest snapshot (replaced atomically after every tick).
    overruns : list of float
        How late each tick started on the wall clock, s (after its deadline; waking up
        late included).
    """

    def __init__(
        self,
        config: SessionConfig,
        device,
        *,
        clock: str = "wall",
        log_path: str | Path | None = None,
        show_condition: bool = True,
        sinks: tuple = (),
        label: str = "",
    ) -> None:
        if clock not in ("wall", "sim"):
            raise ValueError(f"clock must be 'wall' or 'sim', got {clock!r}")
        self.config = config
        self.device = device
        self.clock = clock
        self.env = build_env(config, clock)
        self.scene = scene_of(self.env, config.platform)
        safety = get_platform(config.platform).safety_config()
        self.safety = SafetyView(self.env, safety, blind=not show_condition)
        self.log_path = None if log_path is None else Path(log_path)
        self.show_condition = show_condition
        self.label = label
        self.sinks = tuple(sinks)
        self.latest: Snapshot | None = None
        self.overruns: list[float] = []
        self.tick_wall: list[float] = []
        self.done = ""
        self._writer = None
        self._started = False
        self._closed = False
        self._weights: np.ndarray | None = None
        self._trail: list[np.ndarray] = []
        self.error: BaseException | None = None

    # ------------------------------------------------------------------ lifecycle
    def warm_up(self) -> None:
        """Run a few ticks of a simulated-clock copy of the env.

        This loads the compiled kernels and fills caches, so the first wall-clock tick is
        on time.
        """
        env = build_env(self.config, clock="sim")
        env.reset(seed=self.config.seed)
        q = env.library.space.ndim
        for k in range(3):
            _, _, _, _, info = env.step(np.full(q, 0.1 * k))
            take_snapshot(
                env.library,
                env.trajectory,
                env.time,
                info["state"].position,
                info["state"].yaw,
                info["record"],
                fan_indices=fan_indices(env.library.space, info["record"].index),
            )

    def start(self) -> None:
        """Warm up, reset the env (the wall clock starts) and the device, open the log."""
        env = self.env
        if self.clock == "wall":
            self.warm_up()
        from mpteleop.env import child_seeds

        names = env.library.space.names
        steer = names.index("omega") if "omega" in names else 0
        self.metrics = RunningMetrics(env.scenario, env.tick, steer=steer)
        self.safety.reset()
        if self.log_path is not None:  # before the reset: the wall clock starts there
            from mpteleop.logs import SessionLogWriter

            space = env.library.space
            meta = {
                "config": self.config.to_dict(),
                "n_actions": space.ndim,
                "actions": list(space.names),
                "library_size": int(env.library.size),
                "input_rate_hz": env.loop.config.input_rate_hz,
                "seeds": child_seeds(self.config.seed),
                "device": getattr(getattr(self.device, "status", None), "name", "")
                or type(self.device).__name__,
                "clock": self.clock,
            }
            self._writer = SessionLogWriter(
                self.log_path, meta, sinks=self.sinks, flush_interval_s=LOG_FLUSH_S
            )
        self.device.reset(seed=child_seeds(self.config.seed)["operator"])
        env.reset(seed=self.config.seed)
        self._origin = time.perf_counter()  # the wall clock started in the reset
        self._t_start = env.time
        self._started = True

    def next_deadline(self) -> float | None:
        """``time.perf_counter()`` value at which the next tick is due (None before start)."""
        if not self._started or self.done:
            return None
        return self._origin + (self.env.time - self._t_start)

    def step(self) -> bool:
        """Run one tick; returns True when the session has ended."""
        if not self._started:
            self.start()
        env = self.env
        deadline = self.next_deadline()
        overrun = env.wait_for_tick()
        now = time.perf_counter()
        self.tick_wall.append(now)
        if self.clock == "wall" and deadline is not None:
            # the clock reports lateness found before it sleeps; add waking up late
            overrun = max(overrun, now - deadline)
        k = env.n_ticks
        t = env.time
        reading = self.device.act(t, env.state)
        if reading is not None:
            reading = np.array(reading, dtype=float).reshape(-1)
        _, _, terminated, truncated, info = env.step(reading)
        self.overruns.append(overrun)
        record = info["record"]
        state = info["observed"]
        self.metrics.update(t, record, state.position, env)
        if self._writer is not None:
            self._log(k, t, reading, record, state, overrun)
        if "belief" in record.info:
            self._weights = np.asarray(record.info["belief"][0], dtype=float)
        if terminated or truncated:
            self.done = info["status"].value if info["status"] is not None else "ended"
        self._publish(info, record)
        return bool(terminated or truncated)

    def _log(self, k, t, reading, record, state, overrun) -> None:
        w = self._writer
        raw = getattr(self.device, "raw", None)
        axes, buttons = raw if raw is not None else (None, None)
        lib = self.env.library
        command = lib.commands(record.index)[0] if record.index >= 0 else np.zeros(3)
        w.write_tick(
            k,
            t,
            reading,
            record,
            raw_axes=axes,
            raw_buttons=buttons,
            command=command,
            position=state.position,
            yaw=state.yaw,
            overrun_s=overrun,
            weights=self._weights,  # the belief the offered set was drawn from
        )
        if record.switched:
            times = t + np.linspace(0.0, lib.duration, 11)
            out = self.env.trajectory.sample(times, order=0)
            w.write_primitive(t, out["x"], out["yaw"], times)
        if k % max(1, round(1.0 / self.env.tick)) == 0:  # once a second
            w.write_metrics(t, self.metrics.values())

    def _publish(self, info, record) -> None:
        env = self.env
        state = info["state"]
        self._trail.append(np.asarray(state.position, dtype=float))
        del self._trail[:-300]
        status = getattr(self.device, "status", None)
        hud = self.metrics.values()
        hud["condition"] = self.config.condition if self.show_condition else ""
        hud["label"] = self.label
        safe, obstacle_hud = self.safety.update(info)
        hud.update(obstacle_hud)
        if env.library.space.ndim > 1:  # what the sticks command: speed and climb
            cmd = env.library.commands(record.index)[0] if record.index >= 0 else np.zeros(3)
            hud["speed_ms"], hud["climb_ms"] = float(cmd[0]), float(cmd[2])
        available = getattr(env.policy, "available", None)
        avail = (
            np.asarray(available[0], dtype=int)
            if available is not None and env.library.space.ndim == 1
            else None
        )
        t_next = env.time
        snap = take_snapshot(
            env.library,
            env.trajectory,
            t_next,
            state.position,
            state.yaw,
            record,
            fan_indices=fan_indices(env.library.space, record.index),
            available=avail,
            weights=self._weights,
            trail=np.array(self._trail),
            hud=hud,
            device=status.message if status is not None else "",
            device_ok=status.connected if status is not None else True,
            done=self.done,
            safe=safe,
            contact=bool(info.get("collided", False)),
        )
        self.latest = snap if self.show_condition else blind_snapshot(snap)

    def run(self, stop: threading.Event | None = None) -> None:
        """Tick until the session ends or ``stop`` is set, then close (control thread)."""
        try:
            if not self._started:
                self.start()
            while not (stop is not None and stop.is_set()):
                if self.step():
                    break
        except BaseException as exc:  # noqa: BLE001 - reported by the window, log kept
            self.error = exc
            self.done = f"error: {exc}"
        finally:
            self.close()

    def outcome(self) -> dict[str, Any]:
        """How the session ended, for the log."""
        env = self.env
        ov = np.array(self.overruns) if self.overruns else np.zeros(1)
        return {
            "status": self.done or "stopped",
            "ticks": int(env.n_ticks),
            "duration_s": float(env.n_ticks * env.tick),
            "failure": env.failure,
            "overrun_p99_s": float(np.percentile(ov, 99)),
            "overrun_max_s": float(ov.max()),
            "error": "" if self.error is None else repr(self.error),
        }

    def close(self) -> None:
        """Close the log with the outcome; safe to call twice.

        Call it from the thread that runs the session, or after that thread has finished.
        """
        self._closed = True
        writer, self._writer = self._writer, None
        if writer is not None:
            if self._started:
                writer.write_metrics(self.env.time, self.metrics.values())
            writer.close(self.outcome())
