"""One study trial: scenario, operator, policy, loop and vehicle built from a seed, flown once.

A :class:`TrialSpec` names everything a trial depends on; :func:`run_trial` builds the
pieces from it and flies until the lap is done (``completed``) or the scenario's time limit
(``timeout``); a diverging vehicle ends the trial as ``failed``. The result is a metrics
:class:`~mpteleop.metrics.TrialResult` with the per-tick signals the report draws, plus a
flat row of metrics that do not need the operator's steering-entropy scale α (that is
computed over all of an operator's ``none`` trials, see :mod:`mpteleop.study.runner`).

Seeds
-----
``spec.seed`` is the *trial seed*. It is derived from (base seed, scenario, operator, trial
number) by :func:`trial_seed` and does **not** depend on the condition, so the three
conditions of one trial number see identical operator noise (common random numbers).
Three child seeds are spawned from it with ``numpy.random.SeedSequence``: the operator's,
the vehicle's (motor noise; zero on the default Crazyflie) and the policy's (Algorithm 1's
draws). A trial is a pure function of its spec: :func:`run_trial` twice gives the same
numbers.

Loop
----
The trial is one episode of :class:`mpteleop.env.TeleopEnv` (scenario, vehicle, policy,
library) driven by the operator: at every input tick t = k / 10 Hz the operator reads the
vehicle state observed at t, the env runs the tick (loop, vehicle over [t, t + 0.1 s) at
its 100 Hz controller rate, lap rule at t + 0.1 s).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpteleop.conditions import get_condition
from mpteleop.env import child_seeds, run_episode
from mpteleop.env.episode import IntentRecordingOperator
from mpteleop.env.factory import build_env, resolve_scenario
from mpteleop.metrics import TrialResult, TrialStatus, summarize
from mpteleop.metrics.obstacles import collision_metrics, rest_metrics, stop_metrics
from mpteleop.platforms import Platform, TrialSignals, get_platform, platform_of_vehicle
from mpteleop.primitives.library import PrimitiveLibrary
from mpteleop.settings import update
from mpteleop.study.config import LOWPASS_RATES, override_pairs, resolve_operator_factory

__all__ = [
    "TrialOutcome",
    "TrialSpec",
    "build_operator",
    "run_trial",
    "trial_seed",
]

#: Version of the per-trial record format (part of the spec hash).
RECORD_VERSION = 5


def trial_seed(base_seed: int, scenario: str, operator: str, trial: int) -> int:
    """Seed of trial number ``trial`` of ``operator`` in ``scenario`` (any condition).

    ``SeedSequence([base_seed, crc32(scenario), crc32(operator), trial])``, first 32-bit
    word: stable across runs, platforms and Python versions.
    """
    key = [int(base_seed), zlib.crc32(scenario.encode()), zlib.crc32(operator.encode()), int(trial)]
    return int(np.random.SeedSequence(key).generate_state(1)[0])


@dataclass(frozen=True)
class TrialSpec:
    """Everything a trial depends on.

    Attributes
    ----------
    scenario : str
        Scenario name.
    operator : str
        Operator preset, or plug-in ``"package.module:factory"``.
    condition : str
        A registered condition (:func:`mpteleop.conditions.condition_names`).
    trial : int
        Trial number within scenario × operator × condition, from 0.
    seed : int
        Trial seed (:func:`trial_seed`; identical across conditions).
    platform : str, default="quadrotor"
        A registered platform (:func:`mpteleop.platforms.platform_names`).
    model : str, default=""
        The platform's vehicle model ("": its default).
    lowpass_rate : {"tick", "input"}, default="tick"
    lowpass_alpha : float, default=0.5
    max_duration : float or None, default=None
        Time limit, s (None: the scenario's).
    operator_params : tuple of (str, value), default=()
        Fields of the preset's :class:`~mpteleop.operators.OperatorParams` replaced for this
        trial (``(("delay", 0.3),)``); a mapping is accepted and sorted by name.
    intent : tuple of (str, value), default=()
        Dotted :class:`~mpteleop.intent.IntentConfig` settings replaced in the condition's
        intent model (``(("tracker.horizon", 0.2),)``); ignored by conditions without one.
        Both are left out of the record and the spec hash when empty, so the trials of a
        study without them keep their hashes.
    """

    scenario: str
    operator: str
    condition: str
    trial: int
    seed: int
    platform: str = "quadrotor"
    model: str = ""
    lowpass_rate: str = "tick"
    lowpass_alpha: float = 0.5
    max_duration: float | None = None
    operator_params: tuple[tuple[str, Any], ...] = ()
    intent: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "operator_params", override_pairs(self.operator_params))
        object.__setattr__(self, "intent", override_pairs(self.intent))
        get_condition(self.condition)
        get_platform(self.platform).model_of(self.model)
        if self.lowpass_rate not in LOWPASS_RATES:
            raise ValueError(f"unknown lowpass_rate {self.lowpass_rate!r}")

    @property
    def platform_entry(self) -> Platform:
        """The registered :class:`~mpteleop.platforms.Platform` of ``platform``."""
        return get_platform(self.platform)

    @property
    def vehicle(self) -> str:
        """The vehicle label of the records (e.g. ``"quadrotor"``, ``"biped-full"``)."""
        return self.platform_entry.vehicle_id(self.model)

    @property
    def trial_id(self) -> str:
        """File-name-safe identifier, e.g. ``racetrack-B-adaptive-03``."""
        op = "".join(c if c.isalnum() else "_" for c in self.operator)
        return f"{self.scenario}-{op}-{self.condition}-{self.trial:02d}"

    def result_metadata(self) -> dict[str, Any]:
        """The ``metadata`` of this trial's :class:`TrialResult` (scenario … seed)."""
        return {
            "scenario": self.scenario,
            "operator": self.operator,
            "condition": self.condition,
            "trial": self.trial,
            "seed": self.seed,
        }

    def child_seeds(self) -> dict[str, int]:
        """Seeds of the operator, the vehicle and the policy, spawned from ``seed``.

        Spawned with :func:`mpteleop.env.child_seeds`, as :meth:`~mpteleop.env.TeleopEnv.reset`
        does.
        """
        return child_seeds(self.seed)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-serialisable dict (inverse of :meth:`from_dict`).

        ``operator_params`` and ``intent`` are mappings, and left out when empty.
        """
        out = dataclasses.asdict(self)
        for key in _OVERRIDES:
            pairs = getattr(self, key)
            if pairs:
                out[key] = {k: list(v) if isinstance(v, tuple) else v for k, v in pairs}
            else:
                del out[key]
        return out

    def intent_config(self):
        """The condition's intent model with ``intent`` applied.

        None without ``intent`` or for a condition without an intent model (the condition
        then builds its own, as in a study without overrides).
        """
        base = get_condition(self.condition).intent_config()
        if base is None or not self.intent:
            return None
        return update(base, dict(self.intent))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrialSpec:
        """Rebuild a spec from :meth:`to_dict` output.

        A record that names a ``vehicle`` label instead of ``platform`` and ``model`` is
        read with the platform and model of that label.
        """
        data = dict(data)
        if "vehicle" in data and "platform" not in data:
            plat, model = platform_of_vehicle(data.pop("vehicle"))
            data.update(platform=plat.name, model="" if model == plat.models[0] else model)
        return cls(**data)

    def hash_payload(self) -> dict[str, Any]:
        """What the spec hash covers.

        The spec (a condition's settings only for the conditions that read them), the
        record version and the condition's fixed parameters (its intent model, so a
        re-tuned intent model is re-run on resume).
        """
        spec = self.to_dict()
        cond = get_condition(self.condition)
        for name in ("lowpass_rate", "lowpass_alpha"):
            if name not in cond.settings:  # the filter's settings do not touch other trials
                del spec[name]
        if cond.intent is None:  # nor the intent settings a condition without a model
            spec.pop("intent", None)
        payload: dict[str, Any] = {"spec": spec, "record_version": RECORD_VERSION}
        if cond.hashed is not None:
            payload.update(cond.hashed())
        return payload

    def spec_hash(self) -> str:
        """SHA-256 (hex) of :meth:`hash_payload` as canonical JSON."""
        text = json.dumps(self.hash_payload(), sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True, eq=False)
class TrialOutcome:
    """A finished trial.

    Attributes
    ----------
    spec : TrialSpec
    result : TrialResult
        Per-tick signals at the input rate: ``time`` (T,), ``stick`` (T, 1) (clamped reading
        held between valid reads), ``action`` (T, 1) rad/s, ``position`` (T, 3) observed at
        each tick, ``event_times`` (new inputs), ``subsample_size`` (one per new input: size
        of the set offered). ``signals``: ``reference`` (T, 3); ``yaw`` (T,);
        ``new_input`` (T,) 0/1; ``n_candidates`` (T,); per new input (E,):
        ``input_stick`` (the stick at the event), ``belief_mean``/``belief_std`` (stick
        units) of the belief predicted *for* that input (NaN for the first and outside
        the adaptive condition), ``direct_index`` (grid index nearest to the input),
        ``executed_index`` (grid index executed), ``previous_index`` (executing just
        before the input; −1 for the initial state or the stop primitive).
    metrics : dict
        Flat row: spec fields, seeds, :func:`~mpteleop.metrics.summarize` without α
        (path distance, input rate, subsample size), completion, tracking, assistance
        diagnostics, timing (``sim_time_s``, ``wall_time_s``, ``sim_per_wall``).
    """

    spec: TrialSpec
    result: TrialResult
    metrics: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable record of the outcome (inverse of :meth:`from_dict`).

        Holds ``ok`` (True), the spec, its hash and hashed payload, the seeds, the metrics
        (non-finite values as None) and the result (:meth:`TrialResult.to_dict`).
        """
        return {
            "ok": True,
            "spec": self.spec.to_dict(),
            "spec_hash": self.spec.spec_hash(),
            "hashed": json.loads(json.dumps(self.spec.hash_payload(), default=repr)),
            "seeds": self.spec.child_seeds(),
            "metrics": _json_scalars(self.metrics),
            "result": self.result.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrialOutcome:
        """Rebuild an outcome from :meth:`to_dict` output (metrics' None back to NaN)."""
        metrics = {k: (math.nan if v is None else v) for k, v in data["metrics"].items()}
        return cls(
            TrialSpec.from_dict(data["spec"]), TrialResult.from_dict(data["result"]), metrics
        )


#: The override fields of a :class:`TrialSpec` (pairs of name and value).
_OVERRIDES = ("operator_params", "intent")


def _json_scalars(row: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in row.items():
        if isinstance(v, (np.floating, np.integer, np.bool_)):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            v = None
        out[k] = v
    return out


def build_operator(spec: TrialSpec, scenario, library: PrimitiveLibrary):
    """The simulated operator of ``spec`` on its platform's ``library`` in ``scenario``.

    A plug-in factory is called as ``factory(scenario)``; a preset gets the platform's
    :attr:`~mpteleop.platforms.Platform.operator_options`.
    """
    factory = resolve_operator_factory(spec.operator)
    if factory is not None:
        if spec.operator_params:
            raise ValueError(
                f"operator {spec.operator!r} is a plug-in; operator_params apply to presets only"
            )
        return factory(scenario)
    options = {**spec.platform_entry.operator_options(library), **dict(spec.operator_params)}
    return scenario.make_operator(spec.operator, **options)


def run_trial(spec: TrialSpec) -> TrialOutcome:
    """Fly one trial; deterministic from ``spec``.

    Parameters
    ----------
    spec : TrialSpec

    Returns
    -------
    TrialOutcome

    Raises
    ------
    Exception
        Whatever a part raises (e.g. a plug-in operator); the runner records it. A
        diverging quadrotor (``FloatingPointError``) is not raised: the trial ends as
        ``failed`` with the signals up to then.
    """
    wall0 = time.perf_counter()
    plat = spec.platform_entry
    scenario = resolve_scenario(spec.scenario, spec.max_duration)
    assert scenario is not None
    library = plat.build_library(scenario)
    vehicle = plat.build_vehicle(library, plat.model_of(spec.model))
    operator = IntentRecordingOperator(build_operator(spec, scenario, library))
    env = build_env(
        plat,
        spec.condition,
        scenario,
        library=library,
        vehicle=vehicle,
        lowpass_alpha=spec.lowpass_alpha,
        lowpass_rate=spec.lowpass_rate,
        intent=spec.intent_config(),
        intent_source=operator.current,
    )
    episode = run_episode(env, operator, seed=spec.seed)
    wall = time.perf_counter() - wall0

    space = library.space
    log = episode.arrays(space.ndim)
    status = env.status
    ts = log["t"]
    t_end = ts[-1] if status is TrialStatus.FAILED else ts[-1] + env.tick
    new_input = log["new_input"]
    events = _input_events(episode.records, space)
    result = TrialResult(
        time=ts,
        stick=np.where(np.isfinite(log["stick"]), log["stick"], 0.0),  # before the first read
        action=np.where(np.isfinite(log["action"]), log["action"], 0.0),
        position=log["position"],
        event_times=ts[new_input],
        subsample_size=log["n_candidates"][new_input],
        status=status,
        duration=t_end - ts[0],
        metadata=spec.result_metadata(),
        signals={
            "reference": log["reference"],
            "yaw": log["yaw"],
            "new_input": new_input.astype(float),
            "n_candidates": log["n_candidates"].astype(float),
            "intent": np.array(operator.intents, dtype=float).reshape(len(ts), -1)[:, 0],
            **events,
        },
    )
    metrics = trial_metrics(spec, result, scenario, library)
    metrics["failure"] = env.failure
    assert env.tracker is not None
    metrics["progress_fraction"] = env.tracker.covered / scenario.task_length
    metrics["task_completed"] = status is TrialStatus.COMPLETED
    metrics["completion_time_s"] = result.duration if status is TrialStatus.COMPLETED else math.nan
    metrics["n_switches"] = int(np.sum(log["switched"]))
    if scenario.world is not None:
        metrics.update(
            collision_metrics(log["position"], env.tick, scenario.world, plat.footprint_radius)
        )
        metrics.update(stop_metrics(log["index"], log["stale"], log["switched"], env.tick))
        metrics.update(rest_metrics(log["position"], env.tick, scenario.forward_speed))
    diagnostics = vehicle.diagnostics()
    metrics.update(diagnostics)
    metrics.update(plat.trial_metrics(TrialSignals(new_input, env.failure, diagnostics)))
    metrics["sim_time_s"] = result.duration
    metrics["wall_time_s"] = wall
    metrics["sim_per_wall"] = result.duration / wall if wall > 0 else math.nan
    return TrialOutcome(spec, result, metrics)


def _input_events(records, space) -> dict[str, np.ndarray]:
    """Per new input (E,): the stick, the belief predicted for it and three indices.

    The belief is the one predicted *for* the input (mean, std; NaN before the first and
    outside the adaptive condition); the indices are the grid index nearest to the stick,
    the one executed and the one executing just before (−1: initial state or stop).
    """
    grid = space.grids[0]
    stick, mean, std, direct, executed, previous = [], [], [], [], [], []
    last_mean = last_std = math.nan
    before = -2  # library index executing until the tick (< 0: initial/stop)
    for rec in records:
        if rec.new_input:
            d = int(np.argmin(np.abs(grid.normalized_values - rec.stick[0])))
            stick.append(float(rec.stick[0]))
            direct.append(d)
            executed.append(int(space.unravel(rec.index)[0][0]) if rec.index >= 0 else d)
            previous.append(int(space.unravel(before)[0][0]) if before >= 0 else -1)
            mean.append(last_mean)
            std.append(last_std)
            if "belief_mean" in rec.info:
                last_mean = float(rec.info["belief_mean"][0])
                last_std = float(np.sqrt(rec.info["belief_var"][0]))
        before = rec.index
    return {
        "input_stick": np.array(stick),
        "belief_mean": np.array(mean),
        "belief_std": np.array(std),
        "direct_index": np.array(direct, dtype=float),
        "executed_index": np.array(executed, dtype=float),
        "previous_index": np.array(previous, dtype=float),
    }


def trial_metrics(
    spec: TrialSpec, result: TrialResult, scenario, library: PrimitiveLibrary, alpha=None
) -> dict[str, Any]:
    """The metric row of a trial (steering entropy only when ``alpha`` is given).

    Parameters
    ----------
    spec : TrialSpec
    result : TrialResult
    scenario : Scenario
        For the path (distance metrics; the closed track's closing segment included).
    library : PrimitiveLibrary
        The trial's library: its size N (subsample fraction) and its grid (diagnostics
        in grid steps; executed actions in stick units).
    alpha : float, optional
        Steering-entropy scale of the operator.
    """
    library_size = library.size
    grid = library.space.grids[0]
    grid_step = grid.normalized_step
    row: dict[str, Any] = {"trial_id": spec.trial_id}
    row.update(spec.to_dict())
    for key, prefix in zip(_OVERRIDES, ("operator", "intent"), strict=True):
        row.pop(key, None)  # one column per override, named as in a sweep spec
        row.update({f"{prefix}.{k}": v for k, v in getattr(spec, key)})
    row["vehicle"] = spec.vehicle
    row.update({f"seed_{k}": v for k, v in spec.child_seeds().items()})
    meta_keys = set(result.metadata)
    summary = summarize(
        result, alpha, path=scenario.path.vertices, closed_path=False, library_size=library_size
    )
    row.update({k: v for k, v in summary.items() if k not in meta_keys})
    d = result.signals["direct_index"]
    e = result.signals["executed_index"]
    prev = result.signals["previous_index"]
    off = e - d
    row["assist_altered_fraction"] = float(np.mean(off != 0)) if off.size else math.nan
    row["assist_offset_mean_steps"] = float(np.mean(np.abs(off))) if off.size else math.nan
    row["first_input_altered"] = bool(off.size and off[0] != 0)
    # overrides that lie on the side of the previous action: the set lagged the input
    altered = (off != 0) & (prev >= 0)
    toward = np.sign(off) == np.sign(prev - d)
    row["assist_holdback_fraction"] = float(np.mean(toward[altered])) if altered.any() else math.nan
    row.update(intent_errors(result, grid_step, grid.high))
    bstd = result.signals["belief_std"]
    bstd = bstd[np.isfinite(bstd)]
    row["belief_std_mean_steps"] = float(np.mean(bstd) / grid_step) if bstd.size else math.nan
    return row


def intent_errors(result: TrialResult, grid_step: float, action_high: float) -> dict[str, float]:
    """Intent errors of a trial, in grid steps.

    RMS of executed − intent and of raw − intent over the ticks from the first new input on
    where the operator's intent is known (NaN without an intent signal).

    The executed action in stick units is ``action / action_high`` (``action`` in the
    grid's unit, e.g. rad/s on the ±3 rad/s ω grid or rad on the biped's ±0.4 rad ψ grid;
    ``action_high`` the grid's upper end), the raw input the clamped stick held between
    reads.
    """
    intent = result.signals.get("intent")
    nan = {"intent_error_executed_steps": math.nan, "intent_error_raw_steps": math.nan}
    if intent is None or result.event_times.size == 0:
        return nan
    t0 = float(result.event_times[0])
    ok = (result.time >= t0) & np.isfinite(intent)
    if not ok.any():
        return nan
    executed = result.action[ok, 0] / action_high
    raw = result.stick[ok, 0]
    it = intent[ok]
    return {
        "intent_error_executed_steps": float(np.sqrt(np.mean((executed - it) ** 2)) / grid_step),
        "intent_error_raw_steps": float(np.sqrt(np.mean((raw - it) ** 2)) / grid_step),
    }
