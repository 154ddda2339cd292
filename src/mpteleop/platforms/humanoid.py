"""The humanoid: a G1-legged walker, one primitive per walking step (``humanoid`` extra).

The library is the default gait library (the cache, else the packaged copy): 101 steps
over the heading command ψ. The stick is read ``INPUTS_PER_STEP`` times per step of the
straight gait. A simulated operator steers by heading: its wanted turn rate ω* maps
linearly onto the ψ axis, a full stick being the library's turn rate at ψ_max.
"""

from __future__ import annotations

import math
from typing import Any

from mpteleop.platforms.base import Platform, TrialSignals

#: Stick readings per walking step.
INPUTS_PER_STEP = 2


def build_library(scenario):
    """The default gait library (101 walking steps over ψ)."""
    from mpteleop.biped.gait_library import GaitLibrary  # the humanoid extra

    return GaitLibrary.load()


def build_vehicle(library, model: str):
    """The walker on its step-to-step map (``map``) or the full hybrid simulation (``full``)."""
    from mpteleop.vehicles.biped import BipedVehicle  # the humanoid extra

    return BipedVehicle(library, model)


def walking_metrics(signals: TrialSignals) -> dict[str, Any]:
    """Inputs per walking step, and whether the walker fell."""
    steps = signals.diagnostics.get("steps", 0.0)
    n_inputs = float(signals.new_input.sum())
    return {
        "inputs_per_step": n_inputs / steps if steps else math.nan,
        "fell": signals.failure.startswith("fell"),
    }


def operator_options(library) -> dict[str, Any]:
    """A full stick is the library's turn rate at ψ_max (rad/s), the assistance's scale too.

    The same number the path preview scales its features by
    (:func:`~mpteleop.assist.adaptive.steering_axis`).
    """
    from mpteleop.assist.adaptive import steering_axis

    return {"omega_max": steering_axis(library)[1]}


def vehicle_text(model: str) -> str:
    """The walker and how each step is simulated."""
    how = (
        "full hybrid simulation of every step"
        if model == "full"
        else "tabulated step-to-step map of the full simulation"
    )
    return f"G1-legged walker, HZD gait, DLQR heading; {how}"


def library_text(library) -> str:
    """The walking-step primitives of the gait library."""
    grid = library.space.grids[0]
    return (
        f"{library.size} walking-step primitives, ψ = the heading change of one step in "
        f"[{grid.low:g}, {grid.high:g}] rad"
    )


PLATFORM = Platform(
    name="humanoid",
    summary="G1-legged walker (pinocchio), one primitive per step, heading input",
    scenarios=("circle", "sinusoid"),
    build_library=build_library,
    build_vehicle=build_vehicle,
    models=("map", "full"),
    vehicle_ids=("biped", "biped-full"),
    input_rate_hz=lambda library: INPUTS_PER_STEP / library.duration,
    operator_options=operator_options,
    trial_metrics=walking_metrics,
    requires=(("pinocchio", "humanoid"),),
    vehicle_text=vehicle_text,
    library_text=library_text,
    study_out="mpteleop-out/study-humanoid",
    quick={"trials": 1, "max_duration": 30.0},
    live=False,
)
