"""``adaptive-paper``: adaptive subsampling with the paper's intent configuration."""

from __future__ import annotations

import dataclasses

from mpteleop.conditions.adaptive import build_adaptive
from mpteleop.conditions.base import Condition
from mpteleop.intent.config import IntentConfig, intent_preset


def intent_config() -> IntentConfig:
    """The paper's configuration: its bases, Table 3 LWPR as printed, rolling queue."""
    return intent_preset("paper")


CONDITION = Condition(
    name="adaptive-paper",
    summary="adaptive subsampling with the paper's configuration (its bases, Table 3 LWPR)",
    role="product",
    build=lambda ctx: build_adaptive(ctx, intent_config),
    intent=lambda: intent_config(),
    hashed=lambda: {"intent": dataclasses.asdict(intent_config())},
    label="adaptive (paper)",
    color="tab:green",
)
