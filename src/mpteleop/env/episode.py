"""Drivers of :class:`~mpteleop.env.TeleopEnv`: a recorder, scripted streams, one episode.

A driver is an operator (anything with ``reset(*, seed)`` and ``act(t, state)``), the env
and a recorder::

    recorder = run_episode(env, operator, seed=seed)
    arrays = recorder.arrays()
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mpteleop.env.core import TeleopEnv
from mpteleop.operators.base import Operator
from mpteleop.teleop import StepRecord, records_to_arrays
from mpteleop.vehicles.base import VehicleState


class EpisodeRecorder:
    """Keeps what each tick's ``info`` says, Saver-style (the env keeps nothing extra).

    Attributes
    ----------
    t : list of float
        Tick times, s.
    observed : list of VehicleState
        The state each reading was made on (the vehicle at the tick time).
    reference : list of ndarray (3,)
        Reference position at the tick time, m.
    records : list of StepRecord
        The loop's record of each tick.
    timing : list of dict
        ``policy_s``, ``vehicle_s``, ``overrun_s`` of each tick.
    """

    def __init__(self) -> None:
        self.t: list[float] = []
        self.observed: list[VehicleState] = []
        self.reference: list[np.ndarray] = []
        self.records: list[StepRecord] = []
        self.timing: list[dict[str, float]] = []
        self.final: dict[str, Any] = {}

    def add(self, info: dict[str, Any]) -> None:
        """Record one tick's ``info`` (from :meth:`TeleopEnv.step`)."""
        self.t.append(info["t"])
        self.observed.append(info["observed"])
        self.reference.append(info["reference"])
        self.records.append(info["record"])
        self.timing.append(info["timing"])
        self.final = info

    def __len__(self) -> int:
        return len(self.t)

    def arrays(self, q: int) -> dict[str, np.ndarray]:
        """Per-tick arrays of the recorded episode.

        ``t`` (T,), ``position`` (T, 3) and ``yaw`` (T,) observed, ``reference`` (T, 3), and
        the step records' arrays (:func:`~mpteleop.teleop.records_to_arrays`, ``q`` input
        dimensions).
        """
        out = records_to_arrays(self.records, q)
        out["t"] = np.array(self.t, dtype=float)
        out["position"] = np.array([s.position for s in self.observed], dtype=float).reshape(-1, 3)
        out["yaw"] = np.array([s.yaw for s in self.observed], dtype=float)
        out["reference"] = np.array(self.reference, dtype=float).reshape(-1, 3)
        return out


class IntentRecordingOperator:
    """An operator wrapper that records the operator's intent.

    ``last_intent()`` is recorded after every read (NaN when the operator has none or does
    not expose one): the diagnostic the intent error is measured against. The assistance
    never sees it (except the ``oracle`` ruler, through :attr:`current`).
    """

    def __init__(self, operator) -> None:
        self.operator = operator
        self.intents: list[np.ndarray] = []
        self._q = getattr(operator, "n_axes", 1)

    def reset(self, *, seed: int | None = None) -> None:
        """Reset the wrapped operator and forget the recorded intents."""
        self.operator.reset(seed=seed)
        self.intents = []

    def current(self) -> np.ndarray | None:
        """The wrapped operator's ``last_intent()`` (None if it has none)."""
        getter = getattr(self.operator, "last_intent", None)
        return None if getter is None else getter()

    def act(self, t: float, state):
        """The wrapped operator's reading; its intent is recorded after the read."""
        reading = self.operator.act(t, state)
        intent = self.current()
        self.intents.append(
            np.full(self._q, np.nan) if intent is None else np.asarray(intent, dtype=float)
        )
        return reading


class ScriptedOperator:
    """Replays a fixed stream of readings, one per tick (None past its end).

    Parameters
    ----------
    readings : array_like of shape (K, q) or (K,)
        Stick readings in tick order (NaN rows are passed on as they are).
    """

    def __init__(self, readings: np.ndarray) -> None:
        arr = np.asarray(readings, dtype=float)
        self.readings = arr.reshape(len(arr), -1)
        self._k = 0

    def __len__(self) -> int:
        return len(self.readings)

    def reset(self, *, seed: int | None = None) -> None:
        """Back to the first reading (the stream is fixed; ``seed`` is unused)."""
        self._k = 0

    def act(self, t: float, state: VehicleState) -> np.ndarray | None:
        """The next reading of the stream."""
        if self._k >= len(self.readings):
            return None
        u = self.readings[self._k].copy()
        self._k += 1
        return u


def run_episode(
    env: TeleopEnv,
    operator: Operator,
    *,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
    max_ticks: int | None = None,
    recorder: EpisodeRecorder | None = None,
) -> EpisodeRecorder:
    """Reset ``env`` and ``operator`` and run one episode.

    The operator is reset with ``env.seeds["operator"]``; the episode runs until it
    terminates, is truncated or ``max_ticks`` ticks have run.
    """
    if max_ticks is not None and max_ticks < 1:
        raise ValueError(f"max_ticks must be >= 1, got {max_ticks}")
    recorder = recorder if recorder is not None else EpisodeRecorder()
    env.reset(seed=seed, options=options)
    operator.reset(seed=env.seeds["operator"])
    while True:
        reading = operator.act(env.time, env.state)
        _, _, terminated, truncated, info = env.step(reading)
        recorder.add(info)
        if terminated or truncated or (max_ticks is not None and env.n_ticks >= max_ticks):
            return recorder
