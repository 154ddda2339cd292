"""Benchmark of mpteleop.lwpr: speed and accuracy on the reference "cross" problem.

Run as ``python benchmarks/bench_lwpr.py`` (``--quick`` for fewer repeats).  Prints a table
of µs per sample for batch and single-sample ``partial_fit`` and ``predict`` on the 2-D
cross function after 20 epochs (500 points, init_D = 50·I, init_alpha = 250), the number
of receptive fields and the test nMSE; the same operations with numba disabled (the
kernels then run as plain Python/NumPy) for the speed-up ratio; and the intent-model
workload (20 models, d = 4, batches of 101 samples).  Timings are the minimum over
repeats of wall-clock time (the machine may be shared); the accuracy asserts make the
script fail if the model is wrong.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

from mpteleop.lwpr import LWPR
from mpteleop.lwpr.datasets import cross_problem as problem

PARAMS = dict(init_D=50.0, init_alpha=250.0)


def best_of(fn, repeats):
    """Minimum wall-clock time of ``fn()`` over ``repeats`` runs (``fn`` may set up)."""
    best = np.inf
    for _ in range(repeats):
        t = fn()
        best = min(best, t)
    return best


def timings(model, X, y, G, repeats, single_n=500):
    """µs per sample/point for the four operations, on copies of ``model``."""
    out = {}

    def fit_batch():
        m = model.copy()
        t0 = time.perf_counter()
        m.partial_fit(X, y)
        return (time.perf_counter() - t0) / len(X)

    def predict_batch():
        t0 = time.perf_counter()
        model.predict(G)
        return (time.perf_counter() - t0) / len(G)

    def predict_batch_conf():
        t0 = time.perf_counter()
        model.predict(G, return_conf=True)
        return (time.perf_counter() - t0) / len(G)

    def fit_single():
        m = model.copy()
        n = min(single_n, len(X))
        t0 = time.perf_counter()
        for i in range(n):
            m.partial_fit(X[i], y[i])
        return (time.perf_counter() - t0) / n

    def predict_single():
        n = min(single_n, len(G))
        t0 = time.perf_counter()
        for i in range(n):
            model.predict(G[i])
        return (time.perf_counter() - t0) / n

    def jacobian_batch():
        t0 = time.perf_counter()
        model.predict_jacobian(G)
        return (time.perf_counter() - t0) / len(G)

    for name, fn in [
        ("partial_fit batch", fit_batch),
        ("predict batch", predict_batch),
        ("predict batch + conf", predict_batch_conf),
        ("predict_jacobian batch", jacobian_batch),
        ("partial_fit single", fit_single),
        ("predict single", predict_single),
    ]:
        out[name] = best_of(fn, repeats) * 1e6
    return out


def pure_python_child(path, X, y, G, repeats, n_fit, n_pred):
    """Runs with NUMBA_DISABLE_JIT=1: the same kernels interpreted by Python."""
    model = LWPR.load(path)
    res = timings(model, X[:n_fit], y[:n_fit], G[:n_pred], repeats, single_n=min(n_fit, 100))
    print(json.dumps(res))


def intent_workload(repeats, n_models=20, d=4, batch=101, steps=30, seed=1):
    """Rolling-queue pattern: each step update every model with a batch, predict with one."""
    rng = np.random.default_rng(seed)
    models = [
        LWPR(init_D=7.0, init_alpha=250.0, w_gen=0.3, w_prune=0.5, penalty=1.0, max_rfs=200)
        for _ in range(n_models)
    ]
    w_true = rng.normal(size=d)

    def batch_data():
        phi = rng.uniform(0, 1, size=(batch, d))
        return phi, np.exp(-(((phi @ w_true) - 0.5) ** 2))

    for _ in range(steps):  # warm up: let the models grow their fields
        phi, r = batch_data()
        for m in models:
            m.partial_fit(phi, r)

    def one_step():
        phi, r = batch_data()
        t0 = time.perf_counter()
        for m in models:
            m.partial_fit(phi, r)
        t1 = time.perf_counter()
        models[0].predict(phi)
        t2 = time.perf_counter()
        one_step.fit, one_step.pred = t1 - t0, t2 - t1
        return t2 - t0

    best_fit = best_pred = best_total = np.inf
    for _ in range(max(repeats, 5)):
        tot = one_step()
        best_total = min(best_total, tot)
        best_fit = min(best_fit, one_step.fit)
        best_pred = min(best_pred, one_step.pred)
    rfs = [m.n_rfs for m in models]
    return {
        "models": n_models,
        "d": d,
        "batch": batch,
        "rfs_mean": float(np.mean(rfs)),
        "update_all_ms": best_fit * 1e3,
        "update_us_per_sample": best_fit / (n_models * batch) * 1e6,
        "predict_ms": best_pred * 1e3,
        "step_ms": best_total * 1e3,
    }


def cpu_name():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def import_time():
    """Wall time of a fresh interpreter importing mpteleop.lwpr and making first calls."""
    code = (
        "import time; t=time.perf_counter(); import numpy as np; "
        "from mpteleop.lwpr import LWPR; m=LWPR().partial_fit(np.zeros((3,2)), np.zeros(3)); "
        "m.predict(np.zeros((2,2)), return_conf=True); m.predict_jacobian(np.zeros(2)); "
        "print(time.perf_counter()-t)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(res.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--no-pure", action="store_true", help="skip the numba-disabled run")
    ap.add_argument(
        "--_child",
        nargs=5,
        help=argparse.SUPPRESS,
        metavar=("MODEL", "N_FIT", "N_PRED", "ORDER", "REPEATS"),
    )
    args = ap.parse_args(argv)
    repeats = 3 if args.quick else 9

    rng, X, y, G, yt = problem()
    if args._child:
        path, n_fit, n_pred, order_path, reps = args._child
        order = np.load(order_path)
        pure_python_child(path, X[order], y[order], G, int(reps), int(n_fit), int(n_pred))
        return 0

    model = LWPR(**PARAMS)
    for _ in range(20):
        p = rng.permutation(500)
        model.partial_fit(X[p], y[p])
    nmse = float(np.mean((model.predict(G) - yt) ** 2) / np.var(yt))
    n_rfs = model.n_rfs
    assert nmse <= 0.06 and 20 <= n_rfs <= 60, (nmse, n_rfs)
    order = rng.permutation(500)  # the 21st epoch is what the partial_fit rows time
    fast = timings(model, X[order], y[order], G, repeats)

    pure = None
    if not args.no_pure:
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "cross.npz")
            model.save(path)
            np.save(os.path.join(tmp, "order.npy"), order)
            env = dict(os.environ, NUMBA_DISABLE_JIT="1")
            res = subprocess.run(
                [
                    sys.executable,
                    __file__,
                    "--_child",
                    path,
                    "100",
                    "200",
                    os.path.join(tmp, "order.npy"),
                    "1",
                ],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            pure = json.loads(res.stdout.strip().splitlines()[-1])

    intent = intent_workload(repeats)
    t_import = import_time()

    import numba

    print(
        f"mpteleop.lwpr benchmark — {cpu_name()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"numba {numba.__version__}"
    )
    try:
        la = os.getloadavg()
        print(f"load average at the end: {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}")
    except OSError:
        pass
    print(
        f"cross problem: 500 points, 20 epochs, init_D=50·I, init_alpha=250 → "
        f"{n_rfs} receptive fields, nMSE on 41×41 grid = {nmse:.4f}"
    )
    print()
    hdr = f"{'operation':<26}{'numba µs':>11}{'target µs':>11}"
    if pure:
        hdr += f"{'pure-Python µs':>16}{'speed-up':>10}"
    print(hdr)
    print("-" * len(hdr))
    targets = {
        "partial_fit batch": 3.0,
        "predict batch": 2.0,
        "partial_fit single": 15.0,
        "predict single": 15.0,
    }
    for name, us in fast.items():
        row = f"{name:<26}{us:>11.2f}{targets.get(name, float('nan')):>11.1f}"
        if pure:
            row += f"{pure[name]:>16.1f}{pure[name] / us:>9.0f}×"
        print(row.replace("nan", " - "))
    print()
    print(
        f"intent-model workload: {intent['models']} models, d={intent['d']}, batches of "
        f"{intent['batch']} ({intent['rfs_mean']:.0f} fields per model on average)"
    )
    print(
        f"  partial_fit on all models: {intent['update_all_ms']:.2f} ms per step "
        f"({intent['update_us_per_sample']:.2f} µs/sample); predict 101 points: "
        f"{intent['predict_ms']:.3f} ms; whole step {intent['step_ms']:.2f} ms of 100 ms"
    )
    print(f"fresh interpreter: import + first calls (cached numba code) {t_import:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
