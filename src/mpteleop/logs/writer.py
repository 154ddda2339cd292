"""Writing a session log: one MCAP file per session, ROS 2 typed channels, flushed every second.

Channels (topic → type; all stamped with the session's time base, see below):

======================= ================================= ===================================
topic                   type                              one message per
======================= ================================= ===================================
``/joy``                ``sensor_msgs/msg/Joy``           input tick: the device's raw axes
                                                          and buttons (empty without device)
``/teleop/tick``        ``mpteleop_msgs/msg/Tick``        input tick: the reading given to the
                                                          loop (float64, exact) and what the
                                                          loop did (index, flags)
``/cmd_vel``            ``geometry_msgs/msg/Twist``       input tick: the selected primitive's
                                                          command (v_x, v_z m/s; ω rad/s)
``/teleop/primitive``   ``nav_msgs/msg/Path``             switch: the selected primitive ahead
``/vehicle/pose``       ``geometry_msgs/msg/PoseStamped`` input tick: vehicle pose (world)
``/teleop/available``   ``mpteleop_msgs/msg/AvailableSet`` new input: the set offered, with
                                                          belief weights when known
``/teleop/belief``      ``mpteleop_msgs/msg/BeliefSummary`` new input (adaptive): belief mean
                                                          and std per action dimension
``/teleop/metrics``     ``mpteleop_msgs/msg/Metrics``     second, and at the end
======================= ================================= ===================================

MCAP metadata ``mpteleop.session`` (written first) holds the session description as JSON
(vehicle, scenario, condition, seed, library, input rate…); ``mpteleop.outcome`` (written at
:meth:`SessionLogWriter.close`) holds how it ended.

Time base: ``log_time`` (ns) = the wall-clock start of the session (UNIX ns) + the session
time ``t`` in ns, so a live session's stamps are real times and a simulated one is laid
out from its start.

Crash safety: the log is written to ``<path>.partial`` (:func:`partial_path`) and renamed to
``path`` only when :meth:`SessionLogWriter.close` has written the outcome and the summary
(and synced the file), so a file under the final name is always complete. Messages are
collected in compressed chunks; the chunk in progress is written and the file flushed
(``flush`` of the OS buffer, no ``fsync``) whenever ``flush_interval_s`` of wall time has
passed since the last flush, so a killed process loses at most that interval plus one write
(the session flushes every 0.5 s: at most its last second). A ``.partial`` file (crash,
kill) is read up to its last complete chunk by :func:`mpteleop.logs.read_session`.
"""

from __future__ import annotations

import json
import math
import os
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, Self

import numpy as np

from mpteleop.logs.encode import ChannelEncoder
from mpteleop.logs.msgdefs import CHANNELS

__all__ = ["FORMAT", "PARTIAL_SUFFIX", "SessionLogWriter", "partial_path"]

#: Value of the ``format`` key in the ``mpteleop.session`` metadata.
FORMAT = "mpteleop.session/1"


#: Suffix of a log that is still being written (or whose process died).
PARTIAL_SUFFIX = ".partial"


def partial_path(path: str | os.PathLike) -> Path:
    """Where the log of ``path`` is written until it is closed: ``<path>.partial``."""
    p = Path(path)
    return p.with_name(p.name + PARTIAL_SUFFIX)


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _quat(yaw: float) -> dict[str, float]:
    return {"x": 0.0, "y": 0.0, "z": math.sin(0.5 * yaw), "w": math.cos(0.5 * yaw)}


def _f(x) -> float:
    return float(x) if x is not None else math.nan


class SessionLogWriter:
    """One session's MCAP log, written incrementally.

    Parameters
    ----------
    path : path-like
        Output file (``.mcap``); its folder is created. Written as ``<path>.partial`` and
        renamed to ``path`` (replacing a file there) when closed.
    session : dict
        Session description (JSON-serialisable), stored as metadata ``mpteleop.session``.
    start_ns : int, optional
        Wall-clock UNIX time of t = 0, ns (default: now).
    flush_interval_s : float, default=1.0
        Maximum wall time between flushes to the file, s.
    chunk_size : int, default=262144
        Chunk size in bytes before a chunk is written regardless of time.
    sinks : sequence of callable, optional
        Also receive every message as ``sink(topic, log_time_ns, cdr_bytes)`` (the
        Foxglove live view is one).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        session: dict[str, Any],
        *,
        start_ns: int | None = None,
        flush_interval_s: float = 1.0,
        chunk_size: int = 256 * 1024,
        sinks: tuple = (),
    ) -> None:
        try:
            from mcap.writer import CompressionType, Writer
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError(
                "session logs need mcap and mcap-ros2-support: pip install 'mpteleop[live]'"
            ) from exc

        if not (math.isfinite(flush_interval_s) and flush_interval_s > 0):
            raise ValueError(f"flush_interval_s must be > 0, got {flush_interval_s}")
        self.path = Path(path)
        self.writing_path = partial_path(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.start_ns = time.time_ns() if start_ns is None else int(start_ns)
        self.flush_interval_s = float(flush_interval_s)
        self.sinks = list(sinks)
        self._encoder = ChannelEncoder()
        self._file = open(self.writing_path, "wb")  # noqa: SIM115 - closed in close()
        self._w = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._w.start(profile="ros2", library=f"mpteleop {_version()}")
        schema_ids = {
            t: self._w.register_schema(t, "ros2msg", text.encode())
            for t, text in self._encoder.schemas.items()
        }
        self._channel_ids = {
            topic: self._w.register_channel(topic, "cdr", schema_ids[datatype])
            for topic, datatype in CHANNELS.items()
        }
        meta = {"format": FORMAT, "start_ns": self.start_ns, **session}
        self._w.add_metadata("mpteleop.session", {"json": json.dumps(meta, default=_json_default)})
        self.session = meta
        self.n_messages = 0
        self.n_flushes = 0
        self._closed = False
        self.flush()

    # -- low level ---------------------------------------------------------------------
    def _ns(self, t: float) -> int:
        return self.start_ns + round(float(t) * 1e9)

    def _header(self, ns: int, frame: str = "world") -> dict:
        return {"stamp": _stamp(ns), "frame_id": frame}

    def write(self, topic: str, t: float, message: dict) -> None:
        """Write ``message`` (a dict of the channel's type) on ``topic`` at session time ``t``.

        The CDR bytes also go to every sink: ``sink(topic, log_time_ns, data)``.
        """
        if self._closed:
            raise RuntimeError(f"{self.path}: the log is closed")
        ns = self._ns(t)
        data = self._encoder.encode(topic, message)
        self._w.add_message(self._channel_ids[topic], ns, data, ns, sequence=self.n_messages)
        self.n_messages += 1
        for sink in self.sinks:
            sink(topic, ns, data)
        if time.monotonic() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        """Write the chunk in progress and flush the file."""
        self._w.flush()
        self._file.flush()
        self._last_flush = time.monotonic()
        self.n_flushes += 1

    # -- typed channels ----------------------------------------------------------------
    def write_tick(
        self,
        tick: int,
        t: float,
        reading: np.ndarray | None,
        record,
        *,
        raw_axes: np.ndarray | None = None,
        raw_buttons: np.ndarray | None = None,
        command: np.ndarray | None = None,
        position: np.ndarray | None = None,
        yaw: float = 0.0,
        overrun_s: float = 0.0,
        weights: np.ndarray | None = None,
    ) -> None:
        """Log one input tick.

        Parameters
        ----------
        tick : int
            Tick number from 0.
        t : float
            Session time of the tick, s.
        reading : ndarray (q,) or None
            What was given to the loop.
        record : mpteleop.teleop.StepRecord
            What the loop did.
        raw_axes, raw_buttons : ndarray, optional
            The device's raw axes (A,) in [−1, 1] and buttons (B,) (``/joy``).
        command : ndarray (3,), optional
            (v_x, ω, v_z) of the executing primitive (``/cmd_vel``; zeros when stopped).
        position : ndarray (3,), optional
            Vehicle position observed at ``t`` (``/vehicle/pose``), m; ``yaw`` in rad.
        overrun_s : float
            How late the tick ran on the wall clock, s.
        weights : ndarray (K,), optional
            The belief over the library the offered set was drawn from (``/teleop/available``).
        """
        ns = self._ns(t)
        head = self._header(ns)
        self.write(
            "/joy",
            t,
            {
                "header": self._header(ns, "joy"),
                "axes": [float(a) for a in (raw_axes if raw_axes is not None else [])],
                "buttons": [int(b) for b in (raw_buttons if raw_buttons is not None else [])],
            },
        )
        has = reading is not None
        self.write(
            "/teleop/tick",
            t,
            {
                "header": head,
                "tick": int(tick),
                "t": float(t),
                "has_reading": has,
                "reading": [float(v) for v in np.asarray(reading, float)] if has else [],
                "stick": [float(v) for v in record.stick],
                "index": int(record.index),
                "new_input": bool(record.new_input),
                "switched": bool(record.switched),
                "stale": bool(record.stale),
                "n_candidates": int(record.n_candidates),
                "overrun_s": float(overrun_s),
            },
        )
        if command is not None:
            v_x, omega, v_z = (float(c) for c in command)
            self.write(
                "/cmd_vel",
                t,
                {
                    "linear": {"x": v_x, "y": 0.0, "z": v_z},
                    "angular": {"x": 0.0, "y": 0.0, "z": omega},
                },
            )
        if position is not None:
            p = np.asarray(position, float)
            self.write(
                "/vehicle/pose",
                t,
                {
                    "header": head,
                    "pose": {
                        "position": {"x": p[0], "y": p[1], "z": p[2]},
                        "orientation": _quat(float(yaw)),
                    },
                },
            )
        if record.new_input and record.n_candidates:
            self.write_available(t, record, weights)

    def write_available(self, t: float, record, belief: np.ndarray | None = None) -> None:
        """The set offered at a new input and, with an intent model, the belief summary.

        The set carries the weights of ``belief`` (K,), the belief it was drawn from; the
        summary is of the belief predicted for the next input.
        """
        ns = self._ns(t)
        cand = record.candidates
        indices = [] if cand is None else [int(i) for i in np.ravel(cand)]
        weights: list[float] = []
        if belief is not None and cand is not None:
            w = np.asarray(belief, float).ravel()
            weights = [float(w[i]) for i in indices if 0 <= i < w.size]
        self.write(
            "/teleop/available",
            t,
            {
                "header": self._header(ns),
                "selected": int(record.index),
                "indices": indices,
                "weights": weights,
            },
        )
        if "belief_mean" in record.info:
            info = record.info
            self.write(
                "/teleop/belief",
                t,
                {
                    "header": self._header(ns),
                    "mean": [float(m) for m in info["belief_mean"]],
                    "std": [float(math.sqrt(max(v, 0.0))) for v in info["belief_var"]],
                    "n_available_next": [int(n) for n in info.get("n_available_next", [])],
                },
            )

    def write_primitive(self, t: float, positions: np.ndarray, yaws: np.ndarray, times) -> None:
        """The selected primitive ahead: positions (M, 3) m, yaws (M,) rad at times (M,) s."""
        ns = self._ns(t)
        poses = []
        for p, y, tt in zip(
            np.asarray(positions, float), np.asarray(yaws, float), times, strict=True
        ):
            poses.append(
                {
                    "header": self._header(self._ns(tt)),
                    "pose": {
                        "position": {"x": p[0], "y": p[1], "z": p[2]},
                        "orientation": _quat(float(y)),
                    },
                }
            )
        self.write("/teleop/primitive", t, {"header": self._header(ns), "poses": poses})

    def write_metrics(self, t: float, metrics: dict[str, float]) -> None:
        """Running metrics; missing ones are NaN.

        Keys ``input_rate_hz``, ``steering_entropy``, ``distance_to_path_m``, ``progress``,
        ``lap_time_s``, ``overrun_max_s``.
        """
        keys = (
            "input_rate_hz",
            "steering_entropy",
            "distance_to_path_m",
            "progress",
            "lap_time_s",
            "overrun_max_s",
        )
        msg = {"header": self._header(self._ns(t))}
        msg.update({k: _f(metrics.get(k)) for k in keys})
        self.write("/teleop/metrics", t, msg)

    # -- end -----------------------------------------------------------------------------
    def close(self, outcome: dict[str, Any] | None = None) -> None:
        """Write the outcome metadata and the summary, close the file, rename it to ``path``.

        The file is synced before the rename, so ``path`` holds a complete log or nothing.
        Safe to call twice. If writing the end fails, the ``.partial`` file stays.
        """
        if self._closed:
            return
        self._closed = True
        try:
            if outcome is not None:
                self._w.add_metadata(
                    "mpteleop.outcome", {"json": json.dumps(outcome, default=_json_default)}
                )
            self._w.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
        finally:
            self._file.close()
        os.replace(self.writing_path, self.path)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _version() -> str:
    try:
        return version("mpteleop")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "dev"


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.integer, np.floating, np.bool_)):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return repr(obj)
