"""Locally Weighted Projection Regression (LWPR) for Python.

A complete implementation of LWPR (Vijayakumar, D'Souza & Schaal, *Neural Computation*
17(12), 2005) following the semantics of the reference C library by Klanke &
Vijayakumar, with numba kernels over whole batches.  See ``docs/lwpr.md``.

>>> from mpteleop.lwpr import LWPR
>>> model = LWPR(init_D=50.0, init_alpha=250.0)
"""

from .io import load, save
from .model import LWPR, NotFittedError

__all__ = ["LWPR", "NotFittedError", "load", "save"]
