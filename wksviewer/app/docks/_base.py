"""What every dock is and what it may use: :class:`Dock` and the :class:`DockHost` protocol.

A dock is a view and a controller of the session: it reads :attr:`DockHost.session`, listens
to its events, and changes it through the session's methods. Everything else it needs goes
through the small :class:`DockHost` API, which the main window implements. A dock never
imports another dock, never touches the scene's actors or cameras, never renders the main
view, and never writes an attribute of the window.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional, Protocol

from qtpy.QtWidgets import QDockWidget

if TYPE_CHECKING:  # pragma: no cover
    from ..session import Session
    from ..workers import Job

__all__ = ["Dock", "DockHost"]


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
    """

    name = "dock"
    title = "Dock"
    area = "right"
    tabify = False
    front = False

    def __init__(self, host: DockHost):
        super().__init__(self.title)
        self.setObjectName(self.name)
        self.host = host
        self.session = host.session

    def _connect(self, *event_names: str, slot=None) -> None:
        """Call ``slot`` (default :meth:`refresh`) on each of the session's named events."""
        slot = slot or (lambda *_: self.refresh())
        for name in event_names:
            getattr(self.session, name).connect(slot)

    def refresh(self) -> None:  # pragma: no cover - subclasses that use _connect define it
        raise NotImplementedError

    def teardown(self) -> None:
        """Called when the window closes (a dock with its own plotter closes it here)."""
