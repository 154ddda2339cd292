"""A client connected to the live server sees the session channels advertised and data."""

import asyncio
import json
import struct

import numpy as np
import pytest

pytest.importorskip("foxglove", reason="needs the live extra (foxglove-sdk)")
websockets = pytest.importorskip("websockets")

from mpteleop.app.live import FoxgloveLive  # noqa: E402
from mpteleop.app.session import Session, SessionConfig  # noqa: E402
from mpteleop.logs.msgdefs import CHANNELS  # noqa: E402


class Hold:
    def reset(self, *, seed=None):
        pass

    def act(self, t, state):
        return np.array([0.2])


def test_client_sees_channels_and_receives_ticks(tmp_path):
    live = FoxgloveLive(port=0)
    assert live.url.startswith("ws://127.0.0.1:")
    cfg = SessionConfig("racetrack", "kinematic", "none", seed=0, max_duration=20.0)
    session = Session(cfg, Hold(), clock="sim", log_path=tmp_path / "s.mcap", sinks=(live,))
    session.start()

    async def client():
        async with websockets.connect(live.url, subprotocols=["foxglove.sdk.v1"]) as ws:
            channels = {}
            while len(channels) < len(CHANNELS):
                msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
                if msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
            tick = channels["/teleop/tick"]
            assert tick["encoding"] == "cdr" and tick["schemaName"] == "mpteleop_msgs/msg/Tick"
            assert channels["/joy"]["schemaName"] == "sensor_msgs/msg/Joy"
            await ws.send(
                json.dumps(
                    {"op": "subscribe", "subscriptions": [{"id": 7, "channelId": tick["id"]}]}
                )
            )
            for _ in range(100):  # the session keeps ticking while we wait
                session.step()
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.05)
                except TimeoutError:
                    continue
                if isinstance(frame, bytes) and frame[0] == 1:
                    sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
                    return sub_id, channels
            raise AssertionError("no message arrived")

    try:
        sub_id, channels = asyncio.run(client())
    finally:
        session.close()
        live.close()
        live.close()
    assert sub_id == 7
    assert set(channels) == set(CHANNELS)
