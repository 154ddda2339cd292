"""``none``: no assistance; the raw stick selects the nearest primitive (Eq. 16)."""

from mpteleop.assist.direct import DirectPolicy
from mpteleop.conditions.base import Condition

CONDITION = Condition(
    name="none",
    summary="no assistance: the nearest primitive to the raw stick",
    role="product",
    build=lambda ctx: DirectPolicy(),
    paper=True,
    label="no assistance",
    color="tab:gray",
)
