"""What the estimator and its file format share: the parameters and the field storage.

:mod:`.model` (the estimator) and :mod:`.io` (the ``.npz`` format) both import this module;
neither imports the other's internals.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _kernels as K

# Parameter names in constructor order, with defaults (the reference library's, plus the
# documented extras).
DEFAULTS: dict[str, Any] = {
    "init_D": 25.0,
    "init_alpha": 50.0,
    "w_gen": 0.1,
    "w_prune": 1.0,
    "penalty": 1e-6,
    "diag_only": True,
    "update_D": True,
    "meta": False,
    "meta_rate": 250.0,
    "init_lambda": 0.999,
    "tau_lambda": 0.9999,
    "final_lambda": 0.99999,
    "init_S2": 1e-10,
    "add_threshold": 0.5,
    "kernel": "gaussian",
    "norm_in": 1.0,
    "norm_out": 1.0,
    "cutoff": 0.001,
    "max_rfs": None,
    "prune": "wider",
}
PARAM_NAMES = tuple(DEFAULTS)
#: Receptive-field slots a new sub-model allocates (it grows on demand).
INITIAL_CAPACITY = 16


class SubModel:
    """Receptive fields of one output dimension (arrays described in ``_kernels``)."""

    __slots__ = ("ints", "mats", "nreg", "proj", "pvec", "scal", "xvec")

    def __init__(self, d: int, capacity: int = INITIAL_CAPACITY):
        self.mats = np.zeros((capacity, K.N_MATS, d, d))
        self.proj = np.zeros((capacity, K.N_PROJ, d, d))
        self.pvec = np.zeros((capacity, K.N_PVEC, d))
        self.xvec = np.zeros((capacity, K.N_XVEC, d))
        self.scal = np.zeros((capacity, K.N_SCAL))
        self.nreg = np.zeros(capacity, dtype=np.int64)
        self.ints = np.zeros(K.N_INTS, dtype=np.int64)  # [nrf, n_pruned, n_refused_by_max_rfs]

    ARRAYS = ("mats", "proj", "pvec", "xvec", "scal", "nreg")

    @property
    def nrf(self) -> int:
        """Number of receptive fields in use (the first ``nrf`` slots)."""
        return int(self.ints[K.INT_NRF])

    @nrf.setter
    def nrf(self, value: int) -> None:
        self.ints[K.INT_NRF] = value

    @property
    def counters(self) -> np.ndarray:
        """View ``[n_pruned, n_refused_by_max_rfs]``; assigning copies the values in."""
        return self.ints[K.INT_PRUNED :]

    @counters.setter
    def counters(self, value) -> None:
        self.ints[K.INT_PRUNED :] = value

    @property
    def capacity(self) -> int:
        return self.mats.shape[0]

    def grow(self, capacity: int) -> None:
        """Reallocate with ``capacity`` slots (the model must rebuild its handle)."""
        nrf = self.nrf
        for name in self.ARRAYS:
            old = getattr(self, name)
            new = np.zeros((capacity,) + old.shape[1:], dtype=old.dtype)
            new[:nrf] = old[:nrf]
            setattr(self, name, new)

    def args(self):
        return self.mats, self.proj, self.pvec, self.xvec, self.scal, self.nreg
