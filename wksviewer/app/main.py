"""Start the viewer: ``run_app(paths)`` is what ``wksviewer [A [B]]`` calls."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from typing import Optional, Sequence

__all__ = ["run_app", "make_app", "demo_paths"]


def demo_paths() -> Optional[tuple[Path, Path]]:
    """The bundled demo meshes, when :mod:`wksviewer.core.demo` exists (None otherwise)."""
    if importlib.util.find_spec("wksviewer.core.demo") is None:
        return None
    from ..core.demo import demo_files

    return demo_files()


def make_app():
    """The QApplication (made once), with the viewer's names for QSettings."""
    from qtpy.QtWidgets import QApplication

    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("wksviewer")
    app.setOrganizationName("wksviewer")
    return app


def run_app(paths: Sequence[str]) -> int:
    """Open the main window on one or two mesh files (the demo when none), on a folder (a data
    set, in the Data set dock) or on a saved session (a ``.json`` file), run the event loop.

    Returns the exit status. A missing display is reported in one line, not a traceback.
    """
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        print("wksviewer: error: no display (set DISPLAY, or run under xvfb-run)",
              file=sys.stderr)
        return 2
    app = make_app()
    paths = [str(p) for p in paths]
    dataset = len(paths) == 1 and Path(paths[0]).is_dir()  # `wksviewer FOLDER`: a data set
    if not dataset:  # the demo, one or two meshes, or a session (of two meshes)
        # two solver processes (a pair's spectra are computed side by side) import the solver
        # and load its numba kernels (on a fresh install: compile them) now, on the other core,
        # while this one imports the window and builds it: a spectrum not in the cache then
        # starts on a ready solver (see _spectrum_process.start_standbys)
        from ._spectrum_process import start_standbys

        start_standbys(2)
    try:
        return _run_window(app, paths, dataset)
    finally:
        from ._spectrum_process import stop_standbys

        stop_standbys()


def _run_window(app, paths: list, dataset: bool) -> int:
    from .window import MainWindow

    window = MainWindow()
    window.show()
    if dataset:
        window.open_dataset(paths[0])
        return int(app.exec())
    from .session_file import is_session_file

    if len(paths) == 1 and is_session_file(paths[0]):  # `wksviewer session.json`
        from .session_menu import open_session

        open_session(window, paths[0])
        return int(app.exec())
    if not paths:
        try:
            demo = demo_paths()
        except Exception as exc:  # noqa: BLE001 - the demo is a convenience, not a must
            window.show_error(f"the demo meshes could not be made: {exc}")
            demo = None
        if demo is not None:
            paths = [str(p) for p in demo]
    window.open_paths(paths)
    return int(app.exec())
