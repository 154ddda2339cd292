"""Compiled kernels for :mod:`mpteleop.vehicles.quadrotor` (the ``backend="fast"`` path).

Two pieces of RotorPy 3.0.0 are re-implemented here in scalar arithmetic compiled by numba,
so that a control step costs microseconds instead of the ≈0.5 ms that RotorPy's Python
code costs (see ``benchmarks/bench_quadrotor.py``):

* :func:`se3_command` — the geometric SE(3) tracking law of
  ``rotorpy.controllers.quadrotor_control.SE3Control.update`` (Lee, Leok & McClamroch
  2010), command output ``cmd_motor_speeds``;
* :func:`state_derivative` — the rigid-body, rotor and aerodynamic model of
  ``rotorpy.vehicles.multirotor.Multirotor._s_dot_fn`` (ground contact off).

Both follow RotorPy's formulas term by term; ``tests/vehicles/test_quadrotor.py`` checks
them against RotorPy on random states (motor speeds to 1e-9 rad/s, derivatives to 1e-12
relative). :func:`control_step` chains them with a fixed-step classical RK4 integrator.

Everything works on RotorPy's packed state vector, shape (20,)::

    s[0:3]   x             position, world, m
    s[3:6]   v             velocity, world, m/s
    s[6:10]  q             attitude quaternion [i, j, k, w] (body → world)
    s[10:13] w             body rates, body frame, rad/s
    s[13:16] wind          wind velocity, world, m/s (held constant: zero derivative)
    s[16:20] rotor_speeds  rad/s

and on a flat parameter vector built by :func:`pack_params` from RotorPy's own
``Multirotor`` and ``SE3Control`` objects (so the numbers are exactly RotorPy's).
The reference vector, shape (11,), is ``[x(3), x_dot(3), x_ddot(3), yaw, yaw_dot]`` — the only
flat outputs the SE(3) law uses.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Offsets into the parameter vector (see pack_params).
_MASS, _G = 0, 1
_I, _IINV = 2, 11  # 3x3 row-major each
_KP, _KD = 20, 23  # 3 each
_KPATT, _KDATT = 26, 27
_TM2F = 28  # 4x4 row-major
_KETA, _KM = 44, 45
_DIR = 46  # 4
_GEOM = 50  # 4x3 row-major
_CD = 62  # 3 (diagonal of the parasitic drag matrix)
_KDR, _KZ, _KH, _KFLAP = 65, 66, 67, 68
_TAU = 69
_WMIN, _WMAX = 70, 71
_AERO = 72
N_PARAMS = 73


def pack_params(multirotor, controller, aero: bool) -> np.ndarray:
    """Flat float64 parameter vector from a RotorPy ``Multirotor`` and ``SE3Control``.

    Parameters
    ----------
    multirotor : rotorpy.vehicles.multirotor.Multirotor
        Source of the plant parameters (mass, inertia, rotor geometry, aero coefficients).
    controller : rotorpy.controllers.quadrotor_control.SE3Control
        Source of the control gains and of the allocation matrix ``TM_to_f``.
    aero : bool
        Whether the plant model includes RotorPy's aerodynamic wrenches.

    Returns
    -------
    ndarray of shape (73,)
    """
    if multirotor.num_rotors != 4:
        raise ValueError("only 4-rotor airframes are supported (RotorPy packs 4 rotor speeds)")
    p = np.zeros(N_PARAMS)
    p[_MASS] = multirotor.mass
    p[_G] = multirotor.g
    p[_I : _I + 9] = np.asarray(multirotor.inertia, dtype=float).ravel()
    p[_IINV : _IINV + 9] = np.asarray(multirotor.inv_inertia, dtype=float).ravel()
    p[_KP : _KP + 3] = np.broadcast_to(np.asarray(controller.kp_pos, dtype=float), (3,))
    p[_KD : _KD + 3] = np.broadcast_to(np.asarray(controller.kd_pos, dtype=float), (3,))
    p[_KPATT] = controller.kp_att
    p[_KDATT] = controller.kd_att
    p[_TM2F : _TM2F + 16] = np.asarray(controller.TM_to_f, dtype=float).ravel()
    p[_KETA] = controller.k_eta
    p[_KM] = multirotor.k_m
    p[_DIR : _DIR + 4] = np.asarray(multirotor.rotor_dir, dtype=float)
    p[_GEOM : _GEOM + 12] = np.asarray(multirotor.rotor_geometry, dtype=float).ravel()
    p[_CD : _CD + 3] = np.diag(multirotor.drag_matrix)
    p[_KDR] = multirotor.k_d
    p[_KZ] = multirotor.k_z
    p[_KH] = multirotor.k_h
    p[_KFLAP] = multirotor.k_flap
    p[_TAU] = multirotor.tau_m
    p[_WMIN] = multirotor.rotor_speed_min
    p[_WMAX] = multirotor.rotor_speed_max
    p[_AERO] = 1.0 if aero else 0.0
    return p


@njit(cache=True)
def _rotation(qx, qy, qz, qw, R):
    """Rotation matrix of a quaternion [i, j, k, w], normalised first (as SciPy does)."""
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    x, y, z, w = qx / n, qy / n, qz / n, qw / n
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    R[0, 0] = x2 - y2 - z2 + w2
    R[1, 0] = 2.0 * (xy + zw)
    R[2, 0] = 2.0 * (xz - yw)
    R[0, 1] = 2.0 * (xy - zw)
    R[1, 1] = -x2 + y2 - z2 + w2
    R[2, 1] = 2.0 * (yz + xw)
    R[0, 2] = 2.0 * (xz + yw)
    R[1, 2] = 2.0 * (yz - xw)
    R[2, 2] = -x2 - y2 + z2 + w2


@njit(cache=True)
def se3_command(p, s, ref, out):
    """SE(3) tracking law of RotorPy's ``SE3Control.update``.

    Parameters
    ----------
    p : ndarray of shape (73,)
        Parameters from :func:`pack_params`.
    s : ndarray of shape (20,)
        Packed vehicle state.
    ref : ndarray of shape (11,)
        ``[x(3), x_dot(3), x_ddot(3), yaw, yaw_dot]``.
    out : ndarray of shape (8,)
        Written: ``[cmd_motor_speeds(4) rad/s, thrust N, moment(3) N·m]``. The motor speeds
        are *not* clipped (the plant clips them, as RotorPy's ``Multirotor.step`` does).
    """
    m = p[_MASS]
    # Desired force, world frame.
    F = np.empty(3)
    for i in range(3):
        ep = s[i] - ref[i]
        ev = s[3 + i] - ref[3 + i]
        F[i] = -p[_KP + i] * ep - p[_KD + i] * ev + ref[6 + i]
    F[2] += p[_G]
    for i in range(3):
        F[i] *= m

    R = np.empty((3, 3))
    _rotation(s[6], s[7], s[8], s[9], R)
    u1 = F[0] * R[0, 2] + F[1] * R[1, 2] + F[2] * R[2, 2]

    # Desired attitude: b3 along F, b1 as close as possible to the desired heading.
    nF = math.sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2])
    b3x, b3y, b3z = F[0] / nF, F[1] / nF, F[2] / nF
    c1x, c1y = math.cos(ref[9]), math.sin(ref[9])
    # b2 = normalize(b3 x c1), c1 = (c1x, c1y, 0)
    b2x = b3y * 0.0 - b3z * c1y
    b2y = b3z * c1x - b3x * 0.0
    b2z = b3x * c1y - b3y * c1x
    n2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
    b2x, b2y, b2z = b2x / n2, b2y / n2, b2z / n2
    b1x = b2y * b3z - b2z * b3y
    b1y = b2z * b3x - b2x * b3z
    b1z = b2x * b3y - b2y * b3x
    Rd = np.empty((3, 3))
    Rd[0, 0], Rd[1, 0], Rd[2, 0] = b1x, b1y, b1z
    Rd[0, 1], Rd[1, 1], Rd[2, 1] = b2x, b2y, b2z
    Rd[0, 2], Rd[1, 2], Rd[2, 2] = b3x, b3y, b3z

    # S = 0.5 (Rd^T R - R^T Rd); att_err = vee(S) = [-S12, S02, -S01]
    A = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            a = 0.0
            b = 0.0
            for k in range(3):
                a += Rd[k, i] * R[k, j]
                b += R[k, i] * Rd[k, j]
            A[i, j] = 0.5 * (a - b)
    e0, e1, e2 = -A[1, 2], A[0, 2], -A[0, 1]

    w0, w1, w2 = s[10], s[11], s[12]
    we0, we1, we2 = w0, w1, w2 - ref[10]
    kp, kd = p[_KPATT], p[_KDATT]
    t0 = -kp * e0 - kd * we0
    t1 = -kp * e1 - kd * we1
    t2 = -kp * e2 - kd * we2
    inertia = p[_I : _I + 9]
    Iw0 = inertia[0] * w0 + inertia[1] * w1 + inertia[2] * w2
    Iw1 = inertia[3] * w0 + inertia[4] * w1 + inertia[5] * w2
    Iw2 = inertia[6] * w0 + inertia[7] * w1 + inertia[8] * w2
    TM = np.empty(4)
    TM[0] = u1
    TM[1] = inertia[0] * t0 + inertia[1] * t1 + inertia[2] * t2 + (w1 * Iw2 - w2 * Iw1)
    TM[2] = inertia[3] * t0 + inertia[4] * t1 + inertia[5] * t2 + (w2 * Iw0 - w0 * Iw2)
    TM[3] = inertia[6] * t0 + inertia[7] * t1 + inertia[8] * t2 + (w0 * Iw1 - w1 * Iw0)

    keta = p[_KETA]
    for r in range(4):
        f = 0.0
        for c in range(4):
            f += p[_TM2F + 4 * r + c] * TM[c]
        sp = f / keta
        if sp >= 0.0:
            out[r] = math.sqrt(sp)
        else:
            out[r] = -math.sqrt(-sp)
    out[4] = TM[0]
    out[5] = TM[1]
    out[6] = TM[2]
    out[7] = TM[3]


@njit(cache=True)
def state_derivative(p, s, cmd, ds):
    """Time derivative of the packed state under constant commanded rotor speeds ``cmd`` (4,).

    Same model as RotorPy's ``Multirotor._s_dot_fn`` with ground contact disabled: first-order
    motors, rotor thrust and yaw torque, and when ``p[_AERO]`` is set, parasitic drag at the
    centre of mass, rotor drag (H-force), induced inflow, translational lift and flapping
    moments, all computed from the body-frame airspeed (velocity minus ``s[13:16]``).
    Writes ``ds`` (20,).
    """
    R = np.empty((3, 3))
    _rotation(s[6], s[7], s[8], s[9], R)
    aero = p[_AERO] != 0.0
    inv_tau = 1.0 / p[_TAU]

    # Kinematics.
    for i in range(3):
        ds[i] = s[3 + i]
    q0, q1, q2, q3 = s[6], s[7], s[8], s[9]
    w0, w1, w2 = s[10], s[11], s[12]
    # q_dot = 0.5 G^T w with G = [[q3, q2, -q1, -q0], [-q2, q3, q0, -q1], [q1, -q0, q3, -q2]]
    ds[6] = 0.5 * (q3 * w0 - q2 * w1 + q1 * w2)
    ds[7] = 0.5 * (q2 * w0 + q3 * w1 - q0 * w2)
    ds[8] = 0.5 * (-q1 * w0 + q0 * w1 + q3 * w2)
    ds[9] = 0.5 * (-q0 * w0 - q1 * w1 - q2 * w2)

    # Body-frame airspeed.
    dvx, dvy, dvz = s[3] - s[13], s[4] - s[14], s[5] - s[15]
    va0 = R[0, 0] * dvx + R[1, 0] * dvy + R[2, 0] * dvz
    va1 = R[0, 1] * dvx + R[1, 1] * dvy + R[2, 1] * dvz
    va2 = R[0, 2] * dvx + R[1, 2] * dvy + R[2, 2] * dvz

    keta, km, kdr, kz, kh, kflap = p[_KETA], p[_KM], p[_KDR], p[_KZ], p[_KH], p[_KFLAP]
    F0 = 0.0
    F1 = 0.0
    F2 = 0.0
    M0 = 0.0
    M1 = 0.0
    M2 = 0.0
    for k in range(4):
        om = s[16 + k]
        rx, ry, rz = p[_GEOM + 3 * k], p[_GEOM + 3 * k + 1], p[_GEOM + 3 * k + 2]
        # Rotor force (body): thrust along z, plus H-force and translational lift with aero.
        fx = 0.0
        fy = 0.0
        fz = keta * om * om
        mx = 0.0
        my = 0.0
        mz = p[_DIR + k] * km * om * om
        if aero:
            # Local airspeed at the hub: va + w x r.
            lx = va0 + (w1 * rz - w2 * ry)
            ly = va1 + (w2 * rx - w0 * rz)
            lz = va2 + (w0 * ry - w1 * rx)
            fx += -om * kdr * lx
            fy += -om * kdr * ly
            fz += -om * kz * lz + kh * (lx * lx + ly * ly)
            # Flapping moment: -k_flap * om * (l x e3) = -k_flap * om * (ly, -lx, 0).
            mx += -kflap * om * ly
            my += -kflap * om * (-lx)
        F0 += fx
        F1 += fy
        F2 += fz
        # Moment of the rotor force about the CoM: r x f.
        M0 += ry * fz - rz * fy + mx
        M1 += rz * fx - rx * fz + my
        M2 += rx * fy - ry * fx + mz
        # Motor lag.
        ds[16 + k] = inv_tau * (cmd[k] - om)
    if aero:
        nva = math.sqrt(va0 * va0 + va1 * va1 + va2 * va2)
        F0 += -nva * p[_CD] * va0
        F1 += -nva * p[_CD + 1] * va1
        F2 += -nva * p[_CD + 2] * va2

    m = p[_MASS]
    ds[3] = (R[0, 0] * F0 + R[0, 1] * F1 + R[0, 2] * F2) / m
    ds[4] = (R[1, 0] * F0 + R[1, 1] * F1 + R[1, 2] * F2) / m
    ds[5] = (-m * p[_G] + R[2, 0] * F0 + R[2, 1] * F1 + R[2, 2] * F2) / m

    inertia = p[_I : _I + 9]
    Ii = p[_IINV : _IINV + 9]
    Iw0 = inertia[0] * w0 + inertia[1] * w1 + inertia[2] * w2
    Iw1 = inertia[3] * w0 + inertia[4] * w1 + inertia[5] * w2
    Iw2 = inertia[6] * w0 + inertia[7] * w1 + inertia[8] * w2
    r0 = M0 - (w1 * Iw2 - w2 * Iw1)
    r1 = M1 - (w2 * Iw0 - w0 * Iw2)
    r2 = M2 - (w0 * Iw1 - w1 * Iw0)
    ds[10] = Ii[0] * r0 + Ii[1] * r1 + Ii[2] * r2
    ds[11] = Ii[3] * r0 + Ii[4] * r1 + Ii[5] * r2
    ds[12] = Ii[6] * r0 + Ii[7] * r1 + Ii[8] * r2
    for i in range(13, 16):
        ds[i] = 0.0


@njit(cache=True)
def rk4_integrate(p, s, cmd, h, n):
    """Advance ``s`` in place by ``n`` classical RK4 steps of length ``h`` under ``cmd``."""
    k1 = np.empty(20)
    k2 = np.empty(20)
    k3 = np.empty(20)
    k4 = np.empty(20)
    y = np.empty(20)
    for _ in range(n):
        state_derivative(p, s, cmd, k1)
        for i in range(20):
            y[i] = s[i] + 0.5 * h * k1[i]
        state_derivative(p, y, cmd, k2)
        for i in range(20):
            y[i] = s[i] + 0.5 * h * k2[i]
        state_derivative(p, y, cmd, k3)
        for i in range(20):
            y[i] = s[i] + h * k3[i]
        state_derivative(p, y, cmd, k4)
        for i in range(20):
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def finish_step(p, s, noise):
    """What RotorPy's ``Multirotor.step`` does after integrating.

    Renormalise the quaternion, add ``noise`` (4,) rad/s to the rotor speeds, clip them to
    [rotor_speed_min, rotor_speed_max].
    """
    n = math.sqrt(s[6] * s[6] + s[7] * s[7] + s[8] * s[8] + s[9] * s[9])
    for i in range(6, 10):
        s[i] /= n
    lo, hi = p[_WMIN], p[_WMAX]
    for k in range(4):
        om = s[16 + k] + noise[k]
        s[16 + k] = min(max(om, lo), hi)


@njit(cache=True)
def control_step(p, s, ref, h, n, noise, out):
    """One control period: SE(3) command at ``s``, then RK4 over ``n`` sub-steps of ``h``.

    ``s`` (20,) is advanced in place. ``out`` (8,) receives :func:`se3_command`'s output
    (unclipped motor speeds, thrust, moment). Returns ``True`` if any commanded motor speed
    was outside [rotor_speed_min, rotor_speed_max] and had to be clipped (saturation).
    """
    se3_command(p, s, ref, out)
    cmd = np.empty(4)
    lo, hi = p[_WMIN], p[_WMAX]
    saturated = False
    for k in range(4):
        c = out[k]
        if c < lo:
            c = lo
            saturated = True
        elif c > hi:
            c = hi
            saturated = True
        cmd[k] = c
    rk4_integrate(p, s, cmd, h, n)
    finish_step(p, s, noise)
    return saturated
