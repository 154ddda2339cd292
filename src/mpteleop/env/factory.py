"""The one place that builds an env: a platform, a condition and a scenario by name.

The study trial, the live window, the ROS 2 node and the Gymnasium registration build
their :class:`TeleopEnv` with :func:`build_env`; :func:`make_env` is its short form for
library users. The platform (:mod:`mpteleop.platforms`) gives the library, the vehicle and
the input rate; the condition (:mod:`mpteleop.conditions`) gives the policy.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from mpteleop.assist.base import AssistPolicy
from mpteleop.conditions import ConditionContext, get_condition
from mpteleop.env.core import TeleopEnv
from mpteleop.intent.config import IntentConfig
from mpteleop.platforms import Platform, get_platform
from mpteleop.primitives.library import PrimitiveLibrary
from mpteleop.scenarios.scenario import SCENARIOS, Scenario, get_scenario
from mpteleop.teleop import LoopConfig
from mpteleop.vehicles.base import Vehicle
from mpteleop.world.pruning import Pruner, SafetyConfig

__all__ = ["build_env", "make_env", "resolve_scenario"]


def resolve_scenario(
    scenario: str | Scenario | None, max_duration: float | None = None
) -> Scenario | None:
    """A scenario by name (or as given), with its time limit replaced if ``max_duration``."""
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    if sc is not None and max_duration is not None:
        sc = sc.replace(max_duration=float(max_duration))
    return sc


def build_env(
    platform: str | Platform | None,
    condition: str,
    scenario: str | Scenario | None = None,
    *,
    model: str = "",
    library: PrimitiveLibrary | None = None,
    vehicle: Vehicle | None = None,
    max_duration: float | None = None,
    lowpass_alpha: float = 0.5,
    lowpass_rate: str = "tick",
    intent: IntentConfig | None = None,
    record_belief: bool = False,
    intent_source: Callable[[], np.ndarray | None] | None = None,
    loop_config: LoopConfig | None = None,
    pruner: Pruner | None = None,
    **env_options: Any,
) -> TeleopEnv:
    """A :class:`TeleopEnv` of ``platform`` under ``condition`` in ``scenario``.

    Parameters
    ----------
    platform : str, Platform or None
        The platform (its library, vehicle and input rate); None only with both
        ``library`` and ``vehicle`` given (a robot outside the registry, e.g. the ROS 2
        node's) and a ``loop_config``.
    condition : str
        The condition (:func:`mpteleop.conditions.condition_names`).
    scenario : str, Scenario or None
        The task (None: no task, the episode runs until closed).
    model : str, default=""
        The platform's vehicle model ("" : its default).
    library, vehicle : optional
        Built already (the platform's builders are not called for them).
    max_duration : float, optional
        Replaces the scenario's time limit, s.
    lowpass_alpha, lowpass_rate, intent, record_belief, intent_source
        The condition's context (:class:`~mpteleop.conditions.ConditionContext`); the
        known path of the scenario is passed as its ``reference_path``.
    loop_config : LoopConfig, optional
        Default: the platform's input rate, other settings at their defaults.
    pruner : Pruner, optional
        The map and pruning rule of a driver that has its own map (the ROS 2 node); by
        default that of the scenario's world with the platform's footprint (none
        without a world).
    **env_options
        Further :class:`TeleopEnv` options (``clock``, ``record_candidates`` …); the
        ``footprint_radius`` contacts are checked with is the platform's by default.
    """
    plat = get_platform(platform) if isinstance(platform, str) else platform
    sc = resolve_scenario(scenario, max_duration)
    if plat is None and (library is None or vehicle is None or loop_config is None):
        raise ValueError("without a platform, give the library, the vehicle and loop_config")
    if library is None:
        assert plat is not None
        if sc is None:
            raise ValueError(f"platform {plat.name!r} builds its library for a scenario")
        library = plat.build_library(sc)
    if vehicle is None:
        assert plat is not None
        vehicle = plat.build_vehicle(library, plat.model_of(model))
    if loop_config is None:
        assert plat is not None
        loop_config = LoopConfig(input_rate_hz=plat.input_rate_hz(library))
    cond = get_condition(condition)
    if pruner is None and sc is not None and sc.map is not None:
        safety = plat.safety_config() if plat is not None else SafetyConfig()
        pruner = Pruner(sc.map, safety)
    if cond.needs_world and pruner is None:
        where = f"scenario {sc.name!r}" if sc is not None else "no scenario"
        with_worlds = ", ".join(n for n in SCENARIOS if get_scenario(n).world is not None)
        raise ValueError(
            f"condition {condition!r} needs a world with obstacles; {where} has none "
            f"(scenarios with obstacles: {with_worlds})"
        )
    context = ConditionContext(
        reference_path=sc.path if sc is not None and sc.path_known else None,
        lowpass_alpha=lowpass_alpha,
        lowpass_rate=lowpass_rate,
        intent=intent,
        record_belief=record_belief,
        intent_source=intent_source,
        pruner=pruner,
    )
    policy: AssistPolicy = cond.build(context)
    if plat is not None:
        env_options.setdefault("footprint_radius", plat.footprint_radius)
    return TeleopEnv(library, policy, vehicle, sc, loop_config=loop_config, **env_options)


def make_env(
    scenario: str | Scenario,
    condition: str = "none",
    platform: str = "kinematic",
    **options: Any,
) -> TeleopEnv:
    """A :class:`TeleopEnv` for a named scenario, condition and platform.

    ``options`` are those of :func:`build_env` (``model``, ``intent``, ``max_duration``,
    ``loop_config``, ``clock`` …).

    Examples
    --------
    >>> env = make_env("racetrack", "adaptive")
    >>> obs, info = env.reset(seed=0)
    """
    return build_env(platform, condition, scenario, **options)
