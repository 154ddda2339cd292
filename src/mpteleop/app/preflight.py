"""Checks a live command makes before a session starts, so that it fails at once, in one line.

A path the session would write at its end (the log, a screenshot, a questionnaire) is
checked for writing first: its folder is created and a scratch file made and removed there.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["PreflightError", "check_writable"]


class PreflightError(OSError):
    """A file the session needs cannot be written; the message names it and why."""


def check_writable(path: str | os.PathLike, what: str) -> Path:
    """``path`` as a Path, after checking that a file can be written there.

    Parameters
    ----------
    path : path-like
        The file to be written (it may exist; it is not touched).
    what : str
        What the file is, for the message (e.g. ``"--screenshot"``).

    Raises
    ------
    PreflightError
        If ``path`` is a folder, its folder cannot be created, or nothing can be written there.
    """
    p = Path(path)
    if p.is_dir():
        raise PreflightError(f"{what} {p}: is a folder, not a file")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, scratch = tempfile.mkstemp(prefix=".mpteleop-check-", dir=p.parent)
        os.close(fd)
        os.unlink(scratch)
        if p.exists() and not os.access(p, os.W_OK):
            raise PermissionError(f"[Errno 13] Permission denied: '{p}'")
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise PreflightError(f"{what} {p}: cannot be written ({reason})") from None
    return p
