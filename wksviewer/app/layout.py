"""Where the docks sit: the default layout, the View menu's "Restore default layout", and the
layout (and window geometry) kept between runs.

The default is what fits a 1400 × 900 window with nothing cut: the right column runs the
window's full height, Steer on top and the pair's tools below it as tabs (Pick in front); the
bottom row under the viewports is one group of tabs (the Signature in front). Each dock says
where it goes with its class attributes (``area``, ``tabify``, ``front``: see
:class:`~.docks.Dock`); tabs group a dock with the one before it in its area.
"""

from __future__ import annotations

from typing import Optional

from qtpy.QtCore import QByteArray, QSettings, Qt, QTimer
from qtpy.QtWidgets import QDockWidget, QMainWindow

__all__ = ["DockLayout", "AREAS", "DEFAULT_SIZE", "BOTTOM_DOCK_HEIGHT", "RIGHT_DOCK_WIDTH",
           "LAYOUT_VERSION"]

#: Where a dock's ``area`` puts it.
AREAS = {"left": Qt.LeftDockWidgetArea, "right": Qt.RightDockWidgetArea,
         "bottom": Qt.BottomDockWidgetArea, "top": Qt.TopDockWidgetArea}
#: The window's size on a first run (smaller where the screen is).
DEFAULT_SIZE = (1400, 900)
#: The height the bottom row of docks gets, and the right column's width.
BOTTOM_DOCK_HEIGHT = 300
RIGHT_DOCK_WIDTH = 330
#: Bumped when the default layout changes, so that an old saved one is not restored over it.
LAYOUT_VERSION = 2
_STATE_KEY, _GEOMETRY_KEY = "layout/state", "layout/geometry"


class DockLayout:
    """The docks of ``window``: arranges them, restores and saves their layout.

    Parameters
    ----------
    window : QMainWindow
    settings : QSettings
        Where the layout is kept between runs.
    """

    def __init__(self, window: QMainWindow, settings: QSettings):
        self.window = window
        self.settings = settings
        self.docks: list[QDockWidget] = []
        self.default_state: Optional[QByteArray] = None
        self.arranged = False
        # the right column runs the full height; the bottom row stays under the viewports
        window.setCorner(Qt.BottomRightCorner, Qt.RightDockWidgetArea)
        window.setCorner(Qt.TopRightCorner, Qt.RightDockWidgetArea)
        window.setCorner(Qt.BottomLeftCorner, Qt.LeftDockWidgetArea)
        window.setCorner(Qt.TopLeftCorner, Qt.LeftDockWidgetArea)

    def add(self, dock: QDockWidget) -> None:
        """Put ``dock`` into the area its class names (tabs come once the window is shown)."""
        self.window.addDockWidget(AREAS.get(getattr(dock, "area", "right"),
                                            Qt.RightDockWidgetArea), dock)
        self.docks.append(dock)

    def start(self) -> None:
        """The docks' tabs now, before the window is first shown (a dock behind a tab is
        then never drawn or laid out at a size it does not keep: at start that cost about a
        second of figure layouts); once the window is laid out, the column's and row's sizes
        (the default arrangement, kept for Restore), then the layout of the last run, if
        there is one for these docks."""
        self._tabify()
        QTimer.singleShot(0, self._start)

    def _start(self) -> None:
        self._sizes()
        self.default_state = self.window.saveState(LAYOUT_VERSION)
        self.restore()
        self.arranged = True

    def arrange(self) -> None:
        """The default layout: every dock shown and docked, each that asks for it tabbed with
        the dock before it in its area (the one that says ``front`` in front), and the
        column's and row's sizes."""
        self._tabify()
        self._sizes()

    def _heads(self) -> list[QDockWidget]:
        """The first dock of each group of tabs (or a dock on its own), in order."""
        seen: set[str] = set()
        heads = []
        for dock in self.docks:
            area = getattr(dock, "area", "right")
            if not (getattr(dock, "tabify", False) and area in seen):
                heads.append(dock)
            seen.add(area)
        return heads

    def _tabify(self) -> None:
        window = self.window
        before: dict[str, QDockWidget] = {}
        fronts: list[QDockWidget] = []
        for dock in self.docks:
            dock.setFloating(False)
            dock.show()
            area = getattr(dock, "area", "right")
            if getattr(dock, "tabify", False) and area in before:
                window.tabifyDockWidget(before[area], dock)
            else:
                before[area] = dock
            if getattr(dock, "front", False):
                fronts.append(dock)
        for dock in fronts:
            dock.raise_()

    def _sizes(self) -> None:
        window = self.window
        heads = self._heads()
        bottom = [d for d in heads if getattr(d, "area", "") == "bottom"]
        if bottom:
            window.resizeDocks(bottom, [BOTTOM_DOCK_HEIGHT] * len(bottom), Qt.Vertical)
        right = [d for d in heads if getattr(d, "area", "") == "right"]
        if right:
            window.resizeDocks(right, [RIGHT_DOCK_WIDTH] * len(right), Qt.Horizontal)
        if len(right) > 1:
            # the docks above the last keep the height they need; the last (the tabs of the
            # pair's tools) takes the rest of the column
            above = [d.sizeHint().height() for d in right[:-1]]
            rest = max(window.height() - sum(above), right[-1].minimumSizeHint().height())
            window.resizeDocks(right, above + [rest], Qt.Vertical)

    def reset(self) -> None:
        """View → Restore default layout."""
        if self.default_state is None:
            self.arrange()
            return
        for dock in self.docks:
            dock.setFloating(False)
        self.window.restoreState(self.default_state, LAYOUT_VERSION)
        for dock in self.docks:
            if getattr(dock, "front", False) and not dock.isHidden():
                dock.raise_()

    def restore(self) -> bool:
        """The layout and window geometry saved by the last run (True if there was one)."""
        geometry = self.settings.value(_GEOMETRY_KEY)
        if isinstance(geometry, QByteArray) and not geometry.isEmpty():
            self.window.restoreGeometry(geometry)
        state = self.settings.value(_STATE_KEY)
        if isinstance(state, QByteArray) and not state.isEmpty():
            return bool(self.window.restoreState(state, LAYOUT_VERSION))
        return False

    def save(self) -> None:
        """Keep the layout and geometry for the next run (when the window closes)."""
        if not self.arranged:
            return  # closed before it was laid out: nothing worth keeping
        self.settings.setValue(_STATE_KEY, self.window.saveState(LAYOUT_VERSION))
        self.settings.setValue(_GEOMETRY_KEY, self.window.saveGeometry())
        self.settings.sync()

    def forget(self) -> None:
        """Drop the saved layout (the next run starts with the default)."""
        self.settings.remove(_STATE_KEY)
        self.settings.remove(_GEOMETRY_KEY)
