"""mpteleop: assistive teleoperation of mobile robots through motion primitives.

Sub-packages (lower ones never import higher ones):

``actions`` → ``primitives`` → ``lwpr`` → ``intent`` → ``assist`` → ``vehicles`` →
``operators`` → ``scenarios`` / ``metrics`` → ``study`` → ``cli``.

When Gymnasium is installed, ``import mpteleop`` registers the Gymnasium ids of
:data:`GYM_ENV_IDS` (by entry-point string: nothing else of mpteleop is imported until
``gymnasium.make``), so that ``gymnasium.register_envs(mpteleop)`` or
``gymnasium.make("mpteleop:mpteleop/Racetrack-v0")`` finds them.
"""

import importlib.util

__version__ = "0.1.0"

#: Gymnasium ids registered on import (when Gymnasium is installed) and their scenarios.
#: The env class is :class:`mpteleop.app.gym.TeleopGymEnv`.
GYM_ENV_IDS = {
    "mpteleop/Racetrack-v0": "racetrack",
    "mpteleop/Lemniscate-v0": "lemniscate",
    "mpteleop/Forest-v0": "forest",
    "mpteleop/ForestTight-v0": "forest-tight",
    "mpteleop/Warehouse-v0": "warehouse",
    "mpteleop/WarehouseTight-v0": "warehouse-tight",
}


def _register_gym_envs() -> None:
    """Register :data:`GYM_ENV_IDS` with Gymnasium if it is installed (idempotent)."""
    if importlib.util.find_spec("gymnasium") is None:
        return
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - a broken Gymnasium install
        return
    for env_id, scenario in GYM_ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="mpteleop.app.gym:TeleopGymEnv",
                kwargs={"scenario": scenario},
            )


_register_gym_envs()
