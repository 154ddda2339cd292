"""A ``drive`` session in one TOML file (``mpteleop drive --config FILE``).

Every table and key is optional; a key given on the command line wins over the file::

    [session]
    scenario = "racetrack"        # a scenario of the platform
    condition = "adaptive"        # a condition a person can drive
    platform = "quadrotor"        # quadrotor or kinematic
    seed = 0                      # >= 0
    max_duration = 120.0          # s; omit for the scenario's limit
    axes = ["omega"]              # or ["v_x", "v_z", "omega"] (quadrotor)

    [device]
    kind = "auto"                 # auto, gamepad or keyboard
    mapping = "my-pad.toml"       # a mapping file (relative to this file), or a table:
    # [device.mapping]            #   the mapping file's content inline
    # [device.mapping.axes.omega]
    # axis = 0

    [log]
    folder = "mpteleop-out/sessions"   # logs go to FOLDER/SCENARIO-CONDITION-TIME.mcap
    # file = "session.mcap"            # or exactly this file

    [window]
    size = [1280, 720]            # px, at least 320 x 200
    fps = 60.0                    # frame-rate cap
    stay = false                  # keep the window open after the session ended

    [foxglove]
    enabled = false
    host = "127.0.0.1"            # 0.0.0.0 to view from another machine
    port = 8765                   # 0: a free one

Relative paths are read from the file's folder.
"""

from __future__ import annotations

import ipaddress
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mpteleop.app.session import SessionConfig
from mpteleop.app.toml_file import SettingsFileError, Table, read_toml

__all__ = ["DriveConfig", "check_host", "load_drive_config"]

DEVICES = ("auto", "gamepad", "keyboard")
_HOSTNAME = re.compile(
    r"^(?=.{1,253}$)[A-Za-z0-9]([A-Za-z0-9-]{0,62}[A-Za-z0-9])?(\.[A-Za-z0-9]([A-Za-z0-9-]{0,62}[A-Za-z0-9])?)*$"
)


def check_host(host: str) -> str:
    """``host`` if it is an IP address or a host name, else ``ValueError``."""
    try:
        ipaddress.ip_address(host)
        return host
    except ValueError:
        pass
    if not isinstance(host, str) or not _HOSTNAME.match(host):
        raise ValueError(f"not an IP address or host name: {host!r:.60}")
    return host


@dataclass(frozen=True)
class DriveConfig:
    """What a ``drive`` config file sets (None: not set, the command's default applies).

    Attributes mirror the command's options (``dest`` names of ``mpteleop drive``).
    """

    scenario: str | None = None
    condition: str | None = None
    platform: str | None = None
    seed: int | None = None
    max_duration: float | None = None
    axes: tuple[str, ...] | None = None
    device: str | None = None
    mapping: str | None = None
    mapping_table: dict | None = None
    log: str | None = None
    log_folder: str | None = None
    size: tuple[int, int] | None = None
    fps: float | None = None
    stay: bool | None = None
    foxglove: bool | None = None
    foxglove_host: str | None = None
    foxglove_port: int | None = None

    def defaults(self) -> dict[str, Any]:
        """The options this file sets, as ``{dest: value}``."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


def load_drive_config(path: str | os.PathLike) -> DriveConfig:
    """Read and check a drive config file (see the module docstring).

    Raises
    ------
    SettingsFileError
        Naming the file, the table and the key: a missing file, malformed TOML, an unknown
        table or key, a value of the wrong type or range, an unknown scenario or condition.
    """
    p = Path(path)
    top = Table(
        read_toml(p, "drive config"), str(p), ("session", "device", "log", "window", "foxglove")
    )
    base = p.parent
    out: dict[str, Any] = {}
    s = top.table("session", ("scenario", "condition", "platform", "seed", "max_duration", "axes"))
    if "axes" in s:
        from mpteleop.app.session import AXES

        axes = s.names("axes")
        if axes not in AXES:
            raise s.error("axes", f"expected {' or '.join(map(list.__repr__, map(list, AXES)))}")
        out["axes"] = axes
    for key in ("scenario", "condition", "platform"):
        if key in s:
            out[key] = s.text(key)
    if "seed" in s:
        out["seed"] = s.integer("seed")
    if "max_duration" in s:
        out["max_duration"] = s.number("max_duration")
    try:  # the names against the registries, as a session checks them
        SessionConfig(**{k: out[k] for k in ("scenario", "platform", "condition") if k in out})
    except ValueError as exc:
        if "scenario" in out or "condition" in out:
            raise SettingsFileError(f"{s.where}: {exc}") from None
    d = top.table("device", ("kind", "mapping"))
    if "kind" in d:
        kind = d.text("kind")
        if kind not in DEVICES:
            raise d.error("kind", f"{kind!r}; valid: {', '.join(DEVICES)}")
        out["device"] = kind
    if "mapping" in d:
        m = d.data["mapping"]
        if isinstance(m, dict):
            from mpteleop.devices import JoyMapping, MappingError

            try:  # checked now, built when the device opens
                JoyMapping.from_dict(m, source=f"{d.where}: mapping")
            except MappingError as exc:
                raise SettingsFileError(str(exc)) from None
            out["mapping_table"] = m
        else:
            out["mapping"] = str(base / d.text("mapping"))
    lg = top.table("log", ("folder", "file"))
    if "folder" in lg:
        out["log_folder"] = str(base / lg.text("folder"))
    if "file" in lg:
        out["log"] = str(base / lg.text("file"))
    w = top.table("window", ("size", "fps", "stay"))
    if "size" in w:
        size = w.data["size"]
        ok = (
            isinstance(size, list)
            and len(size) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in size)
        )
        if not ok or size[0] < 320 or size[1] < 200:
            raise w.error(
                "size", f"expected [width, height] px, at least [320, 200], got {size!r:.40}"
            )
        out["size"] = (size[0], size[1])
    if "fps" in w:
        out["fps"] = w.number("fps")
    if "stay" in w:
        out["stay"] = w.flag("stay")
    f = top.table("foxglove", ("enabled", "host", "port"))
    if "enabled" in f:
        out["foxglove"] = f.flag("enabled")
    if "host" in f:
        try:
            out["foxglove_host"] = check_host(f.text("host"))
        except ValueError as exc:
            raise f.error("host", str(exc)) from None
    if "port" in f:
        out["foxglove_port"] = f.integer("port", 0, 65535)
    return DriveConfig(**out)
