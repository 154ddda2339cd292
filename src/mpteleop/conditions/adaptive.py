"""``adaptive``: the belief-subsampled library with the default intent model."""

from __future__ import annotations

import dataclasses

from mpteleop.assist.adaptive import AdaptivePolicy
from mpteleop.assist.base import AssistPolicy
from mpteleop.assist.safe import SafePolicy
from mpteleop.conditions.base import Condition, ConditionContext
from mpteleop.intent.config import IntentConfig


def intent_config() -> IntentConfig:
    """The intent model of ``adaptive``: the defaults (the anticipating model)."""
    return IntentConfig()


def build_adaptive(ctx: ConditionContext, default=intent_config) -> AssistPolicy:
    """An :class:`AdaptivePolicy` with ``ctx.intent`` (else ``default()``) and the known path.

    With a map (``ctx.pruner``) it chooses among the safe primitives (:class:`SafePolicy`),
    and the map is the world of its free-space path hypothesis (``free_space``).
    """
    policy = AdaptivePolicy(
        ctx.intent or default(),
        reference_path=ctx.reference_path,
        record_belief=ctx.record_belief,
        world=ctx.pruner,
    )
    if ctx.pruner is None:
        return policy
    return SafePolicy(policy, ctx.pruner)


CONDITION = Condition(
    name="adaptive",
    summary="adaptive subsampling with the default (anticipating) intent model",
    role="product",
    build=lambda ctx: build_adaptive(ctx, intent_config),
    intent=lambda: intent_config(),
    hashed=lambda: {"intent": dataclasses.asdict(intent_config())},
    paper=True,
    label="adaptive",
    color="tab:blue",
)
