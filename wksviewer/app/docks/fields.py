"""The Fields dock (paper Fig. 2 and the eigenfunctions): both meshes colored by WKS(·, e) for
one energy e on a slider (or HKS(·, t)), or by φ_k for k on a slider, with the note that φ_k's
sign and, for repeated eigenvalues, its basis are arbitrary. The energy shown is the session's
``field_column``, which the Signature dock marks."""

from __future__ import annotations

import numpy as np
from qtpy.QtCore import Qt
from qtpy.QtWidgets import (QComboBox, QHBoxLayout, QLabel, QScrollArea, QSizePolicy,
                            QVBoxLayout, QWidget)
from superqt import QLabeledSlider

from ...core.descriptors import DESCRIPTOR_NAMES
from ...core.spectrum import eigenvalue_cluster
from ..scene.field_view import FieldView
from ..session import SLOT_NAMES
from ._base import Dock, Latest

__all__ = ["FieldsDock", "energy_mode_text"]


def energy_mode_text(kind: str) -> str:
    """The mode box's first entry for descriptor ``kind``: the WKS's energy field or the
    HKS's time field."""
    if kind == "wks":
        return "Energy field: WKS(·, e) (paper Fig. 2)"
    return f"Time field: {DESCRIPTOR_NAMES[kind]}(·, t)"


class FieldsDock(Dock):
    """Both meshes colored by WKS(·, e) (paper Fig. 2) or by an eigenfunction φ_k."""

    name = "teaching-fields"
    title = "Fields"
    area = "bottom"
    lazy = True

    MODES = ("energy", "eigenfunction")

    def __init__(self, host):
        super().__init__(host)
        body = QWidget(self)
        layout = QVBoxLayout(body)
        layout.setContentsMargins(4, 2, 4, 2)
        layout.setSpacing(2)
        top = QHBoxLayout()
        self.mode_box = QComboBox(body)
        self.mode_box.addItem(energy_mode_text(self.session.parameters.kind), "energy")
        self.mode_box.addItem("Eigenfunction φ_k", "eigenfunction")
        self.mode_box.currentIndexChanged.connect(lambda _: self.refresh_if_shown())
        top.addWidget(self.mode_box)
        self.slider_label = QLabel(body)
        # a long readout (the eigenfunctions' λ of both meshes) wraps instead of widening the
        # dock, which would squeeze the docks beside it and clip their text
        self.slider_label.setWordWrap(True)
        self.slider_label.setSizePolicy(QSizePolicy.Ignored, QSizePolicy.Preferred)
        top.addWidget(self.slider_label, 1)
        layout.addLayout(top)
        self.view = FieldView(body)
        layout.addWidget(self.view, 1)
        self.slider = QLabeledSlider(Qt.Horizontal, body)
        self.slider.setRange(0, 0)
        self._latest = Latest(lambda _: self.refresh_if_shown(), self)
        self.slider.valueChanged.connect(self._latest.push)
        layout.addWidget(self.slider)
        self.note = QLabel(body)
        self.note.setWordWrap(True)
        self.note.setTextFormat(Qt.RichText)
        font = self.note.font()
        font.setPointSizeF(font.pointSizeF() * 0.9)
        self.note.setFont(font)
        self.note.setAlignment(Qt.AlignTop | Qt.AlignLeft)
        # a note of another length scrolls in a box of fixed height, so the view above keeps
        # its size (no new layout, no extra render)
        note_box = QScrollArea(body)
        note_box.setWidgetResizable(True)
        note_box.setFrameShape(QScrollArea.NoFrame)
        note_box.setWidget(self.note)
        note_box.setFixedHeight(self.note.fontMetrics().lineSpacing() * 4 + 6)
        layout.addWidget(note_box)
        self.setWidget(body)
        # each mode keeps its own place: (energy column, k counting from 1)
        self._index = {"energy": None, "eigenfunction": 1}
        self._slider_mode = None  # the mode whose value the slider holds now
        # meshes, spectra and swaps all end in new descriptors
        self._connect("descriptors_changed")
        self._connect("pick_changed", "correspondence_changed", slot=lambda *_: self._markers())
        self.refresh_if_shown()

    @property
    def mode(self) -> str:
        return self.mode_box.currentData()

    def set_mode(self, mode: str) -> None:
        self.mode_box.setCurrentIndex(self.MODES.index(mode))

    def set_index(self, value: int) -> None:
        """Move the slider (an energy column, or k counting from 1) and redraw now."""
        self.slider.setValue(int(value))
        self.refresh()

    def refresh(self) -> None:
        """Redraw the field (through :meth:`refresh_if_shown`, only while on screen)."""
        s = self.session
        self.mode_box.setItemText(0, energy_mode_text(s.parameters.kind))
        self.view.set_meshes([c.mesh for c in s.slots], self.host.view_direction())
        if self.mode == "energy":
            self._show_energy()
        else:
            self._show_eigenfunction()
        self._markers()
        # the Signature dock marks the energy shown here
        column = self._index["energy"] if self.mode == "energy" else None
        s.set_field_column(column if s.descriptors is not None else None)

    def _markers(self) -> None:
        """White dots at the pick and at its true correspondent."""
        s = self.session
        if self.stale or not self.on_screen():
            return
        pick_points = [None, None]
        if s.pick is not None and s.slots[s.pick.slot].mesh is not None:
            pick_points[s.pick.slot] = s.slots[s.pick.slot].mesh.vertices[s.pick.vertex]
            true = s.true_correspondent()
            other = 1 - s.pick.slot
            if true is not None and s.slots[other].mesh is not None:
                pick_points[other] = s.slots[other].mesh.vertices[true]
        self.view.show_markers(pick_points)

    def _label(self, text: str) -> None:
        self.slider_label.setText(text)
        self.slider_label.setToolTip(text)

    def _take_slider(self, low: int, high: int, default: int) -> int:
        """The slider's value for the current mode, with its range set to [low, high]:
        the user's value if the slider already holds this mode, else the mode's stored one
        (or ``default``)."""
        mode = self.mode
        if self._slider_mode == mode:
            value = self.slider.value()
        else:
            value = self._index[mode] if self._index[mode] is not None else default
        value = int(min(max(value, low), high))
        self.slider.blockSignals(True)
        self.slider.setRange(low, high)
        self.slider.setValue(value)
        self.slider.blockSignals(False)
        self.slider.setEnabled(high > low)
        self._slider_mode = mode
        self._index[mode] = value
        return value

    def _show_energy(self) -> None:
        s = self.session
        d = s.descriptors
        if d is None:
            self.slider_label.setText("Energy: (no descriptors yet)")
            self.note.setText("")
            self.view.show_field([None, None], "")
            return
        n = d.axis.shape[0]
        start, stop = s.band_columns
        j = self._take_slider(0, n - 1, (start + stop) // 2)
        fields = [c.values32[:, j] if c.ready else None for c in s.slots]
        if d.kind == "wks":
            energy = float(d.axis[j])
            self._label(f"Energy: column {j} of {n}, e = log E = {energy:.3f} "
                        f"(E = {np.exp(energy):.4g} per unit area)")
            title = f"WKS(x, e = {energy:.2f})"
            self.note.setText(
                "Where a quantum particle of energy E ≈ e<sup>e</sup> (spread σ = "
                f"{d.grid.sigma:.3g} in log E) is likely to be measured, averaged over time "
                "(paper Fig. 2; bright = likely; colors on a log scale). Low e: broad, global "
                "structure (the big "
                "parts); high e: fine, local detail. Both meshes share one color range.")
        else:
            log_t = float(d.axis[j])
            self._label(f"Time: column {j} of {n}, log t = {log_t:.3f} "
                        f"(t = {np.exp(log_t):.3g} area units)")
            title = f"{DESCRIPTOR_NAMES[d.kind]}(x, log t = {log_t:.2f})"
            self.note.setText(
                "Heat left at each point after time t, starting from a unit of heat there "
                "(Sun et al.). Small t: local; large t: every point looks alike, dominated by "
                "the lowest eigenfunctions. Both meshes share one color range.")
        self.view.show_field(fields, title, colormap="inferno", symmetric=False, shared=True,
                             log_scale=True)

    def _show_eigenfunction(self) -> None:
        s = self.session
        spectra = [c.spectrum for c in s.slots]
        present = [sp for sp in spectra if sp is not None]
        if not present:
            self.slider_label.setText("k: (no spectrum yet)")
            self.note.setText("")
            self.view.show_field([None, None], "")
            return
        k_max = max(sp.k for sp in present)
        k = self._take_slider(1, k_max, 1)
        fields, parts, repeated = [], [], []
        for slot, sp in enumerate(spectra):
            if sp is None or k > sp.k:
                fields.append(None)
                continue
            fields.append(sp.evecs[:, k - 1])
            neighbours = sp.evals[max(k - 2, 0):k + 1]
            gaps = np.abs(neighbours - sp.evals[k - 1])
            gap = float(gaps[gaps > 0].min() / sp.evals[k - 1]) if (gaps > 0).any() else 0.0
            parts.append(f"{SLOT_NAMES[slot]}: λ_{k} = {sp.evals[k - 1]:.4g} "
                         f"(next {100 * gap:.2g} % away)")
            first, stop = eigenvalue_cluster(sp.evals, k - 1)
            if stop - first > 1:
                repeated.append(f"{SLOT_NAMES[slot]} has λ_{first + 1} … λ_{stop} within 1 % "
                                f"({stop - first} times)")
        self._label(f"Eigenfunction k = {k} (λ_0 = 0, the constant, is left out) · "
                    + " · ".join(parts))
        note = ("Blue negative, red positive. <b>The sign of φ_k is arbitrary</b> (here the "
                "largest entry is made positive), so A and B may show the same pattern with "
                "colors swapped. ")
        if repeated:
            note += ("<b>Repeated eigenvalue</b>: " + "; ".join(repeated) + ". Inside such an "
                     "eigenspace any rotation of the basis is as valid, so φ_k need not look "
                     "alike on the two meshes at all. ")
        else:
            note += ("Where eigenvalues repeat (the sphere: 3, 5, 7, … times), even the "
                     "pattern is arbitrary inside the eigenspace; where they lie close "
                     "together, a small deformation mixes them, so φ_k can change from pose "
                     "to pose. ")
        note += ("The WKS and HKS use only φ_k² summed over nearby eigenvalues, which do not "
                 "depend on these choices.")
        self.note.setText(note)
        # VTK's default font has no Greek letters
        self.view.show_field(fields, f"eigenfunction phi_{k}", colormap="coolwarm",
                             symmetric=True, shared=False)

    def teardown(self) -> None:
        """The window closes: this dock's plotter goes with it."""
        self.view.close_plotter()
