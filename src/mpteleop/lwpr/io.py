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

``checksum``               SHA-256 of every other entry (name, dtype, shape and bytes), as
                           ``"sha256:<hex>"``; optional (files without it load after the
                           checks below)
=========================  ================================================================

All numbers are stored in binary (float64), and JSON floats use Python's shortest
round-trip representation, so a saved and re-loaded model predicts and continues to learn
bit for bit like the original.

Loading validates the whole file before building the model and raises ``ValueError``
naming the file and the field for anything wrong: not a readable ``.npz`` archive
(truncated, another format, pickled objects), another format or version, missing or
unknown entries, malformed parameters, and for every array its dtype, shape (consistent
with ``n_features_in`` and the number of fields), finiteness and the invariants training
maintains (min(2, d) ≤ projections ≤ d, non-negative counts, variances and weights,
forgetting factors in [0, 1] and > 0 and variances > 0 in the projections in use, positive
learning rates, symmetric metrics ``D = MᵀM``, trust flags 0 or 1), and the magnitude of
every value by its kind (``_limits``: positions ±1e50, directions ±1, counts ≤ 2**53,
sums ±1e120). A checksum mismatch means the file was changed after it was written. A file
that cannot be opened at all (missing, a folder, no permission) raises ``OSError``.
"""

from __future__ import annotations

import hashlib
import json
import numbers
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from mpteleop.validators import read_npz

from . import _kernels as K
from . import _limits as L
from ._params import check_param
from ._state import PARAM_NAMES, SubModel

FORMAT = "mpteleop.lwpr"
VERSION = 1


def _json_value(v):
    """A checked scalar parameter as a JSON value (NumPy scalars and Fractions included)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real):
        return float(v)
    return v


def save(model: Any, path: str | os.PathLike) -> None:
    """Write the :class:`~mpteleop.lwpr.LWPR` ``model`` to ``path``.

    The file is an ``.npz`` archive; the suffix is not added.
    """
    arrays: dict[str, np.ndarray] = {}
    params = {}
    for name, v in model.get_params().items():
        try:  # (checked when set; an array parameter may have been changed in place since)
            check_param(name, v)
        except ValueError as exc:
            raise ValueError(f"cannot save the model to {path}: {exc}") from None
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
            for name in SubModel.ARRAYS:
                arrays[f"sub{o}.{name}"] = getattr(sub, name)[: sub.nrf]
            arrays[f"sub{o}.counters"] = sub.counters
    arrays["checksum"] = np.array(_checksum(arrays))
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _checksum(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(k for k in arrays if k != "checksum"):
        a = np.ascontiguousarray(arrays[key])
        h.update(f"{key}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return "sha256:" + h.hexdigest()


def read(path: str | os.PathLike, make: Callable[..., Any]) -> Any:
    """Read a model written by :func:`save`; ``make(**params)`` builds the untrained model.

    :func:`mpteleop.lwpr.load` and ``LWPR.load`` call this with the class
    :class:`~mpteleop.lwpr.LWPR`, which this module does not import.

    Raises
    ------
    ValueError
        If the file is not a valid model file (see the module docstring); the message
        names the file and the field.
    OSError
        If the file cannot be opened.
    """
    arrays = read_npz(path, "mpteleop.lwpr model file")
    return _Reader(str(path), arrays).model(make)


class _Reader:
    """Checks of one file's arrays; every error names the file and the field."""

    def __init__(self, path: str, arrays: dict[str, np.ndarray]) -> None:
        self.path = path
        self.z = arrays

    def fail(self, field: str, what: str):
        raise ValueError(f"{self.path}: field {field!r}: {what}")

    def get(self, key: str) -> np.ndarray:
        if key not in self.z:
            self.fail(key, "missing")
        return self.z[key]

    def scalar(self, key: str, kinds: str) -> np.ndarray:
        a = self.get(key)
        if a.shape != () or a.dtype.kind not in kinds:
            self.fail(
                key, f"expected a scalar of kind {kinds!r}, got dtype {a.dtype} shape {a.shape}"
            )
        return a

    def integer(self, key: str, lo: int) -> int:
        v = int(self.scalar(key, "iu"))
        if v < lo:
            self.fail(key, f"must be >= {lo}, got {v}")
        return v

    def array(self, key: str, shape: tuple, kind: str) -> np.ndarray:
        a = self.get(key)
        if a.dtype.kind != kind or (kind == "f" and a.dtype != np.float64):
            want = "float64" if kind == "f" else "integers"
            self.fail(key, f"expected {want}, got dtype {a.dtype}")
        if a.shape != shape:
            self.fail(key, f"expected shape {shape}, got {a.shape}")
        if kind == "f" and not np.all(np.isfinite(a)):
            self.fail(key, "contains NaN or infinity")
        return a

    def check(self, ok, key: str, what: str) -> None:
        if not np.all(ok):
            self.fail(key, what)

    def bounded(self, a: np.ndarray, key: str, label: str, bound, low=None) -> None:
        """``low <= a <= bound`` (``|a| <= bound`` without ``low``), see ``_limits``."""
        if low is None:
            self.check(np.abs(a) <= bound, key, f"{label} must be within ±{np.max(bound):g}")
        else:
            ok = (a >= low) & (a <= bound)
            self.check(ok, key, f"{label} must be within [{low:g}, {np.max(bound):g}]")

    def model(self, make: Callable[..., Any]) -> Any:
        z = self.z
        fmt = z.get("format")
        if fmt is None or fmt.shape != () or fmt.dtype.kind != "U" or str(fmt) != FORMAT:
            raise ValueError(
                f"{self.path} is not an mpteleop.lwpr model file (field 'format' is "
                f"{'missing' if fmt is None else 'not ' + repr(FORMAT)})"
            )
        version = int(self.scalar("version", "iu"))
        if version != VERSION:
            self.fail("version", f"unsupported mpteleop.lwpr file version {version}")
        if "checksum" in z:
            stored = self.scalar("checksum", "U")
            if str(stored) != _checksum(z):
                self.fail(
                    "checksum",
                    "does not match the contents: the file was damaged or "
                    "modified after it was written",
                )
        params = self.params()
        try:
            model = make(**params)
        except (TypeError, ValueError) as exc:
            self.fail("params", str(exc))
        fitted = bool(self.scalar("fitted", "b"))
        expected = {"format", "version", "params", "fitted", "checksum"}
        expected |= {f"param.{n}" for n in params}
        if fitted:
            expected |= self.fitted_state(model)
        unknown = sorted(set(z) - expected)
        if unknown:
            self.fail(unknown[0], f"unexpected entries {unknown}")
        return model

    def params(self) -> dict:
        text = self.scalar("params", "U")
        try:
            params = json.loads(str(text))
        except ValueError as exc:
            self.fail("params", f"not valid JSON ({exc})")
        if not isinstance(params, dict):
            self.fail("params", "expected a JSON object")
        unknown = sorted(set(params) - set(PARAM_NAMES))
        if unknown:
            self.fail("params", f"unknown parameters {unknown}")
        for name, v in params.items():
            if isinstance(v, dict):
                key = v.get("__array__")
                if set(v) != {"__array__"} or key != f"param.{name}":
                    self.fail("params", f"{name}: malformed array reference {v!r}")
                a = self.get(key)
                if a.dtype != np.float64:
                    self.fail(key, f"expected float64, got dtype {a.dtype}")
                params[name] = a.copy()
            elif isinstance(v, list):
                self.fail("params", f"{name}: arrays must be stored as param.{name}")
            try:
                check_param(name, params[name])
            except ValueError as exc:
                self.fail(f"param.{name}" if isinstance(v, dict) else "params", str(exc))
        return params

    def fitted_state(self, model: Any) -> set[str]:
        """Check and install the fitted state; return the keys it used."""
        d = self.integer("n_features_in", 1)
        n_out = self.integer("n_outputs", 1)
        single = bool(self.scalar("single_output", "b"))
        if single and n_out != 1:
            self.fail("single_output", f"true, but n_outputs is {n_out}")
        # Sizes first, against the arrays present, so a bad count cannot allocate much.
        stats = self.get("stats")
        if stats.shape != (2 * d + 1,):
            self.fail("n_features_in", f"{d} does not match stats of shape {stats.shape}")
        n_subs = len({k.split(".")[0] for k in self.z if k.startswith("sub") and "." in k})
        if n_out != n_subs:
            self.fail("n_outputs", f"{n_out}, but the file holds {n_subs} sub-models")
        stats = self.array("stats", (2 * d + 1,), "f")
        try:
            cfg = model._validate_params(d, n_out)
        except ValueError as exc:
            self.fail("params", str(exc))
        # raw input units: training inputs are within ±MAX_ABS·norm_in
        scale = cfg.norm_in
        with np.errstate(over="ignore"):
            self.bounded(stats[:d], "stats", "input means", L.POSITION_MAX * scale)
            self.bounded(stats[d : 2 * d], "stats", "input variances", L.SUM_MAX * scale**2, 0.0)
        self.bounded(stats[2 * d], "stats", "the sample count", L.COUNT_MAX, 0.0)
        used = {"n_features_in", "n_outputs", "single_output", "stats"}
        subs = [self.sub_model(o, d) for o in range(n_out)]
        for o in range(n_out):
            used |= {f"sub{o}.{name}" for name in (*SubModel.ARRAYS, "counters")}
        model._subs = subs
        model._stats = stats.astype(np.float64).copy()
        model._single_output = single
        model.n_outputs_ = n_out
        model.n_features_in_ = d
        return used

    def magnitudes(self, p: str, a: dict[str, np.ndarray]) -> None:
        """Every value of a field within the bound of its kind (``_limits.FIELD_BOUNDS``)."""
        for name, idx, label, low, high in L.FIELD_BOUNDS:
            self.bounded(a[name][:, idx], p + name, label, high, low)

    def sub_model(self, o: int, d: int) -> SubModel:
        key = f"sub{o}.nreg"
        nreg = self.get(key)
        if nreg.ndim != 1:
            self.fail(key, f"expected a 1-D array, got shape {nreg.shape}")
        n = nreg.shape[0]
        nreg = self.array(key, (n,), "i")
        r0 = min(2, d)  # a new field starts with min(2, d) projections; up to d are added
        self.check((nreg >= r0) & (nreg <= d), key, f"projections must be within {r0}..{d}")
        shapes = {
            "mats": (n, K.N_MATS, d, d),
            "proj": (n, K.N_PROJ, d, d),
            "pvec": (n, K.N_PVEC, d),
            "xvec": (n, K.N_XVEC, d),
            "scal": (n, K.N_SCAL),
        }
        a = {name: self.array(f"sub{o}.{name}", shape, "f") for name, shape in shapes.items()}
        counters = self.array(f"sub{o}.counters", (2,), "i")
        self.check(counters >= 0, f"sub{o}.counters", "must be >= 0")
        p = f"sub{o}."
        mats, pvec, scal = a["mats"], a["pvec"], a["scal"]
        D, M = mats[:, K.M_D], mats[:, K.M_M]
        self.check(D == np.swapaxes(D, 1, 2), p + "mats", "distance metrics D must be symmetric")
        self.check(np.tril(M, -1) == 0, p + "mats", "Cholesky factors M must be upper triangular")
        with np.errstate(over="ignore", invalid="ignore"):  # an inf or NaN fails the check
            MtM = np.swapaxes(M, 1, 2) @ M
            close = np.abs(MtM - D) <= 1e-8 * (1.0 + np.abs(D))
        self.check(close, p + "mats", "D must equal MᵀM")
        self.check(mats[:, K.M_ALPHA] > 0, p + "mats", "learning rates alpha must be > 0")
        self.magnitudes(p, a)
        # The projections in use (r < nreg) divide by their variance and forget with λ:
        # training keeps both > 0 (λ moves between init_lambda and final_lambda).
        in_use = np.arange(d)[None, :] < nreg[:, None]
        lam = pvec[:, K.V_LAM]
        self.check((lam >= 0) & (lam <= 1), p + "pvec", "forgetting factors must be in [0, 1]")
        self.check(lam[in_use] > 0, p + "pvec", "forgetting factors in use must be > 0")
        self.check(
            pvec[:, K.V_SSS2][in_use] > 0, p + "pvec", "projection variances in use must be > 0"
        )
        trust = scal[:, K.S_TRUST]
        self.check((trust == 0) | (trust == 1), p + "scal", "trust flags must be 0 or 1")
        # What prediction divides by, for the fields it uses (trusted; the last projection
        # only once it has seen more than 2d samples): must not be zero.
        rows = np.arange(n)
        last = nreg - 1
        r_used = np.where(pvec[rows, K.V_NDATA, last] <= 2.0 * d, last, nreg)
        r_last = np.maximum(r_used - 1, 0)
        den = pvec[rows, K.V_SUMW, r_last] - scal[:, K.S_SSP]
        self.check(den[(trust == 1) & (r_used >= 1)] != 0, p + "pvec", "sum_w - SSp must not be 0")
        sub = SubModel(d, capacity=max(16, n))
        for name in SubModel.ARRAYS:
            src = nreg if name == "nreg" else a[name]
            getattr(sub, name)[:n] = src
        sub.nrf = n
        sub.counters = counters.astype(np.int64).copy()
        return sub
