"""Numba kernels for primitive evaluation.

Profiling: the NumPy version spent ~0.5 ms per call in small-array overhead; these fuse the
K × M loops.

All arrays are float64; see :mod:`mpteleop.primitives.kinematics` for the mathematics.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mpteleop.primitives.reference import DERIVATIVE_KEYS


@njit(cache=True, inline="always")
def _ss(s: float, order: int) -> float:
    """Septic smoothstep derivative (0 outside (0, 1) for order ≥ 1)."""
    if order == 0:
        if s <= 0.0:
            return 0.0
        if s >= 1.0:
            return 1.0
        return s**4 * (35.0 + s * (-84.0 + s * (70.0 - 20.0 * s)))
    if s <= 0.0 or s >= 1.0:
        return 0.0
    if order == 1:
        return 140.0 * s**3 * (1.0 - s) ** 3
    if order == 2:
        return s * s * (420.0 + s * (-1680.0 + s * (2100.0 - 840.0 * s)))
    if order == 3:
        return s * (840.0 + s * (-5040.0 + s * (8400.0 - 4200.0 * s)))
    return 840.0 + s * (-10080.0 + s * (25200.0 - 16800.0 * s))


@njit(cache=True, inline="always")
def _ssi(s: float) -> float:
    """Integral of the smoothstep from 0 to s."""
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return 0.5 + (s - 1.0)
    return s**5 * (7.0 + s * (-14.0 + s * (10.0 - 2.5 * s)))


@njit(cache=True, inline="always")
def _shared_chan(c, r, base, ages, pdel, tau, order):
    """Channel c, derivative ``order``, at relative time r, without the candidate's switch.

    The candidate's own term ``Δ_k S(r/τ)`` is added last, by the caller, so evaluating
    this once for all candidates gives the same floating-point result as per candidate.
    """
    scale = 1.0 / tau**order
    val = base[c] if order == 0 else 0.0
    for p in range(ages.shape[0]):
        val += pdel[p, c] * _ss((r + ages[p]) / tau, order) * scale
    return val


@njit(cache=True, inline="always")
def _shared_integ(c, r, base, ages, pdel, tau):
    """∫_0^r channel c without the candidate's switch (see :func:`_shared_chan`)."""
    val = base[c] * r
    for p in range(ages.shape[0]):
        val += pdel[p, c] * tau * (_ssi((r + ages[p]) / tau) - _ssi(ages[p] / tau))
    return val


@njit(cache=True)
def _quadrature_pieces(r_sorted, breaks, tau, gl_x, gl_w, gs_x, gs_w):
    """The transition pieces of the planar integral and their Gauss–Legendre nodes.

    The pieces run from 0 to the sample times (sorted) and the breakpoints, up to the last
    break (the end of all blending); they are the same for every candidate. Returns the
    nodes ``u`` (n,), their weights × half-length (n,), each piece's first node (pieces + 1,)
    and, per sample time, how many pieces precede it (M,).
    """
    m_count = r_sorted.shape[0]
    r_end = breaks[breaks.shape[0] - 1]
    max_pieces = m_count + breaks.shape[0] + 1
    first = np.empty(max_pieces + 1, dtype=np.int64)
    nodes = np.empty(max_pieces * max(gl_x.shape[0], gs_x.shape[0]))
    weights = np.empty_like(nodes)
    done = np.empty(m_count, dtype=np.int64)
    n_pieces = 0
    n_nodes = 0
    r_prev = 0.0
    end_done = False
    for m in range(m_count):
        r = r_sorted[m]
        target = r if r < r_end else r_end
        if not end_done:
            while r_prev < target:
                nxt = target
                for b in range(breaks.shape[0]):
                    if breaks[b] > r_prev and breaks[b] < nxt:
                        nxt = breaks[b]
                xs, ws = (gs_x, gs_w) if nxt - r_prev <= 0.125 * tau else (gl_x, gl_w)
                half = 0.5 * (nxt - r_prev)
                mid = 0.5 * (nxt + r_prev)
                first[n_pieces] = n_nodes
                for g in range(xs.shape[0]):
                    nodes[n_nodes] = mid + half * xs[g]
                    weights[n_nodes] = ws[g] * half
                    n_nodes += 1
                n_pieces += 1
                r_prev = nxt
            if r >= r_end:
                end_done = True
        done[m] = n_pieces
    first[n_pieces] = n_nodes
    return nodes[:n_nodes], weights[:n_nodes], first[: n_pieces + 1], done


@njit(cache=True)
def evaluate_kernel(
    pos0,
    yaw0,
    base,
    ages,
    pdel,
    deltas,
    r_sorted,
    breaks,
    tau,
    order,
    gl_x,
    gl_w,
    gs_x,
    gs_w,
    out_x,
    out_d,
    out_yaw,
    out_w,
    out_cmd,
):
    """Fill outputs for K candidates (``deltas`` (K, 3)) at sorted times ``r_sorted`` (M,).

    ``breaks`` (B,) relative times where a transition ends, in any order except that the
    last one must be the largest (the end of all blending); values ≤ 0 are ignored.
    ``out_d`` (4, K, M, 3) receives velocity … snap, ``out_w`` (K, M, 2) yaw rate and yaw
    acceleration. Pieces shorter than τ/8 use the short Gauss–Legendre rule ``gs_*``,
    longer ones ``gl_*``.

    Everything that does not depend on the candidate (the pieces, their nodes, the pending
    transitions' share of each channel) is computed once; each candidate adds its own
    switch term last, so the result is the same as evaluating the candidates one by one.
    """
    k_count = deltas.shape[0]
    m_count = r_sorted.shape[0]
    r_end = breaks[breaks.shape[0] - 1]
    n_der = 4 if order >= 1 else 1
    nodes, weights, first, done = _quadrature_pieces(r_sorted, breaks, tau, gl_x, gl_w, gs_x, gs_w)
    n_nodes = nodes.shape[0]
    end_piece = first.shape[0] - 1  # the end position is the sum of all pieces
    # shared terms at the quadrature nodes: speed, heading integral, switch profiles
    node_v = np.empty(n_nodes)
    node_ss = np.empty(n_nodes)
    node_th = np.empty(n_nodes)
    node_ssi = np.empty(n_nodes)
    for n in range(n_nodes):
        u = nodes[n]
        node_v[n] = _shared_chan(0, u, base, ages, pdel, tau, 0)
        node_ss[n] = _ss(u / tau, 0)
        node_th[n] = _shared_integ(1, u, base, ages, pdel, tau)
        node_ssi[n] = _ssi(u / tau)
    # shared terms at the sample times and at the end of blending
    scales = np.empty(4)
    for j in range(4):
        scales[j] = 1.0 / tau**j
    chan = np.empty((m_count, 3, 4))
    ss = np.empty((m_count, 4))
    integ = np.empty((m_count, 3))
    ssi = np.empty(m_count)
    for m in range(m_count):
        r = r_sorted[m]
        for j in range(n_der):
            ss[m, j] = _ss(r / tau, j)
            for c in range(3):
                chan[m, c, j] = _shared_chan(c, r, base, ages, pdel, tau, j)
        for c in range(3):
            integ[m, c] = _shared_integ(c, r, base, ages, pdel, tau)
        ssi[m] = _ssi(r / tau)
    v_end_shared = _shared_chan(0, r_end, base, ages, pdel, tau, 0)
    w_end_shared = _shared_chan(1, r_end, base, ages, pdel, tau, 0)
    th_end_shared = _shared_integ(1, r_end, base, ages, pdel, tau)
    ss_end = _ss(r_end / tau, 0)
    ssi_end = _ssi(r_end / tau)
    for k in range(k_count):
        dk = deltas[k]
        dv_node = dk[0]
        dth_node = dk[1] * tau
        # cumulative planar integral along the pieces
        cx = pos0[0]
        cy = pos0[1]
        end_x = cx
        end_y = cy
        piece = 0
        for m in range(m_count):
            r = r_sorted[m]
            while piece < done[m]:
                sx = 0.0
                sy = 0.0
                for n in range(first[piece], first[piece + 1]):
                    v = node_v[n] + dv_node * node_ss[n] * scales[0]
                    th = yaw0 + (node_th[n] + dth_node * node_ssi[n])
                    w = weights[n] * v
                    sx += w * math.cos(th)
                    sy += w * math.sin(th)
                cx += sx
                cy += sy
                piece += 1
                if piece == end_piece:
                    end_x, end_y = cx, cy
            if r <= r_end:
                px, py = cx, cy
            else:
                v_end = v_end_shared + dk[0] * ss_end * scales[0]
                w_end = w_end_shared + dk[1] * ss_end * scales[0]
                th_end = yaw0 + (th_end_shared + dk[1] * tau * ssi_end)
                d = r - r_end
                half = 0.5 * w_end * d
                sinc = 1.0 if half == 0.0 else math.sin(half) / half
                amp = v_end * d * sinc
                px = end_x + amp * math.cos(th_end + half)
                py = end_y + amp * math.sin(th_end + half)
            out_x[k, m, 0] = px
            out_x[k, m, 1] = py
            out_x[k, m, 2] = pos0[2] + (integ[m, 2] + dk[2] * tau * ssi[m])
            th = yaw0 + (integ[m, 1] + dk[1] * tau * ssi[m])
            out_yaw[k, m] = th
            v0 = chan[m, 0, 0] + dk[0] * ss[m, 0] * scales[0]
            w0 = chan[m, 1, 0] + dk[1] * ss[m, 0] * scales[0]
            out_cmd[k, m, 0] = v0
            out_cmd[k, m, 1] = w0
            out_cmd[k, m, 2] = chan[m, 2, 0] + dk[2] * ss[m, 0] * scales[0]
            if order >= 1:
                v1 = chan[m, 0, 1] + dk[0] * ss[m, 1] * scales[1]
                v2 = chan[m, 0, 2] + dk[0] * ss[m, 2] * scales[2]
                v3 = chan[m, 0, 3] + dk[0] * ss[m, 3] * scales[3]
                w1 = chan[m, 1, 1] + dk[1] * ss[m, 1] * scales[1]
                w2 = chan[m, 1, 2] + dk[1] * ss[m, 2] * scales[2]
                c = math.cos(th)
                s = math.sin(th)
                amps_re = (v0, v1, v2 - v0 * w0 * w0, v3 - 3.0 * v1 * w0 * w0 - 3.0 * v0 * w0 * w1)
                amps_im = (
                    0.0,
                    v0 * w0,
                    2.0 * v1 * w0 + v0 * w1,
                    3.0 * v2 * w0 + 3.0 * v1 * w1 + v0 * w2 - v0 * w0**3,
                )
                for j in range(min(order, 4)):
                    re = amps_re[j]
                    im = amps_im[j]
                    out_d[j, k, m, 0] = re * c - im * s
                    out_d[j, k, m, 1] = re * s + im * c
                    out_d[j, k, m, 2] = chan[m, 2, j] + dk[2] * ss[m, j] * scales[j]
                out_w[k, m, 0] = w0
                out_w[k, m, 1] = w1


@njit(cache=True)
def arcs_kernel(pos0, yaw0, commands, times, order, out_x, out_d, out_yaw, out_w):
    """Pure forward arcs (constant commands (K, 3)) at times (M,): Eq. (1)/(2)."""
    c0 = math.cos(yaw0)
    s0 = math.sin(yaw0)
    for k in range(commands.shape[0]):
        v = commands[k, 0]
        w = commands[k, 1]
        vz = commands[k, 2]
        for m in range(times.shape[0]):
            t = times[m]
            half = 0.5 * w * t
            ch = math.cos(half)
            sh = math.sin(half)
            sinc = 1.0 if half == 0.0 else sh / half
            # e^{i(θ0 + ωt/2)} and e^{iθ} = e^{iθ0} (e^{iωt/2})²
            cm = c0 * ch - s0 * sh
            sm = s0 * ch + c0 * sh
            c = cm * ch - sm * sh
            s = sm * ch + cm * sh
            amp = v * t * sinc
            out_x[k, m, 0] = pos0[0] + amp * cm
            out_x[k, m, 1] = pos0[1] + amp * sm
            out_x[k, m, 2] = pos0[2] + vz * t
            out_yaw[k, m] = yaw0 + w * t
            if order >= 1:
                # amplitudes v, i v ω, −v ω², −i v ω³ times e^{iθ}
                out_d[0, k, m, 0] = v * c
                out_d[0, k, m, 1] = v * s
                out_d[0, k, m, 2] = vz
                vw = v * w
                if order >= 2:
                    out_d[1, k, m, 0] = -vw * s
                    out_d[1, k, m, 1] = vw * c
                    out_d[1, k, m, 2] = 0.0
                if order >= 3:
                    out_d[2, k, m, 0] = -vw * w * c
                    out_d[2, k, m, 1] = -vw * w * s
                    out_d[2, k, m, 2] = 0.0
                if order >= 4:
                    out_d[3, k, m, 0] = vw * w * w * s
                    out_d[3, k, m, 1] = -vw * w * w * c
                    out_d[3, k, m, 2] = 0.0
                out_w[k, m, 0] = w
                out_w[k, m, 1] = 0.0


def flat_dict(x, d, yaw, w, command, order: int) -> dict:
    """Kernel outputs → the flat-output dict (RotorPy key names) up to derivative ``order``."""
    out = {"x": x, "yaw": yaw, "command": command}
    for j, key in enumerate(DERIVATIVE_KEYS[:order]):
        out[key] = d[j]
    if order >= 1:
        out["yaw_dot"] = w[..., 0]
    if order >= 2:
        out["yaw_ddot"] = w[..., 1]
    return out


def empty_outputs(k_count: int, m_count: int):
    return (
        np.empty((k_count, m_count, 3)),
        np.empty((4, k_count, m_count, 3)),
        np.empty((k_count, m_count)),
        np.empty((k_count, m_count, 2)),
        np.empty((k_count, m_count, 3)),
    )


@njit(cache=True)
def advance_kernel(
    t0, pos0, yaw0, command, pending, dt, tau, new_command, switch, gl_x, gl_w, gs_x, gs_w
):
    """The anchor ``dt`` later, optionally switching to ``new_command`` (3,) there.

    Returns (position (3,), yaw, command (3,), pending (P', 4)); see
    :func:`mpteleop.primitives.kinematics.advance`.
    """
    n_p = pending.shape[0]
    base = command.copy()
    ages = np.empty(n_p)
    pdel = np.empty((n_p, 3))
    breaks = np.empty(n_p + 1)
    for p in range(n_p):
        ages[p] = t0 - pending[p, 0]
        for c in range(3):
            pdel[p, c] = pending[p, 1 + c]
            base[c] -= pending[p, 1 + c]
        breaks[p] = tau - ages[p]
    breaks[n_p] = tau
    r = np.array([dt])
    no_switch = np.zeros((1, 3))
    x = np.empty((1, 1, 3))
    d = np.empty((4, 1, 1, 3))
    yaw = np.empty((1, 1))
    w = np.empty((1, 1, 2))
    cmd = np.empty((1, 1, 3))
    evaluate_kernel(
        pos0,
        yaw0,
        base,
        ages,
        pdel,
        no_switch,
        r,
        breaks,
        tau,
        0,
        gl_x,
        gl_w,
        gs_x,
        gs_w,
        x,
        d,
        yaw,
        w,
        cmd,
    )
    t_new = t0 + dt
    keep = 0
    for p in range(n_p):
        if pending[p, 0] > t_new - tau:
            keep += 1
    add = False
    if switch:
        for c in range(3):
            if new_command[c] != command[c]:
                add = True
    out = np.empty((keep + (1 if add else 0), 4))
    j = 0
    for p in range(n_p):
        if pending[p, 0] > t_new - tau:
            out[j] = pending[p]
            j += 1
    new_cmd = command.copy()
    if switch:
        if add:
            out[j, 0] = t_new
            for c in range(3):
                out[j, 1 + c] = new_command[c] - command[c]
        new_cmd = new_command.copy()
    return x[0, 0].copy(), yaw[0, 0], new_cmd, out
