"""`GaitLibrary`: walking-step primitives indexed by the heading command ψ.

It is a :class:`~mpteleop.primitives.library.PrimitiveLibrary`, the interface the
selector, the policies and the teleoperation loop use (``space``, ``size``,
``commands``, ``duration``, ``transition_time``, ``evaluate``), with one action axis
``psi`` (rad). Its ``commands`` are the unicycle equivalents of the steps
(``v_x`` = step length / duration, ``ω`` = heading change / duration): the loop's
executed trajectory is then the planar approximation of the walk that the intent model
reasons about, while the biped vehicle executes the real steps of the selected ψ.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from mpteleop.actions import ActionGrid, ActionSpace
from mpteleop.biped.library import (
    LibrarySpec,
    build_tables,
    cache_path,
    load_tables,
    save_tables,
    stored_key,
)
from mpteleop.primitives.kinematics import MotionState
from mpteleop.primitives.library import (
    LibraryConfig,
    forward_arcs,
    sample_times,
    switched_outputs,
    table_lookup,
)

#: The library shipped with the package (the default spec), used when not in the cache.
PACKAGED = Path(__file__).parent / "data" / "gait_library.npz"


class GaitLibrary:
    """Primitives = walking steps at heading commands ψ (one per grid value).

    Parameters
    ----------
    spec : LibrarySpec
    tables : dict
        The arrays of :func:`~mpteleop.biped.library.build_tables` (one row per ψ).
    """

    def __init__(self, spec: LibrarySpec, tables: dict[str, np.ndarray]) -> None:
        self.spec = spec
        self.tables = tables
        psi = np.asarray(tables["psi"], dtype=float)
        if psi.shape != (spec.n_psi,) or not np.allclose(psi, spec.psi):
            raise ValueError("tables do not match the spec's heading grid")
        duration = float(np.mean(tables["duration"]))
        self.space = ActionSpace(
            (ActionGrid("psi", -spec.psi_max, spec.psi_max, spec.n_psi, "rad"),)
        )
        self.kind = "ground"
        self.fixed = {"v_x": 0.0, "omega": 0.0, "v_z": 0.0}
        self.config = LibraryConfig(duration=duration, transition_time=0.5 * duration)
        table = np.zeros((spec.n_psi, 3))
        table[:, 0] = np.asarray(tables["step_length"]) / np.asarray(tables["duration"])
        table[:, 1] = np.asarray(tables["heading_change"]) / np.asarray(tables["duration"])
        self._table = table

    @property
    def size(self) -> int:
        """Number of primitives N (heading commands)."""
        return self.space.size

    @property
    def duration(self) -> float:
        """Primitive length T: the mean step duration, s."""
        return self.config.duration

    @property
    def transition_time(self) -> float:
        """Blend time τ of a switch: half a step, s."""
        return self.config.transition_time

    @property
    def stop_command(self) -> np.ndarray:
        """The stop command: zero speed and yaw rate."""
        return np.zeros(3)

    def commands(self, indices: np.ndarray | int | None = None) -> np.ndarray:
        """Unicycle equivalents ``(v_x, ω, 0)`` of the steps at flat indices (all if None)."""
        return table_lookup(self._table, indices)

    def default_times(self) -> np.ndarray:
        """``config.n_samples`` evenly spaced times (M,) over [0, T], s."""
        return np.linspace(0.0, self.duration, self.config.n_samples)

    def evaluate(self, state: MotionState, indices=None, times=None, order: int = 4):
        """Flat outputs (K, M, 3) / (K, M) of the steps' planar equivalents switched to."""
        times = sample_times(times, self.duration, self.config.n_samples)
        return switched_outputs(self.commands(indices), state, times, self.transition_time, order)

    def end_points(self, state: MotionState, indices=None) -> tuple[np.ndarray, np.ndarray]:
        """Positions (K, 3) m and yaws (K,) rad at ``T`` of the primitives."""
        out = self.evaluate(state, indices, np.array([self.duration]), order=0)
        return out["x"][:, 0], out["yaw"][:, 0]

    def forward_arcs(self, position, yaw: float, indices=None, times=None, order: int = 4):
        """Pure arcs of Eq. (1) from a pose, every step's equivalent at constant command."""
        times = sample_times(times, self.duration, self.config.n_samples)
        return forward_arcs(position, yaw, self.commands(indices), times, order)

    @property
    def psi(self) -> np.ndarray:
        """Heading commands of the primitives, rad (size,)."""
        return self.space.grids[0].values

    def entry(self, index: int) -> dict[str, np.ndarray]:
        """All the library's arrays of one primitive."""
        if not 0 <= index < self.size:
            raise ValueError(f"primitive index out of range [0, {self.size})")
        return {k: v[index] for k, v in self.tables.items() if np.ndim(v) and len(v) == self.size}

    def summary(self) -> dict[str, np.ndarray]:
        """Per-ψ numbers: residual, spectral radius, heading change, length, duration."""
        t = self.tables
        return {
            "psi": t["psi"],
            "residual": t["residual"],
            "spectral_radius": np.max(np.abs(t["eigenvalues"]), axis=1),
            "heading_change": t["heading_change"],
            "step_length": t["step_length"],
            "duration": t["duration"],
            "min_cop_margin": t["min_cop_margin"],
        }

    # -- cache ---------------------------------------------------------------------------
    @classmethod
    def load(
        cls,
        spec: LibrarySpec | None = None,
        cache_dir: Path | None = None,
        *,
        build: bool = False,
        workers: int = 1,
        progress=None,
    ) -> GaitLibrary:
        """The library of ``spec``.

        from the cache, else the packaged copy (default cache folder and the spec it was built for
        only), else built (and cached) if ``build``.

        FileNotFoundError if it is not cached and ``build`` is False (build it with
        ``mpteleop humanoid build-library``).
        """
        spec = spec or LibrarySpec()
        path = cache_path(spec, cache_dir)
        if path.exists():
            return cls(spec, load_tables(path, spec))
        packaged = PACKAGED
        if cache_dir is None and packaged.exists() and stored_key(packaged) == spec.key():
            return cls(spec, load_tables(packaged, spec))
        if not build:
            raise FileNotFoundError(
                f"no gait library cached at {path}; run `mpteleop humanoid build-library`"
            )
        t0 = time.perf_counter()
        tables = build_tables(spec, workers=workers, progress=progress)
        tables["build_seconds"] = np.array(time.perf_counter() - t0)
        save_tables(path, spec, tables)
        return cls(spec, tables)
