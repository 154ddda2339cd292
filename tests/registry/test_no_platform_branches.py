"""No code outside a platform's own module branches on a platform's name.

A branch is a comparison (``==``, ``!=``, ``in``, ``not in``, ``startswith``) with a string
constant that is a platform name or one of its vehicle labels. Platform entries live in
``src/mpteleop/platforms``; everything else asks the entry.
"""

import ast
from pathlib import Path

from mpteleop.platforms import PLATFORMS

SRC = Path(__file__).parents[2] / "src" / "mpteleop"
NAMES = {p.name for p in PLATFORMS} | {p.vehicle_id(m) for p in PLATFORMS for m in p.models}


def _strings(node: ast.AST) -> set[str]:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return {node.value}
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return {
            e.value for e in node.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)
        }
    return set()


def branches(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, name) of every comparison of something with a platform-name constant."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for side in [node.left, *node.comparators]:
                found += [(node.lineno, s) for s in _strings(side) if s in NAMES]
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in ("startswith", "endswith")
        ):
            for arg in node.args:
                found += [
                    (node.lineno, s) for s in _strings(arg) if any(n.startswith(s) for n in NAMES)
                ]
    return found


def test_the_scan_finds_a_branch():
    assert branches(ast.parse('if vehicle == "quadrotor": pass')) == [(1, "quadrotor")]
    assert branches(ast.parse('x = kind in ("biped", "biped-full")'))
    assert branches(ast.parse('ok = v.startswith("biped")'))
    assert branches(ast.parse('if vehicle == "boat": pass')) == []


def test_no_platform_name_branch_outside_the_platform_entries():
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        if path.parent.name == "platforms":
            continue
        for line, name in branches(ast.parse(path.read_text())):
            offenders.append(f"{path.relative_to(SRC)}:{line}: {name!r}")
    assert offenders == []
