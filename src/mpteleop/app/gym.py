"""The teleoperation task as a Gymnasium env (extras ``gym``, and ``live`` to render).

The agent is the *operator*: its action is the stick reading, the env runs the condition
(``none``, ``lowpass``, ``adaptive`` …) and the vehicle. Someone training a learned
operator model, or a learned assistance policy in place of the built-in one, starts here::

    import gymnasium as gym
    import mpteleop

    gym.register_envs(mpteleop)  # the ids are registered by ``import mpteleop``
    env = gym.make("mpteleop/Racetrack-v0", condition="adaptive", render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    frame = env.render()  # (480, 640, 3) uint8

``gym.make("mpteleop:mpteleop/Racetrack-v0")`` imports mpteleop itself.

=========================== =================================================================
id                          scenario
=========================== =================================================================
mpteleop/Racetrack-v0       quadrotor racetrack 30 m × 10 m, one lap, path shown
                            (``path_ahead``)
mpteleop/Lemniscate-v0      free-form figure eight 5 m long, path not shown
mpteleop/Forest-v0          ``forest``: trees in a walled 30 m × 8 m strip, start to goal
mpteleop/ForestTight-v0     ``forest-tight``: more trees, narrower gaps
mpteleop/Warehouse-v0       ``warehouse``: a serpentine of aisles with doorways
mpteleop/WarehouseTight-v0  ``warehouse-tight``: narrower aisles and doorways
=========================== =================================================================

The four worlds with obstacles observe ``clearance_patch`` and report contacts in
``info`` (below); their path is not shown.

Spaces
------
* ``action_space``: ``Box(-1, 1, (1,), float32)``, the yaw-rate stick (ω = stick · 3 rad/s at
  the scenario's constant 0.5 m/s).
* ``observation_space``: ``Dict`` of ``Box`` (float64): ``position`` (3,) m, ``velocity``
  (3,) m/s, ``yaw`` (1,) rad, ``yaw_rate`` (1,) rad/s, on the racetrack ``path_ahead``
  (8, 2) m (the next 8 path points every 0.5 m, body frame), and among obstacles
  ``clearance_patch`` (16, 16) m in [0, ∞): the map's clearance at points every 0.25 m
  of a body-frame square from 1 m behind to 3 m ahead and 2 m to each side
  (:mod:`mpteleop.env.patch`; 0 on and beyond a blocked cell). See
  :mod:`mpteleop.env.core`.
* reward: minus the distance to the path after the tick, m.
* terminated: the lap is done (or the vehicle failed); truncated: the time limit (2 × the
  nominal lap time). A contact with an obstacle ends nothing.
* ``info`` among obstacles (of ``reset`` too): ``collided`` (the footprint overlaps a true
  shape after the tick) and ``collisions`` (contacts so far).

Rendering
---------
``render_mode="rgb_array"``: :meth:`TeleopGymEnv.render` returns the live window's picture
(:class:`mpteleop.app.render.Renderer`: the view follows the vehicle, the library fan, the
available set, the executing primitive, the trail, the heads-up display) drawn off screen,
an ``(H, W, 3)`` uint8 array of ``render_size`` (W, H) = (640, 480) by default; no display
is needed. ``render_mode="human"``: the same picture in a window, drawn by every ``reset``
and ``step`` and paced to ``metadata["render_fps"]`` (the input rate, 10 /s: real time).
Both need pygame-ce (``pip install 'mpteleop[live]'``).

The first episode of a fresh install compiles the numba kernels (about a minute;
:mod:`mpteleop.warmup` says so on the ``mpteleop`` logger and can compile them ahead).

Keyword arguments of ``gym.make``: ``condition``, ``platform`` (``"kinematic"`` default or
``"quadrotor"``), ``render_mode``, ``render_size``, ``max_duration`` (s) and any
:func:`mpteleop.env.factory.make_env` option.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.error import DependencyNotInstalled
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("mpteleop.app.gym needs Gymnasium: pip install 'mpteleop[gym]'") from exc

from mpteleop.app.hud import RunningMetrics
from mpteleop.app.obstacles import SafetyView
from mpteleop.app.render import Renderer
from mpteleop.app.session import scene_of
from mpteleop.app.snapshot import Scene, take_snapshot
from mpteleop.devices._sdl import DeviceError, require_pygame
from mpteleop.env.factory import make_env
from mpteleop.platforms import get_platform
from mpteleop.scenarios.scenario import Scenario
from mpteleop.validators import real_array
from mpteleop.warmup import announce_first_run

__all__ = ["TeleopGymEnv"]

#: Recent positions drawn as the trail.
TRAIL_LENGTH = 300


class TeleopGymEnv(gymnasium.Env):
    """:class:`~mpteleop.env.TeleopEnv` as a ``gymnasium.Env`` (the agent is the operator).

    Parameters
    ----------
    scenario : str, default="racetrack"
        ``racetrack``, ``lemniscate`` or a world with obstacles (``forest``,
        ``forest-tight``, ``warehouse``, ``warehouse-tight``).
    condition : str, default="none"
        A registered condition (:func:`mpteleop.conditions.condition_names`; the ``oracle``
        ruler needs a simulated operator's intent and is not offered here).
    platform : {"kinematic", "quadrotor"}, default="kinematic"
        A platform whose scenarios include ``scenario``.
    render_mode : {None, "human", "rgb_array"}, default=None
    render_size : (int, int), default=(640, 480)
        Width and height of the picture, px.
    **options
        Further :func:`~mpteleop.env.factory.make_env` options (``max_duration`` …).

    Attributes
    ----------
    env : TeleopEnv
        The loop itself, with every diagnostic (``env.unwrapped.env``).
    metadata : dict
        ``render_modes`` and ``render_fps`` (the input rate of the loop, 10 /s by default).
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str = "racetrack",
        condition: str = "none",
        platform: str = "kinematic",
        render_mode: str | None = None,
        render_size: tuple[int, int] = (640, 480),
        **options: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; valid: None, "
                + ", ".join(repr(m) for m in self.metadata["render_modes"])
            )
        w, h = (int(v) for v in render_size)
        if w < 64 or h < 64:
            raise ValueError(f"render_size must be at least (64, 64) px, got {render_size!r}")
        if render_mode is not None:
            try:
                require_pygame()
            except DeviceError as exc:
                raise DependencyNotInstalled(
                    f"render_mode={render_mode!r} needs pygame-ce: pip install 'mpteleop[live]'"
                ) from exc
        self.render_mode = render_mode
        self.render_size = (w, h)
        announce_first_run()  # INFO on the "mpteleop" logger when numba's cache is cold
        self.env = make_env(scenario, condition, platform, **options)
        assert self.env.scenario is not None  # make_env always sets one
        self._scenario: Scenario = self.env.scenario
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.env.tick)}
        self._condition = condition
        self._platform = platform
        q = self.env.library.space.ndim
        self.action_space = spaces.Box(-1.0, 1.0, (q,), np.float32)
        inf = np.inf
        obs: dict[str, spaces.Space[Any]] = {
            "position": spaces.Box(-inf, inf, (3,), np.float64),
            "velocity": spaces.Box(-inf, inf, (3,), np.float64),
            "yaw": spaces.Box(-inf, inf, (1,), np.float64),
            "yaw_rate": spaces.Box(-inf, inf, (1,), np.float64),
        }
        if self.env.shows_path:
            obs["path_ahead"] = spaces.Box(-inf, inf, (self.env.path_points, 2), np.float64)
        if self.env.shows_map:
            patch = self.env.patch.shape[:2]
            obs["clearance_patch"] = spaces.Box(0.0, inf, patch, np.float64)
        self.observation_space = spaces.Dict(obs)
        self._renderer: Renderer | None = None
        self._surface: Any = None
        self._window: Any = None
        self._clock: Any = None
        self._trail: list[np.ndarray] = []
        self._record: Any = None
        self._safety = SafetyView(self.env, get_platform(platform).safety_config())
        self._safe: np.ndarray | None = None
        self._safety_hud: dict[str, Any] = {}
        self._contact = False
        self._metrics = RunningMetrics(self._scenario, self.env.tick)
        self._done = ""
        self._reset_view()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode; ``seed`` is the episode seed of :meth:`TeleopEnv.reset`."""
        super().reset(seed=seed)
        episode_seed = seed if seed is not None else int(self.np_random.integers(2**32))
        obs, info = self.env.reset(seed=episode_seed, options=options)
        self._reset_view()
        self._trail.append(np.asarray(info["state"].position, dtype=float))
        if self.render_mode == "human":
            self.render()
        out = {"t": info["t"], "seeds": info["seeds"]}
        if self.env.shows_map:
            out["collided"], out["collisions"] = self.env.collided, self.env.collisions
        return obs, out

    def step(self, action: np.ndarray):
        """One input tick with the stick ``action`` (q,) in [−1, 1].

        Raises
        ------
        ValueError
            If ``action`` is not an array of real numbers of the action space's size
            (strings, bools, complex numbers and objects are refused, as by the loop);
            nothing changes then.
        """
        reading = real_array("action", action)
        q = self.env.library.space.ndim
        if reading.size != q:
            raise ValueError(f"action must have {q} value(s), got shape {reading.shape}")
        reading = reading.reshape(q)
        t = self.env.time
        obs, reward, terminated, truncated, info = self.env.step(reading)
        if self.render_mode is not None:
            self._record = info["record"]
            self._metrics.update(t, info["record"], info["observed"].position, self.env)
            self._trail.append(np.asarray(info["state"].position, dtype=float))
            del self._trail[:-TRAIL_LENGTH]
            self._done = "" if info["status"] is None else info["status"].value
            self._safe, self._safety_hud = self._safety.update(info)
            self._contact = bool(info["collided"])
            if self.render_mode == "human":
                self.render()
        return obs, float(reward), terminated, truncated, _plain_info(info, self.env.shows_map)

    def render(self) -> np.ndarray | None:
        """The picture after the last tick: ``(H, W, 3)`` uint8 (``rgb_array``), or None.

        ``human`` draws into the window and waits to keep ``metadata["render_fps"]``;
        without a render mode nothing is drawn (Gymnasium warns).
        """
        if self.render_mode is None:
            gymnasium.logger.warn(
                "render() without a render_mode: pass render_mode='rgb_array' or 'human' "
                "to gymnasium.make"
            )
            return None
        if self.env.loop.trajectory is None:
            raise RuntimeError("call reset() before render()")
        pg = require_pygame()
        if self._renderer is None:
            self._renderer = Renderer(self._scene(), self.render_size)
        if self.render_mode == "human" and self._window is None:
            if not pg.display.get_init():
                pg.display.init()
            pg.display.set_caption(f"mpteleop - {self._scenario.name}")
            self._window = pg.display.set_mode(self.render_size)
            self._clock = pg.time.Clock()
        if self._surface is None:
            self._surface = self._window or pg.Surface(self.render_size)
        fps = self._clock.get_fps() if self._clock is not None else math.nan
        self._renderer.draw(self._surface, self._snapshot(), fps or math.nan)
        if self.render_mode == "human":
            pg.event.pump()
            pg.display.flip()
            self._clock.tick(self.metadata["render_fps"])
            return None
        return np.ascontiguousarray(pg.surfarray.array3d(self._surface).transpose(1, 0, 2))

    def close(self) -> None:
        """Close the window (``human``) and the env; safe to call any number of times."""
        if self._window is not None:
            pg = require_pygame()
            if pg.display.get_init():
                pg.display.quit()
        self._window = self._surface = self._clock = self._renderer = None
        self.env.close()

    # ------------------------------------------------------------------ drawing

    def _reset_view(self) -> None:
        self._trail = []
        self._record = SimpleNamespace(index=-2)  # the initial primitive
        self._metrics = RunningMetrics(self._scenario, self.env.tick)
        self._done = ""
        self._safety.reset()
        self._safe = None
        self._safety_hud = {}
        self._contact = bool(getattr(self.env, "collided", False))

    def _scene(self) -> Scene:
        return scene_of(self.env, self._platform)

    def _snapshot(self):
        env = self.env
        state = env.state
        available = getattr(env.policy, "available", None)
        avail = (
            np.asarray(available[0], dtype=int)
            if available is not None and env.library.space.ndim == 1
            else None
        )
        hud: dict[str, Any] = dict(self._metrics.values())
        hud["condition"] = self._condition
        hud.update(self._safety_hud)
        return take_snapshot(
            env.library,
            env.trajectory,
            env.time,
            state.position,
            state.yaw,
            self._record,
            available=avail,
            trail=np.array(self._trail),
            hud=hud,
            device="gymnasium agent",
            done=self._done,
            safe=self._safe,
            contact=self._contact,
        )


def _plain_info(info: dict[str, Any], obstacles: bool = False) -> dict[str, Any]:
    """The step info as plain numbers (Gymnasium compares infos for determinism).

    ``t`` s, ``distance`` m, ``status`` (None or the ``TrialStatus`` value), ``index``
    executed, ``new_input``, ``n_candidates``, ``stick`` (q,), ``belief_mean``/``belief_var``
    (q,) when the policy has a belief, and with ``obstacles`` ``collided`` (bool) and
    ``collisions`` (int). (No wall-clock timings: they are not deterministic;
    ``env.unwrapped.env`` is the :class:`TeleopEnv` with all of them.)
    """
    rec = info["record"]
    out: dict[str, Any] = {
        "t": info["t"],
        "distance": info["distance"],
        "status": None if info["status"] is None else info["status"].value,
        "index": rec.index,
        "new_input": rec.new_input,
        "n_candidates": rec.n_candidates,
        "stick": rec.stick.copy(),
    }
    if obstacles:
        out["collided"] = bool(info["collided"])
        out["collisions"] = int(info["collisions"])
    for key in ("belief_mean", "belief_var"):
        if key in rec.info:
            out[key] = np.asarray(rec.info[key], dtype=float).copy()
    return out
