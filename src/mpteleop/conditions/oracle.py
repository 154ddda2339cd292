"""``oracle``: a ruler told the simulated operator's intent (a diagnostic bound)."""

from __future__ import annotations

from mpteleop.assist.base import AssistPolicy
from mpteleop.assist.oracle import ORACLE_HALF_WIDTH, OraclePolicy
from mpteleop.assist.safe import SafePolicy
from mpteleop.conditions.base import Condition, ConditionContext


def build_oracle(ctx: ConditionContext) -> AssistPolicy:
    """The oracle ruler; needs ``ctx.intent_source``.

    With a map (``ctx.pruner``) it chooses among the safe primitives, as ``adaptive`` does,
    so among obstacles it bounds what any intent model behind the same pruning can give.
    """
    if ctx.intent_source is None:
        raise ValueError("the oracle condition needs intent_source (the operator's intent)")
    policy = OraclePolicy(ctx.intent_source)
    if ctx.pruner is None:
        return policy
    return SafePolicy(policy, ctx.pruner)


CONDITION = Condition(
    name="oracle",
    summary=f"ruler: offers the primitives within ±{ORACLE_HALF_WIDTH} grid steps of the "
    "simulated operator's true intent (a bound, not an assistance)",
    role="ruler",
    build=build_oracle,
    hashed=lambda: {"oracle_half_width": ORACLE_HALF_WIDTH},
    label="oracle ruler",
    color="tab:purple",
)
