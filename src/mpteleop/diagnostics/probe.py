"""``mpteleop probe``: drive the adaptive policy with scripted operator streams.

Streams (stick units, one input per ``input_interval`` s, 0.1 s by default, on the 101-value
ω library at v = 0.5 m/s):

* **constant**: ``u = ω*/ω_max + N(0, σ²)`` for ``n_inputs`` inputs;
* **steps**: the intent jumps across the range (every ordered pair of ``levels``), each
  level held ``hold`` inputs with noise ``step_noise``;
* **ramp**: the intent follows a sine (continuous change, as on a figure eight);
* **linear**: the intent ramps linearly from −0.6 to 0.6 stick units in 10 s, then holds;
* **uniform**: the belief forced uniform (K = N, and K large) to compare with ``direct``;
* **hand**: the simulated operators' hand and device (intermittent decisions, motor noise,
  neuromuscular lag with overshoot, dead zone, 8-bit resolution; presets ``hand_operators``)
  driven by four scripted intents — the sine above, steps between levels held 3 s, a
  triangle wave (steady turns, sharp corners) and a small, slow sine (amplitude 0.06
  stick units = 3 grid steps, period 8 s: the corrections that keep a straight line) —
  for ``hand_duration`` s. Unlike the streams above (intent + white noise per input),
  the stick moves in steps at decisions and rings, and it trails the intent by the hand's
  response: the stick signal of the study's closed loop, with a known intent.

**Input interval** (``ProbeConfig.input_interval``, ``mpteleop probe --input-interval``):
every stream above is read once per ``input_interval`` s (the loop's input rate is its
inverse), and the intents keep their time scales in seconds: the sine's period, a step
level's hold (``hold`` inputs at 0.1 s, 3 s), the linear ramp's 10 s and hold of 5 s, the
hand streams' duration. Only the sampling changes: at 0.26 s (the walking humanoid's two
readings per step) a level is held 12 inputs and a hand stream is the same simulated hand
(it moves and decides on its own 0.01 s grid) read every 0.26 s. The constant and uniform
streams have no time scale and keep their numbers of inputs; retention times and lags are
in s. The intent configuration is used as given (its forecast horizon and decision period
are not changed with the interval). The preview streams fly their racetrack lap at 10 Hz
whatever the interval.

**Intent error** (every stream): RMS over the stream of executed − intent and of raw −
intent, in grid steps, for the adaptive policy and for ``direct`` (the raw stick up to the
grid): what the assistance exists to lower.

Figures: belief mass within ±5 grid steps of the intent over time, distinct subsample
size over time, executed vs raw standard deviation, retention time per step (time until the
executed action is first within one grid step of the new intent, inputs counted from the
first input of the new level) and the mean error from 1 s on, agreement
with ``direct``, and per-step timing.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from mpteleop.assist import AdaptivePolicy, DirectPolicy
from mpteleop.env import IntentRecordingOperator, ScriptedOperator, TeleopEnv, run_episode
from mpteleop.env.factory import build_env
from mpteleop.intent.config import IntentConfig
from mpteleop.intent.free_space import FreeSpacePreview
from mpteleop.intent.preview import forecaster_for, preview_features
from mpteleop.operators import OPERATORS, ScriptedIntentOperator
from mpteleop.operators.scripted_intent import corner_intent, sine_intent, step_intent
from mpteleop.platforms import get_platform
from mpteleop.primitives import MotionState, ground_library
from mpteleop.recording import save_run
from mpteleop.scenarios import get_scenario
from mpteleop.settings import update
from mpteleop.teleop import LoopConfig
from mpteleop.vehicles.kinematic import KinematicVehicle


@dataclass(frozen=True)
class ProbeConfig:
    """Scripted streams.

    Parameters
    ----------
    omega : float, default=0.9
        Constant intent ω*, rad/s.
    noise : float, default=0.15
        Stick noise σ of the constant stream, stick units.
    n_inputs : int, default=100
        Inputs of the constant stream.
    levels : tuple of float, default=(-0.9, -0.45, 0.0, 0.45, 0.9)
        Intent levels (stick units) of the step stream; every ordered pair is a step.
    hold : int, default=30
        Inputs each level is held at the 0.1 s interval (3 s); at another
        ``input_interval`` the level is held as long, ``round(0.1 hold / input_interval)``
        inputs (at least 2).
    step_noise : float, default=0.05
        Stick noise while holding a level (and on the ramp), stick units.
    ramp_amplitude, ramp_period : float, default=0.5, 6.0
        Sine intent of the ramp stream: stick units, s.
    hand_operators : tuple of str, default=("A", "B", "C", "N1", "N2")
        Operator presets whose hand and device drive the hand streams (N3 has B's hand).
    hand_duration : float, default=30.0
        Length of each hand stream, s.
    preview_operators : tuple of str, default=("A", "B", "C", "N1", "N2", "N3")
        Operator presets of the preview streams (one racetrack lap each; () skips them),
        and of the map streams.
    map_scenarios : tuple of str, default=()
        Obstacle scenarios of the map streams (:func:`map_streams`; () skips them).
    walk_scenarios : tuple of str, default=()
        Humanoid scenarios of the walk streams (:func:`walk_streams`, the ``humanoid``
        extra; () skips them).
    input_interval : float, default=0.1
        s between two readings of every stream but the preview's (in (0, 1]): the loop's
        input rate is its inverse; the intents keep their time scales in s.
    seed : int, default=0
    """

    omega: float = 0.9
    noise: float = 0.15
    n_inputs: int = 100
    levels: tuple[float, ...] = (-0.9, -0.45, 0.0, 0.45, 0.9)
    hold: int = 30
    step_noise: float = 0.05
    ramp_amplitude: float = 0.5
    ramp_period: float = 6.0
    hand_operators: tuple[str, ...] = ("A", "B", "C", "N1", "N2")
    hand_duration: float = 30.0
    preview_operators: tuple[str, ...] = ("A", "B", "C", "N1", "N2", "N3")
    map_scenarios: tuple[str, ...] = ()
    walk_scenarios: tuple[str, ...] = ()
    input_interval: float = 0.1
    seed: int = 0

    def __post_init__(self) -> None:
        if self.n_inputs < 10 or self.hold < 2:
            raise ValueError("n_inputs must be >= 10 and hold >= 2")
        if not (self.noise >= 0 and self.step_noise >= 0):
            raise ValueError("noise levels must be >= 0")
        if any(abs(v) > 1 for v in self.levels) or len(self.levels) < 2:
            raise ValueError("levels must be at least two values in [-1, 1]")
        unknown = [o for o in self.hand_operators if o not in OPERATORS]
        if not self.hand_operators:
            raise ValueError("hand_operators must name at least one operator preset")
        if unknown:
            raise ValueError(f"unknown hand operators {unknown}; valid: {', '.join(OPERATORS)}")
        unknown = [o for o in self.preview_operators if o not in OPERATORS]
        if unknown:
            raise ValueError(f"unknown preview operators {unknown}; valid: {', '.join(OPERATORS)}")
        bad = [m for m in self.map_scenarios if getattr(get_scenario(m), "world", None) is None]
        if bad:
            raise ValueError(f"map streams need obstacle scenarios, got {bad}")
        walkable = get_platform("humanoid").scenarios
        bad = [w for w in self.walk_scenarios if w not in walkable]
        if bad:
            raise ValueError(f"walk streams need humanoid scenarios {walkable}, got {bad}")
        if not (np.isfinite(self.hand_duration) and self.hand_duration >= 1.0):
            raise ValueError(f"hand_duration must be >= 1 s, got {self.hand_duration}")
        dt = self.input_interval
        if isinstance(dt, bool) or not (isinstance(dt, (int, float)) and 0 < dt <= 1.0):
            raise ValueError(f"input_interval must be a number in (0, 1] s, got {dt!r}")

    @property
    def hold_inputs(self) -> int:
        """Inputs a step level is held at ``input_interval`` (``hold`` at 0.1 s)."""
        return max(2, int(round(0.1 * self.hold / self.input_interval)))


def _run(policy, sticks, seed: int, n_ticks: int | None = None, interval: float = 0.1):
    """One episode of scripted input (one read per ``interval`` s tick) through the policy.

    ``sticks``: the readings (T,), or an operator (then ``n_ticks`` reads). On the 101-value
    ω library at 0.5 m/s, with a kinematic vehicle and no scenario; the loop's input rate
    is ``1 / interval``.
    """
    lib = ground_library()
    loop = LoopConfig(change_threshold=0.0, input_rate_hz=1.0 / interval)
    env = TeleopEnv(lib, policy, KinematicVehicle(), loop_config=loop)
    start = MotionState.steady(lib.commands(50)[0], [0, 0, 1])
    if isinstance(sticks, np.ndarray):
        operator, n_ticks = ScriptedOperator(sticks), len(sticks)
    else:
        operator = sticks
    episode = run_episode(env, operator, seed=seed, options={"start": start}, max_ticks=n_ticks)
    times = np.array([tm["policy_s"] for tm in episode.timing])
    return lib, episode, times


def intent_error(executed: np.ndarray, intent: np.ndarray, step: float) -> float:
    """RMS of ``executed − intent`` (stick units, (T,)) in grid steps of size ``step``."""
    return float(np.sqrt(np.mean(((np.asarray(executed) - np.asarray(intent)) / step) ** 2)))


def _executed(lib, episode) -> np.ndarray:
    return lib.space.normalized(np.array([r.index for r in episode.records]))[:, 0]


def _errors(lib, adaptive_episode, direct_episode, sticks, intent_u) -> dict:
    """Intent errors of one stream: adaptive executed, direct executed, raw stick."""
    step = lib.space.grids[0].normalized_step
    a = intent_error(_executed(lib, adaptive_episode), intent_u, step)
    d = intent_error(_executed(lib, direct_episode), intent_u, step)
    return {
        "adaptive": a,
        "direct": d,
        "raw": intent_error(sticks, intent_u, step),
        "ratio": a / max(d, 1e-12),
    }


def _step_index(lib, u: float) -> int:
    return int(lib.space.grids[0].nearest_index(u))


def constant_stream(
    cfg: ProbeConfig, intent: IntentConfig, rng: np.random.Generator, record: str | None = None
):
    """The constant stream: noisy inputs around the intent ω* through the adaptive policy.

    ``n_inputs`` inputs ``u = ω*/ω_max + N(0, σ²)`` (clipped to [-1, 1]); the same inputs go
    through ``direct`` for the agreement. ``record``: save the adaptive run there
    (:func:`mpteleop.recording.save_run`).

    Returns
    -------
    dict
        Belief mass within ±5 grid steps of the intent per input (and at the 50th input),
        distinct subsample sizes (and their first/last-10 means), the last belief std (grid
        steps), raw and executed std over the second half (stick units) and their ratio,
        agreement with ``direct``, median and 99th-percentile policy step time and median
        per-stage timing (ms), and the last number of receptive fields.
    """
    lib = ground_library()
    target = cfg.omega / lib.space.grids[0].high
    sticks = np.clip(target + rng.normal(0.0, cfg.noise, cfg.n_inputs), -1, 1)
    pol = AdaptivePolicy(intent)
    dt = cfg.input_interval
    lib, loop, times = _run(pol, sticks, cfg.seed, interval=dt)
    if record is not None:
        save_run(loop.records, lib.space, record)
    centre = _step_index(lib, target)
    mass, distinct, var = [], [], []
    # The policy reports a belief at input events only: a stream that repeats one value
    # (no noise, or an intent beyond the range that saturates the stick) has one event.
    asked = [r for r in loop.records if "belief" in r.info]
    for r in asked:
        w = r.info["belief"][0]
        mass.append(float(w[max(centre - 5, 0) : centre + 6].sum()))
        distinct.append(r.n_candidates)
        var.append(float(r.info["belief_var"][0]))
    executed = np.array([r.action[0] for r in loop.records]) / lib.space.grids[0].high
    half = cfg.n_inputs // 2
    direct = DirectPolicy()
    _, dloop, _ = _run(direct, sticks, cfg.seed, interval=dt)
    agree = np.mean([a.index == b.index for a, b in zip(loop.records, dloop.records, strict=False)])
    errors = _errors(lib, loop, dloop, sticks, np.full(len(sticks), target))
    timing = {
        k: float(np.median([r.info["timing"][k] for r in asked])) for k in asked[0].info["timing"]
    }
    return {
        "target_index": centre,
        "mass_within_5_steps": mass,
        "mass_within_5_steps_at_50": mass[min(49, len(mass) - 1)],
        "distinct_subsample": distinct,
        "distinct_first_10_mean": float(np.mean(distinct[:10])),
        "distinct_last_10_mean": float(np.mean(distinct[-10:])),
        "belief_std_steps_last": float(np.sqrt(var[-1]) / lib.space.grids[0].normalized_step),
        "raw_std": float(np.std(sticks[half:])),
        "executed_std": float(np.std(executed[half:])),
        "std_ratio": float(np.std(executed[half:]) / max(np.std(sticks[half:]), 1e-12)),
        "agreement_with_direct": float(agree),
        "step_time_median_ms": float(np.median(times) * 1e3),
        "step_time_p99_ms": float(np.percentile(times, 99) * 1e3),
        "timing_median_ms": {k: v * 1e3 for k, v in timing.items()},
        "n_rfs_last": int(asked[-1].info["n_rfs"][0]),
        "n_input_events": len(asked),
        "intent_error": errors,
    }


def step_stream(cfg: ProbeConfig, intent: IntentConfig, rng: np.random.Generator):
    """The step stream: the intent jumps between every ordered pair of ``levels``.

    Each level is held ``hold`` inputs at 0.1 s (as long at another ``input_interval``:
    :attr:`ProbeConfig.hold_inputs`) with noise ``step_noise``, through the adaptive policy.

    Returns
    -------
    dict
        ``steps``: per step, the levels ``from`` and ``to``, ``retention_s`` (time until the
        executed action is first within one grid step of the new level, inputs counted from
        the first input of the level; None if never) and ``mean_error_after_s`` (mean error
        in grid steps from 1 s on); ``worst_retention_s`` (None if a step never got
        there), ``n_never`` (steps that never did) and ``grid_step`` (stick units).
    """
    lib = ground_library()
    grid = lib.space.grids[0]
    seq = [cfg.levels[0]]
    for a in cfg.levels:
        for b in cfg.levels:
            if a != b:
                seq += [a, b]
    # compress repeats so each element is a new level
    levels = [seq[0]] + [b for a, b in zip(seq, seq[1:], strict=False) if a != b]
    dt, hold = cfg.input_interval, cfg.hold_inputs
    sticks = np.concatenate(
        [np.clip(v + rng.normal(0, cfg.step_noise, hold), -1, 1) for v in levels]
    )
    _, loop, _ = _run(AdaptivePolicy(intent), sticks, cfg.seed, interval=dt)
    _, dloop, _ = _run(DirectPolicy(), sticks, cfg.seed, interval=dt)
    intent_u = np.repeat(np.asarray(levels, dtype=float), hold)
    after = int(np.ceil(1.0 / dt - 1e-9))  # the first input of a level 1 s or more in
    errors = _errors(lib, loop, dloop, sticks, intent_u)
    idx = np.array([r.index for r in loop.records])
    out = []
    for j in range(1, len(levels)):
        start = j * hold
        target = _step_index(lib, levels[j])
        err = np.abs(idx[start : start + hold] - target)
        hit = np.flatnonzero(err <= 1)
        out.append(
            {
                "from": levels[j - 1],
                "to": levels[j],
                "retention_s": None if hit.size == 0 else dt * (int(hit[0]) + 1),
                "mean_error_after_s": float(err[after:].mean()),  # grid steps, from 1 s on
            }
        )
    ret = [o["retention_s"] for o in out]
    worst = None if any(r is None for r in ret) else max(ret)
    return {
        "steps": out,
        "worst_retention_s": worst,
        "n_never": sum(r is None for r in ret),
        "grid_step": grid.normalized_step,
        "intent_error": errors,
    }


def ramp_stream(cfg: ProbeConfig, intent: IntentConfig, rng: np.random.Generator):
    """How the adaptive policy and ``direct`` follow a continuously changing intent.

    The intent is a sine of amplitude ``ramp_amplitude`` stick units and period
    ``ramp_period`` s (like steering through a figure eight), with noise ``step_noise``.
    Returns the RMS error of the executed action to the intent, and its lag, for the
    adaptive policy and for ``direct``.
    """
    dt = cfg.input_interval
    n = int(round(3 * cfg.ramp_period / dt))
    k = np.arange(n)
    intent_u = cfg.ramp_amplitude * np.sin(2 * np.pi * dt * k / cfg.ramp_period)
    sticks = np.clip(intent_u + rng.normal(0, cfg.step_noise, n), -1, 1)
    out = {}
    episodes = {}
    for label, policy in (("adaptive", AdaptivePolicy(intent)), ("direct", DirectPolicy())):
        lib, loop, _ = _run(policy, sticks, cfg.seed, interval=dt)
        episodes[label] = loop
        executed = lib.space.normalized(np.array([r.index for r in loop.records]))[:, 0]
        err = (executed - intent_u) / lib.space.grids[0].normalized_step
        lags = range(0, int(round(1.0 / dt)) + 1)  # up to 1 s
        corr = [np.dot(executed[lag:], intent_u[: n - lag]) for lag in lags]
        out[label] = {
            "rms_error_steps": float(np.sqrt(np.mean(err**2))),
            "lag_s": dt * int(np.argmax(corr)),
        }
    out["intent_error"] = _errors(lib, episodes["adaptive"], episodes["direct"], sticks, intent_u)
    return out


def linear_stream(cfg: ProbeConfig, intent: IntentConfig, rng: np.random.Generator):
    """Linear-ramp stream: intent errors of the adaptive policy and of ``direct``.

    The intent ramps from −0.6 to 0.6 stick units over 10 s, then holds 5 s, with noise
    ``step_noise``.
    """
    dt = cfg.input_interval
    k = np.arange(int(round(15.0 / dt)))  # 15 s
    intent_u = np.clip(-0.6 + 1.2 * k / (10.0 / dt), -0.6, 0.6)  # 1.2 in 10 s
    sticks = np.clip(intent_u + rng.normal(0, cfg.step_noise, k.size), -1, 1)
    lib, loop, _ = _run(AdaptivePolicy(intent), sticks, cfg.seed, interval=dt)
    _, dloop, _ = _run(DirectPolicy(), sticks, cfg.seed, interval=dt)
    return {"intent_error": _errors(lib, loop, dloop, sticks, intent_u)}


def uniform_agreement(cfg: ProbeConfig, intent: IntentConfig, rng: np.random.Generator):
    """Agreement of the adaptive policy with ``direct`` when the belief is forced uniform.

    1000 uniform random inputs, with a flat belief (``prior_uniform = belief_floor = 1``)
    and K = N or K = 20 N draws.

    Returns
    -------
    dict
        Fraction of steps where both execute the same index, keyed ``"K=N"`` and
        ``"K=20N"``.
    """
    sticks = rng.uniform(-1, 1, 1000)
    res = {}
    for label, k in (("K=N", None), ("K=20N", 20 * 101)):
        flat = update(
            intent, {"belief.prior_uniform": 1.0, "belief.floor": 1.0, "sampling.n_samples": k}
        )
        _, a, _ = _run(AdaptivePolicy(flat), sticks, cfg.seed, interval=cfg.input_interval)
        _, b, _ = _run(DirectPolicy(), sticks, cfg.seed, interval=cfg.input_interval)
        res[label] = float(
            np.mean([x.index == y.index for x, y in zip(a.records, b.records, strict=False)])
        )
    return res


def hand_streams(cfg: ProbeConfig, intent: IntentConfig) -> dict:
    """Intent errors on the hand streams, per intent shape and operator preset.

    Each stream is driven through the adaptive policy and through ``direct`` by the same
    :class:`~mpteleop.operators.ScriptedIntentOperator` (seeded from ``cfg.seed``), so both
    see identical readings.

    Returns
    -------
    dict
        ``{shape: {operator: {"adaptive", "direct", "raw", "ratio"}}}`` (grid steps; shapes
        ``sine``, ``steps``, ``corners``, ``small``) and ``"mean_ratio"`` per shape over the
        operators.
    """
    shapes = {
        "sine": sine_intent(cfg.ramp_amplitude, cfg.ramp_period),
        "steps": step_intent((-0.9, -0.45, 0.0, 0.45, 0.9, 0.0, -0.45, 0.9, -0.9, 0.45), 3.0),
        "corners": corner_intent(0.6, 8.0),
        "small": sine_intent(0.06, 8.0),
    }
    dt = cfg.input_interval
    n = int(round(cfg.hand_duration / dt))
    out: dict = {}
    for shape, fn in shapes.items():
        rows = {}
        for name in cfg.hand_operators:
            runs = {}
            for label, policy in (("adaptive", AdaptivePolicy(intent)), ("direct", DirectPolicy())):
                operator = ScriptedIntentOperator(fn, OPERATORS[name])
                lib, episode, _ = _run(policy, operator, cfg.seed, n, dt)
                runs[label] = episode
            sticks = np.array([r.stick[0] for r in runs["direct"].records])
            intent_u = np.array([fn(dt * k) for k in range(n)])
            rows[name] = _errors(lib, runs["adaptive"], runs["direct"], sticks, intent_u)
        out[shape] = rows
    out["mean_ratio"] = {
        shape: float(np.mean([out[shape][o]["ratio"] for o in cfg.hand_operators]))
        for shape in shapes
    }
    return out


def preview_streams(cfg: ProbeConfig, intent: IntentConfig) -> dict:
    """Open-loop intent error of the path-preview forecast, per operator preset.

    Each operator of ``cfg.preview_operators`` flies one racetrack lap with ``none``
    (kinematic vehicle, seed ``cfg.seed``). Every reading goes to a
    :class:`~mpteleop.intent.preview.PreviewForecaster` built from ``intent`` (its preview
    settings), with the preview features of the state it was made on; after each reading
    the forecast is made as the adaptive policy makes it — from the features of the state
    one tick (0.1 s) later, which on the kinematic vehicle is the reference the policy
    advances to, and the reading now — and compared with the next tick's intent, beside
    the next tick's raw stick (what ``direct`` executes then). Empty (only
    ``"mean_ratio"``: NaN) when ``intent.preview.enabled`` is off.

    Returns
    -------
    dict
        ``{operator: {"preview", "raw", "ratio", "lag_s", "forecast_share"}}``: RMS of
        forecast − intent and of raw − intent over the ticks with a forecast (grid steps),
        their ratio, the chosen delay at the end (s), and the share of ticks with a
        forecast; ``"mean_ratio"`` over the operators.
    """
    scenario = get_scenario("racetrack")
    lib = get_platform("kinematic").build_library(scenario)
    grid = lib.space.grids[0]
    if not intent.preview.enabled:
        return {"mean_ratio": float("nan")}
    omega_max = float(np.max(np.abs(grid.values)))
    out: dict = {}
    for name in cfg.preview_operators:
        operator = IntentRecordingOperator(scenario.make_operator(name))
        env = build_env("kinematic", "none", scenario, library=lib)
        episode = run_episode(env, operator, seed=cfg.seed)
        intents = np.array([float(u[0]) for u in operator.intents])
        out[name] = _preview_row(
            lib, episode, intents, intent, scenario.path, scenario.forward_speed, omega_max
        )
    ratios = [out[o]["ratio"] for o in cfg.preview_operators]
    out["mean_ratio"] = float(np.mean(ratios)) if ratios else float("nan")
    return out


def _path_features(path, speed: float, omega_max: float, intent: IntentConfig):
    """``state -> preview features`` towards ``path`` ahead, each projection the next's hint."""
    hint: list = [None]

    def on_path(state):
        f, hint[0] = preview_features(
            path,
            state.position,
            float(state.yaw),
            speed,
            intent.preview.lookaheads,
            omega_max,
            hint[0],
        )
        return f

    return on_path


def _preview_row(lib, episode, intents, intent: IntentConfig, path, speed, omega_max) -> dict:
    """One operator's row of the preview figures over ``episode`` on a known ``path``.

    The forecaster is fed the turn rates towards ``path`` ahead at ``speed`` (m/s), in
    units of ``omega_max`` (rad/s); see :func:`_forecast_errors`.
    """
    features = _path_features(path, speed, omega_max, intent)
    e = _forecast_errors(lib, episode, intents, intent, features)
    return {
        "preview": e["forecast"],
        "raw": e["raw"],
        "ratio": e["ratio"],
        "lag_s": e["lag_s"],
        "forecast_share": e["n_forecasts"] / max(len(episode.records), 1),
    }


def walk_streams(cfg: ProbeConfig, intent: IntentConfig) -> dict:
    """Open-loop intent error of the path preview on the walking humanoid's heading axis.

    Each operator of ``cfg.preview_operators`` walks each scenario of
    ``cfg.walk_scenarios`` (circle, sinusoid) once with ``none`` on the step map (seed
    ``cfg.seed``), read twice per step (every ≈ 0.265 s), its stick the heading command ψ
    scaled as the study's walker operators scale it. Over its readings a forecaster is fed
    the turn rates towards the path ahead (in units of the turn rate at ψ_max), as in
    :func:`preview_streams`; the forecast made after each reading is compared with the
    next reading's intent, beside the next raw stick.

    Returns
    -------
    dict
        ``{scenario: {operator: {"preview", "raw", "ratio", "lag_s", "forecast_share"},
        "mean_ratio"}}`` as :func:`preview_streams` per scenario.
    """
    out: dict = {}
    if not cfg.walk_scenarios:
        return out
    platform = get_platform("humanoid")
    for module, extra in platform.missing():
        raise RuntimeError(f"walk streams need {module} (pip install 'mpteleop[{extra}]')")
    for name in cfg.walk_scenarios:
        scenario = get_scenario(name)
        lib = platform.build_library(scenario)
        options = platform.operator_options(lib)
        omega_max = float(options["omega_max"])
        speed = float(np.mean(lib.commands()[:, 0]))  # the steps' mean forward speed, m/s
        rows: dict = {}
        for op in cfg.preview_operators:
            operator = IntentRecordingOperator(scenario.make_operator(op, **options))
            episode = run_episode(
                build_env(platform, "none", scenario, library=lib), operator, seed=cfg.seed
            )
            intents = np.array([float(u[0]) for u in operator.intents])
            rows[op] = _preview_row(lib, episode, intents, intent, scenario.path, speed, omega_max)
        ratios = [rows[o]["ratio"] for o in cfg.preview_operators]
        rows["mean_ratio"] = float(np.mean(ratios)) if ratios else float("nan")
        out[name] = rows
    return out


def _forecast_errors(lib, episode, intents: np.ndarray, intent: IntentConfig, features) -> dict:
    """Open-loop intent error of a preview forecast over one recorded episode.

    Every reading goes to a fresh forecaster with ``features(state)`` of the state it was
    made on (None: the reading is not observed). After each reading the forecast is made
    as the adaptive policy makes it, from the features of the state one tick later (0.1 s
    on the kinematic vehicle, where it is the reference the policy advances to; the next
    reading's state on the walker) and the reading now, and compared with the next tick's
    intent, beside the next tick's raw stick (what ``direct`` executes then).

    Returns ``forecast`` and ``raw`` (RMS error to the intent over the ticks with a
    forecast, grid steps; NaN without one), their ``ratio``, ``lag_s`` (the delay chosen at
    the end) and ``n_forecasts``.
    """
    grid = lib.space.grids[0]
    forecaster = forecaster_for(intent, grid.normalized_step)
    feats = [features(st) for st in episode.observed]
    sticks = [float(rec.stick[0]) for rec in episode.records]
    pred, raw, meant = [], [], []
    for k, t in enumerate(episode.t):
        if feats[k] is not None:
            forecaster.observe(t, sticks[k], feats[k])
        if k + 1 >= len(feats):
            break
        fc = None if feats[k + 1] is None else forecaster.forecast(feats[k + 1], sticks[k])
        if fc is not None and np.isfinite(intents[k + 1]) and np.isfinite(sticks[k + 1]):
            pred.append(fc.mean)
            raw.append(sticks[k + 1])
            meant.append(intents[k + 1])
    out = {"lag_s": forecaster.lag, "n_forecasts": len(pred)}
    if not pred:
        return {**out, "forecast": float("nan"), "raw": float("nan"), "ratio": float("nan")}
    step = grid.normalized_step
    e_p = intent_error(np.array(pred), np.array(meant), step)
    e_r = intent_error(np.array(raw), np.array(meant), step)
    return {**out, "forecast": e_p, "raw": e_r, "ratio": e_p / max(e_r, 1e-12)}


def _map_stream(scenario, lib, op: str, seed: int, intent: IntentConfig, free_space) -> dict:
    """One operator's row of :func:`map_streams`."""
    operator = IntentRecordingOperator(scenario.make_operator(op))
    env = build_env("kinematic", "none", scenario, library=lib)
    episode = run_episode(env, operator, seed=seed)
    intents = np.array([float(u[0]) for u in operator.intents])
    omega_max = float(np.max(np.abs(lib.space.grids[0].values)))
    speed = scenario.forward_speed

    def on_free_space(state):
        return free_space.features(state.position, float(state.yaw), speed, omega_max)

    on_plan = _path_features(scenario.operator_plan, speed, omega_max, intent)
    fs = _forecast_errors(lib, episode, intents, intent, on_free_space)
    plan = _forecast_errors(lib, episode, intents, intent, on_plan)
    return {
        "free_space": fs["forecast"],
        "plan": plan["forecast"],
        "raw": fs["raw"],
        "free_space_ratio": fs["ratio"],
        "plan_ratio": plan["ratio"],
    }


def map_streams(cfg: ProbeConfig, intent: IntentConfig) -> dict:
    """Open-loop intent error of the free-space forecast, per obstacle scenario and operator.

    Each operator of ``cfg.preview_operators`` drives each scenario of
    ``cfg.map_scenarios`` once with ``none`` (kinematic vehicle, seed ``cfg.seed``). Over
    its readings, as in :func:`preview_streams`, a forecaster is fed the turn rates towards
    the free-space centreline of the scenario's map
    (:class:`~mpteleop.intent.free_space.FreeSpacePreview`, ``intent.free_space``'s trace)
    and, as a ceiling no map can give, towards the operator's own plan (its route, which
    the assistance never sees).

    Returns
    -------
    dict
        ``{scenario: {operator: {"free_space", "plan", "raw", "free_space_ratio",
        "plan_ratio"}, "mean_free_space_ratio", "mean_plan_ratio"}}``: RMS forecast −
        intent and raw stick − intent (grid steps) and their ratios.
    """
    out: dict = {}
    for name in cfg.map_scenarios:
        scenario = get_scenario(name)
        lib = get_platform("kinematic").build_library(scenario)
        free_space = FreeSpacePreview(
            SimpleNamespace(grid=scenario.map), intent.preview.lookaheads, intent.free_space
        )
        rows: dict = {
            op: _map_stream(scenario, lib, op, cfg.seed, intent, free_space)
            for op in cfg.preview_operators
        }
        for key in ("free_space", "plan"):
            rows[f"mean_{key}_ratio"] = float(
                np.mean([rows[o][f"{key}_ratio"] for o in cfg.preview_operators])
            )
        out[name] = rows
    return out


def run_probe(
    cfg: ProbeConfig | None = None, intent: IntentConfig | None = None, record: str | None = None
) -> dict:
    """All probe figures as one JSON-serialisable dict.

    ``record``: save the constant stream's run there.
    """
    cfg = cfg or ProbeConfig()
    intent = intent or IntentConfig()
    rng = np.random.default_rng(cfg.seed)
    return {
        "config": {k: getattr(cfg, k) for k in cfg.__dataclass_fields__},
        "constant": constant_stream(cfg, intent, rng, record),
        "steps": step_stream(cfg, intent, rng),
        "ramp": ramp_stream(cfg, intent, rng),
        "linear": linear_stream(cfg, intent, rng),
        "uniform_agreement": uniform_agreement(cfg, intent, rng),
        "hand": hand_streams(cfg, intent),
        "preview": preview_streams(cfg, intent),
        "map": map_streams(cfg, intent),
        "walk": walk_streams(cfg, intent),
    }


def format_preview(prev: dict) -> list[str]:
    """Lines of the preview figures (:func:`preview_streams`)."""
    lines = [
        "preview (racetrack lap, no assistance), intent error forecast / raw stick,"
        f" open loop: mean ratio {prev['mean_ratio']:.2f}"
    ]
    return lines + _preview_lines(prev, "ticks")


def _preview_lines(rows: dict, unit: str) -> list[str]:
    """One line per operator of preview rows (:func:`_preview_row`); ``unit``: ticks, readings."""
    lines = []
    for o, e in rows.items():
        if isinstance(e, dict):
            lag = "-" if e["lag_s"] is None else f"{e['lag_s']:.1f} s"
            lines.append(
                f"  {o:3s} {e['preview']:6.2f} / {e['raw']:6.2f}  ({e['ratio']:.2f}),"
                f" delay {lag}, forecast on {e['forecast_share']:.0%} of {unit}"
            )
    return lines


def format_walk(streams: dict) -> list[str]:
    """Lines of the walk streams (:func:`walk_streams`)."""
    lines: list[str] = []
    for scenario, rows in streams.items():
        lines.append(
            f"walk streams ({scenario}, humanoid, no assistance, one reading per half step),"
            f" intent error forecast / raw stick, open loop: mean ratio {rows['mean_ratio']:.2f}"
        )
        lines.extend(_preview_lines(rows, "readings"))
    return lines


def format_map(streams: dict) -> list[str]:
    """Lines of the map streams (:func:`map_streams`)."""
    lines: list[str] = []
    for scenario, rows in streams.items():
        lines.append(
            f"map streams ({scenario}, no assistance), intent error of the forecast / raw"
            f" stick, open loop: free-space centreline {rows['mean_free_space_ratio']:.2f},"
            f" the operator's own plan (a ceiling) {rows['mean_plan_ratio']:.2f}"
        )
        for o, e in rows.items():
            if isinstance(e, dict):
                lines.append(
                    f"  {o:3s} free space {e['free_space']:6.2f} ({e['free_space_ratio']:.2f}),"
                    f" plan {e['plan']:6.2f} ({e['plan_ratio']:.2f}), raw {e['raw']:6.2f}"
                )
    return lines


def format_probe(res: dict) -> str:
    """A plain-text table of the probe figures."""
    c, s, u = res["constant"], res["steps"], res["uniform_agreement"]
    dt = res.get("config", {}).get("input_interval", 0.1)
    lines = [] if dt == 0.1 else [f"one input per {dt:g} s (preview streams: 0.1 s)"]
    lines += [
        "constant intent stream",
        f"  belief mass within ±5 steps after 50 inputs : {c['mass_within_5_steps_at_50']:.3f}",
        f"  distinct subsample, first / last 10 inputs  : {c['distinct_first_10_mean']:.1f}"
        f" / {c['distinct_last_10_mean']:.1f}",
        f"  belief std at the end (grid steps)          : {c['belief_std_steps_last']:.2f}",
        f"  executed / raw std (second half)            : {c['executed_std']:.4f} / "
        f"{c['raw_std']:.4f} = {c['std_ratio']:.2f}",
        f"  agreement with direct                       : {c['agreement_with_direct']:.2f}",
        f"  step time median / p99 (ms)                 : {c['step_time_median_ms']:.2f}"
        f" / {c['step_time_p99_ms']:.2f}",
        "  timing breakdown, median (ms)               : "
        + ", ".join(f"{k} {v:.2f}" for k, v in c["timing_median_ms"].items()),
        "  mass near intent over time (every 10th)     : "
        + " ".join(f"{m:.2f}" for m in c["mass_within_5_steps"][::10]),
        "  distinct subsample over time (every 10th)   : "
        + " ".join(str(m) for m in c["distinct_subsample"][::10]),
        "intent steps",
        f"  worst retention (s)                         : {s['worst_retention_s']}"
        f"  (never within hold: {s['n_never']})",
    ]
    for st in s["steps"]:
        lines.append(
            f"    {st['from']:+.2f} → {st['to']:+.2f} : {st['retention_s']} s,"
            f" mean error after 1 s {st['mean_error_after_s']:.1f} steps"
        )
    r = res["ramp"]
    lines.append("continuously changing intent (sine)")
    for label in ("adaptive", "direct"):
        lines.append(
            f"  {label:9s} RMS error to intent (steps) / lag : "
            f"{r[label]['rms_error_steps']:.2f} / {r[label]['lag_s']:.1f} s"
        )
    lines.append("intent error, RMS in grid steps: adaptive / direct / raw  (adaptive ÷ direct)")
    for name, part in (
        ("constant", c),
        ("steps", s),
        ("sine", res["ramp"]),
        ("linear ramp", res.get("linear", {})),
    ):
        e = part.get("intent_error")
        if e is not None:
            lines.append(
                f"  {name:12s} {e['adaptive']:6.2f} / {e['direct']:6.2f} / {e['raw']:6.2f}"
                f"  ({e['ratio']:.2f})"
            )
    hand = res.get("hand")
    if hand is not None:
        lines.append("hand streams (simulated hand and device), intent error adaptive / direct")
        for shape, ratio in hand["mean_ratio"].items():
            cells = ", ".join(
                f"{o} {e['adaptive']:.2f}/{e['direct']:.2f}" for o, e in hand[shape].items()
            )
            lines.append(f"  {shape:8s} mean ratio {ratio:.2f}: {cells}")
    prev = res.get("preview")
    if prev is not None and len(prev) > 1:
        lines.extend(format_preview(prev))
    lines.extend(format_map(res.get("map") or {}))
    lines.extend(format_walk(res.get("walk") or {}))
    lines.append(
        "uniform belief, agreement with direct        : "
        + ", ".join(f"{k} {v:.2f}" for k, v in u.items())
    )
    return "\n".join(lines)
