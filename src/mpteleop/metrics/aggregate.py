"""Aggregation of per-trial metrics: mean ± std per group, and relative change.

Conventions
-----------
- The standard deviation is the sample standard deviation (``ddof=1``); it is NaN for a
  single value (undefined), never an error.
- The relative change of a treatment against a reference is
  ``(mean(treatment) - mean(reference)) / |mean(reference)|`` as a fraction (−0.13 means
  13 % lower); NaN when the reference mean is 0 or a side has no values.
- NaN values propagate by default; ``omit_nan=True`` drops them first (e.g. lap times of
  laps that were never completed — count them separately).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["MeanStd", "condition_table", "group_values", "mean_std", "relative_change"]


@dataclass(frozen=True)
class MeanStd:
    """Mean and sample standard deviation of a group of values.

    Attributes
    ----------
    mean : float
        Arithmetic mean.
    std : float
        Sample standard deviation (ddof=1); NaN when ``n < 2``.
    n : int
        Number of values used.

    Examples
    --------
    >>> str(MeanStd(0.4512, 0.0321, 5))
    '0.451 ± 0.032'
    """

    mean: float
    std: float
    n: int

    def format(self, precision: int = 3) -> str:
        """``"mean ± std"`` with ``precision`` decimals.

        Parameters
        ----------
        precision : int, default=3
            Number of decimals.

        Returns
        -------
        str
        """
        return f"{self.mean:.{precision}f} ± {self.std:.{precision}f}"

    def __str__(self) -> str:
        return self.format()


def _values(values: ArrayLike, omit_nan: bool) -> np.ndarray:
    v = np.asarray(values, dtype=float).ravel()
    return v[~np.isnan(v)] if omit_nan else v


def mean_std(values: ArrayLike, *, omit_nan: bool = False) -> MeanStd:
    """Mean and sample standard deviation (ddof=1) of per-trial values.

    Parameters
    ----------
    values : array_like
        Per-trial values (flattened).
    omit_nan : bool, default=False
        Drop NaN values first.

    Returns
    -------
    MeanStd
        Mean, std (NaN for a single value) and count.

    Raises
    ------
    ValueError
        If there are no values (after dropping NaN).

    Examples
    --------
    >>> mean_std([1.0, 2.0, 3.0])
    MeanStd(mean=2.0, std=1.0, n=3)
    """
    v = _values(values, omit_nan)
    if v.size == 0:
        raise ValueError("no values to aggregate")
    std = float(np.std(v, ddof=1)) if v.size > 1 else float("nan")
    return MeanStd(mean=float(np.mean(v)), std=std, n=int(v.size))


def relative_change(treatment: ArrayLike, reference: ArrayLike, *, omit_nan: bool = False) -> float:
    """Relative change of the treatment mean against the reference mean.

    Parameters
    ----------
    treatment : array_like
        Per-trial values of the treatment condition (e.g. adaptive).
    reference : array_like
        Per-trial values of the reference condition (e.g. none).
    omit_nan : bool, default=False
        Drop NaN values first.

    Returns
    -------
    float
        ``(mean(treatment) - mean(reference)) / |mean(reference)|``; NaN if the reference
        mean is 0 or either side is empty.

    Examples
    --------
    >>> round(relative_change([0.87, 0.87], [1.0, 1.0]), 6)
    -0.13
    """
    t = _values(treatment, omit_nan)
    r = _values(reference, omit_nan)
    if t.size == 0 or r.size == 0:
        return float("nan")
    mr = float(np.mean(r))
    if mr == 0:
        return float("nan")
    return (float(np.mean(t)) - mr) / abs(mr)


def group_values(
    rows: Iterable[Mapping[str, Any]], value: str, by: Sequence[str]
) -> dict[tuple, list[float]]:
    """Collect ``row[value]`` per group given by the ``by`` keys.

    Parameters
    ----------
    rows : iterable of mapping
        Flat per-trial rows, e.g. from :func:`~mpteleop.metrics.summarize`.
    value : str
        Key of the value to collect.
    by : sequence of str
        Keys defining a group.

    Returns
    -------
    dict of tuple to list of float
        Group key tuple (in ``by`` order) to its values, in order of first appearance.

    Raises
    ------
    KeyError
        If a row lacks ``value`` or a ``by`` key.

    Examples
    --------
    >>> group_values([{"op": "a", "h": 1}, {"op": "b", "h": 2}, {"op": "a", "h": 3}], "h", ["op"])
    {('a',): [1.0, 3.0], ('b',): [2.0]}
    """
    out: dict[tuple, list[float]] = {}
    for row in rows:
        key = tuple(row[k] for k in by)
        out.setdefault(key, []).append(float(row[value]))
    return out


def condition_table(
    rows: Iterable[Mapping[str, Any]],
    value: str,
    *,
    group_by: Sequence[str] = ("operator",),
    condition_key: str = "condition",
    treatment: str = "adaptive",
    reference: str = "none",
    overall: bool = True,
    omit_nan: bool = False,
) -> list[dict[str, Any]]:
    """Report table: mean ± std per group and condition, and treatment-vs-reference change.

    Parameters
    ----------
    rows : iterable of mapping
        Flat per-trial rows holding ``value``, ``condition_key`` and the ``group_by`` keys.
    value : str
        Metric to tabulate (e.g. ``"steering_entropy"``).
    group_by : sequence of str, default=("operator",)
        Keys defining a table row.
    condition_key : str, default="condition"
        Key naming the condition of a trial.
    treatment : str, default="adaptive"
        Condition whose change is reported.
    reference : str, default="none"
        Condition it is compared against.
    overall : bool, default=True
        Append a row pooling all trials, with every ``group_by`` key set to ``"all"``.
    omit_nan : bool, default=False
        Drop NaN values first.

    Returns
    -------
    list of dict
        One dict per group (order of first appearance): the ``group_by`` keys, then for each
        condition c (order of first appearance) ``c_mean``, ``c_std`` (ddof=1) and ``c_n``
        (NaN/NaN/0 when the group has no trials of c), then ``relative_change``
        (see :func:`relative_change`; NaN if either condition is missing).

    Examples
    --------
    >>> rows = [{"operator": "o1", "condition": c, "h": h}
    ...         for c, h in [("none", 1.0), ("none", 1.2), ("adaptive", 0.9), ("adaptive", 1.0)]]
    >>> t = condition_table(rows, "h", overall=False)
    >>> t[0]["none_mean"], t[0]["adaptive_mean"], round(t[0]["relative_change"], 4)
    (1.1, 0.95, -0.1364)
    """
    rows = list(rows)
    by = list(group_by)
    conditions = list(dict.fromkeys(r[condition_key] for r in rows))
    per = group_values(rows, value, by + [condition_key])
    groups = list(dict.fromkeys(k[:-1] for k in per))
    pooled: dict[tuple, list[float]] = {}
    if overall:
        for k, v in per.items():
            pooled.setdefault(("all",) * len(by) + (k[-1],), []).extend(v)
        groups.append(("all",) * len(by))
    cells = {**per, **pooled}
    table = []
    for g in groups:
        out: dict[str, Any] = dict(zip(by, g, strict=False))
        for c in conditions:
            vals = _values(cells.get(g + (c,), []), omit_nan)
            if vals.size:
                ms = mean_std(vals)
                out.update({f"{c}_mean": ms.mean, f"{c}_std": ms.std, f"{c}_n": ms.n})
            else:
                out.update({f"{c}_mean": math.nan, f"{c}_std": math.nan, f"{c}_n": 0})
        out["relative_change"] = relative_change(
            cells.get(g + (treatment,), []), cells.get(g + (reference,), []), omit_nan=omit_nan
        )
        table.append(out)
    return table
