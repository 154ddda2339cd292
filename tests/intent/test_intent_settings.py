"""The intent model's settings: every field reaches ``--set``, the ROS 2 parameters and the
docs table; bad values name the field; dict round trips; presets; LWPR defaults."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpteleop.intent import IntentConfig
from mpteleop.intent.config import PAPER, PRESET_NAMES, LwprConfig, intent_preset, table3_lwpr
from mpteleop.lwpr import LWPR
from mpteleop.settings import (
    BEGIN,
    END,
    Leaf,
    apply_overrides,
    leaves,
    markdown_table,
    update,
)

LEAVES = leaves(IntentConfig)
DOC = Path(__file__).parents[2] / "docs" / "intent.md"


def test_the_docs_table_is_the_generated_one():
    """Regenerate with ``python -m mpteleop.settings mpteleop.intent:IntentConfig
    docs/intent.md``."""
    text = DOC.read_text()
    start, stop = text.index(BEGIN) + len(BEGIN) + 1, text.index(END)
    assert text[start:stop] == markdown_table(IntentConfig)


def _other_value(leaf: Leaf):
    """A valid value different from the default (what ``--set`` should reach)."""
    m = leaf.meta
    if leaf.kind is bool:
        item = not leaf.default
    elif leaf.kind is str:
        assert m.choices is not None, leaf.name
        choices = [c for c in m.choices if (c,) != leaf.default and c != leaf.default]
        item = choices[0]
    elif leaf.default is None:
        item = leaf.kind(m.high if m.high is not None and m.low is None else (m.low or 0) + 1)
    else:
        base = leaf.default[-1] if leaf.sequence else leaf.default
        item = base / 2 if leaf.kind is float and base > 0 else base + 1
        if leaf.kind is float and (m.high is not None and item > m.high):
            item = base / 2
    if leaf.sequence:
        if leaf.meta.length:
            return (*leaf.default[:-1], item)
        return (item,)
    return item


@pytest.mark.parametrize("leaf", LEAVES, ids=[leaf.name for leaf in LEAVES])
def test_every_setting_is_documented_and_reaches_set_ros_and_the_docs(leaf):
    from mpteleop.ros2.params import SPECS, build_config

    assert leaf.meta.doc.strip(), leaf.name
    assert leaf.allows(leaf.default), leaf.name
    table = markdown_table(IntentConfig)
    assert f"| `{leaf.name}` | {leaf.type_text()} |" in table
    assert f"| `{leaf.name}` |" in DOC.read_text()
    # --set
    value = _other_value(leaf)
    assert leaf.allows(value), (leaf.name, value)
    cfg = apply_overrides(IntentConfig(), [f"{leaf.name}={leaf.format(value)}"])
    assert cfg.to_dict() != IntentConfig().to_dict(), leaf.name
    assert _get(cfg, leaf.name) == value
    # ROS 2: declared, and its value reaches the config
    spec = SPECS[f"intent.{leaf.name}"]
    ros_value = list(value) if leaf.sequence else value
    assert _get(build_config({spec.name: ros_value}).intent, leaf.name) == value
    assert f"| `{spec.name}` |" in (DOC.parent / "ros2.md").read_text()


def _get(cfg, dotted: str):
    for part in dotted.split("."):
        cfg = getattr(cfg, part)
    return cfg


def test_every_setting_is_a_ros_parameter_and_nothing_else_is():
    from mpteleop.ros2.params import NODE_PARAMETERS, build_config

    names = {s.name.removeprefix("intent.") for s in NODE_PARAMETERS if s.name[:7] == "intent."}
    assert names == {leaf.name for leaf in LEAVES}
    assert build_config().intent == IntentConfig()


def test_ros_descriptors_carry_the_declared_ranges():
    from mpteleop.ros2.params import SPECS

    for leaf in LEAVES:
        spec = SPECS[f"intent.{leaf.name}"]
        if leaf.kind in (int, float) and not leaf.optional:
            assert (spec.low, spec.high) == (leaf.meta.low, leaf.meta.high), leaf.name
        if leaf.meta.choices:
            assert spec.choices == leaf.meta.choices
        if leaf.optional:  # None has a stand-in outside the range
            assert spec.none is not None and not leaf.allows(spec.none)


def _bad_values(leaf: Leaf):
    m = leaf.meta
    if leaf.kind is bool:
        return [1, "true", None]
    if leaf.kind is str:
        return ["no-such-choice", 1]
    out = [math.nan, math.inf, True, "1"]
    if m.low is not None:
        out.append(m.low - 1)
    if m.high is not None:
        out.append(m.high + 1)
    if leaf.kind is int:
        out.append(1.5)
    return out


@pytest.mark.parametrize("leaf", LEAVES, ids=[leaf.name for leaf in LEAVES])
def test_bad_values_are_refused_naming_the_field(leaf):
    for bad in _bad_values(leaf):
        value = (bad,) * (leaf.meta.length or 1) if leaf.sequence and bad is not None else bad
        with pytest.raises(ValueError, match=f"^{leaf.name} must be ") as info:
            update(IntentConfig(), {leaf.name: value})
        assert leaf.expected() in str(info.value)
        if isinstance(bad, str) or (leaf.kind is bool and bad == 1):
            continue  # valid as text ("1", "true")
        text = "nan" if isinstance(bad, float) and math.isnan(bad) else str(bad)
        with pytest.raises(ValueError, match=f"^{leaf.name}=") as info:
            apply_overrides(IntentConfig(), [f"{leaf.name}={text}"])
        assert "\n" not in str(info.value)


def test_cross_field_rule_and_unknown_names():
    with pytest.raises(ValueError, match="gate.reversion|lo < hi"):
        update(IntentConfig(), {"gate.reversion": (0.3, 0.1)})
    with pytest.raises(ValueError, match="unknown setting 'gate.bogus'; gate has kind"):
        apply_overrides(IntentConfig(), ["gate.bogus=1"])
    with pytest.raises(ValueError, match="did you mean tracker.process_noise"):
        apply_overrides(IntentConfig(), ["process_noise=0.1"])
    with pytest.raises(ValueError, match="unknown setting"):
        IntentConfig.from_dict({"reward": {"lwpr": {"bogus": 1}}})


def test_lwpr_settings_are_the_estimators_defaults():
    defaults = LWPR().get_params()
    assert {k: v for k, v in defaults.items() if k != "max_rfs"} == LwprConfig().kwargs()
    table3 = {"init_D": 7.0, "init_alpha": 250.0, "w_gen": 0.3, "w_prune": 0.5, "meta": False}
    assert table3_lwpr().kwargs() == {**LwprConfig().kwargs(), **table3, "penalty": 1.0}
    with pytest.raises(ValueError, match="reward.lwpr.w_gen"):
        update(IntentConfig(), {"reward.lwpr.w_gen": 1.0})


def test_presets():
    assert set(PRESET_NAMES) == {"anticipating", "selective", "paper"}
    paper = intent_preset("paper")
    assert paper == PAPER and paper.reward.lwpr == table3_lwpr()
    assert intent_preset("selective", {"features.bases": ("distance",)}).features.bases == (
        "distance",
    )
    for name in PRESET_NAMES:
        cfg = intent_preset(name)
        assert IntentConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg


def _value_strategy(leaf: Leaf):
    m = leaf.meta
    if leaf.kind is bool:
        item = st.booleans()
    elif leaf.kind is str:
        item = st.sampled_from(m.choices or ("x",))
    elif leaf.kind is int:
        item = st.integers(int(m.low if m.low is not None else -100), 1000)
    else:
        lo = -1e3 if m.low is None else m.low
        hi = 1e3 if m.high is None else m.high
        item = st.floats(lo, hi, allow_nan=False, exclude_min=m.low_open, exclude_max=m.high_open)
    if leaf.sequence:
        n = m.length
        value = st.lists(item, min_size=n or 1, max_size=n or 4).map(tuple)
        if leaf.name == "gate.reversion":
            value = value.filter(lambda v: v[0] < v[1])
    else:
        value = item
    return st.one_of(st.none(), value) if leaf.optional else value


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_dict_round_trip(data):
    """dict → config → dict (through JSON) gives the same dict, and --set reaches the same."""
    chosen = data.draw(st.lists(st.sampled_from(LEAVES), unique_by=lambda x: x.name, max_size=8))
    changes = {leaf.name: data.draw(_value_strategy(leaf), label=leaf.name) for leaf in chosen}
    cfg = update(IntentConfig(), changes)
    d = json.loads(json.dumps(cfg.to_dict()))
    again = IntentConfig.from_dict(d)
    assert again == cfg and again.to_dict() == d
    by_text = apply_overrides(
        IntentConfig(), [f"{leaf.name}={leaf.format(changes[leaf.name])}" for leaf in chosen]
    )
    assert by_text == cfg


@pytest.mark.parametrize("condition", ["adaptive", "adaptive-paper"])
def test_the_study_record_holds_the_intent_config_as_a_nested_dict(condition):
    """What a trial record hashes (``hashed.intent``, JSON) rebuilds the config that ran."""
    from mpteleop.conditions import get_condition
    from mpteleop.study.trial import TrialSpec

    spec = TrialSpec("lemniscate", "B", condition, 1, 0)
    hashed = json.loads(json.dumps(spec.hash_payload()))["intent"]
    want = get_condition(condition).intent_config()
    assert set(hashed) == {
        "tracker",
        "gate",
        "preview",
        "free_space",
        "belief",
        "features",
        "reward",
        "sampling",
    }
    assert IntentConfig.from_dict(hashed) == want and hashed == want.to_dict()
