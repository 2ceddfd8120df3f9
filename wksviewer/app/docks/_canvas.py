"""A matplotlib figure in a Qt widget that draws only while it is on screen (a hidden tab has
no size to lay the axes out in, and drawing it costs time for nothing), lays the figure out
only when it must, and redraws only its moving artists over a cached background when the rest
is unchanged; the figures themselves are drawn by :mod:`wksviewer.app.plots`."""

from __future__ import annotations

import warnings

from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.legend import Legend
from qtpy.QtCore import QEvent
from qtpy.QtWidgets import QWidget

from ..soon import Soon

__all__ = ["FigureWidget"]


class _Canvas(FigureCanvasQTAgg):
    """matplotlib's Qt canvas, whose :meth:`blit` asks Qt for the paint instead of painting
    at once: the window then puts the new curves on screen in the same update as the frame of
    the 3D view and the docks' new texts (one composition of the window, not one each)."""

    def blit(self, bbox=None):
        if bbox is None and self.figure:
            bbox = self.figure.bbox
        # Qt's logical pixels, top-left origin (the renderer's are physical, bottom-left)
        left, bottom, width, height = (int(v / self.device_pixel_ratio) for v in bbox.bounds)
        self.update(left, self.rect().height() - (bottom + height), width, height)


class FigureWidget(QWidget):
    """A widget holding ``figure`` in ``canvas``; call :meth:`draw` after changing it.

    The constrained layout (which measures every label) runs when the canvas is resized and
    when :meth:`relayout` says the decorations changed, not on every draw. A subclass that
    names its moving artists (:meth:`animated`) and what the rest depends on
    (:meth:`background_key`) gets them redrawn over the figure's cached background while that
    key stays the same (blitting): a pick then redraws three curves, not every tick label.
    Draws are coalesced to one per turn of the event loop.
    """

    canvas_dirty = False

    def __init__(self, parent=None, width: float = 6.0, height: float = 3.0,
                 min_height: int = 170):
        super().__init__(parent)
        self.figure = Figure(figsize=(width, height), layout="none")
        self.canvas = _Canvas(self.figure)
        self.canvas.setParent(self)
        self.canvas.setMinimumHeight(min_height)
        self._layout = ConstrainedLayoutEngine()
        self._layout_due = True
        self._background = None
        self._background_key = None
        self._legend_picture = None  # (texts, picture) of the legend over the background
        self._draw_soon = Soon(self._draw_now, self)
        #: full draws and blits done (for tests and benchmarks)
        self.draws = {"full": 0, "blit": 0}
        # a resized canvas is laid out before the draw its resize asks for
        self.canvas.mpl_connect("resize_event", lambda _event: self._resized())
        self.canvas.mpl_connect("draw_event", self._on_full_draw)
        # a tab brought to the front is painted (it was "visible" all along, off screen)
        self.canvas.installEventFilter(self)
        for artist in self.animated():
            artist.set_animated(True)

    # ---------------------------------------------------------------- for subclasses

    def animated(self) -> list:
        """Artists drawn over the cached background (set animated)."""
        return []

    def background_key(self):
        """What the background shows besides the canvas size (limits, labels, …); a change
        makes the next draw a full one. None: always full draws."""
        return None

    # ---------------------------------------------------------------- drawing

    def relayout(self) -> None:
        """Lay the figure out again before its next draw."""
        self._layout_due = True

    def on_screen(self) -> bool:
        """Shown and not in a tab behind another (that one is "visible", off screen)."""
        return self.isVisible() and not self.visibleRegion().isEmpty()

    def _resized(self) -> None:
        self._layout_due = True
        if self.on_screen():
            self._lay_out()
        else:  # laid out and drawn once on screen: an unseen size is not worth a layout
            self.canvas_dirty = True

    def draw(self) -> None:
        """Draw the canvas when the event loop comes round if it is on screen, else when it
        is shown."""
        if self.on_screen() and self.canvas.width() > 0 and self.canvas.height() > 0:
            self._draw_soon.ask()
        else:
            self.canvas_dirty = True

    def _draw_now(self) -> None:
        if not self.on_screen():  # gone behind a tab since the draw was asked for
            self.canvas_dirty = True
            return
        for artist in self.animated():
            artist.set_animated(True)  # a legend made anew is a new artist
        key = (self.background_key(), self.canvas.width(), self.canvas.height())
        if key[0] is None:
            # a figure drawn anew each time (no background to keep) has new labels each time
            self._layout_due = True
        self._lay_out()
        if self._background is not None and key[0] is not None and key == self._background_key:
            self.draws["blit"] += 1
            self.canvas.restore_region(self._background)
            self._draw_animated()
            self.canvas.blit(self.figure.bbox)
        else:
            self.canvas.draw()

    def _on_full_draw(self, _event) -> None:
        """After a full draw (ours or Qt's): keep the background, draw the moving artists."""
        self.draws["full"] += 1
        self._background = self.canvas.copy_from_bbox(self.figure.bbox)
        self._legend_picture = None
        self._background_key = (self.background_key(), self.canvas.width(),
                                self.canvas.height())
        self._draw_animated()

    def _draw_animated(self) -> None:
        for artist in self.animated():
            if artist.get_visible() and artist.axes is not None:
                if isinstance(artist, Legend):
                    self._draw_legend(artist)
                else:
                    artist.axes.draw_artist(artist)

    def _draw_legend(self, legend) -> None:
        """A legend's texts cost most of a blit (their glyphs are drawn anew each time): its
        picture is kept and put back while its texts and the background stay the same (it sits
        outside the axes, where no other moving artist draws)."""
        key = (id(legend), tuple(text.get_text() for text in legend.get_texts()))
        if self._legend_picture is not None and self._legend_picture[0] == key:
            self.canvas.restore_region(self._legend_picture[1])
            return
        legend.axes.draw_artist(legend)
        box = legend.get_window_extent(self.canvas.get_renderer()).padded(2)
        self._legend_picture = (key, self.canvas.copy_from_bbox(box))

    def _lay_out(self) -> None:
        if self._layout_due and self.canvas.width() > 1 and self.canvas.height() > 1:
            self._layout_due = False
            self._background = None
            with warnings.catch_warnings():
                # a dock squeezed too small for its labels: drawn as it is, laid out again
                # when it is resized
                warnings.filterwarnings("ignore", "constrained_layout not applied")
                self._layout.execute(self.figure)

    def eventFilter(self, watched, event):  # noqa: N802 - Qt's name
        if event.type() == QEvent.Paint and watched is self.canvas and self.canvas_dirty:
            self.canvas_dirty = False
            self._draw_soon.ask()
        return False

    def showEvent(self, event):  # noqa: N802 - Qt's name
        super().showEvent(event)
        if self.canvas_dirty:
            self.canvas_dirty = False
            self._draw_soon.ask()
