"""The dependency rule, in one line, held by parsing every import of the package:

    core ← world ← physics ← sim ← controllers, planning ← render ← envs ← labs ← grading ← apps

A module imports only from its own layer or the layers to its left, and never in a circle; the
import may sit inside a function (to load numpy, pymunk, OMPL or matplotlib late), but not to
get round the rule. The only upward imports are the ones listed in ``UPWARD``, each lazy.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "sandbox"

LAYERS = ["core", "world", "physics", "sim", "controllers", "render", "envs", "labs", "grading", "apps"]

# module (or package prefix) → layer; the longest matching prefix wins
LAYER_OF = {
    "sandbox.errors": "core", "sandbox.contracts": "core", "sandbox.fields": "core", "sandbox.folders": "core",
    "sandbox.geometry": "core", "sandbox.kinematics": "core", "sandbox.robots": "core", "sandbox.progress": "core",
    "sandbox.gridsearch": "core",
    "sandbox.worldmodel": "world", "sandbox.rosmap": "world", "sandbox.world": "world", "sandbox.occupancy": "world",
    "sandbox.physics": "physics",
    "sandbox.trajectory": "sim", "sandbox.sim": "sim", "sandbox.runner": "sim",
    "sandbox.controllers": "controllers", "sandbox.planning": "controllers", "sandbox.planning_reference": "controllers",
    "sandbox.pipeline": "controllers",
    "sandbox.render": "render",
    "sandbox.envs": "envs",
    "sandbox.grading.protocol": "labs",  # the submission contract the labs and the grader share
    "sandbox.labs": "labs",
    "sandbox.grading": "grading",
    "sandbox": "apps", "sandbox.__main__": "apps", "sandbox.cli": "apps", "sandbox.cli_lab": "apps", "sandbox.cli_args": "apps",
    "sandbox.grading.cli": "apps", "sandbox.render.notebook": "apps",
}

# (importer, imported): the upward imports allowed, each inside a function, and why
UPWARD = {
    ("sandbox.labs", "sandbox.grading.checks"): "sandbox.labs.check_lab, a PEP 562 re-export for notebooks",
    ("sandbox.trajectory", "sandbox.render.summary"): "Trajectory._repr_png_: Jupyter shows a run as its figure",
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


def layer(module: str) -> str | None:
    """The layer of a module: its own entry or its package's (a new module must be given one)."""
    found = [p for p in LAYER_OF if module == p or (p != "sandbox" and module.startswith(p + "."))]
    return LAYER_OF[max(found, key=len)] if found else None


def imports(module: str) -> list[tuple[str, bool]]:
    """(imported module of the package, whether at module level), TYPE_CHECKING blocks left out."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    checking = {id(node) for top in tree.body if isinstance(top, ast.If) and "TYPE_CHECKING" in ast.unparse(top.test)
                for node in ast.walk(top)}
    top_level = {id(node) for node in tree.body}
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    found = []
    for node in ast.walk(tree):
        if id(node) in checking:
            continue
        if isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else [])) if node.level else node.module
            for alias in node.names:
                full = f"{target}.{alias.name}"
                found.append((full if full in MODULES else target, id(node) in top_level))
        elif isinstance(node, ast.Import):
            found += [(alias.name, id(node) in top_level) for alias in node.names]
    return [(name, top) for name, top in found if name == "sandbox" or name.startswith("sandbox.")]


def test_every_module_has_a_layer():
    for module in MODULES:
        assert layer(module) in LAYERS, module


def test_no_module_imports_from_a_higher_layer():
    upward = []
    for module in MODULES:
        for target, at_top in imports(module):
            if target == "sandbox":
                continue  # the package itself (its names are lazy; see sandbox/__init__.py)
            if LAYERS.index(layer(target)) > LAYERS.index(layer(module)):
                allowed = (module, target) in UPWARD and not at_top
                if not allowed:
                    upward.append(f"{module} ({layer(module)}) imports {target} ({layer(target)})")
    assert not upward, "\n".join(upward)


def test_no_import_circles():
    graph = {module: {t for t, _ in imports(module) if t in MODULES and t != module and (module, t) not in UPWARD}
             for module in MODULES}
    # a package's __init__ re-exporting its own modules is not a circle: drop edges into a parent package
    graph = {m: {t for t in targets if not m.startswith(t + ".")} for m, targets in graph.items()}
    state: dict[str, int] = {}
    circles = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                circles.append(" → ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert not circles, "\n".join(circles)


def test_the_rule_test_sees_a_violation():
    """The parser finds a module-level and a function-level import (so the tests above can fail)."""
    found = dict(imports("sandbox.labs"))
    assert found["sandbox.grading.checks"] is False and found["sandbox.labs.spec"] is True
