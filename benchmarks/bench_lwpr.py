"""Benchmark of mpteleop.lwpr: speed and accuracy on the reference "cross" problem.

Run as ``python benchmarks/bench_lwpr.py`` (``--quick`` for fewer repeats).  Prints a table
of µs per sample for batch and single-sample ``partial_fit`` / ``update_one`` and
``predict`` / ``predict_one`` on the 2-D cross function after 20 epochs (500 points,
init_D = 50·I, init_alpha = 250), the number of receptive fields and the test nMSE; the
same operations with numba disabled (the kernels then run as plain Python/NumPy) for the
speed-up ratio; and the intent-model workload (20 models, d = 4, batches of 101 samples).

``--reference DIR`` also times the reference C library (ipab-slmc/lwpr) in the same run:
DIR must hold its headers in ``DIR/include`` and the built library in
``DIR/lib/liblwpr.a`` (see docs/lwpr.md for the build).  The benchmark writes a small C
timing driver (its own code, below) to ``DIR/mpteleop-bench/``, compiles it against the
library with gcc, gives it the same data, epoch orders and parameters, and prints the
C figures, the ratios ours / C and how far the two models' predictions are apart.

Timings are the minimum over repeats of the CPU time of the timing thread (``--clock
wall`` for wall-clock time), in both Python and C, because the machine may be shared.  The
repeats are split into rounds in which our timings and the C driver alternate, so that a
busy phase of the machine slows both sides alike.  The accuracy asserts make the script
fail if the model is wrong.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from mpteleop.lwpr import LWPR
from mpteleop.lwpr.datasets import cross_problem as problem

PARAMS = dict(init_D=50.0, init_alpha=250.0)
EPOCHS = 20
#: Timer of the Python measurements (set from --clock).
CLOCK = time.thread_time
#: The repeats are split into this many rounds (with --reference: ours, C, ours, C, …).
ROUNDS = 5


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
        t0 = CLOCK()
        m.partial_fit(X, y)
        return (CLOCK() - t0) / len(X)

    def predict_batch():
        t0 = CLOCK()
        model.predict(G)
        return (CLOCK() - t0) / len(G)

    def predict_batch_conf():
        t0 = CLOCK()
        model.predict(G, return_conf=True)
        return (CLOCK() - t0) / len(G)

    def fit_single():
        m = model.copy()
        n = min(single_n, len(X))
        t0 = CLOCK()
        for i in range(n):
            m.partial_fit(X[i], y[i])
        return (CLOCK() - t0) / n

    def predict_single():
        n = min(single_n, len(G))
        t0 = CLOCK()
        for i in range(n):
            model.predict(G[i])
        return (CLOCK() - t0) / n

    def update_one():
        m = model.copy()
        n = min(single_n, len(X))
        rows = [np.ascontiguousarray(X[i]) for i in range(n)]
        vals = [float(v) for v in y[:n]]
        upd = m.update_one
        t0 = CLOCK()
        for i in range(n):
            upd(rows[i], vals[i])
        return (CLOCK() - t0) / n

    def predict_one():
        n = min(single_n, len(G))
        rows = [np.ascontiguousarray(G[i]) for i in range(n)]
        pred = model.predict_one
        t0 = CLOCK()
        for r in rows:
            pred(r)
        return (CLOCK() - t0) / n

    def jacobian_batch():
        t0 = CLOCK()
        model.predict_jacobian(G)
        return (CLOCK() - t0) / len(G)

    for name, fn in [
        ("partial_fit batch", fit_batch),
        ("predict batch", predict_batch),
        ("predict batch + conf", predict_batch_conf),
        ("predict_jacobian batch", jacobian_batch),
        ("partial_fit single", fit_single),
        ("predict single", predict_single),
        ("update_one", update_one),
        ("predict_one", predict_one),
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
        t0 = CLOCK()
        for m in models:
            m.partial_fit(phi, r)
        t1 = CLOCK()
        models[0].predict(phi)
        t2 = CLOCK()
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


DRIVER_C = r"""/* mpteleop timing driver for the reference LWPR C library (written by mpteleop's
   benchmarks/bench_lwpr.py into the reference directory; it is not part of either).
   Usage: driver DATA_DIR REPEATS [cpu|wall]  (cpu: CPU time of the thread, the default)
   DATA_DIR holds, as raw little-endian binaries written by the benchmark:
     meta.txt    n d epochs n_grid init_D init_alpha
     X.f64       n*d training inputs (row major)     y.f64  n targets
     perm.i32    (epochs+1)*n sample orders          G.f64  n_grid*d test points
   Trains `epochs` epochs in the given orders, then times epoch epochs+1 (on copies of the
   model, minimum over REPEATS) and predictions on the grid.  Writes pred.f64 (n_grid
   predictions, n_grid confidences, n_grid*d Jacobian entries) and prints one JSON line. */
#include <lwpr.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static clockid_t clock_id = CLOCK_THREAD_CPUTIME_ID;

static double now(void) {
   struct timespec ts;
   clock_gettime(clock_id, &ts);
   return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void *slurp(const char *dir, const char *name, size_t bytes) {
   char path[4096];
   FILE *f;
   void *buf = malloc(bytes);
   snprintf(path, sizeof path, "%s/%s", dir, name);
   f = fopen(path, "rb");
   if (!f || fread(buf, 1, bytes, f) != bytes) {
      fprintf(stderr, "cannot read %s\n", path);
      exit(2);
   }
   fclose(f);
   return buf;
}

int main(int argc, char **argv) {
   int n, d, epochs, ng, reps, e, i, r;
   double init_D, init_alpha, yp, best, t0, t, sink = 0.0;
   double *X, *y, *G, *out;
   int *perm;
   char path[4096];
   FILE *f;
   LWPR_Model model, copy;
   if (argc < 3 || argc > 4) {
      fprintf(stderr, "usage: %s DATA_DIR REPEATS [cpu|wall]\n", argv[0]);
      return 2;
   }
   if (argc == 4 && argv[3][0] == 'w') clock_id = CLOCK_MONOTONIC;
   reps = atoi(argv[2]);
   snprintf(path, sizeof path, "%s/meta.txt", argv[1]);
   f = fopen(path, "r");
   if (!f || fscanf(f, "%d %d %d %d %lf %lf", &n, &d, &epochs, &ng, &init_D, &init_alpha) != 6) {
      fprintf(stderr, "cannot read %s\n", path);
      return 2;
   }
   fclose(f);
   X = slurp(argv[1], "X.f64", sizeof(double) * n * d);
   y = slurp(argv[1], "y.f64", sizeof(double) * n);
   perm = slurp(argv[1], "perm.i32", sizeof(int) * n * (epochs + 1));
   G = slurp(argv[1], "G.f64", sizeof(double) * ng * d);
   out = malloc(sizeof(double) * ng * (2 + d));

   lwpr_init_model(&model, d, 1, "cross");
   lwpr_set_init_D_spherical(&model, init_D);
   lwpr_set_init_alpha(&model, init_alpha);
   for (e = 0; e < epochs; e++)
      for (i = 0; i < n; i++) {
         int k = perm[e * n + i];
         lwpr_update(&model, X + k * d, y + k, &yp, NULL);
      }
   /* one update per call, as lwpr_update always is: epoch epochs+1 on a copy */
   best = 1e300;
   for (r = 0; r < reps; r++) {
      lwpr_duplicate_model(&copy, &model);
      t0 = now();
      for (i = 0; i < n; i++) {
         int k = perm[epochs * n + i];
         lwpr_update(&copy, X + k * d, y + k, &yp, NULL);
         sink += yp;
      }
      t = now() - t0;
      if (t < best) best = t;
      lwpr_free_model(&copy);
   }
   printf("{\"n_rfs\": %d, \"update_us\": %.6f", model.sub[0].numRFS, best / n * 1e6);
   best = 1e300;
   for (r = 0; r < reps; r++) {
      t0 = now();
      for (i = 0; i < ng; i++) {
         lwpr_predict(&model, G + i * d, 0.001, out + i, NULL, NULL);
      }
      t = now() - t0;
      if (t < best) best = t;
   }
   printf(", \"predict_us\": %.6f", best / ng * 1e6);
   best = 1e300;
   for (r = 0; r < reps; r++) {
      t0 = now();
      for (i = 0; i < ng; i++) {
         lwpr_predict(&model, G + i * d, 0.001, &yp, out + ng + i, NULL);
      }
      t = now() - t0;
      if (t < best) best = t;
   }
   printf(", \"predict_conf_us\": %.6f", best / ng * 1e6);
   best = 1e300;
   for (r = 0; r < reps; r++) {
      t0 = now();
      for (i = 0; i < ng; i++) {
         lwpr_predict_J(&model, G + i * d, 0.001, &yp, out + 2 * ng + i * d);
      }
      t = now() - t0;
      if (t < best) best = t;
   }
   printf(", \"predict_J_us\": %.6f, \"sink\": %g}\n", best / ng * 1e6, sink);
   snprintf(path, sizeof path, "%s/pred.f64", argv[1]);
   f = fopen(path, "wb");
   fwrite(out, sizeof(double), ng * (2 + d), f);
   fclose(f);
   lwpr_free_model(&model);
   return 0;
}
"""

#: ours (row of ``timings``) -> the C figure it is compared with (per sample / point)
REFERENCE_ROWS = {
    "partial_fit batch": "update_us",
    "predict batch": "predict_us",
    "predict batch + conf": "predict_conf_us",
    "predict_jacobian batch": "predict_J_us",
    "partial_fit single": "update_us",
    "predict single": "predict_us",
    "update_one": "update_us",
    "predict_one": "predict_us",
}
#: goals of the ratio ours / C
REFERENCE_GOALS = {
    "partial_fit batch": 1.0,
    "predict batch": 1.0,
    "update_one": 1.3,
    "predict_one": 1.3,
}


def build_driver(ref_dir):
    """Write the C timing driver into ``ref_dir/mpteleop-bench`` and compile it."""
    inc = os.path.join(ref_dir, "include")
    lib = os.path.join(ref_dir, "lib", "liblwpr.a")
    for path in (os.path.join(inc, "lwpr.h"), lib):
        if not os.path.exists(path):
            raise SystemExit(f"--reference: {path} not found (see docs/lwpr.md)")
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        raise SystemExit(f"--reference: C compiler {cc!r} not found")
    out = os.path.join(ref_dir, "mpteleop-bench")
    os.makedirs(out, exist_ok=True)
    src = os.path.join(out, "driver.c")
    exe = os.path.join(out, "driver")
    with open(src, "w") as fh:
        fh.write(DRIVER_C)
    cmd = [cc, "-O2", "-I", inc, src, lib, "-lm", "-o", exe]
    subprocess.run(cmd, check=True)
    return exe, " ".join(cmd[:2])


def run_reference(exe, X, y, perms, G, repeats, clock):
    """Time the C library on the same data and orders; returns (figures, predictions)."""
    n, d = X.shape
    with tempfile.TemporaryDirectory() as tmp:
        with open(os.path.join(tmp, "meta.txt"), "w") as fh:
            fh.write(f"{n} {d} {EPOCHS} {len(G)} {PARAMS['init_D']!r} {PARAMS['init_alpha']!r}\n")
        np.ascontiguousarray(X, dtype="<f8").tofile(os.path.join(tmp, "X.f64"))
        np.ascontiguousarray(y, dtype="<f8").tofile(os.path.join(tmp, "y.f64"))
        np.asarray(perms, dtype="<i4").tofile(os.path.join(tmp, "perm.i32"))
        np.ascontiguousarray(G, dtype="<f8").tofile(os.path.join(tmp, "G.f64"))
        res = subprocess.run(
            [exe, tmp, str(repeats), clock], capture_output=True, text=True, check=True
        )
        figures = json.loads(res.stdout.strip().splitlines()[-1])
        raw = np.fromfile(os.path.join(tmp, "pred.f64"), dtype="<f8")
    ng = len(G)
    return figures, (raw[:ng], raw[ng : 2 * ng], raw[2 * ng :].reshape(ng, d))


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
        "--reference",
        metavar="DIR",
        default=os.environ.get("MPTELEOP_LWPR_REFERENCE") or None,
        help="also time the reference C library built in DIR (DIR/include, DIR/lib/liblwpr.a);"
        " default: the MPTELEOP_LWPR_REFERENCE environment variable",
    )
    ap.add_argument(
        "--clock",
        choices=("cpu", "wall"),
        default="cpu",
        help="timer: CPU time of the timing thread (default) or wall-clock time",
    )
    ap.add_argument(
        "--_child",
        nargs=5,
        help=argparse.SUPPRESS,
        metavar=("MODEL", "N_FIT", "N_PRED", "ORDER", "REPEATS"),
    )
    args = ap.parse_args(argv)
    global CLOCK
    CLOCK = time.thread_time if args.clock == "cpu" else time.perf_counter
    repeats = 5 if args.quick else 25

    rng, X, y, G, yt = problem()
    if args._child:
        path, n_fit, n_pred, order_path, reps = args._child
        order = np.load(order_path)
        pure_python_child(path, X[order], y[order], G, int(reps), int(n_fit), int(n_pred))
        return 0

    perms = [rng.permutation(len(X)) for _ in range(EPOCHS + 1)]
    model = LWPR(**PARAMS)
    for p in perms[:EPOCHS]:
        model.partial_fit(X[p], y[p])
    nmse = float(np.mean((model.predict(G) - yt) ** 2) / np.var(yt))
    n_rfs = model.n_rfs
    assert nmse <= 0.06 and 20 <= n_rfs <= 60, (nmse, n_rfs)
    order = perms[EPOCHS]  # the 21st epoch is what the partial_fit rows time
    exe = None
    if args.reference:
        exe, cc = build_driver(os.path.abspath(args.reference))
    # The repeats are split into rounds that alternate between ours and C, so that both
    # see the same phases of a shared machine; each figure is the minimum over all rounds.
    rounds = min(ROUNDS, repeats)
    per_round: list[dict[str, float]] = []  # ours per round
    ref_round: list[dict] = []  # C per round
    for r in range(rounds):
        reps = repeats // rounds + (r < repeats % rounds)
        per_round.append(timings(model, X[order], y[order], G, reps))
        if exe is not None:
            figs, (c_pred, c_conf, c_jac) = run_reference(exe, X, y, perms, G, reps, args.clock)
            ref_round.append(figs)
    fast = {name: min(f[name] for f in per_round) for name in per_round[0]}
    ref = None
    if ref_round:
        ref = dict(ref_round[0])
        for key in set(REFERENCE_ROWS.values()):
            ref[key] = min(f[key] for f in ref_round)

    if ref is not None:
        yp, conf = model.predict(G, return_conf=True)
        _, jac = model.predict_jacobian(G)
        covered = np.isfinite(conf)  # the C library reports 1e20 where no field is active
        ref["cc"] = cc
        ref["nmse"] = float(np.mean((c_pred - yt) ** 2) / np.var(yt))
        ref["d_pred"] = float(np.max(np.abs(c_pred - yp)))
        ref["d_conf"] = float(np.max(np.abs(c_conf[covered] - conf[covered])))
        ref["d_jac"] = float(np.max(np.abs(c_jac - jac)))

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
                    "--clock",
                    args.clock,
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
    print(
        f"timer: {'CPU time of the timing thread' if args.clock == 'cpu' else 'wall clock'}, "
        f"minimum over {repeats} repeats in {rounds} rounds"
        + (" (ours and C alternate)" if ref else "")
    )
    if ref:
        print(
            f"reference C library ({args.reference}, driver built with {ref['cc']}): "
            f"{ref['n_rfs']} receptive fields, nMSE = {ref['nmse']:.4f}; largest differences "
            f"from ours on the grid: prediction {ref['d_pred']:.1e}, confidence "
            f"{ref['d_conf']:.1e}, Jacobian {ref['d_jac']:.1e}"
        )
    print()
    hdr = f"{'operation':<26}{'numba µs':>11}"
    if ref:
        hdr += f"{'C µs':>9}{'ours/C':>9}{'goal':>7}{'ours/C per round':>19}"
    else:
        hdr += f"{'target µs':>11}"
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
        row = f"{name:<26}{us:>11.2f}"
        if ref:
            c_us = ref[REFERENCE_ROWS[name]]
            goal = REFERENCE_GOALS.get(name)
            row += f"{c_us:>9.2f}{us / c_us:>8.2f}×"
            row += f"{'≤ ' + format(goal, '.1f') if goal else '-':>7}"
            rr = [
                f[name] / c[REFERENCE_ROWS[name]] for f, c in zip(per_round, ref_round, strict=True)
            ]
            row += f"{min(rr):>12.2f}–{max(rr):.2f}×"
        else:
            t = targets.get(name)
            row += f"{t:>11.1f}" if t else f"{'-':>11}"
        if pure:
            row += f"{pure[name]:>16.1f}{pure[name] / us:>9.0f}×"
        print(row)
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
