"""What every dock is and what it may use: :class:`Dock` and the :class:`DockHost` protocol.

A dock is a view and a controller of the session: it reads :attr:`DockHost.session`, listens
to its events, and changes it through the session's methods. Everything else it needs goes
through the small :class:`DockHost` API, which the main window implements. A dock never
imports another dock, never touches the scene's actors or cameras, never renders the main
view, and never writes an attribute of the window.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional, Protocol

from qtpy.QtCore import QObject
from qtpy.QtWidgets import QDockWidget

from ..soon import Soon

if TYPE_CHECKING:  # pragma: no cover
    from ..session import Session
    from ..workers import Job

__all__ = ["Dock", "DockHost", "Latest"]


class DockHost(Protocol):
    """What a dock may call: exactly these, nothing else of the window."""

    #: The model. Docks read it and change it through its methods.
    session: "Session"

    def run_job(self, job: "Job", text: Optional[str] = None) -> "Job":
        """Run a background job with the status bar's progress and Cancel."""

    def show_error(self, text: str) -> None:
        """Tell the user what went wrong (status bar and a non-blocking dialog)."""

    def show_message(self, text: str, timeout_ms: int = 5000) -> None:
        """A passing note in the status bar."""

    def put_mesh(self, slot: int, source) -> Optional["Job"]:
        """Put the mesh of ``source`` (a :data:`~wksviewer.app.sources.MeshSource`) into
        ``slot`` and start its spectrum; returns the job reading it, if any."""

    def start_spectrum(self, slot: int) -> Optional["Job"]:
        """Compute (or read from the cache) the spectrum of the mesh in ``slot``."""

    def view_direction(self):
        """(position, focal point, view up) of the main view's camera, as tuples."""

    def menu(self, title: str):
        """The window's top-level menu called ``title`` ("&Help", …), made if new: a dock adds
        its actions there."""

    def raise_dock(self, name: str) -> None:
        """Show the dock whose object name is ``name`` and bring its tab to the front."""


class Dock(QDockWidget):
    """A dock of the main window.

    Subclasses set the class attributes the window reads when it adds the dock:

    ``name``
        The object name (also what tests look a dock up by).
    ``title``
        The title bar and View menu text.
    ``area``
        ``"right"``, ``"left"``, ``"bottom"`` or ``"top"``.
    ``tabify``
        Share a tab with the dock added before it in the same area.
    ``front``
        When tabbed, this one is the tab in front.
    ``lazy``
        :meth:`refresh_if_shown` (what :meth:`_connect` calls by default) refreshes only while
        the dock is on screen; a hidden dock (closed, or a tab behind another) refreshes once
        when it is shown again, so it costs nothing meanwhile.
    """

    name = "dock"
    title = "Dock"
    area = "right"
    tabify = False
    front = False
    lazy = False

    def __init__(self, host: DockHost):
        super().__init__(self.title)
        self.setObjectName(self.name)
        self.host = host
        self.session = host.session
        self.stale = False
        self.visibilityChanged.connect(self._on_visibility)

    def _connect(self, *event_names: str, slot=None) -> None:
        """Call ``slot`` (default :meth:`refresh_if_shown`) on each of the session's named
        events."""
        slot = slot or (lambda *_: self.refresh_if_shown())
        for name in event_names:
            getattr(self.session, name).connect(slot)

    def on_screen(self) -> bool:
        """Shown and not a tab behind another (that one is "visible" but has no region)."""
        return self.isVisible() and not self.visibleRegion().isEmpty()

    def refresh_if_shown(self) -> None:
        if self.lazy and not self.on_screen():
            self.stale = True
            return
        self.stale = False
        self.refresh()

    def _on_visibility(self, visible: bool) -> None:
        # Qt says here when the dock is shown again, or its tab comes to the front
        if visible and self.stale:
            self.refresh_if_shown()

    def resizeEvent(self, event):  # noqa: N802 - Qt's name
        super().resizeEvent(event)
        # a dock laid out for the first time gets its size here, maybe after a refresh that
        # found it without one
        if self.stale and self.on_screen():
            self.refresh_if_shown()

    def refresh(self) -> None:  # pragma: no cover - subclasses that use _connect define it
        raise NotImplementedError

    def teardown(self) -> None:
        """Called when the window closes (a dock with its own plotter closes it here)."""


class Latest(QObject):
    """Hands only the latest of a burst of values to ``apply``, once per turn of the event
    loop (:class:`~wksviewer.app.soon.Soon`, before the window paints the slider's new place):
    a slider dragged faster than the machine draws applies as often as it can draw, never a
    queue of stale values, and its last value always.

    ``push(value)`` remembers the value and asks for the turn; ``flush()`` applies what is
    pending now (say on the slider's release).
    """

    def __init__(self, apply, parent=None):
        super().__init__(parent)
        self._apply = apply
        self._value = None
        self._pending = False
        self._soon = Soon(self.flush, self)

    def push(self, value) -> None:
        self._value, self._pending = value, True
        self._soon.ask()

    def flush(self) -> None:
        self._soon.cancel()
        if self._pending:
            self._pending = False
            self._apply(self._value)
