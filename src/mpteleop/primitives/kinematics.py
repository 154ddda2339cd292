"""Closed-form kinematics of forward-arc primitives with smooth command transitions.

A forward-arc trajectory (Eq. 1 / Eq. 2) is driven by three command channels
``c = (v_x, ω, v_z)`` (m/s, rad/s, m/s): planar unicycle motion with heading = yaw, and
linear vertical motion. At a switch the target command changes; the commanded channels
then move from their current values to the new target by a septic smoothstep of
duration ``τ`` (the *transition time*)::

    c(t) = c_base + Σ_p Δ_p · S((t − t_p) / τ)

where the sum runs over the switches ``p`` still blending at ``t``. Because every term is
C³ and has ``S' ≥ 0``, ``c`` is C³ at any switch time and ``c(t)`` is a convex combination
of past targets: it never leaves the library's velocity bounds. Position derivatives up to
snap involve ``v, …, v‴`` and ``ω, …, ω″`` only, so the trajectory is snap-continuous.

Heading ``θ`` and height ``z`` are exact closed forms. Planar position is an exact closed
form (the arc, using ``sinc`` so ω → 0 is stable) once every transition has finished,
and Gauss–Legendre quadrature of ``v e^{iθ}`` on the (polynomial) transition pieces before.
Evaluation is vectorised over K candidate switches × M times.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mpteleop.primitives._kernels import (
    advance_kernel,
    empty_outputs,
    evaluate_kernel,
    flat_dict,
)
from mpteleop.primitives.reference import DERIVATIVE_KEYS
from mpteleop.primitives.smoothstep import smoothstep, smoothstep_integral

#: Gauss–Legendre nodes per transition piece; 16 nodes integrate the pieces (θ polynomial
#: of degree 8) to ≈1e-16 even for a full ω reversal in τ = 0.3 s (12 nodes: 7e-14).
QUAD_NODES = 16
_GL_X, _GL_W = np.polynomial.legendre.leggauss(QUAD_NODES)
#: Nodes for pieces shorter than τ/8 (between close sample times): 6 suffice there.
_GS_X, _GS_W = np.polynomial.legendre.leggauss(6)


@dataclass(frozen=True)
class MotionState:
    """Anchor of a forward-arc trajectory at time ``t``.

    Attributes
    ----------
    t : float
        Anchor time, s.
    position : ndarray of shape (3,)
        World position at ``t``, m.
    yaw : float
        Heading at ``t``, rad (not wrapped).
    command : ndarray of shape (3,)
        Target command ``(v_x, ω, v_z)`` the channels converge to, (m/s, rad/s, m/s).
    pending : ndarray of shape (P, 4)
        Transitions still blending at ``t``: rows ``(start_time, Δv_x, Δω, Δv_z)`` with
        ``t − τ < start_time ≤ t``. Current channel values are
        ``command − Σ Δ + Σ Δ S((t − start)/τ)``.
    """

    t: float
    position: np.ndarray
    yaw: float
    command: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pending: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))

    def __post_init__(self) -> None:
        position = np.asarray(self.position, dtype=float).reshape(3)
        command = np.asarray(self.command, dtype=float).reshape(3)
        pending = np.asarray(self.pending, dtype=float).reshape(-1, 4)
        if not np.isfinite(position.sum() + command.sum() + pending.sum() + self.yaw + self.t):
            raise ValueError("MotionState: t, position, yaw, command and pending must be finite")
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "command", command)
        object.__setattr__(self, "pending", pending)
        object.__setattr__(self, "t", float(self.t))
        object.__setattr__(self, "yaw", float(self.yaw))

    @classmethod
    def _trusted(cls, t, position, yaw, command, pending) -> MotionState:
        """Construct without validation.

        The inputs are already float arrays of the right shape, finite: produced by
        :func:`advance` from a validated state.
        """
        obj = object.__new__(cls)
        object.__setattr__(obj, "t", t)
        object.__setattr__(obj, "position", position)
        object.__setattr__(obj, "yaw", yaw)
        object.__setattr__(obj, "command", command)
        object.__setattr__(obj, "pending", pending)
        return obj

    @classmethod
    def at_rest(cls, position=(0.0, 0.0, 0.0), yaw: float = 0.0, t: float = 0.0) -> MotionState:
        """A state with zero command and nothing blending."""
        return cls(t, np.asarray(position, dtype=float), yaw)

    @classmethod
    def steady(cls, command, position=(0.0, 0.0, 0.0), yaw: float = 0.0, t: float = 0.0):
        """A state already moving on the arc of ``command`` (nothing blending)."""
        return cls(t, np.asarray(position, dtype=float), yaw, np.asarray(command, float))


def _channel_terms(state: MotionState, r: np.ndarray, tau: float, order: int) -> np.ndarray:
    """Shared (candidate-independent) channel values and derivatives.

    Returns array (order + 1, *r.shape, 3): derivative k of the channels at relative
    times ``r`` ≥ 0 s after the anchor, without any new switch.
    """
    base = state.command - state.pending[:, 1:].sum(axis=0)
    out = np.zeros((order + 1, *r.shape, 3))
    out[0] = base
    ages = state.t - state.pending[:, 0]
    for age, delta in zip(ages, state.pending[:, 1:], strict=False):
        s = (r + age) / tau
        for k in range(order + 1):
            out[k] += smoothstep(s, k)[..., None] * (delta / tau**k)
    return out


def _channel_integral(state: MotionState, r: np.ndarray, tau: float) -> np.ndarray:
    """Shared part of ``∫_0^r c`` for each channel, shape (*r.shape, 3)."""
    base = state.command - state.pending[:, 1:].sum(axis=0)
    out = r[..., None] * base
    ages = state.t - state.pending[:, 0]
    for age, delta in zip(ages, state.pending[:, 1:], strict=False):
        ramp = smoothstep_integral((r + age) / tau) - smoothstep_integral(age / tau)
        out = out + (tau * ramp)[..., None] * delta
    return out


def _validate(state: MotionState, deltas, r, tau):
    if not (np.isfinite(tau) and tau > 0):
        raise ValueError(f"transition time tau must be > 0 s, got {tau}")
    r = np.asarray(r, dtype=float)
    if r.ndim != 1:
        raise ValueError(f"times must be a 1-D array, got shape {r.shape}")
    if not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ValueError("times must be finite and >= 0 (relative to the anchor)")
    deltas = np.zeros((1, 3)) if deltas is None else np.asarray(deltas, dtype=float)
    if deltas.ndim != 2 or deltas.shape[1] != 3:
        raise ValueError(f"deltas must have shape (K, 3), got {deltas.shape}")
    if not np.all(np.isfinite(deltas)):
        raise ValueError("deltas must be finite")
    return deltas, r


def evaluate(
    state: MotionState,
    deltas: np.ndarray | None,
    r: np.ndarray,
    tau: float,
    order: int = 4,
) -> dict[str, np.ndarray]:
    """Flat outputs of K candidate switches at relative times ``r`` (M,) after the anchor.

    Candidate ``k`` switches at the anchor time to the target ``state.command + deltas[k]``
    (``deltas`` (K, 3); None means no switch, K = 1).

    Returns
    -------
    dict
        ``x`` (K, M, 3) m, ``yaw`` (K, M) rad, ``command`` (K, M, 3): the blended channels,
        and for ``order`` ≥ 1 the keys ``x_dot``, ``x_ddot``, ``x_dddot``, ``x_ddddot``
        (K, M, 3, up to ``order``), ``yaw_dot`` and ``yaw_ddot`` (K, M).
    """
    deltas, r = _validate(state, deltas, r, tau)
    if not 0 <= order <= 4:
        raise ValueError(f"order must be in 0..4, got {order}")
    return _evaluate_unchecked(state, deltas, r, float(tau), order)


#: The Gauss–Legendre rules of the evaluation kernel: long pieces (x, w), short pieces (x, w).
QUADRATURE = (_GL_X, _GL_W, _GS_X, _GS_W)


def blend_terms(state: MotionState, tau: float):
    """``state``'s blend as the evaluation kernel takes it.

    Returns the base command (3,), the ages of the pending switches (P,) s, their
    changes (P, 3) and the relative times where blends end (P + 1,) s, the largest last.
    """
    pending = state.pending
    ages = state.t - pending[:, 0]
    if pending.shape[0]:
        base = state.command - pending[:, 1:].sum(axis=0)
        breaks = np.append(tau - ages, tau)  # the kernel needs only the largest last
    else:
        base = state.command
        breaks = np.array([tau])
    return base, ages, np.ascontiguousarray(pending[:, 1:]), breaks


def _evaluate_unchecked(state, deltas, r, tau, order):
    base, ages, pdel, breaks = blend_terms(state, tau)
    sort = None
    if r.shape[0] > 1 and np.any(np.diff(r) < 0):
        sort = np.argsort(r, kind="stable")
        r = r[sort]
    x, d, yaw, w, cmd = empty_outputs(deltas.shape[0], r.shape[0])
    evaluate_kernel(
        state.position,
        state.yaw,
        base,
        ages,
        pdel,
        deltas,
        r,
        breaks,
        tau,
        order,
        _GL_X,
        _GL_W,
        _GS_X,
        _GS_W,
        x,
        d,
        yaw,
        w,
        cmd,
    )
    out = flat_dict(x, d, yaw, w, cmd, order)
    if sort is not None:
        inv = np.empty_like(sort)
        inv[sort] = np.arange(sort.size)
        out = {k: v[:, inv] for k, v in out.items()}
    return out


def evaluate_reference(
    state: MotionState,
    deltas: np.ndarray | None,
    r: np.ndarray,
    tau: float,
    order: int = 4,
) -> dict[str, np.ndarray]:
    """Pure-NumPy reference of :func:`evaluate`.

    Same contract; slower: it is the independent check of the numba kernel in the tests.
    """
    deltas, r = _validate(state, deltas, r, tau)
    if not 0 <= order <= 4:
        raise ValueError(f"order must be in 0..4, got {order}")
    n_deriv = max(order, 3)  # snap needs channel derivatives up to 3
    shared = _channel_terms(state, r, tau, n_deriv)  # (D, M, 3)
    step = np.stack([smoothstep(r / tau, k) / tau**k for k in range(n_deriv + 1)])  # (D, M)
    chan = shared[:, None] + step[:, None, :, None] * deltas[None, :, None, :]  # (D,K,M,3)

    integ = (
        _channel_integral(state, r, tau)[None]
        + (tau * smoothstep_integral(r / tau))[None, :, None] * deltas[:, None, :]
    )  # (K, M, 3)
    yaw = state.yaw + integ[..., 1]
    height = state.position[2] + integ[..., 2]
    planar = _planar_position(state, deltas, r, tau)

    k_count, m_count = deltas.shape[0], r.shape[0]
    out: dict[str, np.ndarray] = {}
    x = np.empty((k_count, m_count, 3))
    x[..., 0], x[..., 1], x[..., 2] = planar.real, planar.imag, height
    out["x"] = x
    out["yaw"] = yaw
    out["command"] = chan[0]
    if order >= 1:
        v, w, vz = (chan[:, ..., i] for i in range(3))  # each (D, K, M)
        heading = np.exp(1j * yaw)
        amps = [
            v[0],
            v[1] + 1j * v[0] * w[0],
            (v[2] - v[0] * w[0] ** 2) + 1j * (2 * v[1] * w[0] + v[0] * w[1]),
            (v[3] - 3 * v[1] * w[0] ** 2 - 3 * v[0] * w[0] * w[1])
            + 1j * (3 * v[2] * w[0] + 3 * v[1] * w[1] + v[0] * w[2] - v[0] * w[0] ** 3),
        ]
        for k, key in enumerate(DERIVATIVE_KEYS[:order]):
            d = amps[k] * heading
            arr = np.empty((k_count, m_count, 3))
            arr[..., 0], arr[..., 1], arr[..., 2] = d.real, d.imag, vz[k]
            out[key] = arr
        out["yaw_dot"] = w[0]
        if order >= 2:
            out["yaw_ddot"] = w[1]
    return out


def _arc_displacement(v: np.ndarray, w: np.ndarray, yaw0: np.ndarray, d: np.ndarray):
    """Complex planar displacement of the constant arc (v, ω) over duration d from yaw0.

    ``v d e^{i(θ0 + ωd/2)} sinc(ωd/2π)``: exact, and exactly the straight line at ω = 0.
    """
    half = 0.5 * w * d
    return v * d * np.exp(1j * (yaw0 + half)) * np.sinc(half / np.pi)


def _planar_position(state: MotionState, deltas: np.ndarray, r: np.ndarray, tau: float):
    """Complex planar position (K, M) at relative times r."""
    ages = state.t - state.pending[:, 0]
    breaks = np.unique(np.concatenate([tau - ages, [tau]]))
    breaks = breaks[breaks > 0]
    r_end = float(breaks[-1])
    z0 = complex(state.position[0], state.position[1])
    k_count = deltas.shape[0]

    # Quadrature targets: the times inside the transition window, plus its end.
    inside = r <= r_end
    r_q = np.concatenate([r[inside], [r_end]])
    edges = np.concatenate([[0.0], breaks])
    lo = edges[:-1]  # (S,)
    hi = np.clip(r_q[:, None], lo[None, :], edges[1:][None, :])  # (Q, S)
    half = 0.5 * (hi - lo[None, :])
    nodes = (lo[None, :] + half)[..., None] + half[..., None] * _GL_X  # (Q, S, G)
    weights = half[..., None] * _GL_W

    shared_v = _channel_terms(state, nodes, tau, 0)[0]  # (Q, S, G, 3)
    step = smoothstep(nodes / tau)  # (Q, S, G)
    v = shared_v[None, ..., 0] + step[None] * deltas[:, 0, None, None, None]
    integ_w = _channel_integral(state, nodes, tau)[..., 1]  # (Q, S, G)
    yaw = (
        state.yaw
        + integ_w[None]
        + (tau * smoothstep_integral(nodes / tau))[None] * deltas[:, 1, None, None, None]
    )
    z_q = z0 + np.sum(v * np.exp(1j * yaw) * weights[None], axis=(2, 3))  # (K, Q)

    out = np.empty((k_count, r.shape[0]), dtype=complex)
    out[:, inside] = z_q[:, :-1]
    if np.any(~inside):
        z_end = z_q[:, -1:]
        end = evaluate_channels_at(state, deltas, np.array([r_end]), tau)  # (K, 1, 3)
        yaw_end = state.yaw + (
            _channel_integral(state, np.array([r_end]), tau)[None, :, 1]
            + tau * smoothstep_integral(r_end / tau) * deltas[:, 1, None]
        )
        d = r[~inside][None, :] - r_end
        out[:, ~inside] = z_end + _arc_displacement(end[..., 0], end[..., 1], yaw_end, d)
    return out


def evaluate_channels_at(state: MotionState, deltas: np.ndarray, r: np.ndarray, tau: float):
    """Blended channel values (K, M, 3) of K candidate switches at relative times r."""
    shared = _channel_terms(state, r, tau, 0)[0]
    return shared[None] + smoothstep(r / tau)[None, :, None] * deltas[:, None, :]


def advance(state: MotionState, dt: float, tau: float, new_command=None) -> MotionState:
    """The anchor ``dt`` s later, optionally switching there to ``new_command`` (3,).

    Transitions that have finished by then are folded into the base command.
    """
    if not (np.isfinite(dt) and dt >= 0):
        raise ValueError(f"dt must be finite and >= 0, got {dt}")
    switch = new_command is not None
    if switch:
        new_command = np.array(new_command, dtype=float).reshape(3)
        if not np.isfinite(new_command.sum()):
            raise ValueError("new command must be finite")
    else:
        new_command = _NO_COMMAND
    position, yaw, command, pending = advance_kernel(
        state.t,
        state.position,
        state.yaw,
        state.command,
        state.pending,
        float(dt),
        float(tau),
        new_command,
        switch,
        _GL_X,
        _GL_W,
        _GS_X,
        _GS_W,
    )
    if not np.isfinite(position.sum() + yaw):
        raise ValueError("advance produced a non-finite state")
    return MotionState._trusted(state.t + float(dt), position, float(yaw), command, pending)


_NO_COMMAND = np.zeros(3)
