"""Assistance policies: raw stick input → a primitive of the library."""

from mpteleop.assist.adaptive import AdaptivePolicy
from mpteleop.assist.base import AssistPolicy, PolicyContext, Selection
from mpteleop.assist.direct import DirectPolicy
from mpteleop.assist.lowpass import LowPassPolicy
from mpteleop.assist.oracle import OraclePolicy
from mpteleop.assist.selector import check_stick, select_in_set, select_per_axis

POLICIES = ("direct", "lowpass", "adaptive")  # the oracle ruler is a diagnostic, not listed

__all__ = [
    "POLICIES",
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
