"""Simulated-operator presets and their sources.

Three practised operators (A careful, B average, C aggressive) and three novices (N1
pulsive, N2 over-correcting, N3 misperceiving).

Every value lies in the range reported for human operators; the presets differ the way
people differ (reaction speed, how often they re-plan, how much error they accept, how
noisy their movements are). They were chosen for plausibility only — measured on an ideal
unicycle (``docs/operators.md``) — and never against any assistance condition.

=================== ====== ====== ====== ==============================================
parameter            A      B      C     source / range
=================== ====== ====== ====== ==============================================
delay [s]           0.24   0.20   0.16   visual-motor delay 0.14–0.25 s; crossover-model
                                         fits ≈ 0.2–0.25 s (McRuer & Jex 1967)
refractory [s]      0.50   0.38   0.27   intermittent control, 0.25–0.55 s
                                         (Gawthrop, Loram, Lakie & Gollee 2011)
omega_n [rad/s]     10.0   11.0   12.0   neuromuscular mode ≈ 10–12 rad/s
zeta [-]            0.30   0.25   0.20   neuromuscular damping 0.2–0.3 (McRuer et al.)
threshold [stick]   0.03   0.04   0.06   satisficing ("good enough", Simon 1956);
                                         below the 0.05–0.1 joystick deadband
lookahead [m]       1.00   0.80   0.60   1.2–2 s preview at 0.5 m/s (pure pursuit)
motor_noise [-]     0.06   0.10   0.16   signal-dependent noise (Harris & Wolpert 1998)
motor_noise_floor   0.003  0.005  0.008  [stick units]
tremor [stick]      0.001  0.0015 0.0025 physiological tremor, small at the thumb
deadband [stick]    0.05   0.05   0.05   device dead zone 0.05–0.1 (same gamepad)
resolution [stick]  1/127  1/127  1/127  8-bit axis (same gamepad)
=================== ====== ====== ====== ==============================================

The novices start from B and change only what defines them (see ``docs/operators.md`` for
the sources and the plausibility figures):

* **N1 pulsive**: bang-and-release on the spring-centred thumbstick — each correction is a
  pulse held ``pulse_hold`` = 0.25 s, then the stick is let go; coarser threshold (0.08),
  noisier movements (motor_noise 0.2), slower reactions (delay 0.25 s).
* **N2 over-correcting**: gain 1.3 on the pursuit command with a shorter lookahead (0.5 m)
  and delay 0.25 s: less lead, higher gain, smaller phase margin.
* **N3 misperceiving**: position error 0.15 m and heading error 0.08 rad (≈ 4.6°) in what
  it perceives, correlated over 1.5 s, delay 0.25 s.

Steering entropy (Nakayama et al. 1999, SAE 1999-01-0892) grows with the size and
irregularity of corrections; C's larger threshold, faster re-planning and noisier movements
are what makes an "aggressive/noisy" operator in that sense, A the opposite.
"""

from __future__ import annotations

import dataclasses

from mpteleop.operators.base import PathLike
from mpteleop.operators.simulated import OperatorParams, SimulatedOperator

#: Preset parameters by operator name.
OPERATORS: dict[str, OperatorParams] = {
    "A": OperatorParams(
        delay=0.24,
        refractory=0.50,
        omega_n=10.0,
        zeta=0.30,
        threshold=0.03,
        lookahead=1.0,
        motor_noise=0.06,
        motor_noise_floor=0.003,
        tremor=0.001,
    ),
    "B": OperatorParams(
        delay=0.20,
        refractory=0.38,
        omega_n=11.0,
        zeta=0.25,
        threshold=0.04,
        lookahead=0.8,
        motor_noise=0.10,
        motor_noise_floor=0.005,
        tremor=0.0015,
    ),
    "C": OperatorParams(
        delay=0.16,
        refractory=0.27,
        omega_n=12.0,
        zeta=0.20,
        threshold=0.06,
        lookahead=0.6,
        motor_noise=0.16,
        motor_noise_floor=0.008,
        tremor=0.0025,
    ),
}
_B = OPERATORS["B"]
OPERATORS["N1"] = dataclasses.replace(
    _B, delay=0.25, pulse_hold=0.25, threshold=0.08, motor_noise=0.2, motor_noise_floor=0.01
)
OPERATORS["N2"] = dataclasses.replace(_B, delay=0.25, gain=1.3, lookahead=0.5, refractory=0.3)
OPERATORS["N3"] = dataclasses.replace(
    _B, delay=0.25, position_noise=0.15, heading_noise=0.08, perception_tau=1.5
)

#: One-line descriptions for reports.
DESCRIPTIONS = {
    "A": "careful/slow: long delay and refractory period, small tolerance, low noise",
    "B": "average: mid-range values throughout",
    "C": "aggressive/noisy: fast, frequent, coarse and noisy corrections",
    "N1": "novice, pulsive: bang-and-release pulses on the spring-centred stick",
    "N2": "novice, over-correcting: gain 1.3, short lookahead (small phase margin)",
    "N3": "novice, misperceiving: correlated position and heading errors (third-person view)",
}


def get_operator(
    name: str, path: PathLike, *, start_s: float | None = None, **overrides
) -> SimulatedOperator:
    """The preset operator ``name`` following ``path``.

    Parameters
    ----------
    name : {"A", "B", "C"}
        Preset name.
    path : PathLike
        Path the operator follows (track or own plan).
    start_s : float, optional
        Arc length of the start on ``path`` [m] (see :class:`SimulatedOperator`).
    **overrides
        Replace fields of the preset :class:`OperatorParams` (e.g. ``speed=0.5``).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid ones) or an invalid override value.
    TypeError
        For an unknown override keyword.
    """
    try:
        params = OPERATORS[name]
    except (KeyError, TypeError):
        valid = ", ".join(sorted(OPERATORS))
        raise ValueError(f"unknown operator {name!r}; valid names: {valid}") from None
    if overrides:
        valid = {f.name for f in dataclasses.fields(OperatorParams)}
        unknown = sorted(set(overrides) - valid)
        if unknown:
            listed = ", ".join(sorted(valid))
            raise TypeError(f"unknown OperatorParams field(s) {unknown}; valid: {listed}")
        params = dataclasses.replace(params, **overrides)
    return SimulatedOperator(path, params, start_s=start_s)
