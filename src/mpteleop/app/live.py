"""The Foxglove live view: the session's channels served over Foxglove's WebSocket protocol.

:class:`FoxgloveLive` starts a Foxglove WebSocket server (PyPI ``foxglove-sdk``) with one
channel per session-log channel (same topics, same ``ros2msg`` schemas, CDR encoding) and
is a sink of :class:`~mpteleop.logs.SessionLogWriter`: every logged message is also sent
live, with identical bytes. Open Foxglove and connect to ``ws://127.0.0.1:PORT``. The server
binds to the loopback interface by default.
"""

from __future__ import annotations

from mpteleop.logs.encode import ChannelEncoder
from mpteleop.logs.msgdefs import CHANNELS

__all__ = ["FoxgloveLive", "LiveViewError"]


class LiveViewError(OSError):
    """The live view's server could not start (e.g. its port is in use)."""


class FoxgloveLive:
    """A Foxglove WebSocket server publishing the session channels.

    Parameters
    ----------
    host : str, default="127.0.0.1"
        Interface to bind (loopback by default; ``0.0.0.0`` for every interface).
    port : int, default=8765
        TCP port (0: any free port; see :attr:`port`).

    Raises
    ------
    LiveViewError
        If the server cannot start; the message says how to pick another port.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 8765) -> None:
        try:
            import foxglove
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError(
                "--foxglove needs foxglove-sdk: pip install 'mpteleop[live]'"
            ) from exc

        enc = ChannelEncoder()
        self._ctx = foxglove.Context()
        self.channels = {
            topic: foxglove.Channel(
                topic,
                schema=foxglove.Schema(
                    name=datatype, encoding="ros2msg", data=enc.schemas[datatype].encode()
                ),
                message_encoding="cdr",
                context=self._ctx,
            )
            for topic, datatype in CHANNELS.items()
        }
        try:
            self._server = foxglove.start_server(
                name="mpteleop", host=host, port=int(port), context=self._ctx
            )
        except RuntimeError as exc:  # foxglove's FoxgloveError
            text = str(exc)
            if "in use" in text:
                raise LiveViewError(
                    f"the Foxglove port {port} on {host} is in use (another server?); "
                    "choose another with --foxglove-port N (0 picks a free one)"
                ) from None
            raise LiveViewError(
                f"the Foxglove server could not start on {host}:{port}: {text}"
            ) from None
        self.host = host
        self._closed = False

    @property
    def port(self) -> int:
        """The TCP port the server listens on."""
        return int(self._server.port)

    @property
    def url(self) -> str:
        """``ws://host:port`` for Foxglove's "open connection"."""
        return f"ws://{self.host}:{self.port}"

    def __call__(self, topic: str, log_time_ns: int, data: bytes) -> None:
        """Send one message (the :class:`SessionLogWriter` sink interface)."""
        ch = self.channels.get(topic)
        if ch is not None and not self._closed:
            ch.log(data, log_time=log_time_ns)

    def close(self) -> None:
        """Stop the server; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        self._server.stop()
