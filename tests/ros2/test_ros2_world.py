"""The node's obstacle layers and the session pruning against them (no ROS, fake clock)."""

import math

import numpy as np
import pytest

from mpteleop.ros2.inputs import map_joy
from mpteleop.ros2.params import build_config
from mpteleop.ros2.session import NO_POSE, AssistSession
from mpteleop.ros2.vehicle import OdometryVehicle
from mpteleop.ros2.world import WorldMonitor, WorldSettings, WorldView, scan_grid
from mpteleop.world.grid import grid_from_array

FORWARD = [0.0, 0.8]  # Joy axes: v_x 0.2 m/s, omega 0


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _free(frame="odom", size=10.0):
    n = int(size / 0.05)
    return grid_from_array(np.zeros((n, n), bool), 0.05, (-size / 2, -size / 2, 0.0), frame=frame)


def _wall(x, frame="odom"):
    """A 10 m map around the origin, blocked from ``x`` m on."""
    occ = np.zeros((200, 200), bool)
    occ[:, int(round((x + 5.0) / 0.05)) :] = True
    return grid_from_array(occ, 0.05, (-5.0, -5.0, 0.0), frame=frame)


class Rig:
    """A session with obstacles, a fake clock and an odometry that follows the commands."""

    def __init__(self, **values):
        self.clock = FakeClock()
        params = {
            "condition": "nearest-safe",
            "world.map_topic": "map",
            "library.n": 21,
            "joy_timeout_s": 2.0,
            **values,
        }
        self.cfg = build_config(params)
        self.vehicle = OdometryVehicle(self.clock, self.cfg["odom_timeout_s"])
        self.session = AssistSession(self.cfg, self.vehicle)
        self.world = self.session.world
        self.position, self.yaw = np.zeros(3), 0.0
        self.odometry = True

    def run(self, seconds, axes=FORWARD, also=None):
        """50 Hz control ticks, Joy at 25 Hz; ``also(t)`` each tick. Returns the commands."""
        sample = map_joy(axes, [1], self.cfg.joy)
        out = []
        for k in range(round(seconds * 50)):
            self.clock.t += 0.02
            if also is not None:
                also(self.clock.t)
            if self.odometry:
                self.vehicle.observe(self.position, self.yaw, np.zeros(3), 0.0)
            if k % 2 == 0:
                self.session.on_input(sample, self.clock.t)
            command = self.session.tick(self.clock.t).command
            if command is not None:
                self.position = self.position + 0.02 * command[0] * np.array(
                    [math.cos(self.yaw), math.sin(self.yaw), 0.0]
                )
                self.yaw += 0.02 * command[1]
                out.append(command)
        return np.array(out)

    def diagnostics(self):
        return self.session.diagnostics(self.clock.t)


# ---------------------------------------------------------------------- parameters
def test_the_world_is_off_by_default():
    cfg = build_config()
    assert cfg["world.map_topic"] == "" and cfg["world.scan_topic"] == ""
    assert WorldSettings.from_config(cfg) is None
    session = AssistSession(cfg, OdometryVehicle(FakeClock()))
    assert session.world is None and session.pruner is None and not session.prunes
    assert not any(k.startswith("world.") for k in session.diagnostics(0.0)[2])


def test_world_parameters_reach_the_settings():
    cfg = build_config(
        {
            "world.map_topic": "local_costmap/costmap",
            "world.scan_topic": "scan",
            "world.footprint_radius": 0.3,
            "world.margin": 0.1,
            "world.latency": 0.2,
            "world.max_age": 0.25,
            "world.map_max_age": 2,  # an integer for a double
            "world.unknown_is_occupied": False,
            "world.occupied_threshold": 99,
            "world.scan_resolution": 0.1,
            "world.scan_half_width": 3.0,
            "world_frame": "odom2",
        }
    )
    s = WorldSettings.from_config(cfg)
    assert s.topics == {"map": "local_costmap/costmap", "scan": "scan"}
    assert (s.safety.footprint_radius, s.safety.margin, s.safety.latency) == (0.3, 0.1, 0.2)
    assert (s.scan_max_age, s.map_max_age) == (0.25, 2.0)
    assert s.grid_options == {"occupied_threshold": 99, "unknown_is_occupied": False}
    assert (s.scan_resolution, s.scan_half_width, s.odom_frame) == (0.1, 3.0, "odom2")


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"condition": "nearest-safe"}, "world.map_topic"),
        ({"condition": "safety-scale"}, "world.scan_topic"),
        (
            {
                "world.scan_topic": "scan",
                "world.scan_resolution": 0.005,
                "world.scan_half_width": 100.0,
            },
            "local grid",
        ),
        ({"world.map_topic": "map", "library.n": 201}, "more than 20000"),
        ({"world.margin": -0.1}, "world.margin"),
        ({"world.max_age": 0.0}, "world.max_age"),
        ({"world.occupied_threshold": 0}, "world.occupied_threshold"),
    ],
)
def test_bad_world_parameters_are_refused(values, match):
    with pytest.raises(ValueError, match=match):
        build_config(values)


# ---------------------------------------------------------------------- the session
def test_no_map_yet_stops_and_a_map_lets_the_robot_drive():
    rig = Rig()
    cmds = rig.run(1.0)
    assert len(cmds) and np.all(cmds[:, 0] == 0.0)  # engaged, stopped: nothing is safe
    level, message, values = rig.diagnostics()
    assert level == "warn" and "nothing is safe: no map yet on 'map'" in message
    assert values["world.problem"] == "no map yet on 'map'" and values["world.n_safe"] == 0
    assert values["world.stop_reason"] == "no map" and math.isnan(values["world.clearance_m"])
    rig.world.accept("map", _free(), rig.clock.t, 0.0)
    cmds = rig.run(1.0)
    assert cmds[-1][0] == pytest.approx(0.2)
    level, message, values = rig.diagnostics()
    assert (level, message) == ("ok", "assisting (nearest-safe)")
    assert values["world.n_safe"] == values["world.n_primitives"] == 441
    assert values["world.clearance_m"] == pytest.approx(4.75, abs=0.15)
    assert values["world.map_static"] is True and values["world.pruning"] is True


def test_a_new_map_takes_effect_at_the_next_input_tick():
    rig = Rig()
    rig.world.accept("map", _free(), rig.clock.t, 0.0)
    rig.run(1.0)
    assert rig.session.pruner.grid.layers[0].shape == (200, 200)
    rig.world.accept("map", _wall(rig.position[0] + 0.5), rig.clock.t, 0.0)  # a wall 0.5 m ahead
    cmds = rig.run(3.0)
    assert cmds[-1][0] < 0.2 - 1e-9  # slowed or stopped by the next decision
    values = rig.diagnostics()[2]
    assert values["world.n_safe"] < 441
    assert values["world.clearance_m"] >= 0.25 - 1e-9  # never closer than footprint + margin


def test_static_maps_never_go_stale_and_a_costmap_does():
    # map_max_age 0 (the default): map_server's map, whatever its stamp, is static
    rig = Rig()
    rig.world.accept("map", _free(), rig.clock.t, stamp=rig.clock.t - 50.0)
    cmds = rig.run(3.0)
    assert cmds[-1][0] == pytest.approx(0.2)
    # map_max_age 1: a map stamped 0 is still static, a stamped one goes stale
    rig = Rig(**{"world.map_max_age": 1.0})
    rig.world.accept("map", _free(), rig.clock.t, stamp=0.0)
    assert rig.run(2.0)[-1][0] == pytest.approx(0.2)
    rig.world.accept("map", _free(), rig.clock.t, stamp=rig.clock.t)
    cmds = rig.run(2.0)
    assert cmds[-1][0] == 0.0
    level, message, values = rig.diagnostics()
    assert level == "warn" and "stale map" in message and "world.map_max_age 1 s" in message
    assert values["world.stop_reason"] == "stale map" and values["world.map_age_s"] > 1.0


def test_age_counts_from_the_older_of_stamp_and_receipt():
    settings = WorldSettings.from_config(
        build_config({"world.scan_topic": "scan", "world.max_age": 0.5})
    )
    monitor = WorldMonitor(settings)
    grid = _free()
    monitor.accept("scan", grid, receipt=10.0, stamp=9.0)  # a stamp 1 s old on arrival
    view, problem, level = monitor.status(10.1)
    assert isinstance(view, WorldView) and view.is_stale(0.0, 1.0)
    assert problem.startswith("stale scan: 1.10 s old") and level == "warn"
    monitor.accept("scan", grid, receipt=10.0, stamp=99.0)  # a clock ahead: the receipt
    view, problem, _ = monitor.status(10.4)
    assert problem == "" and not view.is_stale(1e9, 0.0)
    monitor.accept("scan", grid, receipt=10.0, stamp=0.0)  # unstamped: the receipt
    assert monitor.status(10.4)[1] == "" and "stale scan" in monitor.status(10.6)[1]


def test_a_refused_map_drops_the_layer_and_stops_with_an_error():
    rig = Rig()
    rig.world.accept("map", _free(), rig.clock.t, 0.0)
    assert rig.run(1.0)[-1][0] == pytest.approx(0.2)
    rig.world.refuse("map", "map refused: frame 'map' is not the odometry frame", rig.clock.t)
    cmds = rig.run(1.0)
    assert cmds[-1][0] == 0.0
    level, message, values = rig.diagnostics()
    assert level == "error" and "frame 'map'" in message
    assert values["world.maps_refused"] == 1 and values["world.maps_received"] == 2
    assert values["world.map_age_s"] == 1e9  # no layer


def test_with_obstacles_the_session_engages_only_with_fresh_odometry():
    rig = Rig()
    rig.world.accept("map", _free(), rig.clock.t, 0.0)
    rig.odometry = False
    assert len(rig.run(1.0)) == 0  # nothing published: not engaged
    level, message, _ = rig.diagnostics()
    assert level == "warn" and message.startswith(NO_POSE)
    rig.odometry = True
    assert rig.run(1.0)[-1][0] == pytest.approx(0.2)
    rig.odometry = False  # lost while driving: nothing is safe once it is stale
    cmds = rig.run(1.5)
    assert cmds[-1][0] == 0.0 and NO_POSE in rig.diagnostics()[1]


def test_a_condition_that_does_not_prune_only_reports_the_world():
    rig = Rig(condition="none")
    assert rig.session.pruner is not None and not rig.session.prunes
    rig.odometry = False  # nor does it wait for odometry
    cmds = rig.run(1.0)  # no map: "none" drives anyway (it never looked at obstacles)
    assert cmds[-1][0] == pytest.approx(0.2)
    level, message, values = rig.diagnostics()
    assert level == "ok" and "nothing is safe" not in message
    assert values["world.pruning"] is False and values["world.problem"] == "no map yet on 'map'"


def test_safety_scale_stops_on_a_stale_map():
    rig = Rig(condition="safety-scale", **{"world.map_max_age": 0.5})
    rig.world.accept("map", _free(), rig.clock.t, stamp=rig.clock.t + 0.9)  # receipt counts
    assert rig.run(0.4)[-1][0] == pytest.approx(0.2, abs=1e-3)
    cmds = rig.run(1.0)
    assert cmds[-1][0] == 0.0 and rig.diagnostics()[2]["world.stop_reason"] == "stale map"


def test_warm_up_prunes_and_leaves_no_map_behind():
    rig = Rig()
    rig.session.warm_up()
    assert rig.session.pruner.grid is None and rig.session.status.engagements == 0


# ---------------------------------------------------------------------- layers
def test_frames_a_map_and_a_scan_may_be_in():
    monitor = WorldMonitor(
        WorldSettings.from_config(build_config({"world.map_topic": "m", "world.scan_topic": "s"}))
    )
    assert monitor.frame_problem("map", "odom") == ""
    assert "is not the odometry frame 'odom'" in monitor.frame_problem("map", "map")
    assert "is not the odometry frame" in monitor.frame_problem("map", "base_link")
    assert "header.frame_id is empty" in monitor.frame_problem("scan", "")
    assert monitor.frame_problem("scan", "odom") == "" and not monitor.needs_pose("odom")
    # the base frame: the `frame` parameter until odometry names its child frame
    assert monitor.frame_problem("scan", "base_link") == "" and monitor.needs_pose("base_link")
    monitor.observe_odometry_frames("odom", "base_footprint")
    assert "neither the odometry frame" in monitor.frame_problem("scan", "base_link")
    assert monitor.frame_problem("scan", "base_footprint") == ""
    monitor.observe_odometry_frames("world", "base_footprint")  # odometry in another frame
    assert "odometry is in frame 'world'" in monitor.frame_problem("scan", "base_footprint")


def test_a_base_frame_scan_is_placed_at_the_sensor_pose():
    settings = WorldSettings.from_config(build_config({"world.scan_topic": "scan"}))
    hits = np.array([[1.0, 0.0]])  # 1 m ahead of the sensor
    grid = scan_grid(hits, np.zeros((0, 2)), "base_link", 5.0, settings, (2.0, 1.0, math.pi / 2))
    assert grid.frame == "odom" and grid.stamp == 5.0
    assert grid.is_blocked(np.array([[2.0, 2.0]]))[0]  # ahead of a robot facing +y
    assert not grid.is_blocked(np.array([[2.0, 1.5]]))[0]  # the ray to it is free
    assert grid.is_blocked(np.array([[3.0, 1.0]]))[0]  # unseen: unknown, blocked
    with pytest.raises(ValueError, match="no valid reading"):
        scan_grid(np.zeros((0, 2)), np.zeros((0, 2)), "base_link", 5.0, settings, (0, 0, 0))


def test_a_view_of_two_layers_is_blocked_where_either_is():
    a, b = _wall(1.0), _wall(-5.0 + 0.05 * 150)  # walls from x = 1 and x = 2.5
    b = grid_from_array(np.fliplr(b.blocked), 0.05, (-5.0, -5.0, 0.0), frame="odom")
    view = WorldView((a, b))
    p = np.array([[0.0, 0.0], [-4.0, 0.0], [3.0, 0.0]])
    np.testing.assert_array_equal(view.is_blocked(p), [False, True, True])
    np.testing.assert_allclose(view.clearance(p), np.minimum(a.clearance(p), b.clearance(p)))
    with pytest.raises(ValueError, match="one frame"):
        WorldView((a, _free("map")))
