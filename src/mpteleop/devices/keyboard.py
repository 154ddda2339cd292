"""The keyboard as a stick: held keys deflect action dimensions (a fallback without a gamepad).

The key map is data: key name (pygame's names, e.g. ``"left"``, ``"a"``) → (action
dimension, stick value). Held keys of one dimension add up, clamped to [−1, 1]; no key held
reads 0 (neutral stick). Key state is tracked from key events (the window feeds them), so
it works with any video driver.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable, Mapping

import numpy as np

from mpteleop.devices._sdl import DeviceError, require_pygame
from mpteleop.devices.gamepad import DeviceStatus

__all__ = ["DEFAULT_KEYMAP", "KeyboardOperator"]

#: Default key map: arrows steer (ω) and climb (v_z); W/S drive (v_x); A/D gait heading (ψ).
DEFAULT_KEYMAP: dict[str, tuple[str, float]] = {
    "left": ("omega", 0.5),
    "right": ("omega", -0.5),
    "up": ("v_z", 0.5),
    "down": ("v_z", -0.5),
    "w": ("v_x", 0.5),
    "s": ("v_x", -0.5),
    "a": ("psi", 0.5),
    "d": ("psi", -0.5),
}


class KeyboardOperator:
    """Stick readings from held keys.

    Parameters
    ----------
    actions : tuple of str
        Action dimension names in library order.
    keymap : mapping of str to (str, float), optional
        Key name → (action dimension, stick value); default :data:`DEFAULT_KEYMAP`.
        Entries for dimensions not in ``actions`` are ignored.

    Raises
    ------
    DeviceError
        If a key name is unknown to pygame, a value is outside [−1, 1], or no key drives
        one of ``actions``.
    """

    kind = "keyboard"

    def __init__(
        self, actions: tuple[str, ...], keymap: Mapping[str, tuple[str, float]] | None = None
    ) -> None:
        self._pg = pg = require_pygame()
        self.actions = tuple(actions)
        keymap = DEFAULT_KEYMAP if keymap is None else keymap
        self._keys: dict[int, tuple[int, float]] = {}
        for name, (action, value) in keymap.items():
            try:
                code = pg.key.key_code(name)
            except ValueError:
                raise DeviceError(f"keymap: unknown key name {name!r}") from None
            if not -1.0 <= float(value) <= 1.0:
                raise DeviceError(f"keymap: key {name!r} value {value} outside [-1, 1]")
            if action in self.actions:
                self._keys[code] = (self.actions.index(action), float(value))
        driven = {i for i, _ in self._keys.values()}
        missing = [a for i, a in enumerate(self.actions) if i not in driven]
        if missing:
            raise DeviceError(f"keymap: no key drives {', '.join(missing)}")
        self._held: set[int] = set()
        self._lock = threading.Lock()
        self._owner = threading.get_ident()

    def reset(self, *, seed: int | None = None) -> None:
        """Release all keys (nothing to seed)."""
        with self._lock:
            self._held.clear()

    def act(self, t: float, state=None) -> np.ndarray:
        """Stick reading (q,) from the keys held now."""
        if threading.get_ident() == self._owner and self._pg.display.get_init():
            self.poll()
        out = np.zeros(len(self.actions))
        with self._lock:
            for code in self._held:
                i, v = self._keys[code]
                out[i] += v
        return out.clip(-1.0, 1.0)

    def poll(self) -> None:
        """Handle pending key events (the owner thread only)."""
        self.handle_events(self._pg.event.get((self._pg.KEYDOWN, self._pg.KEYUP)))

    def handle_events(self, events: Iterable) -> None:
        """Update held keys from pygame events (others are ignored)."""
        pg = self._pg
        with self._lock:
            for ev in events:
                if ev.type == pg.KEYDOWN and ev.key in self._keys:
                    self._held.add(ev.key)
                elif ev.type == pg.KEYUP:
                    self._held.discard(ev.key)

    @property
    def status(self) -> DeviceStatus:
        """Always connected."""
        return DeviceStatus(self.kind, True, "keyboard", "keyboard: arrow keys steer")

    @property
    def raw(self) -> tuple[np.ndarray, np.ndarray]:
        """The reading as 'axes' and no buttons (for the raw-input log)."""
        return self.act(0.0), np.zeros(0, dtype=np.int32)

    def close(self) -> None:
        """Release all keys; safe to call twice."""
        self.reset()
