"""The Signature dock (paper Fig. 4): the picked vertex's signature beside its best match's
and its true correspondent's, the band of eq. (11) shaded, the Fields dock's energy marked.
The figure is drawn by :func:`wksviewer.app.plots.signature.draw_signature`."""

from __future__ import annotations

from typing import Optional

import numpy as np
from qtpy.QtWidgets import QCheckBox, QHBoxLayout, QVBoxLayout

from ..plots.signature import SignatureArtists, SignatureDrawing, signature_axes
from ..session import SLOT_NAMES
from ._base import Dock
from ._canvas import FigureWidget

__all__ = ["SignatureDock", "SignaturePlot"]


class SignaturePlot(FigureWidget):
    """The figure and its "log scale" box.

    Attributes
    ----------
    drawing : SignatureDrawing
        What was drawn last (curves, band, marker).
    axes : matplotlib Axes
    """

    def __init__(self, parent=None):
        self.artists = None
        super().__init__(parent, 6.0, 2.8)
        self.axes = signature_axes(self.figure)
        self.log_y = QCheckBox("log scale", self)
        self.log_y.setToolTip("Draw the signature values on a log scale")
        self.log_y.toggled.connect(lambda _: self._redraw())
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.canvas, 1)
        row = QHBoxLayout()
        row.addStretch(1)
        row.addWidget(self.log_y)
        layout.addLayout(row)
        self.artists = SignatureArtists(self.axes)
        self._layout_key = None
        self.drawing = SignatureDrawing()
        self._last = (None, "wks", {}, None, None, "")
        self._redraw()

    def animated(self) -> list:
        return [] if self.artists is None else self.artists.animated()

    def background_key(self):
        ax = self.axes
        return (ax.get_xlim(), ax.get_ylim(), ax.get_yscale(), ax.get_xlabel(), ax.get_title(),
                self.artists.message.get_text() if self.artists else None)

    @property
    def curves(self) -> dict:
        return self.drawing.curves

    @property
    def band(self):
        return self.drawing.band

    @property
    def marker(self):
        return self.drawing.marker

    def draw_curves(self, axis: Optional[np.ndarray], kind: str, curves: dict, band=None,
                    marker: Optional[float] = None, message: str = "") -> None:
        """Draw ``curves`` (see :func:`~wksviewer.app.plots.signature.draw_signature`)."""
        self._last = (axis, kind, curves, band, marker, message)
        self._redraw()

    def _resized(self) -> None:
        # the legend's columns follow the width before the layout makes room for it
        if self.artists is not None and self.artists.refit_legend():
            for artist in self.animated():
                artist.set_animated(True)
        super()._resized()

    def _redraw(self) -> None:
        axis, kind, curves, band, marker, message = self._last
        self.drawing = self.artists.update(axis, kind, curves, band, marker,
                                           self.log_y.isChecked(), message)
        for artist in self.animated():  # drawn over the cached background (a new legend too)
            artist.set_animated(True)
        # labels, title and the width of the value labels decide the layout
        top = max(abs(v) for v in self.axes.get_ylim()) or 1.0
        key = (self.axes.get_xlabel(), self.axes.get_title(), self.axes.get_yscale(),
               int(np.floor(np.log10(top))))
        if key != self._layout_key:
            self._layout_key = key
            self.relayout()
        self.draw()


class SignatureDock(Dock):
    name = "teaching-signature"
    title = "Signature"
    area = "bottom"
    tabify = True  # one row of tabs under the viewports, this one in front
    front = True
    lazy = True

    def __init__(self, host):
        super().__init__(host)
        self.plot = SignaturePlot(self)
        self.setWidget(self.plot)
        # the session recomputes distances after every pick, band, descriptor or
        # correspondence change, so this one event covers them all
        self._connect("distances_changed", "field_changed")
        self.refresh_if_shown()

    def refresh(self) -> None:
        s = self.session
        d = s.descriptors
        kind = s.parameters.kind
        if d is None:
            self.plot.draw_curves(None, kind, {}, message="No descriptors yet: open a mesh "
                                                          "and wait for its spectrum.")
            return
        pick = s.pick
        if pick is None or not s.slots[pick.slot].ready:
            self.plot.draw_curves(d.axis, d.kind, {},
                                  message="Click a vertex to see its signature.")
            return
        # The labels name the curves, not their vertices: the numbers (vertex, rank, distance)
        # are in the Pick dock. Labels that changed with every pick or σ step had the legend
        # drawn anew each time, 25 ms of text on a 2×10k pick's 110 (issue 13).
        curves = {"pick": (f"the pick (on {SLOT_NAMES[pick.slot]})",
                           s.slots[pick.slot].values32[pick.vertex])}
        other = 1 - pick.slot
        if s.matches is not None and s.matches.indices.size and s.slots[other].ready:
            best = int(s.matches.indices[0])
            curves["best"] = (f"its best match (on {SLOT_NAMES[other]})",
                              s.slots[other].values32[best])
        true = s.true_correspondent()
        if true is not None and s.slots[other].ready:
            curves["true"] = (f"its true correspondent (on {SLOT_NAMES[other]})",
                              s.slots[other].values32[true])
        start, stop = s.band_columns
        band = (float(d.axis[start]), float(d.axis[stop - 1]))
        column = s.field_column
        marker = float(d.axis[min(column, d.axis.shape[0] - 1)]) if column is not None else None
        self.plot.draw_curves(d.axis, d.kind, curves, band, marker)
