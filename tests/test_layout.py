"""The layout shows the pipeline: each stage imports only the stages before it (README, Layout).

timings -> engine -> calib -> (shaping, through the calibration) -> bus -> servos, with the data
types between stages (segments, trajectory, the trace file, ...) importable by all. Read from the
source with `ast`, every import counted, also those inside functions (a lazy import is still a
dependency), so a driver that starts importing the simulator, or a stage that reaches into the
command layer, fails here.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("animatronic", "calib", "firmware_sim")
WATCHED = PACKAGES + ("serial", "dynamixel_sdk", "osqp", "selenium")

#: Shared by every stage: errors, files, and the plain data types passed between stages. The FAP
#: units are one of those: parameter and robot files may carry a face's, and validate it on load.
#: So are the servo families' records: calib, shaping, the drivers and the simulator all read
#: them (they name their drivers and firmware by import path, so importing them imports no stage).
COMMON = {"animatronic.errors", "animatronic.fileio", "animatronic.inputs", "animatronic.paths",
          "animatronic.languages",
          "animatronic.segments", "animatronic.trajectory", "animatronic.tracefile",
          "animatronic.signals", "animatronic.fap.fapu", "animatronic.families"}

#: stage -> the stages it may import besides COMMON and itself, in the order the data flows.
ALLOWED = {
    "animatronic.timings": set(),
    "animatronic.tts": {"animatronic.timings"},
    "animatronic.align": {"animatronic.timings", "animatronic.tts"},
    "animatronic.engine": {"animatronic.timings"},
    "animatronic.fap": {"animatronic.timings", "animatronic.engine"},
    "animatronic.importers": {"animatronic.timings"},
    "animatronic.fit": {"animatronic.timings", "animatronic.engine", "animatronic.importers"},
    "calib": set(),
    "animatronic.shaping": {"animatronic.engine", "calib", "osqp"},
    "animatronic.pipeline": {"animatronic.timings", "animatronic.engine", "animatronic.shaping", "calib",
                             "animatronic.resolver"},
    "animatronic.resolver": {"animatronic.timings", "animatronic.tts", "animatronic.align",
                             "animatronic.engine", "animatronic.fap", "calib"},
    "animatronic.bus": {"serial", "dynamixel_sdk", "scservo_sdk"},
    "firmware_sim": set(),
    "animatronic.simbus": {"animatronic.bus", "firmware_sim"},
    "animatronic.stream": {"animatronic.tts", "animatronic.engine", "animatronic.shaping", "calib",
                           "animatronic.pipeline", "animatronic.bus"},
    "animatronic.preview": {"animatronic.engine", "animatronic.shaping", "calib", "animatronic.pipeline",
                            "selenium"},
    "animatronic.calibrate": {"calib", "animatronic.bus", "animatronic.simbus", "serial"},
    # the head's alignment worker (child side): what the head asks the resolver in another process
    "animatronic.alignworker": {"animatronic.engine", "animatronic.resolver"},
    "animatronic.head": {"animatronic.timings", "animatronic.tts", "animatronic.engine", "animatronic.shaping",
                         "calib", "animatronic.pipeline", "animatronic.resolver", "animatronic.alignworker",
                         "animatronic.bus",
                         "animatronic.simbus", "animatronic.stream"},
    "animatronic.serve": {"animatronic.head"},
}


def stage_of(module: str) -> str:
    if module in COMMON:
        return module
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "animatronic" and len(parts) > 1 else parts[0]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported(source: str, module: str, is_package: bool = False) -> set[str]:
    """Every module `source` (the text of `module`) imports, relative imports resolved, those
    inside functions included; `from X import name` also yields X.name (it may be a module)."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[:len(package) - node.level + 1] + ([node.module] if node.module else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    return {m for m in found if m.split(".")[0] in WATCHED}


def stage_graph() -> dict[str, dict[str, set[str]]]:
    """stage -> imported stage -> the files that import it."""
    graph: dict[str, dict[str, set[str]]] = defaultdict(lambda: defaultdict(set))
    known = {module_name(p) for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            source = stage_of(module_name(path))
            for module in imported(path.read_text(encoding="utf-8"), module_name(path),
                                   path.name == "__init__.py"):
                if module.split(".")[0] in PACKAGES and module not in known:
                    continue           # `from animatronic.x import name`: the name is not a module
                target = stage_of(module)
                if target != source:
                    graph[source][target].add(str(path.relative_to(ROOT)))
    return graph


GRAPH = stage_graph()


@pytest.mark.parametrize("stage", sorted(ALLOWED))
def test_a_stage_imports_only_the_stages_before_it(stage):
    wrong = {t: sorted(files) for t, files in GRAPH.get(stage, {}).items()
             if t not in COMMON and t not in ALLOWED[stage]}
    assert not wrong, f"{stage} imports stages after it: {wrong}"


def test_the_shared_types_import_no_stage():
    for module in sorted(COMMON):
        wrong = {t: sorted(f) for t, f in GRAPH.get(module, {}).items() if t not in COMMON}
        assert not wrong, f"{module} (shared by every stage) imports {wrong}"


def test_only_the_command_line_imports_the_commands():
    users = {s for s, targets in GRAPH.items() if "animatronic.commands" in targets}
    assert users <= {"animatronic.cli"}, users


def test_every_stage_is_placed():
    """A new folder must be given its place in the order (else it would escape these checks)."""
    top = {"animatronic", "animatronic.cli", "animatronic.__main__", "animatronic.commands",
           "animatronic.options", "animatronic.simrun"}
    assert set(GRAPH) - set(ALLOWED) - COMMON - top == set()
    assert set(ALLOWED) <= set(GRAPH), "every stage imports at least the errors: the reader found too little"


def test_the_checks_see_a_violation():
    """What a violation looks like to the reader: a relative import, and imports inside a function."""
    source = "def f():\n    from ..stream import session\n    import firmware_sim.simulator\n"
    assert imported(source, "animatronic.bus.probe") == {
        "animatronic.stream", "animatronic.stream.session", "firmware_sim.simulator"}
    assert stage_of("animatronic.stream.session") == "animatronic.stream"
    assert stage_of("animatronic.fap.fapu") == "animatronic.fap.fapu"     # shared, not the FAP stage


def private_imports(source: str) -> list[str]:
    """`from PACKAGE.x import _name`: a private name taken from another module."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in PACKAGES:
            found += [f"{node.module}.{a.name}" for a in node.names
                      if a.name.startswith("_") and not a.name.startswith("__")]
    return found


def test_no_private_name_is_imported_across_modules():
    wrong = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            names = private_imports(path.read_text(encoding="utf-8"))
            if names:
                wrong[str(path.relative_to(ROOT))] = names
    assert not wrong, wrong
    assert private_imports("from animatronic.engine.plot import _labels\n") == ["animatronic.engine.plot._labels"]


def test_an_utterance_knows_nothing_of_the_head():
    """head.py uses the utterance handle; the handle must not import head.py back (a circle)."""
    source = (ROOT / "animatronic" / "head" / "utterance.py").read_text(encoding="utf-8")
    assert not any(m.startswith("animatronic.head.head") for m in imported(source, "animatronic.head.utterance"))


def test_the_commands_folder_holds_only_commands():
    from animatronic.cli import COMMANDS
    modules = {spec[0].rsplit(".", 1)[1] for spec in COMMANDS.values()}
    present = {p.stem for p in (ROOT / "animatronic" / "commands").glob("*.py")} - {"__init__"}
    assert present == modules, f"helpers in commands/: {sorted(present - modules)}"
