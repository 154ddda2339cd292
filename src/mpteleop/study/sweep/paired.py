"""The paired ``treatment − reference`` difference of a metric, per group of sweep rows.

Trials of the two conditions pair up by (point, scenario, operator, trial number): they
share the trial seed, so the operator's noise is the same in both (common random numbers).
A group (the values of the figure's parameters, a scenario and an operator) pools the
pairs of every point with those values; its interval is the percentile bootstrap of
:func:`mpteleop.metrics.stats.paired_comparison`, drawn from one seeded Generator.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["paired_table"]

#: Extra entropy word of the bootstrap draws.
_STATS_KEY = 0x7061697273  # "pairs"


def _number(v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return math.nan
    return x


def paired_table(
    rows: Sequence[dict[str, Any]],
    by: Sequence[str],
    *,
    metric: str,
    treatment: str,
    reference: str,
    seed: int = 0,
    confidence: float = 0.95,
    order: Sequence[str] = (),
) -> list[dict[str, Any]]:
    """One row per group of ``by`` values × scenario × operator.

    Groups come in the order their ``by`` values are first seen, then by scenario and
    operator in ``order`` (names not in it after, as first seen).

    Parameters
    ----------
    rows : sequence of dict
        Sweep rows (``point``, the parameters, the ``trials.csv`` columns); failed trials
        (``status == "error"``) and non-finite values drop their pair.
    by : sequence of str
        The parameters a group is defined by (the figure's axes).
    metric, treatment, reference : str
    seed : int
        Seed of the bootstrap's Generator.

    Returns
    -------
    list of dict
        ``by`` values, ``scenario``, ``operator``, ``n_pairs``, the two means,
        ``mean_diff``, ``ci_low``, ``ci_high``, ``p_value``, ``n_points``.
    """
    from mpteleop.metrics.stats import paired_comparison

    groups: dict[tuple, dict[tuple, dict[str, float]]] = {}
    points: dict[tuple, set] = {}
    for r in rows:
        if r.get("status") == "error" or r.get("condition") not in (treatment, reference):
            continue
        key = (*(repr(r.get(b)) for b in by), r["scenario"], r["operator"])
        pair = (r["point"], r["trial"])
        groups.setdefault(key, {}).setdefault(pair, {})[r["condition"]] = _number(r.get(metric))
        points.setdefault(key, set()).add(r["point"])
    first = {}
    for r in rows:
        key = (*(repr(r.get(b)) for b in by), r["scenario"], r["operator"])
        first.setdefault(key, r)
    rank = {name: i for i, name in enumerate(order)}
    by_seen = {k[:-2]: i for i, k in reversed(list(enumerate(groups)))}
    keys = sorted(
        groups,
        key=lambda k: (by_seen[k[:-2]], rank.get(k[-2], len(rank)), rank.get(k[-1], len(rank))),
    )
    rng = np.random.default_rng(np.random.SeedSequence([seed, _STATS_KEY]))
    out = []
    for key in keys:
        pairs = groups[key]
        both = [p for p in pairs.values() if treatment in p and reference in p]
        a = np.array([p[reference] for p in both], float)
        b = np.array([p[treatment] for p in both], float)
        pc = paired_comparison(a, b, rng=rng, confidence=confidence)
        r = first[key]
        out.append(
            {
                **{name: r.get(name) for name in by},
                "scenario": r["scenario"],
                "operator": r["operator"],
                "metric": metric,
                "contrast": f"{treatment} - {reference}",
                "n_points": len(points[key]),
                "n_pairs": pc.n,
                f"{reference}_mean": pc.reference_mean,
                f"{treatment}_mean": pc.treatment_mean,
                "mean_diff": pc.mean_diff,
                "ci_low": pc.ci_low,
                "ci_high": pc.ci_high,
                "p_value": pc.p_value,
                "verdict": pc.verdict,
            }
        )
    return out
