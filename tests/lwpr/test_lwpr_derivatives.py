"""The distance-metric derivatives of the kernel agree with finite differences."""

import numpy as np
import pytest

from mpteleop.lwpr import _kernels as K


def make_rf(d, M):
    mats = np.zeros((1, K.N_MATS, d, d))
    proj = np.zeros((1, K.N_PROJ, d, d))
    pvec = np.zeros((1, K.N_PVEC, d))
    xvec = np.zeros((1, K.N_XVEC, d))
    scal = np.zeros((1, K.N_SCAL))
    nreg = np.zeros(1, dtype=np.int64)
    init = np.stack([M.T @ M, M, np.full((d, d), 10.0)])
    fp = np.zeros(K.N_FP)
    fp[K.F_INIT_S2] = 1e-10
    fp[K.F_INIT_LAMBDA] = 0.999
    K.init_rf(0, np.zeros(d), 0.0, -1, init, mats, proj, pvec, xvec, scal, nreg, fp, d)
    # enough data for the derivative, no error statistics: dJ1/dw = 0 and no step (tm = 0)
    pvec[0, K.V_NDATA, :] = 1000.0
    pvec[0, K.V_SUMW, :] = 50.0
    pvec[0, K.V_SSS2, :] = 1.0
    return mats, pvec, xvec, scal, nreg


def w_of(M, dx):
    return np.exp(-0.5 * dx @ (M.T @ M) @ dx)


def j2_of(M, p):
    D = M.T @ M
    return p * np.sum(D * D)


@pytest.mark.parametrize("diag", [False, True])
def test_first_and_second_derivatives(diag):
    rng = np.random.default_rng(0)
    d = 3
    if diag:
        M = np.diag(rng.uniform(1.0, 3.0, d))
    else:
        M = np.triu(rng.normal(size=(d, d))) + 2.0 * np.eye(d)
    mats, pvec, xvec, scal, nreg = make_rf(d, M)
    x = rng.normal(scale=0.3, size=d)
    dx = x.copy()
    w = w_of(M, dx)
    p = 0.7
    wv = np.zeros((K.N_WV + 1, d))
    wm = np.zeros((K.N_WM, d, d))
    K._update_metric(
        0,
        x,
        w,
        -0.5 * w,
        0.25 * w,
        0.0,
        0.0,
        d,
        diag,
        True,
        p,
        1.0,
        mats,
        pvec,
        xvec,
        scal,
        nreg,
        wv,
        wm,
    )
    np.testing.assert_array_equal(mats[0, K.M_M], M)  # no step without error statistics
    wW = w / 50.0
    h = 1e-5
    for n in range(d):
        for m in range(n, n + 1) if diag else range(n, d):
            E = np.zeros((d, d))
            E[n, m] = h
            dw = (w_of(M + E, dx) - w_of(M - E, dx)) / (2 * h)
            d2w = (w_of(M + E, dx) - 2 * w + w_of(M - E, dx)) / h**2
            dj = (j2_of(M + E, p) - j2_of(M - E, p)) / (2 * h)
            d2j = (j2_of(M + E, p) - 2 * j2_of(M, p) + j2_of(M - E, p)) / h**2
            assert wm[K.WM_DWDM, n, m] == pytest.approx(dw, rel=1e-6, abs=1e-9)
            assert wm[K.WM_DDW, n, m] == pytest.approx(d2w, rel=1e-4, abs=1e-6)
            assert wm[K.WM_DJDM, n, m] == pytest.approx(wW * dj, rel=1e-6, abs=1e-9)
            assert wm[K.WM_DDJ2, n, m] == pytest.approx(d2j, rel=1e-4, abs=1e-4)
