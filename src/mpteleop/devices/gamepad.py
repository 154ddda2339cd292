"""A gamepad behind the operator interface, through SDL (pygame-ce joystick), with hot-plug.

:class:`GamepadOperator` implements :class:`mpteleop.operators.Operator`: ``act(t, state)``
returns the mapped stick reading, or ``None`` when there is no reading:

* **no device** (none plugged in, or it was unplugged): ``None``; the teleoperation loop
  holds the current primitive and, after its stale timeout (0.5 s by default), commands
  the stop primitive. :attr:`status` says ``no device`` so the window can show it.
* **enable button released** (when the mapping has one): ``None`` likewise.
* plugging a device (back) in resumes: the first matching joystick is opened and checked
  against the mapping (a missing axis is a :class:`MappingError` in :attr:`status`; the
  device is then not used).

Threads
-------
SDL events are pumped on the thread that created the operator (the window's thread).
``act`` called on that thread pumps the joystick events first; called from another thread
(the control loop's), it returns the reading of the latest pump. The window feeds its
events to :meth:`handle_events` every frame.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from mpteleop.devices._sdl import init_joystick
from mpteleop.devices.mapping import JoyMapping, MappingError, default_mapping

__all__ = ["DeviceStatus", "GamepadOperator"]


@dataclass(frozen=True)
class DeviceStatus:
    """What an input device reports about itself.

    Attributes
    ----------
    kind : str
        ``"gamepad"`` or ``"keyboard"``.
    connected : bool
        Whether a device gives readings now.
    name : str
        Device name ("" without one).
    message : str
        One line for the screen, e.g. ``"no device: plug a gamepad in"``.
    """

    kind: str
    connected: bool
    name: str
    message: str


class GamepadOperator:
    """Stick readings from an SDL joystick through a :class:`JoyMapping`.

    Parameters
    ----------
    actions : tuple of str
        Action dimension names in library order (``library.space.names``).
    mapping : JoyMapping, optional
        Default: :func:`~mpteleop.devices.mapping.default_mapping`.
    device_index : int, default=0
        Which joystick to open when several are plugged in (by SDL device index).

    Raises
    ------
    MappingError
        If the mapping has no axis for one of ``actions``.
    """

    kind = "gamepad"

    def __init__(
        self,
        actions: tuple[str, ...],
        mapping: JoyMapping | None = None,
        device_index: int = 0,
    ) -> None:
        self.actions = tuple(actions)
        self.mapping = (mapping or default_mapping()).for_actions(self.actions)
        self.device_index = int(device_index)
        self._pg = init_joystick()
        self._owner = threading.get_ident()
        self._lock = threading.Lock()
        self._joy = None
        self._instance: int | None = None
        self._axes = np.zeros(0)
        self._buttons = np.zeros(0, dtype=bool)
        self._error = ""
        self._name = ""
        self.events = {"added": 0, "removed": 0, "axis": 0, "button": 0}
        self._open(self.device_index)
        self._snapshot()

    # -- the operator interface -------------------------------------------------------
    def reset(self, *, seed: int | None = None) -> None:
        """Nothing to seed (a person holds the stick); kept for the operator interface."""

    def act(self, t: float, state=None) -> np.ndarray | None:
        """Stick reading (q,) in [−1, 1], or None without a device or with enable released."""
        if threading.get_ident() == self._owner:
            self.poll()
        with self._lock:
            if self._joy is None or self._axes.size == 0:  # none, or not read yet
                return None
            return self.mapping.reading(self._axes, self._buttons)

    # -- events ---------------------------------------------------------------------------
    @property
    def _joy_types(self) -> tuple[int, ...]:
        pg = self._pg
        return (
            pg.JOYDEVICEADDED,
            pg.JOYDEVICEREMOVED,
            pg.JOYAXISMOTION,
            pg.JOYBUTTONDOWN,
            pg.JOYBUTTONUP,
            pg.JOYHATMOTION,
            pg.JOYBALLMOTION,
        )

    def poll(self) -> None:
        """Pump SDL and handle the pending joystick events (the owner thread only)."""
        self.handle_events(self._pg.event.get(self._joy_types))

    def handle_events(self, events: Iterable) -> None:
        """Update from pygame events (others than joystick events are ignored)."""
        pg = self._pg
        changed = False
        for ev in events:
            if ev.type == pg.JOYDEVICEADDED:
                self.events["added"] += 1
                if self._joy is None:
                    self._open(ev.device_index)
                changed = True
            elif ev.type == pg.JOYDEVICEREMOVED:
                if ev.instance_id == self._instance:
                    self.events["removed"] += 1
                    self._close_device()
                    self._error = ""
                    self._open_any()
                changed = True
            elif ev.type == pg.JOYAXISMOTION:
                self.events["axis"] += 1
                changed = True
            elif ev.type in (pg.JOYBUTTONDOWN, pg.JOYBUTTONUP):
                self.events["button"] += 1
                changed = True
        if changed or self._joy is not None:
            self._snapshot()

    # -- devices --------------------------------------------------------------------------
    def _open_any(self) -> None:
        for index in range(self._pg.joystick.get_count()):
            if self._open(index):
                return

    def _open(self, index: int) -> bool:
        pg = self._pg
        if not 0 <= index < pg.joystick.get_count():
            return False
        joy = pg.joystick.Joystick(index)
        try:
            self.mapping.check_device(joy.get_name(), joy.get_numaxes(), joy.get_numbuttons())
        except MappingError as exc:
            self._error = str(exc)
            return False
        self._name = joy.get_name()  # read here: other threads never call into SDL
        self._joy, self._instance, self._error = joy, joy.get_instance_id(), ""
        return True

    def _close_device(self) -> None:
        with self._lock:
            self._joy, self._instance = None, None
            self._axes = np.zeros(0)
            self._buttons = np.zeros(0, dtype=bool)

    def _snapshot(self) -> None:
        joy = self._joy
        if joy is None:
            return
        axes = np.array([joy.get_axis(i) for i in range(joy.get_numaxes())], dtype=float)
        buttons = np.array([joy.get_button(i) for i in range(joy.get_numbuttons())], dtype=bool)
        with self._lock:
            self._axes, self._buttons = axes, buttons

    @property
    def mapping_error(self) -> str:
        """Why the last device plugged in was not used ("" if none was refused)."""
        return self._error

    @property
    def connected(self) -> bool:
        """Whether a joystick is open."""
        return self._joy is not None

    @property
    def status(self) -> DeviceStatus:
        """Device state for the screen."""
        joy = self._joy
        if joy is None:
            message = self._error or "no device: plug a gamepad in (the vehicle stops)"
            return DeviceStatus(self.kind, False, "", message)
        name = self._name
        eb = self.mapping.enable_button
        with self._lock:
            buttons = self._buttons
        held = eb is None or (eb < buttons.size and bool(buttons[eb]))
        message = f"{name}" if held else f"{name}: hold button {eb} to drive (the vehicle stops)"
        return DeviceStatus(self.kind, held, name, message)

    @property
    def raw(self) -> tuple[np.ndarray, np.ndarray]:
        """Latest raw axes (A,) in [−1, 1] and buttons (B,) 0/1 (empty without a device)."""
        with self._lock:
            return self._axes.copy(), self._buttons.astype(np.int32)

    def close(self) -> None:
        """Release the joystick; safe to call twice."""
        self._close_device()
