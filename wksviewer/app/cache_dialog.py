"""Tools → Spectrum cache…: where the cache is, how much it holds, clear it, set its cap.

The cap is a setting (QSettings ``cache/limit``, text such as ``2G`` or ``none``). The app puts
it into ``$WKSVIEWER_CACHE_LIMIT`` of its own process when it starts and whenever it changes,
so the spectrum processes it spawns apply it after each spectrum they write
(:func:`wksviewer.core.cache.prune`); setting it here also prunes at once.
"""

from __future__ import annotations

import os
from typing import Optional

from qtpy.QtCore import Qt
from qtpy.QtWidgets import (QCheckBox, QDialog, QDialogButtonBox, QFormLayout, QHBoxLayout,
                            QLabel, QLineEdit, QMessageBox, QPushButton, QVBoxLayout)

from ..core.cache import (DEFAULT_LIMIT, LIMIT_ENV, cache_dir, cache_usage, clear_cache,
                          format_size, over_cap, parse_size, prune, size_limit)

__all__ = ["CacheDialog", "install_cache_menu", "apply_cache_setting", "set_cache_limit",
           "SETTING"]

#: Where the cap is kept in the app's settings.
SETTING = "cache/limit"


def apply_cache_setting(settings) -> Optional[int]:
    """Put the saved cap (if any) into ``$WKSVIEWER_CACHE_LIMIT``; returns the cap in force."""
    text = settings.value(SETTING, None)
    if text is not None:
        try:
            parse_size(text)
        except ValueError:
            settings.remove(SETTING)  # a hand-edited settings file: back to the default
        else:
            os.environ[LIMIT_ENV] = str(text)
    return size_limit()


def set_cache_limit(settings, limit: Optional[int]) -> list:
    """Save and apply the cap ``limit`` (bytes, None for no cap); removes the least recently
    used spectra over it now. Returns the paths removed."""
    text = "none" if limit is None else str(int(limit))
    settings.setValue(SETTING, text)
    os.environ[LIMIT_ENV] = text
    return prune(cache_dir(), limit)


class CacheDialog(QDialog):
    """Shows the cache's place and size, clears it, sets its cap (kept in ``settings``)."""

    def __init__(self, parent, settings, on_change=None):
        super().__init__(parent)
        #: Called (no arguments) after spectra were removed, so views of the cache look again.
        self.on_change = on_change
        self.setWindowTitle("Spectrum cache")
        self.setObjectName("cache-dialog")
        self.settings = settings
        self.place = QLabel()
        self.place.setTextInteractionFlags(Qt.TextSelectableByMouse)
        self.place.setWordWrap(True)
        self.size = QLabel()
        self.size.setWordWrap(True)
        self.limit_edit = QLineEdit()
        self.limit_edit.setPlaceholderText("e.g. 2G, 500M")
        self.limit_edit.setToolTip("The most the cache may hold; the least recently used "
                                   "spectra go first (K, M, G = powers of 1024)")
        self.unlimited = QCheckBox("no cap")
        self.unlimited.toggled.connect(lambda on: self.limit_edit.setEnabled(not on))
        self.apply_button = QPushButton("Set cap")
        self.apply_button.clicked.connect(self.apply_limit)
        self.clear_button = QPushButton("Clear the cache")
        self.clear_button.clicked.connect(self.clear)
        self.note = QLabel()
        self.note.setWordWrap(True)
        cap_row = QHBoxLayout()
        cap_row.addWidget(self.limit_edit, 1)
        cap_row.addWidget(self.unlimited)
        cap_row.addWidget(self.apply_button)
        form = QFormLayout()
        form.addRow("Folder:", self.place)
        form.addRow("Holds:", self.size)
        form.addRow("Cap:", cap_row)
        buttons = QDialogButtonBox(QDialogButtonBox.Close)
        buttons.rejected.connect(self.reject)
        buttons.addButton(self.clear_button, QDialogButtonBox.ActionRole)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(self.note)
        layout.addWidget(buttons)
        self.setMinimumWidth(520)
        self.refresh()
        limit = size_limit()
        self.unlimited.setChecked(limit is None)
        self.limit_edit.setText(format_size(limit if limit is not None else DEFAULT_LIMIT)
                                .replace(" ", "").replace("B", ""))

    def refresh(self) -> None:
        usage = cache_usage()
        self.usage = usage
        self.place.setText(str(usage.folder))
        text = (f"{usage.n_files} spectr{'um' if usage.n_files == 1 else 'a'}, "
                f"{format_size(usage.n_bytes)}")
        if usage.foreign:
            text += (f" (and {len(usage.foreign)} other file{'s' if len(usage.foreign) != 1 else ''}"
                     " the cache did not make, which it never removes)")
        self.size.setText(text)
        self.clear_button.setEnabled(usage.n_files > 0)

    def clear(self) -> None:
        removed = clear_cache(self.usage.folder)
        self._removed(removed)
        self.refresh()
        self.note.setText(f"Removed {len(removed)} spectr{'um' if len(removed) == 1 else 'a'}; "
                          "spectra are computed again when next needed.")

    def apply_limit(self) -> bool:
        """Save the cap typed (or none) and prune to it; a bad value is said, nothing changes."""
        if self.unlimited.isChecked():
            limit = None
        else:
            try:
                limit = parse_size(self.limit_edit.text())
            except ValueError as exc:
                self.note.setText(str(exc))
                return False
        doomed = over_cap(cache_dir(), limit)
        if doomed:
            held = cache_usage().n_files
            size = format_size(sum(row[1] for row in doomed))
            question = (f"A cap of {format_size(limit)} removes {len(doomed)} of the {held} "
                        f"cached spectra ({size}) now, the least recently used first; they are "
                        "computed again when next needed.")
            if not self.confirm(question):
                self.note.setText("The cap was not changed; nothing was removed.")
                return False
        removed = set_cache_limit(self.settings, limit)
        self._removed(removed)
        self.refresh()
        cap = "no cap" if limit is None else f"cap {format_size(limit)}"
        self.note.setText(f"{cap[0].upper()}{cap[1:]}, kept between runs"
                          + (f"; removed {len(removed)} least recently used" if removed else "")
                          + ".")
        return True


    def confirm(self, question: str) -> bool:
        """Ask before spectra are removed (a cap below what the cache holds)."""
        answer = QMessageBox.question(self, "Spectrum cache", question + "\n\nSet the cap?",
                                      QMessageBox.Yes | QMessageBox.No, QMessageBox.No)
        return answer == QMessageBox.Yes

    def _removed(self, paths) -> None:
        if paths and self.on_change is not None:
            self.on_change()


def install_cache_menu(window):
    """Apply the saved cap and add Tools → Spectrum cache… to ``window``; returns the action."""
    apply_cache_setting(window.settings)
    action = window.menu("&Tools").addAction("Spectrum &cache…")
    action.setObjectName("spectrum-cache")
    action.setStatusTip("Where spectra are cached, how much space they take; clear or cap it")

    def show():
        dialog = CacheDialog(window, window.settings, window.session.cache_changed.emit)
        window.cache_dialog = dialog
        dialog.open()

    action.triggered.connect(show)
    return action
