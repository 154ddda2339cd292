"""The node with obstacles end to end (maps, scans, ``--sim-world``), each in a namespace.

The driver (``_ros2_driver.py``) plays the operator and the robot's odometry and
publishes maps or scans in phases; these tests check the commands and diagnostics of
each phase. The operator holds the stick forward (v_x 0.2 m/s) throughout.
"""

from __future__ import annotations

import pytest
from _ros2_harness import run_scenario, skip_reason

pytestmark = pytest.mark.skipif(skip_reason() is not None, reason=str(skip_reason()))

LIGHT = {"condition": "nearest-safe", "library.n": 21, "joy_timeout_s": 2.0}


def _phase(run, name):
    """Twists and diagnostics between the mark ``name`` and the next mark."""
    marks = sorted(run["marks"].items(), key=lambda kv: kv[1])
    names = [k for k, _ in marks]
    t0 = run["marks"][name]
    i = names.index(name)
    t1 = marks[i + 1][1] if i + 1 < len(marks) else float("inf")
    twists = [tw for tw in run["twists"] if t0 <= tw[0] < t1]
    diags = [d for d in run["diags"] if t0 <= d["t"] < t1]
    return twists, diags


def _settled(twists, seconds=0.6):
    """The twists of a phase after its first ``seconds`` s (the blend and message delays)."""
    return [tw for tw in twists if tw[0] >= twists[0][0] + seconds] if twists else []


@pytest.fixture(scope="module")
def map_run(tmp_path_factory, warm_jit):
    params = {**LIGHT, "world.map_topic": "map", "world.map_max_age": 1.0}
    return run_scenario("world_map", tmp_path_factory.mktemp("ros2_world_map"), params=params)


def test_without_odometry_the_node_does_not_engage(map_run):
    twists, diags = _phase(map_run, "start")
    assert twists == []
    assert diags and "no fresh odometry" in diags[-1]["message"], diags[-1:]


def test_no_map_yet_stops_and_says_why(map_run):
    twists, diags = _phase(map_run, "no_map")
    assert twists and all(tw[1] == 0.0 for tw in twists)  # engaged, but never moving
    last = diags[-1]
    assert "no map yet on 'map'" in last["message"] and last["level"] == 1  # WARN
    assert last["values"]["world.n_safe"] == "0" and last["values"]["world.stop_reason"]


def test_a_fresh_map_lets_the_robot_drive_and_reports_clearance(map_run):
    twists, diags = _phase(map_run, "fresh")
    assert abs(twists[-1][1] - 0.2) < 1e-9, twists[-1]
    values = diags[-1]["values"]
    assert values["world.problem"] == "" and values["world.n_safe"] == values["world.n_primitives"]
    assert 4.0 < float(values["world.clearance_m"]) < 5.0  # a free 10 m map around the start
    assert float(values["world.map_age_s"]) < 1.0 and values["world.map_static"] == "False"


def test_lost_odometry_stops_the_robot(map_run):
    # odometry_timeout_s 0.5, one input tick and the stop blend: stopped within 1.3 s
    twists, diags = _phase(map_run, "odom_lost")
    assert all(tw[1] < 1e-3 for tw in _settled(twists, 1.3)), twists
    assert "no fresh odometry" in diags[-1]["message"]


def test_a_stale_map_stops_the_robot(map_run):
    # (a held stick resumes while the last map is younger than world.map_max_age, 1 s)
    twists, diags = _phase(map_run, "stale")
    assert all(tw[1] < 1e-3 for tw in _settled(twists, 1.8)), twists
    last = diags[-1]
    assert "stale map" in last["message"] and "world.map_max_age 1 s" in last["message"]
    assert last["values"]["world.stop_reason"] == "stale map"
    assert float(last["values"]["world.map_age_s"]) > 1.0


def test_a_map_in_another_frame_is_refused_with_an_error(map_run):
    twists, diags = _phase(map_run, "frame")
    assert twists and all(tw[1] == 0.0 for tw in twists)
    last = diags[-1]
    assert last["level"] == 2 and "frame 'map' is not the odometry frame 'odom'" in last["message"]
    assert int(last["values"]["world.maps_refused"]) > 0
    assert "map refused" in map_run["log"]
    assert map_run["exit_code"] == 0


@pytest.fixture(scope="module")
def scan_run(tmp_path_factory, warm_jit):
    params = {**LIGHT, "world.scan_topic": "scan"}
    # the robot at (2, 1) facing +y: a scan in base_link must be turned and moved there
    return run_scenario(
        "world_scan",
        tmp_path_factory.mktemp("ros2_world_scan"),
        params=params,
        pose=[2.0, 1.0, 1.5707963267948966],
    )


def test_a_base_frame_scan_is_placed_with_the_odometry_pose(scan_run):
    # a wall 0.45 m behind the robot: driving forward is safe
    twists, diags = _phase(scan_run, "behind")
    assert abs(twists[-1][1] - 0.2) < 1e-9, twists[-1]
    values = diags[-1]["values"]
    assert 0 < int(values["world.n_safe"]) < int(values["world.n_primitives"])
    # a wall 0.45 m ahead (it moves with the robot: every scan sees it there): the fast
    # primitives are pruned, the robot creeps at a speed that can still stop short of it
    twists, diags = _phase(scan_run, "ahead")
    assert 0.0 <= twists[-1][1] <= 0.1 + 1e-9, twists[-1]
    values = diags[-1]["values"]
    assert int(values["world.n_safe"]) < int(values["world.n_primitives"])
    assert float(values["world.clearance_m"]) > 0.25  # footprint and margin
    # the robot drove along +y (odometry frame), not along the scan's x axis
    x, y, _yaw = scan_run["pose"]
    # along +y; in the "ahead" phase it may turn away from the wall that moves with it
    assert abs(x - 2.0) < 0.25 and 1.15 < y < 2.0, scan_run["pose"]


def test_a_stale_scan_stops_the_robot(scan_run):
    _, diags = _phase(scan_run, "stale")
    last = diags[-1]
    assert "stale scan" in last["message"] and "world.max_age 0.5 s" in last["message"]
    assert last["values"]["world.n_safe"] == "0"


def test_an_all_nan_scan_is_refused(scan_run):
    twists, diags = _phase(scan_run, "nan")
    assert all(abs(tw[1]) < 1e-3 for tw in twists)
    assert "no valid reading" in diags[-1]["message"] and diags[-1]["level"] == 2


def test_a_scan_in_an_unknown_frame_is_refused(scan_run):
    twists, diags = _phase(scan_run, "laser_frame")
    assert all(abs(tw[1]) < 1e-3 for tw in twists)
    last = diags[-1]
    assert (
        "frame 'laser' is neither the odometry frame 'odom' nor the base frame" in (last["message"])
    )
    assert int(last["values"]["world.scans_refused"]) > 0
    assert scan_run["exit_code"] == 0


@pytest.fixture(scope="module")
def sim_world_run(tmp_path_factory, warm_jit):
    args = ["-p", "joy_timeout_s:=2.0", "-p", "condition:=nearest-safe"]
    tmp = tmp_path_factory.mktemp("ros2_sim_world")
    return run_scenario("sim_world", tmp, world="forest", ros_args=args, seconds=5.0)


def test_sim_world_publishes_its_map_and_a_scan(sim_world_run):
    run = sim_world_run
    assert run["maps"] == [[1200, 320, pytest.approx(0.025), "odom"]]  # the forest, 30 m x 8 m
    assert run["n_scans"] > 5
    frame, n_rays, nearest, _n_inf = run["scans"][-1]
    assert frame == "base_link" and n_rays == 720 and 0.3 < nearest < 8.0


def test_sim_world_robot_drives_with_both_layers_fresh(sim_world_run):
    run = sim_world_run
    values = run["diags"][-1]["values"]
    assert values["world.sources"] == "map+scan" and values["world.problem"] == ""
    assert values["world.map_static"] == "True"  # map_max_age 0: the latched map never ages
    assert values["world.n_primitives"] == "2601"  # --sim-world's lighter library
    assert float(values["world.clearance_m"]) > 0.3
    _t, x, _y, child = run["odom"][-1]
    assert child == "base_link" and x > 1.2  # started at the forest's start, x = 1 m
    assert run["exit_code"] == 0
