"""Action spaces: uniform grids per input dimension and their products (Sect. 3.1, Table 4).

An action grid discretises one stick axis into ``n`` uniformly spaced physical values in
``[low, high]``. Stick values are *normalised* to ``[-1, 1]``: ``-1 ↔ low``, ``+1 ↔ high``.
A product space combines several grids; a primitive is addressed by a flat index
(C order, last dimension fastest) or a multi-index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

#: Names of the command channels a forward-arc primitive is made of.
CHANNELS = ("v_x", "omega", "v_z")


@dataclass(frozen=True)
class ActionGrid:
    """A uniform grid of ``n`` values of one input dimension.

    Parameters
    ----------
    name : str
        Channel name: one of ``"v_x"`` (m/s), ``"omega"`` (rad/s), ``"v_z"`` (m/s),
        ``"psi"`` (rad, gait heading), or any other label.
    low, high : float
        Physical range, ``low < high``; the grid includes both ends (for ``n >= 2``).
    n : int
        Number of grid values, ``n >= 1``. With ``n == 1`` the single value is the
        mid-point ``(low + high) / 2``.
    unit : str
        Unit of the physical values, for labels.
    """

    name: str
    low: float
    high: float
    n: int
    unit: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.n, (int, np.integer)) or isinstance(self.n, bool):
            raise ValueError(f"grid {self.name!r}: n must be an integer, got {self.n!r}")
        if self.n < 1:
            raise ValueError(f"grid {self.name!r}: n must be >= 1, got {self.n}")
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise ValueError(f"grid {self.name!r}: low and high must be finite")
        if not self.low < self.high:
            raise ValueError(
                f"grid {self.name!r}: need low < high, got low={self.low}, high={self.high}"
            )

    @cached_property
    def values(self) -> np.ndarray:
        """Physical grid values, shape (n,)."""
        if self.n == 1:
            return np.array([0.5 * (self.low + self.high)])
        return np.linspace(self.low, self.high, self.n)

    @cached_property
    def normalized_values(self) -> np.ndarray:
        """Grid values in stick units, shape (n,), in [-1, 1]."""
        return self.normalize(self.values)

    @property
    def step(self) -> float:
        """Grid spacing in physical units (0 for a single-value grid)."""
        return 0.0 if self.n == 1 else (self.high - self.low) / (self.n - 1)

    @property
    def normalized_step(self) -> float:
        """Grid spacing in stick units (0 for a single-value grid)."""
        return 0.0 if self.n == 1 else 2.0 / (self.n - 1)

    def normalize(self, value: np.ndarray | float) -> np.ndarray:
        """Physical value(s) → stick units (affine, no clamping)."""
        return 2.0 * (np.asarray(value, dtype=float) - self.low) / (self.high - self.low) - 1.0

    def denormalize(self, stick: np.ndarray | float) -> np.ndarray:
        """Stick units → physical value(s) (affine, no clamping)."""
        return self.low + 0.5 * (np.asarray(stick, dtype=float) + 1.0) * (self.high - self.low)

    def nearest_index(self, stick: np.ndarray | float) -> np.ndarray:
        """Index of the grid value nearest to a stick value; ties go to the lower index.

        Values outside [-1, 1] map to the end indices.
        """
        if self.n == 1:
            return np.zeros(np.shape(stick), dtype=np.intp)
        x = (np.clip(np.asarray(stick, dtype=float), -1.0, 1.0) + 1.0) * 0.5 * (self.n - 1)
        return np.clip(np.ceil(x - 0.5), 0, self.n - 1).astype(np.intp)


def vx_grid(n: int = 101) -> ActionGrid:
    """Forward speed grid of Table 4: [-0.5, 0.5] m/s."""
    return ActionGrid("v_x", -0.5, 0.5, n, "m/s")


def vz_grid(n: int = 101) -> ActionGrid:
    """Vertical speed grid of Table 4: [-0.5, 0.5] m/s."""
    return ActionGrid("v_z", -0.5, 0.5, n, "m/s")


def omega_grid(n: int = 101) -> ActionGrid:
    """Yaw-rate grid of Table 4: [-3, 3] rad/s (0.06 rad/s spacing for n = 101)."""
    return ActionGrid("omega", -3.0, 3.0, n, "rad/s")


def psi_grid(n: int = 101) -> ActionGrid:
    """Gait heading grid of Table 4: [-0.4, 0.4] rad."""
    return ActionGrid("psi", -0.4, 0.4, n, "rad")


@dataclass(frozen=True)
class ActionSpace:
    """Product of action grids, one per stick axis.

    Parameters
    ----------
    grids : tuple of ActionGrid
        One grid per input dimension, in stick-axis order. Names must be unique.
    """

    grids: tuple[ActionGrid, ...]
    _names: tuple[str, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        grids = tuple(self.grids)
        if len(grids) == 0:
            raise ValueError("an action space needs at least one grid")
        if not all(isinstance(g, ActionGrid) for g in grids):
            raise ValueError("grids must be ActionGrid instances")
        names = tuple(g.name for g in grids)
        if len(set(names)) != len(names):
            raise ValueError(f"grid names must be unique, got {names}")
        object.__setattr__(self, "grids", grids)
        object.__setattr__(self, "_names", names)

    @property
    def names(self) -> tuple[str, ...]:
        """Grid names, one per input dimension, in stick-axis order."""
        return self._names

    @property
    def ndim(self) -> int:
        """Number of input dimensions q."""
        return len(self.grids)

    @cached_property
    def shape(self) -> tuple[int, ...]:
        """Grid sizes, one per input dimension (the shape of the multi-index space)."""
        return tuple(g.n for g in self.grids)

    @cached_property
    def size(self) -> int:
        """Number of primitives (product of grid sizes)."""
        return int(np.prod(self.shape))

    def unravel(self, flat: np.ndarray | int) -> np.ndarray:
        """Flat indices (K,) (or one int) → multi-indices (K, q)."""
        flat = np.atleast_1d(np.asarray(flat, dtype=np.intp))
        if np.any(flat < 0) or np.any(flat >= self.size):
            raise ValueError(f"flat index out of range [0, {self.size})")
        return np.stack(np.unravel_index(flat, self.shape), axis=-1)

    def ravel(self, multi: np.ndarray) -> np.ndarray:
        """Multi-indices (K, q) → flat indices (K,)."""
        multi = np.asarray(multi, dtype=np.intp)
        if len(self.grids) == 1 and multi.shape[-1:] == (1,):
            return multi[..., 0]
        if multi.shape[-1] != self.ndim:
            raise ValueError(f"expected multi-indices with last dimension {self.ndim}")
        return np.ravel_multi_index(tuple(np.moveaxis(multi, -1, 0)), self.shape)

    def values(self, flat: np.ndarray | int | None = None) -> np.ndarray:
        """Physical actions of flat indices (all if None), shape (K, q)."""
        if flat is None:
            flat = np.arange(self.size)
        if len(self.grids) == 1:
            flat = np.atleast_1d(np.asarray(flat, dtype=np.intp))
            if flat.size and (flat.min() < 0 or flat.max() >= self.size):
                raise ValueError(f"flat index out of range [0, {self.size})")
            return self.grids[0].values[flat][:, None]
        multi = self.unravel(np.atleast_1d(flat))
        return np.stack([g.values[multi[:, d]] for d, g in enumerate(self.grids)], axis=-1)

    def normalized(self, flat: np.ndarray | int | None = None) -> np.ndarray:
        """Actions of flat indices in stick units, shape (K, q)."""
        if flat is None:
            flat = np.arange(self.size)
        multi = self.unravel(np.atleast_1d(flat))
        return np.stack(
            [g.normalized_values[multi[:, d]] for d, g in enumerate(self.grids)], axis=-1
        )

    def normalize(self, action: np.ndarray) -> np.ndarray:
        """Physical actions (..., q) → stick units (..., q)."""
        action = np.asarray(action, dtype=float)
        return np.stack([g.normalize(action[..., d]) for d, g in enumerate(self.grids)], -1)

    def denormalize(self, stick: np.ndarray) -> np.ndarray:
        """Stick units (..., q) → physical actions (..., q)."""
        stick = np.asarray(stick, dtype=float)
        return np.stack([g.denormalize(stick[..., d]) for d, g in enumerate(self.grids)], -1)


def table4_space(*names: str, n: int = 101) -> ActionSpace:
    """Action space with the Table 4 grid for each named channel, e.g. ``("omega",)``."""
    makers = {"v_x": vx_grid, "v_z": vz_grid, "omega": omega_grid, "psi": psi_grid}
    unknown = [x for x in names if x not in makers]
    if unknown or not names:
        raise ValueError(f"unknown channel(s) {unknown}; choose from {sorted(makers)}")
    return ActionSpace(tuple(makers[x](n) for x in names))
