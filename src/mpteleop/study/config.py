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
    vehicle = "quadrotor"
    lowpass_rate = "tick"
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

__all__ = [
    "BIPED_VEHICLES",
    "CONDITIONS",
    "HUMANOID_SCENARIO_NAMES",
    "LOWPASS_RATES",
    "SCENARIO_NAMES",
    "VEHICLES",
    "StudyConfig",
    "StudyConfigError",
    "resolve_operator_factory",
]

#: Conditions of the protocol: no assistance, EMA low-pass on the raw input, adaptive (the
#: default intent model), adaptive-paper (the paper's configuration) and the oracle ruler
#: (told the simulated operator's intent; a diagnostic bound, not an assistance).
CONDITIONS = ("none", "lowpass", "adaptive", "adaptive-paper", "oracle")
#: Scenarios of the quadrotor experiment family (``mpteleop.scenarios``).
SCENARIO_NAMES = ("racetrack", "lemniscate")
#: Scenarios of the humanoid experiment family (walking biped, gait library).
HUMANOID_SCENARIO_NAMES = ("circle", "sinusoid")
#: What executes the selected primitives (``biped``: the walker's step-to-step map,
#: ``biped-full``: every step through the full hybrid simulation).
VEHICLES = ("quadrotor", "kinematic", "biped", "biped-full")
BIPED_VEHICLES = ("biped", "biped-full")
#: Rate at which the low-pass filter runs: every 10 Hz loop tick, or each input event.
LOWPASS_RATES = ("tick", "input")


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


def _int(key: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise StudyConfigError(f"{key} must be an integer >= {low}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class StudyConfig:
    """What a study runs: scenarios × operators × conditions × trials, and where to.

    Parameters
    ----------
    scenarios : tuple of str, default=("racetrack", "lemniscate")
        Scenario names (:data:`SCENARIO_NAMES`).
    operators : tuple of str, default=("A", "B", "C", "N1", "N2", "N3")
        Simulated-operator presets (three practised, three novices), or plug-ins
        ``"package.module:factory"`` where ``factory(scenario)`` returns an
        :class:`~mpteleop.operators.Operator`.
    conditions : tuple of str, default=("none", "lowpass", "adaptive", "adaptive-paper", "oracle")
        Conditions (:data:`CONDITIONS`).
    trials : int, default=5
        Trials per scenario × operator × condition, ≥ 1.
    seed : int, default=0
        Base seed, ≥ 0: every trial seed and the randomised order derive from it.
    vehicle : {"quadrotor", "kinematic", "biped", "biped-full"}, default="quadrotor"
        RotorPy Crazyflie with the SE(3) controller, or the kinematic vehicle (state =
        reference; fast, for smoke runs); for the humanoid scenarios the walking biped on
        its step-to-step map or on the full hybrid simulation.
    lowpass_rate : {"tick", "input"}, default="tick"
        Rate of the low-pass filter: every 10 Hz loop tick (a proper EMA with unit DC gain
        and time constant ≈ 0.14 s) or each input event only (see ``docs/study.md``).
    lowpass_alpha : float, default=0.5
        EMA weight of the newest input, in (0, 1].
    max_duration : float or None, default=None
        Time limit per trial, s; None uses each scenario's own (2 × nominal lap time).
    out : str, default="mpteleop-out/study"
        Output folder.
    workers : int or None, default=None
        Worker processes; None uses ``os.cpu_count()``. 1 runs the trials in this process.

    Raises
    ------
    StudyConfigError
        On construction, for any invalid value (the message names it).
    """

    scenarios: tuple[str, ...] = SCENARIO_NAMES
    operators: tuple[str, ...] = ("A", "B", "C", "N1", "N2", "N3")
    conditions: tuple[str, ...] = CONDITIONS
    trials: int = 5
    seed: int = 0
    vehicle: str = "quadrotor"
    lowpass_rate: str = "tick"
    lowpass_alpha: float = 0.5
    max_duration: float | None = None
    out: str = "mpteleop-out/study"
    workers: int | None = None

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_(
            "scenarios",
            _names("scenarios", self.scenarios, SCENARIO_NAMES + HUMANOID_SCENARIO_NAMES),
        )
        set_("conditions", _names("conditions", self.conditions, CONDITIONS))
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
        set_("seed", _int("seed", self.seed, 0))
        if self.vehicle not in VEHICLES:
            raise StudyConfigError(
                f"unknown vehicle {self.vehicle!r}; valid: {', '.join(VEHICLES)}"
            )
        walking = [sc in HUMANOID_SCENARIO_NAMES for sc in self.scenarios]
        if any(walking) and not all(walking):
            raise StudyConfigError("humanoid and quadrotor scenarios cannot share a study")
        if all(walking) != (self.vehicle in BIPED_VEHICLES):
            raise StudyConfigError(
                f"vehicle {self.vehicle!r} does not go with scenarios {', '.join(self.scenarios)}"
                f" (humanoid scenarios need one of {', '.join(BIPED_VEHICLES)})"
            )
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
        if isinstance(self.out, os.PathLike):
            set_("out", os.fspath(self.out))
        if not isinstance(self.out, str) or not self.out:
            raise StudyConfigError(f"out must be a non-empty path, got {self.out!r}")
        if self.workers is not None:
            set_("workers", _int("workers", self.workers, 1))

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
        """The ``--quick`` smoke configuration (≤ 30 s with the report on 2 cores).

        Both scenarios, operator B, conditions none, lowpass and adaptive, 2 trials each,
        45 s per trial (the racetrack lap is not finished: those trials end as
        ``timeout``), quadrotor.
        ``changes`` override fields.
        """
        base = dict(
            operators=("B",),
            conditions=("none", "lowpass", "adaptive"),
            trials=2,
            max_duration=45.0,
            out="mpteleop-out/study-quick",
        )
        base.update(changes)
        return cls(**base)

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
        return dataclasses.replace(base, **dict(data))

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
            if suffix == ".json":
                data = json.loads(text)
            else:
                import tomllib

                data = tomllib.loads(text)
        except (ValueError, UnicodeDecodeError) as exc:  # JSONDecodeError, TOMLDecodeError
            raise StudyConfigError(f"config file {p} is malformed: {exc}") from None
        try:
            return cls.from_mapping(data, base)
        except StudyConfigError as exc:
            raise StudyConfigError(f"config file {p}: {exc}") from None

    def replace(self, **changes: Any) -> StudyConfig:
        """A copy with fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict of the fields (tuples as lists)."""
        return {
            k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()
        }
