"""Copy a session log's messages into a new file with other metadata (for damaged-log tests)."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping

SESSION_KEY = "mpteleop.session"


def write_log_copy(
    dst: str | os.PathLike,
    records: Iterable,
    metadata: Mapping[str, Mapping[str, str]],
    library: str = "mpteleop",
) -> None:
    """Write ``records`` of a read log to ``dst`` with ``metadata`` instead of its own.

    ``records``: ``(schema, channel, message)`` as ``mcap`` readers' ``iter_messages()``
    yields them; ``metadata``: name → string map. ``mpteleop.session`` (when present) is
    written before the messages, as the writer does, every other record after them.
    """
    from mcap.writer import Writer

    meta = dict(metadata)
    with open(dst, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library=library)
        if SESSION_KEY in meta:
            w.add_metadata(SESSION_KEY, dict(meta.pop(SESSION_KEY)))
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in records:
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id]
                )
            w.add_message(
                channels[channel.id], message.log_time, message.data, message.publish_time
            )
        for name, data in meta.items():
            w.add_metadata(name, dict(data))
        w.finish()
