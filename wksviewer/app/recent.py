"""File → Open Recent: the files opened last, kept in the user's settings."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from qtpy.QtCore import QSettings
from qtpy.QtWidgets import QMenu

__all__ = ["RecentFiles", "RECENT_LIMIT"]

RECENT_LIMIT = 8
SLOT_NAMES = ("A", "B")


class RecentFiles:
    """The list under ``settings`` key ``"recent"``, newest first, at most ``limit`` long."""

    def __init__(self, settings: QSettings, limit: int = RECENT_LIMIT):
        self.settings = settings
        self.limit = limit

    def paths(self) -> list[str]:
        value = self.settings.value("recent", [])
        if isinstance(value, str):
            value = [value]
        return [str(v) for v in (value or [])]

    def add(self, path: str) -> None:
        path = str(Path(path).resolve())
        recent = [p for p in self.paths() if p != path]
        self.settings.setValue("recent", [path] + recent[: self.limit - 1])
        self.settings.sync()

    def clear(self) -> None:
        self.settings.setValue("recent", [])

    def fill(self, menu: QMenu, open_file: Callable[[int, str], object]) -> None:
        """Put the list into ``menu``: each file opens as A or as B through ``open_file``."""
        menu.clear()
        recent = self.paths()
        if not recent:
            action = menu.addAction("(no recent files)")
            action.setEnabled(False)
            return
        for path in recent:
            gone = not Path(path).is_file()  # moved or deleted since: shown, not offered
            sub = menu.addMenu(f"{Path(path).name}   —   {Path(path).parent}"
                               + ("   (not found)" if gone else ""))
            sub.setEnabled(not gone)
            for slot in (0, 1):
                sub.addAction(f"Open as {SLOT_NAMES[slot]}",
                              lambda slot=slot, path=path: open_file(slot, path))
        menu.addSeparator()
        menu.addAction("Clear list", self.clear)
