"""`GaitLibrary`: walking-step primitives indexed by the heading command ψ.

It has the interface of :class:`~mpteleop.primitives.library.ForwardArcLibrary` that the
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
from mpteleop.primitives.library import ForwardArcLibrary, LibraryConfig

#: The library shipped with the package (the default spec), used when not in the cache.
PACKAGED = Path(__file__).parent / "data" / "gait_library.npz"


class GaitLibrary(ForwardArcLibrary):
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
        self._channel_of_dim = ()
        self._table = None
        self._v = np.asarray(tables["step_length"]) / np.asarray(tables["duration"])
        self._w = np.asarray(tables["heading_change"]) / np.asarray(tables["duration"])

    @property
    def psi(self) -> np.ndarray:
        """Heading commands of the primitives, rad (size,)."""
        return self.space.grids[0].values

    def _commands(self, indices) -> np.ndarray:
        idx = np.arange(self.size) if indices is None else np.atleast_1d(indices)
        out = np.zeros((len(idx), 3))
        out[:, 0] = self._v[idx]
        out[:, 1] = self._w[idx]
        return out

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
