"""StudyConfig: defaults, validation naming the bad key/value, JSON and TOML files."""

import json

import pytest

from mpteleop.study import StudyConfig, StudyConfigError


def test_defaults_are_the_protocol():
    cfg = StudyConfig()
    assert cfg.scenarios == ("racetrack", "lemniscate")
    assert cfg.operators == ("A", "B", "C", "N1", "N2", "N3")
    assert cfg.conditions == ("none", "lowpass", "adaptive", "adaptive-paper", "oracle")
    assert cfg.trials == 5 and cfg.n_trials == 300
    assert cfg.platform == "quadrotor" and cfg.model == "" and cfg.lowpass_alpha == 0.5
    assert cfg.max_duration is None


def test_quick_preset():
    q = StudyConfig.quick()
    assert q.n_trials == 12 and q.max_duration == 45.0
    assert StudyConfig.quick(trials=1).n_trials == 6


@pytest.mark.parametrize(
    "changes, word",
    [
        ({"scenarios": ["moon"]}, "moon"),
        ({"operators": ["A", "Z"]}, "'Z'"),
        ({"operators": ["A", "A"]}, "twice"),
        ({"conditions": ["fancy"]}, "fancy"),
        ({"conditions": []}, "conditions"),
        ({"trials": 0}, "trials"),
        ({"trials": 2.5}, "trials"),
        ({"trials": True}, "trials"),
        ({"seed": -1}, "seed"),
        ({"platform": "boat"}, "boat"),
        ({"lowpass_rate": "hourly"}, "hourly"),
        ({"lowpass_alpha": 0.0}, "lowpass_alpha"),
        ({"max_duration": -3}, "max_duration"),
        ({"workers": 0}, "workers"),
        ({"out": ""}, "out"),
        ({"operators": ["no_such_module_xyz:factory"]}, "no_such_module_xyz"),
        ({"operators": ["json:no_such_attr"]}, "no_such_attr"),
    ],
)
def test_bad_values_name_the_problem(changes, word):
    with pytest.raises(StudyConfigError, match=word):
        StudyConfig(**changes)
    assert issubclass(StudyConfigError, ValueError)


def test_json_and_toml_files(tmp_path):
    j = tmp_path / "s.json"
    j.write_text(json.dumps({"trials": 2, "operators": ["B"], "lowpass_rate": "input"}))
    cfg = StudyConfig.from_file(j)
    assert (cfg.trials, cfg.operators, cfg.lowpass_rate) == (2, ("B",), "input")
    t = tmp_path / "s.toml"
    t.write_text('scenarios = ["lemniscate"]\nseed = 7\nplatform = "kinematic"\n')
    cfg = StudyConfig.from_file(t, base=StudyConfig.quick())
    assert cfg.scenarios == ("lemniscate",) and cfg.seed == 7 and cfg.trials == 2
    assert cfg.platform == "kinematic" and cfg.out == "mpteleop-out/study-kinematic-quick"


def test_file_errors(tmp_path):
    bad_key = tmp_path / "k.json"
    bad_key.write_text('{"trials": 2, "bogus": 1, "other": 2}')
    with pytest.raises(StudyConfigError, match="bogus, other"):
        StudyConfig.from_file(bad_key)
    broken = tmp_path / "b.json"
    broken.write_text('{"trials": ')
    with pytest.raises(StudyConfigError, match="malformed"):
        StudyConfig.from_file(broken)
    broken_toml = tmp_path / "b.toml"
    broken_toml.write_text("trials = \n")
    with pytest.raises(StudyConfigError, match="malformed"):
        StudyConfig.from_file(broken_toml)
    with pytest.raises(StudyConfigError, match="cannot read"):
        StudyConfig.from_file(tmp_path / "missing.json")
    other = tmp_path / "c.yaml"
    other.write_text("trials: 2")
    with pytest.raises(StudyConfigError, match=".json or .toml"):
        StudyConfig.from_file(other)
    not_a_map = tmp_path / "l.json"
    not_a_map.write_text("[1, 2]")
    with pytest.raises(StudyConfigError, match="mapping"):
        StudyConfig.from_file(not_a_map)
    bad_value = tmp_path / "v.toml"
    bad_value.write_text("trials = -1\n")
    with pytest.raises(StudyConfigError, match="v.toml.*trials"):
        StudyConfig.from_file(bad_value)


def test_every_field_is_documented():
    import dataclasses

    doc = StudyConfig.__doc__
    for f in dataclasses.fields(StudyConfig):
        assert f"{f.name} :" in doc, f.name
