"""A quadrotor that tracks the primitive trajectory: RotorPy dynamics under an SE(3) controller.

The selected motion primitives, concatenated with the primitive library's continuity, are a
*flat-output reference* (see :mod:`mpteleop.vehicles.base`). :class:`QuadrotorVehicle`
samples that reference at the controller rate (100 Hz by default), runs RotorPy's geometric
SE(3) tracking controller on it, holds the resulting motor-speed command for one control
period and integrates RotorPy's multirotor model (rigid body, first-order motors, rotor
aerodynamics) over that period.

Reference forms accepted by :meth:`QuadrotorVehicle.step`
---------------------------------------------------------
* **trajectory** (primary): any object with a vectorised ``sample(times)`` (the executed
  :class:`~mpteleop.primitives.Trajectory`), sampled once per step at every controller
  sample ``t, t + T_c, …, t + dt − T_c`` (``T_c = 1 / control_rate_hz``), so a step of
  ``dt = 0.1 s`` at 100 Hz sees ten fresh reference samples;
* **callable** ``reference(t) -> dict``: evaluated at the same controller samples (for
  analytic test references);
* **dict**: one flat-output sample, held constant (zero-order hold) over the whole ``dt``;
  exact only when ``dt`` is one control period.

Keys used by the controller: ``x``, ``x_dot``, ``x_ddot`` (each shape (3,)), ``yaw``,
``yaw_dot`` (scalars); ``x_dddot``, ``x_ddddot``, ``yaw_ddot`` are optional and only checked
for finiteness — RotorPy's SE(3) law does not use them (no jerk/snap feed-forward).

Backends
--------
``backend="fast"`` (default) runs :mod:`mpteleop.vehicles._se3`: the same controller and
the same plant equations as RotorPy, compiled with numba, tested against RotorPy on random
states. ``backend="rotorpy"`` calls RotorPy's own ``SE3Control.update`` and
``Multirotor`` (its ``_s_dot_fn`` inside our fixed-step RK4, or its ``step`` with
``solve_ivp``). Both integrators exist for both backends.

Motor saturation
----------------
As in RotorPy's ``Multirotor.step``, each commanded rotor speed is clipped to
``[rotor_speed_min, rotor_speed_max]`` before integration; the wrench actually produced then
differs from the one asked for (there is no thrust/attitude priority), and tracking degrades.
No exception is raised: every control step with a clipped command is counted and
:meth:`QuadrotorVehicle.tracking_summary` reports the count.
"""

from __future__ import annotations

import copy
import functools
import importlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpteleop.vehicles import _se3
from mpteleop.vehicles.base import FLAT_OUTPUT_KEYS, Reference, VehicleState, sample_reference

INTEGRATORS = ("rk4", "solve_ivp")
BACKENDS = ("fast", "rotorpy")
_NEEDS_ROTORPY = "the quadrotor needs RotorPy: pip install 'mpteleop[quadrotor]'"
AIRFRAMES = ("crazyflie", "crazyfliebrushless", "hummingbird")
_REQUIRED_KEYS = ("x", "x_dot", "x_ddot", "yaw", "yaw_dot")
# Where each flat-output key goes in the packed sample (see _pack_reference).
_LAYOUT = (
    ("x", 0, 3),
    ("x_dot", 3, 6),
    ("x_ddot", 6, 9),
    ("yaw", 9, 10),
    ("yaw_dot", 10, 11),
    ("x_dddot", 11, 14),
    ("x_ddddot", 14, 17),
    ("yaw_ddot", 17, 18),
)
assert {k for k, _, _ in _LAYOUT} == set(FLAT_OUTPUT_KEYS)


@dataclass(frozen=True)
class QuadrotorConfig:
    """Simulation settings of a :class:`QuadrotorVehicle` (validated on construction).

    Parameters
    ----------
    drag : bool, default=True
        RotorPy's aerodynamic model (``Multirotor(aero=...)``): parasitic frame drag, rotor
        drag (H-force), induced inflow, translational lift, flapping moments.
    control_rate_hz : float, default=100.0
        SE(3) controller rate, Hz, > 0. The motor command is held for one period.
    integrator : {"rk4", "solve_ivp"}, default="rk4"
        ``"rk4"``: classical fixed-step Runge–Kutta, ``substeps`` steps per control period.
        ``"solve_ivp"``: SciPy's adaptive RK45 over each control period, as RotorPy's
        ``Multirotor.step`` does.
    substeps : int, default=1
        RK4 steps per control period, >= 1 (ignored by ``solve_ivp``).
    backend : {"fast", "rotorpy"}, default="fast"
        ``"fast"``: compiled re-implementation in :mod:`mpteleop.vehicles._se3`;
        ``"rotorpy"``: RotorPy's own ``SE3Control`` and ``Multirotor`` code.
    rtol, atol : float or None, default=None
        Tolerances passed to ``solve_ivp`` (None: SciPy's defaults 1e-3 and 1e-6, which is
        what RotorPy uses). Ignored by ``rk4``.
    """

    drag: bool = True
    control_rate_hz: float = 100.0
    integrator: str = "rk4"
    substeps: int = 1
    backend: str = "fast"
    rtol: float | None = None
    atol: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.drag, (bool, np.bool_)):
            raise ValueError(f"drag must be a bool, got {self.drag!r}")
        rate = self.control_rate_hz
        if isinstance(rate, bool) or not isinstance(rate, (int, float, np.floating, np.integer)):
            raise ValueError(f"control_rate_hz must be a number, got {rate!r}")
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"control_rate_hz must be finite and > 0, got {rate!r}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(
                f"unknown integrator {self.integrator!r}; choose one of {', '.join(INTEGRATORS)}"
            )
        if self.backend not in BACKENDS:
            raise ValueError(
                f"unknown backend {self.backend!r}; choose one of {', '.join(BACKENDS)}"
            )
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, (int, np.integer)):
            raise ValueError(f"substeps must be an int >= 1, got {self.substeps!r}")
        if self.substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {self.substeps}")
        for name in ("rtol", "atol"):
            tol = getattr(self, name)
            if tol is not None and not (math.isfinite(tol) and tol > 0):
                raise ValueError(f"{name} must be None or finite and > 0, got {tol!r}")

    @property
    def control_period(self) -> float:
        """Control period, s."""
        return 1.0 / float(self.control_rate_hz)


@dataclass(frozen=True)
class TrackingSummary:
    """Position tracking error over the controller samples since the last reset.

    The error at a sample is ``‖x(t_k) − x_ref(t_k)‖`` (m), taken when the controller reads
    the state, before it acts.

    Attributes
    ----------
    rms, max, mean, final : float
        Error statistics, m (NaN when no sample has been taken).
    n_samples : int
        Number of controller samples.
    saturated_steps : int
        Samples at which at least one commanded rotor speed was clipped.
    """

    rms: float
    max: float
    mean: float
    final: float
    n_samples: int
    saturated_steps: int


def _load_airframe(params: Mapping[str, Any] | str | None) -> dict[str, Any]:
    if params is None:
        params = "crazyflie"
    if isinstance(params, str):
        if params not in AIRFRAMES:
            raise ValueError(
                f"unknown airframe {params!r}; choose one of {', '.join(AIRFRAMES)} or pass a dict"
            )
        try:
            module = importlib.import_module(f"rotorpy.vehicles.{params}_params")
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError(_NEEDS_ROTORPY) from exc
        params = module.quad_params
    if not isinstance(params, Mapping):
        raise ValueError(
            f"params must be a RotorPy airframe dict or a name, got {type(params).__name__}"
        )
    return copy.deepcopy(dict(params))


@functools.cache
def _rk4_multirotor_class():
    """RotorPy's ``Multirotor`` with a fixed-step RK4 ``step`` (built on first use)."""
    from rotorpy.vehicles.multirotor import Multirotor

    class RK4Multirotor(Multirotor):
        """``Multirotor`` whose ``step`` uses classical RK4 on RotorPy's own ``_s_dot_fn``.

        Same post-processing as ``Multirotor.step``: quaternion renormalised, rotor speeds
        clipped; no motor noise (the vehicle adds its own from a seeded Generator), no
        ground contact.
        """

        substeps = 1

        def step(self, state, control, t_step):
            cmd = np.clip(
                self.get_cmd_motor_speeds(state, control),
                self.rotor_speed_min,
                self.rotor_speed_max,
            )
            s = Multirotor._pack_state(state)
            n = self.substeps
            h = t_step / n
            f = self._s_dot_fn
            for _ in range(n):
                k1 = f(0.0, s, cmd)
                k2 = f(0.0, s + 0.5 * h * k1, cmd)
                k3 = f(0.0, s + 0.5 * h * k2, cmd)
                k4 = f(0.0, s + h * k3, cmd)
                s = s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            out = Multirotor._unpack_state(s)
            out["q"] = out["q"] / np.linalg.norm(out["q"])
            out["rotor_speeds"] = np.clip(
                out["rotor_speeds"], self.rotor_speed_min, self.rotor_speed_max
            )
            return out

    return RK4Multirotor


class _ConstantWind:
    def __init__(self, w: np.ndarray) -> None:
        self.wind = w

    def update(self, t: float, position: np.ndarray) -> np.ndarray:
        return self.wind


class QuadrotorVehicle:
    """RotorPy multirotor tracking a flat-output reference with the geometric SE(3) controller.

    Implements the :class:`~mpteleop.vehicles.base.Vehicle` protocol.

    Parameters
    ----------
    params : dict or str, default=None
        RotorPy airframe dict (the ``quad_params`` of a ``rotorpy/vehicles/*_params.py``
        module) or one of ``"crazyflie"``, ``"crazyfliebrushless"``, ``"hummingbird"``.
        None means ``"crazyflie"`` (``rotorpy/vehicles/crazyflie_params.py``). Copied.
        A non-zero ``motor_noise_std`` adds Gaussian noise (rad/s) to the rotor speeds after
        every control period, drawn from the vehicle's seeded Generator (RotorPy itself
        would use the global ``np.random``).
    drag : bool, default=True
        RotorPy's aerodynamic model on/off.
    control_rate_hz : float, default=100.0
        Controller rate, Hz.
    integrator : {"rk4", "solve_ivp"}, default="rk4"
        See :class:`QuadrotorConfig`.
    wind : object with ``update(t, position) -> (3,)``, array-like (3,), or None, default=None
        World-frame wind velocity, m/s, e.g. a ``rotorpy.wind`` object. Queried once per
        control sample at the sample time and the vehicle position, and held over the
        period. None: no wind. Its own randomness (if any) is not controlled by ``seed``.
    seed : int or None, default=None
        Seed of the noise Generator (used only when the airframe has motor noise).
    substeps, backend, rtol, atol
        See :class:`QuadrotorConfig`.

    Attributes
    ----------
    config : QuadrotorConfig
    params : dict
        The airframe parameters in use.
    hover_speed : float
        Rotor speed that balances gravity, rad/s.

    Examples
    --------
    >>> import numpy as np
    >>> quad = QuadrotorVehicle(seed=0)
    >>> s = quad.reset(np.array([0.0, 0.0, 1.0]), 0.0)
    >>> hold = lambda t: {"x": np.array([0.0, 0.0, 1.0]), "x_dot": np.zeros(3),
    ...                   "x_ddot": np.zeros(3), "yaw": 0.0, "yaw_dot": 0.0}
    >>> s = quad.step(0.0, 0.1, hold)        # ten controller samples at 100 Hz
    >>> round(s.t, 6), bool(np.allclose(s.position, [0, 0, 1], atol=1e-6))
    (0.1, True)
    """

    def __init__(
        self,
        params: Mapping[str, Any] | str | None = None,
        drag: bool = True,
        control_rate_hz: float = 100.0,
        integrator: str = "rk4",
        wind: Any = None,
        seed: int | None = None,
        *,
        substeps: int = 1,
        backend: str = "fast",
        rtol: float | None = None,
        atol: float | None = None,
    ) -> None:
        self.config = QuadrotorConfig(
            drag=drag,
            control_rate_hz=control_rate_hz,
            integrator=integrator,
            substeps=substeps,
            backend=backend,
            rtol=rtol,
            atol=atol,
        )
        self.params = _load_airframe(params)
        self.seed = seed
        self.wind = self._make_wind(wind)

        try:
            from rotorpy.controllers.quadrotor_control import SE3Control
            from rotorpy.vehicles.multirotor import Multirotor
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError(_NEEDS_ROTORPY) from exc

        cfg = self.config
        ivp_kwargs: dict[str, Any] = {"method": "RK45"}
        if cfg.rtol is not None:
            ivp_kwargs["rtol"] = cfg.rtol
        if cfg.atol is not None:
            ivp_kwargs["atol"] = cfg.atol
        self._ivp_kwargs = ivp_kwargs
        cls = _rk4_multirotor_class() if cfg.integrator == "rk4" else Multirotor
        try:
            self._multirotor = cls(
                self.params, aero=bool(cfg.drag), integrator_kwargs=dict(ivp_kwargs)
            )
            self._controller = SE3Control(self.params)
        except KeyError as exc:
            raise ValueError(f"airframe params lack the entry {exc}") from None
        if self._multirotor.num_rotors != 4:
            raise ValueError("only 4-rotor airframes are supported")
        self._multirotor.substeps = cfg.substeps
        self._motor_noise = abs(float(self._multirotor.motor_noise))
        self._multirotor.motor_noise = 0.0  # noise comes from our Generator instead

        self.hover_speed = math.sqrt(
            self._multirotor.mass * self._multirotor.g / (4.0 * self._multirotor.k_eta)
        )
        if cfg.backend == "fast":
            self._se3 = _se3
            self._p = _se3.pack_params(self._multirotor, self._controller, bool(cfg.drag))
            self._out = np.empty(8)
            self._zero_noise = np.zeros(4)

        self._s: np.ndarray | None = None
        self._k = 0  # controller samples since reset
        self._t0: float | None = None  # clock origin: the t of the first step after reset
        self._yaw = 0.0
        self._rng: np.random.Generator | None = None
        self._err_t: list[float] = []
        self._err: list[float] = []
        self._sat: list[bool] = []
        self._last: dict[str, Any] = {}
        self._state: VehicleState | None = None

    # ------------------------------------------------------------------ public API

    @property
    def state(self) -> VehicleState:
        """The current :class:`VehicleState` (after :meth:`reset`)."""
        if self._state is None:
            raise RuntimeError("call reset() before using the vehicle")
        return self._state

    @property
    def control_period(self) -> float:
        """Controller period, s."""
        return self.config.control_period

    def reset(self, position: np.ndarray, yaw: float, *, seed: int | None = None) -> VehicleState:
        """Hover at rest at ``position`` (3,) m with heading ``yaw`` rad, rotors at hover speed.

        The returned state has ``t = 0``; the next :meth:`step` call's ``t`` becomes the
        clock origin. The tracking record is cleared. ``seed`` reseeds the noise
        Generator; without it, the first reset seeds from the constructor's ``seed`` and
        later resets continue the same stream (Gymnasium's convention).
        """
        position = np.asarray(position, dtype=float)
        if position.shape != (3,):
            raise ValueError(f"position must have shape (3,), got {position.shape}")
        if not np.all(np.isfinite(position)) or not math.isfinite(float(yaw)):
            raise ValueError("start position and yaw must be finite")
        if seed is not None or self._rng is None:
            self._rng = np.random.default_rng(self.seed if seed is None else seed)
        s = np.zeros(20)
        s[0:3] = position
        s[8] = math.sin(0.5 * float(yaw))
        s[9] = math.cos(0.5 * float(yaw))
        s[16:20] = self.hover_speed
        s[13:16] = self._wind_at(0.0, position)
        self._s = s
        self._k = 0
        self._t0 = None
        self._yaw = float(yaw)
        self._err_t, self._err, self._sat = [], [], []
        self._last = {"cmd_motor_speeds": np.full(4, self.hover_speed), "position_error": 0.0}
        self._state = self._make_state()
        return self._state

    def step(self, t: float, dt: float, reference: Reference) -> VehicleState:
        """Advance from ``t`` to ``t + dt`` (s) tracking ``reference``.

        Parameters
        ----------
        t : float
            Current time, s. The first step after :meth:`reset` sets the vehicle's clock
            (``reset`` itself reports ``t = 0``, as it cannot know the start time); later
            steps must continue it: ``t`` = previous ``t + dt``.
        dt : float
            Duration, s; a positive whole multiple of the control period.
        reference : trajectory, callable or dict
            Sampled at every controller sample in ``[t, t + dt)`` (a trajectory with one
            vectorised ``sample`` call), or one flat-output dict held over ``dt``.

        Returns
        -------
        VehicleState
            State at ``t + dt``. ``extra`` holds ``q`` (4,) [i, j, k, w], ``w`` (3,) body
            rates rad/s, ``rotor_speeds`` (4,) rad/s, ``wind`` (3,) m/s,
            ``cmd_motor_speeds`` (4,) rad/s (last command, before clipping), ``thrust``
            N, ``saturated`` bool, ``position_error`` m (at the last sample).

        Raises
        ------
        ValueError
            Bad ``t`` or ``dt``; a reference sample with missing keys, wrong shapes or
            non-finite values; a wind value that is not finite (3,). The state is unchanged.
        FloatingPointError
            The simulation produced non-finite numbers. The state is unchanged.
        """
        if self._s is None:
            raise RuntimeError("call reset() before step()")
        n = self._n_samples(dt)
        period = self.config.control_period
        if not isinstance(t, (int, float, np.integer, np.floating)) or not math.isfinite(t):
            raise ValueError(f"t must be a finite number, got {t!r}")
        t0 = float(t) if self._t0 is None else self._t0
        t_now = t0 + self._k * period
        if abs(t - t_now) > 1e-9 * max(1.0, abs(t_now)):
            raise ValueError(
                f"t={t!r} s does not continue the vehicle's clock ({t_now!r} s); "
                "steps must follow each other without gaps"
            )
        times = [t0 + (self._k + i) * period for i in range(n)]  # same formula as the clock
        refs = [
            self._pack_reference(r, tk)
            for r, tk in zip(sample_reference(reference, times), times, strict=True)
        ]

        s = self._s.copy()
        errs = np.empty(n)
        sats = np.zeros(n, dtype=bool)
        cmd = thrust = None
        rng_state = self._rng.bit_generator.state if self._motor_noise > 0 else None
        try:
            for i, tk in enumerate(times):
                s[13:16] = self._wind_at(tk, s[0:3])
                ref = refs[i]
                errs[i] = math.sqrt(
                    (s[0] - ref[0]) ** 2 + (s[1] - ref[1]) ** 2 + (s[2] - ref[2]) ** 2
                )
                noise = (
                    self._rng.normal(0.0, self._motor_noise, 4) if rng_state is not None else None
                )
                s, cmd, thrust, sats[i] = self._advance(s, ref, noise)
            if not np.all(np.isfinite(s)):
                raise FloatingPointError(
                    f"the quadrotor simulation diverged between t={t_now:.3f} s and "
                    f"{t_now + n * period:.3f} s; state left unchanged"
                )
        except BaseException:
            if rng_state is not None:  # leave the noise stream where it was, too
                self._rng.bit_generator.state = rng_state
            raise
        # Commit.
        self._t0 = t0
        self._s = s
        self._k += n
        self._err_t.extend(times)
        self._err.extend(errs.tolist())
        self._sat.extend(sats.tolist())
        self._last = {
            "cmd_motor_speeds": np.array(cmd, dtype=float),
            "thrust": float(thrust),
            "saturated": bool(sats[-1]),
            "position_error": float(errs[-1]),
        }
        self._state = self._make_state()
        return self._state

    def tracking_error(self) -> tuple[np.ndarray, np.ndarray]:
        """Times (N,) s and position error norms (N,) m of every controller sample since reset."""
        return np.asarray(self._err_t, dtype=float), np.asarray(self._err, dtype=float)

    def saturation(self) -> np.ndarray:
        """Boolean (N,): whether the motor command was clipped at each controller sample."""
        return np.asarray(self._sat, dtype=bool)

    def tracking_summary(self) -> TrackingSummary:
        """RMS, max, mean and final position error (m) and saturated-sample count since reset."""
        e = np.asarray(self._err, dtype=float)
        if e.size == 0:
            nan = float("nan")
            return TrackingSummary(nan, nan, nan, nan, 0, 0)
        return TrackingSummary(
            rms=float(np.sqrt(np.mean(e * e))),
            max=float(e.max()),
            mean=float(e.mean()),
            final=float(e[-1]),
            n_samples=int(e.size),
            saturated_steps=int(np.count_nonzero(self._sat)),
        )

    def diagnostics(self) -> dict[str, float]:
        """Tracking and saturation figures since the reset.

        ``tracking_rms_m``, ``tracking_max_m`` (position error, m) and ``saturated_steps``
        (controller samples with a clipped motor command).
        """
        tr = self.tracking_summary()
        return {
            "tracking_rms_m": float(tr.rms),
            "tracking_max_m": float(tr.max),
            "saturated_steps": int(tr.saturated_steps),
        }

    def rotorpy_state(self) -> dict[str, np.ndarray]:
        """Copy of the full state in RotorPy's dict layout (x, v, q, w, wind, rotor_speeds)."""
        if self._s is None:
            raise RuntimeError("call reset() before using the vehicle")
        s = self._s.copy()
        return {
            "x": s[0:3],
            "v": s[3:6],
            "q": s[6:10],
            "w": s[10:13],
            "wind": s[13:16],
            "rotor_speeds": s[16:20],
        }

    # ------------------------------------------------------------------ internals

    def _n_samples(self, dt: float) -> int:
        period = self.config.control_period
        try:
            ratio = float(dt) / period
        except (TypeError, ValueError):
            raise ValueError(f"dt must be a number, got {dt!r}") from None
        n = round(ratio) if math.isfinite(ratio) else 0
        if n < 1 or abs(ratio - n) > 1e-6:
            raise ValueError(
                f"dt={dt!r} s is not a positive whole multiple of the control period {period!r} s "
                f"(control_rate_hz={self.config.control_rate_hz!r})"
            )
        return n

    @staticmethod
    def _make_wind(wind: Any) -> Any:
        if wind is None or hasattr(wind, "update"):
            return wind
        w = np.asarray(wind, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)):
            raise ValueError(
                "wind must be None, an object with update(t, position), or a finite (3,) vector"
            )
        return _ConstantWind(w.copy())

    def _wind_at(self, t: float, position: np.ndarray) -> np.ndarray:
        if self.wind is None:
            return np.zeros(3)
        w = np.asarray(self.wind.update(t, position.copy()), dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)):
            raise ValueError(
                f"wind.update returned {w!r} at t={t:.3f} s; expected a finite (3,) vector"
            )
        return w

    @staticmethod
    def _pack_reference(ref: Mapping[str, Any], t: float) -> np.ndarray:
        """Checked flat-output sample as ``[x, x_dot, x_ddot, yaw, yaw_dot]`` (11,)."""
        if not isinstance(ref, Mapping):
            raise ValueError(
                f"reference at t={t:.3f} s is a {type(ref).__name__}, expected a flat-output dict"
            )
        vec = np.zeros(18)  # the 11 used entries, then x_dddot, x_ddddot, yaw_ddot (checked only)
        try:
            for key, lo, hi in _LAYOUT:
                if key in ref:
                    v = np.asarray(ref[key], dtype=float)
                    if hi - lo == 3:
                        if v.shape != (3,):
                            raise ValueError(
                                f"reference[{key!r}] must have shape (3,), "
                                f"got {v.shape} at t={t:.3f} s"
                            )
                        vec[lo:hi] = v
                    else:
                        if v.size != 1:
                            raise ValueError(
                                f"reference[{key!r}] must be a scalar, "
                                f"got shape {v.shape} at t={t:.3f} s"
                            )
                        vec[lo] = v.reshape(())
                elif lo < 11:
                    missing = [k for k in _REQUIRED_KEYS if k not in ref]
                    raise ValueError(f"reference at t={t:.3f} s lacks {', '.join(missing)}")
        except TypeError as exc:
            raise ValueError(f"reference at t={t:.3f} s is not numeric: {exc}") from None
        if not np.isfinite(vec).all():
            bad = [k for k, lo, hi in _LAYOUT if not np.isfinite(vec[lo:hi]).all()]
            raise ValueError(f"reference at t={t:.3f} s has non-finite values in {', '.join(bad)}")
        return vec[:11]

    def _advance(self, s: np.ndarray, ref: np.ndarray, noise: np.ndarray | None):
        """One control period from packed state ``s`` (modified in place for the fast RK4)."""
        cfg = self.config
        period = cfg.control_period
        if cfg.backend == "fast":
            se3, p, out = self._se3, self._p, self._out
            if cfg.integrator == "rk4":
                sat = se3.control_step(
                    p,
                    s,
                    ref,
                    period / cfg.substeps,
                    cfg.substeps,
                    self._zero_noise if noise is None else noise,
                    out,
                )
                return s, out[0:4].copy(), out[4], bool(sat)
            se3.se3_command(p, s, ref, out)
            lo, hi = self._multirotor.rotor_speed_min, self._multirotor.rotor_speed_max
            cmd = np.clip(out[0:4], lo, hi)
            sat = bool(np.any(cmd != out[0:4]))
            s = self._ivp(s, cmd, period)
            se3.finish_step(p, s, self._zero_noise if noise is None else noise)
            return s, out[0:4].copy(), out[4], sat
        # backend == "rotorpy"
        st = {
            "x": s[0:3].copy(),
            "v": s[3:6].copy(),
            "q": s[6:10].copy(),
            "w": s[10:13].copy(),
            "wind": s[13:16].copy(),
            "rotor_speeds": s[16:20].copy(),
        }
        flat = {
            "x": ref[0:3],
            "x_dot": ref[3:6],
            "x_ddot": ref[6:9],
            "x_dddot": np.zeros(3),
            "x_ddddot": np.zeros(3),
            "yaw": ref[9],
            "yaw_dot": ref[10],
            "yaw_ddot": 0.0,
        }
        control = self._controller.update(0.0, st, flat)
        raw = np.asarray(control["cmd_motor_speeds"], dtype=float)
        mr = self._multirotor
        sat = bool(np.any((raw < mr.rotor_speed_min) | (raw > mr.rotor_speed_max)))
        new = mr.step(st, control, period)
        out = np.concatenate(
            [new["x"], new["v"], new["q"], new["w"], new["wind"], new["rotor_speeds"]]
        )
        if noise is not None:
            out[16:20] = np.clip(out[16:20] + noise, mr.rotor_speed_min, mr.rotor_speed_max)
        return out, raw, float(control["cmd_thrust"]), sat

    def _ivp(self, s: np.ndarray, cmd: np.ndarray, period: float) -> np.ndarray:
        from scipy.integrate import solve_ivp

        se3, p = self._se3, self._p

        def f(_t, y):
            dy = np.empty(20)
            se3.state_derivative(p, y, cmd, dy)
            return dy

        sol = solve_ivp(f, (0.0, period), s, **self._ivp_kwargs)
        return np.array(sol.y[:, -1])

    def _make_state(self) -> VehicleState:
        s = self._s
        qx, qy, qz, qw = s[6], s[7], s[8], s[9]
        r00 = qx * qx - qy * qy - qz * qz + qw * qw
        r10 = 2.0 * (qx * qy + qz * qw)
        r01 = 2.0 * (qx * qy - qz * qw)
        r11 = -qx * qx + qy * qy - qz * qz + qw * qw
        r02 = 2.0 * (qx * qz + qy * qw)
        r12 = 2.0 * (qy * qz - qx * qw)
        heading = math.atan2(r10, r00)
        # Unwrap against the previous yaw (yaw changes by < pi between two returned states).
        self._yaw += (heading - self._yaw + math.pi) % (2.0 * math.pi) - math.pi
        w1, w2 = s[11], s[12]
        d00 = r01 * w2 - r02 * w1  # d/dt R[0, 0]
        d10 = r11 * w2 - r12 * w1  # d/dt R[1, 0]
        den = r00 * r00 + r10 * r10
        yaw_rate = (r00 * d10 - r10 * d00) / den if den > 1e-12 else 0.0
        extra = {
            "q": s[6:10].copy(),
            "w": s[10:13].copy(),
            "rotor_speeds": s[16:20].copy(),
            "wind": s[13:16].copy(),
            "cmd_motor_speeds": self._last.get(
                "cmd_motor_speeds", np.full(4, self.hover_speed)
            ).copy(),
            "thrust": self._last.get("thrust", self._multirotor.mass * self._multirotor.g),
            "saturated": self._last.get("saturated", False),
            "position_error": self._last.get("position_error", 0.0),
        }
        t = (self._t0 or 0.0) + self._k * self.config.control_period
        return VehicleState(
            t, s[0:3].copy(), s[3:6].copy(), float(self._yaw), float(yaw_rate), extra
        )
