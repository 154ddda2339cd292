"""A registry of named entries, each defined by one module (platforms, conditions).

An entry is a frozen dataclass with a ``name``, exported by its module as ``ENTRY_ATTR``
(``PLATFORM``, ``CONDITION``). A registry lists its modules by dotted path, in order, and
imports them on first use, so naming an entry never imports what other entries need.
Adding an entry is one new module plus one line in the registry's list (or one call of
:meth:`Registry.add_module` for a module outside the package).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Sequence
from typing import Generic, TypeVar

__all__ = ["Registry", "UnknownNameError"]

T = TypeVar("T")


class UnknownNameError(ValueError):
    """A name that is not in a registry (the message lists the valid names)."""


class Registry(Generic[T]):
    """Named entries in a fixed order, loaded from their modules on first use.

    Parameters
    ----------
    kind : str
        What an entry is ("platform", "condition"), for messages.
    attr : str
        The module attribute that holds the entry.
    modules : sequence of str
        Dotted module paths, in the registry's order.
    """

    def __init__(self, kind: str, attr: str, modules: Sequence[str]) -> None:
        self.kind = kind
        self.attr = attr
        self._modules = list(modules)
        self._entries: dict[str, T] | None = None

    def _load(self) -> dict[str, T]:
        if self._entries is None:
            entries: dict[str, T] = {}
            for path in self._modules:
                self._put(entries, self._entry_of(path))
            self._entries = entries
        return self._entries

    def _entry_of(self, path: str) -> T:
        module = importlib.import_module(path)
        try:
            return getattr(module, self.attr)
        except AttributeError:
            raise TypeError(f"{self.kind} module {path!r} has no {self.attr}") from None

    def _put(self, entries: dict[str, T], entry: T) -> None:
        name = getattr(entry, "name", None)
        if not isinstance(name, str) or not name:
            raise TypeError(f"a {self.kind} entry needs a non-empty str name, got {entry!r}")
        if name in entries:
            raise ValueError(f"{self.kind} {name!r} is registered twice")
        entries[name] = entry

    def add_module(self, path: str) -> T:
        """Register the entry of module ``path`` after the others; returns it."""
        entry = self._entry_of(path)
        self._put(self._load(), entry)
        self._modules.append(path)
        return entry

    def remove(self, name: str) -> None:
        """Take ``name`` out of the registry (tests and plug-ins that replace an entry)."""
        self.get(name)
        del self._load()[name]

    def names(self) -> tuple[str, ...]:
        """The names in registry order."""
        return tuple(self._load())

    def get(self, name: str) -> T:
        """The entry called ``name``.

        Raises
        ------
        UnknownNameError
            If there is none (the message lists the valid names).
        """
        entries = self._load()
        if not isinstance(name, str) or name not in entries:
            raise UnknownNameError(f"unknown {self.kind} {name!r}; valid: {', '.join(entries)}")
        return entries[name]

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self._load()

    def __iter__(self) -> Iterator[T]:
        return iter(tuple(self._load().values()))

    def __len__(self) -> int:
        return len(self._load())
