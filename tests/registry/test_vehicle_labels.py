"""Records and logs that name a vehicle label are read with its platform and model."""

import pytest

from mpteleop.platforms import UnknownNameError, platform_of_vehicle


@pytest.mark.parametrize(
    "label, platform, model",
    [
        ("quadrotor", "quadrotor", "default"),
        ("kinematic", "kinematic", "default"),
        ("biped", "humanoid", "map"),
        ("biped-full", "humanoid", "full"),
    ],
)
def test_every_vehicle_label_names_one_platform_and_model(label, platform, model):
    plat, m = platform_of_vehicle(label)
    assert (plat.name, m) == (platform, model) and plat.vehicle_id(m) == label


def test_a_trial_record_with_a_vehicle_label_is_read():
    from mpteleop.study.trial import TrialSpec

    spec = TrialSpec.from_dict(
        {
            "scenario": "circle",
            "operator": "B",
            "condition": "none",
            "trial": 0,
            "seed": 1,
            "vehicle": "biped-full",
        }
    )
    assert (spec.platform, spec.model, spec.vehicle) == ("humanoid", "full", "biped-full")
    assert TrialSpec.from_dict(spec.to_dict()) == spec
    with pytest.raises(UnknownNameError, match="unknown vehicle 'boat'"):
        TrialSpec.from_dict(
            {k: v for k, v in spec.to_dict().items() if k not in ("platform", "model")}
            | {"vehicle": "boat"}
        )


def test_a_session_log_config_with_a_vehicle_label_is_read():
    from mpteleop.app.session import SessionConfig

    cfg = SessionConfig.from_dict({"scenario": "lemniscate", "vehicle": "kinematic"})
    assert cfg.platform == "kinematic" and cfg.scenario == "lemniscate"
    with pytest.raises(ValueError, match="unknown scenario 'circle'; valid: racetrack"):
        SessionConfig(scenario="circle")
    with pytest.raises(ValueError, match="unknown platform 'humanoid'; valid: quadrotor"):
        SessionConfig(platform="humanoid")
