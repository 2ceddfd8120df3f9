"""The Steer dock: descriptor, energy band, σ, k, color scale, colormap, N, vertex order.

Each control writes one parameter into the session; the session says what changed and this
dock puts the session's parameters back into its controls (without feeding them back).
"""

from __future__ import annotations

from qtpy.QtCore import Qt
from qtpy.QtWidgets import QCheckBox, QComboBox, QFormLayout, QLabel, QSpinBox, QWidget
from superqt import QLabeledDoubleRangeSlider, QLabeledSlider

from ...core.descriptors import DESCRIPTOR_KINDS, DESCRIPTOR_NAMES
from ..session import COLORMAPS
from ._base import Dock, Latest

__all__ = ["SteerDock", "BandSlider"]


class BandSlider(QLabeledDoubleRangeSlider):
    """The energy band: two handles, and at the slider's two ends one box each that shows the
    band's end and takes a typed one (the ends are shown there only, not also above the
    handles); the keys a slider has: ←/→ (or ↓/↑) move the upper end by a step, with Shift the
    lower end, with Ctrl the whole band; Page Up/Down ten steps; Home/End to the ends."""

    def __init__(self, orientation, parent=None):
        super().__init__(orientation, parent)
        # superqt's enums, reached through the values they take (its module is private)
        self.setHandleLabelPosition(type(self.handleLabelPosition()).NoLabel)
        self.setEdgeLabelMode(type(self.edgeLabelMode()).LabelIsValue)
        self.setFocusPolicy(Qt.StrongFocus)
        self._slider.setFocusPolicy(Qt.StrongFocus)

    def end_boxes(self):
        """The boxes of the band's lower and upper end."""
        return self._min_label, self._max_label

    def keyPressEvent(self, event):  # noqa: N802 - Qt's name
        key, modifiers = event.key(), event.modifiers()
        step = self.singleStep()
        moves = {Qt.Key_Left: -step, Qt.Key_Down: -step, Qt.Key_Right: step, Qt.Key_Up: step,
                 Qt.Key_PageDown: -10 * step, Qt.Key_PageUp: 10 * step}
        low, high = self.value()
        bottom, top = self.minimum(), self.maximum()
        if key in moves:
            delta = moves[key]
            if modifiers & Qt.ControlModifier:
                delta = min(max(delta, bottom - low), top - high)
                low, high = low + delta, high + delta
            elif modifiers & Qt.ShiftModifier:
                low = min(max(low + delta, bottom), high)
            else:
                high = max(min(high + delta, top), low)
        elif key == Qt.Key_Home:
            low = bottom
        elif key == Qt.Key_End:
            high = top
        else:
            super().keyPressEvent(event)
            return
        self.setValue((low, high))
        event.accept()



class SteerDock(Dock):
    name = "steer"
    title = "Steer"
    area = "right"

    def __init__(self, host):
        super().__init__(host)
        self._updating = False
        body = QWidget(self)
        form = QFormLayout(body)
        p = self.session.parameters

        self.kind_box = QComboBox(body)
        for kind in DESCRIPTOR_KINDS:
            self.kind_box.addItem(DESCRIPTOR_NAMES[kind], kind)
        self.kind_box.setToolTip("WKS: eq. (10), distance eq. (11). HKS: eqs. (2–3), L2 distance.")
        self.kind_box.currentIndexChanged.connect(
            lambda _: self._set(kind=self.kind_box.currentData(), band=None))
        form.addRow("Descriptor", self.kind_box)

        self.band_label = QLabel("Energy band (log E)", body)
        self.band_slider = BandSlider(Qt.Horizontal, body)
        self.band_slider.setToolTip("The energies (or times) eq. (11) sums over: drag the "
                                    "handles, type an end in the boxes at either side, or use "
                                    "the arrow keys (Shift: the lower end, Ctrl: the whole "
                                    "band)")
        self.band_value = QLabel(body)
        self.band_slider.valueChanged.connect(self._show_band)
        # a drag applies its latest value once per turn of the event loop (as fast as the
        # machine draws), and its last one on release
        self._latest_band = Latest(self._apply_band, self)
        self.band_slider.valueChanged.connect(self._on_band_moved)
        self.band_slider.sliderReleased.connect(self._latest_band.flush)
        form.addRow(self.band_label)
        form.addRow(self.band_slider)
        form.addRow(self.band_value)

        self.sigma_slider = QLabeledSlider(Qt.Horizontal, body)
        self.sigma_slider.setRange(1, 20)
        self.sigma_slider.setValue(int(p.variance))
        self.sigma_slider.setToolTip("σ of the log-normal energy filters, in multiples of δ "
                                     "(paper: 7); the box takes a typed value, the arrow "
                                     "keys step it")
        self._latest_sigma = Latest(lambda v: self._set(variance=float(v)), self)
        self.sigma_slider.valueChanged.connect(self._on_sigma_moved)
        self.sigma_slider.sliderReleased.connect(self._latest_sigma.flush)
        form.addRow("σ / δ", self.sigma_slider)

        self.k_slider = QLabeledSlider(Qt.Horizontal, body)
        self.k_slider.setRange(1, 200)
        self.k_slider.setValue(p.n_matches)
        self.k_slider.setToolTip("How many best matches get a line")
        self._latest_k = Latest(lambda v: self._set(n_matches=int(v)), self)
        self.k_slider.valueChanged.connect(self._on_k_moved)
        self.k_slider.sliderReleased.connect(self._latest_k.flush)
        form.addRow("Matches k", self.k_slider)

        self.scale_box = QComboBox(body)
        self.scale_box.addItem("log", True)
        self.scale_box.addItem("linear", False)
        self.scale_box.currentIndexChanged.connect(
            lambda _: self._set(log_scale=self.scale_box.currentData()))
        form.addRow("Color scale", self.scale_box)

        self.colormap_box = QComboBox(body)
        for name in COLORMAPS:
            self.colormap_box.addItem(name)
        self.colormap_box.currentTextChanged.connect(lambda name: self._set(colormap=name))
        form.addRow("Colormap", self.colormap_box)

        self.eigenpairs_box = QSpinBox(body)
        self.eigenpairs_box.setRange(10, 1000)
        self.eigenpairs_box.setSingleStep(50)
        self.eigenpairs_box.setValue(p.n_eigenpairs)
        self.eigenpairs_box.setKeyboardTracking(False)
        self.eigenpairs_box.setToolTip("N, the eigenpairs the descriptors use (paper: 300). "
                                       "More than were computed starts a new spectrum in the "
                                       "background; fewer reuses the one there is.")
        self.eigenpairs_box.valueChanged.connect(lambda v: self._set(n_eigenpairs=int(v)))
        form.addRow("Eigenpairs N", self.eigenpairs_box)

        self.vertex_order_box = QCheckBox("vertex i of A is vertex i of B", body)
        self.vertex_order_box.setChecked(p.vertex_order)
        self.vertex_order_box.setToolTip("Show the true correspondent (the meshes are poses "
                                         "with one vertex order)")
        self.vertex_order_box.toggled.connect(lambda on: self._set(vertex_order=bool(on)))
        form.addRow("Ground truth", self.vertex_order_box)
        self.setWidget(body)
        self._connect("mesh_changed", "descriptors_changed", "parameters_changed")
        self.refresh()

    # ---------------------------------------------------------------- control → session

    def _set(self, **changes) -> None:
        if self._updating:
            return
        try:
            self.session.set_parameters(**changes)
        except ValueError as exc:
            self.host.show_error(str(exc))

    def _show_band(self, value) -> None:
        d = self.session.descriptors
        if d is None:
            self.band_value.setText("")
            return
        start, stop = d.band_columns(float(value[0]), float(value[1]))
        samples = "energies" if d.kind == "wks" else "times"
        self.band_value.setText(f"{stop - start} of the {d.axis.shape[0]} {samples} in the band")

    def _on_band_moved(self, value) -> None:
        if not self._updating:
            self._latest_band.push(tuple(value))

    def _on_sigma_moved(self, value) -> None:
        if not self._updating:
            self._latest_sigma.push(value)

    def _on_k_moved(self, value) -> None:
        if not self._updating:
            self._latest_k.push(value)

    def _apply_band(self, value) -> None:
        d = self.session.descriptors
        if d is None:
            return
        low, high = float(value[0]), float(value[1])
        step = 0.5 * float(d.axis[1] - d.axis[0]) if d.axis.shape[0] > 1 else 0.0
        whole = low <= d.axis[0] + step and high >= d.axis[-1] - step
        self._set(band=None if whole else (low, high))

    # ---------------------------------------------------------------- session → controls

    def refresh(self) -> None:
        """Put the session's parameters into the controls without feeding them back."""
        s, p = self.session, self.session.parameters
        self._updating = True
        try:
            self.kind_box.setCurrentIndex(DESCRIPTOR_KINDS.index(p.kind))
            self.sigma_slider.setValue(int(round(p.variance)))
            self.sigma_slider.setEnabled(p.kind == "wks")
            self.k_slider.setValue(p.n_matches)
            self.scale_box.setCurrentIndex(0 if p.log_scale else 1)
            self.colormap_box.setCurrentText(p.colormap)
            self.eigenpairs_box.setValue(p.n_eigenpairs)
            self.vertex_order_box.setEnabled(s.vertex_order_applies())
            self.vertex_order_box.setChecked(p.vertex_order)
            d = s.descriptors
            self.band_label.setText("Energy band (log E)" if p.kind == "wks"
                                    else "Time band (log t)")
            self.band_slider.setEnabled(d is not None)
            if d is not None:
                low, high = float(d.axis[0]), float(d.axis[-1])
                self.band_slider.setRange(low, high)
                if d.axis.shape[0] > 1:
                    self.band_slider.setSingleStep(float(d.axis[1] - d.axis[0]))
                band = p.band or (low, high)
                self.band_slider.setValue((max(low, band[0]), min(high, band[1])))
            self._show_band(self.band_slider.value())
        finally:
            self._updating = False
