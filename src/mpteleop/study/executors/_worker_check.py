"""What a worker lacks: sent to remote workers by value, so it imports nothing of mpteleop."""

from __future__ import annotations

__all__ = ["missing_modules"]


def missing_modules(modules: list[str]) -> list[str]:
    """The names in ``modules`` that this interpreter cannot import (found, not imported)."""
    import importlib.util

    missing = []
    for name in modules:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(name)
    return missing
