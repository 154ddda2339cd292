"""A safety layer over any policy: prune the library, then let the policy choose.

Every tick the :class:`~mpteleop.world.Pruner` checks the library at the current state
and puts the safe set into :attr:`PolicyContext.allowed`, so the wrapped policy decides
among safe primitives only (the adaptive policy's belief is drawn on them too). Then:

* the wrapped policy's choice is executed when it is safe;
* when it keeps the current primitive (no new input) and that primitive is still safe,
  nothing changes;
* otherwise (its choice, or the primitive being executed, is no longer safe) the safe
  primitive nearest to the stick (Eq. 16 over the safe set) is executed, and the layer
  re-decides so at every tick, held stick or not, until the stick's own primitive is
  safe again (so an override never outlasts the obstacle that caused it);
* when no primitive is safe, the stop: zero speed (a ground robot brakes to rest, a
  quadrotor brakes and hovers) through the same snap-continuous blend as every switch,
  while turning on the spot at the yaw rate of the primitive nearest to the stick, so the
  operator can still turn towards a way out (a disc-shaped robot that turns on the spot
  does not move). A held stick resumes as soon as a safe primitive exists again.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mpteleop.assist.base import STOP_INDEX, AssistPolicy, PolicyContext, Selection
from mpteleop.assist.selector import nearest_allowed, select_per_axis
from mpteleop.primitives.library import ForwardArcLibrary, PrimitiveLibrary
from mpteleop.world.pruning import Pruner, planar_pairs

#: Most trajectories pruned at every tick: a forward-arc library's (v_x, ω) pairs (its
#: v_z values are checked against altitude alone), any other library's primitives. The
#: 101³ three-axis library has 101² pairs.
MAX_PRUNED_PRIMITIVES = 20_000


def check_prunable(library: PrimitiveLibrary) -> None:
    """Raise ValueError unless the whole ``library`` can be pruned at every tick.

    At most :data:`MAX_PRUNED_PRIMITIVES` trajectories: a forward-arc library's distinct
    (v_x, ω) pairs, another library's primitives.
    """
    n = planar_pairs(library)
    if n <= MAX_PRUNED_PRIMITIVES:
        return
    what = "distinct (v_x, ω) pairs" if isinstance(library, ForwardArcLibrary) else "primitives"
    raise ValueError(
        f"pruning checks the whole library every tick: its {n} {what} exceed "
        f"{MAX_PRUNED_PRIMITIVES} (a forward-arc library is checked by its (v_x, ω) pairs, "
        "any other by its primitives)"
    )


class SafePolicy:
    """``inner`` restricted to the primitives ``pruner`` finds safe.

    Parameters
    ----------
    inner : AssistPolicy
        The policy that chooses among safe primitives (``direct``: nearest safe).
    pruner : Pruner
        The map and the safety rule.

    Attributes
    ----------
    last : PruneResult or None
        The latest check (for drawing and diagnostics).
    """

    def __init__(self, inner: AssistPolicy, pruner: Pruner) -> None:
        self.inner = inner
        self.pruner = pruner
        self.name = inner.name
        self.last = None
        self._overriding = False

    @property
    def available(self):
        """The wrapped policy's offered set (``available``; None if it has none), for drawing."""
        return getattr(self.inner, "available", None)

    def reset(self, library: PrimitiveLibrary, *, seed: int | None = None) -> None:
        """Start an episode (the library must be small enough to prune whole)."""
        check_prunable(library)
        self.inner.reset(library, seed=seed)
        self.last = None
        self._overriding = False

    def resume(self, library: PrimitiveLibrary) -> None:
        """A new episode keeping the wrapped policy's learnt state (where it keeps any)."""
        resume = getattr(self.inner, "resume", None)
        if resume is None:
            self.reset(library)
            return
        resume(library)
        self.last = None
        self._overriding = False

    def select(
        self, t: float, stick: np.ndarray, new_input: bool, context: PolicyContext
    ) -> Selection | None:
        """The wrapped policy's choice among safe primitives (see the module docstring).

        ``info`` gains ``n_safe``, ``clearance`` (m, the robot's own), ``escape`` and
        ``stop_reason`` ("" unless the stop was commanded for want of a safe primitive).
        """
        lib = context.library
        result = self.pruner.check(lib, context.state, now=t)
        self.last = result
        safe = result.safe
        context.allowed = safe
        chosen = self.inner.select(t, stick, new_input, context)
        info = {
            "n_safe": result.n_safe,
            "clearance": result.clearance,
            "escape": result.escape,
            "stop_reason": "",
        }
        current = context.current_index
        if chosen is not None and 0 <= chosen.index and safe[chosen.index]:
            self._overriding = False
            return dataclasses.replace(chosen, info={**chosen.info, **info})
        if chosen is None and not self._overriding:
            keep = safe[current] if current >= 0 else True
            if keep:
                return None
        if safe.any():
            index, allowed, n_allowed = nearest_allowed(lib.space, stick, safe)
            # until the stick's own primitive is safe again, re-decide at every tick
            self._overriding = index != select_per_axis(lib.space, stick)
            extra = chosen.info if chosen is not None else {}
            return Selection(index, allowed, n_allowed, {**extra, **info, "overridden": True})
        self._overriding = True
        info["stop_reason"] = result.reason
        return Selection(STOP_INDEX, None, 0, info, command=self._turn_on_the_spot(lib, stick))

    @staticmethod
    def _turn_on_the_spot(lib: PrimitiveLibrary, stick: np.ndarray) -> np.ndarray:
        """The stop command (3,) with the yaw rate of the primitive nearest to ``stick``."""
        command = np.array(lib.stop_command, dtype=float)
        command[1] = lib.commands(select_per_axis(lib.space, stick))[0][1]
        return command
