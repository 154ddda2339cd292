"""Scenario definitions, registries, humanoid tracks and the lap rule."""

import numpy as np
import pytest

from mpteleop.operators import Operator, SimulatedOperator
from mpteleop.scenarios import PATHS, SCENARIOS, LapTracker, Scenario, get_path, get_scenario


def test_registry_names_and_errors():
    assert set(SCENARIOS) == {
        "racetrack",
        "lemniscate",
        "circle",
        "sinusoid",
        "forest",
        "forest-tight",
        "warehouse",
        "warehouse-tight",
    }
    with pytest.raises(ValueError, match="lemniscate.*racetrack"):
        get_scenario("figure8")
    with pytest.raises(ValueError, match="circle"):
        get_path("oval")
    assert set(PATHS) == {"racetrack", "lemniscate", "circle", "sinusoid"}


def test_racetrack_scenario():
    sc = get_scenario("racetrack")
    assert isinstance(sc, Scenario)
    assert sc.path_known and sc.distance_basis
    assert sc.forward_speed == 0.5 and sc.laps == 1
    assert sc.operator_plan is sc.path
    np.testing.assert_allclose(sc.start_position, sc.path.point_at(0.0))
    assert sc.start_yaw == pytest.approx(sc.path.yaw_at(0.0))
    assert sc.nominal_duration == pytest.approx(sc.path.length / 0.5)
    assert sc.max_duration == pytest.approx(2 * sc.nominal_duration)
    assert get_scenario("racetrack") is sc  # built once, immutable
    with pytest.raises(ValueError):
        sc.start_position[0] = 1.0


def test_lemniscate_scenario():
    sc = get_scenario("lemniscate")
    assert not sc.path_known and not sc.distance_basis
    assert sc.operator_plan.closed
    # start on the path, aligned with its tangent
    _, d = sc.path.project(sc.start_position[None], s_hint=sc.start_s)
    assert d[0] < 1e-9
    t = sc.path.tangent_at(sc.start_s)
    assert np.cos(sc.start_yaw) * t[0] + np.sin(sc.start_yaw) * t[1] == pytest.approx(1.0)


def test_make_operator_follows_plan():
    sc = get_scenario("lemniscate")
    op = sc.make_operator("B")
    assert isinstance(op, SimulatedOperator) and isinstance(op, Operator)
    assert op.path is sc.operator_plan and op.params.speed == sc.forward_speed
    assert op.start_s == sc.start_s


def test_humanoid_tracks():
    c = get_path("circle")
    assert c.closed and c.length == pytest.approx(2 * np.pi * 20, rel=1e-4)
    np.testing.assert_allclose(np.linalg.norm(c.vertices[:, :2], axis=1), 20.0)
    s = get_path("sinusoid")
    assert not s.closed
    x, y = s.vertices[:, 0], s.vertices[:, 1]
    assert x[0] == 0 and x[-1] == pytest.approx(4 * np.pi)
    np.testing.assert_allclose(y, 1.5 * np.sin(x), atol=1e-5)
    assert np.ptp(y) == pytest.approx(3.0, abs=1e-3)
    with pytest.raises(ValueError):
        get_path("racetrack", length=5.0, width=10.0)


def test_lap_tracker_one_lap_and_timeout():
    sc = get_scenario("lemniscate")
    tr = sc.lap_tracker()
    assert isinstance(tr, LapTracker)
    s = np.arange(0.0, sc.path.length + 0.1, 0.05)
    flags = [tr.update(0.1 * i, sc.path.point_at(si)) for i, si in enumerate(s)]
    term = [f[0] for f in flags]
    assert not any(term[:-3]) and term[-1]  # done only after the full figure-eight
    assert not any(f[1] for f in flags)
    tr.reset()
    assert tr.update(sc.max_duration, sc.start_position) == (False, True)


def test_lap_tracker_open_path():
    s_path = get_path("sinusoid")
    sc = Scenario(
        name="sine",
        path=s_path,
        path_known=True,
        start_position=s_path.point_at(0.0),
        start_yaw=s_path.yaw_at(0.0),
        operator_plan=s_path,
    )
    assert sc.task_length == pytest.approx(s_path.length)
    tr = sc.lap_tracker()
    done = False
    for i, si in enumerate(np.arange(0.0, s_path.length + 0.2, 0.05)):
        done, trunc = tr.update(0.1 * i, s_path.point_at(si) + [0, 0, 0.2])
        if done:
            break
    assert done and not trunc


def test_scenario_validation():
    sc = get_scenario("racetrack")
    with pytest.raises(TypeError):  # the scenario no longer has an intent mode
        sc.replace(intent_mode="local")
    with pytest.raises(ValueError):
        sc.replace(forward_speed=0.0)
    with pytest.raises(ValueError):
        sc.replace(laps=0)
    two = sc.replace(laps=2)
    assert two.max_duration == pytest.approx(2 * sc.max_duration)
