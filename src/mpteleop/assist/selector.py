"""The selector of Eq. (16): the available primitive nearest to the raw input.

Distance is Euclidean in normalised stick units (each axis scaled to [-1, 1]), so axes
with different physical units weigh equally. Ties go to the lowest flat library index.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mpteleop.actions import ActionSpace
from mpteleop.validators import real_array


def check_stick(space: ActionSpace, stick) -> np.ndarray:
    """Validate a stick reading: shape (q,) of real numbers → a new float array.

    A scalar is accepted for a one-axis space. Raises ``ValueError`` for another shape and
    for values that are not real numbers (bool, complex, strings, objects); NaN and
    infinity pass (the loop counts them as invalid readings).
    """
    arr = real_array("stick reading", stick)
    if arr.shape == () and space.ndim == 1:
        arr = arr.reshape(1)
    if arr.shape != (space.ndim,):
        raise ValueError(
            f"stick reading must have shape ({space.ndim},) for axes {space.names}, "
            f"got shape {arr.shape}"
        )
    return arr


def finite_stick(space: ActionSpace, stick) -> np.ndarray:
    """:func:`check_stick`, and every value finite (what a policy may be given)."""
    arr = check_stick(space, stick)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"stick reading must be finite, got {arr}")
    return arr


def select_in_set(space: ActionSpace, stick: np.ndarray, candidates: np.ndarray) -> int:
    """Flat index in ``candidates`` (any flat indices) nearest to ``stick`` (q,)."""
    stick = finite_stick(space, stick)
    cand = np.unique(np.asarray(candidates, dtype=np.intp))  # sorted: ties → lowest
    if cand.size == 0:
        raise ValueError("the candidate set is empty")
    dist2 = np.sum((space.normalized(cand) - stick) ** 2, axis=1)
    return int(cand[np.argmin(dist2)])


def select_in_mask(space: ActionSpace, stick: np.ndarray, mask: np.ndarray) -> int:
    """Flat index nearest to ``stick`` (q,) among those ``mask`` (N,) keeps.

    The same as ``select_in_set(space, stick, np.flatnonzero(mask))`` (the same sums in the
    same order, ties to the lowest index) without listing the set: the squared distances
    are summed per axis over the grid, so a three-axis library of 101³ primitives costs a
    few ms instead of a sort of its safe set.
    """
    stick = finite_stick(space, stick)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (space.size,):
        raise ValueError(f"a mask of the library has shape ({space.size},), got {mask.shape}")
    if not mask.any():
        raise ValueError("the candidate set is empty")
    dist2 = np.zeros(())
    for d, grid in enumerate(space.grids):
        shape = [1] * space.ndim
        shape[d] = grid.n
        dist2 = dist2 + ((grid.normalized_values - stick[d]) ** 2).reshape(shape)
    return int(np.argmin(np.where(mask.reshape(space.shape), dist2, np.inf)))


def nearest_allowed(
    space: ActionSpace, stick: np.ndarray, mask: np.ndarray
) -> tuple[int, np.ndarray | None, int]:
    """The flat index nearest to ``stick`` among ``mask`` (N,), the set and its size.

    The set is listed (flat indices) for a one-axis space only; with more axes it is None
    (a three-axis library's safe set has up to 101³ members, too many to list or log).
    """
    if space.ndim == 1:
        allowed = np.flatnonzero(mask)
        return select_in_set(space, stick, allowed), allowed, int(allowed.size)
    return select_in_mask(space, stick, mask), None, int(np.count_nonzero(mask))


def _nearest_on_grid(grid, u: float) -> int:
    """``argmin |grid − u|`` over the whole grid (lowest index on ties).

    Computed from the arithmetic estimate and its two neighbours: distances along a sorted
    grid are unimodal, so the minimum is within one index of the estimate.
    """
    vals = grid.normalized_values
    guess = int(grid.nearest_index(u))
    best, best_d = guess, abs(vals[guess] - u)
    for j in (guess - 1, guess + 1):
        if 0 <= j < grid.n:
            dj = abs(vals[j] - u)
            if dj < best_d or (dj == best_d and j < best):
                best, best_d = j, dj
    return best


def select_per_axis(
    space: ActionSpace, stick: np.ndarray, candidates: Sequence[np.ndarray] | None = None
) -> int:
    """Nearest primitive when the available set is a product of per-axis index sets.

    For a product set, the Euclidean nearest point is the per-axis nearest value, so
    each axis is searched alone (``candidates[d]``: grid indices of axis d; None: all).
    """
    stick = finite_stick(space, stick)
    multi = np.empty(space.ndim, dtype=np.intp)
    for d, grid in enumerate(space.grids):
        if candidates is None or candidates[d] is None:
            multi[d] = _nearest_on_grid(grid, float(stick[d]))
            continue
        else:
            idx = np.unique(np.asarray(candidates[d], dtype=np.intp))
            if idx.size == 0:
                raise ValueError(f"the candidate set of axis {grid.name!r} is empty")
        multi[d] = idx[np.argmin(np.abs(grid.normalized_values[idx] - stick[d]))]
    return int(space.ravel(multi))
