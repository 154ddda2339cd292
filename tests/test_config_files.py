"""Configuration files that cannot be read say which file, and what is wrong with it."""

import json

import pytest

from mpteleop.study.config import StudyConfig, StudyConfigError
from mpteleop.validators import parse_structured, path_text


@pytest.mark.parametrize("kind, deep", [("json", "[" * 100_000), ("toml", "a = " + "[" * 100_000)])
def test_a_deeply_nested_file_is_malformed_not_a_crash(tmp_path, kind, deep):
    with pytest.raises(ValueError, match="nested too deeply"):
        parse_structured(deep, kind)
    path = tmp_path / f"deep.{kind}"
    path.write_text(deep)
    with pytest.raises(StudyConfigError, match=rf"config file {path} is malformed"):
        StudyConfig.from_file(path)


def test_a_deeply_nested_study_config_is_a_usage_error(tmp_path, capsys):
    from mpteleop.cli import main

    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000)
    assert main(["study", "kinematic", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"config file {path} is malformed" in err and "internal error" not in err


def test_a_nul_in_a_path_names_the_key(tmp_path):
    path = tmp_path / "nul.json"
    path.write_text(json.dumps({"out": "a\u0000b"}))
    with pytest.raises(StudyConfigError, match=rf"config file {path}: out must not contain a NUL"):
        StudyConfig.from_file(path)
    with pytest.raises(ValueError, match="out must be a non-empty path"):
        path_text("out", "")
    assert path_text("out", tmp_path) == str(tmp_path)


def test_a_deeply_nested_gamepad_mapping_names_the_file(tmp_path):
    from mpteleop.devices.mapping import MappingError, load_mapping

    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * 100_000)
    with pytest.raises(MappingError, match=rf"{path}: not valid TOML: nested too deeply"):
        load_mapping(path)
