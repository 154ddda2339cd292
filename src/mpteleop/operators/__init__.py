"""Operators: simulated humans and input devices behind one small protocol.

An operator turns observed vehicle states into stick readings (:class:`Operator`). It is
defined independently of the assistance and is identical across study conditions. The
simulated operator (:class:`SimulatedOperator`) models perception delay, pure-pursuit
intent, intermittent satisficing decisions, neuromuscular lag, motor noise and tremor, and
the device (dead zone, resolution); presets ``"A"``, ``"B"``, ``"C"`` (practised) and
``"N1"``–``"N3"`` (novices) in :data:`OPERATORS`. :class:`ScriptedIntentOperator` drives the
same hand and device with a scripted intent (an open-loop stream with a known intent).
"""

from mpteleop.operators.base import Operator, PathLike
from mpteleop.operators.presets import DESCRIPTIONS, OPERATORS, get_operator
from mpteleop.operators.scripted_intent import ScriptedIntentOperator
from mpteleop.operators.simulated import OperatorParams, SimulatedOperator

__all__ = [
    "DESCRIPTIONS",
    "OPERATORS",
    "Operator",
    "OperatorParams",
    "PathLike",
    "ScriptedIntentOperator",
    "SimulatedOperator",
    "get_operator",
]
