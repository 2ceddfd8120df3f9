"""The core holds numbers only: importing all of it loads no GUI or VTK module."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import wksviewer.core


def test_core_imports_no_gui_modules():
    modules = [f"wksviewer.core.{m.name}" for m in pkgutil.iter_modules(wksviewer.core.__path__)]
    code = ("import importlib, sys\n"
            f"for name in {modules!r}:\n"
            "    importlib.import_module(name)\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
            "{'qtpy', 'PySide6', 'PyQt5', 'PyQt6', 'pyvista', 'pyvistaqt', 'vtk', 'vtkmodules', "
            "'superqt'})\n"
            "print(','.join(bad))\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "", f"core pulled in: {result.stdout.strip()}"
    assert len(modules) >= 8
