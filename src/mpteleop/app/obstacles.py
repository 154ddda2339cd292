"""What the live window shows of a world with obstacles: the layer, the safe set, the HUD.

The window draws the map's blocked cells (what the assistance sees and prunes against)
with the true shapes outlined over them (what the vehicle hits; contacts are counted
against them). :class:`SafetyView` says, after every tick, which primitives of the fan are
safe and what the heads-up display shows of the pruning:

* normally, the policy's own check of the tick (a pruning policy's ``last``
  :class:`~mpteleop.world.PruneResult`); a condition that does not prune shows none;
* blinded (the experiment mode), the same check made by a :class:`~mpteleop.world.Pruner`
  of the scenario's map with the platform's rule, for every condition alike, so a frame
  does not tell the conditions apart.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mpteleop.app.snapshot import ObstacleLayer
from mpteleop.world.pruning import Pruner, PruneResult, SafetyConfig
from mpteleop.world.shapes import Box, Disc

__all__ = ["SafetyView", "obstacle_layer"]


def obstacle_layer(scenario) -> ObstacleLayer | None:
    """The drawn obstacles of ``scenario`` (None without a world).

    Raises
    ------
    ValueError
        If the scenario's map is rotated (the layer is drawn axis-aligned).
    """
    world, grid = getattr(scenario, "world", None), getattr(scenario, "map", None)
    if world is None or grid is None:
        return None
    x0, y0, yaw = grid.origin
    if yaw != 0.0:
        raise ValueError(f"the window draws unrotated maps only; this one has yaw {yaw} rad")
    discs = [(s.x, s.y, s.radius) for s in world.shapes if isinstance(s, Disc)]
    boxes = [(s.x0, s.y0, s.x1, s.y1) for s in world.shapes if isinstance(s, Box)]
    return ObstacleLayer(
        blocked=np.array(grid.blocked, dtype=bool),
        resolution=float(grid.resolution),
        origin=(float(x0), float(y0)),
        discs=np.array(discs, dtype=float).reshape(-1, 3),
        boxes=np.array(boxes, dtype=float).reshape(-1, 4),
    )


class SafetyView:
    """The safe set and the obstacle HUD of each tick of an env among obstacles.

    Parameters
    ----------
    env : TeleopEnv
    safety : SafetyConfig
        The platform's pruning rule (for the blinded check).
    blind : bool, default=False
        Check with the scenario's map for every condition (experiment mode) instead of
        showing the policy's own check.
    """

    def __init__(self, env, safety: SafetyConfig, *, blind: bool = False) -> None:
        self.env = env
        self.blind = bool(blind)
        self.active = env.map is not None
        self.pruner = Pruner(env.map, safety) if self.active and self.blind else None
        self._reason = ""

    def reset(self) -> None:
        """Forget the previous episode."""
        self._reason = ""

    def result(self, t: float) -> PruneResult | None:
        """The check shown for the tick at ``t`` s (None: nothing is pruned)."""
        env = self.env
        if self.pruner is not None:
            return self.pruner.check(env.library, env.trajectory.state_at(t), now=t)
        last = getattr(env.policy, "last", None)
        return last if isinstance(last, PruneResult) else None

    def update(self, info: dict[str, Any]) -> tuple[np.ndarray | None, dict[str, Any]]:
        """The safe mask (K,) or None and the HUD values after the tick of ``info``.

        HUD: ``clearance_m`` (the map's clearance of the footprint's edge, m: negative
        within the footprint of a blocked cell), ``contacts``, ``stop_reason`` and, with a
        safe set, ``n_safe``; empty without a map.
        """
        env = self.env
        if not self.active:
            return None, {}
        record = info["record"]
        result = self.result(float(info["t"]))
        if result is not None:
            self._reason = result.reason
        elif "stop_reason" in record.info:
            self._reason = str(record.info["stop_reason"])
        elif record.switched:
            self._reason = ""
        reason = "stale input" if record.stale else self._reason
        position = np.asarray(info["state"].position, dtype=float)
        radius = env.footprint_radius or 0.0
        hud: dict[str, Any] = {
            "clearance_m": float(env.map.clearance(position[None])[0]) - radius,
            "contacts": int(info.get("collisions", 0)),
            "stop_reason": reason if record.index == -1 else "",
        }
        if result is None:
            return None, hud
        hud["n_safe"] = result.n_safe
        return np.asarray(result.safe, dtype=bool).copy(), hud
