"""What a condition is: a named way of turning the raw stick into a primitive.

A :class:`Condition` is data: its name, a one-line summary, its role (a ``product`` a
person can drive with, or a ``ruler``: a diagnostic bound such as the oracle, which needs
the simulated operator's intent) and a factory that builds its
:class:`~mpteleop.assist.base.AssistPolicy` from a :class:`ConditionContext`. Every
driver (study, live window, ROS 2 node, Gymnasium) builds a condition's policy through
:func:`mpteleop.conditions.make_policy`, so a name means the same policy everywhere.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mpteleop.assist.base import AssistPolicy
from mpteleop.intent.config import IntentConfig
from mpteleop.world.pruning import Pruner

__all__ = ["ROLES", "Condition", "ConditionContext"]

#: ``product``: an assistance a person can drive with; ``ruler``: a diagnostic bound that
#: needs what only a simulated operator has (its true intent).
ROLES = ("product", "ruler")


@dataclass(frozen=True)
class ConditionContext:
    """What a condition's policy may depend on besides its own settings.

    Attributes
    ----------
    reference_path : object or None
        The path the operator is shown, when the assistance is given it (``project``,
        ``point_at``; e.g. :class:`mpteleop.scenarios.Path`); None when it is not.
    lowpass_alpha : float, default=0.5
        EMA weight of the newest input of the low-pass filter, in (0, 1].
    lowpass_rate : {"tick", "input"}, default="tick"
        Rate of the low-pass filter: every input tick, or each input event.
    intent : IntentConfig or None, default=None
        Intent model overriding the condition's own (None: the condition's).
    record_belief : bool, default=False
        Keep the full belief in each step record (figures; N floats per step).
    intent_source : callable () -> ndarray (q,) or None, optional
        The simulated operator's true intent in stick units (rulers only).
    pruner : Pruner or None, default=None
        The map the assistance sees with the robot's pruning rule (None: no obstacles
        are known). Shared, so a driver whose map changes (a ROS 2 costmap) updates it.
    """

    reference_path: Any = None
    lowpass_alpha: float = 0.5
    lowpass_rate: str = "tick"
    intent: IntentConfig | None = None
    record_belief: bool = False
    intent_source: Callable[[], np.ndarray | None] | None = None
    pruner: Pruner | None = None

    def safety_pruner(self) -> Pruner:
        """:attr:`pruner` (ValueError without one: the condition needs a map)."""
        if self.pruner is None:
            raise ValueError("this condition prunes primitives against a map; none was given")
        return self.pruner


@dataclass(frozen=True)
class Condition:
    """A named condition of the protocol.

    Attributes
    ----------
    name : str
        The one name of the condition in flags, configs, records, reports and docs.
    summary : str
        One line for help texts and reports.
    role : {"product", "ruler"}
    build : callable (ConditionContext) -> AssistPolicy
        The policy factory.
    intent : callable () -> IntentConfig, optional
        The intent model the condition runs (conditions with an intent model only).
    settings : tuple of str, default=()
        The study settings (fields of :class:`~mpteleop.study.StudyConfig`) its policy
        reads; other conditions' records do not depend on them.
    hashed : callable () -> dict, optional
        Fixed parameters of the policy that a trial record depends on (spec hash).
    paper : bool, default=False
        One of the paper's three conditions (none, low-pass, adaptive): the default of a
        study with people.
    label : str, default=""
        Its label in figures ("" : the name).
    color : str, default=""
        Its matplotlib colour in figures ("" : the colour cycle's).
    needs_world : bool, default=False
        Whether it only makes sense with obstacles (a scenario with a world).
    """

    name: str
    summary: str
    role: Literal["product", "ruler"]
    build: Callable[[ConditionContext], AssistPolicy]
    intent: Callable[[], IntentConfig] | None = None
    settings: tuple[str, ...] = ()
    hashed: Callable[[], dict[str, Any]] | None = None
    paper: bool = False
    label: str = ""
    color: str = ""
    needs_world: bool = False

    def __post_init__(self) -> None:
        if not self.name or not all(c.isalnum() or c in "-_" for c in self.name):
            raise ValueError(f"a condition name is letters, digits, '-' and '_', got {self.name!r}")
        if self.role not in ROLES:
            raise ValueError(f"role must be one of {', '.join(ROLES)}, got {self.role!r}")

    def intent_config(self) -> IntentConfig | None:
        """The intent model the condition runs (None for conditions without one)."""
        return None if self.intent is None else self.intent()
