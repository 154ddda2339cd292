"""The ``oracle`` ruler: an assistance told the operator's true intent (a diagnostic).

It offers only the primitives within ±``half_width`` grid steps of the intent on every axis
and selects the one nearest to the raw input (Eq. 16). No intent predictor can know the
intent better, so its intent error bounds what a belief of that width could achieve for
that operator. It needs a simulated operator's ``last_intent()`` and is not a product
feature: a real operator's intent is unknown.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mpteleop.assist.base import PolicyContext, Selection
from mpteleop.assist.selector import select_per_axis
from mpteleop.primitives.library import PrimitiveLibrary

#: Default half-width of the offered band, grid steps (≈ the band the default belief offers
#: around its forecast: ±2.4 prior standard deviations at K = N).
ORACLE_HALF_WIDTH = 2


class OraclePolicy:
    """Subsample to ±``half_width`` grid steps around the true intent, then Eq. (16).

    Parameters
    ----------
    intent_source : callable () -> ndarray (q,) or None
        The intent in stick units at the current tick (e.g. a simulated operator's
        ``last_intent``); None (no intent yet) offers the whole library.
    half_width : int, default=2
        Grid steps on each side of the intent, ≥ 0 (0: the intent's nearest primitive only).
    """

    name = "oracle"

    def __init__(
        self, intent_source: Callable[[], np.ndarray | None], half_width: int = ORACLE_HALF_WIDTH
    ) -> None:
        if not callable(intent_source):
            raise TypeError("intent_source must be callable")
        if isinstance(half_width, bool) or not isinstance(half_width, (int, np.integer)):
            raise TypeError(f"half_width must be an integer, got {half_width!r}")
        if half_width < 0:
            raise ValueError(f"half_width must be >= 0, got {half_width}")
        self.intent_source = intent_source
        self.half_width = int(half_width)
        self.library: PrimitiveLibrary | None = None

    def reset(self, library: PrimitiveLibrary, *, seed: int | None = None) -> None:
        """Start a trial on ``library`` (nothing is random here)."""
        self.library = library

    def band(self, space, intent: np.ndarray) -> list[np.ndarray]:
        """Per-axis grid indices within ±half_width steps of ``intent`` (stick units)."""
        out = []
        for d, grid in enumerate(space.grids):
            c = int(grid.nearest_index(float(np.clip(intent[d], -1.0, 1.0))))
            out.append(
                np.arange(max(c - self.half_width, 0), min(c + self.half_width, grid.n - 1) + 1)
            )
        return out

    def select(self, t: float, stick: np.ndarray, new_input: bool, context: PolicyContext):
        """The primitive of the intent band nearest to ``stick`` (None without a new input)."""
        if not new_input:
            return None
        lib = context.library
        intent = self.intent_source()
        if intent is None or not np.all(np.isfinite(intent)):
            return Selection(select_per_axis(lib.space, stick), None, lib.size)
        band = self.band(lib.space, np.asarray(intent, dtype=float).reshape(-1))
        index = select_per_axis(lib.space, stick, band)
        n = int(np.prod([b.size for b in band]))
        cand = lib.space.ravel(band[0][:, None]) if lib.space.ndim == 1 else None
        return Selection(index, cand, n, {"intent": np.asarray(intent, dtype=float).copy()})
