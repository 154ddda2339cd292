"""A sweep's specification: study settings shared by every point, the design, the swept values.

A :class:`SweepSpec` is frozen data, read from a TOML (or JSON) file by
:meth:`SweepSpec.from_file` and checked on construction: unknown keys, unknown parameter
names, empty ranges and invalid values fail before any trial runs, with a
:class:`SweepSpecError` (a :class:`~mpteleop.study.config.StudyConfigError`) naming them.

File format::

    # sweep.toml
    out = "mpteleop-out/sweep"     # the sweep's folder (default)
    metric = "steering_entropy"     # what the paired difference compares (default)
    treatment = "adaptive"          # treatment − reference, per trial pair (defaults)
    reference = "none"
    report = false                  # each point's own report.md and figures (default false)

    [study]                         # StudyConfig keys shared by every point
    platform = "kinematic"
    scenarios = ["racetrack"]
    operators = ["B", "N1"]
    conditions = ["none", "adaptive"]
    trials = 4

    [design]
    kind = "grid"                   # every combination; or "random": `samples` points
    # samples = 20                  # random only
    # seed = 0                      # random only: seeds the draws

    [parameters]                    # name = a list of values, or a range
    "operator.delay" = [0.1, 0.2, 0.3]
    "operator.motor_noise" = { low = 0.05, high = 0.3, num = 4 }

A parameter is ``operator.<field>`` (:class:`~mpteleop.operators.OperatorParams`, for
every preset operator), ``intent.<dotted setting>`` (the intent model of the conditions
that have one) or a study setting (``scenarios``, ``operators``, ``conditions``,
``trials``, ``seed``, ``lowpass_alpha``, ``lowpass_rate``, ``max_duration``, ``model``). In a
grid a range is ``num`` evenly spaced values from ``low`` to ``high``; in a random design
it is drawn uniformly in ``[low, high]`` (integers when both ends are integers) and a list
is drawn from with equal weights.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mpteleop.study.config import StudyConfig, StudyConfigError
from mpteleop.validators import parse_structured

__all__ = ["DESIGNS", "Parameter", "Point", "SweepSpec", "SweepSpecError", "point_id"]

#: Design kinds.
DESIGNS = ("grid", "random")
#: Study settings a parameter may sweep (the others are the sweep's own).
STUDY_PARAMETERS = (
    "scenarios",
    "operators",
    "conditions",
    "trials",
    "seed",
    "lowpass_alpha",
    "lowpass_rate",
    "max_duration",
    "model",
)
#: Most points a sweep plans.
MAX_POINTS = 10_000
#: Extra entropy word of the random design's draws.
_DESIGN_KEY = 0x7377656570  # "sweep"

_TOP_KEYS = ("out", "metric", "treatment", "reference", "report", "study", "design", "parameters")
_DESIGN_KEYS = ("kind", "samples", "seed")
_RANGE_KEYS = ("low", "high", "num")


class SweepSpecError(StudyConfigError):
    """A sweep specification (keys, names, ranges, values) is invalid."""


def _scalar(name: str, v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        raise SweepSpecError(f"parameter {name!r}: values must be finite, got {v!r}")
    if not isinstance(v, (str, int, float, bool, list)):
        raise SweepSpecError(f"parameter {name!r}: a value must be a number or a string, got {v!r}")
    return tuple(v) if isinstance(v, list) else v


@dataclass(frozen=True)
class Parameter:
    """One swept setting: a list of ``values``, or a range ``low``..``high`` (``num`` in a grid).

    Attributes
    ----------
    name : str
        ``operator.<field>``, ``intent.<setting>`` or a study setting.
    values : tuple
        The listed values (empty for a range).
    low, high : float or None
        The range's ends (None for a list).
    num : int or None
        Grid values of a range.
    """

    name: str
    values: tuple = ()
    low: float | None = None
    high: float | None = None
    num: int | None = None

    def __post_init__(self) -> None:
        n = self.name
        head, dot, rest = n.partition(".")
        if not ((head in ("operator", "intent") and dot and rest) or n in STUDY_PARAMETERS):
            raise SweepSpecError(
                f"unknown parameter {n!r}; a parameter is operator.<field>, intent.<setting> or "
                f"one of {', '.join(STUDY_PARAMETERS)}"
            )
        if self.low is None and self.high is None:
            if not self.values:
                raise SweepSpecError(f"parameter {n!r} has no values (an empty list)")
            vals = tuple(_scalar(n, v) for v in self.values)
            if len(set(map(repr, vals))) != len(vals):
                raise SweepSpecError(f"parameter {n!r} lists a value twice")
            object.__setattr__(self, "values", vals)
            if self.num is not None:
                raise SweepSpecError(f"parameter {n!r}: num goes with low and high")
            return
        for key in ("low", "high"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise SweepSpecError(f"parameter {n!r}: {key} must be a finite number, got {v!r}")
        assert self.low is not None and self.high is not None
        if self.low > self.high:
            raise SweepSpecError(
                f"parameter {n!r}: empty range, low {self.low!r} > high {self.high!r}"
            )
        if self.num is not None and (
            isinstance(self.num, bool) or not isinstance(self.num, int) or self.num < 1
        ):
            raise SweepSpecError(f"parameter {n!r}: num must be an integer >= 1, got {self.num!r}")
        if self.num is not None and self.num > 1 and self.low == self.high:
            raise SweepSpecError(f"parameter {n!r}: {self.num} values of an empty range")

    @classmethod
    def from_value(cls, name: str, value: Any) -> Parameter:
        """A parameter from its file entry: a list, or a table ``{low, high, num}``."""
        if isinstance(value, Mapping):
            unknown = sorted(set(value) - set(_RANGE_KEYS))
            if unknown:
                raise SweepSpecError(
                    f"parameter {name!r}: unknown key(s) {', '.join(unknown)}; "
                    f"a range has {', '.join(_RANGE_KEYS)}"
                )
            if "low" not in value or "high" not in value:
                raise SweepSpecError(f"parameter {name!r}: a range needs low and high")
            return cls(name, low=value["low"], high=value["high"], num=value.get("num"))
        if isinstance(value, (list, tuple)):
            return cls(name, values=tuple(value))
        raise SweepSpecError(
            f"parameter {name!r}: expected a list of values or a table {{low, high, num}}, "
            f"got {value!r}"
        )

    @property
    def is_range(self) -> bool:
        """Whether this is a range (else a list)."""
        return self.low is not None

    @property
    def integer(self) -> bool:
        """A range whose ends are both integers (its values are integers)."""
        return isinstance(self.low, int) and isinstance(self.high, int)

    def grid(self) -> tuple:
        """The values of a grid (a range needs ``num``)."""
        if not self.is_range:
            return self.values
        if self.num is None:
            raise SweepSpecError(f"parameter {self.name!r}: a range in a grid needs num")
        assert self.low is not None and self.high is not None
        vals = np.linspace(self.low, self.high, self.num)
        if self.integer:
            out = tuple(dict.fromkeys(int(round(v)) for v in vals))
            if len(out) != self.num:
                raise SweepSpecError(
                    f"parameter {self.name!r}: {self.num} integers do not fit in "
                    f"[{self.low}, {self.high}]"
                )
            return out
        return tuple(float(v) for v in vals)

    def draw(self, rng: np.random.Generator) -> Any:
        """One value of a random design from ``rng``."""
        if not self.is_range:
            return self.values[int(rng.integers(len(self.values)))]
        assert self.low is not None and self.high is not None
        if self.integer:
            return int(rng.integers(int(self.low), int(self.high) + 1))
        return float(rng.uniform(self.low, self.high))


@dataclass(frozen=True)
class Point:
    """One point of the design: its index, values and study configuration.

    Attributes
    ----------
    index : int
    values : tuple of (str, value)
        Parameter name and value, in the spec's parameter order.
    config : StudyConfig
        The point's study (output in its own folder under the sweep's).
    """

    index: int
    values: tuple[tuple[str, Any], ...]
    config: StudyConfig

    @property
    def point_id(self) -> str:
        """Folder name: ``p003-1a2b3c4d`` (index and a hash of the values)."""
        return point_id(self.index, self.values)


def point_id(index: int, values: tuple[tuple[str, Any], ...]) -> str:
    """``p<index>-<hash of the values>``: a changed spec never reuses a point's folder."""
    text = json.dumps([[k, v] for k, v in values], default=repr)
    return f"p{index:03d}-{hashlib.sha256(text.encode()).hexdigest()[:8]}"


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs; see the module docstring for the file format.

    Parameters
    ----------
    study : mapping
        :class:`StudyConfig` keys shared by every point (not ``out``).
    parameters : tuple of Parameter
        The swept settings, ≥ 1, distinct names.
    design : {"grid", "random"}, default="grid"
    samples : int or None
        Points of a random design, ≥ 1 (required there, refused in a grid).
    seed : int, default=0
        Seed of the random design's draws (and of the intervals' bootstrap).
    out : str, default="mpteleop-out/sweep"
    metric : str, default="steering_entropy"
        A column of ``trials.csv`` compared between the conditions.
    treatment, reference : str, default "adaptive", "none"
        Conditions of the paired difference (both must be in the study's conditions).
    report : bool, default=False
        Write each point's own study report (the sweep's report is always written).
    workers : int or None
        Worker processes of each point's study (None: ``os.cpu_count()``).

    Raises
    ------
    SweepSpecError
    """

    study: Mapping[str, Any]
    parameters: tuple[Parameter, ...]
    design: str = "grid"
    samples: int | None = None
    seed: int = 0
    out: str = "mpteleop-out/sweep"
    metric: str = "steering_entropy"
    treatment: str = "adaptive"
    reference: str = "none"
    report: bool = False
    workers: int | None = None

    def __post_init__(self) -> None:
        if self.design not in DESIGNS:
            raise SweepSpecError(f"unknown design {self.design!r}; valid: {', '.join(DESIGNS)}")
        if not self.parameters:
            raise SweepSpecError("a sweep needs at least one parameter ([parameters] is empty)")
        names = [p.name for p in self.parameters]
        if len(set(names)) != len(names):
            raise SweepSpecError(f"a parameter is given twice in {', '.join(names)}")
        if not isinstance(self.study, Mapping):
            raise SweepSpecError(f"[study] must be a table of study settings, got {self.study!r}")
        if "out" in self.study or "workers" in self.study:
            raise SweepSpecError(
                "[study] cannot set out or workers (the sweep's out and --workers set them)"
            )
        valid = [f.name for f in dataclasses.fields(StudyConfig)]
        unknown = sorted(str(k) for k in self.study if k not in valid)
        if unknown:
            raise SweepSpecError(
                f"unknown [study] key(s) {', '.join(unknown)}; valid: {', '.join(valid)}"
            )
        object.__setattr__(self, "study", dict(self.study))
        if self.design == "random":
            s = self.samples
            if isinstance(s, bool) or not isinstance(s, int) or s < 1:
                raise SweepSpecError(f"a random design needs samples, an integer >= 1, got {s!r}")
        elif self.samples is not None:
            raise SweepSpecError("samples is for a random design; a grid has every combination")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SweepSpecError(f"seed must be an integer >= 0, got {self.seed!r}")
        for key in ("metric", "treatment", "reference", "out"):
            v = getattr(self, key)
            if not isinstance(v, str) or not v.strip():
                raise SweepSpecError(f"{key} must be a non-empty string, got {v!r}")
        if self.treatment == self.reference:
            raise SweepSpecError(f"treatment and reference are both {self.treatment!r}")
        if not isinstance(self.report, bool):
            raise SweepSpecError(f"report must be true or false, got {self.report!r}")
        n = self.n_points
        if n > MAX_POINTS:
            raise SweepSpecError(
                f"the design has {n:,} points; a sweep runs at most {MAX_POINTS:,}"
            )
        points = self.points()  # every point's study is valid before any trial runs
        for pt in points:
            conds = pt.config.conditions or ()
            for role in ("treatment", "reference"):
                if getattr(self, role) not in conds:
                    raise SweepSpecError(
                        f"{role} {getattr(self, role)!r} is not among the conditions "
                        f"{', '.join(conds)} of point {pt.point_id}"
                    )

    # ------------------------------------------------------------------ design
    @property
    def n_points(self) -> int:
        """Points of the design."""
        if self.design == "random":
            assert self.samples is not None
            return self.samples
        return math.prod(len(p.grid()) for p in self.parameters)

    def _values(self) -> list[tuple[tuple[str, Any], ...]]:
        names = [p.name for p in self.parameters]
        if self.design == "grid":
            return [
                tuple(zip(names, combo, strict=True))
                for combo in itertools.product(*(p.grid() for p in self.parameters))
            ]
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, _DESIGN_KEY]))
        assert self.samples is not None
        return [tuple((p.name, p.draw(rng)) for p in self.parameters) for _ in range(self.samples)]

    def config_of(self, values: tuple[tuple[str, Any], ...], out: str) -> StudyConfig:
        """The study of a point with ``values``, written to ``out``.

        Raises
        ------
        SweepSpecError
            If the values make an invalid study (the message names the point's values).
        """
        study = dict(self.study)
        ops = dict(study.pop("operator_params", None) or {})
        intent = dict(study.pop("intent", None) or {})
        for name, v in values:
            head, _, rest = name.partition(".")
            if head == "operator" and rest:
                ops[rest] = v
            elif head == "intent" and rest:
                intent[rest] = v
            else:
                study[name] = list(v) if isinstance(v, tuple) else v
        data = {**study, "operator_params": ops, "intent": intent, "out": out}
        if self.workers is not None:
            data["workers"] = self.workers
        try:
            return StudyConfig.from_mapping(data)
        except StudyConfigError as exc:
            shown = ", ".join(f"{k} = {v!r}" for k, v in values)
            raise SweepSpecError(f"point ({shown}): {exc}") from None

    def points(self) -> list[Point]:
        """Every point in order (a random design's draws are seeded by ``seed``)."""
        out: list[Point] = []
        for i, values in enumerate(self._values()):
            folder = str(Path(self.out) / "points" / point_id(i, values))
            out.append(Point(i, values, self.config_of(values, folder)))
        return out

    @property
    def n_trials(self) -> int:
        """Trials over all points."""
        return sum(p.config.n_trials for p in self.points())

    # ------------------------------------------------------------------ files
    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], **changes: Any) -> SweepSpec:
        """A spec from a file's table; ``changes`` (``out``, ``workers``) win.

        Raises
        ------
        SweepSpecError
            For unknown keys (named) or invalid values.
        """
        if not isinstance(data, Mapping):
            raise SweepSpecError(f"a sweep spec is a table, got {type(data).__name__}")
        unknown = sorted(set(data) - set(_TOP_KEYS))
        if unknown:
            raise SweepSpecError(
                f"unknown sweep key(s) {', '.join(unknown)}; valid: {', '.join(_TOP_KEYS)}"
            )
        design = data.get("design", {})
        if not isinstance(design, Mapping):
            raise SweepSpecError(f"[design] must be a table, got {design!r}")
        unknown = sorted(set(design) - set(_DESIGN_KEYS))
        if unknown:
            raise SweepSpecError(
                f"unknown [design] key(s) {', '.join(unknown)}; valid: {', '.join(_DESIGN_KEYS)}"
            )
        params = data.get("parameters", {})
        if not isinstance(params, Mapping):
            raise SweepSpecError(f"[parameters] must be a table, got {params!r}")
        kw: dict[str, Any] = {
            k: data[k] for k in ("out", "metric", "treatment", "reference", "report") if k in data
        }
        kw.update(
            study=data.get("study", {}),
            parameters=tuple(Parameter.from_value(str(k), v) for k, v in params.items()),
            design=design.get("kind", "grid"),
            samples=design.get("samples"),
            seed=design.get("seed", 0),
        )
        kw.update({k: v for k, v in changes.items() if v is not None})
        return cls(**kw)

    @classmethod
    def from_file(cls, path: str | os.PathLike, **changes: Any) -> SweepSpec:
        """Load a ``.toml`` or ``.json`` spec; see :meth:`from_mapping`.

        Raises
        ------
        SweepSpecError
            If the file is missing, unreadable, malformed or invalid (named with the file).
        """
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix not in (".toml", ".json"):
            raise SweepSpecError(f"sweep spec {p}: expected a .toml or .json file")
        try:
            data = parse_structured(p.read_text(encoding="utf-8"), suffix[1:])
        except OSError as exc:
            raise SweepSpecError(f"sweep spec {p}: cannot read it: {exc.strerror or exc}") from None
        except (ValueError, UnicodeDecodeError) as exc:
            raise SweepSpecError(f"sweep spec {p} is malformed: {exc}") from None
        try:
            return cls.from_mapping(data, **changes)
        except SweepSpecError as exc:
            raise SweepSpecError(f"sweep spec {p}: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (the file's tables)."""
        params: dict[str, Any] = {}
        for p in self.parameters:
            if p.is_range:
                params[p.name] = {"low": p.low, "high": p.high, "num": p.num}
            else:
                params[p.name] = [list(v) if isinstance(v, tuple) else v for v in p.values]
        return {
            "out": self.out,
            "metric": self.metric,
            "treatment": self.treatment,
            "reference": self.reference,
            "report": self.report,
            "study": dict(self.study),
            "design": {"kind": self.design, "samples": self.samples, "seed": self.seed},
            "parameters": params,
        }

    def replace(self, **changes: Any) -> SweepSpec:
        """A copy with fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)
