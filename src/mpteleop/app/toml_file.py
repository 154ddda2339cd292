"""Reading a TOML settings file into checked tables: one-line errors naming file and key."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mpteleop.validators import parse_structured

__all__ = ["SettingsFileError", "Table", "read_toml"]


class SettingsFileError(ValueError):
    """A settings file is missing, not TOML, or holds an unknown key or a bad value."""


def read_toml(path: str | os.PathLike, what: str) -> dict[str, Any]:
    """The top-level table of the TOML file ``path`` (``what``: e.g. "drive config").

    Raises
    ------
    SettingsFileError
        If the file is missing, unreadable or not valid TOML.
    """
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise SettingsFileError(f"{p}: no such {what} file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SettingsFileError(f"{p}: cannot read the {what}: {exc}") from None
    try:
        return parse_structured(text, "toml")
    except ValueError as exc:
        raise SettingsFileError(f"{p}: not valid TOML: {exc}") from None


class Table:
    """One table of a settings file, its keys checked; values taken with type checks.

    Parameters
    ----------
    data : mapping
    where : str
        Prefix of the messages, e.g. ``"drive.toml: [session]"``.
    keys : sequence of str
        The keys the table may hold.
    """

    def __init__(self, data: Any, where: str, keys) -> None:
        if not isinstance(data, Mapping):
            raise SettingsFileError(f"{where}: expected a table, got {data!r:.40}")
        unknown = [k for k in data if k not in keys]
        if unknown:
            raise SettingsFileError(
                f"{where}: unknown key(s) {', '.join(map(str, unknown))}; valid: {', '.join(keys)}"
            )
        self.data = data
        self.where = where

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def error(self, key: str, message: str) -> SettingsFileError:
        """An error about ``key``."""
        return SettingsFileError(f"{self.where}: {key}: {message}")

    def table(self, key: str, keys) -> Table:
        """The sub-table ``key`` (empty when absent)."""
        return Table(self.data.get(key, {}), f"{self.where}[{key}]", keys)

    def text(self, key: str) -> str:
        """A non-empty string."""
        v = self.data[key]
        if not isinstance(v, str) or not v:
            raise self.error(key, f"expected a non-empty string, got {v!r:.40}")
        return v

    def flag(self, key: str) -> bool:
        """A boolean (true or false)."""
        v = self.data[key]
        if not isinstance(v, bool):
            raise self.error(key, f"expected true or false, got {v!r:.40}")
        return v

    def integer(self, key: str, low: int = 0, high: int | None = None) -> int:
        """An integer in ``low..high`` (no upper bound for None)."""
        v = self.data[key]
        if (
            isinstance(v, bool)
            or not isinstance(v, int)
            or v < low
            or (high is not None and v > high)
        ):
            bounds = f">= {low}" if high is None else f"in {low}..{high}"
            raise self.error(key, f"expected an integer {bounds}, got {v!r:.40}")
        return v

    def number(self, key: str, *, positive: bool = True) -> float:
        """A finite number (> 0 if ``positive``)."""
        v = self.data[key]
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        if not ok or (positive and v <= 0):
            raise self.error(
                key, f"expected a {'positive ' if positive else ''}number, got {v!r:.40}"
            )
        return float(v)

    def names(self, key: str) -> tuple[str, ...]:
        """A non-empty list of non-empty strings (one string: a list of one)."""
        v = self.data[key]
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list) or not v or not all(isinstance(x, str) and x for x in v):
            raise self.error(key, f"expected a list of names, got {v!r:.40}")
        return tuple(v)
