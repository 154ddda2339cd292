"""The generic self-describing configurations (mpteleop.settings) on a small tree."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from mpteleop.settings import (
    BEGIN,
    END,
    Settings,
    apply_overrides,
    group,
    leaves,
    markdown_table,
    replace_table,
    setting,
    update,
)


@dataclass(frozen=True)
class Inner(Settings):
    gain: float = setting(0.5, doc="weight", low=0.0, high=1.0, low_open=True)
    count: int = setting(3, doc="how many", unit="items", low=1)
    names: tuple[str, ...] = setting(("a",), doc="which", choices=("a", "b"))
    limit: float | None = setting(None, doc="bound", unit="m", low=0.0, none="unbounded")


@dataclass(frozen=True)
class Outer(Settings):
    on: bool = setting(True, doc="switch")
    pair: tuple[float, ...] = setting((0.0, 1.0), doc="lo, hi", length=2)
    inner: Inner = group(Inner, doc="nested")

    def _check(self) -> None:
        if not self.pair[0] < self.pair[1]:
            raise ValueError("Outer.pair must be lo < hi")


def test_leaves_are_dotted_and_typed():
    got = {leaf.name: leaf.type_text() for leaf in leaves(Outer)}
    assert got == {
        "on": "bool",
        "pair": "tuple of float",
        "inner.gain": "float",
        "inner.count": "int",
        "inner.names": "tuple of str",
        "inner.limit": "float or None",
    }
    ranges = {leaf.name: leaf.range_text() for leaf in leaves(Outer)}
    assert ranges["inner.gain"] == "(0, 1]" and ranges["inner.count"] == ">= 1"
    assert ranges["inner.names"] == "one of a, b" and ranges["on"] == ""


def test_construction_normalises():
    c = Inner(gain=1, count=np.int64(2), names=["b", "a"])  # type: ignore[arg-type]
    assert c.gain == 1.0 and type(c.gain) is float
    assert c.count == 2 and type(c.count) is int
    assert c.names == ("b", "a")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"gain": 0.0}, r"Inner.gain must be a finite number in \(0, 1\], got 0.0"),
        ({"gain": math.nan}, "Inner.gain"),
        ({"gain": math.inf}, "Inner.gain"),
        ({"gain": True}, "Inner.gain"),
        ({"gain": "0.5"}, "Inner.gain"),
        ({"count": 1.0}, "Inner.count must be an int >= 1"),
        ({"count": 0}, "Inner.count"),
        ({"count": False}, "Inner.count"),
        ({"names": ()}, "Inner.names"),
        ({"names": ("c",)}, "one of a, b"),
        ({"names": "a"}, "Inner.names"),
        ({"limit": -1.0}, r"Inner.limit must be None or a finite number >= 0"),
    ],
)
def test_bad_values_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Inner(**kwargs)


def test_bools_ints_groups_and_cross_field_rules():
    with pytest.raises(ValueError, match="Outer.on must be a bool"):
        Outer(on=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="Outer.pair must be a tuple of 2 items"):
        Outer(pair=(0.0, 1.0, 2.0))
    with pytest.raises(ValueError, match="lo < hi"):
        Outer(pair=(1.0, 0.0))
    with pytest.raises(ValueError, match="Outer.inner must be a Inner"):
        Outer(inner={"gain": 0.2})  # type: ignore[arg-type]


def test_overrides_parse_by_declaration():
    c = apply_overrides(
        Outer(),
        [
            "on=false",
            "pair=-1,2.5",
            "inner.count=7",
            "inner.names=b, a",
            "inner.limit=2",
            "inner.gain=1e-3",
        ],
    )
    assert c.on is False and c.pair == (-1.0, 2.5)
    assert c.inner == Inner(gain=1e-3, count=7, names=("b", "a"), limit=2.0)
    assert apply_overrides(c, ["inner.limit=None"]).inner.limit is None
    assert apply_overrides(Outer(), []) == Outer()


@pytest.mark.parametrize(
    "item, match",
    [
        ("inner.gain", "NAME=VALUE"),
        ("inner.gain=nan", r"inner.gain='nan': expected a finite number in \(0, 1\]"),
        ("inner.gain=2", "inner.gain"),
        ("inner.count=1.5", "inner.count='1.5': expected an int >= 1"),
        ("on=maybe", "on='maybe': expected a bool"),
        ("pair=1", "pair='1': expected a tuple of 2 items"),
        ("inner.names=c", "inner.names"),
        ("inner.nope=1", "unknown setting 'inner.nope'; inner has gain, count, names, limit"),
        ("gain=0.1", "did you mean inner.gain"),
        ("zzz=1", "unknown setting 'zzz'"),
        ("on=None", "on='None'"),  # not optional
    ],
)
def test_bad_overrides_are_one_line_naming_the_field(item, match):
    with pytest.raises(ValueError, match=match) as info:
        apply_overrides(Outer(), [item])
    assert "\n" not in str(info.value)


def test_update_names_nested_fields():
    assert update(Outer(), {"inner.count": 4}).inner.count == 4
    assert update(Outer(), {"inner": Inner(count=5)}).inner.count == 5
    with pytest.raises(ValueError, match="inner.count must be an int >= 1"):
        update(Outer(), {"inner.count": 0})
    with pytest.raises(ValueError, match="unknown setting 'inner.bad'"):
        update(Outer(), {"inner.bad": 0})
    with pytest.raises(ValueError, match="unknown setting 'on.x'"):
        update(Outer(), {"on.x": 0})


def test_dict_round_trip_and_unknown_keys():
    c = apply_overrides(Outer(), ["inner.names=b", "inner.limit=3"])
    d = c.to_dict()
    assert d == {
        "on": True,
        "pair": [0.0, 1.0],
        "inner": {"gain": 0.5, "count": 3, "names": ["b"], "limit": 3.0},
    }
    assert Outer.from_dict(d) == c
    assert Outer.from_dict({}) == Outer()
    assert Outer.from_dict({"inner": {"count": 9}}).inner.count == 9
    with pytest.raises(ValueError, match="unknown setting.*bogus"):
        Outer.from_dict({"bogus": 1})
    with pytest.raises(ValueError, match="unknown setting.*zap"):
        Outer.from_dict({"inner": {"zap": 1}})


def test_markdown_table_and_markers():
    table = markdown_table(Outer)
    lines = table.splitlines()
    assert lines[0] == "| name | type | default | range | unit | doc |"
    assert len(lines) == 2 + len(leaves(Outer))
    assert "| `inner.limit` | float or None | `None` | >= 0 | m | bound; None: unbounded |" in lines
    assert "| `pair` | tuple of float | `0.0,1.0` |  |  | lo, hi |" in lines
    text = f"intro\n{BEGIN}\nold\n{END}\nafter\n"
    new = replace_table(text, table)
    assert new == f"intro\n{BEGIN}\n{table}{END}\nafter\n"
    assert replace_table(new, table) == new
    with pytest.raises(ValueError, match="markers"):
        replace_table("no markers", table)


def test_a_field_without_a_declaration_is_refused():
    @dataclass(frozen=True)
    class Bare(Settings):
        x: int = 1

    with pytest.raises(TypeError, match="Bare.x is declared without setting"):
        Bare()
