"""No assistance: the nearest primitive of the full library to the raw input."""

from __future__ import annotations

import numpy as np

from mpteleop.assist.base import PolicyContext, Selection
from mpteleop.assist.selector import nearest_allowed, select_per_axis
from mpteleop.primitives.library import PrimitiveLibrary


class DirectPolicy:
    """Eq. (16) over the whole library.

    The operator's input passes through unchanged up to the grid resolution. Under a
    safety layer (``context.allowed``) it is the nearest *safe* primitive.
    """

    name = "direct"

    def __init__(self) -> None:
        self.library: PrimitiveLibrary | None = None

    def reset(self, library: PrimitiveLibrary, *, seed: int | None = None) -> None:
        """Start an episode on ``library`` (``seed`` is unused: nothing is random)."""
        self.library = library

    def select(self, t: float, stick: np.ndarray, new_input: bool, context: PolicyContext):
        """The primitive of the whole library nearest to ``stick`` (q,), on new inputs.

        Returns
        -------
        Selection or None
            The nearest flat index, with all ``library.size`` primitives available (or the
            allowed ones, when ``context.allowed`` has any); None when ``new_input`` is
            false (keep the current primitive).
        """
        if not new_input:
            return None
        lib = context.library
        if context.allowed is not None and context.allowed.any():
            return Selection(*nearest_allowed(lib.space, stick, context.allowed))
        return Selection(select_per_axis(lib.space, stick), None, lib.size)
