"""Reading a session log back: arrays per channel, tolerant of a truncated file.

:func:`read_session` reads every complete record. A file that ends early (the session
crashed or was killed before it wrote its summary) is read up to its last complete chunk
and a :class:`TruncatedLogWarning` says how much was recovered. A file that is not MCAP, an
MCAP file written by another program, a complete file with a damaged record, or a session
description (or outcome) that is not a JSON object or has a field of the wrong type
(``start_ns``, ``n_actions``, ``input_rate_hz``, ``config``) raises :class:`LogError` naming
the file and what is wrong.
"""

from __future__ import annotations

import io
import json
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpteleop.logs.writer import FORMAT
from mpteleop.validators import real_scalar

__all__ = ["LogError", "SessionLog", "TruncatedLogWarning", "read_session"]

_MAGIC = b"\x89MCAP0\r\n"


class LogError(ValueError):
    """A log file cannot be read as an mpteleop session log."""


class TruncatedLogWarning(UserWarning):
    """A log file ended early; the complete part was read."""


@dataclass
class SessionLog:
    """A session log read back.

    Attributes
    ----------
    path : Path
    session : dict
        The ``mpteleop.session`` metadata (vehicle, scenario, condition, seed, …).
    outcome : dict or None
        The ``mpteleop.outcome`` metadata (None if the session did not end cleanly).
    truncated : bool
        Whether the file ended early (see :class:`TruncatedLogWarning`).
    ticks : dict of ndarray
        ``/teleop/tick`` per input tick (T,): ``tick``, ``t`` (s), ``has_reading``,
        ``reading`` (T, q) (NaN where there was none), ``stick`` (T, q), ``index``,
        ``new_input``, ``switched``, ``stale``, ``n_candidates``, ``overrun_s`` (s).
    pose : dict of ndarray
        ``/vehicle/pose``: ``t`` (P,), ``position`` (P, 3) m, ``yaw`` (P,) rad.
    cmd : dict of ndarray
        ``/cmd_vel``: ``t`` (C,), ``command`` (C, 3) as (v_x m/s, ω rad/s, v_z m/s).
    joy : dict
        ``/joy``: ``t`` (J,), ``axes`` and ``buttons`` (lists of arrays).
    available : list of dict
        ``/teleop/available``: ``t``, ``selected``, ``indices`` (K,), ``weights`` (K,) or (0,).
    belief : dict of ndarray
        ``/teleop/belief``: ``t`` (E,), ``mean`` (E, q), ``std`` (E, q).
    metrics : list of dict
        ``/teleop/metrics`` rows with ``t``.
    n_primitives : int
        Number of ``/teleop/primitive`` messages.
    """

    path: Path
    session: dict[str, Any]
    outcome: dict[str, Any] | None
    truncated: bool
    ticks: dict[str, np.ndarray]
    pose: dict[str, np.ndarray]
    cmd: dict[str, np.ndarray]
    joy: dict[str, Any]
    available: list[dict[str, Any]] = field(default_factory=list)
    belief: dict[str, np.ndarray] = field(default_factory=dict)
    metrics: list[dict[str, float]] = field(default_factory=list)
    n_primitives: int = 0

    def readings(self) -> list[np.ndarray | None]:
        """The readings given to the loop, one per tick (None where there was none)."""
        out: list[np.ndarray | None] = []
        for has, r in zip(self.ticks["has_reading"], self.ticks["reading"], strict=True):
            out.append(r.copy() if has else None)
        return out


def _stamp_s(header, start_ns: int) -> float:
    ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
    return (ns - start_ns) / 1e9


def read_session(path: str | os.PathLike) -> SessionLog:
    """Read a session log.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    SessionLog

    Raises
    ------
    LogError
        Missing file, not an MCAP file, not an mpteleop session log, a damaged record in
        a complete file, or a session description or outcome that is not a JSON object or
        whose fields are of the wrong type or out of range (see :func:`_check_session`);
        the message names the file.

    Warns
    -----
    TruncatedLogWarning
        The file ended early; the records up to the last complete one are returned.
    """
    try:
        from mcap.exceptions import InvalidMagic
        from mcap.records import Channel, Message, Metadata, Schema
        from mcap.stream_reader import StreamReader
        from mcap_ros2.decoder import DecoderFactory
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(
            "session logs need mcap and mcap-ros2-support: pip install 'mpteleop[live]'"
        ) from exc

    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except FileNotFoundError:
        raise LogError(f"{path}: no such log file") from None
    except IsADirectoryError:
        raise LogError(f"{path}: is a folder, not a log file") from None
    except OSError as exc:
        raise LogError(f"{path}: cannot read: {exc}") from None
    if not data.startswith(_MAGIC):
        raise LogError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")
    complete = len(data) >= 2 * len(_MAGIC) and data.endswith(_MAGIC)

    reader = StreamReader(io.BytesIO(data), validate_crcs=True)
    factory = DecoderFactory()
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    decoders: dict[int, Any] = {}
    meta: dict[str, dict] = {}
    msgs: dict[str, list] = {}
    n_records = 0
    problem = None
    try:
        for rec in reader.records:
            n_records += 1
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Metadata):
                meta[rec.name] = dict(rec.metadata)
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is None:
                    raise LogError(f"{path}: message on unknown channel {rec.channel_id}")
                dec = decoders.get(ch.id)
                if dec is None:
                    dec = factory.decoder_for(ch.message_encoding, schemas.get(ch.schema_id))
                    if dec is None:
                        raise LogError(
                            f"{path}: channel {ch.topic!r} has no ROS 2 (cdr) schema; "
                            "not an mpteleop session log"
                        )
                    decoders[ch.id] = dec
                msgs.setdefault(ch.topic, []).append(dec(rec.data))
    except LogError:
        raise
    except InvalidMagic:
        problem = "bad MCAP magic bytes"
    except Exception as exc:  # noqa: BLE001 - any decoding failure of a damaged/short file
        problem = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    truncated = False
    if problem is not None:
        if complete:
            raise LogError(f"{path}: damaged MCAP log (record {n_records + 1}: {problem})")
        truncated = True
    elif not complete:
        truncated = True
    if "mpteleop.session" not in meta:
        if truncated and n_records <= 1:
            raise LogError(f"{path}: truncated before the session description; nothing to read")
        raise LogError(
            f"{path}: an MCAP file but not an mpteleop session log (no 'mpteleop.session' metadata)"
        )
    session = _json_object(path, meta["mpteleop.session"], "session description")
    if session.get("format") != FORMAT:
        raise LogError(
            f"{path}: session log format {session.get('format')!r}, this mpteleop reads {FORMAT!r}"
        )
    _check_session(path, session)
    outcome = None
    if "mpteleop.outcome" in meta:
        outcome = _json_object(path, meta["mpteleop.outcome"], "session outcome")
        for key in ("status", "failure"):
            if key in outcome and not isinstance(outcome[key], str):
                raise LogError(f"{path}: session outcome: field {key!r} is not a string")
    n_msgs = sum(len(v) for v in msgs.values())
    if truncated:
        warnings.warn(
            f"{path}: the log ends early (the session did not close it); read its "
            f"{n_msgs} complete messages up to t = "
            f"{_last_t(msgs):.1f} s",
            TruncatedLogWarning,
            stacklevel=2,
        )
    return _assemble(path, session, outcome, truncated, msgs)


def _json_object(path: Path, record: dict, what: str) -> dict[str, Any]:
    """The JSON object of a metadata record (``{"json": text}``), or LogError naming it."""
    try:
        value = json.loads(record["json"])
    except (KeyError, ValueError) as exc:
        raise LogError(f"{path}: unreadable {what}: {exc}") from None
    if not isinstance(value, dict):
        raise LogError(f"{path}: the {what} is not a JSON object: {value!r:.60}")
    return value


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _positive_float(v: Any) -> bool:
    """A finite real number > 0 (not a bool; JSON integers may be beyond the float range)."""
    try:
        return real_scalar("value", v) > 0
    except ValueError:
        return False


def _check_session(path: Path, session: dict[str, Any]) -> None:
    """The fields of the session description the reader and the analysis use.

    ``start_ns`` (UNIX time of t = 0, ns: an integer in [0, 2**63)), ``n_actions`` (an
    integer >= 1; the ticks' lengths are checked against it), ``input_rate_hz`` (a number >
    0) and ``config`` (a JSON object; :class:`mpteleop.app.session.SessionConfig` checks
    its fields). Absent fields take their defaults.
    """

    def bad(key: str, what: str) -> LogError:
        return LogError(
            f"{path}: session description: field {key!r} must be {what}, got {session[key]!r:.60}"
        )

    if "start_ns" in session:
        v = session["start_ns"]
        if not (_is_int(v) and 0 <= v < 2**63):
            raise bad("start_ns", "an integer in [0, 2**63) (UNIX time, ns)")
    if "n_actions" in session and not (_is_int(session["n_actions"]) and session["n_actions"] >= 1):
        raise bad("n_actions", "an integer >= 1")
    if "input_rate_hz" in session and not _positive_float(session["input_rate_hz"]):
        raise bad("input_rate_hz", "a number > 0")
    if "config" in session and not isinstance(session["config"], dict):
        raise bad("config", "a JSON object")


def _check_ticks(path: Path, ticks: list, q: int) -> None:
    """Every tick's stick (and reading, if any) has the description's n_actions values."""
    for k, m in enumerate(ticks):
        n_reading = len(m.reading) if m.has_reading else q
        if len(m.stick) != q or n_reading != q:
            raise LogError(
                f"{path}: tick {k} has {len(m.stick)} stick and {n_reading} reading values, "
                f"but the session description says n_actions = {q}"
            )


def _last_t(msgs: dict[str, list]) -> float:
    ticks = msgs.get("/teleop/tick", [])
    return float(ticks[-1].t) if ticks else 0.0


def _assemble(path, session, outcome, truncated, msgs) -> SessionLog:
    start = int(session.get("start_ns", 0))
    q = int(session.get("n_actions", 1))
    tk = msgs.get("/teleop/tick", [])
    _check_ticks(path, tk, q)
    ticks = {
        "tick": np.array([m.tick for m in tk], dtype=int),
        "t": np.array([m.t for m in tk], dtype=float),
        "has_reading": np.array([m.has_reading for m in tk], dtype=bool),
        "reading": np.array(
            [list(m.reading) if m.has_reading else [math.nan] * q for m in tk], dtype=float
        ).reshape(-1, q),
        "stick": np.array([list(m.stick) for m in tk], dtype=float).reshape(-1, q),
        "index": np.array([m.index for m in tk], dtype=int),
        "new_input": np.array([m.new_input for m in tk], dtype=bool),
        "switched": np.array([m.switched for m in tk], dtype=bool),
        "stale": np.array([m.stale for m in tk], dtype=bool),
        "n_candidates": np.array([m.n_candidates for m in tk], dtype=int),
        "overrun_s": np.array([m.overrun_s for m in tk], dtype=float),
    }
    ps = msgs.get("/vehicle/pose", [])
    pose = {
        "t": np.array([_stamp_s(m.header, start) for m in ps]),
        "position": np.array(
            [[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in ps]
        ).reshape(-1, 3),
        "yaw": np.array([2.0 * math.atan2(m.pose.orientation.z, m.pose.orientation.w) for m in ps]),
    }
    cm = msgs.get("/cmd_vel", [])
    cmd = {
        "t": ticks["t"][: len(cm)].copy(),
        "command": np.array([[m.linear.x, m.angular.z, m.linear.z] for m in cm]).reshape(-1, 3),
    }
    js = msgs.get("/joy", [])
    joy = {
        "t": np.array([_stamp_s(m.header, start) for m in js]),
        "axes": [np.array(m.axes, dtype=float) for m in js],
        "buttons": [np.array(m.buttons, dtype=int) for m in js],
    }
    available = [
        {
            "t": _stamp_s(m.header, start),
            "selected": int(m.selected),
            "indices": np.array(m.indices, dtype=int),
            "weights": np.array(m.weights, dtype=float),
        }
        for m in msgs.get("/teleop/available", [])
    ]
    bl = msgs.get("/teleop/belief", [])
    belief = {
        "t": np.array([_stamp_s(m.header, start) for m in bl]),
        "mean": np.array([list(m.mean) for m in bl], dtype=float).reshape(len(bl), -1)
        if bl
        else np.zeros((0, q)),
        "std": np.array([list(m.std) for m in bl], dtype=float).reshape(len(bl), -1)
        if bl
        else np.zeros((0, q)),
    }
    keys = (
        "input_rate_hz",
        "steering_entropy",
        "distance_to_path_m",
        "progress",
        "lap_time_s",
        "overrun_max_s",
    )
    metrics = [
        {"t": _stamp_s(m.header, start), **{k: float(getattr(m, k)) for k in keys}}
        for m in msgs.get("/teleop/metrics", [])
    ]
    return SessionLog(
        path=Path(path),
        session=session,
        outcome=outcome,
        truncated=truncated,
        ticks=ticks,
        pose=pose,
        cmd=cmd,
        joy=joy,
        available=available,
        belief=belief,
        metrics=metrics,
        n_primitives=len(msgs.get("/teleop/primitive", [])),
    )
