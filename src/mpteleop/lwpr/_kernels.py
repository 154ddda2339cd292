"""Numba kernels of the LWPR estimator (private).

All receptive-field (RF) state of one output dimension ("sub-model") lives in six
preallocated arrays whose first axis is the RF slot (capacity ``K``); the first ``nrf``
slots are in use.  Coordinates are *normalised* (``x / norm_in``, ``y / norm_out``).

==========  =====================  ==========================================================
array       shape                  contents (index constants below)
==========  =====================  ==========================================================
``mats``    (K, 5, d, d)           M (upper Cholesky factor, D = MᵀM), D, alpha (learning
                                   rates), b = log(alpha) and h (meta-learning memory)
``proj``    (K, 4, d, d)           per projection r (3rd axis): SXresYres, U, P, SSXres
``pvec``    (K, 10, d)             per projection r: beta, SSs2, SSYres, H, r, sum_w,
                                   sum_e_cv2, n_data, lambda, s
``xvec``    (K, 3, d)              centre c, weighted input mean, weighted input variance
``scal``    (K, 4)                 beta0, sum_e2, SSp, trustworthy (0/1)
``nreg``    (K,) int64             number of PLS projections in use (1 … d)
==========  =====================  ==========================================================

Parameters are passed as a float vector ``fp`` and an int vector ``ip`` (indices below);
``init`` is (3, d, d): init_D, init_M, init_alpha.

The kernels implement Vijayakumar, D'Souza & Schaal (2005) with the numerical safety
heuristics of the reference C library (Klanke & Vijayakumar); see ``docs/lwpr.md``.
"""

from __future__ import annotations

import ctypes
import math
import os
import sys

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.core import config as _numba_config
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array

try:  # private numba API: only asked whether it offers the ``_nrt`` option
    from numba.core.cpu import CPUTargetOptions
except ImportError:  # pragma: no cover - numba reorganised
    CPUTargetOptions = None

# -- layout constants (module globals are compile-time constants for numba) --------------
M_M, M_D, M_ALPHA, M_B, M_H = 0, 1, 2, 3, 4
N_MATS = 5
P_SXY, P_U, P_P, P_SXR = 0, 1, 2, 3
N_PROJ = 4
V_BETA, V_SSS2, V_SSY, V_H, V_R, V_SUMW, V_SECV, V_NDATA, V_LAM, V_S = range(10)
N_PVEC = 10
X_C, X_MEAN, X_VAR = 0, 1, 2
N_XVEC = 3
S_BETA0, S_SUME2, S_SSP, S_TRUST = 0, 1, 2, 3
N_SCAL = 4

F_W_GEN, F_W_PRUNE, F_PENALTY, F_META_RATE = 0, 1, 2, 3
F_INIT_LAMBDA, F_TAU_LAMBDA, F_FINAL_LAMBDA, F_INIT_S2, F_ADD_THRESHOLD = 4, 5, 6, 7, 8
#: derived, not a parameter: the ``update_q_skip`` of the other entries (set with them)
F_Q_SKIP = 9
N_FP = 10
I_KERNEL, I_DIAG, I_META, I_UPDATE_D, I_PRUNE, I_MAX_RFS = 0, 1, 2, 3, 4, 5
N_IP = 6

KERNEL_GAUSSIAN, KERNEL_BISQUARE = 0, 1
PRUNE_WIDER, PRUNE_NARROWER = 0, 1

# scratch rows: vector workspace wv (N_WV, d), matrix workspace wm (N_WM, d, d)
WV_XMZ, WV_ECV, WV_YTAR, WV_DX, WV_OK, WV_PS, WV_XC = 0, 1, 2, 3, 4, 5, 6
N_WV = 7
WM_XRES, WM_DWDM, WM_DJDM, WM_DDW, WM_DDJ2, WM_MOLD = 0, 1, 2, 3, 4, 5
N_WM = 6

#: Minimum activation for a receptive field to be updated by a sample (reference value).
W_UPDATE_MIN = 0.001
#: Largest accepted |x / norm_in| and |y / norm_out| for training (squares must not overflow).
MAX_ABS = 1e50
#: Smallest projection variance SSs2 an update leaves (the smallest normal float64, whose
#: reciprocal is finite).  A field that keeps seeing its own mean input (s = 0) forgets its
#: variance geometrically, λ·SSs2 per sample: with λ = 0.5 it reached 0 after about 1000
#: samples (ZeroDivisionError), with λ ≥ 0.6 a subnormal whose reciprocal is inf (NaN in
#: the state).  Inactive otherwise: real variances are many orders of magnitude larger.
MIN_S2 = sys.float_info.min


def nrt_option_available() -> bool:
    """Whether this numba accepts the private ``_nrt`` compile option."""
    return CPUTargetOptions is not None and hasattr(CPUTargetOptions, "_nrt")


#: Options of the kernels that allocate nothing.  Every array they see is a view without a
#: reference count (rebuilt from the handle, see below) or an argument that the caller
#: keeps alive, so numba's reference counting (NRT) would only add calls: ~40 calls of
#: NRT_incref/decref on every call of ``_update_sub`` and ~10 per sample for
#: ``_distances``, and a heap-allocated record per array argument from Python.  A kernel
#: that allocates does not compile with these options.  ``_nrt`` is a private numba option
#: (present in 0.59–0.68); a numba without it compiles the same kernels with reference
#: counting: the same numbers, somewhat slower.
_NO_RC = (
    {"cache": True, "_nrt": False}
    if nrt_option_available() and os.environ.get("MPTELEOP_LWPR_NRT") != "1"
    else {"cache": True}
)
# error codes returned (as negative sample indices) by the validating kernels
ERR_X_NONFINITE, ERR_X_RANGE, ERR_Y_NONFINITE, ERR_Y_RANGE = -1, -2, -3, -4


@njit(cache=True)
def validate_training(X, Y, norm_in, norm_out):
    """0 if all values are finite and within ±MAX_ABS after normalisation, else an ERR_*."""
    n, d = X.shape
    n_out = Y.shape[1]
    for t in range(n):
        for i in range(d):
            v = X[t, i]
            if not math.isfinite(v):
                return ERR_X_NONFINITE
            if abs(v) > MAX_ABS * norm_in[i]:
                return ERR_X_RANGE
        for i in range(n_out):
            v = Y[t, i]
            if not math.isfinite(v):
                return ERR_Y_NONFINITE
            if abs(v) > MAX_ABS * norm_out[i]:
                return ERR_Y_RANGE
    return 0


@njit(**_NO_RC, inline="always")
def _kernel(kind, q):
    """Activation w(q) and its first two derivatives with respect to q = xcᵀ D xc."""
    if not (q < 1e300):  # also catches NaN
        return 0.0, 0.0, 0.0
    if kind == KERNEL_GAUSSIAN:
        w = math.exp(-0.5 * q)
        return w, -0.5 * w, 0.25 * w
    e = 1.0 - 0.25 * q
    if e <= 0.0:
        return 0.0, 0.0, 0.0
    return e * e, -0.5 * e, 0.125


@njit(**_NO_RC)
def _q_skip(kind, theta):
    """A q above which the activation is certainly below ``theta`` (inf if theta <= 0).

    The margin (1e-6 in q) is many orders of magnitude above the rounding errors of the
    threshold and of the kernel, so skipping the kernel for ``q > _q_skip`` changes no
    result; it saves the exp() of the many far-away fields.
    """
    if not theta > 0.0:
        return np.inf
    if kind == KERNEL_GAUSSIAN:
        return -2.0 * math.log(theta) + 1e-6
    return 4.0 * (1.0 - math.sqrt(theta)) + 1e-6


def update_q_skip(kind, w_gen, w_prune):
    """The q above which the update may skip a field (see :func:`_update_sub`).

    A field with activation below theta is not updated (``W_UPDATE_MIN``) and cannot decide
    anything: the new-field test needs max w <= w_gen, a template max w > 0.1 w_gen and
    pruning the second largest w > w_prune.  So its activation need not be computed.
    """
    q_skip = getattr(_q_skip, "py_func", _q_skip)  # (the plain function without numba)
    return q_skip(kind, min(W_UPDATE_MIN, 0.1 * w_gen, w_prune))


@njit(**_NO_RC)
def _distances(x, nrf, mats, xvec, xc, qs, diag, d):
    """``qs[k] = (x - c_k)ᵀ D_k (x - c_k)`` for the first ``nrf`` RFs (``xc`` is scratch).

    One tight loop before the per-field updates: a field's update never changes another
    field's centre or metric, so this equals computing each distance just before use.
    With ``diag`` (diagonal metrics: the off-diagonal entries are exactly zero) only the
    diagonal is read; adding the zero products would change at most the sign of a zero
    ``q``, which no activation sees.
    """
    if diag:
        for k in range(nrf):
            q = 0.0
            for i in range(d):
                v = x[i] - xvec[k, X_C, i]
                acc = 0.0
                acc += mats[k, M_D, i, i] * v
                q += v * acc
            qs[k] = q
        return
    for k in range(nrf):
        q = 0.0
        for i in range(d):
            xc[i] = x[i] - xvec[k, X_C, i]
        for i in range(d):
            acc = 0.0
            for j in range(d):
                acc += mats[k, M_D, i, j] * xc[j]
            q += xc[i] * acc
        qs[k] = q


@njit(**_NO_RC)
def init_rf(k, x, y, tmpl, init, mats, proj, pvec, xvec, scal, nreg, fp, d):
    """Initialise slot ``k`` as a new RF centred at ``x`` (d,); copy metric from ``tmpl`` ≥ 0."""
    mats[k, :, :, :] = 0.0
    proj[k, :, :, :] = 0.0
    pvec[k, :, :] = 0.0
    xvec[k, :, :] = 0.0
    scal[k, :] = 0.0
    if tmpl >= 0:
        r = nreg[tmpl]
        for i in range(d):
            for j in range(d):
                mats[k, M_D, i, j] = mats[tmpl, M_D, i, j]
                mats[k, M_M, i, j] = mats[tmpl, M_M, i, j]
                mats[k, M_ALPHA, i, j] = mats[tmpl, M_ALPHA, i, j]
        scal[k, S_BETA0] = scal[tmpl, S_BETA0]
    else:
        r = 2 if d > 1 else 1
        for i in range(d):
            for j in range(d):
                mats[k, M_D, i, j] = init[0, i, j]
                mats[k, M_M, i, j] = init[1, i, j]
                mats[k, M_ALPHA, i, j] = init[2, i, j]
        scal[k, S_BETA0] = y
    nreg[k] = r
    for i in range(d):
        xvec[k, X_C, i] = x[i]
    for j in range(r):
        pvec[k, V_SSS2, j] = fp[F_INIT_S2]
        proj[k, P_U, j, j] = 1.0
        proj[k, P_P, j, j] = 1.0
        pvec[k, V_SUMW, j] = 1e-10
        pvec[k, V_NDATA, j] = 1e-10
        pvec[k, V_LAM, j] = fp[F_INIT_LAMBDA]
    for j in range(d):
        for i in range(j + 1):
            mats[k, M_B, i, j] = math.log(mats[k, M_ALPHA, i, j] + 1e-10)


@njit(**_NO_RC)
def copy_rf(dst, src, mats, proj, pvec, xvec, scal, nreg):
    """Copy RF slot ``src`` to slot ``dst`` (element by element: no temporary array)."""
    d = mats.shape[2]
    for a in range(N_MATS):
        for i in range(d):
            for j in range(d):
                mats[dst, a, i, j] = mats[src, a, i, j]
    for a in range(N_PROJ):
        for i in range(d):
            for j in range(d):
                proj[dst, a, i, j] = proj[src, a, i, j]
    for a in range(N_PVEC):
        for i in range(d):
            pvec[dst, a, i] = pvec[src, a, i]
    for a in range(N_XVEC):
        for i in range(d):
            xvec[dst, a, i] = xvec[src, a, i]
    for a in range(N_SCAL):
        scal[dst, a] = scal[src, a]
    nreg[dst] = nreg[src]


@njit(**_NO_RC, inline="always")
def _update_regression(k, ymz, w, d, proj, pvec, scal, nreg, wv, wm):
    """Incremental PLS update of RF ``k``.

    Uses the centred input ``wv[WV_XMZ]`` and target ``ymz``; returns (local prediction
    without beta0, e_cv, e).
    """
    R = nreg[k]
    # projections with residuals (old U, P)
    for i in range(d):
        wm[WM_XRES, 0, i] = wv[WV_XMZ, i]
    for j in range(R):
        sj = 0.0
        for i in range(d):
            sj += proj[k, P_U, j, i] * wm[WM_XRES, j, i]
        pvec[k, V_S, j] = sj
        if j + 1 < R:
            for i in range(d):
                wm[WM_XRES, j + 1, i] = wm[WM_XRES, j, i] - proj[k, P_P, j, i] * sj
    # leave-one-out (pre-update) residual errors after each projection
    cum = 0.0
    for j in range(R):
        cum += pvec[k, V_BETA, j] * pvec[k, V_S, j]
        wv[WV_ECV, j] = ymz - cum
        pvec[k, V_SUMW, j] = pvec[k, V_SUMW, j] * pvec[k, V_LAM, j] + w
    wv[WV_YTAR, 0] = ymz
    for j in range(R - 1):
        wv[WV_YTAR, j + 1] = wv[WV_ECV, j]
    ws2 = 0.0
    for j in range(R):
        lam = pvec[k, V_LAM, j]
        lam_slow = 0.9 + 0.1 * lam
        wyt = w * wv[WV_YTAR, j]
        nrm = 0.0
        for i in range(d):
            v = proj[k, P_SXY, j, i] * lam_slow + wyt * wm[WM_XRES, j, i]
            proj[k, P_SXY, j, i] = v
            nrm += v * v
        if nrm > 1e-24:
            inv = 1.0 / math.sqrt(nrm)
            for i in range(d):
                proj[k, P_U, j, i] = proj[k, P_SXY, j, i] * inv
        sj = pvec[k, V_S, j]
        wsj = w * sj
        ss = lam * pvec[k, V_SSS2, j] + sj * wsj
        if ss < MIN_S2:  # safety (not in the reference): see MIN_S2
            ss = MIN_S2
        pvec[k, V_SSS2, j] = ss
        pvec[k, V_SSY, j] = lam * pvec[k, V_SSY, j] + wv[WV_YTAR, j] * wsj
        inv_ss = 1.0 / ss
        for i in range(d):
            v = lam * proj[k, P_SXR, j, i] + wsj * wm[WM_XRES, j, i]
            proj[k, P_SXR, j, i] = v
            proj[k, P_P, j, i] = v * inv_ss
        pvec[k, V_BETA, j] = pvec[k, V_SSY, j] * inv_ss
        ws2 += wsj * wsj * inv_ss
    scal[k, S_SSP] = pvec[k, V_LAM, R - 1] * scal[k, S_SSP] + ws2
    # projections with the updated U, P
    for i in range(d):
        wm[WM_XRES, 0, i] = wv[WV_XMZ, i]
    for j in range(R):
        sj = 0.0
        for i in range(d):
            sj += proj[k, P_U, j, i] * wm[WM_XRES, 0, i]
        pvec[k, V_S, j] = sj
        for i in range(d):
            wm[WM_XRES, 0, i] -= proj[k, P_P, j, i] * sj
    # the newest projection does not contribute before it has seen 2d samples
    yp = 0.0
    if pvec[k, V_NDATA, R - 1] > 2.0 * d:
        for j in range(R):
            yp += pvec[k, V_BETA, j] * pvec[k, V_S, j]
        e_cv = wv[WV_ECV, R - 1]
    else:
        for j in range(R - 1):
            yp += pvec[k, V_BETA, j] * pvec[k, V_S, j]
        e_cv = wv[WV_ECV, R - 2] if R >= 2 else ymz
    e = ymz - yp
    if pvec[k, V_NDATA, 0] * (1.0 - pvec[k, V_LAM, 0]) > 0.1:
        scal[k, S_SUME2] = scal[k, S_SUME2] * pvec[k, V_LAM, R - 1] + w * e * e
        for j in range(R):
            ej = wv[WV_ECV, j]
            pvec[k, V_SECV, j] = pvec[k, V_SECV, j] * pvec[k, V_LAM, j] + w * ej * ej
    if pvec[k, V_NDATA, 0] > 2.0 * d:
        scal[k, S_TRUST] = 1.0
    return yp, e_cv, e


@njit(**_NO_RC)
def _metric_from_cholesky(mats, k, d):
    """D = MᵀM for the upper-triangular M of RF ``k``; returns whether D is all finite."""
    finite = True
    for i in range(d):
        for j in range(i, d):
            acc = 0.0
            for m in range(i + 1):
                acc += mats[k, M_M, m, i] * mats[k, M_M, m, j]
            mats[k, M_D, i, j] = acc
            mats[k, M_D, j, i] = acc
            if not math.isfinite(acc):
                finite = False
    return finite


@njit(**_NO_RC, inline="always")
def _update_metric(
    k,
    x,
    w,
    dwdq,
    ddwdqdq,
    e_cv,
    e,
    d,
    diag,
    meta,
    penalty,
    rate,
    mats,
    pvec,
    xvec,
    scal,
    nreg,
    wv,
    wm,
):
    """Gradient step on the Cholesky factor M of RF ``k`` (optionally with meta-learning)."""
    R = nreg[k]
    lam0 = pvec[k, V_LAM, 0]
    if not pvec[k, V_NDATA, 0] * (1.0 - lam0) > 0.1:
        return
    for j in range(R):
        wv[WV_OK, j] = 1.0 if pvec[k, V_NDATA, j] * (1.0 - lam0) > 0.1 else 0.0
    e2 = e * e
    ecv2 = e_cv * e_cv
    h = 0.0
    for j in range(R):
        if wv[WV_OK, j] != 0.0:
            sj = pvec[k, V_S, j]
            h += sj * sj / pvec[k, V_SSS2, j]
    h *= w
    W = pvec[k, V_SUMW, 0]
    if R == 1 or pvec[k, V_NDATA, R - 1] > 2.0 * d:
        E = pvec[k, V_SECV, R - 1]
    else:
        E = pvec[k, V_SECV, R - 2]
    tm = scal[k, S_SUME2] / (E + 1e-10)
    tm = tm * tm
    tm = tm * tm
    if tm > 1.0:
        tm = 1.0
    dJ1dw = -E / W + ecv2
    sPse = 0.0
    for j in range(R):
        if wv[WV_OK, j] != 0.0:
            ps = pvec[k, V_S, j] / pvec[k, V_SSS2, j]
            wv[WV_PS, j] = ps
            dJ1dw -= 2.0 * e * ps * pvec[k, V_H, j] + 2.0 * ps * ps * pvec[k, V_R, j]
            sPse += pvec[k, V_S, j] * e * ps
        else:
            wv[WV_PS, j] = 0.0
    dJ1dw /= W
    wW = w / W
    for i in range(d):
        wv[WV_DX, i] = x[i] - xvec[k, X_C, i]
    # first (and for meta-learning second) derivatives w.r.t. the upper-triangular M
    for n in range(d):
        m1 = n + 1 if diag else d
        Mdx = 0.0
        if not diag:
            for i in range(n, d):
                Mdx += mats[k, M_M, n, i] * wv[WV_DX, i]
        for m in range(n, m1):
            if diag:
                dqdM = 2.0 * mats[k, M_M, n, n] * wv[WV_DX, n] * wv[WV_DX, n]
                sum_aux = mats[k, M_D, n, n] * mats[k, M_M, n, n]
                # for a diagonal metric D_mm + 2·M_nn² = 3·M_nn²
                sum_aux1 = 3.0 * mats[k, M_M, n, n] * mats[k, M_M, n, n]
                dmm = 0.0
            else:
                dqdM = 2.0 * wv[WV_DX, m] * Mdx
                sum_aux = 0.0
                sum_aux1 = mats[k, M_M, n, m] * mats[k, M_M, n, m]
                for i in range(n, d):
                    sum_aux += mats[k, M_D, i, m] * mats[k, M_M, n, i]
                    sum_aux1 += mats[k, M_M, n, i] * mats[k, M_M, n, i]
                dmm = mats[k, M_D, m, m]
            wm[WM_DWDM, n, m] = dqdM * dwdq
            wm[WM_DJDM, n, m] = wW * 4.0 * penalty * sum_aux + dJ1dw * wm[WM_DWDM, n, m]
            if meta:
                wm[WM_DDW, n, m] = ddwdqdq * dqdM * dqdM + 2.0 * dwdq * wv[WV_DX, m] * wv[WV_DX, m]
                wm[WM_DDJ2, n, m] = 4.0 * penalty * (dmm + sum_aux1)
    if meta:
        ddJ1dwdw = 2.0 * (e2 * h / w - ecv2 / W) + E / (W * W)
        for j in range(R):
            ddJ1dwdw += 4.0 * (e * wv[WV_PS, j] / W + wv[WV_PS, j] * sPse) * pvec[k, V_H, j]
        ddJ1dwdw /= W
        for n in range(d):
            m1 = n + 1 if diag else d
            for m in range(n, m1):
                dwdM = wm[WM_DWDM, n, m]
                ddJ = wW * wm[WM_DDJ2, n, m] + wm[WM_DDW, n, m] * dJ1dw + dwdM * dwdM * ddJ1dwdw
                if not (math.isfinite(ddJ) and math.isfinite(wm[WM_DJDM, n, m])):
                    continue  # safety (not in the reference): keep rates finite
                # incremental delta-bar-delta (Sutton 1992) with the reference safety limits
                aux = rate * tm * wm[WM_DJDM, n, m] * mats[k, M_H, n, m]
                if aux > 0.1:
                    aux = 0.1
                elif aux < -0.1:
                    aux = -0.1
                bb = mats[k, M_B, n, m] - aux
                if bb > 10.0:
                    bb = 10.0
                elif bb < -10.0:
                    bb = -10.0
                mats[k, M_B, n, m] = bb
                a = math.exp(bb)
                mats[k, M_ALPHA, n, m] = a
                aux = 1.0 - a * ddJ * tm
                if aux < 0.0:
                    aux = 0.0
                hv = mats[k, M_H, n, m] * aux - a * tm * wm[WM_DJDM, n, m]
                mats[k, M_H, n, m] = hv if math.isfinite(hv) else 0.0  # safety: reset the memory
    maxM = 0.0
    for n in range(d):
        m1 = n + 1 if diag else d
        for m in range(n, m1):
            wm[WM_MOLD, n, m] = mats[k, M_M, n, m]
            v = abs(mats[k, M_M, n, m])
            if v > maxM:
                maxM = v
    for n in range(d):
        m1 = n + 1 if diag else d
        for m in range(n, m1):
            delta = mats[k, M_ALPHA, n, m] * tm * wm[WM_DJDM, n, m]
            if delta > 0.1 * maxM:
                mats[k, M_ALPHA, n, m] *= 0.5
            else:
                mats[k, M_M, n, m] -= delta
    if not _metric_from_cholesky(mats, k, d):
        # safety (not in the reference): never let a non-finite metric into the state
        for n in range(d):
            m1 = n + 1 if diag else d
            for m in range(n, m1):
                mats[k, M_M, n, m] = wm[WM_MOLD, n, m]
        _metric_from_cholesky(mats, k, d)
    one_h = 1.0 - h
    if one_h > 1e-10:
        for j in range(R):
            if wv[WV_OK, j] != 0.0:
                lam = pvec[k, V_LAM, j]
                sj = pvec[k, V_S, j]
                Hn = lam * pvec[k, V_H, j] + (w / one_h) * sj * e_cv * tm
                rn = lam * pvec[k, V_R, j] + (w * w * ecv2 / one_h) * sj * sj * tm
                if math.isfinite(Hn) and math.isfinite(rn):  # safety (not in the reference)
                    pvec[k, V_H, j] = Hn
                    pvec[k, V_R, j] = rn


@njit(**_NO_RC)
def _check_add_projection(k, d, fp, proj, pvec, scal, nreg):
    R = nreg[k]
    if R >= d:
        return
    mse_r = pvec[k, V_SECV, R - 1] / pvec[k, V_SUMW, R - 1] + 1e-10
    mse_r1 = pvec[k, V_SECV, R - 2] / pvec[k, V_SUMW, R - 2] + 1e-10
    if (
        mse_r < fp[F_ADD_THRESHOLD] * mse_r1
        and pvec[k, V_NDATA, R - 1] > 0.99 * pvec[k, V_NDATA, 0]
        and pvec[k, V_NDATA, R - 1] * (1.0 - pvec[k, V_LAM, R - 1]) > 0.5
    ):
        for q in range(N_PVEC):
            pvec[k, q, R] = 0.0
        for q in range(N_PROJ):
            for i in range(d):
                proj[k, q, R, i] = 0.0
        pvec[k, V_SSS2, R] = fp[F_INIT_S2]
        proj[k, P_U, R, R] = 1.0
        proj[k, P_P, R, R] = 1.0
        pvec[k, V_SUMW, R] = 1e-10
        pvec[k, V_LAM, R] = fp[F_INIT_LAMBDA]
        nreg[k] = R + 1
        scal[k, S_SSP] = 0.0


@njit(**_NO_RC)
def _update_sub(
    X,
    Y,
    o,
    start,
    nrf,
    fp,
    ip,
    init,
    norm_in,
    norm_out,
    mats,
    proj,
    pvec,
    xvec,
    scal,
    nreg,
    counters,
    stats,
    out,
    wv,
    wm,
    qs,
    d,
):
    """Update the sub-model of output ``o`` with samples ``X[start:], Y[start:, o]`` in order.

    ``X`` (n, d) and ``Y`` (n, n_out) are in raw units and are normalised here.  Returns
    ``(t, nrf)``: ``t`` is the index of the first sample *not* processed (``n`` when done;
    smaller when a new RF is needed but all ``K`` slots are in use, in which case the caller
    grows the arrays and calls again from ``t``).  ``out[t, 0]`` receives the prediction
    for sample ``t`` made during the update (normalised units), ``out[t, 1]`` the largest
    activation (0 if all fields are below the update threshold: see ``q_skip``).
    ``counters[0]`` counts pruned RFs, ``counters[1]`` RFs not created because
    ``max_rfs`` was reached.  For ``o == 0`` the running input statistics ``stats``
    (mean (d), variance (d), count) are updated as well.  ``wv`` (N_WV + 1, d), ``wm``
    (N_WM, d, d) and ``qs`` (K,) are scratch.  ``d`` = X.shape[1], passed as an argument
    so that the entry points can make it a compile-time constant (see ``model``).
    """
    n = X.shape[0]
    K = mats.shape[0]
    max_rfs = ip[I_MAX_RFS]
    kind = ip[I_KERNEL]
    upd_D = ip[I_UPDATE_D] != 0
    tau = fp[F_TAU_LAMBDA]
    lam_f = fp[F_FINAL_LAMBDA]
    diag = ip[I_DIAG] != 0
    meta = ip[I_META] != 0
    penalty = fp[F_PENALTY] / d
    rate = fp[F_META_RATE]
    xc = wv[WV_XC]
    xmz = wv[WV_XMZ]
    x = wv[N_WV]
    nout = norm_out[o]
    q_skip = fp[F_Q_SKIP]  # fields with q > q_skip need no activation (update_q_skip)
    for t in range(start, n):
        if nrf >= K and (max_rfs < 0 or nrf < max_rfs):
            return t, nrf
        if o == 0:
            cnt = stats[2 * d]
            inv = 1.0 / (cnt + 1.0)
            for i in range(d):
                mu = (stats[i] * cnt + X[t, i]) * inv
                stats[i] = mu
                a = X[t, i] - mu
                stats[d + i] = (stats[d + i] * cnt + a * a) * inv
            stats[2 * d] = cnt + 1.0
        for i in range(d):
            x[i] = X[t, i] / norm_in[i]
        y = Y[t, o] / nout
        w_max = 0.0
        w_sec = 0.0
        i_max = -1
        i_sec = -1
        yp = 0.0
        sum_w = 0.0
        _distances(x, nrf, mats, xvec, xc, qs, diag, d)
        for k in range(nrf):
            q = qs[k]
            if q > q_skip:
                continue
            w, dwdq, ddwdqdq = _kernel(kind, q)
            if w > w_sec:
                if w > w_max:
                    w_sec = w_max
                    i_sec = i_max
                    w_max = w
                    i_max = k
                else:
                    w_sec = w
                    i_sec = k
            if w > W_UPDATE_MIN:
                # weighted means
                swl = pvec[k, V_SUMW, 0] * pvec[k, V_LAM, 0]
                inv = 1.0 / (swl + w)
                for i in range(d):
                    mx = (swl * xvec[k, X_MEAN, i] + w * x[i]) * inv
                    xvec[k, X_MEAN, i] = mx
                    xm = x[i] - mx
                    xmz[i] = xm
                    xvec[k, X_VAR, i] = (swl * xvec[k, X_VAR, i] + w * xm * xm) * inv
                b0 = (swl * scal[k, S_BETA0] + w * y) * inv
                scal[k, S_BETA0] = b0
                yk, e_cv, e = _update_regression(k, y - b0, w, d, proj, pvec, scal, nreg, wv, wm)
                if scal[k, S_TRUST] != 0.0:
                    yp += w * (yk + b0)
                    sum_w += w
                if upd_D:
                    _update_metric(
                        k,
                        x,
                        w,
                        dwdq,
                        ddwdqdq,
                        e_cv,
                        e,
                        d,
                        diag,
                        meta,
                        penalty,
                        rate,
                        mats,
                        pvec,
                        xvec,
                        scal,
                        nreg,
                        wv,
                        wm,
                    )
                _check_add_projection(k, d, fp, proj, pvec, scal, nreg)
                for j in range(nreg[k]):
                    lam = pvec[k, V_LAM, j]
                    pvec[k, V_NDATA, j] = pvec[k, V_NDATA, j] * lam + 1.0
                    pvec[k, V_LAM, j] = tau * lam + lam_f * (1.0 - tau)
        out[t, 0] = yp / sum_w if sum_w > 0.0 else 0.0
        out[t, 1] = w_max
        if w_max <= fp[F_W_GEN]:
            if max_rfs < 0 or nrf < max_rfs:
                tmpl = -1
                if i_max >= 0 and w_max > 0.1 * fp[F_W_GEN] and scal[i_max, S_TRUST] != 0.0:
                    tmpl = i_max
                init_rf(nrf, x, y, tmpl, init, mats, proj, pvec, xvec, scal, nreg, fp, d)
                nrf += 1
            else:
                counters[1] += 1
        elif w_sec > fp[F_W_PRUNE] and i_sec >= 0:
            tr_max = 0.0
            tr_sec = 0.0
            for i in range(d):
                tr_max += mats[i_max, M_D, i, i]
                tr_sec += mats[i_sec, M_D, i, i]
            if ip[I_PRUNE] == PRUNE_WIDER:
                victim = i_max if tr_max < tr_sec else i_sec
            else:
                victim = i_max if tr_max > tr_sec else i_sec
            if victim < nrf - 1:
                copy_rf(victim, nrf - 1, mats, proj, pvec, xvec, scal, nreg)
            nrf -= 1
            counters[0] += 1
    return n, nrf


@njit(**_NO_RC)
def _all_finite(X):
    n, d = X.shape
    for t in range(n):
        for i in range(d):
            if not math.isfinite(X[t, i]):
                return False
    return True


@njit(**_NO_RC)
def predict_batch(
    X,
    norm_in,
    o,
    nout,
    cutoff,
    kind,
    nrf,
    mats,
    proj,
    pvec,
    xvec,
    scal,
    nreg,
    want_conf,
    want_wmax,
    yp,
    conf,
    wmax,
    ws,
    qs,
    diag,
    d,
):
    """Predict output ``o`` at the rows of raw ``X``.

    Writes ``yp[t, o]``, (if ``want_conf``) ``conf[t, o]`` in output units (``nout`` =
    norm_out[o]) and ``wmax[t, o]`` (the largest activation if ``want_wmax``, else only of
    the fields above ``cutoff``).

    Points where no trustworthy RF is active above ``cutoff`` get ``yp = 0`` and
    ``conf = inf``.  Returns False (and writes nothing) if ``X`` is not all finite.
    ``ws`` (>= 3, d) and ``qs`` (>= nrf,) are scratch; ``diag``: the metrics are diagonal.
    """
    if not _all_finite(X):
        return False
    n = X.shape[0]
    x = ws[0]
    xc = ws[1]
    xm = ws[2]
    q_skip = np.inf if want_wmax else _q_skip(kind, cutoff)
    for t in range(n):
        for i in range(d):
            x[i] = X[t, i] / norm_in[i]
        sum_w = 0.0
        sum_wy = 0.0
        sum_wyy = 0.0
        sum_conf = 0.0
        w_max = 0.0
        _distances(x, nrf, mats, xvec, xc, qs, diag, d)
        for k in range(nrf):
            q = qs[k]
            if q > q_skip:
                continue
            w, _, _ = _kernel(kind, q)
            if w > w_max:
                w_max = w
            if w > cutoff and scal[k, S_TRUST] != 0.0:
                R = nreg[k]
                if pvec[k, V_NDATA, R - 1] <= 2.0 * d:
                    R -= 1
                for i in range(d):
                    xm[i] = x[i] - xvec[k, X_MEAN, i]
                yk = scal[k, S_BETA0]
                ss = 0.0
                for r in range(R):
                    sr = 0.0
                    for i in range(d):
                        sr += proj[k, P_U, r, i] * xm[i]
                    for i in range(d):
                        xm[i] -= proj[k, P_P, r, i] * sr
                    yk += pvec[k, V_BETA, r] * sr
                    ss += sr * sr / pvec[k, V_SSS2, r]
                sum_w += w
                sum_wy += w * yk
                if want_conf:
                    den = pvec[k, V_SUMW, R - 1] - scal[k, S_SSP]
                    sig2 = pvec[k, V_SECV, R - 1] / den * (1.0 + w * ss)
                    sum_conf += w * sig2
                    sum_wyy += w * yk * yk
        wmax[t, o] = w_max
        if sum_w > 0.0:
            m = sum_wy / sum_w
            yp[t, o] = m * nout
            if want_conf:
                c = math.sqrt(abs(sum_conf + sum_wyy - sum_wy * m)) / sum_w * nout
                conf[t, o] = c if math.isfinite(c) else np.inf
        else:
            yp[t, o] = 0.0
            if want_conf:
                conf[t, o] = np.inf
    return True


@njit(**_NO_RC)
def predict_jac_batch(
    X, norm_in, o, nout, cutoff, kind, nrf, mats, proj, pvec, xvec, scal, nreg, yp, jac, ws, Z, d
):
    """Prediction ``yp[t, o]`` and its gradient ``jac[t, o, :]`` at the rows of raw ``X``.

    The gradient is ∂y/∂x (raw units).  Returns False (and writes nothing) if ``X`` is not
    all finite.  ``ws`` (>= 8, d) and ``Z`` (d, d) are scratch.
    """
    if not _all_finite(X):
        return False
    n = X.shape[0]
    x = ws[0]
    xc = ws[1]
    xm = ws[2]
    Dx = ws[3]
    dsdx = ws[4]
    slope = ws[5]
    sum_dw = ws[6]
    sum_num = ws[7]
    for t in range(n):
        for i in range(d):
            x[i] = X[t, i] / norm_in[i]
        sum_w = 0.0
        sum_wy = 0.0
        sum_dw[:] = 0.0
        sum_num[:] = 0.0
        for k in range(nrf):
            q = 0.0
            for i in range(d):
                xc[i] = x[i] - xvec[k, X_C, i]
            for i in range(d):
                acc = 0.0
                for j in range(d):
                    acc += mats[k, M_D, i, j] * xc[j]
                Dx[i] = acc
                q += xc[i] * acc
            w, dwdq, _ = _kernel(kind, q)
            if w > cutoff and scal[k, S_TRUST] != 0.0:
                R = nreg[k]
                if pvec[k, V_NDATA, R - 1] <= 2.0 * d:
                    R -= 1
                for i in range(d):
                    xm[i] = x[i] - xvec[k, X_MEAN, i]
                    slope[i] = 0.0
                    for j in range(d):
                        Z[i, j] = 1.0 if i == j else 0.0
                yk = scal[k, S_BETA0]
                for r in range(R):
                    sr = 0.0
                    for i in range(d):
                        sr += proj[k, P_U, r, i] * xm[i]
                    # ds_r/dx = U_rᵀ Z, where Z = ∂(residual input)/∂x
                    for j in range(d):
                        acc = 0.0
                        for i in range(d):
                            acc += proj[k, P_U, r, i] * Z[i, j]
                        dsdx[j] = acc
                    for i in range(d):
                        xm[i] -= proj[k, P_P, r, i] * sr
                        for j in range(d):
                            Z[i, j] -= proj[k, P_P, r, i] * dsdx[j]
                    beta = pvec[k, V_BETA, r]
                    yk += beta * sr
                    for j in range(d):
                        slope[j] += beta * dsdx[j]
                sum_w += w
                sum_wy += w * yk
                for i in range(d):
                    dw = 2.0 * dwdq * Dx[i]
                    sum_dw[i] += dw
                    sum_num[i] += yk * dw + w * slope[i]
        if sum_w > 0.0:
            m = sum_wy / sum_w
            yp[t, o] = m * nout
            for i in range(d):
                jac[t, o, i] = (sum_num[i] - m * sum_dw[i]) / sum_w * (nout / norm_in[i])
        else:
            yp[t, o] = 0.0
            for i in range(d):
                jac[t, o, i] = 0.0
    return True


# -- packed state: one int64 "handle" array per model ------------------------------------
# Every array argument of a call from Python costs time to unbox, so the
# per-sample entry points take the input, the target and the *address* of an int64 array
# ``H`` that holds the addresses and sizes of all state arrays (built and kept alive by
# ``model.LWPR``; rebuilt whenever an array is replaced).  The arrays are rebuilt here as
# views without reference counts, which also makes passing them to the helpers free.
H_D, H_NOUT, H_FP, H_IP, H_INIT, H_NORM_IN, H_NORM_OUT, H_STATS, H_WV, H_WM, H_FS = range(11)
#: scratch of one value per RF slot (length: the largest capacity of the sub-models), and
#: a contiguous (1, d) copy of the input of the per-sample entry points
H_QS, H_XB = 11, 12
N_HDR = 13
#: per output ``o``, at ``N_HDR + o * N_HSUB``: capacity and the addresses of its arrays
HS_K, HS_MATS, HS_PROJ, HS_PVEC, HS_XVEC, HS_SCAL, HS_NREG, HS_INTS = range(8)
N_HSUB = 8
#: ``ints`` of a sub-model: number of RFs in use, pruned RFs, RFs refused by max_rfs
INT_NRF, INT_PRUNED, INT_REFUSED = 0, 1, 2
N_INTS = 3
#: float scratch ``fs`` (``fs_size(n_out)`` values): cutoff, then y (n_out), yp (n_out),
#: conf (n_out), max_w (n_out), the update's (prediction, max_w) pair
FS_CUTOFF = 0


@njit(**_NO_RC)
def fs_size(n_out):
    """Length of the float scratch array of a model with ``n_out`` outputs."""
    return 1 + 4 * n_out + 2


# return codes of the per-sample entry points (the training-value errors are ERR_*)
CODE_OK, CODE_NO_HANDLE, CODE_GROW, CODE_MULTI, CODE_BAD_SHAPE = 0, 1, 2, 3, -5
#: (Python side) the input is for the checked path: not float64, a list, several outputs
CODE_CHECKED = 4

if _numba_config.DISABLE_JIT:  # interpreted kernels (tests, benchmark): views via ctypes

    def _view(addr, shape, ctype, dtype):
        n = 1
        for s in shape:
            n *= s
        buf = (ctype * max(n, 1)).from_address(addr)
        return np.frombuffer(buf, dtype=dtype, count=n).reshape(shape)

    def _f64(addr, shape):
        return _view(int(addr), shape, ctypes.c_double, np.float64)

    def _i64(addr, shape):
        return _view(int(addr), shape, ctypes.c_int64, np.int64)

    def data_address(a):
        """Address of the data of the array ``a``."""
        return a.ctypes.data

else:

    def _view_intrinsic(dtype):
        """An intrinsic ``(addr, shape) -> C-contiguous array view`` of ``dtype``.

        The view has no reference count (no NRT meminfo): the memory belongs to arrays
        that ``model.LWPR`` keeps alive with the handle.  (numba's ``carray`` would do the
        same, but it is compiled as a function returning an array, which numba refuses
        without NRT.)
        """

        @intrinsic
        def view(typingctx, addr, shape):
            if not isinstance(addr, types.Integer) or not isinstance(shape, types.BaseTuple):
                return None
            ndim = len(shape)
            arrty = types.Array(dtype, ndim, "C")

            def codegen(context, builder, sig, args):
                intp = context.get_value_type(types.intp)
                values = cgutils.unpack_tuple(builder, args[1], ndim)
                dims = [
                    context.cast(builder, v, t, types.intp)
                    for v, t in zip(values, shape, strict=True)
                ]
                itemsize = context.get_abi_sizeof(context.get_data_type(dtype))
                strides = []
                stride = intp(itemsize)
                for dim in reversed(dims):
                    strides.append(stride)
                    stride = builder.mul(stride, dim)
                ptr = builder.inttoptr(args[0], context.get_data_type(dtype).as_pointer())
                ary = context.make_array(arrty)(context, builder)
                populate_array(
                    ary,
                    data=ptr,
                    shape=dims,
                    strides=strides[::-1],
                    itemsize=intp(itemsize),
                    meminfo=None,
                )
                return ary._getvalue()

            return arrty(addr, shape), codegen

        return view

    _f64 = _view_intrinsic(types.float64)
    _i64 = _view_intrinsic(types.int64)

    @intrinsic
    def _data_pointer(typingctx, a):
        if not isinstance(a, types.Array):
            return None

        def codegen(context, builder, sig, args):
            ary = context.make_array(sig.args[0])(context, builder, args[0])
            return builder.ptrtoint(ary.data, context.get_value_type(types.int64))

        return types.int64(a), codegen

    @njit(**_NO_RC)
    def data_address(a):
        """Address of the data of the array ``a`` (six times faster than ``a.ctypes.data``)."""
        return _data_pointer(a)


@njit(**_NO_RC, inline="always")  # (returns an array: inlined)
def _handle(h):
    """The handle array at address ``h``."""
    n_out = _i64(h, (N_HDR,))[H_NOUT]
    return _i64(h, (N_HDR + n_out * N_HSUB,))


@njit(**_NO_RC)
def _sub_arrays(H, o, d):
    """(mats, proj, pvec, xvec, scal, nreg, ints) of output ``o``."""
    b = N_HDR + o * N_HSUB
    cap = H[b + HS_K]
    return (
        _f64(H[b + HS_MATS], (cap, N_MATS, d, d)),
        _f64(H[b + HS_PROJ], (cap, N_PROJ, d, d)),
        _f64(H[b + HS_PVEC], (cap, N_PVEC, d)),
        _f64(H[b + HS_XVEC], (cap, N_XVEC, d)),
        _f64(H[b + HS_SCAL], (cap, N_SCAL)),
        _i64(H[b + HS_NREG], (cap,)),
        _i64(H[b + HS_INTS], (N_INTS,)),
    )


@njit(**_NO_RC)
def _update_packed(X, Y, o, start, H, out, d):
    n_out = H[H_NOUT]
    fp = _f64(H[H_FP], (N_FP,))
    ip = _i64(H[H_IP], (N_IP,))
    init = _f64(H[H_INIT], (3, d, d))
    norm_in = _f64(H[H_NORM_IN], (d,))
    norm_out = _f64(H[H_NORM_OUT], (n_out,))
    stats = _f64(H[H_STATS], (2 * d + 1,))
    wv = _f64(H[H_WV], (N_WV + 1, d))
    wm = _f64(H[H_WM], (N_WM, d, d))
    mats, proj, pvec, xvec, scal, nreg, ints = _sub_arrays(H, o, d)
    qs = _f64(H[H_QS], (mats.shape[0],))
    t, nrf = _update_sub(
        X,
        Y,
        o,
        start,
        ints[INT_NRF],
        fp,
        ip,
        init,
        norm_in,
        norm_out,
        mats,
        proj,
        pvec,
        xvec,
        scal,
        nreg,
        ints[INT_PRUNED:],
        stats,
        out,
        wv,
        wm,
        qs,
        d,
    )
    ints[INT_NRF] = nrf
    return t


@njit(**_NO_RC)
def update_batch(X, Y, o, start, h, out, d):
    """Update output ``o`` of the model with handle address ``h``.

    Uses the rows ``start:`` of raw ``X`` (n, d) and ``Y`` (n, n_out) (validated by the
    caller); ``out`` (n, 2) is scratch.  Returns the first row not processed (< n when the
    RF arrays of output ``o`` are full: grow them, rebuild the handle and call again).
    """
    return _update_packed(X, Y, o, start, _handle(h), out, d)


@njit(**_NO_RC)
def _check_one(x, H, Yrow):
    """Return CODE_OK if the sample is valid and every output has a free RF slot.

    ``x`` (d,) and ``Yrow`` (n_out,) are checked as training values; otherwise an error
    code is returned (nothing is changed).
    """
    d = H[H_D]
    n_out = H[H_NOUT]
    if x.shape[0] != d:
        return CODE_BAD_SHAPE
    norm_in = _f64(H[H_NORM_IN], (d,))
    norm_out = _f64(H[H_NORM_OUT], (n_out,))
    for i in range(d):
        v = x[i]
        if not math.isfinite(v):
            return ERR_X_NONFINITE
        if abs(v) > MAX_ABS * norm_in[i]:
            return ERR_X_RANGE
    for i in range(n_out):
        v = Yrow[i]
        if not math.isfinite(v):
            return ERR_Y_NONFINITE
        if abs(v) > MAX_ABS * norm_out[i]:
            return ERR_Y_RANGE
    max_rfs = _i64(H[H_IP], (N_IP,))[I_MAX_RFS]
    for o in range(n_out):
        b = N_HDR + o * N_HSUB
        nrf = _i64(H[b + HS_INTS], (N_INTS,))[INT_NRF]
        if nrf >= H[b + HS_K] and (max_rfs < 0 or nrf < max_rfs):
            return CODE_GROW
    return CODE_OK


@njit(**_NO_RC)
def _update_one_rows(x, H, fs, n_out, d):
    Y = fs[1 : 1 + n_out].reshape((1, n_out))
    out = fs[1 + 4 * n_out : 3 + 4 * n_out].reshape((1, 2))
    code = _check_one(x, H, fs[1 : 1 + n_out])
    if code != CODE_OK:
        return code
    X = _f64(H[H_XB], (1, d))
    for i in range(d):
        X[0, i] = x[i]
    for o in range(n_out):
        _update_packed(X, Y, o, 0, H, out, d)
    return CODE_OK


@njit(**_NO_RC)
def update_one(x, y, h, d):
    """Update a single-output model with one sample.

    ``x`` (d,) float64 (any strides), ``y`` a scalar; returns CODE_OK or an error code
    (then nothing has changed).
    """
    if h == 0:
        return CODE_NO_HANDLE
    H = _handle(h)
    if H[H_D] != d:
        return CODE_BAD_SHAPE
    if H[H_NOUT] != 1:
        return CODE_MULTI
    fs = _f64(H[H_FS], (fs_size(1),))
    fs[1] = y
    return _update_one_rows(x, H, fs, 1, d)


@njit(**_NO_RC)
def update_one_multi(x, y, h, d):
    """As :func:`update_one` for any number of outputs, ``y`` (n_out,) float64."""
    if h == 0:
        return CODE_NO_HANDLE
    H = _handle(h)
    n_out = H[H_NOUT]
    if y.shape[0] != n_out or H[H_D] != d:
        return CODE_BAD_SHAPE
    fs = _f64(H[H_FS], (fs_size(n_out),))
    for i in range(n_out):
        fs[1 + i] = y[i]
    return _update_one_rows(x, H, fs, n_out, d)


@njit(**_NO_RC)
def _predict_packed(X, H, cutoff, want_conf, want_wmax, yp, conf, wmax, d):
    n_out = H[H_NOUT]
    norm_in = _f64(H[H_NORM_IN], (d,))
    norm_out = _f64(H[H_NORM_OUT], (n_out,))
    ip = _i64(H[H_IP], (N_IP,))
    kind = ip[I_KERNEL]
    diag = ip[I_DIAG] != 0
    ws = _f64(H[H_WV], (N_WV + 1, d))
    for o in range(n_out):
        mats, proj, pvec, xvec, scal, nreg, ints = _sub_arrays(H, o, d)
        qs = _f64(H[H_QS], (mats.shape[0],))
        if not predict_batch(
            X,
            norm_in,
            o,
            norm_out[o],
            cutoff,
            kind,
            ints[INT_NRF],
            mats,
            proj,
            pvec,
            xvec,
            scal,
            nreg,
            want_conf,
            want_wmax,
            yp,
            conf,
            wmax,
            ws,
            qs,
            diag,
            d,
        ):
            return False
    return True


@njit(**_NO_RC)
def predict_packed(X, h, cutoff, want_conf, want_wmax, yp, conf, wmax, d):
    """:func:`predict_batch` for all outputs of the model with handle address ``h``."""
    return _predict_packed(X, _handle(h), cutoff, want_conf, want_wmax, yp, conf, wmax, d)


@njit(**_NO_RC)
def predict_jac_packed(X, h, cutoff, yp, jac, d):
    """:func:`predict_jac_batch` for all outputs of the model with handle address ``h``."""
    H = _handle(h)
    n_out = H[H_NOUT]
    norm_in = _f64(H[H_NORM_IN], (d,))
    norm_out = _f64(H[H_NORM_OUT], (n_out,))
    kind = _i64(H[H_IP], (N_IP,))[I_KERNEL]
    ws = _f64(H[H_WV], (N_WV + 1, d))
    Z = _f64(H[H_WM], (N_WM, d, d))[0]
    for o in range(n_out):
        mats, proj, pvec, xvec, scal, nreg, ints = _sub_arrays(H, o, d)
        if not predict_jac_batch(
            X,
            norm_in,
            o,
            norm_out[o],
            cutoff,
            kind,
            ints[INT_NRF],
            mats,
            proj,
            pvec,
            xvec,
            scal,
            nreg,
            yp,
            jac,
            ws,
            Z,
            d,
        ):
            return False
    return True


@njit(**_NO_RC)
def predict_one(x, h, d):
    """Predict a single-output model at one point ``x`` (d,) float64 (output units).

    Returns NaN if there is no handle, the model has several outputs, or ``x`` is not
    finite or has the wrong length.
    """
    if h == 0:
        return np.nan
    H = _handle(h)
    if H[H_NOUT] != 1 or x.shape[0] != d or H[H_D] != d:
        return np.nan
    fs = _f64(H[H_FS], (fs_size(1),))
    yp = fs[2:3].reshape((1, 1))
    wmax = fs[4:5].reshape((1, 1))
    X = _f64(H[H_XB], (1, d))
    for i in range(d):
        X[0, i] = x[i]
    if not _predict_packed(X, H, fs[FS_CUTOFF], False, False, yp, yp, wmax, d):
        return np.nan
    return yp[0, 0]
