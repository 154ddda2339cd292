"""``lowpass``: an EMA on the raw stick, then the nearest primitive (the paper's baseline)."""

from mpteleop.assist.lowpass import LowPassPolicy
from mpteleop.conditions.base import Condition

CONDITION = Condition(
    name="lowpass",
    summary="EMA low-pass filter on the raw stick (weight lowpass_alpha of the newest input)",
    role="product",
    build=lambda ctx: LowPassPolicy(alpha=ctx.lowpass_alpha, rate=ctx.lowpass_rate),
    settings=("lowpass_rate", "lowpass_alpha"),
    paper=True,
    label="low-pass α=0.5",
    color="tab:orange",
)
