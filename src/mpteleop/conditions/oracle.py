"""``oracle``: a ruler told the simulated operator's intent (a diagnostic bound)."""

from __future__ import annotations

from mpteleop.assist.oracle import ORACLE_HALF_WIDTH, OraclePolicy
from mpteleop.conditions.base import Condition, ConditionContext


def build_oracle(ctx: ConditionContext) -> OraclePolicy:
    """The oracle ruler; needs ``ctx.intent_source``."""
    if ctx.intent_source is None:
        raise ValueError("the oracle condition needs intent_source (the operator's intent)")
    return OraclePolicy(ctx.intent_source)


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
