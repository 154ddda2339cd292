"""What a platform is: a robot with its primitive library, vehicle, input rate and tasks.

A :class:`Platform` is data. It owns everything that differs between robots: how its
primitive library is built for a scenario, which vehicle executes the primitives (and
its models, e.g. a tabulated or a full simulation), the input rate, the scenarios it is
studied on, how a simulated operator's stick maps onto its library, the extra metrics a
trial of it reports, and the sentences a report says about it. Drivers name a platform;
:func:`mpteleop.env.factory.build_env` builds its env. Nothing outside a platform's module
branches on its name.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mpteleop.primitives.library import PrimitiveLibrary
from mpteleop.scenarios.scenario import Scenario
from mpteleop.vehicles.base import Vehicle
from mpteleop.world.pruning import SafetyConfig

__all__ = ["Platform", "TrialSignals"]


@dataclass(frozen=True)
class TrialSignals:
    """What a platform's trial-metrics hook sees of a finished trial.

    Attributes
    ----------
    new_input : ndarray of shape (T,) of bool
        Ticks with a new input.
    failure : str
        Why the episode failed ("" if it did not).
    diagnostics : dict
        The vehicle's :meth:`~mpteleop.vehicles.base.Vehicle.diagnostics`.
    """

    new_input: np.ndarray
    failure: str
    diagnostics: Mapping[str, Any]


def _no_metrics(signals: TrialSignals) -> dict[str, Any]:
    return {}


def _no_options(library: PrimitiveLibrary) -> dict[str, Any]:
    return {}


@dataclass(frozen=True)
class Platform:
    """A named platform.

    Attributes
    ----------
    name : str
        Its one name in flags, configs and records.
    summary : str
        One line for help texts.
    scenarios : tuple of str
        The scenarios it is studied on (names of :func:`mpteleop.scenarios.get_scenario`).
    build_library : callable (Scenario) -> PrimitiveLibrary
        Its primitive library for a scenario.
    build_vehicle : callable (PrimitiveLibrary, str) -> Vehicle
        Its vehicle executing that library, for one of ``models``.
    models : tuple of str, default=("default",)
        Vehicle models; the first is the default.
    vehicle_ids : tuple of str, default=()
        The vehicle label of each model in trial records (default: the platform name).
    input_rate_hz : callable (PrimitiveLibrary) -> float
        Rate at which the stick is read, Hz (default 10 Hz, the paper's bound).
    operator_options : callable (PrimitiveLibrary) -> dict
        Overrides of a preset simulated operator's parameters on this platform (e.g. the
        turn rate a full stick means).
    trial_metrics : callable (TrialSignals) -> dict
        Extra metrics of a trial (e.g. inputs per walking step, falls).
    requires : tuple of (str, str)
        (module, extra) pairs: what must be importable, and the pip extra that brings it.
    vehicle_text : callable (str) -> str
        What the report says of the vehicle of a model.
    library_text : callable (PrimitiveLibrary) -> str
        What the report says of the primitive library.
    study_out : str
        Default output folder of its study.
    quick : dict
        The ``--quick`` smoke study's settings (fields of ``StudyConfig``).
    flies : bool, default=False
        Whether it flies (the live window then shows an altitude strip).
    live : bool, default=True
        Whether the live window and the experiment mode offer it.
    obstacle_scenarios : tuple of str, default=()
        Scenarios with obstacles it also runs (not in its default study).
    footprint_radius : float, default=0.2
        Radius of a disc containing the robot, m (collisions and pruning).
    safety_margin : float, default=0.05
        Distance pruning keeps beyond the footprint, m (its tracking error, say).
    """

    name: str
    summary: str
    scenarios: tuple[str, ...]
    build_library: Callable[[Scenario], PrimitiveLibrary]
    build_vehicle: Callable[[PrimitiveLibrary, str], Vehicle]
    models: tuple[str, ...] = ("default",)
    vehicle_ids: tuple[str, ...] = ()
    input_rate_hz: Callable[[PrimitiveLibrary], float] = lambda library: 10.0
    operator_options: Callable[[PrimitiveLibrary], dict[str, Any]] = _no_options
    trial_metrics: Callable[[TrialSignals], dict[str, Any]] = _no_metrics
    requires: tuple[tuple[str, str], ...] = ()
    vehicle_text: Callable[[str], str] = lambda model: ""
    library_text: Callable[[PrimitiveLibrary], str] = lambda library: ""
    study_out: str = "mpteleop-out/study"
    quick: dict[str, Any] = field(default_factory=dict)
    flies: bool = False
    live: bool = True
    obstacle_scenarios: tuple[str, ...] = ()
    footprint_radius: float = 0.2
    safety_margin: float = 0.05

    def __post_init__(self) -> None:
        if not self.name or not all(c.isalnum() or c in "-_" for c in self.name):
            raise ValueError(f"a platform name is letters, digits, '-' and '_', got {self.name!r}")
        if not self.scenarios:
            raise ValueError(f"platform {self.name!r} needs at least one scenario")
        if not self.models:
            raise ValueError(f"platform {self.name!r} needs at least one model")
        if self.vehicle_ids and len(self.vehicle_ids) != len(self.models):
            raise ValueError(f"platform {self.name!r}: one vehicle id per model")

    @property
    def all_scenarios(self) -> tuple[str, ...]:
        """Every scenario it runs: its study's, then those with obstacles."""
        return self.scenarios + self.obstacle_scenarios

    def safety_config(self, **overrides: Any) -> SafetyConfig:
        """The pruning rule for this robot: its footprint and margin.

        Other settings at their defaults (``overrides``: fields of :class:`SafetyConfig`).
        """
        fields = {"footprint_radius": self.footprint_radius, "margin": self.safety_margin}
        return SafetyConfig(**{**fields, **overrides})

    def model_of(self, model: str = "") -> str:
        """``model``, or the default model for "" (ValueError for an unknown one)."""
        if model == "":
            return self.models[0]
        if model not in self.models:
            valid = ", ".join(self.models)
            raise ValueError(f"unknown model {model!r} of platform {self.name!r}; valid: {valid}")
        return model

    def vehicle_id(self, model: str = "") -> str:
        """The vehicle label of ``model`` in trial records."""
        m = self.model_of(model)
        return self.vehicle_ids[self.models.index(m)] if self.vehicle_ids else self.name

    def missing(self) -> list[tuple[str, str]]:
        """The (module, extra) pairs of ``requires`` that are not importable."""
        import importlib.util

        return [(m, e) for m, e in self.requires if importlib.util.find_spec(m) is None]
