"""The gait library Γ(ψ): the pipeline of walking-step primitives over heading commands.

Pipeline (the paper's Table 2), all on the full hybrid simulation:

1. the straight periodic gait: the designed virtual constraints
   (:mod:`~mpteleop.biped.design`) and the fixed point ξ* of the simulated step map;
2. the linearised Poincaré map ``δz[k+1] = A δz[k] + B β[k]`` by finite differences of
   simulated steps (:func:`~mpteleop.biped.gait.linearise`);
3. the DLQR gain K (``scipy.linalg.solve_discrete_are``);
4. per heading command ψ, each step uses ``β[k] = −K (z[k] − z(ψ))`` with the desired
   heading ``φ_d = φ[k] + ψ`` (ψ is relative to the heading at the start of the step, so
   the operator steers by heading); a constant ψ gives a periodic turning gait, the
   fixed point of the two-step map (left then right stance), found by iteration and one
   Newton step with a finite-difference Jacobian;
5. the continuous-time HZD controller tracks the steered outputs within each step.

For each ψ the library keeps the fixed-point residual, the eigenvalues of the two-step
closed-loop map, the heading change per step, the step length and duration, the centre of
mass path of the step taken with command ψ from the straight gait with either foot down
(the *primitive*, paper Fig. 4a; ``step_com[i, 0]`` left stance, ``[i, 1]`` right stance,
each in its stance sole's frame, with the next sole's pose ``step_foot``) and of the two
steps of the turning gait (``orbit_com``, ``orbit_offsets``), and the stance soles of the
turning gait (``orbit_feet``).

Negative headings are the mirror images of positive ones (the model is left/right
symmetric; tested on single steps), so only ψ ≥ 0 is simulated.
"""

from __future__ import annotations

import hashlib
import json
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from mpteleop.biped.design import GaitDesign, design_gait
from mpteleop.biped.fastpath import build_step_table
from mpteleop.biped.gait import (
    GaitFell,
    HeadingController,
    StepMap,
    dlqr,
    fixed_point,
    linearise,
    settled_state,
)
from mpteleop.biped.hzd import StepGait
from mpteleop.biped.model import load_g1
from mpteleop.biped.simulate import SimConfig, Walker
from mpteleop.biped.trajopt import PACKAGED_GAIT, gait_digest, load_gait

GAITS = ("optimised", "designed")

#: Bump when the simulation, controller or pipeline changes results (invalidates caches).
GAIT_CODE_VERSION = "4"


@dataclass(frozen=True)
class LibrarySpec:
    """What a gait library is built from.

    Parameters
    ----------
    psi_max : float, default=0.4
        Heading commands ψ ∈ [−psi_max, psi_max], rad: the heading change of one step (the
        paper's range). The optimised steering schedule reaches 0.4 rad: from the straight
        gait a steady turn of up to 0.4 rad either way keeps ≥ 11 mm of centre-of-pressure
        margin over 8 steps (≥ 19.9 mm up to 0.3 rad; ``mpteleop humanoid turns``).
    n_psi : int, default=101
        Number of headings (odd, so ψ = 0 is included).
    design : GaitDesign
        The straight gait's design.
    dt : float, default=0.005
        Integration step, s.
    q_heading, q_state, r_beta : float, defaults 1, 1e-3, 1e-3
        DLQR weights: heading error (1/rad²), each reduced-state coordinate, steering.
        With ``r_beta = 1e-3`` the heading gain is ≈ 1 (the heading loop is deadbeat), so
        one step with command ψ turns the walker by ψ.
    beta_max : float, default=0.4
        Saturation of the steering parameter, rad per step (the turning limit above).
    n_table : int, default=21
        Grid size per axis of the fast path's step table (0.04 rad apart over ±0.4 rad).
    gait : {"optimised", "designed"}, default="optimised"
        The virtual constraints: the trajectory-optimised gait shipped with the package
        (:mod:`mpteleop.biped.trajopt`, made for this ``design`` and ``dt``) or the
        keyframe design itself.
    """

    psi_max: float = 0.4
    n_psi: int = 101
    design: GaitDesign = field(default_factory=GaitDesign)
    dt: float = 0.005
    q_heading: float = 1.0
    q_state: float = 1e-3
    r_beta: float = 1e-3
    beta_max: float = 0.4
    n_table: int = 21
    gait: str = "optimised"

    def __post_init__(self) -> None:
        if self.gait not in GAITS:
            raise ValueError(f"gait must be one of {GAITS}, got {self.gait!r}")
        if not (0 < self.psi_max <= 1.0):
            raise ValueError(f"psi_max must be in (0, 1] rad, got {self.psi_max}")
        if not (isinstance(self.n_psi, int) and self.n_psi >= 1 and self.n_psi % 2 == 1):
            raise ValueError(f"n_psi must be an odd positive integer, got {self.n_psi}")
        if not (isinstance(self.n_table, int) and self.n_table >= 2):
            raise ValueError(f"n_table must be an integer >= 2, got {self.n_table}")
        for name in ("q_heading", "q_state", "r_beta", "beta_max"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")

    @property
    def psi(self) -> np.ndarray:
        """The heading grid, rad, shape (n_psi,)."""
        if self.n_psi == 1:
            return np.zeros(1)
        return np.linspace(-self.psi_max, self.psi_max, self.n_psi)

    def key(self) -> str:
        """Cache key: code version, spec and the pinocchio version."""
        payload = {"code": GAIT_CODE_VERSION, "spec": asdict(self), "pin": pin.__version__}
        if self.gait == "optimised":
            payload["coefficients"] = gait_digest(load_gait(PACKAGED_GAIT)[0])
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


@dataclass
class Controller:
    """The straight gait and its DLQR heading controller, as built."""

    xi_star: np.ndarray
    A: np.ndarray
    B: np.ndarray
    K: np.ndarray
    residual: float
    open_loop_eigenvalues: np.ndarray


def spec_gait(spec: LibrarySpec, bm=None) -> StepGait:
    """The virtual constraints of ``spec`` (see :attr:`LibrarySpec.gait`).

    ValueError if the shipped optimised gait was made for another design or step.
    """
    if spec.gait == "designed":
        return design_gait(bm or load_g1(), spec.design)
    gait, meta = load_gait(PACKAGED_GAIT)
    if GaitDesign(**meta["design"]) != spec.design or float(meta["dt"]) != spec.dt:
        raise ValueError(
            "the shipped optimised gait was made for another design or step; run "
            "`mpteleop humanoid optimise-gait --package`"
        )
    return gait


def _walker(spec: LibrarySpec) -> tuple[StepMap, object]:
    gait = spec_gait(spec)
    bm = load_g1(gait.n_joints)  # the model the gait was made for
    return StepMap(Walker(bm, SimConfig(dt=spec.dt)), gait), bm


def build_controller(spec: LibrarySpec) -> Controller:
    """Steps 1–3 of the pipeline: straight fixed point, linearisation, DLQR gain."""
    step, bm = _walker(spec)
    # the keyframe start is not on the orbit: let its transient die out without the
    # validity checks, then find the fixed point with them
    xi0 = settled_state(bm, step.gait, spec.design, spec.dt)
    xi_star, jac, res = fixed_point(step, xi0, n_iter=1, newton=1)
    a, b = linearise(step, xi_star)
    q = np.diag([spec.q_heading] + [spec.q_state] * len(xi_star))
    k = dlqr(a, b, q, np.array([[spec.r_beta]]))
    return Controller(xi_star, a, b, k, res, np.linalg.eigvals(jac))


def heading_controller(spec: LibrarySpec, ctl: Controller) -> HeadingController:
    """The step controller of a built :class:`Controller`."""
    return HeadingController(ctl.xi_star, ctl.A, ctl.B, ctl.K, spec.beta_max)


def relative_policy(hc: HeadingController, psi: float):
    """``policy(k, ξ)`` of the two-step map under the relative heading command ψ.

    step 0 is a left-stance step (σ = +1), step 1 right (σ = −1); heading error ``e = −ψ``.
    """

    def policy(k: int, xi: np.ndarray) -> float:
        sigma = 1.0 if k % 2 == 0 else -1.0
        return hc.beta_m(-sigma * psi, xi)

    return policy


def gait_entry(spec: LibrarySpec, ctl: Controller, psi: float) -> dict[str, np.ndarray]:
    """Steps 4–5 for one ψ ≥ 0: the turning gait and the primitive (arrays by name)."""
    step, _ = _walker(spec)
    hc = heading_controller(spec, ctl)
    policy = relative_policy(hc, psi)
    try:
        xi, jac, res = fixed_point(step, ctl.xi_star, policy, period=2, n_iter=2, newton=1)
    except GaitFell as exc:
        raise RuntimeError(f"the turning gait of psi = {psi} rad falls ({exc.reason})") from exc
    # the two steps of the turning gait, in the first stance sole's frame (the second
    # step was simulated in stance/swing coordinates: mirror it, then move it to sole 1)
    o1 = step(xi, policy(0, xi))
    o2 = step(o1.xi, policy(1, o1.xi))
    # offsets (x, y, yaw) of the next sole in the current sole's frame, physical signs
    off1 = np.array([o1.offset[0], o1.offset[1], o1.dyaw])
    off2 = _mirror_pose(np.array([o2.offset[0], o2.offset[1], o2.dyaw]))
    feet = np.array([[0.0, 0.0, 0.0], off1, _compose(off1, off2)])
    # the primitives: one step with command ψ from the straight gait, each stance leg
    prim_l = step(ctl.xi_star, policy(0, ctl.xi_star))
    prim_r = step(ctl.xi_star, policy(1, ctl.xi_star))
    heading = 0.5 * (off1[2] + off2[2])
    return {
        "psi": np.array(psi),
        "xi_left": xi,
        "xi_right": o1.xi,
        "residual": np.array(res),
        "eigenvalues": np.linalg.eigvals(jac),
        "heading_change": np.array(heading),
        # forward progress per step: half the stride (sole 0 to sole 2)
        "step_length": np.array(0.5 * float(np.hypot(*feet[2, :2]))),
        "duration": np.array(0.5 * (o1.result.duration + o2.result.duration)),
        "beta": np.array([policy(0, xi), policy(1, o1.xi)]),
        "min_cop_margin": np.array(min(o1.result.min_cop_margin, o2.result.min_cop_margin)),
        # each step's CoM in its own stance sole's frame: [0] left stance, [1] right stance
        "orbit_com": np.stack([_resample(o1.result.com), _mirror_xy(_resample(o2.result.com))]),
        "orbit_offsets": np.stack([off1, off2]),
        "orbit_feet": feet,
        # the primitive of each stance leg, in its stance sole's frame: [0] left, [1] right
        "step_com": np.stack(
            [_resample(prim_l.result.com), _mirror_xy(_resample(prim_r.result.com))]
        ),
        "step_foot": np.stack(
            [
                np.array([prim_l.offset[0], prim_l.offset[1], prim_l.dyaw]),
                _mirror_pose(np.array([prim_r.offset[0], prim_r.offset[1], prim_r.dyaw])),
            ]
        ),
        "step_duration": np.array([prim_l.result.duration, prim_r.result.duration]),
    }


def _mirror_pose(pose: np.ndarray) -> np.ndarray:
    """Left/right mirror of a planar pose (x, y, yaw) → (x, −y, −yaw)."""
    return np.array([pose[0], -pose[1], -pose[2]])


def _compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Planar pose ``b`` given in the frame of pose ``a`` → the parent frame."""
    c, s = np.cos(a[2]), np.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]])


N_PATH = 30


def _resample(com: np.ndarray, n: int = N_PATH) -> np.ndarray:
    """A recorded path (m, 3) resampled to ``n`` points evenly in sample index."""
    com = np.asarray(com, dtype=float)
    u = np.linspace(0.0, len(com) - 1.0, n)
    return np.stack([np.interp(u, np.arange(len(com)), com[:, k]) for k in range(3)], axis=1)


def _mirror_xy(points: np.ndarray) -> np.ndarray:
    out = np.array(points, dtype=float)
    out[:, 1] *= -1.0
    return out


def mirror_entry(entry: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The entry of −ψ from that of ψ (left/right mirror image.

    the left-stance step of −ψ is the mirror of the right-stance step of ψ, and vice versa).
    """
    out = dict(entry)
    out["psi"] = -entry["psi"]
    out["xi_left"], out["xi_right"] = entry["xi_right"].copy(), entry["xi_left"].copy()
    out["heading_change"] = -entry["heading_change"]
    out["beta"] = entry["beta"][::-1].copy()
    for key in ("orbit_com", "step_com"):
        arr = entry[key][::-1].copy()
        arr[..., 1] *= -1.0
        out[key] = arr
    for key in ("orbit_offsets", "step_foot"):
        arr = entry[key][::-1].copy()
        arr[..., 1] *= -1.0
        arr[..., 2] *= -1.0
        out[key] = arr
    off = out["orbit_offsets"]
    out["orbit_feet"] = np.array([[0.0, 0.0, 0.0], off[0], _compose(off[0], off[1])])
    out["step_duration"] = entry["step_duration"][::-1].copy()
    return out


ENTRY_KEYS = (
    "psi",
    "xi_left",
    "xi_right",
    "residual",
    "eigenvalues",
    "heading_change",
    "step_length",
    "duration",
    "beta",
    "min_cop_margin",
    "orbit_com",
    "orbit_offsets",
    "orbit_feet",
    "step_com",
    "step_foot",
    "step_duration",
)


def _entry_job(args):
    spec, ctl, psi = args
    return gait_entry(spec, ctl, psi)


def build_tables(spec: LibrarySpec, workers: int = 1, progress=None) -> dict[str, np.ndarray]:
    """Run the whole pipeline; returns stacked arrays (one row per ψ) plus the controller.

    ``workers`` > 1 spreads the headings over processes; ``progress(done, total)`` is
    called after each heading.
    """
    ctl = build_controller(spec)
    psis = spec.psi
    n = len(psis)
    # ψ ≥ 0 by index; ψ_i < 0 is the mirror of ψ_{n−1−i} (the grid is symmetric)
    positive = [i for i in range(n) if i >= n // 2]
    jobs = [(spec, ctl, float(abs(psis[i]))) for i in positive]
    entries: dict[int, dict] = {}
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for k, e in enumerate(pool.map(_entry_job, jobs)):
                entries[positive[k]] = e
                if progress:
                    progress(k + 1, len(jobs))
    else:
        for k, job in enumerate(jobs):
            entries[positive[k]] = _entry_job(job)
            if progress:
                progress(k + 1, len(jobs))
    rows = [entries[i] if i >= n // 2 else mirror_entry(entries[n - 1 - i]) for i in range(n)]
    for i, r in enumerate(rows):
        r["psi"] = np.array(psis[i])
    tables = {k: np.stack([r[k] for r in rows]) for k in ENTRY_KEYS}
    # the fast path's step table, from steps that measure (not stop at) the margins
    gait = spec_gait(spec)
    bm = load_g1(gait.n_joints)
    free = StepMap(Walker(bm, SimConfig(dt=spec.dt, check_falls=False)), gait)
    tables.update(build_step_table(free, ctl.xi_star, spec.beta_max, spec.n_table))
    tables.update(
        xi_star=ctl.xi_star,
        A=ctl.A,
        B=ctl.B,
        K=ctl.K,
        straight_residual=np.array(ctl.residual),
        open_loop_eigenvalues=ctl.open_loop_eigenvalues,
    )
    return tables


def default_cache_dir() -> Path:
    """``$MPTELEOP_CACHE`` or ``~/.cache/mpteleop``, subfolder ``humanoid``."""
    root = os.environ.get("MPTELEOP_CACHE") or os.path.join(Path.home(), ".cache", "mpteleop")
    return Path(root) / "humanoid"


def cache_path(spec: LibrarySpec, cache_dir: Path | None = None) -> Path:
    """Cache file of ``spec`` in ``cache_dir`` (default: :func:`default_cache_dir`)."""
    return Path(cache_dir or default_cache_dir()) / f"gait_library_{spec.key()}.npz"


def save_tables(path: Path, spec: LibrarySpec, tables: dict[str, np.ndarray]) -> None:
    """Write ``tables`` with the spec and its key to ``path`` (atomic replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    spec_json = json.dumps(asdict(spec), sort_keys=True)
    np.savez_compressed(tmp, key=np.array(spec.key()), spec_json=np.array(spec_json), **tables)
    os.replace(tmp, path)


def load_tables(path: Path, spec: LibrarySpec) -> dict[str, np.ndarray]:
    """Tables of a cache file; ValueError if it was built by other code or another spec."""
    with np.load(path) as f:
        key = str(f["key"])
        if key != spec.key():
            raise ValueError(
                f"gait library cache {path} has key {key}, the code wants {spec.key()}"
            )
        return {k: f[k] for k in f.files if k not in ("key", "spec_json")}


def spec_of_file(path: Path) -> LibrarySpec:
    """The :class:`LibrarySpec` a cache file was built from."""
    with np.load(path) as f:
        data = json.loads(str(f["spec_json"]))
    data["design"] = GaitDesign(**data["design"])
    data.setdefault("gait", "designed")  # files from before the optimised gait
    return LibrarySpec(**data)


def stored_key(path: Path) -> str:
    """The cache key recorded in a cache file."""
    with np.load(path) as f:
        return str(f["key"])
