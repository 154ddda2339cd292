"""Tests of the RotorPy quadrotor vehicle (mpteleop.vehicles.quadrotor)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("rotorpy")

from rotorpy.controllers.quadrotor_control import SE3Control  # noqa: E402
from rotorpy.vehicles.crazyflie_params import quad_params as crazyflie  # noqa: E402
from rotorpy.vehicles.hummingbird_params import quad_params as hummingbird  # noqa: E402
from rotorpy.vehicles.multirotor import Multirotor  # noqa: E402

from mpteleop.vehicles import (  # noqa: E402
    KinematicVehicle,
    Vehicle,
    _se3,  # noqa: E402
)
from mpteleop.vehicles.quadrotor import QuadrotorConfig, QuadrotorVehicle  # noqa: E402

CTRL_DT = 0.01  # 100 Hz
STEP_DT = 0.1  # one input tick: ten controller samples per vehicle.step call

# Tracking bounds on the r = 2 m, 0.5 m/s circle lap (crazyflie, drag on, 100 Hz, RK4),
# set from the values measured here with margin (see docs/quadrotor.md): max 0.0227 m,
# RMS 0.0174 m (steady 0.0179 m: rotor drag, which the SE(3) law does not feed forward);
# yaw within 0.0015 rad of the reference.
CIRCLE_MAX_ERR = 0.03
CIRCLE_RMS_ERR = 0.025
CIRCLE_YAW_ERR = 0.01


# --------------------------------------------------------------------------- references


def _septic(u: float) -> tuple[float, float, float, float]:
    """C3 smoothstep S(u) on [0, 1] and its first three derivatives (1, 0, 0, 0 beyond)."""
    if u >= 1.0:
        return 1.0, 0.0, 0.0, 0.0
    if u <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    s = 35 * u**4 - 84 * u**5 + 70 * u**6 - 20 * u**7
    s1 = 140 * u**3 - 420 * u**4 + 420 * u**5 - 140 * u**6
    s2 = 420 * u**2 - 1680 * u**3 + 2100 * u**4 - 840 * u**5
    s3 = 840 * u - 5040 * u**2 + 8400 * u**3 - 4200 * u**4
    return s, s1, s2, s3


class Circle:
    """Counter-clockwise circle in a horizontal plane, yaw along the heading.

    The speed ramps from 0 to ``speed`` over ``ramp`` s with a C3 smoothstep, so the
    reference starts at rest (as the vehicle does) and is continuous up to snap. Analytic
    derivatives up to snap via z = r e^{iθ}.
    """

    def __init__(self, radius=2.0, speed=0.5, height=1.0, ramp=2.0):
        self.r, self.v, self.h, self.ramp = radius, speed, height, ramp
        self.w = speed / radius

    @property
    def start(self) -> tuple[np.ndarray, float]:
        return np.array([self.r, 0.0, self.h]), math.pi / 2

    @property
    def lap_time(self) -> float:
        return 2 * math.pi / self.w + self.ramp / 2

    def phase(self, t: float) -> tuple[float, float, float, float, float]:
        T, w = self.ramp, self.w
        u = t / T
        if u < 1.0:
            g = T * (7 * u**5 - 14 * u**6 + 10 * u**7 - 2.5 * u**8)
        else:
            g = t - T / 2
        s, s1, s2, s3 = _septic(u)
        return w * g, w * s, w * s1 / T, w * s2 / T**2, w * s3 / T**3

    def __call__(self, t: float) -> dict:
        th, d1, d2, d3, d4 = self.phase(t)
        z = self.r * complex(math.cos(th), math.sin(th))
        derivs = [
            z,
            1j * d1 * z,
            (1j * d2 - d1**2) * z,
            (1j * d3 - 3 * d1 * d2 - 1j * d1**3) * z,
            (1j * d4 - 4 * d1 * d3 - 3 * d2**2 - 6j * d1**2 * d2 + d1**4) * z,
        ]
        vec = [np.array([c.real, c.imag, 0.0]) for c in derivs]
        vec[0][2] = self.h
        return {
            "x": vec[0],
            "x_dot": vec[1],
            "x_ddot": vec[2],
            "x_dddot": vec[3],
            "x_ddddot": vec[4],
            "yaw": th + math.pi / 2,
            "yaw_dot": d1,
            "yaw_ddot": d2,
        }


def hold(point, yaw=0.0):
    point = np.asarray(point, dtype=float)

    def ref(t):
        return {
            "x": point.copy(),
            "x_dot": np.zeros(3),
            "x_ddot": np.zeros(3),
            "x_dddot": np.zeros(3),
            "x_ddddot": np.zeros(3),
            "yaw": yaw,
            "yaw_dot": 0.0,
            "yaw_ddot": 0.0,
        }

    return ref


def fly(vehicle, reference, duration, start, yaw, dt=STEP_DT, seed=None):
    """Run ``vehicle`` on ``reference`` for ``duration`` s; states after every step."""
    states = [vehicle.reset(start, yaw, seed=seed)]
    t = 0.0
    for _ in range(int(round(duration / dt))):
        states.append(vehicle.step(t, dt, reference))
        t = states[-1].t
    return states


# --------------------------------------------------------------------------- fixtures


def test_circle_reference_derivatives_are_consistent():
    """The test reference itself: analytic derivatives match central differences."""
    c = Circle()
    h = 1e-4
    for t in (0.3, 1.0, 1.9, 2.1, 7.0):  # (crackle jumps at the ramp end, t = 2)
        ref, ahead, back = c(t), c(t + h), c(t - h)
        for k, dk in (
            ("x", "x_dot"),
            ("x_dot", "x_ddot"),
            ("x_ddot", "x_dddot"),
            ("x_dddot", "x_ddddot"),
        ):
            np.testing.assert_allclose((ahead[k] - back[k]) / (2 * h), ref[dk], atol=2e-6)
        assert (ahead["yaw"] - back["yaw"]) / (2 * h) == pytest.approx(ref["yaw_dot"], abs=1e-7)
    assert np.allclose(c(0.0)["x_dot"], 0) and np.allclose(c(0.0)["x_ddot"], 0)
    assert np.linalg.norm(c(5.0)["x_dot"]) == pytest.approx(0.5)


# --------------------------------------------------------------------------- kernels vs RotorPy


def _random_state(rng, params):
    q = rng.normal(size=4)
    return {
        "x": rng.normal(size=3),
        "v": rng.normal(size=3),
        "q": q / np.linalg.norm(q),
        "w": 3 * rng.normal(size=3),
        "wind": rng.normal(size=3),
        "rotor_speeds": rng.uniform(0.2, 1.0, 4) * params["rotor_speed_max"],
    }


@pytest.mark.parametrize("params", [crazyflie, hummingbird], ids=["crazyflie", "hummingbird"])
def test_compiled_controller_matches_rotorpy(params):
    rng = np.random.default_rng(1)
    ctl = SE3Control(params)
    p = _se3.pack_params(Multirotor(params, aero=True), ctl, True)
    out = np.empty(8)
    for _ in range(300):
        st = _random_state(rng, params)
        flat = {
            "x": rng.normal(size=3),
            "x_dot": rng.normal(size=3),
            "x_ddot": 2 * rng.normal(size=3),
            "x_dddot": np.zeros(3),
            "x_ddddot": np.zeros(3),
            "yaw": rng.uniform(-7, 7),
            "yaw_dot": rng.normal(),
            "yaw_ddot": 0.0,
        }
        expected = ctl.update(0.0, st, flat)
        ref = np.concatenate(
            [flat["x"], flat["x_dot"], flat["x_ddot"], [flat["yaw"], flat["yaw_dot"]]]
        )
        _se3.se3_command(p, Multirotor._pack_state(st), ref, out)
        np.testing.assert_allclose(out[:4], expected["cmd_motor_speeds"], rtol=0, atol=1e-9)
        assert out[4] == pytest.approx(expected["cmd_thrust"], rel=1e-12, abs=1e-15)
        np.testing.assert_allclose(out[5:], expected["cmd_moment"], rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("aero", [True, False])
@pytest.mark.parametrize("params", [crazyflie, hummingbird], ids=["crazyflie", "hummingbird"])
def test_compiled_dynamics_match_rotorpy(params, aero):
    rng = np.random.default_rng(2)
    params = dict(params, k_flap=1e-6)  # exercise the flapping term too (0 in both files)
    mr = Multirotor(params, aero=aero)
    p = _se3.pack_params(mr, SE3Control(params), aero)
    ds = np.empty(20)
    for _ in range(300):
        s = Multirotor._pack_state(_random_state(rng, params))
        s[6:10] *= rng.uniform(0.98, 1.02)  # RK stages see slightly non-unit quaternions
        cmd = rng.uniform(0, params["rotor_speed_max"], 4)
        expected = mr._s_dot_fn(0.0, s, cmd)
        _se3.state_derivative(p, s, cmd, ds)
        scale = np.maximum(np.abs(expected), 1e-6 * np.max(np.abs(expected)))
        assert np.max(np.abs(ds - expected) / scale) < 1e-10


# --------------------------------------------------------------------------- behaviour


def test_is_a_vehicle_and_reset_hovers():
    quad = QuadrotorVehicle()
    assert isinstance(quad, Vehicle)
    s = quad.reset(np.array([1.0, 2.0, 3.0]), 0.7)
    assert s.t == 0.0 and s.yaw == pytest.approx(0.7) and s.yaw_rate == 0.0
    np.testing.assert_array_equal(s.position, [1, 2, 3])
    np.testing.assert_array_equal(s.velocity, 0)
    np.testing.assert_allclose(s.extra["rotor_speeds"], quad.hover_speed)
    thrust = 4 * quad.params["k_eta"] * quad.hover_speed**2
    assert thrust == pytest.approx(quad.params["mass"] * 9.81)
    for key in (
        "q",
        "w",
        "rotor_speeds",
        "wind",
        "cmd_motor_speeds",
        "thrust",
        "saturated",
        "position_error",
    ):
        assert key in s.extra


@pytest.mark.parametrize("backend", ["fast", "rotorpy"])
def test_hover_stays_put(backend):
    quad = QuadrotorVehicle(backend=backend)
    start = np.array([0.5, -1.0, 1.0])
    states = fly(quad, hold(start, 0.3), 5.0, start, 0.3)
    drift = max(np.linalg.norm(s.position - start) for s in states)
    assert drift <= 1e-3
    assert states[-1].t == pytest.approx(5.0)
    assert states[-1].yaw == pytest.approx(0.3, abs=1e-6)


def test_circle_lap_tracking():
    """A lap of the r = 2 m, 0.5 m/s circle, drag on (crazyflie, 100 Hz, RK4)."""
    circle = Circle()
    quad = QuadrotorVehicle()  # defaults: crazyflie, drag on, 100 Hz, rk4
    states = fly(quad, circle, circle.lap_time, *circle.start)
    summary = quad.tracking_summary()
    assert summary.n_samples == round(circle.lap_time / STEP_DT) * round(STEP_DT / CTRL_DT)
    assert summary.saturated_steps == 0
    assert summary.max <= CIRCLE_MAX_ERR
    assert summary.rms <= CIRCLE_RMS_ERR
    # Back at the start after a lap; yaw is unwrapped (one full turn more).
    np.testing.assert_allclose(states[-1].position, circle(states[-1].t)["x"], atol=CIRCLE_MAX_ERR)
    assert states[-1].yaw == pytest.approx(circle(states[-1].t)["yaw"], abs=CIRCLE_YAW_ERR)
    assert states[-1].yaw > 2 * math.pi
    # The recorded errors are those of the samples.
    times, errs = quad.tracking_error()
    assert times.shape == errs.shape == (summary.n_samples,)
    assert np.max(errs) == pytest.approx(summary.max)


def test_quadrotor_agrees_with_kinematic_vehicle_on_a_lap():
    circle = Circle()
    quad, kin = QuadrotorVehicle(), KinematicVehicle()
    q_states = fly(quad, circle, circle.lap_time, *circle.start)
    k_states = fly(kin, circle, circle.lap_time, *circle.start)
    assert len(q_states) == len(k_states)
    gaps = [
        np.linalg.norm(a.position - b.position) for a, b in zip(q_states, k_states, strict=False)
    ]
    assert all(abs(a.t - b.t) < 1e-9 for a, b in zip(q_states, k_states, strict=False))
    assert max(gaps) <= CIRCLE_MAX_ERR
    yaw_gaps = [abs(a.yaw - b.yaw) for a, b in zip(q_states, k_states, strict=False)]
    assert max(yaw_gaps) <= CIRCLE_YAW_ERR


def test_fast_backend_matches_rotorpy_backend_in_closed_loop():
    circle = Circle()
    a = fly(QuadrotorVehicle(backend="fast"), circle, 4.0, *circle.start)
    b = fly(QuadrotorVehicle(backend="rotorpy"), circle, 4.0, *circle.start)
    for sa, sb in zip(a, b, strict=False):
        np.testing.assert_allclose(sa.position, sb.position, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sa.extra["q"], sb.extra["q"], rtol=0, atol=1e-9)


@pytest.mark.parametrize("backend", ["fast", "rotorpy"])
def test_rk4_agrees_with_rotorpy_solve_ivp(backend):
    """Our fixed-step RK4 vs RotorPy's own Multirotor.step (solve_ivp, its default RK45)."""
    circle = Circle(radius=1.0, speed=1.0, ramp=0.5)  # brisk: 1 m/s, 1 m/s² centripetal
    rk4 = fly(QuadrotorVehicle(backend=backend), circle, 2.0, *circle.start)
    ivp = fly(
        QuadrotorVehicle(backend="rotorpy", integrator="solve_ivp"), circle, 2.0, *circle.start
    )
    gap = max(np.linalg.norm(a.position - b.position) for a, b in zip(rk4, ivp, strict=False))
    assert gap <= 1e-6


def test_rk4_substeps_converge():
    """One RK4 step per 10 ms control period is within 1e-7 m of a 16-sub-step solution.

    Measured: 3.5e-8 m (1 step), 1.4e-10 m order with 4 sub-steps (fourth-order decay).
    """
    circle = Circle(radius=1.0, speed=1.0, ramp=0.5)
    runs = {n: fly(QuadrotorVehicle(substeps=n), circle, 2.0, *circle.start) for n in (1, 4, 16)}

    def gap(a, b):
        return max(
            np.linalg.norm(x.position - y.position) for x, y in zip(runs[a], runs[b], strict=False)
        )

    assert gap(1, 16) <= 1e-7
    assert gap(4, 16) <= gap(1, 16) / 50


def test_callable_and_held_dict_agree_for_one_period_steps():
    circle = Circle()
    a = QuadrotorVehicle()
    b = QuadrotorVehicle()
    a.reset(*circle.start)
    b.reset(*circle.start)
    t = 0.0
    for _ in range(100):
        sa = a.step(t, CTRL_DT, circle)
        sb = b.step(t, CTRL_DT, circle(t))
        t = sa.t
    np.testing.assert_array_equal(sa.position, sb.position)


def test_clock_starts_at_first_step_and_must_continue():
    quad = QuadrotorVehicle()
    quad.reset(np.zeros(3), 0.0)
    s = quad.step(12.5, STEP_DT, hold(np.zeros(3)))
    assert s.t == pytest.approx(12.6)
    s = quad.step(s.t, 0.05, hold(np.zeros(3)))
    assert s.t == pytest.approx(12.65)
    with pytest.raises(ValueError, match="clock"):
        quad.step(13.0, STEP_DT, hold(np.zeros(3)))


def test_wind_pushes_and_is_recorded():
    from rotorpy.wind.default_winds import ConstantWind

    start = np.array([0.0, 0.0, 1.0])
    quad = QuadrotorVehicle(wind=ConstantWind(2.0, 0.0, 0.0))
    states = fly(quad, hold(start), 3.0, start, 0.0)
    np.testing.assert_array_equal(states[-1].extra["wind"], [2.0, 0.0, 0.0])
    # Rotor drag pushes downwind; the PD position loop holds it at a small steady offset.
    assert states[-1].position[0] > start[0] + 1e-3
    assert np.linalg.norm(states[-1].position - start) < 0.2
    same = QuadrotorVehicle(wind=[2.0, 0.0, 0.0])
    np.testing.assert_array_equal(
        fly(same, hold(start), 3.0, start, 0.0)[-1].position, states[-1].position
    )


def test_drag_off_tracks_better_than_drag_on():
    circle = Circle()
    on, off = QuadrotorVehicle(drag=True), QuadrotorVehicle(drag=False)
    fly(on, circle, 8.0, *circle.start)
    fly(off, circle, 8.0, *circle.start)
    assert off.tracking_summary().rms < on.tracking_summary().rms


def test_saturation_is_counted_not_raised():
    start = np.zeros(3)
    quad = QuadrotorVehicle()
    fly(quad, hold([5.0, 0.0, 0.0]), 1.0, start, 0.0)  # a 5 m step: the PD demands too much
    summary = quad.tracking_summary()
    assert summary.saturated_steps > 0
    assert quad.saturation().sum() == summary.saturated_steps
    assert np.all(np.isfinite(quad.state.position))
    rs = quad.state.extra["rotor_speeds"]
    assert np.all(rs >= quad.params["rotor_speed_min"]) and np.all(
        rs <= quad.params["rotor_speed_max"]
    )


# --------------------------------------------------------------------------- determinism


def test_same_seed_same_states_with_motor_noise():
    noisy = dict(crazyflie, motor_noise_std=20.0)
    circle = Circle()
    runs = [fly(QuadrotorVehicle(noisy, seed=s), circle, 3.0, *circle.start) for s in (7, 7, 8)]
    for a, b in zip(runs[0], runs[1], strict=False):
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.extra["rotor_speeds"], b.extra["rotor_speeds"])
    assert not np.array_equal(runs[0][-1].position, runs[2][-1].position)
    # reset(seed=...) overrides the constructor seed; same seed again reproduces.
    quad = QuadrotorVehicle(noisy, seed=7)
    first = fly(quad, circle, 1.0, *circle.start, seed=3)[-1].position
    again = fly(quad, circle, 1.0, *circle.start, seed=3)[-1].position
    np.testing.assert_array_equal(first, again)


def test_deterministic_without_noise_across_instances():
    circle = Circle()
    a = fly(QuadrotorVehicle(), circle, 2.0, *circle.start)
    b = fly(QuadrotorVehicle(), circle, 2.0, *circle.start)
    for sa, sb in zip(a, b, strict=False):
        np.testing.assert_array_equal(sa.position, sb.position)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"control_rate_hz": 0.0}, "control_rate_hz"),
        ({"control_rate_hz": -100.0}, "control_rate_hz"),
        ({"control_rate_hz": float("nan")}, "control_rate_hz"),
        ({"control_rate_hz": float("inf")}, "control_rate_hz"),
        ({"integrator": "euler"}, "unknown integrator 'euler'"),
        ({"backend": "torch"}, "unknown backend"),
        ({"substeps": 0}, "substeps"),
        ({"substeps": 1.5}, "substeps"),
        ({"drag": "yes"}, "drag"),
        ({"rtol": -1.0}, "rtol"),
    ],
)
def test_config_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        QuadrotorConfig(**kwargs)
    with pytest.raises(ValueError, match=match):
        QuadrotorVehicle(**kwargs)


def test_config_is_frozen():
    cfg = QuadrotorConfig()
    with pytest.raises(AttributeError):
        cfg.control_rate_hz = 50.0  # type: ignore[misc]
    assert cfg.control_period == pytest.approx(0.01)


def test_bad_params_and_wind():
    with pytest.raises(ValueError, match="airframe"):
        QuadrotorVehicle("jumbo_jet")
    with pytest.raises(ValueError, match="lack"):
        QuadrotorVehicle({k: v for k, v in crazyflie.items() if k != "k_eta"})
    with pytest.raises(ValueError, match="wind"):
        QuadrotorVehicle(wind=[1.0, 2.0])


def test_step_before_reset():
    with pytest.raises(RuntimeError, match="reset"):
        QuadrotorVehicle().step(0.0, CTRL_DT, hold(np.zeros(3)))


@pytest.mark.parametrize("dt", [0.015, 0.0, -0.01, float("nan"), 0.005])
def test_dt_must_be_a_multiple_of_the_control_period(dt):
    quad = QuadrotorVehicle()
    quad.reset(np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="control period"):
        quad.step(0.0, dt, hold(np.zeros(3)))


def _corrupt(key, value):
    base = hold(np.zeros(3))

    def ref(t):
        r = base(t)
        if t > 0.045:  # valid for the first samples of the step, bad later
            if value is None:
                del r[key]
            else:
                r[key] = value
        return r

    return ref


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("x", np.array([0.0, np.nan, 0.0]), "non-finite values in x"),
        ("x_dot", np.array([np.inf, 0.0, 0.0]), "non-finite values in x_dot"),
        ("x_ddot", np.array([0.0, 0.0, -np.inf]), "x_ddot"),
        ("yaw", float("nan"), "yaw"),
        ("yaw_dot", float("inf"), "yaw_dot"),
        ("x_ddddot", np.array([np.nan, 0.0, 0.0]), "x_ddddot"),
        ("yaw_ddot", float("nan"), "yaw_ddot"),
        ("x", np.zeros(2), "shape"),
        ("x", 0.0, "shape"),
        ("yaw", np.zeros(3), "scalar"),
        ("x", None, "lacks x"),
        ("yaw_dot", None, "lacks yaw_dot"),
    ],
)
def test_bad_reference_raises_and_leaves_state_unchanged(key, value, match):
    quad = QuadrotorVehicle()
    quad.reset(np.zeros(3), 0.0)
    good = quad.step(0.0, STEP_DT, hold(np.zeros(3)))
    before = quad.rotorpy_state()
    n_before = quad.tracking_summary().n_samples
    with pytest.raises(ValueError, match=match):
        quad.step(good.t, STEP_DT, _corrupt(key, value))
    after = quad.rotorpy_state()
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])
    assert quad.state is good
    assert quad.tracking_summary().n_samples == n_before
    # A dict reference is checked the same way.
    with pytest.raises(ValueError, match=match):
        quad.step(good.t, STEP_DT, _corrupt(key, value)(1.0))
    # And the vehicle still works afterwards.
    assert quad.step(good.t, STEP_DT, hold(np.zeros(3))).t == pytest.approx(0.2)


def test_bad_reset_input():
    quad = QuadrotorVehicle()
    with pytest.raises(ValueError, match="shape"):
        quad.reset(np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="finite"):
        quad.reset(np.array([0.0, np.nan, 0.0]), 0.0)
    with pytest.raises(ValueError, match="finite"):
        quad.reset(np.zeros(3), float("inf"))


def test_vehicles_package_does_not_import_rotorpy():
    code = (
        "import sys, mpteleop.vehicles, mpteleop.vehicles.quadrotor; "
        "assert 'rotorpy' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_failed_step_leaves_the_noise_stream_unchanged():
    noisy = dict(crazyflie, motor_noise_std=20.0)
    start = np.zeros(3)
    a, b = QuadrotorVehicle(noisy, seed=1), QuadrotorVehicle(noisy, seed=1)
    a.reset(start, 0.0)
    b.reset(start, 0.0)

    class FailingWind:
        def update(self, t, position):
            return np.zeros(3) if t < 0.05 else np.array([np.nan, 0.0, 0.0])

    b.wind = FailingWind()
    with pytest.raises(ValueError, match="wind"):
        b.step(0.0, STEP_DT, hold(start))
    b.wind = None
    np.testing.assert_array_equal(
        a.step(0.0, STEP_DT, hold(start)).position, b.step(0.0, STEP_DT, hold(start)).position
    )
