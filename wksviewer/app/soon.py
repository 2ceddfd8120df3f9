"""Work asked for now and done once, later in this turn of the event loop, before the window
paints: :class:`Soon`.

A zero-interval QTimer fires after the events Qt has posted, and one of those is the window's
own request to paint (posted at low priority when a widget changes): a frame asked for with a
timer was rendered after the window had already painted and composed the docks' new texts,
and its picture needed a second composition of the whole window (on llvmpipe, tens of
milliseconds each). :class:`Soon` posts an event of its own at normal priority instead, which
Qt delivers ahead of the paint request: the 3D frame, the plots and the docks' texts of one
action reach the screen in one composition.
"""

from __future__ import annotations

from qtpy.QtCore import QCoreApplication, QEvent, QObject

__all__ = ["Soon"]

_EVENT_TYPE = QEvent.Type(QEvent.registerEventType())


class Soon(QObject):
    """Calls ``callback`` once, soon, however many times :meth:`ask` was called meanwhile.

    :meth:`cancel` drops a call asked for and not yet made (say, because it was made by hand).
    """

    def __init__(self, callback, parent=None):
        super().__init__(parent)
        self._callback = callback
        self._wanted = False  # a call is asked for
        self._posted = False  # our event is on its way

    @property
    def pending(self) -> bool:
        return self._wanted

    def ask(self) -> None:
        self._wanted = True
        if not self._posted:
            self._posted = True
            QCoreApplication.postEvent(self, QEvent(_EVENT_TYPE))

    def cancel(self) -> None:
        self._wanted = False

    def event(self, event) -> bool:
        if event.type() != _EVENT_TYPE:
            return super().event(event)
        self._posted = False
        if self._wanted:
            self._wanted = False
            self._callback()
        return True
