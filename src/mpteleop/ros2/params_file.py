"""The ``--params-file`` files of ``mpteleop ros2``, checked before rclpy reads them.

rcl reports a missing or malformed parameters file as an ``[ERROR]`` log line and an
``RCLError`` of two lines; :func:`check_ros_args` refuses such a file first, with one
:class:`~mpteleop.validators.UsageError` that names it (exit status 2). A file passes when
it exists, is readable UTF-8 text, parses as YAML, and has the shape of a ROS 2 parameters
file: a mapping of node names (or ``/**`` for every node; namespaces may nest) to
``{ros__parameters: {name: value, …}}``, a value being a scalar, a list of scalars or a
mapping of further names. What rcl alone decides (the types of a list's items) is left to
it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mpteleop.validators import UsageError, parse_structured, path_text

__all__ = ["check_params_file", "check_ros_args", "params_files"]

SHAPE = "node_name: {ros__parameters: {name: value, ...}} (or /**: for every node)"


def params_files(ros_args: list[str]) -> list[str]:
    """The files that ``--params-file`` names in ROS arguments (after ``--ros-args``).

    Raises ``UsageError`` if a ``--params-file`` has no file after it.
    """
    files = []
    in_ros = False
    for k, arg in enumerate(ros_args):
        if arg == "--ros-args":
            in_ros = True
        elif arg == "--":
            in_ros = False
        elif in_ros and arg == "--params-file":
            if k + 1 >= len(ros_args) or ros_args[k + 1] in ("--", "--ros-args"):
                raise UsageError("--params-file needs a file name")
            files.append(ros_args[k + 1])
    return files


def check_ros_args(ros_args: list[str]) -> None:
    """Check every ``--params-file`` of ``ros_args`` (:func:`check_params_file`)."""
    for name in params_files(ros_args):
        check_params_file(name)


def check_params_file(name: str) -> None:
    """Raise ``UsageError`` naming the file if it is not a readable ROS 2 parameters file."""
    try:
        path = Path(path_text("--params-file", name))
    except ValueError as exc:
        raise UsageError(str(exc)) from None

    def fail(what: str) -> UsageError:
        return UsageError(f"--params-file {name}: {what}")

    if not path.exists():
        raise fail("no such file")
    if path.is_dir():
        raise fail("is a folder, not a parameters file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise fail(f"is not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    except OSError as exc:
        raise fail(f"cannot be read: {exc.strerror or exc}") from None
    try:
        data = parse_structured(text, "yaml")
    except ValueError as exc:
        raise fail(f"is not valid YAML: {exc}") from None
    problem = _shape_problem(data)
    if problem:
        raise fail(f"is not a ROS 2 parameters file ({problem}); expected {SHAPE}")


def _shape_problem(data: Any) -> str:
    """What is wrong with the parsed file's shape, or ''."""
    if data is None:
        return "it is empty"
    if not isinstance(data, Mapping) or not data:
        return f"the top level is {_kind(data)}, not a mapping of node names"
    for node, value in data.items():
        problem = _node_problem(str(node), value)
        if problem:
            return problem
    return ""


def _node_problem(where: str, value: Any) -> str:
    """A node (or namespace) entry: a mapping holding ros__parameters or further nodes."""
    if not isinstance(value, Mapping) or not value:
        return f"{where!r} holds {_kind(value)}, not ros__parameters or node names"
    for key, sub in value.items():
        name = f"{where}.{key}"
        if key == "ros__parameters":
            if not isinstance(sub, Mapping):
                return f"{name!r} is {_kind(sub)}, not a mapping of parameter names"
            problem = _parameters_problem(name, sub)
        else:
            problem = _node_problem(name, sub)
        if problem:
            return problem
    return ""


def _parameters_problem(where: str, params: Mapping) -> str:
    """Parameter values: scalars, lists of scalars, or mappings of further names."""
    for key, value in params.items():
        name = f"{where}.{key}"
        if isinstance(key, (list, tuple, Mapping)):
            return f"a key under {where!r} is {_kind(key)}"
        if isinstance(value, Mapping):
            problem = _parameters_problem(name, value) if value else f"{name!r} has no value"
        elif isinstance(value, list):
            bad = [v for v in value if not _is_scalar(v)]
            problem = f"{name!r} is a list holding {_kind(bad[0])}" if bad else ""
        else:
            problem = "" if _is_scalar(value) else f"{name!r} has no value"
        if problem:
            return problem
    return ""


def _is_scalar(v: Any) -> bool:
    """Not a container and not empty (rcl reads a date or a tagged value as a string)."""
    return v is not None and not isinstance(v, (Mapping, list, tuple))


def _kind(v: Any) -> str:
    if v is None:
        return "empty"
    if isinstance(v, Mapping):
        return "an empty mapping" if not v else "a mapping"
    if isinstance(v, (list, tuple)):
        return "a list"
    return f"the value {v!r:.40}"
