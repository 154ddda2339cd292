"""One place that builds the pieces of an env from names: library, policy, vehicle.

The study trial, the Gymnasium registration and the interactive drivers build their envs
here, so a condition name means the same thing everywhere.
"""

from __future__ import annotations

from typing import Any

from mpteleop.assist import AdaptivePolicy, DirectPolicy, LowPassPolicy
from mpteleop.assist.base import AssistPolicy
from mpteleop.env.core import TeleopEnv
from mpteleop.intent.config import IntentConfig
from mpteleop.primitives import ForwardArcLibrary, air_library
from mpteleop.scenarios.scenario import Scenario, get_scenario
from mpteleop.vehicles.base import Vehicle
from mpteleop.vehicles.kinematic import KinematicVehicle

#: Assistance conditions by name: no assistance, the EMA low-pass filter, adaptive subsampling.
ASSISTANCE = ("none", "lowpass", "adaptive")
#: Vehicles by name.
VEHICLE_KINDS = ("kinematic", "quadrotor")


def scenario_library(scenario: Scenario) -> ForwardArcLibrary:
    """101 ω primitives (Table 4, [−3, 3] rad/s) at the scenario's v_x, with v_z = 0."""
    return air_library(channels=("omega",), fixed={"v_x": scenario.forward_speed, "v_z": 0.0})


def make_policy(
    assistance: str,
    scenario: Scenario | None = None,
    *,
    lowpass_alpha: float = 0.5,
    lowpass_rate: str = "tick",
    intent: IntentConfig | None = None,
    record_belief: bool = False,
) -> AssistPolicy:
    """The policy of an assistance condition.

    Parameters
    ----------
    assistance : {"none", "lowpass", "adaptive"}
    scenario : Scenario, optional
        The adaptive policy uses its path (distance basis) when ``path_known``.
    lowpass_alpha, lowpass_rate : float, str
        EMA weight and rate (``"tick"``: every 10 Hz tick; ``"input"``: per input event).
    intent : IntentConfig, optional
        Intent model of the adaptive policy (default: :class:`IntentConfig` defaults).
    record_belief : bool, default=False
        Keep the full belief in each step record (for figures; memory N floats per step).
    """
    if assistance == "none":
        return DirectPolicy()
    if assistance == "lowpass":
        return LowPassPolicy(alpha=lowpass_alpha, rate=lowpass_rate)
    if assistance == "adaptive":
        path = scenario.path if scenario is not None and scenario.path_known else None
        return AdaptivePolicy(
            intent or IntentConfig(), reference_path=path, record_belief=record_belief
        )
    raise ValueError(f"unknown assistance {assistance!r}; valid: {', '.join(ASSISTANCE)}")


def make_vehicle(kind: str = "kinematic", *, control_rate_hz: float = 100.0) -> Vehicle:
    """The vehicle of ``kind``: ``"kinematic"`` or ``"quadrotor"``.

    ``"kinematic"``: state = reference. ``"quadrotor"``: RotorPy Crazyflie, SE(3) controller
    at ``control_rate_hz``; needs the ``quadrotor`` extra.
    """
    if kind == "kinematic":
        return KinematicVehicle()
    if kind == "quadrotor":
        from mpteleop.vehicles.quadrotor import QuadrotorVehicle

        return QuadrotorVehicle(control_rate_hz=control_rate_hz)
    raise ValueError(f"unknown vehicle {kind!r}; valid: {', '.join(VEHICLE_KINDS)}")


def make_env(
    scenario: str | Scenario,
    assistance: str = "none",
    vehicle: str = "kinematic",
    *,
    lowpass_alpha: float = 0.5,
    lowpass_rate: str = "tick",
    intent: IntentConfig | None = None,
    **env_options: Any,
) -> TeleopEnv:
    """A :class:`TeleopEnv` for a named scenario, assistance condition and vehicle.

    ``env_options`` go to :class:`TeleopEnv` (``loop_config``, ``clock``, ``max_duration`` …).
    """
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    policy = make_policy(
        assistance, sc, lowpass_alpha=lowpass_alpha, lowpass_rate=lowpass_rate, intent=intent
    )
    return TeleopEnv(scenario_library(sc), policy, make_vehicle(vehicle), sc, **env_options)
