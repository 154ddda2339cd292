"""``safety-scale``: the operator's twist slowed by its projected time to collision (Nav2)."""

from mpteleop.assist.safety_scale import SafetyScalePolicy
from mpteleop.conditions.base import Condition

CONDITION = Condition(
    name="safety-scale",
    summary="the raw stick's twist scaled by its time to collision over 1 s (never steers)",
    role="product",
    build=lambda ctx: SafetyScalePolicy(ctx.safety_pruner()),
    label="safety scale",
    color="tab:purple",
    needs_world=True,
)
