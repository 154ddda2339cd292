import time
import warnings

import numpy as np
import pytest

pytest.importorskip("mcap_ros2", reason="needs the live extra (mcap, mcap-ros2-support)")

from mpteleop.assist import DirectPolicy
from mpteleop.logs import (
    LogError,
    SessionLogWriter,
    TruncatedLogWarning,
    read_session,
)
from mpteleop.primitives import MotionState, ground_library
from mpteleop.teleop import TeleopLoop


def _session(path, n=30, close=True, flush_interval_s=1.0):
    lib = ground_library(n=21)
    loop = TeleopLoop(lib, DirectPolicy())
    loop.reset(MotionState.at_rest(np.zeros(3), 0.0), seed=1)
    rng = np.random.default_rng(0)
    w = SessionLogWriter(
        path, {"n_actions": 1, "vehicle": "kinematic"}, flush_interval_s=flush_interval_s
    )
    readings = []
    for k in range(n):
        t = k * 0.1
        reading = None if k % 7 == 3 else rng.uniform(-1, 1, 1)
        readings.append(reading)
        rec = loop.step(t, reading)
        w.write_tick(
            k,
            t,
            reading,
            rec,
            raw_axes=np.array([0.1, -0.2]),
            raw_buttons=np.array([0, 1]),
            command=lib.commands(rec.index)[0] if rec.index >= 0 else np.zeros(3),
            position=np.array([t, 0.0, 1.0]),
            yaw=0.3,
        )
        if rec.switched:
            w.write_primitive(t, np.zeros((5, 3)), np.zeros(5), t + np.arange(5) * 0.1)
        w.write_metrics(t, {"input_rate_hz": 5.0})
    if close:
        w.close({"status": "completed"})
        w.close()
    return readings, loop, w


def test_round_trip(tmp_path):
    path = tmp_path / "s.mcap"
    readings, loop, _ = _session(path)
    log = read_session(path)
    assert not log.truncated and log.outcome == {"status": "completed"}
    assert log.session["vehicle"] == "kinematic"
    got = log.readings()
    assert len(got) == len(readings)
    for a, b in zip(got, readings, strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a, b)  # float64, exact
    np.testing.assert_array_equal(log.ticks["index"], [r.index for r in loop.records])
    np.testing.assert_allclose(log.pose["yaw"], 0.3)
    np.testing.assert_allclose(log.pose["position"][:, 0], np.arange(30) * 0.1)
    np.testing.assert_allclose(log.joy["axes"][0], [0.1, -0.2], rtol=1e-6)
    assert log.n_primitives == int(sum(r.switched for r in loop.records))
    assert len(log.metrics) == 30 and log.metrics[0]["input_rate_hz"] == 5.0
    assert log.cmd["command"].shape == (30, 3)


def test_crashed_session_is_read_up_to_the_last_flush_with_a_warning(tmp_path):
    path = tmp_path / "crash.mcap"
    _readings, _, w = _session(path, n=20, close=False)
    w.flush()  # what the 1 s timer does; then the process "dies" (no close)
    assert not path.exists()  # only a closed log has the final name
    partial = w.writing_path
    assert partial.name == "crash.mcap.partial"
    size = partial.stat().st_size
    with pytest.warns(TruncatedLogWarning, match="ends early"):
        log = read_session(partial)
    assert log.truncated and log.outcome is None
    assert len(log.ticks["t"]) == 20
    # cut inside the last chunk: everything before that chunk survives
    data = partial.read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: size - 50])
    with pytest.warns(TruncatedLogWarning):
        cut = read_session(tmp_path / "cut.mcap")
    assert 0 < len(cut.ticks["t"]) <= 20
    w._file.close()


def test_timer_flushes_at_most_every_interval(tmp_path):
    path = tmp_path / "timer.mcap"
    w = SessionLogWriter(path, {"n_actions": 1}, flush_interval_s=0.05)
    n0 = w.n_flushes
    w.write_metrics(0.0, {})
    time.sleep(0.06)
    w.write_metrics(0.1, {})  # the second write sees the interval passed
    assert w.n_flushes == n0 + 1
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        log = read_session(w.writing_path)  # unclosed, but both messages are on disk
    assert len(log.metrics) == 2
    w.close()


def test_not_mcap(tmp_path):
    p = tmp_path / "notes.mcap"
    p.write_text("hello")
    with pytest.raises(LogError, match=r"notes\.mcap.*not an MCAP file"):
        read_session(p)


def test_missing(tmp_path):
    with pytest.raises(LogError, match="no such log file"):
        read_session(tmp_path / "nope.mcap")


def test_foreign_mcap(tmp_path):
    from mcap.writer import Writer

    p = tmp_path / "other.mcap"
    with open(p, "wb") as fh:
        w = Writer(fh)
        w.start()
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/x", "json", sid)
        w.add_message(cid, 1, b"{}", 1)
        w.finish()
    with pytest.raises(LogError, match=r"other\.mcap.*not an mpteleop session log"):
        read_session(p)


def test_damaged_complete_file(tmp_path):
    path = tmp_path / "s.mcap"
    _session(path)
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        chunk = make_reader(fh).get_summary().chunk_indexes[0]
    data = bytearray(path.read_bytes())
    mid = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[mid : mid + 16] = b"\xff" * 16
    (tmp_path / "bad.mcap").write_bytes(bytes(data))
    with pytest.raises(LogError, match=r"bad\.mcap: damaged MCAP log"):
        read_session(tmp_path / "bad.mcap")


def test_standard_ros2_reader_decodes_every_channel(tmp_path):
    """The file is a plain ROS 2 MCAP: mcap-ros2-support's own reader decodes it."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path = tmp_path / "s.mcap"
    _session(path, n=12)
    seen = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, _message, decoded in reader.iter_decoded_messages():
            seen.setdefault(channel.topic, (schema.name, decoded))
    assert seen["/joy"][0] == "sensor_msgs/msg/Joy"
    assert list(seen["/joy"][1].buttons) == [0, 1]
    assert seen["/cmd_vel"][0] == "geometry_msgs/msg/Twist"
    assert seen["/vehicle/pose"][1].header.frame_id == "world"
    assert seen["/teleop/primitive"][0] == "nav_msgs/msg/Path"
    assert len(seen["/teleop/primitive"][1].poses) == 5
    assert seen["/teleop/tick"][1].tick == 0
