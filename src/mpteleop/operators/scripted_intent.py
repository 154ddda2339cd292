"""The simulated operator's hand and device, driven by a scripted intent.

:class:`ScriptedIntentOperator` keeps steps 3–7 of
:class:`~mpteleop.operators.SimulatedOperator` (intermittent satisficing decisions, motor
noise, neuromuscular lag, tremor, dead zone and resolution) and replaces its perception and
pure pursuit by a given function of time, the intent u*(t) in stick units. It ignores the
observed state, so its readings are the same whatever the assistance does (an open-loop
stream): this is how the probe shows what an assistance does to a stick signal that moves
the way the simulated operators' sticks move — in steps at decisions, with overshoot and
ringing — against a known intent.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from mpteleop.operators.simulated import OperatorParams, SimulatedOperator


class ScriptedIntentOperator(SimulatedOperator):
    """A simulated hand steering one stick axis towards a scripted intent.

    Parameters
    ----------
    intent : callable
        ``intent(t) -> float``: the wanted reading u* [stick units] at time t [s]; clipped
        to [−1, 1]. A non-finite value raises ``ValueError`` at the read that asks for it.
    params : OperatorParams, optional
        The hand and device parameters (default ``OperatorParams()``). ``delay``,
        ``lookahead``, ``speed``, ``search_window``, ``gain`` and the perception errors
        have no effect: there is no perception and no pursuit.

    Notes
    -----
    :meth:`last_intent` returns ``intent(t)`` at the last read (the quantity intent errors
    are measured against). The state passed to :meth:`act` must still be finite (it is
    checked and then ignored).

    Examples
    --------
    >>> from mpteleop.vehicles import VehicleState
    >>> op = ScriptedIntentOperator(lambda t: 0.5, OperatorParams(tremor=0.0, motor_noise=0.0,
    ...                                                         motor_noise_floor=0.0))
    >>> op.reset(seed=0)
    >>> state = VehicleState(0.0, np.zeros(3), np.zeros(3), 0.0, 0.0)
    >>> readings = [op.act(0.1 * k, state)[0] for k in range(40)]
    >>> bool(abs(readings[-1] - 0.5) < 0.01)
    True
    """

    def __init__(
        self, intent: Callable[[float], float], params: OperatorParams | None = None
    ) -> None:
        if not callable(intent):
            raise TypeError("intent must be a callable t -> stick units")
        self.intent = intent
        self.path = None
        self.start_s = None
        self._init_model(params)

    def __repr__(self) -> str:
        return f"ScriptedIntentOperator({self.intent!r}, {self.params!r})"

    def _pursuit(self, tau: float, s_est: float | None) -> tuple[float, float]:
        """The scripted intent at ``tau``, clipped to [−1, 1] (no perception, no path)."""
        u = float(self.intent(tau))
        if not math.isfinite(u):
            raise ValueError(f"intent({tau}) must be finite, got {u}")
        return min(max(u, -1.0), 1.0), 0.0

    def _advance_perception_error(self, t: float) -> None:
        """No perception: nothing to advance."""


def sine_intent(amplitude: float = 0.5, period: float = 6.0) -> Callable[[float], float]:
    """u*(t) = amplitude · sin(2π t / period) [stick units, s]."""
    if not (np.isfinite(amplitude) and np.isfinite(period) and period > 0):
        raise ValueError(f"need a finite amplitude and period > 0, got {amplitude}, {period}")
    return lambda t: amplitude * math.sin(2.0 * math.pi * t / period)


def step_intent(levels: tuple[float, ...], hold: float) -> Callable[[float], float]:
    """u*(t) = ``levels[⌊t / hold⌋ mod len(levels)]`` [stick units]; ``hold`` in s."""
    if not levels or not (np.isfinite(hold) and hold > 0):
        raise ValueError(f"need at least one level and hold > 0, got {levels}, {hold}")
    values = tuple(float(v) for v in levels)
    return lambda t: values[int(math.floor(t / hold)) % len(values)]


def corner_intent(amplitude: float = 0.6, period: float = 8.0) -> Callable[[float], float]:
    """A triangle wave between ±amplitude with the given period: steady turns, sharp corners."""
    if not (np.isfinite(amplitude) and np.isfinite(period) and period > 0):
        raise ValueError(f"need a finite amplitude and period > 0, got {amplitude}, {period}")

    def u(t: float) -> float:
        p = (t % period) / period
        return amplitude * (4.0 * p - 1.0 if p < 0.5 else 3.0 - 4.0 * p)

    return u
