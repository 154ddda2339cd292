"""A simulated human operator: delayed, intermittent, satisficing pure pursuit on one stick axis.

The model, in the order a signal goes through it (units in brackets):

1. **Perception delay** ``delay`` [s]. Observed states are buffered; the operator acts on
   the state at ``τ − delay``, linearly interpolated between buffered observations
   (position component-wise, yaw along the shorter arc). A change that happens between
   two observations at ``t_a < t_b`` can therefore reach the stick from ``t_a + delay`` on,
   never earlier. ``perception="hold"`` uses the latest observation at least ``delay`` old
   instead (strictly causal: from ``t_b + delay`` on).
2. **Intent: pure pursuit** on the operator's path (the track, or its own plan for a
   free-form task). The perceived position is projected on the path near the previous
   estimate (a local window, so a self-crossing plan is followed branch by branch); the
   goal is the path point ``lookahead`` [m] further along; the pursuit curvature
   κ = 2 sin α / ℓ (α: bearing of the goal from the heading, clipped to ±π/2; ℓ: distance
   to the goal) gives the wanted yaw rate ω* = speed · κ and the wanted reading
   u* = clip(ω* / omega_max, −1, 1).
3. **Intermittent, satisficing decisions** on a ``substep`` grid [s]: a new movement is
   started only if at least ``refractory`` [s] have passed since the previous one *and*
   the wanted reading differs from what the current command produces by more than
   ``threshold`` [stick units] ("good enough" otherwise).
4. **Motor noise at each decision** (signal-dependent): the new command is the wanted
   stick position plus a Gaussian endpoint error of standard deviation
   ``motor_noise_floor + motor_noise · |correction|`` (stick units), the correction being
   the distance from the previous command.
5. **Neuromuscular lag**: the physical stick position x follows the piecewise-constant
   command c through x'' + 2ζω_n x' + ω_n² x = ω_n² c (``omega_n`` [rad/s], ``zeta``,
   0 < ζ < 1), integrated exactly (closed-form underdamped solution) between grid points.
6. **Tremor**: at each read a small Gaussian displacement of standard deviation
   ``tremor`` [stick units] is added (physiological tremor at 8–12 Hz is effectively
   uncorrelated between 10 Hz samples).
7. **Device**: clamp to [−1, 1]; centre dead zone ``deadband`` rescaled to keep the
   reading continuous (r = sign(x)·max(|x| − db, 0)/(1 − db)); quantisation to
   ``resolution`` [stick units per count] (0 = continuous). The operator knows the device
   (it aims for the physical position whose reading is u*).

Three optional novice behaviours (off by default, so the precise presets are unchanged):

* ``gain`` [-]: the operator commands ``gain × u*`` (over-correction: a higher gain with
  the same delay leaves a smaller phase margin);
* ``pulse_hold`` [s]: pulsive, bang-and-release use of a spring-centred stick — after
  ``pulse_hold`` s the operator lets go and the spring re-centres the stick (command 0),
  until the next decision (0 = the command is held);
* ``position_noise`` [m] and ``heading_noise`` [rad]: error in perceiving the vehicle's
  position and heading (third-person view), Ornstein–Uhlenbeck processes with correlation
  time ``perception_tau`` [s] added to the delayed state the pursuit uses.

Only the decision noise, the tremor and the perception error are random. They are drawn
from generators spawned from one ``SeedSequence(seed)`` (child 0: decisions, 1: tremor,
2: perception) in :meth:`SimulatedOperator.reset`: the k-th decision
and the k-th read get the same random numbers in every condition (common random numbers),
so condition differences are not drowned in sampling noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from mpteleop.operators.base import PathLike
from mpteleop.vehicles.base import VehicleState

_EPS_T = 1e-9  # s, tolerance on times


@dataclass(frozen=True)
class OperatorParams:
    """Parameters of :class:`SimulatedOperator` (all validated; units in brackets).

    Parameters
    ----------
    delay : float, default=0.2
        Perception (visual-motor) delay [s], ≥ 0. Literature: 0.14–0.25.
    lookahead : float, default=0.8
        Pure-pursuit lookahead distance along the path [m], > 0.
    refractory : float, default=0.35
        Minimum time between two decisions [s], ≥ 0. Literature: 0.25–0.55.
    threshold : float, default=0.05
        Satisficing threshold on |wanted − current reading| [stick units], ≥ 0.
    omega_n : float, default=11.0
        Neuromuscular natural frequency [rad/s], > 0. Literature: 10–12.
    zeta : float, default=0.25
        Neuromuscular damping ratio [-], 0 < ζ < 1. Literature: 0.2–0.3.
    motor_noise : float, default=0.1
        Endpoint-error standard deviation per unit of correction [-], ≥ 0.
    motor_noise_floor : float, default=0.005
        Endpoint-error standard deviation of any correction [stick units], ≥ 0.
    tremor : float, default=0.0015
        Standard deviation of the tremor displacement at each read [stick units], ≥ 0.
    deadband : float, default=0.05
        Device centre dead zone [stick units], 0 ≤ db < 1. Literature: 0.05–0.1.
    resolution : float, default=1/127
        Device quantisation step [stick units per count] (8-bit axis), ≥ 0; 0 = continuous.
    omega_max : float, default=3.0
        Yaw rate at full deflection [rad/s], > 0 (Table 4).
    speed : float, default=0.5
        Forward speed the operator assumes for pursuit [m/s], > 0.
    substep : float, default=0.01
        Decision-check and integration grid [s], > 0.
    search_window : float, default=1.0
        Half-width of the path-projection window around the previous estimate [m], > 0.
    gain : float, default=1.0
        Multiplier on the wanted reading [-], > 0 (> 1: over-correction).
    pulse_hold : float, default=0.0
        Time a decision's command is held before the stick is released to the centre [s],
        ≥ 0; 0 = held until the next decision.
    position_noise : float, default=0.0
        Standard deviation of the perceived-position error (x and y) [m], ≥ 0.
    heading_noise : float, default=0.0
        Standard deviation of the perceived-heading error [rad], ≥ 0.
    perception_tau : float, default=1.0
        Correlation time of the perception errors [s], > 0.
    perception : {"linear", "hold"}, default="linear"
        Reconstruction of the delayed state between observations: linear interpolation
        (effective delay exactly ``delay`` on smooth motion; a jump between observations
        at t_a < t_b reaches the stick from t_a + delay) or zero-order hold of the latest
        observation at least ``delay`` old (strictly causal: nothing observed at t_b acts
        before t_b + delay; effective delay grows by up to one observation period).
    """

    delay: float = 0.2
    lookahead: float = 0.8
    refractory: float = 0.35
    threshold: float = 0.05
    omega_n: float = 11.0
    zeta: float = 0.25
    motor_noise: float = 0.1
    motor_noise_floor: float = 0.005
    tremor: float = 0.0015
    deadband: float = 0.05
    resolution: float = 1.0 / 127.0
    omega_max: float = 3.0
    speed: float = 0.5
    substep: float = 0.01
    search_window: float = 1.0
    gain: float = 1.0
    pulse_hold: float = 0.0
    position_noise: float = 0.0
    heading_noise: float = 0.0
    perception_tau: float = 1.0
    perception: str = "linear"

    _RULES = {
        "delay": (0.0, None, True),
        "lookahead": (0.0, None, False),
        "refractory": (0.0, None, True),
        "threshold": (0.0, None, True),
        "omega_n": (0.0, None, False),
        "zeta": (0.0, 1.0, False),
        "motor_noise": (0.0, None, True),
        "motor_noise_floor": (0.0, None, True),
        "tremor": (0.0, None, True),
        "deadband": (0.0, 1.0, True),
        "resolution": (0.0, None, True),
        "omega_max": (0.0, None, False),
        "speed": (0.0, None, False),
        "substep": (0.0, None, False),
        "search_window": (0.0, None, False),
        "gain": (0.0, None, False),
        "pulse_hold": (0.0, None, True),
        "position_noise": (0.0, None, True),
        "heading_noise": (0.0, None, True),
        "perception_tau": (0.0, None, False),
    }

    def __post_init__(self) -> None:
        if self.perception not in ("linear", "hold"):
            raise ValueError(f"perception must be 'linear' or 'hold', got {self.perception!r}")
        for f in fields(self):
            if f.name == "perception":
                continue
            value = getattr(self, f.name)
            is_real = isinstance(value, (int, float, np.floating, np.integer))
            if isinstance(value, bool) or not is_real:
                raise TypeError(f"{f.name} must be a real number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{f.name} must be finite, got {value}")
            lo, hi, lo_closed = self._RULES[f.name]
            bad_lo = value < lo if lo_closed else value <= lo
            bad_hi = hi is not None and value >= hi
            if bad_lo or bad_hi:
                lo_s = "[" if lo_closed else "("
                hi_s = f"{hi})" if hi is not None else "inf)"
                raise ValueError(f"{f.name} must be in {lo_s}{lo}, {hi_s}, got {value}")
        if self.substep > 0.1:
            raise ValueError(
                f"substep must be <= 0.1 s (finer than 10 Hz reads), got {self.substep}"
            )


def _wrap_angle(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class SimulatedOperator:
    """A simulated human steering the yaw-rate stick axis along a path.

    See the module docstring for the model. Implements :class:`~mpteleop.operators.Operator`.

    Parameters
    ----------
    path : PathLike
        What the operator follows (e.g. :class:`mpteleop.scenarios.Path`); never shown to
        the assistance by this class.
    params : OperatorParams, optional
        Model parameters (default: ``OperatorParams()``).
    start_s : float, optional
        Arc length of the start on ``path`` [m], where the branch-following projection
        begins. Default: searched along the whole path for the closest point whose tangent
        agrees with the observed heading (so a start on a self-crossing, as on the
        lemniscate, still picks the branch the vehicle is heading along).

    Attributes
    ----------
    decisions_ : list of tuple (t, wanted_reading, command)
        One entry per decision since the last reset: time [s], the wanted reading u*
        [stick units] and the noisy physical command [stick units].
    np_random_motor, np_random_tremor : numpy.random.Generator
        The two generators (decision noise, tremor), created in :meth:`reset`.

    Notes
    -----
    :meth:`last_intent` is a diagnostic for the experimenter (intent error, the ``oracle``
    ruler): the pursuit's wanted reading u* at the last read, from the operator's own
    (delayed) perception. It is what the operator means at that moment, before the
    satisficing threshold, the refractory period, motor noise, the neuromuscular lag and
    the device. An assistance must never be given it, except the oracle ruler.

    Examples
    --------
    >>> from mpteleop.scenarios import racetrack
    >>> from mpteleop.vehicles import VehicleState
    >>> op = SimulatedOperator(racetrack(), OperatorParams(), start_s=0.0)
    >>> op.reset(seed=0)
    >>> state = VehicleState(0.0, np.array([0.0, -5.0, 1.0]), np.array([0.5, 0.0, 0.0]), 0.0, 0.0)
    >>> op.act(0.0, state)
    array([0.])
    """

    n_axes = 1
    axis_names = ("omega",)

    def __init__(
        self, path: PathLike, params: OperatorParams | None = None, *, start_s: float | None = None
    ) -> None:
        if not isinstance(path, PathLike):
            raise TypeError("path must provide closed, length, point_at(), project() (PathLike)")
        self.path = path
        self.start_s = None if start_s is None else float(start_s)
        self._init_model(params)

    def _init_model(self, params: OperatorParams | None) -> None:
        """Check ``params`` and create the (unseeded) generators and the internal state."""
        self.params = OperatorParams() if params is None else params
        if not isinstance(self.params, OperatorParams):
            raise TypeError("params must be an OperatorParams")
        self.np_random_motor: np.random.Generator | None = None
        self.np_random_tremor: np.random.Generator | None = None
        self.np_random_perception: np.random.Generator | None = None
        self._seeded = False
        self._clear()

    def __repr__(self) -> str:
        return f"SimulatedOperator({self.path!r}, {self.params!r})"

    # ------------------------------------------------------------------ protocol
    def reset(self, *, seed: int | None = None) -> None:
        """Start a new trial. ``seed`` (int or None) seeds both generators via SeedSequence.

        With ``seed=None`` the existing generators continue (fresh OS entropy on the very
        first reset), as in Gymnasium.
        """
        if seed is not None or not self._seeded:
            motor, tremor, percept = np.random.SeedSequence(seed).spawn(3)
            self.np_random_motor = np.random.Generator(np.random.PCG64(motor))
            self.np_random_tremor = np.random.Generator(np.random.PCG64(tremor))
            self.np_random_perception = np.random.Generator(np.random.PCG64(percept))
            self._seeded = True
        self._clear()

    def act(self, t: float, state: VehicleState) -> np.ndarray:
        """Stick reading, shape (1,), in [−1, 1] at time ``t`` [s] having observed ``state``.

        ``t`` must not decrease; calling twice at the same ``t`` returns the same reading.
        """
        if not self._seeded:
            raise RuntimeError("call reset() before act()")
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, got {t}")
        if self._t_last_read is not None:
            if t < self._t_last_read - _EPS_T:
                raise ValueError(f"t must not decrease (got {t} after {self._t_last_read})")
            if t <= self._t_last_read + _EPS_T:
                return self._last_reading.copy()
        self._observe(t, state)
        self._advance_perception_error(t)
        p = self.params
        if self._t0 is None:
            self._t0 = t
            self._k = 0
            self._decide(t)
        # Advance the grid up to t: integrate the stick, then check for a decision.
        k_end = int(math.floor((t - self._t0) / p.substep + 1e-6))
        while self._k < k_end:
            self._k += 1
            self._x, self._v = self._propagate(self._x, self._v, self._cmd, p.substep)
            self._decide(self._t0 + self._k * p.substep)
        dt = t - (self._t0 + self._k * p.substep)
        x, _ = self._propagate(self._x, self._v, self._cmd, dt) if dt > 0 else (self._x, self._v)
        tremor = p.tremor * self.np_random_tremor.standard_normal() if p.tremor > 0 else 0.0
        reading = np.array([self._device(x + tremor)])
        self._intent = self._pursuit(t, self._s_est)[0]
        self._t_last_read = t
        self._last_reading = reading
        self._prune(t)
        return reading.copy()

    def last_intent(self) -> np.ndarray | None:
        """What the operator means at the last read (a diagnostic).

        The pure-pursuit reading u* (1,) in stick units from its perception at that time
        (None before the first read). It has no effect on the readings.
        """
        return None if self._intent is None else np.array([self._intent])

    # ------------------------------------------------------------------ internals
    def _clear(self) -> None:
        self._intent: float | None = None
        self._err = np.zeros(3)  # perceived − true: x [m], y [m], heading [rad]
        self._t_percept: float | None = None
        self._t0: float | None = None
        self._k = 0
        self._x = 0.0  # physical stick position [stick units]
        self._v = 0.0  # its velocity [stick units / s]
        self._cmd = 0.0  # neuromuscular command [stick units]
        self._t_decision = -math.inf
        self._s_est: float | None = self.start_s
        self._buf_t: list[float] = []
        self._buf_p: list[np.ndarray] = []
        self._buf_yaw: list[float] = []
        self._t_last_read: float | None = None
        self._last_reading = np.zeros(1)
        self.decisions_: list[tuple[float, float, float]] = []

    def _advance_perception_error(self, t: float) -> None:
        """Step the Ornstein–Uhlenbeck perception errors to time ``t`` (exact update)."""
        p = self.params
        if p.position_noise == 0.0 and p.heading_noise == 0.0:
            return
        rng = self.np_random_perception
        if self._t_percept is None:
            self._err = np.array([p.position_noise, p.position_noise, p.heading_noise]) * (
                rng.standard_normal(3)
            )
        else:
            dt = max(t - self._t_percept, 0.0)
            a = math.exp(-dt / p.perception_tau)
            sd = np.array([p.position_noise, p.position_noise, p.heading_noise])
            self._err = a * self._err + sd * math.sqrt(1.0 - a * a) * rng.standard_normal(3)
        self._t_percept = t

    def _observe(self, t: float, state: VehicleState) -> None:
        pos = np.asarray(state.position, dtype=float).reshape(3)
        yaw = float(state.yaw)
        if not (np.all(np.isfinite(pos)) and math.isfinite(yaw)):
            raise ValueError("observed position and yaw must be finite")
        self._buf_t.append(t)
        self._buf_p.append(pos.copy())
        self._buf_yaw.append(yaw)

    def _prune(self, t: float) -> None:
        horizon = t - self.params.delay - 1.0
        n_drop = 0
        while len(self._buf_t) - n_drop > 2 and self._buf_t[n_drop + 1] < horizon:
            n_drop += 1
        if n_drop:
            del self._buf_t[:n_drop], self._buf_p[:n_drop], self._buf_yaw[:n_drop]

    def _perceive(self, tp: float) -> tuple[np.ndarray, float]:
        """Observed (position, yaw) at time ``tp``, interpolated; held outside the buffer."""
        ts = self._buf_t
        if tp <= ts[0]:
            return self._buf_p[0], self._buf_yaw[0]
        if tp >= ts[-1]:
            return self._buf_p[-1], self._buf_yaw[-1]
        i = int(np.searchsorted(ts, tp, side="right"))  # ts[i-1] <= tp < ts[i]
        if self.params.perception == "hold":
            return self._buf_p[i - 1], self._buf_yaw[i - 1]
        t0, t1 = ts[i - 1], ts[i]
        f = (tp - t0) / (t1 - t0)
        p = self._buf_p[i - 1] + f * (self._buf_p[i] - self._buf_p[i - 1])
        y0 = self._buf_yaw[i - 1]
        yaw = y0 + f * _wrap_angle(self._buf_yaw[i] - y0)
        return p, yaw

    def _wanted_reading(self, tau: float) -> float:
        u, self._s_est = self._pursuit(tau, self._s_est)
        return u

    def _pursuit(self, tau: float, s_est: float | None) -> tuple[float, float]:
        """Wanted reading u* at internal time ``tau`` and the projected arc length.

        Projects from the hint ``s_est``; no state is changed.
        """
        p = self.params
        pos, yaw = self._perceive(tau - p.delay)
        if self._err.any():
            pos = pos + np.array([self._err[0], self._err[1], 0.0])
            yaw = yaw + float(self._err[2])
        path = self.path
        if s_est is None:
            s_est = self._initial_s(pos, yaw)
        s, _ = path.project(pos.reshape(1, 3), s_hint=s_est, window=p.search_window)
        s = float(s[0])
        if path.closed and path.length > 0:
            L = path.length
            s = s_est + ((s - s_est + 0.5 * L) % L - 0.5 * L)  # unwrapped
        goal = np.asarray(path.point_at(s + p.lookahead), dtype=float)
        dx, dy = goal[0] - pos[0], goal[1] - pos[1]
        ell = math.hypot(dx, dy)
        if ell < 1e-9:
            return 0.0, s
        alpha = _wrap_angle(math.atan2(dy, dx) - yaw)
        alpha = min(max(alpha, -0.5 * math.pi), 0.5 * math.pi)
        omega = p.gain * p.speed * 2.0 * math.sin(alpha) / max(ell, 1e-3)
        return min(max(omega / p.omega_max, -1.0), 1.0), s

    def _initial_s(self, pos: np.ndarray, yaw: float) -> float:
        """Where on the path the operator thinks it starts, without a ``start_s``.

        Local projections are tried from hints spread along the whole path; the best
        scores distance + lookahead·(1 − cos heading error), so at a self-crossing the
        branch the vehicle is heading along wins.
        """
        path, w = self.path, self.params.search_window
        if path.length <= 0:
            return 0.0
        hints = np.arange(0.0, path.length, w) if path.length > w else np.array([0.0])
        best, best_score = 0.0, math.inf
        eps = min(0.05, 0.25 * path.length)
        for h in hints:
            s, d = path.project(pos.reshape(1, 3), s_hint=float(h), window=w)
            s = float(s[0])
            ahead = np.asarray(path.point_at(s + eps)) - np.asarray(path.point_at(s - eps))
            if math.hypot(ahead[0], ahead[1]) > 0:
                cos_err = math.cos(math.atan2(ahead[1], ahead[0]) - yaw)
            else:
                cos_err = 1.0
            score = float(d[0]) + self.params.lookahead * (1.0 - cos_err)
            if score < best_score - 1e-12:
                best, best_score = s, score
        return best

    def _decide(self, tau: float) -> None:
        p = self.params
        if (
            p.pulse_hold > 0
            and self._cmd != 0.0
            and tau - self._t_decision >= p.pulse_hold - _EPS_T
        ):
            self._cmd = 0.0  # released: the spring re-centres the stick
        if tau - self._t_decision < p.refractory - _EPS_T:
            return
        wanted = self._wanted_reading(tau)
        current = self._deadzone(min(max(self._cmd, -1.0), 1.0))
        if abs(wanted - current) <= p.threshold:
            return
        target = self._deadzone_inverse(wanted)
        sd = p.motor_noise_floor + p.motor_noise * abs(target - self._cmd)
        cmd = target + sd * self.np_random_motor.standard_normal()
        self._cmd = min(max(cmd, -1.0), 1.0)
        self._t_decision = tau
        self.decisions_.append((tau, wanted, self._cmd))

    def _propagate(self, x: float, v: float, c: float, dt: float) -> tuple[float, float]:
        """Exact solution of x'' + 2ζω x' + ω² x = ω² c over ``dt`` (c constant, ζ < 1)."""
        if dt <= 0.0:
            return x, v
        wn, z = self.params.omega_n, self.params.zeta
        sigma = z * wn
        wd = wn * math.sqrt(1.0 - z * z)
        e0 = x - c
        a = e0
        b = (v + sigma * e0) / wd
        decay = math.exp(-sigma * dt)
        cs, sn = math.cos(wd * dt), math.sin(wd * dt)
        e = decay * (a * cs + b * sn)
        de = decay * ((wd * b - sigma * a) * cs - (sigma * b + wd * a) * sn)
        return c + e, de

    def _deadzone(self, x: float) -> float:
        db = self.params.deadband
        mag = max(abs(x) - db, 0.0) / (1.0 - db)
        return math.copysign(mag, x) if mag > 0 else 0.0

    def _deadzone_inverse(self, u: float) -> float:
        db = self.params.deadband
        if u == 0.0:
            return 0.0
        return math.copysign(db + (1.0 - db) * abs(u), u)

    def _device(self, x: float) -> float:
        r = self._deadzone(min(max(x, -1.0), 1.0))
        q = self.params.resolution
        if q > 0:
            r = round(r / q) * q
        return min(max(r, -1.0), 1.0)
