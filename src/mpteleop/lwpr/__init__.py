"""Locally Weighted Projection Regression (LWPR) for Python.

A complete implementation of LWPR (Vijayakumar, D'Souza & Schaal, *Neural Computation*
17(12), 2005) following the semantics of the reference C library by Klanke &
Vijayakumar, with numba kernels over whole batches.  See ``docs/lwpr.md``.

>>> from mpteleop.lwpr import LWPR
>>> model = LWPR(init_D=50.0, init_alpha=250.0)
"""

from .io import save
from .model import LWPR, NotFittedError, load

#: LWPR settings of Table 3 of the teleoperation paper (all others at library defaults).
#: ``w_cutoff`` in the paper is the pruning threshold ``w_prune``.  On generic test functions
#: the large ``penalty`` widens the fields until they overlap and get pruned (docs/lwpr.md).
PAPER_TABLE3 = {
    "init_D": 7.0,
    "init_alpha": 250.0,
    "w_gen": 0.3,
    "w_prune": 0.5,
    "meta": False,
    "penalty": 1.0,
}

__all__ = ["LWPR", "NotFittedError", "PAPER_TABLE3", "load", "save"]
