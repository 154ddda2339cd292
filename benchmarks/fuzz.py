"""The long fuzz run: random streams, random corruptions and random command lines.

The default test suite runs the same properties briefly (hypothesis, tens of examples);
this script runs them for a time budget from a seeded generator and prints, per target,
how many cases ran and how many broke a contract (with the seed that reproduces each).

Targets and the property each checks:

``loop``      random readings (None, NaN/inf, out of range, real), random time steps,
              interleaved bad calls (bad shape/type, time going back, non-finite or far
              times): every bad call raises ValueError and changes nothing (the loop then
              matches a twin that never saw it); the stale-input rule holds exactly.
``lwpr``      a saved model damaged at random (byte flips, truncation, array edits of
              value, dtype, shape, removal, extra keys; huge values of any magnitude up
              to ±1e308; out-of-range counts, forgetting factors and parameters; with and
              without checksum; fitted or not): load raises ValueError naming the file, or
              the model takes a partial_fit on good data and then predicts finitely, with
              a finite state.
``run``       a saved run damaged the same way: ``load_run`` raises ValueError naming the
              file, or the run loads and both figures draw (``mpteleop plot`` exit 0/1).
``writes``    atomic writes (``mpteleop.atomic``: trial records, trials.csv, report.md, the
              experiment plan) to a file, a folder or a missing folder, interrupted at a
              random point or not: the target is the old file or the new one, never a
              part, and no temporary file is left.
``cli``       random command lines from a vocabulary of commands, options and values: the
              exit status is 0/1/2/130 and stderr never holds a traceback or an internal
              error (``probe`` and ``study`` run as stubs that check their arguments).
``gym``       the Gymnasium env stepped with actions of odd types, shapes and values (str,
              bytes, bool, complex, None, objects, nested lists, other sizes, NaN/inf,
              huge): each is refused with ValueError and changes nothing, or taken, and
              the observation and reward stay finite.
``logs``      a session log whose description (``mpteleop.session``) or outcome is edited
              at random (values of other types, out of range, removed; not a JSON object):
              reading, replaying and analysing it raise ValueError naming the file or
              work, and ``analyze`` of it with a good log analyses the good one.

Run::

    python benchmarks/fuzz.py --minutes 5
    python benchmarks/fuzz.py --minutes 1 --targets loop,lwpr --seed 7
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np

from mpteleop.assist import DirectPolicy, LowPassPolicy
from mpteleop.primitives import MotionState, ground_library
from mpteleop.teleop import STOP_INDEX, LoopConfig, TeleopLoop, time_tolerance

LIB = ground_library()


class Broken(AssertionError):
    """A contract did not hold."""


def check(ok: bool, what: str) -> None:
    if not ok:
        raise Broken(what)


# ------------------------------------------------------------------ loop
BAD_READINGS = [
    np.array([0.1, 0.2]),
    np.zeros((1, 1)),
    [],
    np.array([0.5 + 0.5j]),
    "0.5",
    np.array(["0.5"]),
    np.array([True]),
    [None],
    object(),
]


def _state(loop):
    return (
        dict(loop.counts),
        loop.index,
        [(s.state.t, s.index) for s in loop.trajectory.segments],
        [(r.t, r.index, r.new_input, r.stale) for r in loop.records],
    )


def _reading(rng):
    u = rng.random()
    if u < 0.1:
        return None
    if u < 0.15:
        return np.array([rng.choice([np.nan, np.inf, -np.inf])])
    return np.array([rng.uniform(-2.5, 2.5)])


def fuzz_loop(rng: np.random.Generator, _tmp: Path) -> None:
    def make():
        policy = DirectPolicy() if rng_policy < 0.5 else LowPassPolicy()
        loop = TeleopLoop(LIB, policy, LoopConfig(max_records=int(max_records)))
        loop.reset(MotionState.steady(LIB.commands(50)[0]), seed=0)
        return loop

    rng_policy, max_records = rng.random(), rng.integers(1, 200)
    loop, twin = make(), make()
    t, t_valid = 0.0, 0.0
    tick = rng.choice([0.1, 0.05, 0.02, 1 / 3])
    for _ in range(int(rng.integers(1, 400))):
        t += tick * rng.choice([0, 1, 1, 1, 2, 7]) if rng.random() < 0.9 else rng.uniform(0, 2)
        reading = _reading(rng)
        if rng.random() < 0.15:
            before = _state(loop)
            kind = rng.integers(4)
            try:
                if kind == 0:
                    loop.step(t, BAD_READINGS[rng.integers(len(BAD_READINGS))])
                elif kind == 1:
                    last = loop.records[-1].t if loop.records else 0.0
                    loop.step(last - rng.uniform(1e-6, 5.0), reading)
                elif kind == 2:
                    loop.step(float(rng.choice([np.nan, np.inf, -np.inf, 1e300, 2e10])), reading)
                else:
                    loop.step(["1.0", 1j, None, True, 10**400][rng.integers(5)], reading)
            except ValueError:
                pass
            else:
                raise Broken(f"bad call of kind {kind} was accepted")
            check(_state(loop) == before, "a call that raised changed the loop")
        rec = loop.step(t, reading)
        ref = twin.step(t, reading)
        check(
            (rec.index, rec.new_input, rec.stale) == (ref.index, ref.new_input, ref.stale),
            "the loop diverged from its twin after refused calls",
        )
        if reading is not None and np.all(np.isfinite(reading)):
            t_valid = t
        stale = t - t_valid > 0.5 + time_tolerance(t)
        check(rec.stale == stale, f"stale rule at t={t} (last valid {t_valid})")
        check((rec.index == STOP_INDEX) == stale, "stop primitive without stale input")
        check(len(loop.records) <= max_records, "records exceed max_records")
    check(loop.counts == twin.counts, "counters differ from the twin")


# ------------------------------------------------------------------ file damage
def _damage_bytes(rng, data: bytes) -> bytes:
    if rng.random() < 0.5:
        return data[: int(rng.integers(0, len(data)))]
    out = bytearray(data)
    for _ in range(int(rng.integers(1, 6))):
        out[int(rng.integers(len(out)))] ^= int(rng.integers(1, 256))
    return bytes(out)


def _damage_arrays(rng, arrays: dict) -> dict:
    a = dict(arrays)
    for _ in range(int(rng.integers(1, 4))):
        keys = sorted(a)
        if not keys:
            break
        k = keys[int(rng.integers(len(keys)))]
        v = a[k]
        op = int(rng.integers(7))
        if op == 0:
            del a[k]
        elif op == 1 and v.dtype.kind == "f" and v.size:
            v = v.copy()
            v.flat[int(rng.integers(v.size))] = rng.choice(
                [np.nan, np.inf, -1.0, 0.0, 1e300, rng.normal() * 10]
            )
            a[k] = v
        elif op == 2:
            a[k] = v.reshape(-1)[: max(v.size - 1, 0)]
        elif op == 3:
            with (
                contextlib.suppress(ValueError, TypeError),
                np.errstate(invalid="ignore", over="ignore"),
            ):
                a[k] = v.astype(rng.choice(["f4", "i4", "?", "U4"]))
        elif op == 4:
            a[f"extra{int(rng.integers(3))}"] = np.zeros(int(rng.integers(0, 3)))
        elif op == 5 and v.dtype.kind in "iu" and v.size:
            v = v.copy()
            lo, hi = np.iinfo(v.dtype).min, np.iinfo(v.dtype).max  # op 3 may have made it i4
            v.flat[int(rng.integers(v.size))] = min(max(int(rng.choice([-1, 0, 2**40])), lo), hi)
            a[k] = v
        elif op == 6:
            a[k] = np.array(rng.choice(["", "{}", "[1]", "mpteleop.lwpr"]))
    return a


def _write_npz(path: Path, arrays: dict) -> None:
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _arrays(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


_LWPR_CACHE: dict = {}
#: Parameter values out of range or of the wrong type (JSON), and fields that training
#: keeps within a range (array, index along axis 1, value).
BAD_PARAMS = [
    ("init_lambda", 0.0), ("final_lambda", -0.5), ("tau_lambda", 2.0), ("init_D", "25"),
    ("init_D", -5), ("init_D", [[1.0, 2.0, 3.0]]), ("kernel", "box"), ("max_rfs", 0),
    ("w_gen", 1.0), ("cutoff", None), ("norm_in", 0.0), ("init_S2", 1e400), ("meta", 1),
    ("prune", ["wider"]), ("penalty", -1e-300), ("init_alpha", {"x": 1}),
    ("max_rfs", 10**400), ("max_rfs", 2**63), ("init_D", 10**400), ("w_prune", 10**400),
]  # fmt: skip
RANGES = [("pvec", 8, 0.0), ("pvec", 1, 0.0), ("pvec", 7, 1e17), ("pvec", 5, -1.0)]


def _huge(rng: np.random.Generator) -> float:
    return float(rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(0, 308.25))


def _damage_model(rng: np.random.Generator, arrays: dict) -> dict:
    """LWPR-specific damage: huge values, bad parameters, values training never makes."""
    import json

    a = dict(arrays)
    kind = rng.integers(4)
    subs = sorted(k for k in a if k.startswith("sub") and a[k].dtype.kind == "f")
    if kind == 0 and subs:  # one to three values of any magnitude
        for _ in range(int(rng.integers(1, 4))):
            k = subs[int(rng.integers(len(subs)))] if rng.random() < 0.9 else "stats"
            v = a[k].copy()
            v.flat[int(rng.integers(v.size))] = _huge(rng)
            a[k] = v
    elif kind == 1 and "params" in a:
        params = json.loads(str(a["params"]))
        name, value = BAD_PARAMS[int(rng.integers(len(BAD_PARAMS)))]
        params[name] = value
        a["params"] = np.array(json.dumps(params))
    elif kind == 2 and subs:
        name, row, value = RANGES[int(rng.integers(len(RANGES)))]
        key = f"sub{int(rng.integers(2))}.{name}"
        v = a[key].copy()
        v[int(rng.integers(v.shape[0])), row, int(rng.integers(v.shape[2]))] = value
        a[key] = v
    elif "sub0.nreg" in a:  # one projection at d = 2, or more than d
        v = a["sub0.nreg"].copy()
        v[int(rng.integers(v.size))] = int(rng.choice([0, 1, 3]))
        a["sub0.nreg"] = v
    return a


def _lwpr_files(tmp: Path) -> None:
    from mpteleop.lwpr import LWPR, save

    g = np.random.default_rng(0)
    X = g.uniform(-1, 1, (300, 2))
    m = LWPR(init_D=10.0).partial_fit(X, np.stack([np.sin(X.sum(1)), X[:, 0]], 1))
    for name, model in (("fitted", m), ("unfitted", LWPR(init_D=[10.0, 20.0], meta=True))):
        save(model, tmp / f"good-lwpr-{name}.npz")
        _LWPR_CACHE[name] = (
            (tmp / f"good-lwpr-{name}.npz").read_bytes(),
            _arrays(tmp / f"good-lwpr-{name}.npz"),
        )
    _LWPR_CACHE["probe"] = g.uniform(-2, 2, (32, 2))
    _LWPR_CACHE["train"] = g.uniform(-1, 1, (40, 2))


def fuzz_lwpr(rng: np.random.Generator, tmp: Path) -> None:
    from mpteleop.lwpr import load

    if not _LWPR_CACHE:
        _lwpr_files(tmp)
    data, arrays = _LWPR_CACHE["fitted" if rng.random() < 0.85 else "unfitted"]
    path = tmp / "fuzz-lwpr.npz"
    if rng.random() < 0.3:
        path.write_bytes(_damage_bytes(rng, data))
    else:
        arrays = _damage_model(rng, arrays) if rng.random() < 0.5 else arrays
        arrays = _damage_arrays(rng, arrays) if rng.random() < 0.6 else arrays
        if rng.random() < 0.7:
            arrays = {k: v for k, v in arrays.items() if k != "checksum"}
        _write_npz(path, arrays)
    try:
        model = load(path)
    except ValueError as exc:
        check(str(path) in str(exc), f"message does not name the file: {exc}")
        return
    X = _LWPR_CACHE["train"]
    Y = np.stack([np.sin(X.sum(1)), X[:, 0]], 1)  # good data
    if model._is_fitted():
        model.partial_fit(X, Y[:, 0] if model._single_output else Y[:, : model.n_outputs_])
    else:
        try:
            model.partial_fit(X, Y[:, 0])
        except ValueError as exc:  # the checks that need d wait for the first fit
            check(any(n in str(exc) for n in ("init_D", "init_alpha", "norm_")), str(exc))
            return
    y, conf = model.predict(_LWPR_CACHE["probe"], return_conf=True)
    check(bool(np.all(np.isfinite(y))), "a loaded model predicts NaN/inf after an update")
    check(not np.any(np.isnan(conf)), "a loaded model gives NaN confidence after an update")
    for sub in model._subs:
        for name in ("mats", "proj", "pvec", "xvec", "scal"):
            check(bool(np.all(np.isfinite(getattr(sub, name)[: sub.nrf]))), f"non-finite {name}")


_RUN_CACHE: dict = {}


def _cli(argv: list[str], stdout: io.StringIO | None = None) -> tuple[int, str]:
    from mpteleop.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(stdout or io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 2
    return code, err.getvalue()


def fuzz_run(rng: np.random.Generator, tmp: Path) -> None:
    from mpteleop.assist import AdaptivePolicy
    from mpteleop.recording import load_run, save_run

    if not _RUN_CACHE:
        loop = TeleopLoop(LIB, AdaptivePolicy(), LoopConfig(change_threshold=0.0))
        loop.reset(MotionState.steady(LIB.commands(50)[0]), seed=0)
        g = np.random.default_rng(1)
        for k in range(40):
            loop.step(0.1 * k, np.array([0.3 + 0.1 * g.normal()]) if k % 9 else None)
        save_run(loop.records, LIB.space, tmp / "good-run.npz")
        _RUN_CACHE["bytes"] = (tmp / "good-run.npz").read_bytes()
        _RUN_CACHE["arrays"] = _arrays(tmp / "good-run.npz")
    path = tmp / "fuzz-run.npz"
    if rng.random() < 0.3:
        path.write_bytes(_damage_bytes(rng, _RUN_CACHE["bytes"]))
    else:
        _write_npz(path, _damage_arrays(rng, _RUN_CACHE["arrays"]))
    try:
        load_run(path)
    except ValueError as exc:
        check(str(path) in str(exc), f"message does not name the file: {exc}")
        return
    for what in ("belief", "subsample"):  # it loaded: the figures must draw or fail clearly
        code, err = _cli(["plot", what, str(path), "--out", str(tmp / "fuzz.png")])
        check(code in (0, 1), f"plot exit status {code}")
        check("Traceback" not in err and "internal error" not in err, err)


VOCAB = [
    "primitives", "probe", "plot", "study", "belief", "subsample", "quadrotor", "--n",
    "--steps", "--seed", "--noise", "--omega", "--set", "--bases", "--lwpr", "--times", "--dim",
    "--trials", "--workers", "--max-duration", "--operators", "--conditions", "--scenarios",
    "--config", "--json", "--out", "--record", "--debug", "0", "-1", "2", "1e400", "nan", "x",
    "1e300", "1000000000000", "kinematic",
    "A,Q", "B", "none,magic", "reward.mode=global", "features.window=-3",
    "sampling.n_samples=None", "", "é", "--",
    "out.png", "outdir/", "run.npz", "cfg.toml",
]  # fmt: skip


def fuzz_cli(rng: np.random.Generator, tmp: Path) -> None:
    from mpteleop.diagnostics import probe
    from mpteleop.study import runner

    argv = [str(rng.choice(VOCAB)) for _ in range(int(rng.integers(0, 8)))]
    if rng.random() < 0.3 and "primitives" in argv:
        argv = [*argv, "--n", "3", "--steps", "1"]  # keep a real drawing cheap
    saved = (probe.run_probe, runner.run_study)

    def fake_probe(cfg, intent, record=None):
        check(cfg.noise >= 0 and math.isfinite(cfg.omega), f"probe got {cfg}")
        inf = float("inf")
        return {"config": {}, "constant": {"std": inf}, "steps": {}, "ramp": {}, "x": -inf}

    def fake_study(cfg, **kw):
        check(cfg.n_trials >= 1, "study with no trials")
        raise KeyboardInterrupt

    cwd = os.getcwd()
    probe.run_probe, runner.run_study = fake_probe, fake_study
    fmt = probe.format_probe
    probe.format_probe = lambda res: "table"
    try:
        os.chdir(tmp)
        configs = [b"trials = 2\n", b"\xff\xfe", b"[x", b'out = "a\\u0000b"\n']
        configs += [b"a = " + b"[" * int(rng.integers(1, 200_000)), b"[[" * 50_000]
        (tmp / "cfg.toml").write_bytes(configs[int(rng.integers(len(configs)))])
        (tmp / "run.npz").write_bytes(_RUN_CACHE.get("bytes", b"")[: int(rng.integers(0, 4000))])
        stdout = io.StringIO()
        code, err = _cli(argv, stdout)
        out = stdout.getvalue()
    finally:
        os.chdir(cwd)
        probe.run_probe, runner.run_study = saved
        probe.format_probe = fmt
    check(code in (0, 1, 2, 130), f"exit status {code} for {argv}")
    if code == 0 and "probe" in argv and "--json" in argv:
        check("Infinity" not in out and "NaN" not in out, f"probe --json not JSON: {out[:80]}")
    check("Traceback" not in err, f"traceback for {argv}: {err}")
    check("internal error" not in err, f"internal error for {argv}: {err}")


def fuzz_writes(rng: np.random.Generator, tmp: Path) -> None:
    from mpteleop.atomic import atomic_write

    folder = Path(tempfile.mkdtemp(prefix="writes-", dir=tmp))
    kind = rng.choice(["file", "folder", "missing-parent", "new"])
    target = folder / "t.csv"
    if kind == "file":
        target.write_text("old")
    elif kind == "folder":
        target.mkdir()
    elif kind == "missing-parent":
        target = folder / "no" / "t.csv"
    interrupt = rng.random() < 0.5
    text = "x" * int(rng.integers(0, 5000))
    try:
        with atomic_write(target, newline=rng.choice([None, ""])) as f:
            f.write(text[: len(text) // 2])
            if interrupt:
                raise KeyboardInterrupt
            f.write(text[len(text) // 2 :])
    except (OSError, KeyboardInterrupt):
        pass
    left = [p.name for p in folder.rglob(".*")]
    check(left == [], f"temporary files left: {left} ({kind}, interrupt={interrupt})")
    if kind == "file":
        check(target.read_text() in ("old", text), "the target is neither old nor new")
    if kind == "new":
        check(not target.exists() if interrupt else target.read_text() == text, "new target")
    shutil.rmtree(folder)


_GYM: dict = {}


def _odd_action(rng: np.random.Generator):
    """An action of an odd type, shape or value (some of them valid)."""
    x = float(rng.uniform(-3, 3))
    choices = [
        lambda: np.array([x]),
        lambda: np.array([[x]]),
        lambda: [x],
        lambda: x,
        lambda: np.array([x]).astype(rng.choice(["f2", "f4", "i1", "u8"])),
        lambda: np.array([rng.choice([np.nan, np.inf, -np.inf, 1e300, -1e308])]),
        lambda: np.array([x, x]),
        lambda: np.zeros(0),
        lambda: np.zeros((2, 1)),
        lambda: str(x),
        lambda: np.array([str(x)]),
        lambda: str(x).encode(),
        lambda: bool(rng.random() < 0.5),
        lambda: np.array([True]),
        lambda: complex(x, 1.0),
        lambda: np.array([x + 0j]),
        lambda: None,
        lambda: [None],
        lambda: object(),
        lambda: np.array([object()]),
        lambda: {"omega": x},
        lambda: [[x], [x]],
        lambda: [[x, [x]]],
        lambda: np.ma.masked_array([x], mask=[True]),
        lambda: 10**400,
        lambda: [2**64],
    ]
    with np.errstate(invalid="ignore", over="ignore"):  # (casts of negative values)
        return choices[int(rng.integers(len(choices)))]()


def _gym_state(env) -> tuple:
    loop = env.env.loop
    return env.env.time, env.env.n_ticks, loop.index, dict(loop.counts), len(loop.records)


def fuzz_gym(rng: np.random.Generator, _tmp: Path) -> None:
    if not _GYM:
        import gymnasium

        import mpteleop  # noqa: F401 - registers the ids

        _GYM["env"] = gymnasium.make("mpteleop/Racetrack-v0", max_duration=1e9).unwrapped
    env = _GYM["env"]
    env.reset(seed=int(rng.integers(2**31)))
    for _ in range(int(rng.integers(1, 30))):
        action = _odd_action(rng) if rng.random() < 0.6 else rng.uniform(-1, 1, 1)
        before = _gym_state(env)
        try:
            obs, reward, terminated, truncated, _ = env.step(action)
        except ValueError:
            check(_gym_state(env) == before, f"a refused action changed the env: {action!r}")
            continue
        for key, value in obs.items():
            check(bool(np.all(np.isfinite(value))), f"observation {key} not finite: {action!r}")
        check(np.isfinite(reward), f"reward {reward} for {action!r}")
        if terminated or truncated:
            return


_LOGS: dict = {}


def _good_log(tmp: Path) -> Path:
    """A short simulated session's log (made once)."""
    if "good" not in _LOGS:
        from mpteleop.app.session import Session, SessionConfig

        class Hand:
            def reset(self, *, seed=None):
                self.rng = np.random.default_rng(seed)

            def act(self, t, state):
                return np.array([0.3 * np.sin(t) + 0.05 * self.rng.standard_normal()])

        path = tmp / "good-session.mcap"
        cfg = SessionConfig("racetrack", "kinematic", "none", seed=3, max_duration=1.5)
        Session(cfg, Hand(), clock="sim", log_path=path).run()
        _LOGS["good"] = path
    return _LOGS["good"]


def _rewrite_log(src: Path, dst: Path, session_text: str, outcome_text: str | None) -> None:
    """A copy of the log ``src`` with other session (and outcome) metadata."""
    from mcap.reader import make_reader

    from mpteleop.logs.copy import write_log_copy

    if "records" not in _LOGS:
        with open(src, "rb") as fh:
            reader = make_reader(fh)
            _LOGS["records"] = list(reader.iter_messages())
    metadata = {"mpteleop.session": {"json": session_text}}
    if outcome_text is not None:
        metadata["mpteleop.outcome"] = {"json": outcome_text}
    write_log_copy(dst, _LOGS["records"], metadata, library="fuzz")


#: Values of other types, out of range or odd (JSON: NaN and Infinity included).
ODD_JSON = [
    "", "x", "racetrack", "moon", "kinematic", "none", "wall", -1, 0, 1, 2, 7, 1.5, -0.0,
    2**63, 2**70, -(2**70), 10**400, 1e300, float("nan"), float("inf"), True, False, None, [],
    [1],
    ["racetrack"], {}, {"a": 1},
]  # fmt: skip


def _odd_description(rng: np.random.Generator, session: dict) -> str:
    import copy
    import json

    s = copy.deepcopy(session)
    for _ in range(int(rng.integers(1, 4))):
        target = s["config"] if isinstance(s.get("config"), dict) and rng.random() < 0.6 else s
        keys = sorted(target)
        extra = ["seed", "scenario", "platform", "condition", "trial", "participant"]
        key = str(rng.choice(keys + extra if target is not s else keys))
        if rng.random() < 0.15:
            target.pop(key, None)
        else:
            target[key] = ODD_JSON[int(rng.integers(len(ODD_JSON)))]
    if rng.random() < 0.05:
        s = ODD_JSON[int(rng.integers(len(ODD_JSON)))]  # not an object at all
    return json.dumps(s) if rng.random() > 0.03 else json.dumps(s)[:-1]


def fuzz_logs(rng: np.random.Generator, tmp: Path) -> None:
    import json
    import warnings

    from mpteleop.app.analyze import analyze_logs
    from mpteleop.app.replay import replay_log
    from mpteleop.logs import read_session

    good = _good_log(tmp)
    if "session" not in _LOGS:
        _LOGS["session"] = read_session(good).session
    path = tmp / "fuzz-session.mcap"
    outcome = None
    if rng.random() < 0.2:
        outcome = json.dumps(ODD_JSON[int(rng.integers(len(ODD_JSON)))])
        if rng.random() < 0.5:
            outcome = json.dumps({"status": json.loads(outcome), "failure": 3})
    _rewrite_log(good, path, _odd_description(rng, _LOGS["session"]), outcome)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            log = read_session(path)
            replay_log(log)
        except ValueError as exc:  # (LogError is one)
            check(str(path) in str(exc), f"replay: message does not name the file: {exc}")
        report = rng.random() < 0.05  # the report too, now and then (figures are slow)
        res = analyze_logs([path, good], tmp / "fuzz-analysis", report=report)
    check(any(o.metrics["log"] == str(good) for o in res.outcomes), "the good log was dropped")
    for name, reason in res.skipped:
        check(name == str(path) and reason.startswith(str(path)), f"skipped: {reason}")


TARGETS = {
    "loop": fuzz_loop,
    "lwpr": fuzz_lwpr,
    "run": fuzz_run,
    "writes": fuzz_writes,
    "cli": fuzz_cli,
    "gym": fuzz_gym,
    "logs": fuzz_logs,
}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=5.0, help="time budget, shared by targets")
    p.add_argument("--targets", default=",".join(TARGETS), help="comma-separated targets")
    p.add_argument("--seed", type=int, default=0, help="base seed (case seeds derive from it)")
    p.add_argument("--show", type=int, default=3, help="failures to print per target")
    args = p.parse_args(argv)
    names = [n for n in args.targets.split(",") if n]
    unknown = [n for n in names if n not in TARGETS]
    if unknown:
        p.error(f"unknown targets {unknown}; valid: {', '.join(TARGETS)}")
    budget = 60.0 * args.minutes / len(names)
    rows = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        if "cli" in names and "run" not in names:
            fuzz_run(np.random.default_rng(0), tmp)  # the good run file the CLI damages
        for j, name in enumerate(names):
            fn = TARGETS[name]
            n = 0
            failures = []
            t_end = time.perf_counter() + budget
            while time.perf_counter() < t_end:
                case_seed = [args.seed, j, n]
                try:
                    fn(np.random.default_rng(case_seed), tmp)
                except Broken as exc:
                    failures.append((case_seed, str(exc)[:300]))
                except Exception:  # noqa: BLE001 - an unexpected exception is a finding too
                    failures.append((case_seed, traceback.format_exc(limit=3)[-600:]))
                n += 1
            rows.append((name, n, failures))
    print(f"{'target':8s} {'cases':>8s} {'broken':>7s}")
    print("-" * 25)
    for name, n, failures in rows:
        print(f"{name:8s} {n:8d} {len(failures):7d}")
    for name, _, failures in rows:
        for seed, what in failures[: args.show]:
            print(f"\n{name} case seed {seed}:\n{what}")
    return 1 if any(f for _, _, f in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
