"""The policy interface: (time, raw input, executed trajectory) → selected primitive."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from mpteleop.primitives.kinematics import MotionState
from mpteleop.primitives.library import PrimitiveLibrary

#: Index of the stop command (zero speed and yaw rate; hover for a quadrotor).
STOP_INDEX = -1


class PolicyContext:
    """What a policy may look at when it decides.

    Attributes
    ----------
    library : PrimitiveLibrary
    state : MotionState
        The reference trajectory's anchor moved to the decision time (computed on first
        access, so policies that do not look at it cost nothing).
    current_index : int
        Library index being executed (−1: stop command, −2: initial state).
    allowed : ndarray (N,) of bool, or None
        Primitives a policy may select (None: all); set by a safety layer that prunes
        the library before the policy decides.
    """

    def __init__(
        self,
        library: PrimitiveLibrary,
        state: MotionState | Callable[[], MotionState],
        current_index: int,
        allowed: np.ndarray | None = None,
    ) -> None:
        self.library = library
        self._state = state
        self.current_index = current_index
        self.allowed = allowed

    @property
    def state(self) -> MotionState:
        """The reference trajectory's anchor at the decision time (computed on first access)."""
        if callable(self._state):
            self._state = self._state()
        return self._state


@dataclass(frozen=True)
class Selection:
    """A policy's decision.

    Attributes
    ----------
    index : int
        Flat library index of the selected primitive; ``STOP_INDEX`` (−1): the stop
        command.
    candidates : ndarray of int, or None
        Flat indices that were available (None: the full library).
    n_candidates : int
        Size of the available set.
    info : dict
        Policy-specific diagnostics (e.g. belief statistics).
    command : ndarray (3,) or None
        A command to execute instead of the library's command of ``index`` (e.g. a twist
        scaled down near an obstacle); ``index`` then labels it. None: the library's.
    """

    index: int
    candidates: np.ndarray | None
    n_candidates: int
    info: dict = field(default_factory=dict)
    command: np.ndarray | None = None


@runtime_checkable
class AssistPolicy(Protocol):
    """Maps raw stick input to a primitive. Called by the loop at every input tick.

    ``stick`` is the latest valid, clamped reading (q,) in stick units; ``new_input``
    says whether it is a new input event. Return None to keep the current primitive
    (the loop keeps ``a_{t+1} = a_t``).
    """

    name: str

    def reset(self, library: PrimitiveLibrary, *, seed: int | None = None) -> None:
        """Prepare a new episode.

        Parameters
        ----------
        library : PrimitiveLibrary
            The primitives to select from.
        seed : int, optional
            Seed of the policy's random draws, if it makes any.
        """
        ...

    def select(
        self, t: float, stick: np.ndarray, new_input: bool, context: PolicyContext
    ) -> Selection | None:
        """Decide the primitive to execute from the input at time ``t``.

        Parameters
        ----------
        t : float
            Episode time, s.
        stick : ndarray of shape (q,)
            Latest valid, clamped stick reading, stick units.
        new_input : bool
            Whether ``stick`` is a new input event.
        context : PolicyContext
            The library, the reference state and the index being executed.

        Returns
        -------
        Selection or None
            The selected primitive, or None to keep the current one.
        """
        ...
