"""Adaptive-step benchmark: one step = bases for all candidates, LWPR updates of
every model, prediction, belief, subsampling and selection.

Run: ``python benchmarks/bench_intent.py``. N = 101 ω-library, all N training pairs per
step, a noisy constant-intent stream (one case with the racetrack's path known: the preview
forecaster and the distance basis on); medians and p99 over 300 steps after a 30-step
warm-up, with the policy's own timing breakdown. Ratios are measured in the same run.
"""

from __future__ import annotations

import time

import numpy as np

from mpteleop.assist import AdaptivePolicy
from mpteleop.intent import IntentConfig
from mpteleop.intent.config import intent_preset
from mpteleop.primitives import MotionState, air_library, ground_library
from mpteleop.scenarios import get_scenario
from mpteleop.teleop import LoopConfig, TeleopLoop


def run(lib, cfg: IntentConfig, n_steps: int = 300, warmup: int = 30, seed: int = 0, path=None):
    pol = AdaptivePolicy(cfg, reference_path=path, record_belief=False)
    inner: list[float] = []
    select = pol.select

    def timed(*args, **kwargs):
        t = time.perf_counter()
        out = select(*args, **kwargs)
        inner.append(time.perf_counter() - t)
        return out

    pol.select = timed
    loop = TeleopLoop(lib, pol, LoopConfig(change_threshold=0.0), record_candidates=False)
    start = np.zeros(3)
    start[0] = 0.3
    loop.reset(
        MotionState.steady(start if lib.space.ndim > 1 else lib.commands(50)[0], [0, 0, 1]),
        seed=seed,
    )
    rng = np.random.default_rng(seed)
    q = lib.space.ndim
    target = np.linspace(0.3, -0.2, q)
    times, parts = [], []
    for k in range(warmup + n_steps):
        u = np.clip(target + rng.normal(0, 0.15, q), -1, 1)
        t0 = time.perf_counter()
        rec = loop.step(0.1 * k, u)
        dt = time.perf_counter() - t0
        if k >= warmup:
            times.append(dt)
            parts.append(rec.info["timing"])
    times = np.array(times)
    breakdown = {key: float(np.median([p[key] for p in parts])) for key in parts[0]}
    policy = np.array(inner[-n_steps:])
    breakdown["policy_select"] = float(np.median(policy))
    return float(np.median(times)), float(np.percentile(times, 99)), breakdown


def main() -> None:
    lib1 = ground_library()
    lib3 = air_library(("v_x", "v_z", "omega"))
    base = IntentConfig()  # the anticipating default
    track = get_scenario("racetrack").path
    cases = [
        ("anticipating (default), 1-D", lib1, base, 1e-3, 5e-3),
        ("default, known path (preview, distance), 1-D", lib1, base, 1e-3, 5e-3, track),
        ("anticipating (default), 101³ library", lib3, base, None, None),
        ("paper (rolling l=10, Table 3), 1-D", lib1, intent_preset("paper"), None, None),
        ("selective l=10 (previous default), 1-D", lib1, intent_preset("selective"), None, None),
        (
            "selective l=10 (previous default), 101³",
            lib3,
            intent_preset("selective"),
            None,
            None,
        ),
    ]
    results = {}
    breakdowns: dict[str, dict] = {}
    print(f"{'case':46s} {'median':>9s} {'p99':>9s} {'target':>14s}  breakdown (median ms)")
    for name, lib, cfg, t_med, t_p99, *path in cases:
        med, p99, br = run(lib, cfg, path=path[0] if path else None)
        results[name] = med
        breakdowns[name] = br
        tgt = (
            "-"
            if t_med is None
            else f"≤{t_med * 1e3:.0f}" + ("" if t_p99 is None else f"/{t_p99 * 1e3:.0f}")
        )
        ok = (
            ""
            if t_med is None
            else ("  ok" if med <= t_med and (t_p99 is None or p99 <= t_p99) else "  MISSED")
        )
        parts = ", ".join(f"{k} {v * 1e3:.2f}" for k, v in br.items())
        print(f"{name:46s} {med * 1e3:7.2f}ms {p99 * 1e3:7.2f}ms {tgt + ' ms':>14s}{ok}  {parts}")
    a = results["anticipating (default), 101³ library"] / results["anticipating (default), 1-D"]
    r = (
        results["selective l=10 (previous default), 101³"]
        / results["selective l=10 (previous default), 1-D"]
    )
    print(f"101³ / 1-D loop-step ratio: anticipating {a:.2f}× (target ≤ 3×), selective {r:.2f}×")
    pa = (
        breakdowns["anticipating (default), 101³ library"]["policy_select"]
        / breakdowns["anticipating (default), 1-D"]["policy_select"]
    )
    print(f"101³ / 1-D policy-step ratio (select alone): anticipating {pa:.2f}×")


if __name__ == "__main__":
    main()
