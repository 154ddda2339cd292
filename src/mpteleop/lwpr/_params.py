"""The checks of the estimator's parameters that do not depend on the data's dimensions.

:class:`~mpteleop.lwpr.LWPR` runs :func:`check_param` whenever a parameter is assigned (at
construction, in ``set_params``, by attribute), so a wrong type or a value out of range is
refused at once, naming the parameter. The checks that need the input dimension d or the
number of outputs (the length of a vector ``init_D``, a positive definite matrix) run at
the first fit, as before. The file format (:mod:`.io`) runs the same checks on the
parameters of a file, and before it writes one.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from . import _kernels as K
from ._state import DEFAULTS

KERNELS = {"gaussian": K.KERNEL_GAUSSIAN, "bisquare": K.KERNEL_BISQUARE}
PRUNE = {"wider": K.PRUNE_WIDER, "narrower": K.PRUNE_NARROWER}
#: Smallest forgetting factor (init_lambda, final_lambda): the smallest normal float64, so
#: that τ·λ + (1 − τ)·λ_final, the forgetting factor of every field, cannot round to 0.
MIN_LAMBDA = float(np.finfo(np.float64).tiny)

#: Declared constraints of the scalar parameters: ("real", low, high, low_open, high_open)
#: with None for no bound, or ("bool",).  The array-valued and string parameters (init_D,
#: init_alpha, norm_in, norm_out, kernel, prune, max_rfs) have their own checks below.
CONSTRAINTS: dict[str, tuple] = {
    "w_gen": ("real", 0.0, 1.0, True, True),
    "w_prune": ("real", 0.0, None, True, False),
    "penalty": ("real", 0.0, None, False, False),
    "meta_rate": ("real", 0.0, None, True, False),
    "init_lambda": ("real", MIN_LAMBDA, 1.0, False, False),
    "tau_lambda": ("real", 0.0, 1.0, False, False),
    "final_lambda": ("real", MIN_LAMBDA, 1.0, False, False),
    "init_S2": ("real", 0.0, None, True, False),
    "add_threshold": ("real", 0.0, None, True, False),
    "cutoff": ("real", 0.0, 1.0, False, True),
    "diag_only": ("bool",),
    "update_D": ("bool",),
    "meta": ("bool",),
}


def is_bool(v) -> bool:
    """Whether ``v`` is a Python or NumPy bool."""
    return isinstance(v, (bool, np.bool_))


def real(name, v, lo=None, hi=None, lo_open=False, hi_open=False) -> float:
    """``v`` as a float if it is a finite real number within the bounds, else ValueError."""
    if is_bool(v) or not isinstance(v, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {v!r}")
    try:
        f = float(v)
    except OverflowError:  # an integer beyond the float range (10**400 in a file)
        raise ValueError(f"{name} must be finite, got an integer beyond ±1.8e308") from None
    if not math.isfinite(f):
        raise ValueError(f"{name} must be finite, got {v!r}")
    if lo is not None and (f < lo or (lo_open and f == lo)):
        raise ValueError(f"{name} must be {'>' if lo_open else '>='} {lo}, got {v!r}")
    if hi is not None and (f > hi or (hi_open and f == hi)):
        raise ValueError(f"{name} must be {'<' if hi_open else '<='} {hi}, got {v!r}")
    return f


def real_array(name: str, v, what: str) -> np.ndarray:
    """Return ``v`` as a float array if it holds real numbers only.

    Strings, bools, complex numbers and objects are refused (``np.asarray(v, dtype=float)``
    would convert or truncate them).
    """
    try:
        raw = np.asarray(v)
    except (TypeError, ValueError):
        raw = None
    if raw is None or raw.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be {what}, got {v!r}")
    return raw.astype(np.float64, copy=False)


#: Array parameters: (forms allowed as ndim, what a value is, whether entries must be > 0).
_ARRAYS = {
    "init_D": ((0, 1, 2), "a number > 0, a vector or a square matrix of numbers", False),
    "init_alpha": ((0, 2), "a number > 0 or a square matrix of numbers > 0", True),
    "norm_in": ((0, 1), "a number > 0 or a vector of numbers > 0", True),
    "norm_out": ((0, 1), "a number > 0 or a vector of numbers > 0", True),
}


def _array_param(name: str, v) -> None:
    forms, what, positive = _ARRAYS[name]
    if type(v) is float or type(v) is int:  # the common case, without NumPy (clone is cheap)
        real(name, v, 0.0, lo_open=True)
        return
    if is_bool(v):
        raise ValueError(f"{name} must be {what}, got {v!r}")
    a = real_array(name, v, what)
    if a.ndim not in forms or (a.ndim == 2 and a.shape[0] != a.shape[1]) or a.size == 0:
        raise ValueError(f"{name} must be {what}, got an array of shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {v!r}")
    # (a vector init_D is a diagonal: positive for a positive definite metric)
    if (positive or a.ndim < 2) and not np.all(a > 0):
        raise ValueError(f"{name} must be > 0, got {v!r}")


def check_param(name: str, value: Any) -> Any:
    """Check one parameter as far as it does not depend on d; ValueError naming it.

    Returns the value (a float for the real-valued scalars).
    """
    if name not in DEFAULTS:
        raise ValueError(f"unknown parameter {name!r} for LWPR; valid: {tuple(DEFAULTS)}")
    rule = CONSTRAINTS.get(name)
    if rule is not None:
        if rule[0] == "real":
            _, lo, hi, lo_open, hi_open = rule
            return real(name, value, lo, hi, lo_open=lo_open, hi_open=hi_open)
        if not is_bool(value):
            raise ValueError(f"{name} must be a bool, got {value!r}")
        return value
    if name in _ARRAYS:
        _array_param(name, value)
    elif name == "kernel":
        if not isinstance(value, str) or value.lower() not in KERNELS:
            raise ValueError(f"kernel must be one of {sorted(KERNELS)}, got {value!r}")
    elif name == "prune":
        if not isinstance(value, str) or value not in PRUNE:
            raise ValueError(f"prune must be one of {sorted(PRUNE)}, got {value!r}")
    elif value is not None and (
        is_bool(value) or not isinstance(value, numbers.Integral) or not 1 <= value < 2**63
    ):  # max_rfs (an int64 in the compiled code)
        raise ValueError(f"max_rfs must be None or an int in [1, 2**63), got {value!r:.40}")
    return value
