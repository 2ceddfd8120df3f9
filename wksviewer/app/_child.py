"""The child side of a :class:`~wksviewer.app.workers.ProcessJob` (imports no Qt).

Cancel first asks the child to stop (its ``stop`` event); a child still busy after
:data:`~wksviewer.app.workers.CANCEL_GRACE` seconds is terminated (SIGTERM). Python's default
for SIGTERM ends the process at once, without running ``finally`` blocks, so a file the child
was writing through :func:`~wksviewer.core.files.atomic_write` stayed behind as a temporary
``.tmp-NAME.XXXX``. :func:`run_child` turns SIGTERM into :class:`Terminated`, an exception that
unwinds the child's stack (its temporary files removed) before it ends.
"""

from __future__ import annotations

import signal

__all__ = ["Terminated", "run_child"]


class Terminated(BaseException):
    """SIGTERM arrived: the parent gave up waiting for the child (not an ``Exception``, so
    that a child's ``except Exception`` does not take it for a failure and go on)."""


def _terminated(signum, frame):
    raise Terminated()


def run_child(target, channel, stop, *args) -> None:
    """Call ``target(channel, stop, *args)`` with SIGTERM raising :class:`Terminated`."""
    signal.signal(signal.SIGTERM, _terminated)
    try:
        target(channel, stop, *args)
    except Terminated:
        pass  # the parent has already counted the job as cancelled
