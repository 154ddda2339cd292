"""Tests of mean ± std and relative-change aggregation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpteleop.metrics import MeanStd, condition_table, group_values, mean_std, relative_change


def test_mean_std_uses_ddof_1():
    m = mean_std([1.0, 2.0, 3.0, 4.0])
    assert m.mean == 2.5 and m.n == 4
    assert m.std == pytest.approx(np.std([1, 2, 3, 4], ddof=1))
    assert math.isnan(mean_std([5.0]).std)
    assert str(MeanStd(1.0, 0.25, 2)) == "1.000 ± 0.250"
    assert MeanStd(1.0, 0.25, 2).format(1) == "1.0 ± 0.2"
    with pytest.raises(ValueError):
        mean_std([])


def test_nan_policy():
    assert math.isnan(mean_std([1.0, np.nan]).mean)
    m = mean_std([1.0, np.nan, 3.0], omit_nan=True)
    assert m.mean == 2.0 and m.n == 2
    with pytest.raises(ValueError):
        mean_std([np.nan], omit_nan=True)


def test_relative_change():
    assert relative_change([0.87], [1.0]) == pytest.approx(-0.13)
    assert relative_change([3.0, 5.0], [2.0, 2.0]) == pytest.approx(1.0)
    assert relative_change([-1.0], [-2.0]) == pytest.approx(0.5)  # |reference| in denominator
    assert math.isnan(relative_change([1.0], [0.0]))
    assert math.isnan(relative_change([], [1.0]))


def test_group_values():
    rows = [{"a": 1, "b": "x", "v": 1}, {"a": 1, "b": "y", "v": 2}, {"a": 1, "b": "x", "v": 3}]
    assert group_values(rows, "v", ["a", "b"]) == {(1, "x"): [1.0, 3.0], (1, "y"): [2.0]}
    with pytest.raises(KeyError):
        group_values(rows, "missing", ["a"])


def test_condition_table():
    rng = np.random.default_rng(0)
    rows = []
    for op in ("o1", "o2"):
        for cond, mu in (("none", 0.8), ("lowpass", 0.85), ("adaptive", 0.7)):
            for trial in range(5):
                rows.append(
                    {
                        "operator": op,
                        "condition": cond,
                        "trial": trial,
                        "h": mu + 0.01 * rng.normal(),
                    }
                )
    table = condition_table(rows, "h")
    assert [r["operator"] for r in table] == ["o1", "o2", "all"]
    for r in table:
        assert set(r) == {"operator", "relative_change"} | {
            f"{c}_{s}" for c in ("none", "lowpass", "adaptive") for s in ("mean", "std", "n")
        }
    o1 = [x["h"] for x in rows if x["operator"] == "o1" and x["condition"] == "adaptive"]
    o1n = [x["h"] for x in rows if x["operator"] == "o1" and x["condition"] == "none"]
    assert table[0]["adaptive_mean"] == pytest.approx(np.mean(o1))
    assert table[0]["adaptive_std"] == pytest.approx(np.std(o1, ddof=1))
    assert table[0]["relative_change"] == pytest.approx((np.mean(o1) - np.mean(o1n)) / np.mean(o1n))
    assert table[2]["none_n"] == 10
    assert table[2]["relative_change"] == pytest.approx(-0.125, abs=0.02)


def test_condition_table_missing_condition_and_options():
    rows = [
        {"op": "a", "cond": "base", "v": 1.0},
        {"op": "b", "cond": "treat", "v": 2.0},
        {"op": "b", "cond": "base", "v": np.nan},
        {"op": "b", "cond": "base", "v": 4.0},
    ]
    t = condition_table(
        rows,
        "v",
        group_by=["op"],
        condition_key="cond",
        treatment="treat",
        reference="base",
        overall=False,
        omit_nan=True,
    )
    assert len(t) == 2
    assert t[0]["treat_n"] == 0 and math.isnan(t[0]["treat_mean"])
    assert math.isnan(t[0]["relative_change"])
    assert t[1]["base_n"] == 1 and t[1]["relative_change"] == pytest.approx(-0.5)
