"""The commands of ``mpteleop humanoid``: gait library, fast-path check, gait optimisation.

Each command takes the parsed arguments of its parser (:mod:`mpteleop.cli.humanoid`) and
returns the exit status.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import json
import platform
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy
import pinocchio
import scipy

import mpteleop
from mpteleop.biped.design import GaitDesign
from mpteleop.biped.gait_library import GaitLibrary
from mpteleop.biped.library import (
    GAIT_CODE_VERSION,
    LibrarySpec,
    cache_path,
    default_cache_dir,
    load_tables,
    save_tables,
)
from mpteleop.biped.optimise import GaitRecipe, optimise, optimise_steered_gait, steady_turns
from mpteleop.biped.optimise import optimise_gait as run_optimisation
from mpteleop.biped.trajopt import (
    TrajOptConfig,
    gait_digest,
    load_gait,
    packaged_gait,
    save_gait,
)
from mpteleop.figures.biped import draw_library, draw_walker_animation, draw_walker_frames
from mpteleop.humanoid.verify import compare_models
from mpteleop.validators import UsageError


def library_spec(args):
    """The :class:`~mpteleop.biped.library.LibrarySpec` of the library options."""
    return LibrarySpec(
        n_psi=args.n_psi, psi_max=args.psi_max, beta_max=args.psi_max, n_table=args.n_table
    )


def build_library(args) -> int:
    """Compute (or load) the gait library and cache it."""
    spec = library_spec(args)
    path = cache_path(spec, args.cache_dir)
    if path.exists() and not args.force:
        t0 = time.perf_counter()
        GaitLibrary(spec, load_tables(path, spec))
        print(f"cache hit: {path} (loaded in {time.perf_counter() - t0:.2f} s)")
        return 0
    if path.exists():
        path.unlink()
    t0 = time.perf_counter()

    def progress(done, total):
        print(f"  heading {done}/{total}  {time.perf_counter() - t0:7.1f} s", file=sys.stderr)

    lib = GaitLibrary.load(
        spec, args.cache_dir, build=True, workers=args.workers, progress=progress
    )
    print(f"built {spec.n_psi} headings in {time.perf_counter() - t0:.1f} s -> {path}")
    if args.out:
        save_tables(Path(args.out), spec, lib.tables)
        print(f"copy: {args.out}")
    _print_summary(lib)
    return 0


def _print_summary(lib, every: int = 10) -> None:
    s = lib.summary()
    print("   psi   residual  |eig|max  dheading  length  duration  cop_margin")
    n = len(s["psi"])
    for i in sorted(set(range(0, n, max(1, n // every))) | {n - 1}):
        print(
            f"{s['psi'][i]:+6.3f}  {s['residual'][i]:.1e}  {s['spectral_radius'][i]:8.2e}"
            f"  {s['heading_change'][i]:+.4f}  {s['step_length'][i]:.4f}"
            f"  {s['duration'][i]:.4f}    {s['min_cop_margin'][i] * 1000:6.2f} mm"
        )
    t = lib.tables
    print(
        f"straight gait residual {float(t['straight_residual']):.1e}; DLQR heading gain "
        f"{float(t['K'][0, 0]):.4f}; all closed-loop eigenvalues inside the unit circle: "
        f"{bool((s['spectral_radius'] < 1).all())}"
    )


def summary(args) -> int:
    """Print the per-heading table of a cached library."""
    _print_summary(GaitLibrary.load(library_spec(args), args.cache_dir), every=args.rows)
    return 0


def verify_fast_path(args) -> int:
    """Walk a circle with both models; print their largest differences."""
    lib = GaitLibrary.load(library_spec(args), args.cache_dir)
    rep = compare_models(lib, n_steps=args.steps, radius=args.radius)
    for k, v in rep.items():
        print(f"{k:>28s}: {v:.6g}" if isinstance(v, float) else f"{k:>28s}: {v}")
    return 0


def animate(args) -> int:
    """Draw the walker as a film strip (.png) or an animation (.gif)."""
    lib = GaitLibrary.load(library_spec(args), args.cache_dir)
    if str(args.out).endswith(".gif"):
        out = draw_walker_animation(lib, Path(args.out), n_steps=args.steps, psi=args.psi)
    else:
        out = draw_walker_frames(lib, Path(args.out), n_steps=args.steps, psi=args.psi)
    print(f"wrote {out}")
    return 0


def figures(args) -> int:
    """Draw the library figures."""
    lib = GaitLibrary.load(library_spec(args), args.cache_dir)
    for out in draw_library(lib, Path(args.out)):
        print(f"wrote {out}")
    return 0


def gait_recipe(args):
    """The :class:`~mpteleop.biped.optimise.GaitRecipe` of ``optimise-gait`` options."""
    recipe = GaitRecipe()
    straight = replace(
        recipe.straight,
        min_margin=args.min_margin,
        max_iter=args.iterations,
        cost_iter=args.cost_iterations,
        cost_phase=not args.no_cost_phase,
        solver=args.solver,
        step_bound=args.step_bound,
        restore_iter=args.restore_iterations,
    )

    turning = replace(
        recipe.turning, max_iter=args.turn_iterations, restore_iter=args.turn_restore_iterations
    )
    # --turn 0: no steering optimisation, so no continuation either
    warm = tuple(args.warm_turns) if args.turn > 0 else ()
    try:
        steered = None
        if iterations := _steered_iterations(args):
            steered = TrajOptConfig(
                min_margin=args.steered_min_margin,
                solver="ipopt",
                cost_iter=iterations,
                step_bound=args.steered_step_bound,
                restore_iter=args.steered_restore_iterations,
            )
        return replace(
            recipe,
            straight=straight,
            turn=args.turn,
            warm_turns=warm,
            turning=turning,
            dt=args.dt,
            joints=args.joints,
            steered=steered,
        )
    except ValueError as exc:
        raise UsageError(f"optimise-gait: {exc}") from None


def _steered_iterations(args) -> int:
    """``--steered-cost-iterations``, or 0 with ``--turn 0`` (no schedule to hold)."""
    return args.steered_cost_iterations if args.turn > 0 else 0


def gait_command(args) -> str:
    """The ``optimise-gait`` command with every setting of ``args`` spelled out."""
    words = [
        "mpteleop humanoid optimise-gait",
        f"--turn {args.turn!r}",
        f"--warm-turns={','.join(repr(t) for t in (args.warm_turns if args.turn > 0 else []))}",
        f"--min-margin {args.min_margin!r}",
        f"--iterations {args.iterations}",
        f"--cost-iterations {args.cost_iterations}",
        f"--solver {args.solver}",
        f"--restore-iterations {args.restore_iterations}",
        f"--turn-iterations {args.turn_iterations}",
        f"--turn-restore-iterations {args.turn_restore_iterations}",
        f"--dt {args.dt!r}",
        f"--joints {args.joints}",
    ]
    steered = _steered_iterations(args)
    words.append(f"--steered-cost-iterations {steered}")
    if steered:
        words += [
            f"--steered-min-margin {args.steered_min_margin!r}",
            f"--steered-step-bound {args.steered_step_bound!r}",
            f"--steered-restore-iterations {args.steered_restore_iterations}",
        ]
    if args.step_bound is not None:
        words.append(f"--step-bound {args.step_bound!r}")
    if args.no_cost_phase:
        words.append("--no-cost-phase")
    if args.start:
        words.append(f"--start {args.start}")
    return " ".join(words)


def gait_cache_key(recipe, start_digest: str | None = None) -> str:
    """Cache key of an optimised gait: code version, recipe and the first iterate's digest."""
    payload = {"code": GAIT_CODE_VERSION, "recipe": recipe.settings()}
    if start_digest is not None:
        payload["start"] = start_digest
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


def straight_cache_key(recipe, start_digest: str | None = None) -> str:
    """Cache key of the straight gait kept between the two optimisations.

    The recipe without its steering part: changing the steering settings does not re-run
    the straight optimisation.
    """
    straight = replace(recipe, turn=0.0, warm_turns=(), turning=GaitRecipe().turning, steered=None)
    return gait_cache_key(straight, start_digest)


def _version_of(distribution: str) -> str:
    """The installed version of ``distribution``, or ``"not installed"``."""
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _code_version() -> dict:
    """Versions the optimisation ran with: the package, the git commit, the libraries."""
    here = Path(mpteleop.__file__).parent
    commit = "unknown"
    try:
        head = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True
        )
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--", "."],
            capture_output=True,
            text=True,
        )
        if head.returncode == 0:
            commit = head.stdout.strip() + ("+modified" if dirty.stdout.strip() else "")
    except OSError:
        pass
    return {
        "gait_code_version": GAIT_CODE_VERSION,
        "mpteleop": mpteleop.__version__,
        "git_commit": commit,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pinocchio.__version__,
        "casadi": _version_of("casadi"),
    }


def optimise_gait(args) -> int:
    """Optimise the gait (or load it from the cache) and write the copies asked for."""
    recipe = gait_recipe(args)
    start = load_gait(Path(args.start))[0] if args.start else None
    if start is not None and start.n_joints != recipe.joints:
        raise UsageError(
            f"optimise-gait: --start {args.start} is a gait of the {start.n_joints}-joint "
            f"model, not of --joints {recipe.joints}"
        )
    gait, meta = _optimised(args, recipe, start)
    packaged = [packaged_gait(recipe.joints)] if args.package else []
    for out in ([Path(args.out)] if args.out else []) + packaged:
        save_gait(out, gait, meta)
        print(f"copy: {out}")
    shown = ("straight", "orbit", "turning", "steered", "digest")
    print(json.dumps({k: meta[k] for k in shown if k in meta}, indent=1))
    return 0


def _optimised(args, recipe, start):
    """``(gait, meta)`` of ``recipe`` from the cache, or optimised and cached.

    With a steered cost phase its start is the recipe without it
    (:meth:`~mpteleop.biped.optimise.GaitRecipe.before_steered`), itself from the cache
    or optimised and cached (``--force`` re-runs only the steered phase then).
    """
    start_digest = None if start is None else gait_digest(start)
    key = gait_cache_key(recipe, start_digest)
    cache = Path(args.cache_dir or default_cache_dir()) / f"optimised_gait_{key}.npz"
    t0 = time.perf_counter()
    if cache.exists() and not args.force:
        gait, meta = load_gait(cache)
        print(f"cache hit: {cache} (loaded in {time.perf_counter() - t0:.2f} s)")
        return gait, meta
    before = None
    if recipe.steered is not None:
        # --force re-runs the steered phase only: its start stays cached
        unsteered = {"steered_cost_iterations": 0, "force": False}
        before_args = argparse.Namespace(**{**vars(args), **unsteered})
        before = _optimised(before_args, recipe.before_steered(), start)
    t0 = time.perf_counter()
    command, code = gait_command(args), _code_version()
    print(f"{command}\n{code}", flush=True)

    def log(text: str) -> None:
        print(f"[{time.perf_counter() - t0:7.1f} s] {text}", flush=True)

    if before is None:
        straight_key = straight_cache_key(recipe, start_digest)
        straight_file = cache.parent / f"optimised_straight_{straight_key}.npz"
        gait, meta = run_optimisation(
            recipe, log=log, start=start, straight_file=straight_file, workers=args.workers
        )
        if start is not None:
            meta["start"] = {"file": str(args.start), "digest": gait_digest(start)}
    else:
        gait, meta = optimise_steered_gait(recipe, *before, log=log, workers=args.workers)
        meta["before_steered"] = {k: before[1][k] for k in ("key", "digest", "seconds")}
    meta["seconds"] = time.perf_counter() - t0
    meta.update(command=command, code=code, key=key, digest=gait_digest(gait))
    save_gait(cache, gait, meta)
    print(f"optimised in {meta['seconds']:.0f} s -> {cache}")
    return gait, meta


def turns(args) -> int:
    """Print the CoP margins of steady turns."""
    spec = LibrarySpec()
    design, dt = spec.design, spec.dt
    name = args.gait or f"the shipped {args.joints}-joint gait"
    path = Path(args.gait) if args.gait else packaged_gait(args.joints)
    gait, meta = load_gait(path)  # a gait file of optimise-gait records its design and step
    design = GaitDesign(**meta["design"]) if "design" in meta else design
    dt = float(meta.get("dt", dt))
    rows = steady_turns(gait, args.turns, args.steps, design=design, dt=dt)
    print(
        f"steady turns of {name} ({gait.n_joints} joints), {args.steps} steps from the "
        "straight orbit (full simulation, falls not stopping it)"
    )
    print("turn [rad/step]  direction  first step [mm]  later [mm]  tilt [mrad]  saturated  dyaw")
    for r in rows:
        print(
            f"{r['turn']:15.3f}  {r['direction']:>9}  {r['first_margin'] * 1000:15.1f}  "
            f"{r['later_margin'] * 1000:10.1f}  {r['max_tilt'] * 1000:11.1f}  "
            f"{r['saturated']:9d}  {r['heading_change']:+.3f}"
        )
    return 0


def search_design(args) -> int:
    """Search the keyframe design for the largest CoP margin; print the best."""
    best, margin, res = optimise(turn=args.turn, max_evals=args.evals)
    print(f"best margin {margin * 1000:.2f} mm after {res.nfev} evaluations")
    print(best)
    return 0
