"""Input validation shared by the whole package: command-line argument types and value checks.

Two families, one rule: a bad value is refused with a message that names the argument
and shows what was given.

* **Argument types** (``positive_int``, ``nonnegative_int``, ``int_range``, ``seed``,
  ``finite_float``, ``nonnegative_float``, ``positive_float``, ``finite_floats``,
  ``names``) are ``type=`` callables for :mod:`argparse`: they raise
  :class:`argparse.ArgumentTypeError`, which ``argparse`` turns into a usage error (exit
  status 2) naming the option. Every number they accept is finite.
* **Value checks** (``real_scalar``, ``real_array``, ``figure_path``, ``read_npz``) are
  for library entry points: they raise :class:`ValueError` (``figure_path`` the subclass
  :class:`UsageError`, which the command line reports as a usage error). Only real
  numbers pass: ``bool``, complex numbers, strings and other objects are refused even
  where NumPy would silently convert them (NumPy turns ``"0.5"`` into ``0.5`` and drops
  the imaginary part of a complex array).
"""

from __future__ import annotations

import argparse
import math
import numbers
import os
from pathlib import Path

import numpy as np

__all__ = [
    "UsageError",
    "figure_path",
    "finite_float",
    "finite_floats",
    "int_range",
    "names",
    "parse_structured",
    "path_text",
    "nonnegative_float",
    "nonnegative_int",
    "positive_float",
    "positive_int",
    "read_npz",
    "real_array",
    "real_scalar",
    "seed",
]

#: dtype kinds accepted as real numbers: signed and unsigned integers, floats.
_REAL_KINDS = "iuf"


class UsageError(ValueError):
    """What was asked for is invalid (an option value, a name, an output path).

    The command line reports it with exit status 2, like ``argparse``'s own usage errors.
    """


# ---------------------------------------------------------------- argparse types
def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An integer ``>= 1`` (e.g. a count)."""
    value = _int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def seed(text: str) -> int:
    """A seed: an integer ``>= 0`` (NumPy's ``default_rng`` refuses negative seeds)."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def nonnegative_int(text: str) -> int:
    """An integer ``>= 0`` (e.g. an index)."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def int_range(low: int, high: int | None = None):
    """The argument type of an integer ``>= low`` (and ``<= high`` unless None)."""

    def parse(text: str) -> int:
        value = _int(text)
        if value < low or (high is not None and value > high):
            bounds = f">= {low}" if high is None else f"in [{low}, {high}]"
            raise argparse.ArgumentTypeError(f"must be {bounds}, got {value}")
        return value

    parse.__name__ = f"int_range({low}, {high})"
    return parse


def finite_float(text: str) -> float:
    """A finite number (``nan`` and ``inf`` are refused)."""
    return _float(text)


def finite_floats(text: str) -> list[float]:
    """Comma-separated finite numbers (an empty text: none)."""
    return [_float(word) for word in text.split(",") if word.strip()]


def nonnegative_float(text: str) -> float:
    """A finite number ``>= 0``."""
    value = _float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number ``> 0``."""
    value = _float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def names(text: str) -> list[str]:
    """A comma-separated list of names (blanks dropped); at least one name."""
    out = [t.strip() for t in text.split(",") if t.strip()]
    if not out:
        raise argparse.ArgumentTypeError(f"must name at least one item, got {text!r}")
    return out


# ---------------------------------------------------------------- value checks
def real_scalar(name: str, value, *, finite: bool = True) -> float:
    """``value`` as a float if it is one real number; ``ValueError`` otherwise.

    Parameters
    ----------
    name : str
        Used in the message.
    value : int, float, NumPy real scalar or 0-d real array
        ``bool``, complex, strings and other objects are refused.
    finite : bool, default=True
        Also refuse NaN and infinity.
    """
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a real number, got {value!r}")  # noqa: TRY004
    if (
        isinstance(value, numbers.Real)
        or isinstance(value, np.ndarray)
        and value.ndim == 0
        and value.dtype.kind in _REAL_KINDS
    ):
        try:
            f = float(value)
        except OverflowError:  # an integer beyond the float range (10**400, say)
            raise ValueError(f"{name} must be finite, got an integer beyond ±1.8e308") from None
    else:
        raise ValueError(f"{name} must be a real number, got {value!r}")
    if finite and not math.isfinite(f):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return f


def real_array(name: str, value) -> np.ndarray:
    """A new float64 array of ``value`` if every element is a real number.

    NaN and infinity pass (callers decide what they mean); ``bool``, complex, strings and
    objects are refused with ``ValueError``. The result never shares memory with
    ``value``.
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise ValueError(f"{name} must be an array of real numbers ({exc})") from None
    if arr.dtype.kind not in _REAL_KINDS:
        raise ValueError(f"{name} must hold real numbers, got dtype {arr.dtype} ({value!r:.60})")
    return np.array(arr, dtype=np.float64)


def figure_path(out: str | os.PathLike, name: str) -> Path:
    """Where a figure asked for as ``out`` is written.

    Parameters
    ----------
    out : path
        An existing folder, or a path ending with a separator (a folder, created): the
        figure goes to ``out/<name>.png``. Otherwise a file name ending in ``.png``.
    name : str
        File stem used inside a folder.

    Raises
    ------
    UsageError
        For any other path (another suffix, or no suffix and no such folder), so a figure
        is never written somewhere other than where it is reported.
    """
    text = os.fspath(out)
    path = Path(text)
    if path.is_dir() or text.endswith((os.sep, "/")):
        return path / f"{name}.png"
    if path.suffix.lower() != ".png":
        raise UsageError(
            f"figure output {text!r}: expected a .png file name or a folder (an existing "
            "folder, or a path ending with '/')"
        )
    return path


_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")  # a member, or an empty archive


def read_npz(path: str | os.PathLike, what: str) -> dict[str, np.ndarray]:
    """All arrays of the NumPy ``.npz`` archive at ``path`` (no pickled objects).

    Parameters
    ----------
    path : path
    what : str
        What the file should be, for the message (e.g. ``"run file"``).

    Raises
    ------
    ValueError
        If the bytes are not a readable ``.npz`` archive (another format, truncated or
        damaged, a single ``.npy`` array, object arrays); the message names the file.
    OSError
        If the file cannot be opened (missing, a folder, no permission).
    """
    with open(path, "rb") as fh:  # OSError propagates
        head = fh.read(4)
        if head not in _ZIP_MAGIC:
            kind = "a single .npy array" if head.startswith(b"\x93NUM") else "not a zip archive"
            raise ValueError(f"{os.fspath(path)}: not a readable {what} ({kind}; expected .npz)")
        fh.seek(0)
        try:
            with np.load(fh, allow_pickle=False) as z:
                return {k: z[k] for k in z.files}
        except Exception as exc:  # noqa: BLE001 - any failure to parse untrusted bytes
            raise ValueError(
                f"{os.fspath(path)}: not a readable {what} ({type(exc).__name__}: {exc})"
            ) from None


def path_text(name: str, value) -> str:
    """``value`` as a path string: non-empty, no NUL character (ValueError names ``name``)."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str) or not value:
        raise ValueError(f"{name} must be a non-empty path, got {value!r}")
    if "\x00" in value:
        raise ValueError(f"{name} must not contain a NUL character, got {value!r}")
    return value


def parse_structured(text: str, kind: str):
    """Parse configuration ``text`` as ``kind`` (``"json"``, ``"toml"`` or ``"yaml"``).

    YAML is read with PyYAML's safe loader (PyYAML comes with the ``ros2`` extra).

    Raises
    ------
    ValueError
        If it is not valid ``kind``, or nested too deeply to parse (the parsers recurse; a
        file nested thousands of levels deep is refused, not a crash).
    """
    import json
    import tomllib

    if kind not in ("json", "toml", "yaml"):
        raise ValueError(f"kind must be 'json', 'toml' or 'yaml', got {kind!r}")
    try:
        if kind == "yaml":
            return _parse_yaml(text)
        return json.loads(text) if kind == "json" else tomllib.loads(text)
    except RecursionError:
        raise ValueError("nested too deeply") from None


def _parse_yaml(text: str):
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ValueError(f"{problem}{where}") from None
