"""File → Save session… and File → Open session…: the window's side of
:mod:`.session_file` (which holds the format and has no Qt).

Opening a session reads its meshes through the window's one ``put_mesh`` (a perturbed copy
after the mesh it is made from), sets the parameters first (so the spectra are computed for
the saved N), then the ground-truth file and the cameras once the meshes are in, and the pick
once its mesh has descriptors. A session that cannot be read leaves the window as it was.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from qtpy.QtCore import Qt
from qtpy.QtGui import QAction, QKeySequence
from qtpy.QtWidgets import QFileDialog

from .session import SLOT_NAMES
from .session_file import (SESSION_SUFFIX, Camera, SavedSession, SessionFileError,
                           read_session, sources_of, write_session)

__all__ = ["install_session_menu", "save_session", "open_session", "cameras_of",
           "SESSION_FILTER"]

SESSION_FILTER = f"wksviewer sessions (*{SESSION_SUFFIX});;All files (*)"


def install_session_menu(window) -> None:
    """Add File → Open session… and Save session… (before the screenshot entry)."""
    file_menu = window.menu("&File")
    before = getattr(window, "screenshot_action", None)
    actions = [_action(window, "Open s&ession…", lambda: _open_dialog(window), None,
                       "Restore the meshes, parameters, pick and cameras saved in a session "
                       "file (also: wksviewer session.json)"),
               _action(window, "Sa&ve session…", lambda: _save_dialog(window), "Ctrl+S",
                       "Save the meshes (where they come from), parameters, pick and cameras "
                       "as a small JSON file")]
    for action in actions:
        if before is not None:
            file_menu.insertAction(before, action)
        else:
            file_menu.addAction(action)
    if before is not None:
        file_menu.insertSeparator(before)
    window.open_session_action, window.save_session_action = actions


def _action(window, text: str, slot, shortcut: Optional[str], tip: str) -> QAction:
    action = QAction(text, window)
    if shortcut:
        action.setShortcut(QKeySequence(shortcut))
        action.setShortcutContext(Qt.WindowShortcut)
    action.setStatusTip(tip)
    action.triggered.connect(slot)
    window.addAction(action)  # the shortcut works with the menu bar hidden (and in Shortcuts)
    return action


def _open_dialog(window) -> None:
    path, _ = QFileDialog.getOpenFileName(window, "Open session", "", SESSION_FILTER)
    if path:
        open_session(window, path)


def _save_dialog(window) -> None:
    path, _ = QFileDialog.getSaveFileName(window, "Save session", "wksviewer-session.json",
                                          SESSION_FILTER)
    if path:
        if not Path(path).suffix:
            path += SESSION_SUFFIX
        save_session(window, path)


def cameras_of(window) -> list[Camera]:
    """The cameras of A's and B's viewports (one shared camera when linked)."""
    out = []
    for renderer in window.scene.renderers:
        camera = renderer.GetActiveCamera()
        out.append(Camera(tuple(camera.GetPosition()), tuple(camera.GetFocalPoint()),
                          tuple(camera.GetViewUp()), float(camera.GetViewAngle())))
    return out


def _apply_cameras(window, cameras) -> None:
    for renderer, saved in zip(window.scene.renderers, cameras):
        camera = renderer.GetActiveCamera()
        camera.SetPosition(*saved.position)
        camera.SetFocalPoint(*saved.focal_point)
        camera.SetViewUp(*saved.view_up)
        camera.SetViewAngle(saved.view_angle)
        if window.scene.linked:
            break  # B shares A's camera
    window.request_render()


def save_session(window, path) -> bool:
    """Write the window's session to ``path``; the reason goes to a dialog when it cannot."""
    try:
        written = write_session(path, window.session, cameras_of(window), window.scene.linked)
    except SessionFileError as exc:
        window.show_error(str(exc))
        return False
    extra = [p.name for p in written[:-1]]
    note = f" (meshes made in the session written beside it: {', '.join(extra)})" if extra \
        else ""
    window.show_message(f"session saved to {Path(path).name}{note}", 8000)
    return True


def open_session(window, path) -> Optional[SavedSession]:
    """Restore the session saved in ``path`` (see the module's docstring). Returns what was
    read, or None (the reason shown) when the file cannot be used."""
    try:
        saved = read_session(path)
    except SessionFileError as exc:
        window.show_error(str(exc))
        return None
    window.cancel_jobs()
    session = window.session
    session.clear_pick()
    session.set_correspondence(None)
    session.set_parameters(**{name: getattr(saved.parameters, name)
                              for name in saved.parameters.__dataclass_fields__})
    _Restore(window, saved, str(path)).start()
    return saved


class _Restore:
    """The steps after the parameters: meshes (base first), then ground truth and cameras,
    then the pick once it can be made. Each step checks that the slots still hold what it
    put there (a file opened meanwhile ends the restore)."""

    def __init__(self, window, saved: SavedSession, path: str):
        self.window, self.saved, self.path = window, saved, path
        self.hashes: list[Optional[str]] = [None, None]
        self.notes: list[str] = []

    def start(self) -> None:
        order = [slot for slot in (0, 1) if self.saved.meshes[slot] is not None
                 and not self.saved.meshes[slot].of_other]
        order += [slot for slot in (0, 1) if self.saved.meshes[slot] is not None
                  and slot not in order]
        for slot in (0, 1):
            if self.saved.meshes[slot] is None:
                self.window.put_mesh(slot, None)
        self._next(order)

    def _next(self, order: list[int]) -> None:
        window, session = self.window, self.window.session
        if not order:
            self._meshes_in()
            return
        slot, rest = order[0], order[1:]
        meshes_read = [s.mesh for s in session.slots]
        source = sources_of(self.saved, meshes_read)[slot]
        job = window.put_mesh(slot, source)

        def done(_loaded=None, slot=slot):
            mesh = session.slots[slot].mesh
            if mesh is None:
                return  # the load failed (its error is shown) or was replaced
            self.hashes[slot] = mesh.hash
            expected = self.saved.meshes[slot]
            if expected.hash is not None and expected.hash != mesh.hash:
                self.notes.append(f"{SLOT_NAMES[slot]} is not the mesh the session was saved "
                                  f"with ({expected.n_vertices} vertices then, "
                                  f"{mesh.n_vertices} now)")
            self._next(rest)

        if job is None:
            done()
        else:
            job.succeeded.connect(done)

    def _current(self) -> bool:
        return all(h is None or (s.mesh is not None and s.mesh.hash == h)
                   for h, s in zip(self.hashes, self.window.session.slots))

    def _meshes_in(self) -> None:
        window, saved = self.window, self.saved
        if not self._current():
            return
        if saved.correspondence is not None:
            window.load_correspondence_file(saved.correspondence, saved.correspondence_of)
        window.scene_set_linked(saved.linked)
        if saved.cameras:
            _apply_cameras(window, saved.cameras)
        if saved.pick is not None:
            slot, vertex = saved.pick
            mesh = window.session.slots[slot].mesh
            if mesh is None or vertex >= mesh.n_vertices:
                self.notes.append(f"the pick ({SLOT_NAMES[slot]} vertex {vertex}) does not fit "
                                  "the mesh and was dropped")
            else:
                self._wait_for_pick(slot, vertex)
        text = f"session {Path(self.path).name} restored"
        if self.notes:
            window.show_error(f"{self.path}: " + "; ".join(self.notes))
        window.show_message(text + ("; the pick follows once the spectra are there"
                                    if saved.pick is not None else ""), 8000)

    def _wait_for_pick(self, slot: int, vertex: int) -> None:
        session = self.window.session

        def try_pick(*_):
            if not self._current():
                session.descriptors_changed.disconnect(try_pick)
                return
            if session.slots[slot].ready:
                session.descriptors_changed.disconnect(try_pick)
                session.set_pick(slot, vertex)

        session.descriptors_changed.connect(try_pick)
        try_pick()
