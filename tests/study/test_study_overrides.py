"""Operator-parameter and intent-setting overrides of a study: validated, hashed, applied."""

import pytest

from mpteleop.study import StudyConfig, StudyConfigError, TrialSpec, plan_trials, run_trial


def _spec(**kw):
    return TrialSpec(
        "lemniscate", "B", "adaptive", 0, 7, platform="kinematic", max_duration=3.0, **kw
    )


def test_without_overrides_the_record_and_hash_are_unchanged():
    spec = _spec()
    assert "operator_params" not in spec.to_dict() and "intent" not in spec.to_dict()
    assert spec.spec_hash() == _spec(operator_params={}, intent=()).spec_hash()
    assert TrialSpec.from_dict(spec.to_dict()) == spec


def test_overrides_round_trip_change_the_hash_and_the_flight():
    plain, slow = _spec(), _spec(operator_params={"delay": 0.4})
    assert slow.operator_params == (("delay", 0.4),)
    assert TrialSpec.from_dict(slow.to_dict()) == slow
    assert slow.spec_hash() != plain.spec_hash()
    a, b = run_trial(plain), run_trial(slow)
    assert b.metrics["operator.delay"] == 0.4 and "operator.delay" not in a.metrics
    assert (a.result.stick != b.result.stick).any()
    gate_off = _spec(intent={"gate.kind": "off"})
    assert gate_off.intent_config().gate.kind == "off"
    assert (run_trial(gate_off).result.action != a.result.action).any()


def test_intent_settings_do_not_touch_conditions_without_a_model():
    none = TrialSpec("lemniscate", "B", "none", 0, 7, platform="kinematic")
    assert (
        none.spec_hash()
        == TrialSpec(**{**none.to_dict(), "intent": {"gate.kind": "off"}}).spec_hash()
    )


def test_study_config_plans_its_overrides():
    cfg = StudyConfig(
        platform="kinematic",
        operators=("A", "N1"),
        conditions=("none", "adaptive"),
        trials=1,
        operator_params={"motor_noise": 0.3},
        intent={"tracker.horizon": 0.2},
    )
    assert cfg.to_dict()["operator_params"] == {"motor_noise": 0.3}
    assert StudyConfig.from_mapping(cfg.to_dict()) == cfg
    assert all(s.operator_params == (("motor_noise", 0.3),) for s in plan_trials(cfg))


@pytest.mark.parametrize(
    "changes, needle",
    [
        ({"operator_params": {"dlay": 0.1}}, "unknown operator parameter(s) dlay"),
        ({"operator_params": {"delay": -1}}, "delay must be in"),
        ({"operator_params": 3}, "must be a mapping"),
        ({"intent": {"tracker.nope": 1}}, "unknown setting 'tracker.nope'"),
        (
            {"operators": ("_study_hooks:noise_operator",), "operator_params": {"delay": 0.1}},
            "plug-in",
        ),
    ],
)
def test_bad_overrides_are_refused(changes, needle):
    with pytest.raises(StudyConfigError, match=None) as info:
        StudyConfig(platform="kinematic", **changes)
    assert needle in str(info.value)
