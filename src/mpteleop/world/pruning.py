"""Pruning motion primitives against an occupancy grid.

A primitive switched to at the current state is **safe** when, at every one of its M
samples ``t_j`` over the horizon (default: the primitive's duration T),

    clearance(x(t_j)) ≥ r + m + v_j·L + b(v_j) + v̂·Δt/2,

with ``r`` the footprint radius, ``m`` the margin, ``v_j`` the planar speed at the sample,
``L`` the latency (the time until a new decision takes effect), ``b(v)`` the braking
distance (``v²/(2·a_max)``, or, without ``a_max``, ``v·τ/2``: the distance the library's
own stop blend of duration τ covers), ``v̂`` the primitive's largest sample speed and
``Δt`` the sample spacing (a point between two samples is within ``v̂·Δt/2`` of one of
them). ``clearance`` is the grid's lower bound (:meth:`OccupancyGrid.clearance`), so a
primitive found safe keeps the footprint plus margin off every blocked cell along the
whole continuous trajectory, and can still stop.

When the robot is already inside its envelope (its own clearance below what is required
at its speed, e.g. after a tracking error or a map update), a primitive that never comes
closer to an obstacle than the robot is now, and ends farther from it, also passes
(``escape``): the robot may drive away from an obstacle but never towards it.

Two ways to the same rule. A forward-arc library of several axes checked whole is pruned
by its distinct (v_x, ω) pairs (:func:`planar_pairs` of them; v_z moves only z, so each
v_z value is checked once, against the altitude limits alone) in a fused compiled kernel
(:mod:`mpteleop.world._prune_kernel`); its safe set is the product of the safe pairs and
the v_z values within the limits. One-axis libraries, other libraries and given
``indices`` evaluate every primitive's samples (``method="samples"``). The two agree to
rounding (margins within 1e-9 m), except that a sample within rounding of a cell's edge
takes the smaller bound of the two cells by pairs (never a larger one).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mpteleop.primitives.kinematics import QUADRATURE, MotionState, blend_terms
from mpteleop.primitives.library import ForwardArcLibrary, PrimitiveLibrary
from mpteleop.validators import real_scalar
from mpteleop.world import _prune_kernel as kernel
from mpteleop.world.grid import OccupancyGrid

__all__ = ["PruneResult", "Pruner", "SafetyConfig", "planar_pairs"]

#: How :meth:`Pruner.check` may prune: the fastest that applies, per primitive's samples,
#: or by (v_x, ω) pairs (a forward-arc library checked whole).
METHODS = ("auto", "samples", "pairs")


@dataclass(frozen=True)
class SafetyConfig:
    """How primitives are checked against the map.

    Parameters
    ----------
    footprint_radius : float, default=0.2
        Radius of a disc that contains the robot, m.
    margin : float, default=0.05
        Extra distance kept from obstacles, m (tracking error, map error).
    latency : float, default=0.1
        Time from sensing to the command taking effect, s (one 10 Hz input tick).
    max_deceleration : float or None, default=None
        Braking deceleration, m/s²; None: that of the library's stop blend
        (braking distance ``v·τ/2``).
    n_samples : int, default=20
        Samples M per primitive over the horizon.
    horizon : float or None, default=None
        Checked time span, s; None: the primitive duration T.
    altitude_limits : tuple (z_min, z_max) or None, default=None
        Heights a flying robot must stay within over the horizon, m.
    max_age : float, default=1.0
        Age beyond which a map is stale, s: with a stale map nothing is safe.
    """

    footprint_radius: float = 0.2
    margin: float = 0.05
    latency: float = 0.1
    max_deceleration: float | None = None
    n_samples: int = 20
    horizon: float | None = None
    altitude_limits: tuple[float, float] | None = None
    max_age: float = 1.0

    def __post_init__(self) -> None:
        for name in ("footprint_radius", "margin", "latency"):
            if not real_scalar(name, getattr(self, name)) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        a = self.max_deceleration
        if a is not None and not real_scalar("max_deceleration", a) > 0:
            raise ValueError(f"max_deceleration must be > 0 m/s² or None, got {a!r}")
        n = self.n_samples
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ValueError(f"n_samples must be an integer >= 2, got {n!r}")
        if self.horizon is not None and not real_scalar("horizon", self.horizon) > 0:
            raise ValueError(f"horizon must be > 0 s or None, got {self.horizon!r}")
        lim = self.altitude_limits
        if lim is not None:
            if len(lim) != 2 or not all(math.isfinite(real_scalar("altitude", v)) for v in lim):
                raise ValueError(f"altitude_limits must be (z_min, z_max) in m, got {lim!r}")
            if not lim[0] < lim[1]:
                raise ValueError(f"altitude_limits need z_min < z_max, got {lim!r}")
        if not real_scalar("max_age", self.max_age) > 0:
            raise ValueError(f"max_age must be > 0 s, got {self.max_age!r}")


@dataclass(frozen=True)
class PruneResult:
    """The check of K primitives at one state.

    Attributes
    ----------
    safe : ndarray (K,) of bool
        Primitives that may be executed.
    margin : ndarray (K,)
        Smallest ``clearance − required`` over each primitive's samples, m (≥ 0 when
        safe by the rule; the escape rule may pass a negative one).
    clearance : float
        The robot's own clearance now, m.
    escape : bool
        Whether the escape rule was used (the robot was inside its envelope).
    reason : str
        ``""``, or why nothing is safe: ``"blocked"``, ``"stale map"``, ``"no map"``.
    """

    safe: np.ndarray
    _margin: np.ndarray | Callable[[], np.ndarray] = field(repr=False)
    clearance: float
    escape: bool
    reason: str

    @property
    def margin(self) -> np.ndarray:
        """Smallest ``clearance − required`` (K,), m (computed on first use by pairs)."""
        m = self._margin
        if callable(m):
            m = m()
            object.__setattr__(self, "_margin", m)
        return m

    @property
    def n_safe(self) -> int:
        """Number of safe primitives."""
        return int(np.count_nonzero(self.safe))


class Pruner:
    """Checks primitives of a library against an occupancy grid.

    Parameters
    ----------
    grid : OccupancyGrid or None
        The map (None: no map yet; nothing is safe).
    config : SafetyConfig, optional
    """

    def __init__(self, grid: OccupancyGrid | None, config: SafetyConfig | None = None) -> None:
        self.grid = grid
        self.config = config or SafetyConfig()

    def update(self, grid: OccupancyGrid | None) -> None:
        """Replace the map (atomic: the next check uses the new one)."""
        self.grid = grid

    def times(self, library: PrimitiveLibrary) -> np.ndarray:
        """Sample times (M,) over the horizon, s."""
        horizon = self.config.horizon or library.duration
        return np.linspace(0.0, min(horizon, library.duration), self.config.n_samples)

    def required(self, speed: np.ndarray, library: PrimitiveLibrary) -> np.ndarray:
        """Clearance needed at planar speeds ``speed`` (...,) m/s, m (without sampling)."""
        cfg = self.config
        if cfg.max_deceleration is None:
            braking = speed * library.transition_time / 2.0
        else:
            braking = speed**2 / (2.0 * cfg.max_deceleration)
        return cfg.footprint_radius + cfg.margin + speed * cfg.latency + braking

    def check(
        self,
        library: PrimitiveLibrary,
        state: MotionState,
        indices: np.ndarray | None = None,
        now: float | None = None,
        *,
        method: str = "auto",
    ) -> PruneResult:
        """Check primitives (flat ``indices``, all if None) switched to at ``state``.

        ``now`` (s, default ``state.t``) is compared with the map's stamp for staleness.
        ``method``: ``"auto"`` prunes a forward-arc library of several axes checked whole
        by its (v_x, ω) pairs and everything else per primitive's samples; ``"samples"``
        and ``"pairs"`` force one (``"pairs"`` needs a forward-arc library and no
        ``indices``).
        """
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        by_pairs = isinstance(library, ForwardArcLibrary) and indices is None
        if method == "pairs" and not by_pairs:
            raise ValueError("pruning by pairs needs a forward-arc library checked whole")
        if self.grid is not None and _layers(self.grid) is None:
            if method == "pairs":
                raise ValueError("pruning by pairs needs occupancy grids (or a view of them)")
            by_pairs = False
        by_pairs = by_pairs and (method == "pairs" or (method == "auto" and library.space.ndim > 1))
        k = library.size if indices is None else int(np.asarray(indices).size)
        grid = self.grid
        now = state.t if now is None else float(now)
        if grid is None or grid.is_stale(now, self.config.max_age):
            reason = "no map" if grid is None else "stale map"
            return PruneResult(np.zeros(k, bool), np.full(k, -np.inf), 0.0, False, reason)
        here = float(grid.clearance(state.position[None])[0])
        if k == 0:
            return PruneResult(np.zeros(0, bool), np.zeros(0), here, False, "blocked")
        if by_pairs:
            assert isinstance(library, ForwardArcLibrary)
            return self._check_pairs(grid, library, state, here)
        times = self.times(library)
        out = library.evaluate(state, indices, times, order=0)
        x = out["x"]  # (K, M, 3)
        # planar speed of a forward-arc primitive: its blended forward speed |v_x(t)|
        speed = np.abs(out["command"][..., 0])
        dt = times[1] - times[0]
        need = self.required(speed, library) + speed.max(axis=1, keepdims=True) * (dt / 2.0)
        clear = grid.clearance(x)
        margin = (clear - need).min(axis=1)
        safe = margin >= 0.0
        lim = self.config.altitude_limits
        if lim is not None:
            z = x[..., 2]
            safe &= (z.min(axis=1) >= lim[0]) & (z.max(axis=1) <= lim[1])
        escape = False
        if not safe.any() and here < float(self.required(np.array(speed[0, 0]), library)):
            # inside the envelope: allow what never comes closer than the robot is now
            escape = True
            safe = (clear.min(axis=1) >= here - 1e-9) & (clear[:, -1] > here)
            if lim is not None:
                safe &= (x[..., 2].min(axis=1) >= lim[0]) & (x[..., 2].max(axis=1) <= lim[1])
        return PruneResult(safe, margin, here, escape, "" if safe.any() else "blocked")

    def _check_pairs(
        self, grid, library: ForwardArcLibrary, state: MotionState, here: float
    ) -> PruneResult:
        """The rule over a whole forward-arc library, by (v_x, ω) pairs and v_z values."""
        vx, omega, vz = _channel_values(library)
        tau = library.transition_time
        times = self.times(library)
        base, ages, pdel, breaks = blend_terms(state, tau)
        dvs = vx - state.command[0]
        speed = np.empty((vx.size, times.size))
        kernel.channel_table(base, ages, pdel, dvs, times, tau, 0, speed)
        np.abs(speed, out=speed)
        dt = times[1] - times[0]
        need = self.required(speed, library) + speed.max(axis=1, keepdims=True) * (dt / 2.0)
        a = np.empty((omega.size, times.size, 2))
        b = np.empty_like(a)
        kernel.planar_tables(
            state.position,
            state.yaw,
            base,
            ages,
            pdel,
            omega - state.command[1],
            times,
            breaks,
            tau,
            *QUADRATURE,
            a,
            b,
        )
        grids = _layers(grid)
        assert grids is not None  # checked by the caller
        layers = [_layer_inputs(g, a, b) for g in grids]
        planar = np.ones((vx.size, omega.size), bool)
        for qa, qb, fixed in layers:
            part = np.empty_like(planar)
            kernel.safe_pairs(qa, qb, dvs, need, part, *fixed)
            planar &= part

        def margins() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            """Margin, smallest clearance after the first sample, last clearance (X, W), m.

            Of the smallest clearance of the layers, as the sample path takes it.
            """
            best = np.full((3, vx.size, omega.size), np.inf)
            for qa, qb, fixed in layers:
                out = np.empty_like(best)
                kernel.check_pairs(qa, qb, dvs, need, out[0], out[1], out[2], *fixed)
                np.minimum(best, out, out=best)
            return best[0], best[1], best[2]

        lim = self.config.altitude_limits
        if lim is None:
            level = np.ones(vz.size, bool)
        else:
            z = np.empty((vz.size, times.size))
            dzs = vz - state.command[2]
            kernel.height_table(state.position[2], base, ages, pdel, dzs, times, tau, z)
            level = (z.min(axis=1) >= lim[0]) & (z.max(axis=1) <= lim[1])
        escape = False
        pair_margin: np.ndarray | None = None
        if not (planar.any() and level.any()):
            if here < float(self.required(np.array(speed[0, 0]), library)):
                escape = True
                pair_margin, cmin, cend = margins()
                # ``cmin`` is over the samples after the first (the robot's position, whose
                # clearance is ``here``); "ends farther" by more than rounding (1e-9 m),
                # so a primitive that does not move (its speed cancels to rounding) never
                # passes
                planar = (cmin >= here - 1e-9) & (cend > here + 1e-9)
        safe = _spread(library, planar, level)
        safe_any = bool(planar.any() and level.any())

        def full_margin() -> np.ndarray:
            return _spread(library, margins()[0] if pair_margin is None else pair_margin, None)

        return PruneResult(safe, full_margin, here, escape, "" if safe_any else "blocked")


def _layers(grid) -> tuple[OccupancyGrid, ...] | None:
    """The occupancy grids whose smallest clearance ``grid`` is (None: not known).

    An :class:`OccupancyGrid` is its own one layer; a view of several (``layers``, e.g.
    a map and a scan) is theirs.
    """
    if isinstance(grid, OccupancyGrid):
        return (grid,)
    layers = getattr(grid, "layers", None)
    if isinstance(layers, tuple) and layers and all(isinstance(g, OccupancyGrid) for g in layers):
        return layers
    return None


def _layer_inputs(
    grid: OccupancyGrid, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray, tuple[Any, ...]]:
    """Grid-frame tables ``qa``, ``qb`` (W, M, 2) of world ones, and the grid's kernel inputs."""
    qa = np.ascontiguousarray(grid.to_grid(a))
    c, s = math.cos(grid.origin[2]), math.sin(grid.origin[2])
    qb = np.stack((c * b[..., 0] + s * b[..., 1], -s * b[..., 0] + c * b[..., 1]), axis=-1)
    res = grid.resolution
    fixed: tuple[Any, ...] = (
        grid.distance,
        res,
        res / math.sqrt(2.0),
        grid.shape[1] * res,
        grid.shape[0] * res,
        grid.unknown_is_occupied,
    )
    return qa, qb, fixed


def _channel_values(library: ForwardArcLibrary) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The values (X,), (W,), (Z,) of v_x, ω and v_z over the library (one if fixed)."""
    space = library.space
    out = []
    for name in ("v_x", "omega", "v_z"):
        if name in space.names:
            out.append(space.grids[space.names.index(name)].values)
        else:
            out.append(np.array([float(library.fixed[name])]))
    return out[0], out[1], out[2]


def planar_pairs(library: PrimitiveLibrary) -> int:
    """Trajectories a check of the whole library evaluates.

    A forward-arc library: its distinct (v_x, ω) pairs (v_z moves only z); any other
    library: its size.
    """
    if not isinstance(library, ForwardArcLibrary):
        return library.size
    vx, omega, _ = _channel_values(library)
    return int(vx.size * omega.size)


def _spread(library: ForwardArcLibrary, planar: np.ndarray, level: np.ndarray | None):
    """Per-pair values (X, W) spread over the flat library (N,).

    With ``level`` (Z,): the product mask ``planar[v_x, ω] & level[v_z]``.
    """
    names = library.space.names
    if "v_x" in names and "omega" in names and names.index("omega") < names.index("v_x"):
        planar = planar.T
    shape = library.space.shape
    pshape = [n if name in ("v_x", "omega") else 1 for name, n in zip(names, shape, strict=True)]
    p = planar.reshape(pshape)
    if level is None:
        return np.broadcast_to(p, shape).reshape(-1)
    if "v_z" not in names:
        return p.reshape(-1) & bool(level[0])
    dz = names.index("v_z")
    out = np.repeat(p, shape[dz], axis=dz)  # 3× faster than a broadcast logical_and
    if not level.all():
        out[(slice(None),) * dz + (~level,)] = False
    return out.reshape(-1)
