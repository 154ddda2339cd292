"""The registry of conditions: every condition name of flags, configs, records and reports.

``none`` (no assistance), ``lowpass`` (EMA on the raw stick), ``adaptive`` (the default
intent model; in a world with obstacles, on the safe primitives), ``adaptive-paper`` (the
paper's configuration), the ``oracle`` ruler, and for worlds with obstacles
``nearest-safe`` (the safe primitive nearest to the stick) and ``safety-scale`` (the
operator's twist slowed by the time to collision).
Each is one module of this package exporting ``CONDITION`` (a :class:`Condition`); the
registry lists the modules. :func:`make_policy` builds a condition's policy.
"""

from __future__ import annotations

from mpteleop.assist.base import AssistPolicy
from mpteleop.conditions.base import ROLES, Condition, ConditionContext
from mpteleop.registry import Registry, UnknownNameError

__all__ = [
    "CONDITIONS",
    "ROLES",
    "Condition",
    "ConditionContext",
    "UnknownNameError",
    "condition_names",
    "get_condition",
    "make_policy",
    "paper_condition_names",
]

#: Every condition, in protocol order.
CONDITIONS: Registry[Condition] = Registry(
    "condition",
    "CONDITION",
    (
        "mpteleop.conditions.none",
        "mpteleop.conditions.lowpass",
        "mpteleop.conditions.adaptive",
        "mpteleop.conditions.adaptive_paper",
        "mpteleop.conditions.oracle",
        "mpteleop.conditions.nearest_safe",
        "mpteleop.conditions.safety_scale",
    ),
)


def get_condition(name: str) -> Condition:
    """The condition called ``name`` (:class:`UnknownNameError` lists the valid ones)."""
    return CONDITIONS.get(name)


def condition_names(role: str | None = None) -> tuple[str, ...]:
    """The condition names in protocol order (``role``: only ``product`` or ``ruler`` ones)."""
    if role is not None and role not in ROLES:
        raise ValueError(f"role must be one of {', '.join(ROLES)}, got {role!r}")
    return tuple(c.name for c in CONDITIONS if role is None or c.role == role)


def paper_condition_names() -> tuple[str, ...]:
    """The paper's three conditions (none, low-pass, adaptive), in protocol order."""
    return tuple(c.name for c in CONDITIONS if c.paper)


def make_policy(name: str, context: ConditionContext | None = None) -> AssistPolicy:
    """The policy of condition ``name`` in ``context`` (default: no path, defaults)."""
    return get_condition(name).build(context or ConditionContext())
