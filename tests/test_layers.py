"""The layers hold: the core imports no GUI and nothing from the app or the command line, and no
module of the package takes part in an import cycle (read from the source, imports inside
functions included)."""

from __future__ import annotations

import ast
import pkgutil
import subprocess
import sys
from pathlib import Path

import wksviewer
import wksviewer.core

PACKAGE = Path(wksviewer.__file__).resolve().parent
GUI_MODULES = {"qtpy", "PySide6", "PyQt5", "PyQt6", "pyvista", "pyvistaqt", "vtk", "vtkmodules",
               "superqt"}


def _module_names() -> dict[str, Path]:
    names = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def import_graph() -> dict[str, set[str]]:
    """Module → the package's modules it imports anywhere in its source (top level, inside
    functions, under ``if``). ``from p import x`` points at ``p.x`` when that is a module."""
    modules = _module_names()
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - (node.level - 1)]
                    base = ".".join(base + ([node.module] if node.module else []))
                else:
                    base = node.module
                for alias in node.names:
                    child = f"{base}.{alias.name}"
                    targets.add(child if child in modules else base)
        graph[name] = {t for t in targets if t in modules and t != name}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_graph_sees_the_imports_it_must():
    graph = import_graph()
    assert "wksviewer.core.spectrum" in graph["wksviewer.core"]
    assert "wksviewer.core.eigen.fast" in graph["wksviewer.core.eigen"]
    assert "wksviewer.cli._common" in graph["wksviewer.cli.eval"]
    # an import inside a function counts
    assert "wksviewer.core.evaluation" in graph["wksviewer.cli.eval"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles_anywhere_in_the_package():
    assert _cycles(import_graph()) == []


def _is_dock(name: str) -> bool:
    """A dock module: ``wksviewer.app.docks.<name>``, not the package or a ``_helper``."""
    prefix = "wksviewer.app.docks."
    return name.startswith(prefix) and not name[len(prefix):].startswith("_")


def test_no_dock_imports_another_dock():
    graph = import_graph()
    docks = sorted(name for name in graph if _is_dock(name))
    assert {name.rpartition(".")[2] for name in docks} >= {
        "steer", "pick", "match", "perturb", "signature", "fields", "spectrum"}
    for name in docks:
        others = sorted(t for t in graph[name] if _is_dock(t))
        assert not others, f"{name} imports the dock module(s) {others}"


def test_the_core_imports_nothing_from_the_app_or_the_command_line():
    graph = import_graph()
    bad = {name: sorted(t for t in targets if t.startswith(("wksviewer.app", "wksviewer.cli")))
           for name, targets in graph.items() if name.startswith("wksviewer.core")}
    assert {name: targets for name, targets in bad.items() if targets} == {}


def test_the_command_modules_never_import_the_parser_module():
    graph = import_graph()
    for name, targets in graph.items():
        if name.startswith("wksviewer.cli."):
            assert "wksviewer.cli" not in targets, name


#: Modules whose source names no GUI module: the core, the app's model and its figures.
NO_GUI = ("wksviewer.core", "wksviewer.app.session", "wksviewer.app.plots")


def test_core_source_names_no_gui_module():
    for name, path in _module_names().items():
        if not (name in NO_GUI or name.startswith(tuple(p + "." for p in NO_GUI))):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            roots = []
            if isinstance(node, ast.Import):
                roots = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                roots = [node.module.split(".")[0]]
            assert not set(roots) & GUI_MODULES, f"{name} imports {roots}"


def test_core_imports_no_gui_modules():
    """Importing every core module (third-party imports included) loads no GUI or VTK module."""
    modules = [m.name for m in pkgutil.walk_packages(wksviewer.core.__path__, "wksviewer.core.")]
    code = ("import importlib, sys\n"
            f"for name in {modules!r}:\n"
            "    importlib.import_module(name)\n"
            f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {sorted(GUI_MODULES)!r})\n"
            "print(','.join(bad))\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True, cwd=PACKAGE.parent)
    assert result.stdout.strip() == "", f"core pulled in: {result.stdout.strip()}"
    assert len(modules) >= 20
