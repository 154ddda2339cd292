"""The time-to-collision rule of Nav2's ``AssistedTeleop``, as a baseline.

Every tick the operator's command (the primitive nearest to the stick, Eq. 16) is
projected as a constant twist from the current pose over ``horizon`` s (1 s) in
``step`` s (0.1 s) steps. At the first projected pose whose clearance is below the
footprint radius plus margin (at time ``t_c``), the command is scaled by ``t_c / horizon``
(speed and turn rate alike: the same arc, slower); when the first step already collides,
the robot stops. It never steers: it only slows down along the operator's arc.
"""

from __future__ import annotations

import numpy as np

from mpteleop.assist.base import STOP_INDEX, PolicyContext, Selection
from mpteleop.assist.selector import select_per_axis
from mpteleop.primitives.library import PrimitiveLibrary, forward_arcs
from mpteleop.world.pruning import Pruner


class SafetyScalePolicy:
    """Scale the operator's twist by the projected time to collision.

    Parameters
    ----------
    pruner : Pruner
        The map and the footprint (its radius and margin are the collision envelope).
    horizon : float, default=1.0
        Projection time, s.
    step : float, default=0.1
        Projection step, s.
    """

    name = "safety-scale"

    def __init__(self, pruner: Pruner, horizon: float = 1.0, step: float = 0.1) -> None:
        if not (np.isfinite(horizon) and np.isfinite(step) and 0 < step <= horizon):
            raise ValueError(f"need 0 < step <= horizon, got step={step}, horizon={horizon}")
        self.pruner = pruner
        self.horizon = float(horizon)
        self.step = float(step)
        self._index: int | None = None

    def reset(self, library: PrimitiveLibrary, *, seed: int | None = None) -> None:
        """Start an episode (nothing is random)."""
        self._index = None

    def select(
        self, t: float, stick: np.ndarray, new_input: bool, context: PolicyContext
    ) -> Selection | None:
        """The operator's primitive with its command scaled (``info["scale"]`` in [0, 1])."""
        lib = context.library
        if new_input or self._index is None:
            self._index = select_per_axis(lib.space, stick)
        index = self._index
        command = lib.commands(index)[0]
        scale, reason = self.scale(lib, context, command, t)
        info = {"scale": scale, "stop_reason": reason}
        if scale <= 0.0:
            return Selection(STOP_INDEX, None, 0, info)
        out = command.copy()
        out[:2] *= scale  # v_x and ω: the same arc, slower (v_z is left to the operator)
        return Selection(index, None, lib.size, info, command=out)

    def scale(self, lib: PrimitiveLibrary, context: PolicyContext, command, t: float):
        """``(t_c / horizon, reason)`` for ``command`` (3,) from the current pose."""
        pruner = self.pruner
        grid = pruner.grid
        state = context.state
        if grid is None or grid.is_stale(t, pruner.config.max_age):
            return 0.0, "no map" if grid is None else "stale map"
        n = int(round(self.horizon / self.step))
        times = self.step * np.arange(1, n + 1)
        poses = forward_arcs(state.position, state.yaw, command[None], times, order=0)["x"][0]
        envelope = pruner.config.footprint_radius + pruner.config.margin
        hits = np.flatnonzero(grid.clearance(poses) < envelope)
        if hits.size == 0:
            return 1.0, ""
        first = int(hits[0])
        if first == 0:
            return 0.0, "blocked"
        return float(times[first] / self.horizon), ""
