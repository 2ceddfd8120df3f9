"""A matplotlib figure in a Qt widget that draws only while it is on screen (a hidden tab has
no size to lay the axes out in, and drawing it costs time for nothing); the figures
themselves are drawn by :mod:`wksviewer.app.plots`."""

from __future__ import annotations

from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
from matplotlib.figure import Figure
from qtpy.QtWidgets import QWidget

__all__ = ["FigureWidget"]


class FigureWidget(QWidget):
    """A widget holding ``figure`` in ``canvas``; call :meth:`draw` after changing it."""

    canvas_dirty = False

    def __init__(self, parent=None, width: float = 6.0, height: float = 3.0,
                 min_height: int = 170):
        super().__init__(parent)
        self.figure = Figure(figsize=(width, height), layout="constrained")
        self.canvas = FigureCanvasQTAgg(self.figure)
        self.canvas.setParent(self)
        self.canvas.setMinimumHeight(min_height)

    def draw(self) -> None:
        """Draw the canvas now if it is on screen, else when it is shown."""
        if self.isVisible() and self.canvas.width() > 0 and self.canvas.height() > 0:
            self.canvas.draw_idle()
        else:
            self.canvas_dirty = True

    def showEvent(self, event):  # noqa: N802 - Qt's name
        super().showEvent(event)
        if self.canvas_dirty:
            self.canvas_dirty = False
            self.canvas.draw_idle()
