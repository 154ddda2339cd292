"""Gymnasium registration of the teleoperation task (extra ``gym``: ``pip install mpteleop[gym]``).

The agent is the *operator*: its action is the stick reading, the env runs the assistance
(``none``, ``lowpass`` or ``adaptive``) and the vehicle. Someone training a learned operator
model, or a learned assistance policy in place of the built-in one, starts here::

    import gymnasium as gym
    import mpteleop.env.gym  # registers the ids

    env = gym.make("mpteleop/Racetrack-v0", assistance="adaptive")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

=================== =========================================================================
id                  scenario
=================== =========================================================================
mpteleop/Racetrack-v0   quadrotor racetrack 30 m × 10 m, one lap, path shown (``path_ahead``)
mpteleop/Lemniscate-v0  free-form figure eight 5 m long, path not shown
=================== =========================================================================

Spaces
------
* ``action_space``: ``Box(-1, 1, (1,), float32)``, the yaw-rate stick (ω = stick · 3 rad/s at
  the scenario's constant 0.5 m/s).
* ``observation_space``: ``Dict`` of ``Box`` (float64): ``position`` (3,) m, ``velocity``
  (3,) m/s, ``yaw`` (1,) rad, ``yaw_rate`` (1,) rad/s, and on the racetrack ``path_ahead``
  (8, 2) m (the next 8 path points every 0.5 m, body frame). See :mod:`mpteleop.env.core`.
* reward: minus the distance to the path after the tick, m.
* terminated: the lap is done (or the vehicle failed); truncated: the time limit (2 × the
  nominal lap time).

Keyword arguments of ``gym.make``: ``assistance``, ``vehicle`` (``"kinematic"`` default or
``"quadrotor"``), ``max_duration`` (s) and any :func:`mpteleop.env.factory.make_env` option.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("mpteleop.env.gym needs Gymnasium: pip install 'mpteleop[gym]'") from exc

from mpteleop.env.factory import make_env

#: Registered ids and their scenarios.
ENV_IDS = {"mpteleop/Racetrack-v0": "racetrack", "mpteleop/Lemniscate-v0": "lemniscate"}


class TeleopGymEnv(gymnasium.Env):
    """:class:`~mpteleop.env.TeleopEnv` as a ``gymnasium.Env`` (the agent is the operator).

    Parameters
    ----------
    scenario : {"racetrack", "lemniscate"}
    assistance : {"none", "lowpass", "adaptive"}, default="none"
    vehicle : {"kinematic", "quadrotor"}, default="kinematic"
    **options
        Further :func:`~mpteleop.env.factory.make_env` options (``max_duration`` …).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: str = "racetrack",
        assistance: str = "none",
        vehicle: str = "kinematic",
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError("mpteleop gym envs have no render modes (use `mpteleop drive`)")
        self.env = make_env(scenario, assistance, vehicle, **options)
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
        self.observation_space = spaces.Dict(obs)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode; ``seed`` is the episode seed of :meth:`TeleopEnv.reset`."""
        super().reset(seed=seed)
        episode_seed = seed if seed is not None else int(self.np_random.integers(2**32))
        obs, info = self.env.reset(seed=episode_seed, options=options)
        return obs, {"t": info["t"], "seeds": info["seeds"]}

    def step(self, action: np.ndarray):
        """One input tick with the stick ``action`` (q,) in [−1, 1]."""
        reading = np.asarray(action, dtype=float).reshape(self.action_space.shape)
        obs, reward, terminated, truncated, info = self.env.step(reading)
        return obs, float(reward), terminated, truncated, _plain_info(info)

    def close(self) -> None:
        """Safe to call any number of times."""
        self.env.close()


def _plain_info(info: dict[str, Any]) -> dict[str, Any]:
    """The step info as plain numbers (Gymnasium compares infos for determinism).

    ``t`` s, ``distance`` m, ``status`` (None or the ``TrialStatus`` value), ``index``
    executed, ``new_input``, ``n_candidates``, ``stick`` (q,), ``belief_mean``/``belief_var``
    (q,) when the policy has a belief. (No wall-clock timings: they are not
    deterministic; ``env.unwrapped.env`` is the :class:`TeleopEnv` with all of them.)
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
    for key in ("belief_mean", "belief_var"):
        if key in rec.info:
            out[key] = np.asarray(rec.info[key], dtype=float).copy()
    return out


def register() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (idempotent; done on import)."""
    for env_id, scenario in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="mpteleop.env.gym:TeleopGymEnv",
                kwargs={"scenario": scenario},
            )


register()
