"""The biped in TeleopEnv: one primitive per step, input rate per step, falls."""

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from mpteleop.assist import DirectPolicy
from mpteleop.biped.gait_library import GaitLibrary
from mpteleop.biped.library import load_tables, spec_of_file
from mpteleop.env import TeleopEnv
from mpteleop.env.episode import ScriptedOperator, run_episode
from mpteleop.metrics import TrialStatus
from mpteleop.teleop import LoopConfig
from mpteleop.vehicles.biped import INPUTS_PER_STEP, BipedFell, BipedVehicle

SMALL = Path(__file__).parent / "data" / "small_library.npz"


@pytest.fixture(scope="module")
def lib(bm):
    spec = spec_of_file(SMALL)
    return GaitLibrary(spec, load_tables(SMALL, spec))


def _env(lib, vehicle, max_duration=12.0):
    rate = INPUTS_PER_STEP / lib.duration
    return TeleopEnv(
        lib,
        DirectPolicy(),
        vehicle,
        None,
        loop_config=LoopConfig(input_rate_hz=rate),
        max_duration=max_duration,
    )


def test_one_primitive_per_step_and_two_inputs_per_step(lib):
    veh = BipedVehicle(lib, "map")
    env = _env(lib, veh)
    rng = np.random.default_rng(0)
    sticks = rng.uniform(-1.2, 1.2, (200, 1))  # some beyond the range: clamped, counted
    rec = run_episode(env, ScriptedOperator(sticks), seed=1)
    log = rec.arrays(1)
    assert env.status is TrialStatus.TIMEOUT
    assert env.loop.counts["clamped"] == int(np.sum(np.abs(sticks[: len(rec)]) > 1))
    # each step walked the primitive active at its start
    for st in veh.steps:
        k = np.searchsorted(log["t"], st["t0"] + 1e-9) - 1
        idx = log["index"][k] if k >= 0 else -2
        want = lib.psi[idx] if idx >= 0 else 0.0
        assert st["psi"] == pytest.approx(want)
    per_step = log["new_input"].sum() / len(veh.steps)
    assert per_step <= INPUTS_PER_STEP + 0.1
    d = veh.diagnostics()
    assert d["steps"] == len(veh.steps) and d["mean_step_duration_s"] > 0.4


def test_full_left_stick_turns_left_at_the_library_rate(lib):
    veh = BipedVehicle(lib, "map")
    env = _env(lib, veh, max_duration=10.0)
    run_episode(env, ScriptedOperator(np.ones((100, 1))), seed=0)
    yaws = np.array([s["sole"][2] for s in veh.steps])
    assert np.diff(yaws)[-3:].mean() == pytest.approx(lib.tables["heading_change"][-1], rel=0.02)
    assert env.state.yaw > 0.3


def test_a_fall_ends_the_episode_as_failed(lib):
    class Falls(BipedVehicle):
        def _take_step(self, psi):
            if len(self.steps) == 3:
                raise BipedFell("foot_tilt")
            super()._take_step(psi)

    env = _env(lib, Falls(lib, "map"))
    rec = run_episode(env, ScriptedOperator(np.zeros((100, 1))), seed=0)
    assert env.status is TrialStatus.FAILED
    assert env.failure == "fell: foot_tilt"
    assert len(rec) < 10


def test_bad_vehicle_inputs(lib):
    with pytest.raises(ValueError, match="model"):
        BipedVehicle(lib, "exact")
    with pytest.raises(TypeError):
        BipedVehicle(object(), "map")
    veh = BipedVehicle(lib, "map")
    with pytest.raises(RuntimeError, match="reset"):
        veh.step(0.0, 0.25, None)
    veh.reset(np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="trajectory"):
        veh.step(0.0, 0.25, {"x": np.zeros(3)})


def test_decisions_start_at_the_walker_and_the_preview_forecasts_its_heading(lib):
    """The walker does not track the reference's position: every decision sees the
    executed trajectory re-seated at the observed pelvis pose, and on a known path the
    heading axis gets the path preview's forecasts once it has learnt."""
    from mpteleop.assist.adaptive import steering_axis
    from mpteleop.env import IntentRecordingOperator
    from mpteleop.env.factory import build_env
    from mpteleop.platforms import get_platform
    from mpteleop.scenarios import get_scenario

    scenario = get_scenario("sinusoid")
    plat = get_platform("humanoid")
    axis, omega_max = steering_axis(lib)
    assert axis == 0 and omega_max == pytest.approx(abs(lib.commands()[-1, 1]))
    operator = IntentRecordingOperator(scenario.make_operator("B", **plat.operator_options(lib)))
    env = build_env("humanoid", "adaptive", scenario, library=lib, max_duration=25.0)
    rec = run_episode(env, operator, seed=3)
    ref = np.array(rec.reference)
    obs = np.array([s.position for s in rec.observed])
    assert np.abs(ref[:, :2] - obs[:, :2]).max() < 1e-9
    sources = [r.info.get("forecast_source") for r in rec.records if r.info]
    assert "preview" in sources and sources[0] == "trend"
    assert env.policy.preview is not None and env.policy.preview.lag is not None
