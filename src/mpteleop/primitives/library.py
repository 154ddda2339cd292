"""Forward-arc motion primitive libraries (Sect. 3.1.1, Eq. 1 and Eq. 2).

A library maps each action of an :class:`~mpteleop.actions.ActionSpace` to a command
``(v_x, ω, v_z)``; channels the space does not vary are fixed (e.g. ``v_x = 0.5 m/s`` with
inference over ω only, as in the paper's experiments). A primitive is the trajectory of
duration ``T`` obtained by switching to that command from the current
:class:`~mpteleop.primitives.kinematics.MotionState`, with the snap-continuous transition
of :mod:`~mpteleop.primitives.kinematics`. :func:`forward_arcs` gives the pure arcs of
Eq. (1)/(2) (no transition), as drawn in the paper's Fig. 3a–b.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from mpteleop.actions import CHANNELS, ActionSpace, table4_space
from mpteleop.primitives._kernels import arcs_kernel, empty_outputs, flat_dict
from mpteleop.primitives.kinematics import MotionState, evaluate

KINDS = ("ground", "air")


@dataclass(frozen=True)
class LibraryConfig:
    """Timing of primitives.

    Parameters
    ----------
    duration : float, default=1.0
        Primitive length T, s (end points ``γ(T)`` feed the orthogonality basis).
    transition_time : float, default=0.3
        Blend time τ of a switch, s. Shorter: the new command is reached sooner (better
        retention of control); longer: smaller acceleration, jerk and snap at switches.
        A full ω reversal (6 rad/s) peaks at ``2.1875·6/τ`` rad/s² of yaw acceleration.
    n_samples : int, default=50
        Default number of time samples in [0, T] for :meth:`ForwardArcLibrary.evaluate`.
    """

    duration: float = 1.0
    transition_time: float = 0.3
    n_samples: int = 50

    def __post_init__(self) -> None:
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"primitive duration T must be > 0 s, got {self.duration}")
        if not (np.isfinite(self.transition_time) and self.transition_time > 0):
            raise ValueError(f"transition_time must be > 0 s, got {self.transition_time}")
        if not (isinstance(self.n_samples, int) and self.n_samples >= 2):
            raise ValueError(f"n_samples must be an integer >= 2, got {self.n_samples}")


@runtime_checkable
class PrimitiveLibrary(Protocol):
    """What the selector, the policies, the loop and the vehicles use of a library.

    :class:`ForwardArcLibrary` is one; the biped's
    :class:`~mpteleop.biped.gait_library.GaitLibrary` (walking steps over a heading grid)
    is another. ``commands`` are body-frame ``(v_x, ω, v_z)`` per primitive; ``evaluate``
    gives the flat outputs of primitives switched to at a state.
    """

    space: ActionSpace
    kind: str
    fixed: dict[str, float]

    @property
    def size(self) -> int:
        """Number of primitives N."""
        ...

    @property
    def duration(self) -> float:
        """Primitive length T, s."""
        ...

    @property
    def transition_time(self) -> float:
        """Blend time τ of a switch, s."""
        ...

    @property
    def stop_command(self) -> np.ndarray:
        """The stop command (3,)."""
        ...

    def commands(self, indices: np.ndarray | int | None = None) -> np.ndarray:
        """Commands (K, 3) of flat indices (all if None)."""
        ...

    def default_times(self) -> np.ndarray:
        """Sample times (M,) over [0, T], s."""
        ...

    def evaluate(self, state: MotionState, indices=None, times=None, order: int = 4) -> dict:
        """Flat outputs of primitives switched to at ``state``: arrays (K, M, 3) / (K, M)."""
        ...

    def end_points(self, state: MotionState, indices=None) -> tuple[np.ndarray, np.ndarray]:
        """Positions (K, 3) m and yaws (K,) rad at T."""
        ...


def sample_times(times, duration: float, n_samples: int) -> np.ndarray:
    """``times`` (1-D, s, in [0, T]) checked, or ``n_samples`` evenly spaced over [0, T]."""
    times = np.linspace(0.0, duration, n_samples) if times is None else np.asarray(times, float)
    if times.ndim != 1 or np.any(~np.isfinite(times)):
        raise ValueError("times must be a finite 1-D array")
    if np.any(times < 0) or np.any(times > duration * (1 + 1e-12)):
        raise ValueError(f"primitive times must lie in [0, T] = [0, {duration}] s")
    return times


def table_lookup(table: np.ndarray, indices: np.ndarray | int | None) -> np.ndarray:
    """Rows (K, 3) of a command ``table`` (N, 3) at flat ``indices`` (a copy of all if None)."""
    if indices is None:
        return table.copy()
    idx = np.atleast_1d(np.asarray(indices, dtype=np.intp))
    if idx.size and (idx.min() < 0 or idx.max() >= table.shape[0]):
        raise ValueError(f"flat index out of range [0, {table.shape[0]})")
    return table[idx]


def switched_outputs(
    commands: np.ndarray, state: MotionState, times: np.ndarray, transition: float, order: int
) -> dict:
    """Flat outputs (K, M, 3) / (K, M) of the primitives of ``commands`` switched to."""
    return evaluate(state, commands - state.command, times, transition, order)


class ForwardArcLibrary:
    """A library of forward-arc primitives over an action space.

    Parameters
    ----------
    space : ActionSpace
        Grids over a subset of the channels ``v_x`` (m/s), ``omega`` (rad/s), ``v_z``
        (m/s).
    kind : {"ground", "air"}
        ``ground``: unicycle (Eq. 1), ``v_z`` must stay 0; ``air``: Eq. (2).
    fixed : dict, optional
        Values of channels not in ``space``; defaults ``v_x = 0.5``, ``omega = 0``,
        ``v_z = 0``.
    config : LibraryConfig
        Duration and transition time.
    """

    def __init__(
        self,
        space: ActionSpace,
        kind: str = "air",
        fixed: dict[str, float] | None = None,
        config: LibraryConfig | None = None,
    ) -> None:
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        unknown = [n for n in space.names if n not in CHANNELS]
        if unknown:
            raise ValueError(f"forward-arc libraries take channels {CHANNELS}, got {unknown}")
        fixed = {"v_x": 0.5, "omega": 0.0, "v_z": 0.0, **(fixed or {})}
        bad = [n for n in fixed if n not in CHANNELS]
        if bad:
            raise ValueError(f"unknown fixed channel(s) {bad}; channels are {CHANNELS}")
        if kind == "ground" and ("v_z" in space.names or fixed["v_z"] != 0.0):
            raise ValueError("a ground library has no vertical motion: v_z must be fixed at 0")
        if not all(np.isfinite(v) for v in fixed.values()):
            raise ValueError("fixed channel values must be finite")
        self.space = space
        self.kind = kind
        self.fixed = fixed
        self.config = config or LibraryConfig()
        self._channel_of_dim = tuple(CHANNELS.index(n) for n in space.names)
        self._table: np.ndarray | None = None

    @property
    def size(self) -> int:
        """Number of primitives N."""
        return self.space.size

    @property
    def duration(self) -> float:
        """Primitive length T, s."""
        return self.config.duration

    @property
    def transition_time(self) -> float:
        """Blend time τ of a switch, s."""
        return self.config.transition_time

    #: Libraries up to this size keep a table of all commands (fast lookups in the loop).
    TABLE_MAX = 200_000

    def commands(self, indices: np.ndarray | int | None = None) -> np.ndarray:
        """Commands ``(v_x, ω, v_z)`` of flat indices (all if None), shape (K, 3)."""
        if self.size <= self.TABLE_MAX:
            if self._table is None:
                self._table = self._commands(None)
            return table_lookup(self._table, indices)
        return self._commands(indices)

    def _commands(self, indices) -> np.ndarray:
        actions = self.space.values(indices)
        out = np.empty((actions.shape[0], 3))
        for c, name in enumerate(CHANNELS):
            out[:, c] = self.fixed[name]
        for d, c in enumerate(self._channel_of_dim):
            out[:, c] = actions[:, d]
        return out

    @property
    def stop_command(self) -> np.ndarray:
        """The stop command: zero speed and yaw rate (hover for a quadrotor)."""
        return np.zeros(3)

    def default_times(self) -> np.ndarray:
        """``config.n_samples`` evenly spaced times (M,) over [0, T], s."""
        return np.linspace(0.0, self.duration, self.config.n_samples)

    def _times(self, times) -> np.ndarray:
        return sample_times(times, self.duration, self.config.n_samples)

    def evaluate(self, state: MotionState, indices=None, times=None, order: int = 4):
        """Flat outputs of primitives switched to at ``state`` (see kinematics.evaluate).

        Returns a dict of arrays (K, M, 3) / (K, M) for K primitives and M times in [0, T].
        """
        commands = self.commands(indices)
        return switched_outputs(commands, state, self._times(times), self.transition_time, order)

    def end_points(self, state: MotionState, indices=None) -> tuple[np.ndarray, np.ndarray]:
        """Positions (K, 3) m and yaws (K,) rad at ``T`` of the primitives.

        For the whole library (``indices=None``) of an air space that varies ``v_z``, the
        planar part is computed once per (v_x, ω) pair and the vertical once per v_z value
        (they are independent), so a 101³ library costs 101² + 101 evaluations.
        """
        r = np.array([self.duration])
        if indices is not None or "v_z" not in self.space.names:
            out = self.evaluate(state, indices, r, order=0)
            return out["x"][:, 0], out["yaw"][:, 0]
        dz = self.space.names.index("v_z")
        planar_grids = tuple(g for d, g in enumerate(self.space.grids) if d != dz)
        zgrid = self.space.grids[dz]
        shape = self.space.shape
        if planar_grids:
            sub = ForwardArcLibrary(
                ActionSpace(planar_grids), "air", {**self.fixed, "v_z": 0.0}, self.config
            )
            planar = sub.evaluate(state, None, r, order=0)
            xy, yaw = planar["x"][:, 0, :2], planar["yaw"][:, 0]
        else:
            xy, yaw = self.evaluate(state, np.array([0]), r, order=0)["x"][:, 0, :2], None
        zlib = ForwardArcLibrary(ActionSpace((zgrid,)), "air", {**self.fixed}, self.config)
        z = zlib.evaluate(state, None, r, order=0)["x"][:, 0, 2]
        bshape = [1] * len(shape)
        bshape[dz] = shape[dz]
        pshape = list(shape)
        pshape[dz] = 1
        pos = np.empty((*shape, 3))
        pos[..., 0] = xy[:, 0].reshape(pshape)
        pos[..., 1] = xy[:, 1].reshape(pshape)
        pos[..., 2] = z.reshape(bshape)
        yaw_full = np.broadcast_to(
            (yaw if yaw is not None else np.full(1, state.yaw)).reshape(pshape), shape
        )
        return pos.reshape(-1, 3), np.ascontiguousarray(yaw_full).reshape(-1)

    def forward_arcs(self, position, yaw: float, indices=None, times=None, order: int = 4):
        """Pure arcs of Eq. (1)/(2) from a pose, every primitive at constant command."""
        return forward_arcs(position, yaw, self.commands(indices), self._times(times), order)


def forward_arcs(position, yaw: float, commands: np.ndarray, times: np.ndarray, order: int = 4):
    """Closed-form forward arcs (Eq. 1/2) and derivatives, vectorised over K × M.

    Parameters
    ----------
    position : array of shape (3,), m; yaw : float, rad
        Start pose.
    commands : ndarray of shape (K, 3)
        Constant ``(v_x, ω, v_z)`` per primitive.
    times : ndarray of shape (M,)
        Times since the start, s.

    Returns
    -------
    dict
        Same keys and shapes as :func:`mpteleop.primitives.kinematics.evaluate`.
    """
    p0 = np.asarray(position, dtype=float).reshape(3)
    commands = np.ascontiguousarray(commands, dtype=float)
    times = np.ascontiguousarray(times, dtype=float)
    if commands.ndim != 2 or commands.shape[1] != 3 or times.ndim != 1:
        raise ValueError("commands must have shape (K, 3) and times shape (M,)")
    if not (np.all(np.isfinite(p0)) and np.isfinite(yaw) and np.all(np.isfinite(commands))):
        raise ValueError("pose and commands must be finite")
    x, d, theta, w, _ = empty_outputs(commands.shape[0], times.shape[0])
    arcs_kernel(p0, float(yaw), commands, times, order, x, d, theta, w)
    command = np.broadcast_to(commands[:, None, :], (*theta.shape, 3))
    return flat_dict(x, d, theta, w, command, order)


def ground_library(n: int = 101, v_x: float = 0.5, config: LibraryConfig | None = None):
    """Unicycle library over the Table 4 ω grid at a fixed forward speed ``v_x`` (m/s)."""
    return ForwardArcLibrary(table4_space("omega", n=n), "ground", {"v_x": v_x}, config)


def air_library(
    channels: tuple[str, ...] = ("v_x", "v_z", "omega"),
    n: int = 101,
    fixed: dict[str, float] | None = None,
    config: LibraryConfig | None = None,
) -> ForwardArcLibrary:
    """Quadrotor library over the Table 4 grids of ``channels`` (default all three)."""
    return ForwardArcLibrary(table4_space(*channels, n=n), "air", fixed, config)
