"""The septic smoothstep used to blend commands at primitive switches.

``S(s) = 35 s⁴ − 84 s⁵ + 70 s⁶ − 20 s⁷`` on ``[0, 1]``, 0 before, 1 after. Its first three
derivatives vanish at both ends, so ``S`` is C³ on the real line, and ``S' ≥ 0``: a command
blended with it never overshoots (see :mod:`mpteleop.primitives.profile`).
"""

from __future__ import annotations

import numpy as np

#: Integral of S over [0, 1].
INTEGRAL_ONE = 0.5


def smoothstep(s: np.ndarray, order: int = 0) -> np.ndarray:
    """``d^order S / ds^order`` at ``s`` (any shape), for ``order`` in 0..4.

    Outside [0, 1] the function is constant (0 or 1) and every derivative is 0. The
    fourth derivative is discontinuous at 0 and 1 (it is returned one-sided inside).
    """
    s = np.asarray(s, dtype=float)
    u = np.clip(s, 0.0, 1.0)
    inside = (s > 0.0) & (s < 1.0)
    if order == 0:
        return u**4 * (35.0 + u * (-84.0 + u * (70.0 - 20.0 * u)))
    if order == 1:
        val = 140.0 * u**3 * (1.0 - u) ** 3
    elif order == 2:
        val = u**2 * (420.0 + u * (-1680.0 + u * (2100.0 - 840.0 * u)))
    elif order == 3:
        val = u * (840.0 + u * (-5040.0 + u * (8400.0 - 4200.0 * u)))
    elif order == 4:
        val = 840.0 + u * (-10080.0 + u * (25200.0 - 16800.0 * u))
    else:
        raise ValueError(f"order must be in 0..4, got {order}")
    return np.where(inside, val, 0.0)


def smoothstep_integral(s: np.ndarray) -> np.ndarray:
    """``∫_0^s S(x) dx`` (0 for s ≤ 0, ``0.5 + (s − 1)`` for s ≥ 1)."""
    s = np.asarray(s, dtype=float)
    u = np.clip(s, 0.0, 1.0)
    inner = u**5 * (7.0 + u * (-14.0 + u * (10.0 - 2.5 * u)))
    return np.where(s >= 1.0, INTEGRAL_ONE + (s - 1.0), inner)
