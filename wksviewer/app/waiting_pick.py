"""A click on a mesh whose spectrum is still being computed: remembered, and picked as soon as
the mesh has its descriptors (the status bar says so), or dropped when that cannot come — the
mesh was replaced, or its computation ended without a spectrum."""

from __future__ import annotations

from typing import Callable, Optional

__all__ = ["WaitingPick"]


class WaitingPick:
    """The one pick that waits (a newer click replaces it).

    Parameters
    ----------
    session : Session
    computing : callable(slot) -> bool
        Whether the spectrum of the mesh in ``slot`` is being computed now.
    """

    def __init__(self, session, computing: Callable[[int], bool]):
        self.session = session
        self.computing = computing
        #: (slot, vertex, mesh) of the click that waits, or None
        self.waiting: Optional[tuple] = None
        session.descriptors_changed.connect(self._fulfil)
        session.mesh_changed.connect(self._on_mesh_changed)

    def request(self, slot: int, vertex: int) -> Optional[str]:
        """Pick ``vertex`` of ``slot`` now, or once its spectrum is in; returns what to tell
        the user (None when it was picked now)."""
        session = self.session
        reason = session.not_ready_reason(slot)
        self.waiting = None
        if reason is None:
            session.set_pick(slot, vertex)
            return None
        current = session.slots[slot]
        if current.mesh is None or current.spectrum is not None:
            return reason  # no mesh, or descriptors that cannot be computed
        if self.computing(slot):
            self.waiting = (slot, vertex, current.mesh)
            return f"{reason}; vertex {vertex} is picked once it is computed"
        return (f"{reason}, and none is being computed (it was cancelled or failed): "
                f"Reload (F5) computes it again")

    def drop(self, mesh) -> None:
        """Forget the waiting click if it waits for the spectrum of ``mesh`` (which will not
        come: its computation was cancelled or failed)."""
        if self.waiting is not None and self.waiting[2].hash == mesh.hash:
            self.waiting = None

    def _fulfil(self) -> None:
        if self.waiting is None:
            return
        slot, vertex, mesh = self.waiting
        current = self.session.slots[slot]
        if current.mesh is not mesh:
            self.waiting = None
        elif current.ready:
            self.waiting = None
            self.session.set_pick(slot, vertex)

    def _on_mesh_changed(self, slot: int) -> None:
        if self.waiting is not None and self.waiting[0] == slot and \
                self.session.slots[slot].mesh is not self.waiting[2]:
            self.waiting = None
