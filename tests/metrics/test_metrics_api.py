"""Meta-tests of mpteleop.metrics: every argument and field is documented."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re

import pytest

import mpteleop.metrics as M

MODULES = ["entropy", "frequency", "path", "subsample", "result", "aggregate"]
_NAME_LINE = re.compile(r"^\s*(\w+(?:\s*,\s*\w+)*)\s*:")


def documented_names(doc: str, section: str) -> set[str]:
    """Names listed under a numpydoc section (``name : type`` lines)."""
    lines = inspect.cleandoc(doc).splitlines()
    names: set[str] = set()
    inside = False
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if nxt.strip() and set(nxt.strip()) == {"-"}:
            inside = line.strip() == section
            continue
        if inside and line and not line.startswith(" "):
            m = _NAME_LINE.match(line)
            if m:
                names.update(n.strip() for n in m.group(1).split(","))
    return names


def test_the_docstring_parser_sees_missing_parameters():
    def f(a, bb, c):
        """Doc.

        Parameters
        ----------
        a, c : int
            Things.
            not_a_param : nested text is ignored

        Returns
        -------
        None
        """

    assert documented_names(f.__doc__, "Parameters") == {"a", "c"}
    assert documented_names(f.__doc__, "Returns") == set()  # "None" has no " : "


def public_functions():
    for name in M.__all__:
        obj = getattr(M, name)
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            for meth_name, meth in vars(obj).items():
                if meth_name.startswith("_"):
                    continue
                if isinstance(meth, classmethod):
                    meth = meth.__func__
                if inspect.isfunction(meth):
                    yield f"{name}.{meth_name}", meth


@pytest.mark.parametrize("qualname,func", list(public_functions()))
def test_every_parameter_is_documented(qualname, func):
    assert func.__doc__, f"{qualname} has no docstring"
    params = [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]
    if params:
        missing = set(params) - documented_names(func.__doc__, "Parameters")
        assert not missing, f"{qualname}: undocumented parameters {sorted(missing)}"
    assert "Returns" in func.__doc__, f"{qualname}: no Returns section"


@pytest.mark.parametrize(
    "cls", [getattr(M, n) for n in M.__all__ if dataclasses.is_dataclass(getattr(M, n))]
)
def test_every_result_field_is_documented(cls):
    fields = {f.name for f in dataclasses.fields(cls)}
    missing = fields - documented_names(cls.__doc__, "Attributes")
    assert not missing, f"{cls.__name__}: undocumented fields {sorted(missing)}"


def test_public_names_are_exported():
    for name in M.__all__:
        assert getattr(M, name) is not None
    for mod_name in MODULES:
        mod = importlib.import_module(f"mpteleop.metrics.{mod_name}")
        for name in getattr(mod, "__all__", []):
            if not name.isupper() and name not in ("DEFAULT_EPSILON", "EDGE_FACTORS"):
                assert name in M.__all__, f"{mod_name}.{name} not re-exported"
