"""``nearest-safe``: prune the primitives that would come too close, then Eq. 16 (no intent)."""

from mpteleop.assist.direct import DirectPolicy
from mpteleop.assist.safe import SafePolicy
from mpteleop.conditions.base import Condition

CONDITION = Condition(
    name="nearest-safe",
    summary="the safe primitive nearest to the raw stick (pruned against the map; no intent)",
    role="product",
    build=lambda ctx: SafePolicy(DirectPolicy(), ctx.safety_pruner()),
    label="nearest safe",
    color="tab:green",
    needs_world=True,
)
