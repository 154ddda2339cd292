"""Tick cost of the three-axis library (v_x, v_z, ω; 101 values each) per condition.

``python benchmarks/bench_three_axes.py``: 30 simulated-clock ticks of each condition on
the racetrack with a two-stick reading; prints the median and largest step time. Asserts
that the vehicle moved and that the adaptive condition kept one belief per axis.
"""

from __future__ import annotations

import time

import numpy as np

from mpteleop.app.session import THREE_AXES, SessionConfig, build_env


def main() -> None:
    for platform in ("quadrotor",):
        for condition in ("none", "lowpass", "adaptive"):
            cfg = SessionConfig("racetrack", platform, condition, max_duration=5.0, axes=THREE_AXES)
            env = build_env(cfg, clock="sim")
            env.reset(seed=0)
            start = np.array(env.state.position)
            times = []
            for k in range(30):
                t0 = time.perf_counter()
                _, _, _, _, info = env.step(
                    np.array([0.5, 0.1 * np.sin(k / 5), 0.3 * np.sin(k / 3)])
                )
                times.append(time.perf_counter() - t0)
            assert np.linalg.norm(np.array(env.state.position) - start) > 0.1
            if condition == "adaptive":
                assert len(info["record"].info["belief"]) == 3
            print(
                f"{platform:10s} {condition:9s} {env.library.size} primitives: step p50 "
                f"{1e3 * np.median(times[5:]):.1f} ms, max {1e3 * max(times[5:]):.1f} ms"
            )


if __name__ == "__main__":
    main()
