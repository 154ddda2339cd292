"""Low-pass baseline: an exponential moving average on the raw input, then Eq. (16)."""

from __future__ import annotations

import numpy as np

from mpteleop.assist.base import PolicyContext, Selection
from mpteleop.assist.selector import finite_stick, select_per_axis
from mpteleop.primitives.library import PrimitiveLibrary

RATES = ("input", "tick")


class LowPassPolicy:
    """``y ← α u + (1 − α) y`` on the stick, then the nearest primitive of the library.

    Parameters
    ----------
    alpha : float, default=0.5
        EMA weight of the newest input, in (0, 1] (the paper uses 0.5; 1 = no filter).
    rate : {"input", "tick"}, default="input"
        ``"input"``: the filter updates on each input event only (the paper's "filter on
        previous inputs": an input held still is not re-applied, so one step in the stick
        moves the command half-way and the operator must push again). ``"tick"``: the filter
        updates at every loop tick (10 Hz) on the held stick, so it converges to a held
        input with time constant ≈ 0.14 s at α = 0.5.
    """

    name = "lowpass"

    def __init__(self, alpha: float = 0.5, rate: str = "input") -> None:
        if not (np.isfinite(alpha) and 0.0 < alpha <= 1.0):
            raise ValueError(f"alpha must be in (0, 1], got {alpha}")
        if rate not in RATES:
            raise ValueError(f"rate must be one of {RATES}, got {rate!r}")
        self.alpha = float(alpha)
        self.rate = rate
        self.filtered: np.ndarray | None = None

    def reset(self, library: PrimitiveLibrary, *, seed: int | None = None) -> None:
        """Clear the filter: the episode's first input initialises it (``seed`` is unused)."""
        self.filtered = None

    def select(self, t: float, stick: np.ndarray, new_input: bool, context: PolicyContext):
        """Filter ``stick`` (q,), then select the primitive nearest to the filtered input.

        With ``rate="input"`` only new inputs update the filter (otherwise None: keep the
        current primitive); with ``rate="tick"`` every call does.

        Returns
        -------
        Selection or None
            The nearest flat index, with the whole library available;
            ``info["filtered"]`` is the filter output (q,), stick units.
        """
        if not new_input and self.rate == "input":
            return None
        stick = finite_stick(context.library.space, stick)  # before the filter state changes
        if self.filtered is None:
            self.filtered = np.array(stick, dtype=float)
        else:
            self.filtered = self.alpha * stick + (1.0 - self.alpha) * self.filtered
        lib = context.library
        idx = select_per_axis(lib.space, self.filtered)
        return Selection(idx, None, lib.size, {"filtered": self.filtered.copy()})
