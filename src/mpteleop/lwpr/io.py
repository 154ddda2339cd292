"""Saving and loading :class:`~mpteleop.lwpr.LWPR` models (``.npz``, no pickle).

File format (version 1), one NumPy ``.npz`` archive readable with
``np.load(path, allow_pickle=False)``:

=========================  ================================================================
key                        contents
=========================  ================================================================
``format``                 the string ``"mpteleop.lwpr"``
``version``                int64, currently 1
``params``                 JSON text (0-d unicode array): constructor parameters; a value
                           ``{"__array__": "<key>"}`` refers to the array stored under
                           ``param.<name>``
``param.<name>``           array-valued parameters (e.g. a matrix ``init_D``)
``fitted``                 bool; the keys below exist only when it is true
``n_features_in``          int64 d
``n_outputs``              int64
``single_output``          bool: 1-D targets at fit time (predict returns 1-D)
``stats``                  float64 (2d+1,): running mean (d) and variance (d) of the
                           raw inputs, then the number of samples seen
``sub<o>.<array>``         for output o: the receptive-field arrays ``mats`` (n, 5, d, d),
                           ``proj`` (n, 4, d, d), ``pvec`` (n, 10, d), ``xvec`` (n, 3, d),
                           ``scal`` (n, 4), ``nreg`` (n,) int64, ``counters`` (2,) int64,
                           with n the number of fields (layout in ``_kernels.py``)
=========================  ================================================================

All numbers are stored in binary (float64), and JSON floats use Python's shortest
round-trip representation, so a saved and re-loaded model predicts and continues to learn
bit for bit like the original.
"""

from __future__ import annotations

import json
import os

import numpy as np

from .model import LWPR, _SubModel

FORMAT = "mpteleop.lwpr"
VERSION = 1


def _json_value(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    return v


def save(model: LWPR, path: str | os.PathLike) -> None:
    """Write ``model`` to ``path`` (an ``.npz`` archive; the suffix is not added)."""
    arrays: dict[str, np.ndarray] = {}
    params = {}
    for name, v in model.get_params().items():
        if isinstance(v, (np.ndarray, list, tuple)):
            key = f"param.{name}"
            arrays[key] = np.asarray(v, dtype=float)
            params[name] = {"__array__": key}
        else:
            params[name] = _json_value(v)
    arrays["format"] = np.array(FORMAT)
    arrays["version"] = np.array(VERSION, dtype=np.int64)
    arrays["params"] = np.array(json.dumps(params))
    fitted = model._is_fitted()
    arrays["fitted"] = np.array(fitted)
    if fitted:
        arrays["n_features_in"] = np.array(model.n_features_in_, dtype=np.int64)
        arrays["n_outputs"] = np.array(model.n_outputs_, dtype=np.int64)
        arrays["single_output"] = np.array(bool(model._single_output))
        arrays["stats"] = model._stats
        for o, sub in enumerate(model._subs):
            for name in _SubModel.ARRAYS:
                arrays[f"sub{o}.{name}"] = getattr(sub, name)[: sub.nrf]
            arrays[f"sub{o}.counters"] = sub.counters
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def load(path: str | os.PathLike) -> LWPR:
    """Read a model written by :func:`save`; raises ``ValueError`` for other files."""
    with np.load(path, allow_pickle=False) as z:
        if "format" not in z.files or str(z["format"]) != FORMAT:
            raise ValueError(f"{path!s} is not an mpteleop.lwpr model file")
        version = int(z["version"])
        if version != VERSION:
            raise ValueError(f"unsupported mpteleop.lwpr file version {version}")
        params = json.loads(str(z["params"]))
        for name, v in params.items():
            if isinstance(v, dict) and "__array__" in v:
                params[name] = z[v["__array__"]].copy()
        model = LWPR(**params)
        if bool(z["fitted"]):
            d = int(z["n_features_in"])
            n_out = int(z["n_outputs"])
            subs = []
            for o in range(n_out):
                nrf = z[f"sub{o}.nreg"].shape[0]
                sub = _SubModel(d, capacity=max(16, nrf))
                for name in _SubModel.ARRAYS:
                    getattr(sub, name)[:nrf] = z[f"sub{o}.{name}"]
                sub.nrf = nrf
                sub.counters = z[f"sub{o}.counters"].astype(np.int64).copy()
                subs.append(sub)
            model._subs = subs
            model._stats = z["stats"].astype(np.float64).copy()
            model._single_output = bool(z["single_output"])
            model.n_outputs_ = n_out
            model.n_features_in_ = d
    return model
