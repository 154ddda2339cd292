"""Assistance policies: raw stick input → a primitive of the library.

The conditions that name them are in :mod:`mpteleop.conditions`; ``none`` runs
:class:`DirectPolicy` (the raw stick's nearest primitive).
"""

from mpteleop.assist.adaptive import AdaptivePolicy
from mpteleop.assist.base import AssistPolicy, PolicyContext, Selection
from mpteleop.assist.direct import DirectPolicy
from mpteleop.assist.lowpass import LowPassPolicy
from mpteleop.assist.oracle import OraclePolicy
from mpteleop.assist.selector import check_stick, select_in_set, select_per_axis

__all__ = [
    "AdaptivePolicy",
    "AssistPolicy",
    "DirectPolicy",
    "LowPassPolicy",
    "OraclePolicy",
    "PolicyContext",
    "Selection",
    "check_stick",
    "select_in_set",
    "select_per_axis",
]
