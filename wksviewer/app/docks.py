"""The extension point for docks: append a factory to :data:`DOCK_FACTORIES`.

A factory takes the :class:`~wksviewer.app.window.MainWindow` and returns a ``QDockWidget``
(give it an ``objectName``, a title, and say where it goes with
``dock.setProperty("dock_area", "right")`` — ``left``, ``right``, ``bottom`` or ``top``;
right is the default). The window calls every factory once, in order, adds the dock, and
lists it in the View menu, where the user can hide and show it.

A dock reads and steers the session, never the scene directly::

    from wksviewer.app.docks import DOCK_FACTORIES

    def make_teaching_dock(window):
        dock = QDockWidget("Teaching", window)
        dock.setObjectName("teaching")
        session = window.session           # wksviewer.app.state.Session (no Qt)
        session.pick_changed.connect(...)  # Pick or None
        session.descriptors_changed.connect(...)
        session.parameters_changed.connect(...)   # frozenset of changed names
        session.distances_changed.connect(...)
        ...
        return dock

    DOCK_FACTORIES.append(make_teaching_dock)

Useful window members: ``window.session``, ``window.scene`` (read-only use: cameras,
screenshots), ``window.open_file(slot, path)``, ``window.run_job(job, slot=None)`` to run a
:class:`~wksviewer.app.workers.Job` with the status-bar progress and Cancel,
``window.show_error(text)``, ``window.menu(name)`` for a top-level menu by title
("File", "View", "Help", or a new one).

Session events are emitted on the GUI thread. A factory that raises is reported in the
status bar and skipped; the window still opens.

Register before the window is built: the app's own docks live in :mod:`.window`
(``steer``, ``pick``); others add theirs from their modules, imported by :mod:`.main`
(see ``DOCK_MODULES`` there) or by the factory's author.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:  # pragma: no cover
    from qtpy.QtWidgets import QDockWidget

    from .window import MainWindow

__all__ = ["DOCK_FACTORIES", "register_dock"]

#: Factories called by the main window, in order, each returning one QDockWidget.
DOCK_FACTORIES: "list[Callable[[MainWindow], QDockWidget]]" = []


def register_dock(factory: "Callable[[MainWindow], QDockWidget]"):
    """Append ``factory`` to :data:`DOCK_FACTORIES` (once); usable as a decorator."""
    if factory not in DOCK_FACTORIES:
        DOCK_FACTORIES.append(factory)
    return factory
