"""A long teleoperation session in simulated time: is memory bounded, does a step stay fast?

Drives :class:`mpteleop.env.TeleopEnv` (the 101-value ω library at 0.5 m/s, a kinematic
vehicle, no scenario, simulated clock) for ``--hours`` of 10 Hz input ticks with a seeded
scripted operator: a slowly wandering intent plus noise, with dropouts (``None``) and the
occasional NaN reading, and a pause of a few seconds now and then (the stale-input stop).
Per policy it prints the resident memory (RSS) and the median step time over the first and
the last ``--window`` ticks, and the sizes of the buffers that could grow.

Run::

    python benchmarks/bench_long_session.py                 # 8 h, direct and adaptive
    python benchmarks/bench_long_session.py --hours 0.5     # a quick look
"""

from __future__ import annotations

import argparse
import gc
import time

import numpy as np

from mpteleop.assist import AdaptivePolicy, DirectPolicy
from mpteleop.env import TeleopEnv
from mpteleop.primitives import MotionState, ground_library
from mpteleop.vehicles.kinematic import KinematicVehicle


def rss_mib() -> float:
    """Resident set size of this process, MiB (Linux ``/proc``)."""
    with open("/proc/self/statm") as fh:
        pages = int(fh.read().split()[1])
    import resource

    return pages * resource.getpagesize() / 2**20


class WanderingOperator:
    """Seeded stick stream: a random walk of the intent (stick units) plus noise, 2 % of
    ticks without a reading, 0.5 % NaN, and every ~10 min a 3 s pause."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.intent = 0.0
        self.pause_until = -1.0

    def act(self, t: float) -> np.ndarray | None:
        rng = self.rng
        if t < self.pause_until:
            return None
        if rng.random() < 1 / 6000:  # once per ~10 min at 10 Hz
            self.pause_until = t + 3.0
        u = rng.random()
        if u < 0.02:
            return None
        if u < 0.025:
            return np.array([np.nan])
        self.intent = float(np.clip(self.intent + rng.normal(0.0, 0.03), -0.9, 0.9))
        return np.array([self.intent + rng.normal(0.0, 0.05)])


def run(policy_name: str, hours: float, window: int, seed: int) -> dict:
    lib = ground_library()
    policy = DirectPolicy() if policy_name == "direct" else AdaptivePolicy()
    env = TeleopEnv(lib, policy, KinematicVehicle(), clock="sim")
    env.reset(seed=seed, options={"start": MotionState.steady(lib.commands(50)[0])})
    operator = WanderingOperator(seed)
    n = round(hours * 3600 * env.loop.config.input_rate_hz)
    window = min(window, max(n // 2, 1))
    times = np.empty(n)
    gc.collect()
    rss = {"start": rss_mib()}
    for k in range(n):
        reading = operator.act(env.time)
        t0 = time.perf_counter()
        env.step(reading)
        times[k] = time.perf_counter() - t0
        if k == window - 1:
            gc.collect()
            rss["after_window"] = rss_mib()
        if k == n // 2:
            gc.collect()
            rss["middle"] = rss_mib()
    gc.collect()
    rss["end"] = rss_mib()
    loop = env.loop
    rfs = getattr(policy, "dims", None)
    return {
        "policy": policy_name,
        "ticks": n,
        "sim_hours": n / env.loop.config.input_rate_hz / 3600,
        "rss_start": rss["after_window"],
        "rss_middle": rss["middle"],
        "rss_end": rss["end"],
        "step_ms_start": 1e3 * float(np.median(times[:window])),
        "step_ms_end": 1e3 * float(np.median(times[-window:])),
        "records": len(loop.records),
        "segments": len(loop.trajectory.segments),
        "steps_counted": loop.counts["steps"],
        "stale_stops": loop.counts["stale"],
        "n_rfs": sum(d.reward.n_rfs for d in rfs) if rfs else 0,
        "wall_s": float(times.sum()),
    }


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--hours", type=float, default=8.0, help="simulated session length, h")
    p.add_argument("--window", type=int, default=3000, help="ticks at start/end to compare")
    p.add_argument("--seed", type=int, default=0, help="seed of the operator and the policy")
    p.add_argument(
        "--policies", default="direct,adaptive", help="comma-separated: direct, adaptive"
    )
    args = p.parse_args(argv)
    rows = [run(name, args.hours, args.window, args.seed) for name in args.policies.split(",")]
    head = (
        f"{'policy':9s} {'ticks':>7s} {'sim h':>6s} {'RSS start':>10s} {'RSS mid':>8s} "
        f"{'RSS end':>8s} "
        f"{'step start':>11s} {'step end':>9s} {'records':>8s} {'segments':>8s} "
        f"{'stale':>6s} {'RFs':>4s} {'wall s':>7s}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['policy']:9s} {r['ticks']:7d} {r['sim_hours']:6.2f} "
            f"{r['rss_start']:7.1f} MiB {r['rss_middle']:4.1f} MiB {r['rss_end']:4.1f} MiB "
            f"{r['step_ms_start']:8.3f} ms {r['step_ms_end']:6.3f} ms {r['records']:8d} "
            f"{r['segments']:8d} {r['stale_stops']:6d} {r['n_rfs']:4d} {r['wall_s']:7.0f}"
        )
        assert r["steps_counted"] == r["ticks"]
    print(
        "RSS start: after the first window (imports, compilation and warm-up done); RSS mid: "
        "half-way; records = LoopConfig.max_records bound, segments = LoopConfig.history_s "
        "window."
    )


if __name__ == "__main__":
    main()
