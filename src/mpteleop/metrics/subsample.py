"""Size of the available (subsampled) primitive set Γ̄ over time (Algorithm 1).

Algorithm 1 draws K indices with replacement from the belief; the available set is the set
of *distinct* drawn primitives. The functions here accept, per decision step, either that
count directly or the drawn indices (duplicates are counted once).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["SubsampleStats", "subsample_sizes", "subsample_stats"]


def subsample_sizes(candidates: Sequence[ArrayLike | int] | ArrayLike) -> NDArray[np.int64]:
    """Number of distinct candidate primitives at each decision step.

    Parameters
    ----------
    candidates : sequence of length S, or array_like of int of shape (S,)
        Per step, either an int (the set size) or an array of primitive indices: shape
        (K,) for flat indices (distinct values are counted) or (K, q) for per-dimension
        grid indices (distinct rows are counted). A 1-D integer array is read as S counts.

    Returns
    -------
    sizes : ndarray of int of shape (S,)
        Set size per step (≥ 0).

    Raises
    ------
    ValueError
        If a count is negative or not an integer, or an index array has more than 2
        dimensions.

    Examples
    --------
    >>> subsample_sizes([[3, 3, 5], [1], 4, []]).tolist()
    [2, 1, 4, 0]
    >>> subsample_sizes([[[0, 1], [0, 1], [1, 1]]]).tolist()
    [2]
    """
    if isinstance(candidates, np.ndarray) and candidates.ndim == 1:
        items: Sequence = candidates.tolist()
    else:
        items = candidates
    sizes = np.empty(len(items), dtype=np.int64)
    for k, c in enumerate(items):
        a = np.asarray(c)
        if a.ndim == 0:
            v = float(a)
            if not (np.isfinite(v) and v >= 0 and v == int(v)):
                raise ValueError(f"candidates[{k}] = {c!r} is not a non-negative integer count")
            sizes[k] = int(v)
        elif a.ndim == 1:
            sizes[k] = np.unique(a).shape[0]
        elif a.ndim == 2:
            sizes[k] = np.unique(a, axis=0).shape[0] if a.shape[0] else 0
        else:
            raise ValueError(f"candidates[{k}] has shape {a.shape}; expected (K,) or (K, q)")
    return sizes


@dataclass(frozen=True, eq=False)
class SubsampleStats:
    """Summary of the available-set size over a trial.

    Attributes
    ----------
    sizes : ndarray of int of shape (S,)
        Set size per decision step.
    mean, std, median : float
        Mean, population standard deviation (ddof=0) and median of ``sizes``.
    min, max : int
        Smallest and largest size.
    fraction : ndarray of shape (S,) or None
        ``sizes / library_size`` when the library size N was given.
    """

    sizes: NDArray[np.int64]
    mean: float
    std: float
    median: float
    min: int
    max: int
    fraction: NDArray[np.float64] | None


def subsample_stats(
    candidates: Sequence[ArrayLike | int] | ArrayLike, *, library_size: int | None = None
) -> SubsampleStats:
    """Set size over time and its summary statistics.

    Parameters
    ----------
    candidates : sequence of length S, or array_like of int of shape (S,)
        As in :func:`subsample_sizes` (counts or index arrays per step), S ≥ 1.
    library_size : int, optional
        Number N of primitives in the library, > 0; adds ``fraction = sizes / N``.

    Returns
    -------
    SubsampleStats
        Sizes and their mean, std (ddof=0), median, min and max.

    Raises
    ------
    ValueError
        If there are no steps or ``library_size`` is not positive.

    Examples
    --------
    >>> s = subsample_stats([10, 20, 30], library_size=100)
    >>> s.mean, s.min, s.max, s.fraction.tolist()
    (20.0, 10, 30, [0.1, 0.2, 0.3])
    """
    sizes = subsample_sizes(candidates)
    if sizes.shape[0] == 0:
        raise ValueError("no decision steps given")
    frac = None
    if library_size is not None:
        if library_size <= 0:
            raise ValueError(f"library_size must be > 0, got {library_size}")
        frac = sizes / float(library_size)
    return SubsampleStats(
        sizes=sizes,
        mean=float(sizes.mean()),
        std=float(sizes.std()),
        median=float(np.median(sizes)),
        min=int(sizes.min()),
        max=int(sizes.max()),
        fraction=frac,
    )
