"""CDR encoding of the session channels (the bytes ROS 2 puts on the wire and in bags).

One :class:`ChannelEncoder` turns a channel's message (a dict of its ROS 2 type) into CDR
bytes, shared by the MCAP file and the Foxglove live view so both carry identical bytes.
The encoders are generated from the ``ros2msg`` schema text by ``mcap-ros2-support``.
"""

from __future__ import annotations

from collections.abc import Callable

from mpteleop.logs.msgdefs import CHANNELS, schema_text

__all__ = ["ChannelEncoder"]


class ChannelEncoder:
    """Encoders for every session channel.

    Attributes
    ----------
    schemas : dict
        Datatype → ``ros2msg`` schema text.
    """

    def __init__(self) -> None:
        try:
            from mcap_ros2._dynamic import serialize_dynamic
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError(
                "session logs need mcap and mcap-ros2-support: pip install 'mpteleop[live]'"
            ) from exc
        self.schemas = {t: schema_text(t) for t in sorted(set(CHANNELS.values()))}
        self._enc: dict[str, Callable] = {}
        for datatype, text in self.schemas.items():
            self._enc[datatype] = serialize_dynamic(datatype, text)[datatype]

    def encode(self, topic: str, message: dict) -> bytes:
        """CDR bytes of ``message`` on ``topic`` (a key of ``msgdefs.CHANNELS``)."""
        return self._enc[CHANNELS[topic]](message)
