"""The Pick dock: what the pick is, its best match, its true correspondent and rank, the
descriptor's grid and both spectra, in words; a row to pick a vertex by its index ("go to
vertex" on A or B) and to copy the dock's text."""

from __future__ import annotations

import html
import re

from typing import Optional

from qtpy.QtCore import Qt
from qtpy.QtWidgets import (QApplication, QComboBox, QHBoxLayout, QLabel, QLineEdit,
                            QPushButton, QScrollArea, QVBoxLayout, QWidget)

from ..session import SLOT_NAMES
from ._base import Dock

__all__ = ["PickDock", "VertexEdit", "pick_text", "plain_text"]


def pick_text(session) -> str:
    """The dock's text (rich text, lines joined by ``<br>``) for ``session`` as it is now."""
    s = session
    info = s.summary()
    lines = []
    if info["pick"] is None:
        ready = [SLOT_NAMES[i] for i, slot in enumerate(s.slots) if slot.ready]
        if ready:
            lines.append("Click a vertex (a left click without dragging).")
        else:
            lines.append("Open a mesh; once its spectrum is there, click a vertex.")
    else:
        pick = info["pick"]
        x, y, z = info["position"]
        lines.append(f"<b>Picked</b>: {SLOT_NAMES[pick.slot]}, vertex {pick.vertex}")
        lines.append(f"at ({x:.4g}, {y:.4g}, {z:.4g})")
        if info["best"] is not None:
            other = SLOT_NAMES[1 - pick.slot]
            lines.append(f"<b>Best match</b>: {other}, vertex {info['best']} "
                         f"(distance {info['best_distance']:.4g})")
            k = s.matches.indices.size
            lines.append(f"{k} match line{'s' if k != 1 else ''}, {s.parameters.colormap}'s "
                         f"low end = best ({s.matches.distances[0]:.3g}) … high end = "
                         f"{_ordinal(k)} ({s.matches.distances[-1]:.3g}); white = best match")
        if info["true"] is not None:
            how = ("file" if s.correspondence_path else "ground truth"
                   if s.correspondence is not None else "vertex order")
            text = f"<b>True correspondent</b> ({how}): vertex {info['true']}"
            if info["true_rank"] is not None:
                n = s.distances[s.matches.target].shape[0]
                text += (f", rank {info['true_rank'] + 1:,} of {n:,} "
                         f"(distance {info['true_distance']:.4g})")
            lines.append(text)
        lines.append("<span style='color:gray'>markers: magenta = pick, white = best "
                     "match, green = true correspondent</span>")
    d = s.descriptors
    if d is not None:
        start, stop = s.band_columns
        lines.append("")
        text = (f"{s.kind_name}: {d.axis.shape[0]} samples, band {d.axis[start]:.2f} … "
                f"{d.axis[stop - 1]:.2f} ({stop - start} used)")
        if d.sigma is not None:
            text += f", σ = {s.parameters.variance:g} δ = {d.sigma:.3g}"
        lines.append(text)
    for i, slot in enumerate(s.slots):
        if slot.spectrum is not None:
            sp = slot.spectrum
            comps = f", {sp.n_components} components" if sp.n_components > 1 else ""
            lines.append(f"{SLOT_NAMES[i]}: {sp.k} eigenpairs, λ₁ = {sp.evals[0]:.4g}, "
                         f"λ_N = {sp.evals[-1]:.4g}{comps}")
    return "<br>".join(lines)


def _ordinal(n: int) -> str:
    tail = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{tail}"


def plain_text(rich: str) -> str:
    """``rich`` (what :func:`pick_text` gives) as plain text, one line per ``<br>``."""
    lines = re.split(r"<br\s*/?>", rich)
    return "\n".join(html.unescape(re.sub(r"<[^>]+>", "", line)) for line in lines).strip() + "\n"


class VertexEdit(QLineEdit):
    """A vertex index as typed: any text stays as it is (a spin box would turn 99999999 into
    999 and -5 into 5 as it refuses the keys, and pick another vertex than the one typed), so
    that Go can say what is wrong with it. Up and Down step by one within 0 … maximum."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self._maximum = 0
        self.setText("0")

    def maximum(self) -> int:
        return self._maximum

    def setMaximum(self, maximum: int) -> None:  # noqa: N802 - Qt's spelling
        self._maximum = max(int(maximum), 0)

    def value(self) -> Optional[int]:
        """The index typed (spaces, commas and underscores between digits allowed), or None
        for text that is no whole number."""
        text = re.sub(r"(?<=\d)[,_ ](?=\d)", "", self.text().strip())
        return int(text) if re.fullmatch(r"[+-]?\d+", text) else None

    def setValue(self, value: int) -> None:  # noqa: N802
        self.setText(str(int(value)))

    def keyPressEvent(self, event):  # noqa: N802
        step = {Qt.Key_Up: 1, Qt.Key_Down: -1}.get(event.key())
        if step is None:
            super().keyPressEvent(event)
            return
        value = self.value()
        self.setValue(min(max((0 if value is None else value) + step, 0), self._maximum))


class PickDock(Dock):
    name = "pick"
    title = "Pick"
    area = "right"
    front = True  # in front of the tabs of the pair's tools below Steer

    def __init__(self, host):
        super().__init__(host)
        body = QWidget(self)
        layout = QVBoxLayout(body)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(2)
        # go to vertex: a slot, an index, Go; and Copy (the text below as plain text)
        row = QHBoxLayout()
        row.setContentsMargins(6, 4, 6, 0)
        row.addWidget(QLabel("Vertex", body))
        self.slot_box = QComboBox(body)
        self.slot_box.addItems(list(SLOT_NAMES))
        self.slot_box.setToolTip("The mesh whose vertex to pick")
        row.addWidget(self.slot_box)
        self.vertex_box = VertexEdit(body)
        self.vertex_box.setToolTip("The vertex's index (0-based, as in the files and the "
                                   "text below); Enter picks it, Up/Down step by one")
        row.addWidget(self.vertex_box, 1)
        self.go_button = QPushButton("Go", body)
        self.go_button.setToolTip("Pick this vertex, as a click on it would")
        row.addWidget(self.go_button)
        self.copy_button = QPushButton("Copy", body)
        self.copy_button.setToolTip("Copy the pick's information as text")
        row.addWidget(self.copy_button)
        layout.addLayout(row)
        self.go_button.clicked.connect(self.go_to_vertex)
        self.vertex_box.returnPressed.connect(self.go_to_vertex)
        self.copy_button.clicked.connect(self.copy_text)
        self.slot_box.currentIndexChanged.connect(lambda _: self._update_range())

        self.info_label = QLabel(self)
        self.info_label.setTextFormat(Qt.RichText)
        self.info_label.setTextInteractionFlags(Qt.TextSelectableByMouse)
        self.info_label.setAlignment(Qt.AlignTop | Qt.AlignLeft)
        self.info_label.setWordWrap(True)
        self.info_label.setMargin(6)
        # the text grows and shrinks with every pick: it scrolls inside the dock instead of
        # resizing it (which pushed and clipped the docks beside it)
        self.scroll = QScrollArea(self)
        self.scroll.setWidgetResizable(True)
        self.scroll.setFrameShape(QScrollArea.NoFrame)
        self.scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarAlwaysOff)
        self.scroll.setWidget(self.info_label)
        layout.addWidget(self.scroll, 1)
        self.setWidget(body)
        self._connect("distances_changed", "correspondence_changed")
        self._connect("mesh_changed", "slots_swapped", slot=lambda *_: self._update_range())
        self._connect("pick_changed", slot=lambda *_: self._follow_pick())
        self._update_range()
        self.refresh()

    def refresh(self) -> None:
        self.info_label.setText(pick_text(self.session))

    def _update_range(self) -> None:
        """The index box spans the chosen mesh's vertices (and is off without a mesh)."""
        mesh = self.session.slots[self.slot_box.currentIndex()].mesh
        n = 0 if mesh is None else mesh.n_vertices
        self.vertex_box.setMaximum(n - 1)
        for widget in (self.vertex_box, self.go_button):
            widget.setEnabled(n > 0)

    def _follow_pick(self) -> None:
        """A pick made anywhere shows in the row (so Go after an edit starts from it)."""
        pick = self.session.pick
        if pick is not None:
            self.slot_box.blockSignals(True)
            self.slot_box.setCurrentIndex(pick.slot)
            self.slot_box.blockSignals(False)
            self._update_range()
            self.vertex_box.blockSignals(True)
            self.vertex_box.setValue(pick.vertex)
            self.vertex_box.blockSignals(False)

    def go_to_vertex(self) -> bool:
        """Pick the vertex the row names; the reason when it cannot be picked goes to the
        status bar (as for a click). True if it was picked."""
        slot, vertex = self.slot_box.currentIndex(), self.vertex_box.value()
        name, mesh = SLOT_NAMES[slot], self.session.slots[slot].mesh
        reason = None
        if mesh is not None and (vertex is None or not 0 <= vertex < mesh.n_vertices):
            n = mesh.n_vertices
            typed = self.vertex_box.text().strip()
            reason = (f"{name} has {n:,} vertices, numbered 0 … {n - 1:,}: "
                      + ("no vertex index is a negative number" if vertex is not None
                         and vertex < 0 else f"there is no vertex {vertex:,}"
                         if vertex is not None else f"{typed!r} is not a vertex index"))
            self.host.show_message(f"cannot pick {name} vertex {typed}: {reason}", 8000)
            return False
        reason = self.session.not_ready_reason(slot)
        if reason is not None:
            self.host.show_message(f"cannot pick {SLOT_NAMES[slot]} vertex {vertex}: {reason}",
                                   8000)
            return False
        self.session.set_pick(slot, vertex)
        return True

    def copy_text(self) -> str:
        """Put the dock's text on the clipboard as plain text (and return it)."""
        text = plain_text(pick_text(self.session))
        QApplication.clipboard().setText(text)
        self.host.show_message("The pick's information is on the clipboard")
        return text
