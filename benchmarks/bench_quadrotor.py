"""Speed of the quadrotor vehicle paths, in one run, as ratios to RotorPy's own loop.

Run: ``python benchmarks/bench_quadrotor.py [--seconds 20] [--repeats 3]``

Every row flies the same reference (a circle of radius 2 m at 0.5 m/s, 1 m up, yaw along
the heading; crazyflie, drag on, controller at 100 Hz) and reports simulated seconds per
wall second (best of ``--repeats``). The reference is precomputed at the controller samples
so that only the vehicle is timed. The rows:

* ``rotorpy loop``: RotorPy's objects alone, as in ``rotorpy.simulate``: per 10 ms,
  ``SE3Control.update`` then ``Multirotor.step`` (``solve_ivp``, RK45, its defaults);
* ``QuadrotorVehicle(backend=..., integrator=...)``: our vehicle, stepped 0.1 s at a time
  (ten controller samples per call, as at the 10 Hz input rate).

It then times single calls: ``SE3Control.update`` against the compiled ``se3_command``, and
``Multirotor._s_dot_fn`` against the compiled ``state_derivative``. It checks that all
paths stay within 1e-6 m of the RotorPy loop along the flight and that the compiled calls
return RotorPy's values (benchmarks assert correctness), and exits non-zero otherwise.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time

import numpy as np

from mpteleop.vehicles.quadrotor import QuadrotorVehicle

RATE = 100.0
STEP = 0.1


def circle_reference(n: int, radius=2.0, speed=0.5, height=1.0) -> list[dict]:
    """Flat outputs at the n controller samples (constant speed from t = 0)."""
    w = speed / radius
    refs = []
    for k in range(n):
        th = w * k / RATE
        c, s = math.cos(th), math.sin(th)
        refs.append(
            {
                "x": np.array([radius * c, radius * s, height]),
                "x_dot": np.array([-radius * w * s, radius * w * c, 0.0]),
                "x_ddot": np.array([-radius * w * w * c, -radius * w * w * s, 0.0]),
                "x_dddot": np.array([radius * w**3 * s, -radius * w**3 * c, 0.0]),
                "x_ddddot": np.array([radius * w**4 * c, radius * w**4 * s, 0.0]),
                "yaw": th + math.pi / 2,
                "yaw_dot": w,
                "yaw_ddot": 0.0,
            }
        )
    return refs


def run_rotorpy_loop(refs: list[dict]) -> tuple[float, np.ndarray]:
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    hover = math.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"]))
    state = {
        "x": refs[0]["x"].copy(),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, hover),
    }
    vehicle = Multirotor(quad_params, initial_state=state, aero=True)
    controller = SE3Control(quad_params)
    every = int(round(STEP * RATE))
    track = []
    t0 = time.perf_counter()
    for k, ref in enumerate(refs):
        control = controller.update(k / RATE, state, ref)
        state = vehicle.step(state, control, 1.0 / RATE)
        if (k + 1) % every == 0:
            track.append(state["x"])
    return time.perf_counter() - t0, np.array(track)


def run_vehicle(refs: list[dict], **kwargs) -> tuple[float, np.ndarray]:
    vehicle = QuadrotorVehicle(**kwargs)
    vehicle.reset(refs[0]["x"], refs[0]["yaw"])

    def reference(t: float) -> dict:
        return refs[int(round(t * RATE))]

    n_steps = int(round(len(refs) / (STEP * RATE)))
    track = []
    t = 0.0
    t0 = time.perf_counter()
    for _ in range(n_steps):
        state = vehicle.step(t, STEP, reference)
        t = state.t
        track.append(state.position)
    return time.perf_counter() - t0, np.array(track)


def per_call_us(fn, n: int) -> float:
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--seconds", type=float, default=20.0, help="simulated seconds per flight (default 20)"
    )
    parser.add_argument(
        "--repeats", type=int, default=3, help="flights per row; best is reported (default 3)"
    )
    args = parser.parse_args(argv)
    n = int(round(args.seconds * RATE / (STEP * RATE))) * int(round(STEP * RATE))
    sim_s = n / RATE
    refs = circle_reference(n)

    print(
        f"# quadrotor benchmark: {sim_s:g} s circle flights, crazyflie, drag on, "
        f"{RATE:g} Hz controller"
    )
    print(
        f"# {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}, "
        f"best of {args.repeats}"
    )
    t0 = time.perf_counter()
    QuadrotorVehicle().reset(np.zeros(3), 0.0)
    warm = QuadrotorVehicle()
    warm.reset(np.zeros(3), 0.0)
    warm.step(0.0, STEP, lambda t: refs[0])
    print(
        f"# first fast vehicle (numba load/compile + first step): {time.perf_counter() - t0:.2f} s"
    )

    rows = [
        ("rotorpy loop: SE3Control + Multirotor.step (solve_ivp)", None),
        (
            "QuadrotorVehicle(backend='rotorpy', integrator='solve_ivp')",
            {"backend": "rotorpy", "integrator": "solve_ivp"},
        ),
        (
            "QuadrotorVehicle(backend='rotorpy', integrator='rk4')",
            {"backend": "rotorpy", "integrator": "rk4"},
        ),
        (
            "QuadrotorVehicle(backend='fast', integrator='solve_ivp')",
            {"backend": "fast", "integrator": "solve_ivp"},
        ),
        (
            "QuadrotorVehicle(backend='fast', integrator='rk4')  [default]",
            {"backend": "fast", "integrator": "rk4"},
        ),
    ]
    results = []
    for name, kwargs in rows:
        best, final = math.inf, None
        for _ in range(args.repeats):
            wall, final = run_rotorpy_loop(refs) if kwargs is None else run_vehicle(refs, **kwargs)
            best = min(best, wall)
        results.append((name, best, final))

    ref_final = results[0][2]
    worst = max(float(np.max(np.linalg.norm(r[2] - ref_final, axis=1))) for r in results)
    base = sim_s / results[0][1]
    print()
    print("| path | sim s / wall s | ratio to RotorPy loop | µs per 10 ms step |")
    print("|---|---:|---:|---:|")
    for name, wall, _ in results:
        speed = sim_s / wall
        print(f"| {name} | {speed:8.1f} | {speed / base:6.1f}× | {wall / n * 1e6:8.1f} |")
    print(f"\nall paths stay within {worst:.1e} m of the RotorPy loop (positions every {STEP:g} s)")

    # Per-call costs.
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    from mpteleop.vehicles import _se3

    ctl = SE3Control(quad_params)
    mr = Multirotor(quad_params, aero=True)
    p = _se3.pack_params(mr, ctl, True)
    rng = np.random.default_rng(0)
    q = rng.normal(size=4)
    st = {
        "x": rng.normal(size=3),
        "v": rng.normal(size=3),
        "q": q / np.linalg.norm(q),
        "w": rng.normal(size=3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, 1800.0),
    }
    flat = refs[min(50, n - 1)]
    s = Multirotor._pack_state(st)
    rv = np.concatenate([flat["x"], flat["x_dot"], flat["x_ddot"], [flat["yaw"], flat["yaw_dot"]]])
    out = np.empty(8)
    ds = np.empty(20)
    cmd = np.full(4, 1800.0)
    _se3.se3_command(p, s, rv, out)
    _se3.state_derivative(p, s, cmd, ds)
    assert np.allclose(out[:4], ctl.update(0.0, st, flat)["cmd_motor_speeds"], rtol=0, atol=1e-9)
    assert np.allclose(ds, mr._s_dot_fn(0.0, s, cmd), rtol=1e-10, atol=1e-12)
    u_rp = per_call_us(lambda: ctl.update(0.0, st, flat), 3000)
    u_se3 = per_call_us(lambda: _se3.se3_command(p, s, rv, out), 30000)
    d_rp = per_call_us(lambda: mr._s_dot_fn(0.0, s, cmd), 3000)
    d_se3 = per_call_us(lambda: _se3.state_derivative(p, s, cmd, ds), 30000)
    print()
    print("| call | RotorPy µs | compiled µs (from Python) | ratio |")
    print("|---|---:|---:|---:|")
    print(f"| SE(3) controller update | {u_rp:7.1f} | {u_se3:6.2f} | {u_rp / u_se3:6.0f}× |")
    print(
        f"| plant derivative (one RK stage) | {d_rp:7.1f} | {d_se3:6.2f} | {d_rp / d_se3:6.0f}× |"
    )

    study = 90 * 130.0
    fast = sim_s / results[-1][1]
    print(
        f"\nstudy budget (90 flights × 130 s = {study:.0f} s simulated): vehicle alone ≈ "
        f"{study / fast / 2:.0f} s wall on 2 processes with the default path, "
        f"{study / base / 2:.0f} s with the RotorPy loop"
    )
    if worst > 1e-6:
        print(f"ERROR: paths disagree by {worst:.2e} m", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
