"""Configuration of a study: which trials, how many, where the results go.

A :class:`StudyConfig` is frozen data. It is built from keyword arguments, from a JSON or
TOML file (:meth:`StudyConfig.from_file`) or from a mapping (:meth:`StudyConfig.from_mapping`),
and every value is checked on construction, so a bad name or value fails before any trial
runs. Errors are :class:`StudyConfigError`, a ``ValueError`` whose message names the
offending key or value and lists the valid ones.

File format (JSON or TOML, the keys of :class:`StudyConfig`)::

    # study.toml
    scenarios = ["racetrack", "lemniscate"]
    operators = ["A", "B", "C", "N1", "N2", "N3"]
    conditions = ["none", "lowpass", "adaptive", "adaptive-paper", "oracle"]
    trials = 5
    seed = 0
    platform = "quadrotor"
    lowpass_rate = "tick"
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from mpteleop.conditions import CONDITIONS, condition_names, get_condition
from mpteleop.intent.config import IntentConfig
from mpteleop.platforms import get_platform, platform_names
from mpteleop.scenarios.scenario import SCENARIOS, get_scenario
from mpteleop.settings import update
from mpteleop.validators import parse_structured, path_text

__all__ = [
    "LOWPASS_RATES",
    "MAX_TRIALS",
    "StudyConfig",
    "StudyConfigError",
    "override_pairs",
    "resolve_operator_factory",
]

#: Rate at which the low-pass filter runs: every 10 Hz loop tick, or each input event.
LOWPASS_RATES = ("tick", "input")
#: Most trials one study plans (its plan, records and report live in memory and one folder;
#: 10⁶ two-minute flights are about 30,000 CPU-hours).
MAX_TRIALS = 1_000_000


class StudyConfigError(ValueError):
    """A study configuration (names, values, file) is invalid."""


def _preset_operators() -> tuple[str, ...]:
    from mpteleop.operators import OPERATORS

    return tuple(sorted(OPERATORS))


def resolve_operator_factory(name: str):
    """The factory of a plug-in operator named ``"package.module:attribute"``.

    The attribute is called as ``factory(scenario)`` and must return an
    :class:`~mpteleop.operators.Operator` (``reset(seed=)``, ``act(t, state)``). Preset
    names (``"A"``, ``"B"``, ``"C"``) return None.

    Raises
    ------
    StudyConfigError
        If the module cannot be imported or has no such callable attribute.
    """
    if ":" not in name:
        return None
    module_name, _, attr = name.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001 - any import failure is a config error
        raise StudyConfigError(
            f"operator {name!r}: cannot import module {module_name!r}: {exc}"
        ) from None
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise StudyConfigError(
            f"operator {name!r}: module {module_name!r} has no callable {attr!r}"
        )
    return factory


def _default_conditions(worlds: bool) -> tuple[str, ...]:
    """Every condition that applies.

    With obstacles in every scenario, all of them; otherwise those that need none.
    """
    return tuple(c.name for c in CONDITIONS if worlds or not c.needs_world)


def _names(key: str, value: Any, valid: tuple[str, ...] | None) -> tuple[str, ...]:
    """A non-empty tuple of distinct names, each in ``valid`` (None: any string)."""
    if isinstance(value, str):
        value = [v for v in value.split(",") if v.strip()]
    if not isinstance(value, (list, tuple)) or not value:
        raise StudyConfigError(f"{key} must be a non-empty list of names, got {value!r}")
    out = []
    for v in value:
        if not isinstance(v, str) or not v.strip():
            raise StudyConfigError(f"{key}: every entry must be a non-empty string, got {v!r}")
        v = v.strip()
        if valid is not None and v not in valid:
            raise StudyConfigError(f"unknown {key[:-1]} {v!r} in {key}; valid: {', '.join(valid)}")
        if v in out:
            raise StudyConfigError(f"{key} lists {v!r} twice")
        out.append(v)
    return tuple(out)


def override_pairs(value: Any) -> tuple[tuple[str, Any], ...]:
    """``value`` (a mapping or pairs of name and value) as pairs sorted by name.

    Lists become tuples (hashable, so a spec stays hashable); a name may appear once.
    """
    items = value.items() if isinstance(value, Mapping) else value
    pairs: dict[str, Any] = {}
    for item in items:
        name, v = item
        if not isinstance(name, str) or not name:
            raise ValueError(f"an override name must be a non-empty string, got {name!r}")
        if name in pairs:
            raise ValueError(f"override {name!r} is given twice")
        pairs[name] = tuple(v) if isinstance(v, list) else v
    return tuple(sorted(pairs.items()))


def _pairs(key: str, value: Any) -> tuple[tuple[str, Any], ...]:
    if value is None:
        return ()
    if not isinstance(value, (Mapping, tuple, list)):
        raise StudyConfigError(f"{key} must be a mapping of names to values, got {value!r}")
    try:
        return override_pairs(value)
    except (ValueError, TypeError) as exc:
        raise StudyConfigError(f"{key}: {exc}") from None


def _operator_params(value: Any, operators: tuple[str, ...]) -> tuple[tuple[str, Any], ...]:
    """Validated overrides of the preset operators' parameters (each preset is checked)."""
    from mpteleop.operators import OPERATORS, OperatorParams

    pairs = _pairs("operator_params", value)
    if not pairs:
        return pairs
    valid = [f.name for f in fields(OperatorParams)]
    unknown = [k for k, _ in pairs if k not in valid]
    if unknown:
        raise StudyConfigError(
            f"unknown operator parameter(s) {', '.join(unknown)} in operator_params; "
            f"valid: {', '.join(valid)}"
        )
    for op in operators:
        if ":" in op:
            raise StudyConfigError(
                f"operator_params apply to preset operators; {op!r} is a plug-in"
            )
        try:
            dataclasses.replace(OPERATORS[op], **dict(pairs))
        except (ValueError, TypeError) as exc:
            raise StudyConfigError(f"operator_params: {exc}") from None
    return pairs


def _intent_settings(value: Any) -> tuple[tuple[str, Any], ...]:
    """Validated dotted intent-model settings (checked against the default model)."""
    pairs = _pairs("intent", value)
    if pairs:
        try:
            update(IntentConfig(), dict(pairs))
        except (ValueError, TypeError) as exc:
            raise StudyConfigError(f"intent: {exc}") from None
    return pairs


def _int(key: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise StudyConfigError(f"{key} must be an integer >= {low}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class StudyConfig:
    """What a study runs: scenarios × operators × conditions × trials, and where to.

    Parameters
    ----------
    scenarios : tuple of str, default: the platform's
        Scenario names, among the platform's scenarios.
    operators : tuple of str, default=("A", "B", "C", "N1", "N2", "N3")
        Simulated-operator presets (three practised, three novices), or plug-ins
        ``"package.module:factory"`` where ``factory(scenario)`` returns an
        :class:`~mpteleop.operators.Operator`.
    conditions : tuple of str, default: every registered condition
        Conditions (:func:`mpteleop.conditions.condition_names`).
    trials : int, default=5
        Trials per scenario × operator × condition, ≥ 1.
    seed : int, default=0
        Base seed, ≥ 0: every trial seed and the randomised order derive from it.
    platform : str, default="quadrotor"
        A registered platform (:func:`mpteleop.platforms.platform_names`): ``quadrotor``
        (RotorPy Crazyflie, SE(3) controller), ``kinematic`` (state = reference; fast, for
        smoke runs), ``humanoid`` (the walking biped).
    model : str, default=""
        The platform's vehicle model ("": its default; the humanoid's ``map`` is the
        step-to-step map, ``full`` the full hybrid simulation of every step).
    lowpass_rate : {"tick", "input"}, default="tick"
        Rate of the low-pass filter: every 10 Hz loop tick (a proper EMA with unit DC gain
        and time constant ≈ 0.14 s) or each input event only (see ``docs/study.md``).
    lowpass_alpha : float, default=0.5
        EMA weight of the newest input, in (0, 1].
    max_duration : float or None, default=None
        Time limit per trial, s; None uses each scenario's own (2 × nominal lap time).
    out : str, default: the platform's (``mpteleop-out/study`` for the quadrotor)
        Output folder.
    workers : int or None, default=None
        Worker processes; None uses ``os.cpu_count()``. 1 runs the trials in this process.
    operator_params : mapping of str to value, default={}
        Fields of :class:`~mpteleop.operators.OperatorParams` replaced in every preset
        operator (``{"delay": 0.3, "motor_noise": 0.2}``); not for plug-in operators.
    intent : mapping of str to value, default={}
        Dotted :class:`~mpteleop.intent.IntentConfig` settings replaced in the intent model
        of the conditions that have one (``{"tracker.horizon": 0.2}``).

    Raises
    ------
    StudyConfigError
        On construction, for any invalid value (the message names it).
    """

    scenarios: tuple[str, ...] | None = None
    operators: tuple[str, ...] = ("A", "B", "C", "N1", "N2", "N3")
    conditions: tuple[str, ...] | None = None
    trials: int = 5
    seed: int = 0
    platform: str = "quadrotor"
    model: str = ""
    lowpass_rate: str = "tick"
    lowpass_alpha: float = 0.5
    max_duration: float | None = None
    out: str | None = None
    workers: int | None = None
    operator_params: Any = ()
    intent: Any = ()

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        if self.platform not in platform_names():
            raise StudyConfigError(
                f"unknown platform {self.platform!r}; valid: {', '.join(platform_names())}"
            )
        plat = get_platform(self.platform)
        try:
            plat.model_of(self.model)
        except ValueError as exc:
            raise StudyConfigError(str(exc)) from None
        set_(
            "scenarios",
            _names(
                "scenarios",
                plat.scenarios if self.scenarios is None else self.scenarios,
                plat.all_scenarios,
            ),
        )
        worlds = all(get_scenario(s).world is not None for s in self.scenarios)
        set_(
            "conditions",
            _names(
                "conditions",
                _default_conditions(worlds) if self.conditions is None else self.conditions,
                None,
            ),
        )
        for c in self.conditions:
            if c not in condition_names():
                raise StudyConfigError(
                    f"unknown condition {c!r} in conditions; valid: {', '.join(condition_names())}"
                )
            if get_condition(c).needs_world and not worlds:
                bare = [s for s in self.scenarios if get_scenario(s).world is None]
                raise StudyConfigError(
                    f"condition {c!r} needs obstacles; scenario(s) {', '.join(bare)} have none"
                )
        ops = _names("operators", self.operators, None)
        presets = _preset_operators()
        for op in ops:
            if ":" in op:
                resolve_operator_factory(op)
            elif op not in presets:
                raise StudyConfigError(
                    f"unknown operator {op!r} in operators; valid: {', '.join(presets)} "
                    "or a plug-in 'package.module:factory'"
                )
        set_("operators", ops)
        set_("trials", _int("trials", self.trials, 1))
        if self.n_trials > MAX_TRIALS:
            raise StudyConfigError(
                f"trials: {self.trials} per cell make {self.n_trials:,} trials in all; a study "
                f"runs at most {MAX_TRIALS:,} (split it into several)"
            )
        set_("seed", _int("seed", self.seed, 0))
        if self.lowpass_rate not in LOWPASS_RATES:
            raise StudyConfigError(
                f"unknown lowpass_rate {self.lowpass_rate!r}; valid: {', '.join(LOWPASS_RATES)}"
            )
        a = self.lowpass_alpha
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not 0.0 < a <= 1.0:
            raise StudyConfigError(f"lowpass_alpha must be a number in (0, 1], got {a!r}")
        set_("lowpass_alpha", float(a))
        m = self.max_duration
        if m is not None:
            if (
                isinstance(m, bool)
                or not isinstance(m, (int, float))
                or not (math.isfinite(m) and m > 0)
            ):
                raise StudyConfigError(f"max_duration must be a number > 0 s or None, got {m!r}")
            set_("max_duration", float(m))
        if self.out is None:
            set_("out", plat.study_out)
        try:
            set_("out", path_text("out", self.out))
        except ValueError as exc:
            raise StudyConfigError(str(exc)) from None
        if self.workers is not None:
            set_("workers", _int("workers", self.workers, 1))
        set_("operator_params", _operator_params(self.operator_params, ops))
        set_("intent", _intent_settings(self.intent))

    # ------------------------------------------------------------------ derived
    @property
    def n_workers(self) -> int:
        """Worker processes to use (``workers``, or ``os.cpu_count()``)."""
        return self.workers or (os.cpu_count() or 1)

    @property
    def n_trials(self) -> int:
        """Total trials: scenarios × operators × conditions × trials."""
        return len(self.scenarios) * len(self.operators) * len(self.conditions) * self.trials

    @property
    def out_dir(self) -> Path:
        """The output folder ``out`` as a :class:`~pathlib.Path`."""
        return Path(self.out)

    # ------------------------------------------------------------------ building
    @classmethod
    def quick(cls, **changes: Any) -> StudyConfig:
        """The ``--quick`` smoke configuration of a platform (``changes["platform"]``).

        The platform's scenarios, operator B, conditions none, lowpass and adaptive (in
        worlds with obstacles: none, safety-scale, nearest-safe and adaptive), 2 trials
        each, then the platform's own ``quick`` settings (quadrotor: 45 s per trial,
        so the racetrack lap is not finished and those trials end as ``timeout``; humanoid:
        1 trial of 30 s); output in the platform's folder + ``-quick``. ``changes``
        override fields.
        """
        plat = get_platform(changes.get("platform", cls.platform))
        scenarios = changes.get("scenarios") or plat.scenarios
        worlds = all(s in SCENARIOS and get_scenario(s).world is not None for s in scenarios)
        base: dict[str, Any] = dict(
            operators=("B",),
            conditions=(
                ("none", "safety-scale", "nearest-safe", "adaptive")
                if worlds
                else ("none", "lowpass", "adaptive")
            ),
            trials=2,
            out=plat.study_out + "-quick",
        )
        base.update(plat.quick)
        base.update(changes)
        return cls(**base)

    def _rebased(self, changes: Mapping[str, Any]) -> dict[str, Any]:
        """``changes``, plus the platform defaults to re-derive when the platform changes."""
        out = dict(changes)
        new = out.get("platform", self.platform)
        if new != self.platform and new in platform_names():
            old = get_platform(self.platform)
            if "scenarios" not in out and self.scenarios == old.scenarios:
                out["scenarios"] = None
            if "model" not in out:
                out["model"] = ""
            if "out" not in out and self.out in (old.study_out, old.study_out + "-quick"):
                quick = self.out.endswith("-quick")
                out["out"] = get_platform(new).study_out + ("-quick" if quick else "")
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], base: StudyConfig | None = None) -> StudyConfig:
        """A config from ``data`` (keys of :class:`StudyConfig`) over ``base`` (default: defaults).

        Raises
        ------
        StudyConfigError
            For unknown keys (named) or invalid values.
        """
        if not isinstance(data, Mapping):
            raise StudyConfigError(
                f"a study config must be a mapping of keys to values, got {type(data).__name__}"
            )
        valid = [f.name for f in fields(cls)]
        unknown = sorted(str(k) for k in data if k not in valid)
        if unknown:
            raise StudyConfigError(
                f"unknown study config key(s) {', '.join(unknown)}; valid: {', '.join(valid)}"
            )
        base = base or cls()
        return dataclasses.replace(base, **base._rebased(data))

    @classmethod
    def from_file(cls, path: str | os.PathLike, base: StudyConfig | None = None) -> StudyConfig:
        """Load a JSON (``.json``) or TOML (``.toml``) file; see :meth:`from_mapping`.

        Raises
        ------
        StudyConfigError
            If the file is missing, unreadable, malformed, of another type, or invalid.
        """
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix not in (".json", ".toml"):
            raise StudyConfigError(f"config file {p}: expected a .json or .toml file")
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise StudyConfigError(
                f"config file {p}: cannot read it: {exc.strerror or exc}"
            ) from None
        except UnicodeDecodeError as exc:
            raise StudyConfigError(
                f"config file {p} is not UTF-8 text (byte {exc.start}: {exc.reason})"
            ) from None
        try:
            data = parse_structured(text, suffix[1:])
        except (ValueError, UnicodeDecodeError) as exc:  # JSONDecodeError, TOMLDecodeError
            raise StudyConfigError(f"config file {p} is malformed: {exc}") from None
        try:
            return cls.from_mapping(data, base)
        except StudyConfigError as exc:
            raise StudyConfigError(f"config file {p}: {exc}") from None

    def replace(self, **changes: Any) -> StudyConfig:
        """A copy with fields replaced (validated again; a new platform brings its defaults)."""
        return dataclasses.replace(self, **self._rebased(changes))

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict of the fields (tuples as lists, overrides as mappings)."""
        out = {
            k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()
        }
        for key in ("operator_params", "intent"):
            out[key] = {k: list(v) if isinstance(v, tuple) else v for k, v in getattr(self, key)}
        return out
