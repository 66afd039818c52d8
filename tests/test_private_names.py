"""No private name crosses a module in the servo side of the house (bus, calib, calibrate,
simbus, firmware_sim, the planner's servo model, the families): a module uses another's public
interface only, so a driver can change its insides (or its SDK) without the tools noticing.

Read from the source with `ast`: an import of an underscored name from another module, an
underscored attribute of anything but `self`/`cls` that the module itself does not define, and
`getattr(x, "_name")` are what reaching inside looks like.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
AREA = ["animatronic/bus", "animatronic/families", "animatronic/calibrate", "animatronic/simbus.py",
        "calib", "firmware_sim", "animatronic/shaping/plant.py"]
FILES = sorted(p for a in AREA for p in ([ROOT / a] if a.endswith(".py") else (ROOT / a).rglob("*.py")))


def private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def defined_here(tree: ast.AST) -> set[str]:
    """The private names a module defines itself (functions, classes, attributes it assigns)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            names.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return {n for n in names if private(n)}


def reaches_inside(source: str) -> list[str]:
    tree = ast.parse(source)
    own = defined_here(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            found += [f"line {node.lineno}: imports {a.name}" for a in node.names if private(a.name)]
        elif isinstance(node, ast.Attribute) and private(node.attr) and node.attr not in own:
            if not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
                found.append(f"line {node.lineno}: .{node.attr}")
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "getattr"
              and len(node.args) > 1 and isinstance(node.args[1], ast.Constant)
              and isinstance(node.args[1].value, str) and private(node.args[1].value)):
            found.append(f"line {node.lineno}: getattr(..., {node.args[1].value!r})")
    return found


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_name_crosses_a_module(path):
    assert reaches_inside(path.read_text(encoding="utf-8")) == []


def test_the_check_sees_each_way_in():
    source = ("from animatronic.bus.dynamixel import _signed\n"
              "def f(bus):\n    return bus._ph, getattr(bus, '_port'), bus.__dict__\n")
    assert reaches_inside(source) == ["line 1: imports _signed", "line 3: ._ph",
                                      "line 3: getattr(..., '_port')"]
