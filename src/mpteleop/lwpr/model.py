"""The :class:`LWPR` estimator (Locally Weighted Projection Regression)."""

from __future__ import annotations

import copy as _copy
import numbers
from typing import Any

import numpy as np
from numba.core import config as numba_config
from numba.core import types

from . import _kernels as K
from . import io
from ._params import CONSTRAINTS, KERNELS, PRUNE, check_param, is_bool, real, real_array
from ._state import DEFAULTS, PARAM_NAMES, SubModel

__all__ = ["LWPR", "NotFittedError", "load"]


class NotFittedError(ValueError, AttributeError):
    """Raised when a method that needs a trained model is called before ``partial_fit``."""


_PARAM_SET = frozenset(DEFAULTS)
_F64 = np.dtype(np.float64)
#: Attributes whose assignment replaces state arrays (and so invalidates the handle).
_STATE_NAMES = frozenset({"_subs", "_stats", "n_features_in_", "n_outputs_"})
#: Instance attributes that belong to the handle (dropped and rebuilt together).
_HANDLE_KEYS = ("_h", "_fast", "_ent", "update_one", "predict_one")
#: Largest accepted |x / norm_in| and |y / norm_out| in training (squares must not overflow).
_MAX_ABS = K.MAX_ABS
_TRAINING_ERRORS = {
    K.ERR_X_NONFINITE: "X contains NaN or infinity",
    K.ERR_X_RANGE: f"X / norm_in must be within ±{K.MAX_ABS:g} (float64 statistics would overflow)",
    K.ERR_Y_NONFINITE: "y contains NaN or infinity",
    K.ERR_Y_RANGE: f"y / norm_out must be within ±{K.MAX_ABS:g} (float64 statistics would "
    "overflow)",
}


class _Config:
    """Validated numeric form of the parameters for a given (n_features, n_outputs)."""

    __slots__ = ("fp", "ip", "init", "norm_in", "norm_out", "cutoff", "kind")

    def __init__(self, fp, ip, init, norm_in, norm_out, cutoff, kind):
        self.fp = fp
        self.ip = ip
        self.init = init
        self.norm_in = norm_in
        self.norm_out = norm_out
        self.cutoff = cutoff
        self.kind = kind


def _address(a: np.ndarray) -> int:
    """Data address of a C-contiguous, aligned, writable float64/int64 array."""
    if not (a.flags.c_contiguous and a.flags.aligned and a.flags.writeable):
        raise AssertionError("state arrays must be C-contiguous, aligned and writable")
    return K.data_address(a)


def _as_matrix_param(name: str, v, d: int, allow_vector: bool) -> np.ndarray:
    """Scalar → scalar·I (init_D) or filled matrix (init_alpha); vector → diagonal."""
    if is_bool(v):
        raise ValueError(f"{name} must be a number or an array, got {v!r}")
    a = real_array(name, v, "a number or an array of numbers")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    if a.ndim == 0:
        return a
    if a.ndim == 1 and allow_vector:
        if a.shape[0] != d:
            raise ValueError(
                f"{name} as a vector must have length n_features={d}, got {a.shape[0]}"
            )
        return np.diag(a)
    if a.ndim == 2:
        if a.shape != (d, d):
            raise ValueError(f"{name} as a matrix must have shape ({d}, {d}), got {a.shape}")
        return a.copy()
    raise ValueError(
        f"{name} must be a scalar{', a vector' if allow_vector else ''} or a "
        f"({d}, {d}) matrix, got an array of shape {a.shape}"
    )


def _vector_param(name: str, v, n: int, what: str) -> np.ndarray:
    if is_bool(v):
        raise ValueError(f"{name} must be a positive number or vector, got {v!r}")
    a = real_array(name, v, "a positive number or vector")
    if a.ndim == 0:
        a = np.full(n, float(a))
    elif a.ndim != 1 or a.shape[0] != n:
        raise ValueError(
            f"{name} must be a scalar or a vector of length {what}={n}, got shape {a.shape}"
        )
    if not (np.all(np.isfinite(a)) and np.all(a > 0)):
        raise ValueError(f"{name} must be finite and > 0, got {v!r}")
    return np.ascontiguousarray(a)


class LWPR:
    """Locally Weighted Projection Regression (Vijayakumar, D'Souza & Schaal, 2005).

    An incremental, local, nonlinear regressor: a growing set of Gaussian (or bisquare)
    receptive fields, each with an incremental partial-least-squares linear model and an
    incrementally learned distance metric ``D = MᵀM``.  Each output dimension is an
    independent sub-model with its own receptive fields, exactly as in the reference C
    library.  Parameters follow the reference names and defaults (docs/lwpr.md).

    Parameters
    ----------
    init_D : float, array of shape (d,) or (d, d), default=25.0
        Initial distance metric of new receptive fields in *normalised* input units: a scalar
        gives ``init_D·I``, a vector a diagonal matrix, a matrix must be symmetric positive
        definite.  Larger values mean narrower fields.
    init_alpha : float or array of shape (d, d), default=50.0
        Initial learning rate(s) for the Cholesky factor ``M``; a scalar fills all entries.
        Must be > 0.
    w_gen : float, default=0.1
        A new receptive field is created at a training point whose largest activation is
        ``<= w_gen``.  Range (0, 1).
    w_prune : float, default=1.0
        If the two largest activations both exceed ``w_prune`` one of the two fields is
        pruned (see ``prune``).  With the Gaussian kernel ``w <= 1``, so 1.0 disables
        pruning.  Range (0, inf).
    penalty : float, default=1e-6
        Smoothness penalty γ on the distance metric (``γ/d · Σ D_ij²``).  Range [0, inf).
    diag_only : bool, default=True
        Learn only a diagonal distance metric.
    update_D : bool, default=True
        Learn the distance metric at all.
    meta : bool, default=False
        Meta-learn the learning rates ``alpha`` (incremental delta-bar-delta).
    meta_rate : float, default=250.0
        Meta learning rate.  Range (0, inf).
    init_lambda, tau_lambda, final_lambda : float, default=0.999, 0.9999, 0.99999
        Forgetting factor: starts at ``init_lambda`` and moves to ``final_lambda`` by
        ``λ ← τ·λ + (1-τ)·λ_final`` each update.  λ in (0, 1] (at least the smallest
        normal float64, 2.2e-308), τ in [0, 1].
    init_S2 : float, default=1e-10
        Initial value of the PLS projection variances (regulariser).  Range (0, inf).
    add_threshold : float, default=0.5
        A PLS projection is added when the ratio of the residual cross-validation errors of
        the last two projections drops below this value.  Range (0, inf).
    kernel : {"gaussian", "bisquare"}, default="gaussian"
        ``w = exp(-q/2)`` or ``w = max(0, 1 - q/4)²`` with ``q = (x-c)ᵀ D (x-c)``.
    norm_in : float or array of shape (d,), default=1.0
        Input normalisation: the model works with ``x / norm_in``.  Must be > 0.
    norm_out : float or array of shape (n_outputs,), default=1.0
        Output normalisation: the model works with ``y / norm_out``.  Must be > 0.
    cutoff : float, default=0.001
        Default activation threshold for prediction: only trustworthy fields with
        activation ``> cutoff`` contribute.  Range [0, 1).
    max_rfs : int or None, default=None
        Upper bound on the number of receptive fields *per output*.  When it is reached no
        new field is created (the sample still updates the existing fields, and the refusal
        is counted in :attr:`n_refused_rfs_`).  ``None`` means unbounded.
    prune : {"wider", "narrower"}, default="wider"
        Which of two overlapping fields to remove: ``"wider"`` (smaller trace of ``D``) as in
        the reference C library, or ``"narrower"`` as in the paper and the Matlab code.

    Attributes
    ----------
    n_features_in_ : int
        Input dimension d, fixed by the first ``partial_fit``.
    n_outputs_ : int
        Number of outputs.
    n_data_ : float
        Number of training samples seen.
    mean_x_, var_x_ : ndarray of shape (d,)
        Running mean and variance of the raw training inputs (information only).
    n_rfs : int
        Total number of receptive fields (see also :attr:`n_rfs_per_output`).
    centers_, metrics_ : ndarray of shape (n_rfs, d) and (n_rfs, d, d)
        Centres and distance metrics of output 0 in input units (see :meth:`rf_centers`,
        :meth:`rf_metrics`, :meth:`rf_info`).

    Notes
    -----
    Where no trustworthy field is active above ``cutoff`` (far from all training data, or
    before any field has seen more than ``2·d`` samples) the prediction is ``0``, the
    confidence bound ``inf`` and the Jacobian ``0``.

    ``partial_fit`` on a batch is, bit for bit, the same as calling it on each row in turn.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1, 1, size=(500, 1))
    >>> model = LWPR(init_D=20.0, init_alpha=100.0)
    >>> for epoch in range(10):
    ...     p = rng.permutation(500)
    ...     model = model.partial_fit(X[p], np.sin(3 * X[p, 0]))
    >>> yhat, conf = model.predict(np.array([[0.3], [5.0]]), return_conf=True)
    >>> bool(abs(yhat[0] - np.sin(0.9)) < 0.1), bool(0 < conf[0] < 1), model.n_rfs
    (True, True, 5)
    >>> float(yhat[1]), float(conf[1])  # no receptive field covers x = 5
    (0.0, inf)
    """

    # Learned state (set by the first partial_fit; see Attributes).
    n_features_in_: int
    n_outputs_: int
    # Compiled entry points for this model's d (set with the packed-state handle).
    _ent: tuple[Any, ...]

    #: Declared constraints of the scalar parameters (see ``_params.CONSTRAINTS``).
    _parameter_constraints = CONSTRAINTS

    def __init__(
        self,
        *,
        init_D=25.0,
        init_alpha=50.0,
        w_gen=0.1,
        w_prune=1.0,
        penalty=1e-6,
        diag_only=True,
        update_D=True,
        meta=False,
        meta_rate=250.0,
        init_lambda=0.999,
        tau_lambda=0.9999,
        final_lambda=0.99999,
        init_S2=1e-10,
        add_threshold=0.5,
        kernel="gaussian",
        norm_in=1.0,
        norm_out=1.0,
        cutoff=0.001,
        max_rfs=None,
        prune="wider",
    ):
        self.init_D = init_D
        self.init_alpha = init_alpha
        self.w_gen = w_gen
        self.w_prune = w_prune
        self.penalty = penalty
        self.diag_only = diag_only
        self.update_D = update_D
        self.meta = meta
        self.meta_rate = meta_rate
        self.init_lambda = init_lambda
        self.tau_lambda = tau_lambda
        self.final_lambda = final_lambda
        self.init_S2 = init_S2
        self.add_threshold = add_threshold
        self.kernel = kernel
        self.norm_in = norm_in
        self.norm_out = norm_out
        self.cutoff = cutoff
        self.max_rfs = max_rfs
        self.prune = prune

    # ------------------------------------------------------------------ parameters
    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Constructor parameters as a dict (``deep`` is accepted for scikit-learn)."""
        return {name: getattr(self, name) for name in PARAM_NAMES}

    def set_params(self, **params) -> LWPR:
        """Set constructor parameters.

        Each is checked at once as far as it does not depend on the data (``ValueError``
        naming it; then nothing is set), and fully at the next fit/predict call (the
        length of a vector, a positive definite ``init_D``).  Parameters that shape new
        fields (``init_D``, ``w_gen``, …) apply from the next update on.
        ``norm_in``/``norm_out`` should not be changed after fitting (the stored fields are
        in normalised units).
        """
        for name, value in params.items():
            check_param(name, value)
        for name, value in params.items():
            setattr(self, name, value)
        return self

    def clone(self) -> LWPR:
        """A fresh, untrained model with (copies of) the same parameters.

        Cheap: the validated form of the parameters is shared with ``self``.
        """
        params = {
            k: v if isinstance(v, (str, numbers.Number, type(None))) else _copy.deepcopy(v)
            for k, v in self.get_params().items()
        }
        new = type(self)(**params)
        cache = self.__dict__.get("_cfg_cache")
        if cache is not None:  # read-only arrays; invalidated on the clone's own assignments
            new.__dict__["_cfg_cache"] = cache
        return new

    def copy(self) -> LWPR:
        """A deep copy, including all receptive fields.

        Cheap to start using: like :meth:`clone` it shares the validated parameters.
        """
        new = _copy.deepcopy(self)
        cache = self.__dict__.get("_cfg_cache")
        if cache is not None:  # read-only arrays; invalidated on the copy's own assignments
            new.__dict__["_cfg_cache"] = cache
        return new

    def __repr__(self) -> str:
        items = []
        for name in PARAM_NAMES:
            v = getattr(self, name)
            dv = DEFAULTS[name]
            same = v is dv
            if not same:
                try:
                    same = bool(np.array_equal(np.asarray(v), np.asarray(dv))) and type(v) is type(
                        dv
                    )
                except Exception:  # noqa: BLE001 - repr must never fail
                    same = False
            if not same:
                items.append(f"{name}={v!r}")
        return f"{type(self).__name__}({', '.join(items)})"

    def __setattr__(self, name, value):
        if name in _PARAM_SET:  # checked now; any change invalidates the validated config
            check_param(name, value)
            self.__dict__.pop("_cfg_cache", None)
            self._drop_handle()
        elif name in _STATE_NAMES:  # the handle points into the state arrays
            self._drop_handle()
        object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ packed state
    #: Address of the int64 handle array (see ``_kernels``) of the fitted model, or 0 when
    #: it must be (re)built.  The per-sample entry points read all state through it.
    _h = 0

    def _drop_handle(self) -> None:
        d = self.__dict__
        for k in _HANDLE_KEYS:
            d.pop(k, None)

    def _build_handle(self) -> int:
        """Build (if needed) and return the handle address of the fitted model.

        The handle holds the addresses of the state and configuration arrays; the arrays
        are kept alive in ``self._fast`` with it.  It is dropped whenever an array could be
        replaced (parameter or state assignment, growth, copy, pickling, ``fit``).
        """
        h = self.__dict__.get("_h")
        if h:
            return h
        d, n_out = self.n_features_in_, self.n_outputs_
        cfg = self._config(d, n_out)
        fs = np.zeros(K.fs_size(n_out))
        fs[K.FS_CUTOFF] = cfg.cutoff
        wv = np.zeros((K.N_WV + 1, d))
        wm = np.zeros((K.N_WM, d, d))
        qs = np.zeros(max(sub.capacity for sub in self._subs))
        xb = np.zeros((1, d))
        H = np.zeros(K.N_HDR + n_out * K.N_HSUB, dtype=np.int64)
        H[K.H_D] = d
        H[K.H_NOUT] = n_out
        keep = [H, fs, wv, wm, qs, xb, cfg, self._stats, self._subs]
        for slot, arr in (
            (K.H_FP, cfg.fp),
            (K.H_IP, cfg.ip),
            (K.H_INIT, cfg.init),
            (K.H_NORM_IN, cfg.norm_in),
            (K.H_NORM_OUT, cfg.norm_out),
            (K.H_STATS, self._stats),
            (K.H_WV, wv),
            (K.H_WM, wm),
            (K.H_FS, fs),
            (K.H_QS, qs),
            (K.H_XB, xb),
        ):
            H[slot] = _address(arr)
        for o, sub in enumerate(self._subs):
            b = K.N_HDR + o * K.N_HSUB
            H[b + K.HS_K] = sub.capacity
            for slot, arr in (
                (K.HS_MATS, sub.mats),
                (K.HS_PROJ, sub.proj),
                (K.HS_PVEC, sub.pvec),
                (K.HS_XVEC, sub.xvec),
                (K.HS_SCAL, sub.scal),
                (K.HS_NREG, sub.nreg),
                (K.HS_INTS, sub.ints),
            ):
                H[b + slot] = _address(arr)
                keep.append(arr)
        h = _address(H)
        ent = _entries(d)
        dd = self.__dict__
        dd["_fast"] = tuple(keep)
        dd["_ent"] = ent
        dd["update_one"] = _bound_update_one(self, ent, h, d)
        dd["predict_one"] = _bound_predict_one(self, ent, h, d)
        dd["_h"] = h
        return h

    def _config(self, d: int, n_out: int) -> _Config:
        """Validated parameters, cached until a parameter is assigned again.

        (Mutating an array-valued parameter in place is not detected; assign a new value.)
        """
        cache = self.__dict__.get("_cfg_cache")
        if cache is not None and cache[0] == d and cache[1] == n_out:
            return cache[2]
        cfg = self._validate_params(d, n_out)
        self.__dict__["_cfg_cache"] = (d, n_out, cfg)
        return cfg

    def _validate_params(self, d: int, n_out: int) -> _Config:
        p = self.get_params()
        v = {name: check_param(name, p[name]) for name in PARAM_NAMES}  # (again: in-place edits)
        w_gen, w_prune, penalty = v["w_gen"], v["w_prune"], v["penalty"]
        meta_rate, init_S2, add_threshold = v["meta_rate"], v["init_S2"], v["add_threshold"]
        init_lambda, tau_lambda = v["init_lambda"], v["tau_lambda"]
        final_lambda, cutoff = v["final_lambda"], v["cutoff"]
        kernel, prune = p["kernel"], p["prune"]
        max_rfs_i = -1 if p["max_rfs"] is None else int(p["max_rfs"])
        # init_D: scalar -> s*I, vector -> diag, matrix -> SPD
        D0 = _as_matrix_param("init_D", p["init_D"], d, allow_vector=True)
        if D0.ndim == 0:
            if not D0 > 0:
                raise ValueError(f"init_D must be > 0, got {p['init_D']!r}")
            D0 = float(D0) * np.eye(d)
        if not np.allclose(D0, D0.T, rtol=1e-10, atol=0.0):
            raise ValueError("init_D must be symmetric")
        D0 = 0.5 * (D0 + D0.T)
        try:
            L = np.linalg.cholesky(D0)
        except np.linalg.LinAlgError:
            raise ValueError("init_D must be positive definite") from None
        M0 = np.ascontiguousarray(L.T)
        if not np.all(np.isfinite(M0)) or np.any(np.diag(M0) <= 0):
            raise ValueError("init_D must be positive definite")
        A0 = _as_matrix_param("init_alpha", p["init_alpha"], d, allow_vector=False)
        if A0.ndim == 0:
            A0 = np.full((d, d), float(A0))
        if not np.all(A0 > 0):
            raise ValueError(f"init_alpha must be > 0, got {p['init_alpha']!r}")
        if not p["diag_only"] and not np.allclose(D0, M0.T @ M0, rtol=1e-9, atol=1e-12):
            raise ValueError("init_D is too ill-conditioned for a Cholesky factorisation")
        if p["diag_only"]:
            # a diagonal-only model keeps D diagonal: off-diagonal init_D is not allowed
            if np.any(D0[~np.eye(d, dtype=bool)] != 0):
                raise ValueError("init_D must be diagonal when diag_only=True")
        norm_in = _vector_param("norm_in", p["norm_in"], d, "n_features")
        norm_out = _vector_param("norm_out", p["norm_out"], n_out, "n_outputs")
        fp = np.empty(K.N_FP)
        fp[K.F_W_GEN] = w_gen
        fp[K.F_W_PRUNE] = w_prune
        fp[K.F_PENALTY] = penalty
        fp[K.F_META_RATE] = meta_rate
        fp[K.F_INIT_LAMBDA] = init_lambda
        fp[K.F_TAU_LAMBDA] = tau_lambda
        fp[K.F_FINAL_LAMBDA] = final_lambda
        fp[K.F_INIT_S2] = init_S2
        fp[K.F_ADD_THRESHOLD] = add_threshold
        fp[K.F_Q_SKIP] = K.update_q_skip(KERNELS[kernel.lower()], w_gen, w_prune)
        ip = np.empty(K.N_IP, dtype=np.int64)
        ip[K.I_KERNEL] = KERNELS[kernel.lower()]
        ip[K.I_DIAG] = int(p["diag_only"])
        ip[K.I_META] = int(p["meta"])
        ip[K.I_UPDATE_D] = int(p["update_D"])
        ip[K.I_PRUNE] = PRUNE[prune]
        ip[K.I_MAX_RFS] = max_rfs_i
        init = np.ascontiguousarray(np.stack([D0, M0, A0]))
        return _Config(fp, ip, init, norm_in, norm_out, cutoff, int(ip[K.I_KERNEL]))

    # ------------------------------------------------------------------ input checks
    def _is_fitted(self) -> bool:
        return "n_features_in_" in self.__dict__

    def _check_fitted(self) -> None:
        if not self._is_fitted():
            raise NotFittedError(
                f"this {type(self).__name__} instance is not fitted yet; call partial_fit first"
            )

    @staticmethod
    def _check_X(X, d: int | None, what="X") -> tuple[np.ndarray, bool]:
        """Return a C-contiguous float (n, d) array and whether a single sample was given.

        Values are checked for NaN/inf by the (compiled) callers.
        """
        A = real_array(what, X, "a numeric array")
        single = A.ndim == 1
        if single:
            A = A.reshape(1, -1)
        elif A.ndim != 2:
            raise ValueError(
                f"{what} must have shape (n_samples, n_features) or "
                f"(n_features,), got an array of shape {A.shape}"
            )
        if A.shape[1] == 0:
            raise ValueError(f"{what} must have at least one feature")
        if d is not None and A.shape[1] != d:
            raise ValueError(
                f"{what} has {A.shape[1]} features, but this model has n_features_in_={d}"
            )
        if not (A.flags.c_contiguous and A.flags.writeable and A.flags.aligned):
            A = np.array(A, order="C")  # one compiled specialisation for all inputs
        return A, single

    # ------------------------------------------------------------------ fitting
    def partial_fit(self, X, y) -> LWPR:
        """Update the model with one sample or a batch of samples (processed in order).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features) or (n_features,)
            A 2-D array is a batch; a 1-D array is a single sample.
        y : array-like of shape (n_samples,), (n_samples, n_outputs), scalar or (n_outputs,)
            Targets: for a batch one row (or value) per sample, for a single sample a scalar
            or one value per output.  The output shape of ``predict`` follows the first call
            (1-D targets → 1-D predictions).

        Returns
        -------
        self : LWPR

        Raises
        ------
        ValueError
            On wrong shapes, NaN/inf, normalised values beyond ±1e50, or invalid
            parameters; the model is then unchanged.
        """
        h = self._h
        if (  # one float64 sample of a fitted model: the compiled checks suffice
            h
            and isinstance(y, float)
            and type(X) is np.ndarray
            and X.dtype is _F64
            and X.ndim == 1
            and self._ent[0](X, y, h, self.n_features_in_) == 0
        ):
            return self
        fitted = self._is_fitted()
        d = self.n_features_in_ if fitted else None
        Xa, single = self._check_X(X, d)
        n, d = Xa.shape
        Y = real_array("y", y, "a numeric array")
        if single:
            if Y.ndim > 1:
                raise ValueError(
                    f"for a single sample y must be a scalar or 1-D, got shape {Y.shape}"
                )
            one_d = Y.ndim == 0
            Y = Y.reshape(1, -1)
        else:
            if Y.ndim == 1:
                one_d = True
                Y = Y.reshape(-1, 1)
            elif Y.ndim == 2:
                one_d = False
            else:
                raise ValueError(
                    f"y must have shape (n_samples,) or (n_samples, n_outputs), got {Y.shape}"
                )
            if Y.shape[0] != n:
                raise ValueError(f"X and y have different numbers of samples: {n} != {Y.shape[0]}")
        n_out = Y.shape[1]
        if n_out == 0:
            raise ValueError("y must have at least one output")
        if fitted and n_out != self.n_outputs_:
            raise ValueError(
                f"y has {n_out} outputs, but this model has n_outputs_={self.n_outputs_}"
            )
        if not (Y.flags.c_contiguous and Y.flags.writeable and Y.flags.aligned):
            Y = np.array(Y, order="C")
        cfg = self._config(d, n_out)  # raises ValueError before any state change
        err = K.validate_training(Xa, Y, cfg.norm_in, cfg.norm_out)
        if err:
            raise ValueError(_TRAINING_ERRORS[err])
        if not fitted:
            self._subs = [SubModel(d) for _ in range(n_out)]
            self._stats = np.zeros(2 * d + 1)
            self._single_output = bool(one_d) and n_out == 1
            self.n_outputs_ = n_out
            self.n_features_in_ = d
        if n == 0:
            return self
        out = self.__dict__.get("_ws_out")
        if out is None or out.shape[0] < n:
            out = self.__dict__["_ws_out"] = np.empty((max(n, 16), 2))
        h = self._build_handle()
        for o, sub in enumerate(self._subs):
            t = 0
            while True:
                t = self._ent[3](Xa, Y, o, t, h, out, d)
                if t >= n:
                    break
                sub.grow(2 * sub.capacity)
                self._drop_handle()
                h = self._build_handle()
        return self

    @property
    def n_data_(self) -> float:
        """Number of training samples seen."""
        self._check_fitted()
        return float(self._stats[-1])

    @property
    def mean_x_(self) -> np.ndarray:
        """Running mean of the raw training inputs, shape (d,) (information only)."""
        self._check_fitted()
        return self._stats[: self.n_features_in_].copy()

    @property
    def var_x_(self) -> np.ndarray:
        """Running variance of the raw training inputs, shape (d,) (information only)."""
        self._check_fitted()
        d = self.n_features_in_
        return self._stats[d : 2 * d].copy()

    def fit(self, X, y) -> LWPR:
        """Forget any previous training, then ``partial_fit(X, y)`` (one pass, in order)."""
        new = self.clone()
        new.partial_fit(X, y)  # validation errors leave ``self`` untouched
        self._drop_handle()
        new._drop_handle()
        self.__dict__.update({k: v for k, v in new.__dict__.items() if k not in PARAM_NAMES})
        return self

    # ------------------------------------------------------------------ prediction
    def _prepare_predict(self, X, cutoff):
        self._check_fitted()
        Xa, single = self._check_X(X, self.n_features_in_)
        cfg = self._config(self.n_features_in_, self.n_outputs_)
        if cutoff is None:
            c = cfg.cutoff
        else:
            c = real("cutoff", cutoff, 0.0, 1.0, hi_open=True)
        return Xa, single, cfg, c

    def _shape_out(self, A: np.ndarray, single: bool):
        """Reshape (n, n_out[, …]) to the user's shape.

        Drops the output axis for 1-D targets and the sample axis for a single point (a
        Python float for a scalar).
        """
        if self._single_output:
            A = A[:, 0]
        if single:
            A = A[0]
            if A.ndim == 0:
                return float(A)
        return A

    def predict(
        self, X, return_conf: bool = False, return_max_w: bool = False, cutoff: float | None = None
    ):
        """Predict at one point or a batch.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features) or (n_features,)
        return_conf : bool, default=False
            Also return the confidence bound (standard deviation of the prediction, built
            from each field's cross-validation error and combined across fields, in output
            units).  ``inf`` where no trustworthy field is active.
        return_max_w : bool, default=False
            Also return the largest activation over all fields (per output).
        cutoff : float or None, default=None
            Activation threshold; ``None`` uses the ``cutoff`` parameter.

        Returns
        -------
        y : ndarray of shape (n_samples,) or (n_samples, n_outputs), or float / (n_outputs,)
            for a single point.  ``0`` where no trustworthy field is active.
        conf : same shape as ``y``, only if ``return_conf``.
        max_w : same shape as ``y``, only if ``return_max_w``.
        """
        h = self._h
        if (  # one float64 point, defaults: the compiled checks suffice
            h
            and type(X) is np.ndarray
            and X.dtype is _F64
            and X.ndim == 1
            and not (return_conf or return_max_w)
            and cutoff is None
            and self._single_output
        ):
            r = self._ent[2](X, h, self.n_features_in_)
            if r == r:  # noqa: PLR0124 - not NaN (NaN: let the checked path decide)
                return r
        Xa, single, _, c = self._prepare_predict(X, cutoff)
        return_conf = bool(return_conf)
        n = Xa.shape[0]
        n_out = self.n_outputs_
        yp = np.empty((n, n_out))
        wm = np.empty((n, n_out))
        conf = np.empty((n, n_out)) if return_conf else wm
        h = self._build_handle()
        ok = self._ent[4](Xa, h, c, return_conf, bool(return_max_w), yp, conf, wm, Xa.shape[1])
        if not ok:
            raise ValueError("X contains NaN or infinity")
        if not (return_conf or return_max_w):
            return self._shape_out(yp, single)
        out = [self._shape_out(yp, single)]
        if return_conf:
            out.append(self._shape_out(conf, single))
        if return_max_w:
            out.append(self._shape_out(wm, single))
        return tuple(out)

    def predict_jacobian(self, X, cutoff: float | None = None):
        """Prediction and its Jacobian ∂y/∂x (input and output units).

        Returns
        -------
        y : as in :meth:`predict`.
        J : ndarray of shape (n_samples, n_features) for 1-D targets, else
            (n_samples, n_outputs, n_features); the sample axis is dropped for a single
            point.  ``0`` where no trustworthy field is active.
        """
        Xa, single, _, c = self._prepare_predict(X, cutoff)
        n, d = Xa.shape
        n_out = self.n_outputs_
        yp = np.empty((n, n_out))
        jac = np.empty((n, n_out, d))
        h = self._build_handle()
        if not self._ent[5](Xa, h, c, yp, jac, d):
            raise ValueError("X contains NaN or infinity")
        return self._shape_out(yp, single), self._shape_out(jac, single)

    # ------------------------------------------------------------------ one sample
    def update_one(self, x, y) -> None:
        """Fast single-sample update: the same as ``partial_fit(x, y)``, bit for bit.

        For the hot loop of an online learner: ``x`` is a float64 array of shape
        (n_features,) and ``y`` a float (a float64 array of shape (n_outputs,) for a
        multi-output model).  The length of ``x``, finiteness and the ±1e50 range of ``x``
        and ``y`` are checked in compiled code at no measurable cost.  Anything else (other
        dtypes, lists, bad values, an unfitted model) is handed to :meth:`partial_fit`,
        which converts, fits or raises its usual ``ValueError`` (the model is then
        unchanged).
        """
        try:
            # (the entry point trusts dtype and ndim: it must only see 1-D float64 arrays)
            if self._h and x.dtype is _F64 and x.ndim == 1:
                code = self._ent[0](x, y, self._h, self.n_features_in_)
            else:
                code = K.CODE_NO_HANDLE if x.dtype is _F64 and x.ndim == 1 else K.CODE_CHECKED
        except (AttributeError, TypeError):  # not an array, or y not a float
            code = K.CODE_CHECKED
        if code:
            self._update_one_slow(code, x, y)

    def _update_one_slow(self, code, x, y) -> None:
        if np.ndim(x) != 1:
            raise ValueError(f"update_one takes one sample x of shape (n_features,), got {x!r}")
        fitted = self._is_fitted()
        if fitted and code == K.CODE_GROW:  # some output has no free RF slot
            for sub in self._subs:
                if sub.nrf >= sub.capacity:
                    sub.grow(2 * sub.capacity)
            self._drop_handle()
            code = K.CODE_NO_HANDLE
        if fitted and code == K.CODE_NO_HANDLE:
            self._build_handle()
            self.update_one(x, y)
            return
        if (
            fitted
            and code == K.CODE_CHECKED
            and self.n_outputs_ > 1
            and getattr(x, "dtype", None) is _F64
            and getattr(y, "dtype", None) is _F64
            and np.ndim(y) == 1
        ):
            h = self._build_handle()
            code = self._ent[1](x, y, h, self.n_features_in_)
            if code in (K.CODE_OK, K.CODE_GROW):
                if code:
                    self._update_one_slow(code, x, y)
                return
        # another dtype or a list, bad values, an unfitted model: the checked path
        # converts, fits, or raises its usual error
        self.partial_fit(x, y)

    def predict_one(self, x):
        """Fast single-point prediction: the same as ``predict(x)``, bit for bit.

        ``x`` is a float64 array of shape (n_features,); returns a float for a model with
        one output (an array of shape (n_outputs,) otherwise).  As for :meth:`update_one`,
        anything the compiled checks do not accept is handed to :meth:`predict`.
        """
        try:
            if self._h and x.dtype is _F64 and x.ndim == 1:
                r = self._ent[2](x, self._h, self.n_features_in_)
                if r == r:  # noqa: PLR0124 - not NaN, the cheapest test
                    return r
        except (AttributeError, TypeError):
            pass
        return self._predict_one_slow(x)

    def _predict_one_slow(self, x):
        if np.ndim(x) != 1:
            raise ValueError(f"predict_one takes one point x of shape (n_features,), got {x!r}")
        if self._is_fitted() and self.n_outputs_ == 1:
            if not self.__dict__.get("_h") and getattr(x, "dtype", None) is _F64:
                h = self._build_handle()
                r = self._ent[2](x, h, self.n_features_in_)  # x is 1-D (checked above)
                if r == r:  # noqa: PLR0124
                    return r
            return float(np.reshape(self.predict(x), -1)[0])
        return self.predict(x)

    def score(self, X, y) -> float:
        """Coefficient of determination R² of the prediction (averaged over outputs)."""
        yhat = np.asarray(self.predict(X), dtype=float).reshape(len(np.atleast_2d(X)), -1)
        Y = np.asarray(y, dtype=float).reshape(yhat.shape)
        ss_res = ((Y - yhat) ** 2).sum(axis=0)
        ss_tot = ((Y - Y.mean(axis=0)) ** 2).sum(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            r2 = np.where(ss_tot > 0, 1.0 - ss_res / ss_tot, 0.0)
        return float(r2.mean())

    # ------------------------------------------------------------------ inspection
    @property
    def n_rfs(self) -> int:
        """Total number of receptive fields (summed over outputs); 0 before fitting."""
        if not self._is_fitted():
            return 0
        return int(sum(s.nrf for s in self._subs))

    @property
    def n_rfs_per_output(self) -> tuple[int, ...]:
        """Number of receptive fields of each output's sub-model."""
        self._check_fitted()
        return tuple(int(s.nrf) for s in self._subs)

    @property
    def n_pruned_(self) -> tuple[int, ...]:
        """Number of fields pruned so far, per output."""
        self._check_fitted()
        return tuple(int(s.counters[0]) for s in self._subs)

    @property
    def n_refused_rfs_(self) -> tuple[int, ...]:
        """Number of fields not created because ``max_rfs`` was reached, per output."""
        self._check_fitted()
        return tuple(int(s.counters[1]) for s in self._subs)

    def _sub(self, output: int) -> SubModel:
        self._check_fitted()
        if not (isinstance(output, numbers.Integral) and 0 <= output < self.n_outputs_):
            raise ValueError(f"output must be an int in [0, {self.n_outputs_}), got {output!r}")
        return self._subs[output]

    def rf_centers(self, output: int = 0) -> np.ndarray:
        """Centres of the receptive fields of ``output``, shape (n_rfs, d), input units."""
        sub = self._sub(output)
        cfg = self._config(self.n_features_in_, self.n_outputs_)
        return sub.xvec[: sub.nrf, K.X_C, :] * cfg.norm_in

    def rf_metrics(self, output: int = 0, normalised: bool = False) -> np.ndarray:
        """Distance metrics D of the fields of ``output``, shape (n_rfs, d, d).

        In input units by default (``q = (x-c)ᵀ D (x-c)`` with raw ``x``); with
        ``normalised=True`` in the model's internal units ``x / norm_in``.
        """
        sub = self._sub(output)
        D = sub.mats[: sub.nrf, K.M_D].copy()
        if normalised:
            return D
        cfg = self._config(self.n_features_in_, self.n_outputs_)
        s = 1.0 / cfg.norm_in
        return D * s[None, :, None] * s[None, None, :]

    @property
    def centers_(self) -> np.ndarray:
        """Receptive-field centres of output 0, shape (n_rfs, d) (see :meth:`rf_centers`)."""
        return self.rf_centers(0)

    @property
    def metrics_(self) -> np.ndarray:
        """Distance metrics of output 0, shape (n_rfs, d, d) (see :meth:`rf_metrics`)."""
        return self.rf_metrics(0)

    def rf_info(self, output: int = 0) -> dict[str, np.ndarray]:
        """Copies of the per-field state of ``output`` in normalised units.

        Keys: ``c`` (n, d), ``D``, ``M``, ``alpha`` (n, d, d), ``beta0`` (n,), ``beta``
        (n, d; entries beyond ``n_reg`` are 0), ``n_reg`` (n,), ``n_data`` (n,),
        ``trustworthy`` (n,) bool, ``lambda`` (n,), ``mean_x`` (n, d).
        """
        sub = self._sub(output)
        k = sub.nrf
        return {
            "c": sub.xvec[:k, K.X_C].copy(),
            "D": sub.mats[:k, K.M_D].copy(),
            "M": sub.mats[:k, K.M_M].copy(),
            "alpha": sub.mats[:k, K.M_ALPHA].copy(),
            "beta0": sub.scal[:k, K.S_BETA0].copy(),
            "beta": sub.pvec[:k, K.V_BETA].copy(),
            "n_reg": sub.nreg[:k].copy(),
            "n_data": sub.pvec[:k, K.V_NDATA, 0].copy(),
            "trustworthy": sub.scal[:k, K.S_TRUST] != 0,
            "lambda": sub.pvec[:k, K.V_LAM, 0].copy(),
            "mean_x": sub.xvec[:k, K.X_MEAN].copy(),
        }

    # ------------------------------------------------------------------ persistence
    def save(self, path) -> None:
        """Write the model (parameters and state) to an ``.npz`` file; see ``docs/lwpr.md``."""
        io.save(self, path)

    @classmethod
    def load(cls, path) -> LWPR:
        """Read a model written by :meth:`save`."""
        return io.read(path, cls)

    def __getstate__(self):
        state = self.__dict__.copy()
        for k in ("_cfg_cache", "_ws_out", *_HANDLE_KEYS):
            state.pop(k, None)
        return state


def load(path) -> LWPR:
    """Read a model written by :meth:`LWPR.save` or :func:`~mpteleop.lwpr.save`.

    Raises ``ValueError`` naming the file and the field if it is not a valid model file,
    ``OSError`` if it cannot be opened (the checks are listed in :mod:`mpteleop.lwpr.io`).
    """
    return io.read(path, LWPR)


# ---------------------------------------------------------------------- entry points
# Python calls the compiled functions through their entry points for one fixed signature:
# that skips numba's argument-type dispatch (~0.2 µs a call).  The signature makes the
# input dimension d a compile-time constant (an integer literal type), so that every loop
# over d has a known trip count; each d used is compiled once (and cached by numba).
_F64_1D = types.Array(types.float64, 1, "A")
_F64_2D = types.Array(types.float64, 2, "C")
_F64_3D = types.Array(types.float64, 3, "C")
_SIGNATURES = (
    ("update_one", (_F64_1D, types.float64, types.int64)),
    ("update_one_multi", (_F64_1D, _F64_1D, types.int64)),
    ("predict_one", (_F64_1D, types.int64)),
    ("update_batch", (_F64_2D, _F64_2D, types.int64, types.int64, types.int64, _F64_2D)),
    (
        "predict_packed",
        (_F64_2D, types.int64, types.float64, types.boolean, types.boolean)
        + (_F64_2D, _F64_2D, _F64_2D),
    ),
    ("predict_jac_packed", (_F64_2D, types.int64, types.float64, _F64_2D, _F64_3D)),
)
_ENTRIES: dict[int, tuple] = {}


def _entries(d: int) -> tuple:
    """The entry points of ``_SIGNATURES`` (in that order) for input dimension d."""
    ent = _ENTRIES.get(d)
    if ent is None:
        if getattr(numba_config, "DISABLE_JIT", False):  # interpreted: the plain functions
            ent = tuple(getattr(K, name) for name, _ in _SIGNATURES)
        else:
            lit = types.literal(d)
            ent = tuple(getattr(K, name).compile(sig + (lit,)) for name, sig in _SIGNATURES)
        _ENTRIES[d] = ent
    return ent


def _bound_update_one(model: LWPR, ent: tuple, h: int, d: int):
    """``model.update_one`` while the handle ``h`` is valid (no attribute look-ups)."""
    update = ent[0]
    slow = model._update_one_slow

    def update_one(x, y):
        try:
            # the entry point trusts dtype and ndim: it must only see 1-D float64 arrays
            code = update(x, y, h, d) if x.dtype is _F64 and x.ndim == 1 else K.CODE_CHECKED
        except (AttributeError, TypeError):  # not an array, or y not a float
            code = K.CODE_CHECKED
        if code:
            slow(code, x, y)

    update_one.__doc__ = LWPR.update_one.__doc__
    return update_one


def _bound_predict_one(model: LWPR, ent: tuple, h: int, d: int):
    """``model.predict_one`` while the handle ``h`` is valid (no attribute look-ups)."""
    predict = ent[2]
    slow = model._predict_one_slow

    def predict_one(x):
        try:
            if x.dtype is _F64 and x.ndim == 1:
                r = predict(x, h, d)
                if r == r:  # noqa: PLR0124 - not NaN, the cheapest test
                    return r
        except (AttributeError, TypeError):
            pass
        return slow(x)

    predict_one.__doc__ = LWPR.predict_one.__doc__
    return predict_one
