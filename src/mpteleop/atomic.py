"""Atomic file writes: a temporary file in the target's folder, renamed over the target.

A reader never sees a half-written file, and a write that fails (a full disk, a folder
where the file should be, an interrupt) leaves neither the temporary file nor a changed
target behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_write"]


@contextmanager
def atomic_write(
    path: str | os.PathLike, mode: str = "w", *, newline: str | None = None
) -> Iterator[IO[Any]]:
    """Open a temporary file to write ``path``; rename it over ``path`` on success.

    Parameters
    ----------
    path : path-like
        The file to write (its folder must exist).
    mode : {"w", "wb"}, default="w"
        Text (UTF-8) or binary.
    newline : str, optional
        As for :func:`open` (text mode; ``""`` for the csv module).

    Raises
    ------
    OSError
        If the temporary file cannot be created or the rename fails (e.g. ``path`` is a
        folder); the temporary file is removed first.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        if mode == "w":
            f: IO[Any] = os.fdopen(fd, "w", encoding="utf-8", newline=newline)
        else:
            f = os.fdopen(fd, "wb")
        with f:
            yield f
        os.replace(tmp, target)
    except BaseException:
        with suppress(OSError):
            os.unlink(tmp)
        raise
