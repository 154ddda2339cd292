"""Compiled kernels of the fast pruning path, :meth:`mpteleop.world.Pruner.check`.

Profiling the NumPy path on the 101² (v_x, ω) pairs × 20 samples (38 ms a check): 52 % in
the evaluation of every pair's samples (about 90 sines and cosines per pair for the
quadrature of the blend), 40 % in the clearance lookup and its temporaries.

The fast path rests on one identity of the snap-continuous blend. Switched to from the
same state, a primitive's heading depends on its yaw-rate change Δω alone, and its planar
speed is ``v(t) = v_shared(t) + Δv_x·S(t/τ)``, linear in its forward-speed change Δv_x. So
its planar position at every sample is

    x(t_j) = a_j(Δω) + Δv_x · b_j(Δω),

with ``a`` and ``b`` (complex) the same quadrature of ``v_shared e^{iθ}`` and of
``S e^{iθ}`` over the same Gauss–Legendre nodes as
:func:`mpteleop.primitives._kernels.evaluate_kernel`, and after the blend the same closed
arc (its amplitude is linear in the final speed too). :func:`planar_tables` computes
``a`` and ``b`` once per yaw-rate value (W × nodes sines and cosines instead of
X × W × nodes); :func:`check_pairs` then evaluates the X × W pairs' samples as two
multiply-adds each and looks up their clearance with the formula of
:meth:`OccupancyGrid.clearance`, fused, without temporaries, and :func:`safe_pairs`
decides safety alone, sparing most lookups by a bound over boxes of cells. Positions
differ from the per-pair evaluation by rounding only (≈1e-15 m), so margins agree to far
better than 1e-9 m, except at a sample within rounding of a cell's edge, where rounding
picks the cell (and the bound of two cells differs by up to a cell): there the smaller
bound is taken (:data:`EDGE`).

Channel values and heights (:func:`channel_table`, :func:`height_table`) use the same
helper functions in the same order as the evaluation kernel, so they are equal to the bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mpteleop.primitives._kernels import _quadrature_pieces, _shared_chan, _shared_integ, _ss, _ssi


@njit(cache=True)
def channel_table(base, ages, pdel, deltas, r_sorted, tau, c, out):
    """Blended channel ``c`` (0: v_x) of switches by ``deltas`` (K,) at ``r_sorted`` (M,).

    ``out`` (K, M) as the evaluation kernel's ``command[..., c]``.
    """
    for m in range(r_sorted.shape[0]):
        r = r_sorted[m]
        shared = _shared_chan(c, r, base, ages, pdel, tau, 0)
        ss = _ss(r / tau, 0)
        for k in range(deltas.shape[0]):
            out[k, m] = shared + deltas[k] * ss * 1.0


@njit(cache=True)
def height_table(z0, base, ages, pdel, deltas, r_sorted, tau, out):
    """Heights z (K, M), m, of switches by climb-rate changes ``deltas`` (K,) at (M,) times."""
    for m in range(r_sorted.shape[0]):
        r = r_sorted[m]
        integ = _shared_integ(2, r, base, ages, pdel, tau)
        ssi = _ssi(r / tau)
        for k in range(deltas.shape[0]):
            out[k, m] = z0 + (integ + deltas[k] * tau * ssi)


@njit(cache=True)
def planar_tables(
    pos0, yaw0, base, ages, pdel, dws, r_sorted, breaks, tau, gl_x, gl_w, gs_x, gs_w, a, b
):
    """Planar positions ``a + Δv_x·b`` of switches by yaw-rate changes ``dws`` (W,).

    ``a`` and ``b`` (W, M, 2) receive the world-frame position at Δv_x = 0, m, and its
    derivative in Δv_x, s, at the sorted relative times ``r_sorted`` (M,). ``breaks`` as
    for the evaluation kernel (the largest last).
    """
    m_count = r_sorted.shape[0]
    r_end = breaks[breaks.shape[0] - 1]
    nodes, weights, first, done = _quadrature_pieces(r_sorted, breaks, tau, gl_x, gl_w, gs_x, gs_w)
    n_nodes = nodes.shape[0]
    end_piece = first.shape[0] - 1
    node_wv = np.empty(n_nodes)
    node_ws = np.empty(n_nodes)
    node_th = np.empty(n_nodes)
    node_ssi = np.empty(n_nodes)
    for n in range(n_nodes):
        u = nodes[n]
        node_wv[n] = weights[n] * _shared_chan(0, u, base, ages, pdel, tau, 0)
        node_ws[n] = weights[n] * _ss(u / tau, 0)
        node_th[n] = _shared_integ(1, u, base, ages, pdel, tau)
        node_ssi[n] = _ssi(u / tau)
    v_end_shared = _shared_chan(0, r_end, base, ages, pdel, tau, 0)
    w_end_shared = _shared_chan(1, r_end, base, ages, pdel, tau, 0)
    th_end_shared = _shared_integ(1, r_end, base, ages, pdel, tau)
    ss_end = _ss(r_end / tau, 0)
    ssi_end = _ssi(r_end / tau)
    for i in range(dws.shape[0]):
        dw = dws[i]
        dth = dw * tau
        ax = pos0[0]
        ay = pos0[1]
        bx = 0.0
        by = 0.0
        end_ax, end_ay, end_bx, end_by = ax, ay, bx, by
        w_end = w_end_shared + dw * ss_end
        th_end = yaw0 + (th_end_shared + dth * ssi_end)
        piece = 0
        for m in range(m_count):
            r = r_sorted[m]
            while piece < done[m]:
                for n in range(first[piece], first[piece + 1]):
                    th = yaw0 + (node_th[n] + dth * node_ssi[n])
                    c = math.cos(th)
                    s = math.sin(th)
                    ax += node_wv[n] * c
                    ay += node_wv[n] * s
                    bx += node_ws[n] * c
                    by += node_ws[n] * s
                piece += 1
                if piece == end_piece:
                    end_ax, end_ay, end_bx, end_by = ax, ay, bx, by
            if r <= r_end:
                a[i, m, 0] = ax
                a[i, m, 1] = ay
                b[i, m, 0] = bx
                b[i, m, 1] = by
            else:
                d = r - r_end
                half = 0.5 * w_end * d
                sinc = 1.0 if half == 0.0 else math.sin(half) / half
                gx = d * sinc * math.cos(th_end + half)
                gy = d * sinc * math.sin(th_end + half)
                a[i, m, 0] = end_ax + v_end_shared * gx
                a[i, m, 1] = end_ay + v_end_shared * gy
                b[i, m, 0] = end_bx + ss_end * gx
                b[i, m, 1] = end_by + ss_end * gy


#: A point within this many cells of a cell's edge may lie in either cell, by rounding.
EDGE = 1e-9


@njit(cache=True, inline="always")
def _bound(qx, qy, row, col, dist, res, half_diag):
    """``max(0, D(cell) − |q − centre(cell)| − r/√2)`` of one cell, m."""
    dx = qx - (col + 0.5) * res
    dy = qy - (row + 0.5) * res
    out = dist[row, col] - math.sqrt(dx * dx + dy * dy) - half_diag
    return out if out > 0.0 else 0.0


@njit(cache=True, inline="always")
def _cells(f, n):
    """The cell of grid coordinate ``f`` (cells) among ``n``, clipped, and its range.

    Returns (cell, first, last): the cells the coordinate may be in by rounding.
    """
    if not f >= 0.0:  # below the grid (or NaN, refused by the caller)
        return 0, 0, 0
    if f >= n:
        return n - 1, n - 1, n - 1
    i = min(int(f), n - 1)
    e = f - i
    lo = i - 1 if e < EDGE and i > 0 else i
    hi = i + 1 if e > 1.0 - EDGE and i + 1 < n else i
    return i, lo, hi


@njit(cache=True, inline="always")
def _clearance(qx, qy, dist, res, half_diag, width_m, height_m, unknown_blocked):
    """:meth:`OccupancyGrid.clearance` of one grid-frame point (qx, qy), m.

    The same bound, of the same cell (the offset by a square root: ``np.hypot`` guards
    against an overflow a point on a map cannot reach). A point within :data:`EDGE`
    cells of a cell edge, where rounding decides its cell (here ``q·(1/r)``, there
    ``q / r``), takes the smaller bound of the cells it may be in, and one that close to
    the grid's edge counts as outside: the bound is never above the sample path's.
    """
    h, w = dist.shape
    fx = qx * (1.0 / res)
    fy = qy * (1.0 / res)
    if unknown_blocked:
        if not (fx >= EDGE and fx < w - EDGE and fy >= EDGE and fy < h - EDGE):
            return 0.0  # outside (or NaN)
    elif not (math.isfinite(qx) and math.isfinite(qy)):
        return 0.0
    col, c_lo, c_hi = _cells(fx, w)
    row, r_lo, r_hi = _cells(fy, h)
    out = _bound(qx, qy, row, col, dist, res, half_diag)
    if c_lo != c_hi or r_lo != r_hi:
        for r in range(r_lo, r_hi + 1):
            for c in range(c_lo, c_hi + 1):
                out = min(out, _bound(qx, qy, r, c, dist, res, half_diag))
    return out


@njit(cache=True)
def check_pairs(
    qa, qb, dvs, need, margin, cmin, cend, dist, res, half_diag, width_m, height_m, unknown_blocked
):
    """Margins of the X × W (v_x, ω) pairs at M samples.

    ``qa``, ``qb`` (W, M, 2): grid-frame positions ``qa + Δv_x·qb``, m; ``dvs`` (X,)
    forward-speed changes, m/s; ``need`` (X, M) the clearance each sample needs, m;
    ``dist`` (H, W) the grid's distance field, m. Fills (X, W): ``margin`` the smallest
    ``clearance − need``, ``cmin`` the smallest clearance after the first sample (which is
    the robot's position) and ``cend`` the last sample's, m.
    """
    m_count = qa.shape[1]
    for ix in range(dvs.shape[0]):
        dv = dvs[ix]
        for iw in range(qa.shape[0]):
            low = np.inf
            cm = np.inf
            c = np.inf
            for m in range(m_count):
                qx = qa[iw, m, 0] + dv * qb[iw, m, 0]
                qy = qa[iw, m, 1] + dv * qb[iw, m, 1]
                c = _clearance(qx, qy, dist, res, half_diag, width_m, height_m, unknown_blocked)
                g = c - need[ix, m]
                if g < low:
                    low = g
                if c < cm and m > 0:
                    cm = c
            margin[ix, iw] = low
            cmin[ix, iw] = cm
            cend[ix, iw] = c


#: Neighbouring forward speeds whose samples share one box in :func:`safe_pairs`.
CHUNK = 13
#: Consecutive samples that share one box in :func:`safe_pairs`.
BLOCK = 5


@njit(cache=True)
def safe_pairs(qa, qb, dvs, need, safe, dist, res, half_diag, width_m, height_m, unknown_blocked):
    """Whether each of the X × W pairs of :func:`check_pairs` has a margin ≥ 0, (X, W).

    The same decision as ``margin >= 0``, made cheaply where it can be. For each yaw
    rate, each run of :data:`CHUNK` neighbouring forward speeds (sorted) and each block of
    :data:`BLOCK` samples, a box of the grid holds all their sample points (positions are
    linear in Δv_x, so the box of the run's two ends holds them; padded by a cell). A
    block's samples of a pair need no lookup when its largest need there is below the
    smallest distance in the box less ``2·r/√2`` (the bound's offset from its cell's
    distance is at most that) and 1e-9 m of rounding. The other samples are checked one by
    one, the last (farthest) first, up to the pair's first failing sample.
    """
    n_x = dvs.shape[0]
    m_count = qa.shape[1]
    h, w = dist.shape
    inv_res = 1.0 / res
    slack = 2.0 * half_diag + 1e-9
    n_b = (m_count + BLOCK - 1) // BLOCK
    need_max = np.empty((n_x, n_b))
    for ix in range(n_x):
        for bb in range(n_b):
            v = -np.inf
            for m in range(bb * BLOCK, min((bb + 1) * BLOCK, m_count)):
                v = max(v, need[ix, m])
            need_max[ix, bb] = v
    low = np.empty(n_b)
    for iw in range(qa.shape[0]):
        for i0 in range(0, n_x, CHUNK):
            i1 = min(i0 + CHUNK, n_x)
            for bb in range(n_b):
                m0 = bb * BLOCK
                m1 = min(m0 + BLOCK, m_count)
                x_lo = np.inf
                x_hi = -np.inf
                y_lo = np.inf
                y_hi = -np.inf
                for m in range(m0, m1):
                    for dv in (dvs[i0], dvs[i1 - 1]):
                        qx = qa[iw, m, 0] + dv * qb[iw, m, 0]
                        qy = qa[iw, m, 1] + dv * qb[iw, m, 1]
                        x_lo = min(x_lo, qx)
                        x_hi = max(x_hi, qx)
                        y_lo = min(y_lo, qy)
                        y_hi = max(y_hi, qy)
                lb = -np.inf
                if x_lo >= 0.0 and x_hi < width_m and y_lo >= 0.0 and y_hi < height_m:
                    c0 = max(int(x_lo * inv_res) - 1, 0)
                    c1 = min(int(x_hi * inv_res) + 1, w - 1)
                    r0 = max(int(y_lo * inv_res) - 1, 0)
                    r1 = min(int(y_hi * inv_res) + 1, h - 1)
                    if (c1 - c0 + 1) * (r1 - r0 + 1) <= 2 * (i1 - i0) * (m1 - m0):
                        lb = np.inf
                        for row in range(r0, r1 + 1):
                            for col in range(c0, c1 + 1):
                                lb = min(lb, dist[row, col])
                low[bb] = lb - slack
            for ix in range(i0, i1):
                dv = dvs[ix]
                ok = True
                for bb in range(n_b - 1, -1, -1):
                    if low[bb] >= need_max[ix, bb]:
                        continue
                    m0 = bb * BLOCK
                    m1 = min(m0 + BLOCK, m_count)
                    for m in range(m1 - 1, m0 - 1, -1):
                        qx = qa[iw, m, 0] + dv * qb[iw, m, 0]
                        qy = qa[iw, m, 1] + dv * qb[iw, m, 1]
                        c = _clearance(
                            qx, qy, dist, res, half_diag, width_m, height_m, unknown_blocked
                        )
                        if c - need[ix, m] < 0.0:
                            ok = False
                            break
                    if not ok:
                        break
                safe[ix, iw] = ok
