"""The main window: two viewports, the docks, menus, recent files, screenshots, and a status
bar with progress and Cancel.

The window is the controller: it turns user actions into :class:`~.session.Session` calls and
background jobs (:mod:`.workers`), and session events into scene updates. It holds no
numerics. Docks (:mod:`.docks`) use only the :class:`~.docks.DockHost` API it implements.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Optional

from qtpy.QtCore import QPoint, QSettings, Qt, QTimer
from qtpy.QtGui import QAction, QKeySequence
from qtpy.QtWidgets import (QDockWidget, QFileDialog, QHBoxLayout, QLabel, QMainWindow, QMenu,
                            QMessageBox, QVBoxLayout, QWidget)

from .cache_dialog import install_cache_menu
from .docks import DOCKS
from .examples import install_examples_menu
from .export_menu import install_export_menu
from .help_page import show_about, show_help
from .job_bar import WARNING_MS, JobBar
from .layout import DEFAULT_SIZE, DockLayout
from .recent import RecentFiles
from .session_menu import install_session_menu
from .scene.viewer import Scene, Viewports
from ..core.correspondence import Correspondence, CorrespondenceError
from ..core.distance import defer_kernels
from .session import SLOT_NAMES, Session
from .sources import FileSource, Loaded, MeshSource, ShapeSource, load_source
from .waiting_pick import WaitingPick
from .workers import (PAIR_THREADS, DescriptorRunner, Job, JobKind, ThreadJob, spectrum_job,
                      warm_kernels)

__all__ = ["MainWindow", "MESH_FILTER"]

log = logging.getLogger(__name__)

MESH_FILTER = "Meshes (*.obj *.ply *.off *.stl *.glb *.gltf);;All files (*)"
#: The distance kernels load this long after the first distances are shown (their frame and
#: the docks' redraws are done by then), or after the window is made if no distances came.
KERNELS_AFTER_PICK_MS, KERNELS_AFTER_MS = 1000, 10000


class MainWindow(QMainWindow):
    """The viewer.

    Parameters
    ----------
    session : Session, optional
    settings : QSettings, optional
        Where File → Recent is kept (the user's settings by default).
    docks : sequence of callables, optional
        What to add as docks, in order: each is called with this window (the
        :class:`~.docks.DockHost`) and returns a ``QDockWidget``, usually a
        :class:`~.docks.Dock` class. By default :data:`~.docks.DOCKS`. One that raises is
        reported in the status bar and skipped.

    Notes
    -----
    What a dock may call is :class:`~.docks.DockHost`: :attr:`session`, :meth:`run_job`,
    :meth:`show_error`, :meth:`show_message`, :meth:`put_mesh`, :meth:`start_spectrum`,
    :meth:`view_direction` and :meth:`menu`. Everything else here is the window's own.
    """

    def __init__(self, session: Optional[Session] = None, settings: Optional[QSettings] = None,
                 docks=None):
        super().__init__()
        self.setWindowTitle("wksviewer")
        self._resize_to_screen()
        self.setAcceptDrops(True)
        self.session = session or Session()
        self.settings = settings or QSettings("wksviewer", "wksviewer")
        self.recent = RecentFiles(self.settings)
        self.dock_layout = DockLayout(self, self.settings)
        # a new σ, kind or N recomputes the descriptors in a thread, the latest request winning
        self.descriptor_runner = DescriptorRunner(self.session, parent=self)
        # distances are computed with numpy until the numba kernels are loaded, in a thread,
        # once the first distances are on screen (or a while after the window opened): the
        # first pick does not wait for numba's import and load, nor its compile on a fresh install
        defer_kernels()
        self.kernels_loader = None
        QTimer.singleShot(KERNELS_AFTER_MS, self._load_kernels)
        self.error_dialog: Optional[QMessageBox] = None
        self.last_error: Optional[str] = None
        #: The errors the open error dialog lists (all that came while it was open).
        self.errors: list[str] = []
        self._shown_problem: Optional[str] = None
        self._menus: dict[str, QMenu] = {}

        self._build_central()
        self.scene = Scene(self.viewports, on_pick=self._on_scene_pick)
        self._build_status_bar()
        self._build_actions()
        self._build_menus()
        self.examples_menu = install_examples_menu(self)
        self.export_menu = install_export_menu(self)  # File → Export ▸, screenshots
        self.cache_action = install_cache_menu(self)  # Tools → Spectrum cache…
        # the window hears the session first: the main view's frame is asked for (and drawn)
        # before the docks' redraws in the same turn of the event loop
        self._connect_session()
        self.docks: list[QDockWidget] = []
        self._add_docks(DOCKS if docks is None else docks)
        self._update_titles()
        self._sync_actions()

    # ================================================================ building

    def _build_central(self) -> None:
        central = QWidget(self)
        layout = QVBoxLayout(central)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        titles = QHBoxLayout()
        titles.setContentsMargins(8, 4, 8, 4)
        self.titles = [QLabel(central), QLabel(central)]
        for label in self.titles:
            label.setTextFormat(Qt.RichText)
            label.setAlignment(Qt.AlignCenter)
            titles.addWidget(label, 1)
        layout.addLayout(titles)
        self.viewports = Viewports(central, on_drop=self._on_drop, multi_samples=0)
        # the docks give way before the main view does: at the window's smallest it was a
        # strip of 28 px under docks that kept their own height
        self.viewports.setMinimumSize(320, 200)
        layout.addWidget(self.viewports, 1)
        self.setCentralWidget(central)

    def _build_status_bar(self) -> None:
        self.job_bar = JobBar(self.statusBar(),
                              on_warning=lambda text: self.show_message(text, WARNING_MS))

    def _action(self, text, slot, shortcut=None, checkable=False, tip=None) -> QAction:
        action = QAction(text, self)
        if shortcut:
            action.setShortcut(QKeySequence(shortcut))
            action.setShortcutContext(Qt.WindowShortcut)
        action.setCheckable(checkable)
        if tip:
            action.setStatusTip(tip)
        action.triggered.connect(slot)
        self.addAction(action)  # shortcuts work even when the menu bar is hidden
        return action

    def _build_actions(self) -> None:
        self.open_actions = [
            self._action("Open &A…", lambda: self.open_dialog(0), "Ctrl+O",
                         tip="Open a mesh into the left viewport"),
            self._action("Open &B…", lambda: self.open_dialog(1), "Ctrl+Shift+O",
                         tip="Open a mesh into the right viewport")]
        self.open_dataset_action = self._action(
            "Open &data set…", lambda: self.open_dataset(None), "Ctrl+D",
            tip="List the meshes of a folder or of a `wksviewer batch` output, to open pairs")
        self.reload_action = self._action("&Reload", self.reload, "F5",
                                          tip="Read both files again")
        self.swap_action = self._action("S&wap A and B", self.swap, "X")
        self.correspondence_action = self._action(
            "Load &correspondence…", self.correspondence_dialog,
            tip="A text file, one line per vertex of B: line j holds the vertex of A that "
                "vertex j of B corresponds to (from 0), or -1 for none — the OUT.gt.txt that "
                "`wksviewer perturb` writes")
        self.clear_correspondence_action = self._action(
            "Clear correspondence", lambda: self.session.set_correspondence(None))
        self.screenshot_action = self._action("Save &screenshot…", self.screenshot_dialog,
                                              "Ctrl+P", tip="Save the window as a PNG image")
        self.quit_action = self._action("&Quit", self.close, "Ctrl+Q")
        self.reset_action = self._action("&Reset view", self.scene.reset_view, "R")
        self.link_action = self._action("&Link cameras", self.scene_set_linked, "L",
                                        checkable=True,
                                        tip="Rotate A and B together, or each on its own")
        self.link_action.setChecked(True)
        self.clear_pick_action = self._action("Clear &pick", self.session.clear_pick, "Esc")
        self.paper_action = self._action(
            "Reset to the &paper's parameters", self.reset_to_paper,
            tip="WKS, N = 300 eigenpairs, M = 100 energies, σ = 7 δ, the whole band (Sec. 4)")
        self.restore_layout_action = self._action(
            "Restore default &layout", lambda: self.dock_layout.reset(),
            tip="Every dock back in its place, shown and docked (the layout is kept between "
                "runs otherwise)")
        self.shortcuts_action = self._action("&Shortcuts", self.show_shortcuts, "F1")
        self.help_action = self._action("&What the views show", lambda: show_help(self),
                                        "Shift+F1", tip="A page on each view and dock")
        self.about_action = self._action("&About wksviewer", self.show_about)

    def _build_menus(self) -> None:
        file_menu = self.menu("&File")
        for action in self.open_actions:
            file_menu.addAction(action)
        file_menu.addAction(self.open_dataset_action)
        self.recent_menu = file_menu.addMenu("Open &Recent")
        self.recent_menu.aboutToShow.connect(
            lambda: self.recent.fill(self.recent_menu, self.open_file))
        file_menu.addAction(self.reload_action)
        file_menu.addAction(self.swap_action)
        file_menu.addSeparator()
        file_menu.addAction(self.correspondence_action)
        file_menu.addAction(self.clear_correspondence_action)
        file_menu.addSeparator()
        file_menu.addAction(self.screenshot_action)
        file_menu.addSeparator()
        file_menu.addAction(self.quit_action)
        view = self.menu("&View")
        view.addAction(self.reset_action)
        view.addAction(self.link_action)
        view.addAction(self.clear_pick_action)
        view.addAction(self.paper_action)
        view.addSeparator()
        view.addAction(self.restore_layout_action)
        view.addSeparator()
        self.view_menu = view
        install_session_menu(self)
        help_menu = self.menu("&Help")
        help_menu.addAction(self.help_action)
        help_menu.addAction(self.shortcuts_action)
        help_menu.addAction(self.about_action)

    def menu(self, title: str) -> QMenu:
        """The top-level menu called ``title`` ("File", "View", "Help", …), made if new."""
        key = title.replace("&", "")
        if key not in self._menus:
            menu = QMenu(title, self)
            help_menu = self._menus.get("Help")
            if help_menu is not None:
                self.menuBar().insertMenu(help_menu.menuAction(), menu)
            else:
                self.menuBar().addMenu(menu)
            self._menus[key] = menu
        return self._menus[key]

    def _add_docks(self, factories) -> None:
        problems = []
        for factory in factories:
            try:
                dock = factory(self)
            except Exception as exc:  # noqa: BLE001 - a broken dock must not stop the app
                log.exception("dock %r failed", factory)
                problems.append(f"{getattr(factory, '__name__', factory)}: {exc}")
                continue
            self.dock_layout.add(dock)
            self.view_menu.addAction(dock.toggleViewAction())
            self.docks.append(dock)
        if problems:
            self.statusBar().showMessage("Some docks could not be added: " + "; ".join(problems))
        # once the window is laid out: tabs, sizes, and the layout of the last run
        self.dock_layout.start()

    @property
    def docks_arranged(self) -> bool:
        """The docks have their layout (a moment after the window was made)."""
        return self.dock_layout.arranged

    def resizeEvent(self, event):  # noqa: N802 - Qt's name
        super().resizeEvent(event)
        # the docks' widths can push a window made at a small screen's size past its edge
        # (1024 x 768: the window grew to 1066 px, the right column's buttons off screen);
        # the viewports give way instead. A window the user made that wide is left alone:
        # this only undoes a growth beyond the screen
        screen = self.screen()
        if screen is None or self.isMaximized() or self.isFullScreen():
            return
        room = screen.availableGeometry()
        grown = event.size().width() > event.oldSize().width()  # (-1 before the first size)
        if grown and self.width() > room.width() >= self.minimumSizeHint().width():
            QTimer.singleShot(0, lambda: self.resize(min(self.width(), room.width()),
                                                     self.height()))

    def _resize_to_screen(self) -> None:
        """The default size, or less where the screen is smaller (a saved geometry wins later)."""
        width, height = DEFAULT_SIZE
        screen = self.screen()
        if screen is not None:
            available = screen.availableGeometry()
            width, height = min(width, available.width()), min(height, available.height())
        self.resize(width, height)

    def dock(self, name: str) -> Optional[QDockWidget]:
        """The dock whose object name is ``name`` (for tests and scripts; docks do not call it)."""
        return next((d for d in self.docks if d.objectName() == name), None)

    def raise_dock(self, name: str) -> None:
        """Show the dock whose object name is ``name`` and bring its tab to the front (a
        dock's live view asks for the docks that show it)."""
        dock = self.dock(name)
        if dock is not None:
            dock.show()
            dock.raise_()

    def scene_set_linked(self, linked: bool) -> None:
        self.scene.set_linked(bool(linked))
        self.link_action.setChecked(bool(linked))
        self.scene.reset_view()

    # ================================================================ session → view

    def _connect_session(self) -> None:
        s = self.session
        #: a click on a mesh whose spectrum is being computed, picked once it is in
        self.waiting_pick = WaitingPick(s, self._computing_spectrum)
        s.mesh_changed.connect(self._on_mesh_changed)
        s.spectrum_changed.connect(lambda slot: self._update_titles())
        s.descriptors_changed.connect(self._on_descriptors_changed)
        s.parameters_changed.connect(self._on_parameters_changed)
        s.distances_changed.connect(self._on_distances_changed)
        s.correspondence_changed.connect(self._on_distances_changed)
        s.correspondence_changed.connect(self._sync_actions)
        s.match_changed.connect(self._on_match_changed)

    def _on_mesh_changed(self, slot: int) -> None:
        self.scene.set_mesh(slot, self.session.slots[slot].mesh)
        self._update_titles()
        self._sync_actions()
        self.request_render()

    def _on_descriptors_changed(self) -> None:
        self._update_titles()
        problem = self.session.descriptors_problem
        if problem is not None and problem != self._shown_problem:
            self.show_error(problem)
        self._shown_problem = problem

    def _on_parameters_changed(self, names) -> None:
        if "colormap" in names:
            self.scene.set_colormap(self.session.parameters.colormap)
        if "log_scale" in names:
            self._show_distances()
        if "n_eigenpairs" in names:
            self._start_missing_spectra()
        if names & {"colormap", "log_scale"}:  # others show once they reach the distances
            self.request_render()

    def _on_distances_changed(self) -> None:
        s = self.session
        self._show_distances()
        self.scene.show_pick(s.pick, s.matches, s.true_correspondent())
        self.request_render()
        if self.kernels_loader is None and any(d is not None for d in s.distances):
            QTimer.singleShot(KERNELS_AFTER_PICK_MS, self._load_kernels)

    def _load_kernels(self) -> None:
        if self.kernels_loader is None:
            self.kernels_loader = warm_kernels()

    def _show_distances(self) -> None:
        """The distances on both surfaces, on the session's color scale, with the caption
        that names that scale (one place, so the caption never outlives its scale)."""
        s = self.session
        self.scene.set_log_scale(s.parameters.log_scale)
        self.scene.set_scalar_title(distance_caption(s))
        self.scene.show_distances(s.distances)

    def _on_match_changed(self) -> None:
        s = self.session
        meshes = [slot.mesh for slot in s.slots]
        if s.match is None or not s.match_lines_visible or None in meshes:
            self.scene.hide_match_lines()
        else:
            pairs = s.match.matching
            self.scene.show_match_lines(meshes[0].vertices[pairs.source],
                                        meshes[1].vertices[pairs.target], s.match.colors())
        self.request_render()

    def request_render(self) -> None:
        """One frame of the main view once the current burst of updates is over."""
        self.scene.request_render()

    def _sync_actions(self) -> None:
        """Enable the menu actions that apply to what the session holds."""
        s = self.session
        self.correspondence_action.setEnabled(all(slot.mesh is not None for slot in s.slots))
        self.clear_correspondence_action.setEnabled(s.correspondence is not None)
        self.swap_action.setEnabled(any(slot.mesh is not None for slot in s.slots))
        self.reload_action.setEnabled(any(slot.path for slot in s.slots))

    def _update_titles(self) -> None:
        for slot, label in enumerate(self.titles):
            current = self.session.slots[slot]
            name = SLOT_NAMES[slot]
            if current.mesh is None:
                label.setText(f"<b>{name}</b> &nbsp;<span style='color:gray'>drop a mesh here "
                              f"or File → Open {name}…</span>")
                continue
            state = ""
            if current.spectrum is None:
                state = " &nbsp;<span style='color:#c08000'>(no spectrum yet)</span>"
            label.setText(f"<b>{name}</b> &nbsp;{_escape(current.mesh.name)} &nbsp;·&nbsp; "
                          f"{current.mesh.n_vertices:,} vertices{state}")

    # ================================================================ files and jobs

    def open_dialog(self, slot: int) -> None:
        recent = self.recent.paths()
        start = self.session.slots[slot].path or (recent[0] if recent else "")
        path, _ = QFileDialog.getOpenFileName(self, f"Open mesh {SLOT_NAMES[slot]}",
                                              str(Path(start).parent) if start else "",
                                              MESH_FILTER)
        if path:
            self.open_file(slot, path)

    def open_dataset(self, folder: Optional[str] = None) -> bool:
        """List ``folder`` (asked for when None) in the Data set dock."""
        dock = self.dock("datasets")
        if dock is None:
            self.show_error("this window has no Data set dock")
            return False
        if folder is None:
            dock.open_dialog()
            return dock.dataset is not None
        return dock.open_folder(folder)

    def open_paths(self, paths) -> None:
        """Open one or two files into A (and B): what the command line does."""
        for slot, path in enumerate(list(paths)[:2]):
            self.open_file(slot, str(path))

    def open_file(self, slot: int, path: str) -> Optional[Job]:
        """Read the mesh file ``path`` into ``slot`` (see :meth:`put_mesh`)."""
        return self.put_mesh(slot, FileSource(str(path)))

    def put_mesh(self, slot: int, source: Optional[MeshSource]) -> Optional[Job]:
        """Put the mesh of ``source`` into ``slot`` and start its spectrum: the one way in for a
        file, drag and drop, Open Recent, the command line, an example and a perturbed copy.

        The source is read in the background (a shape made in code goes in at once; None
        empties the slot); a read still running for this slot is cancelled first. On failure
        the slot keeps what it had and the error is shown. Returns the read's job, if any.
        """
        for job in self.jobs:
            if job.kind is JobKind.LOAD and job.slot == slot:
                job.cancel()
        if source is None:
            self.session.set_mesh(slot, None)
            return None
        if isinstance(source, ShapeSource):
            self._install(slot, Loaded(source, source.mesh))
            return None
        job = ThreadJob(f"{SLOT_NAMES[slot]}: {source.label}",
                        lambda progress, cancel: load_source(source, progress, cancel),
                        JobKind.LOAD, slot, parent=self)
        job.succeeded.connect(lambda loaded, slot=slot: self._install(slot, loaded))
        job.failed.connect(self.show_error)
        return self.run_job(job)

    def _install(self, slot: int, loaded: Loaded) -> None:
        s = self.session
        old = s.slots[slot].mesh
        carried = s.carried_parameters()
        if loaded.perturbation is not None:
            try:
                s.set_perturbed(slot, loaded.mesh, loaded.source, loaded.source.source,
                                loaded.perturbation)
            except ValueError as exc:
                self.show_message(f"Perturb: {exc}", 8000)
                return
        else:
            s.set_mesh(slot, loaded.mesh, loaded.source)
        if isinstance(loaded.source, FileSource):
            self.recent.add(loaded.source.path)
        if loaded.mesh.notes:
            self.show_message(f"{loaded.mesh.name}: " + "; ".join(loaded.mesh.notes), 8000)
        elif carried and (old is None or old.hash != loaded.mesh.hash):
            self.show_message(f"{carried} kept for the new pair (View → Reset to the paper's "
                              "parameters)", 10000)
        self.start_spectrum(slot)

    def start_spectrum(self, slot: int, paired: bool = False) -> Optional[Job]:
        """Compute the spectrum of the mesh in ``slot`` in the background (or return the job
        already computing it). Beside another mesh's spectrum (running, about to start:
        ``paired``, or to follow a read still running for the other slot), its solver process
        takes :data:`~.workers.PAIR_THREADS` BLAS threads."""
        mesh = self.session.slots[slot].mesh
        if mesh is None:
            return None
        k = self.session.parameters.n_eigenpairs
        for job in self.jobs:
            if job.kind is JobKind.SPECTRUM and job.mesh_hash == mesh.hash and job.running:
                if job.k == k:
                    return job  # the same mesh in both slots: one job fills both
                job.cancel()
        paired = paired or any(
            job.running and (job.kind is JobKind.SPECTRUM and job.mesh_hash != mesh.hash
                             or job.kind is JobKind.LOAD and job.slot != slot)
            for job in self.jobs)
        job = spectrum_job(mesh, k, f"{SLOT_NAMES[slot]}: spectrum of {mesh.name} ({k} "
                                    "eigenpairs)", slot=slot, parent=self,
                           threads=PAIR_THREADS if paired else None)
        job.succeeded.connect(self._on_spectrum)
        job.failed.connect(self.show_error)
        job.cancelled.connect(lambda mesh=mesh, k=k: self._on_spectrum_cancelled(mesh, k))
        # a click that waits for this spectrum waits no more when it does not come
        for ended in (job.failed, job.cancelled):
            ended.connect(lambda *_, mesh=mesh: self.waiting_pick.drop(mesh))
        return self.run_job(job)

    def _on_spectrum_cancelled(self, mesh, k: int) -> None:
        """A spectrum of ``k`` eigenpairs was cancelled. If N asks for more than the slots
        have, N goes back to what is in use, so the N box never shows a value the descriptors
        do not use (unless another job for this mesh replaced the cancelled one)."""
        if self._computing(mesh):
            return
        s = self.session
        held = [slot.full_spectrum.k for slot in s.slots if slot.full_spectrum is not None]
        if held and s.parameters.n_eigenpairs > max(held) and \
                any(slot.mesh is not None and slot.mesh.hash == mesh.hash for slot in s.slots):
            s.set_parameters(n_eigenpairs=max(held))
        # what is missing now, whichever job's cancel came last (both: both named)
        missing = [f"{SLOT_NAMES[i]} ({current.mesh.name})" for i, current in enumerate(s.slots)
                   if current.full_spectrum is None and current.mesh is not None
                   and not self._computing_spectrum(i)]
        if missing:
            text = (f"{' and '.join(missing)}: spectr{'a' if len(missing) > 1 else 'um'} "
                    "cancelled; Reload (F5) computes "
                    f"{'them' if len(missing) > 1 else 'it'} again")
        else:
            text = f"{mesh.name}: {k} eigenpairs cancelled"
        if held and k > s.parameters.n_eigenpairs:
            text += f"; N is back to {s.parameters.n_eigenpairs}, the eigenpairs there are"
        self.show_message(text, 8000)

    def _on_spectrum(self, spectrum) -> None:
        # by content, not by slot: the user may have swapped A and B meanwhile
        for slot, current in enumerate(self.session.slots):
            if current.mesh is not None and current.mesh.hash == spectrum.mesh_hash:
                self.session.set_spectrum(slot, spectrum)
                notes = [f"{current.mesh.name}: {spectrum.k} eigenpairs"]
                if spectrum.n_components > 1:
                    notes.append(f"{spectrum.n_components} connected components")
                self.show_message(", ".join(notes), 6000)

    def _start_missing_spectra(self) -> None:
        needed = [slot for slot in (0, 1) if self.session.needs_spectrum(slot)]
        # two meshes: both spectra at once, one thread each (see workers.PAIR_THREADS)
        paired = len({self.session.slots[slot].mesh.hash for slot in needed}) > 1
        for slot in needed:
            self.start_spectrum(slot, paired)

    @property
    def jobs(self) -> list[Job]:
        """The jobs running (or just finished and not yet released)."""
        return self.job_bar.jobs

    def run_job(self, job: Job, text: Optional[str] = None) -> Job:
        """Run ``job`` with the status bar's progress and Cancel (``text``, if given, becomes
        its label there); its warnings reach the status bar; once finished it is released."""
        return self.job_bar.run(job, text)

    def cancel_jobs(self) -> None:
        """Cancel every running job; what is on screen stays."""
        self.job_bar.cancel_all()

    def reset_to_paper(self) -> None:
        """View → Reset to the paper's parameters."""
        changed = self.session.reset_to_paper()
        self.show_message("the paper's parameters: WKS, N = 300, M = 100, σ = 7 δ, the whole "
                          "band" + ("" if changed else " (already in use)"))

    def reload(self) -> None:
        """Read both files again (and recompute what changed); a mesh made in the session (a
        perturbed copy, a shape) gets the spectrum it lacks (a cancelled one)."""
        for slot, current in enumerate(self.session.slots):
            if current.path:  # a file, or a perturbed copy read from one
                self.put_mesh(slot, current.source)
        for slot, current in enumerate(self.session.slots):
            if not current.path and self.session.needs_spectrum(slot) and \
                    not self._computing_spectrum(slot):
                self.start_spectrum(slot)

    def swap(self) -> None:
        self.session.swap()

    def correspondence_dialog(self) -> None:
        # the one convention of the project, the one `wksviewer perturb` writes as OUT.gt.txt
        path, _ = QFileDialog.getOpenFileName(self, "Load correspondence (line j: the vertex of "
                                              "A that vertex j of B is, from 0; -1 for none)", "",
                                              "Text (*.txt *.csv *.vts *.map);;All files (*)")
        if path:
            self.load_correspondence_file(path)

    def load_correspondence_file(self, path: str, slot: int = 1) -> bool:
        """Read a ground-truth file whose line j is vertex j of the mesh in ``slot`` (B; A
        for a file that was loaded for B before a swap) and make it the session's."""
        listed, other = (self.session.slots[i].mesh for i in (slot, 1 - slot))
        if listed is None or other is None:
            self.show_error(f"{path}: open both meshes before their correspondence")
            return False
        try:
            truth = Correspondence.read(path, other.n_vertices, listed.n_vertices)
        except CorrespondenceError as exc:
            self.show_error(str(exc))
            return False
        self.session.set_correspondence(truth, path, slot)
        self.statusBar().showMessage(f"correspondence from {Path(path).name}", 5000)
        return True

    def _on_drop(self, paths, slot: int) -> None:
        if len(paths) >= 2:
            self.open_paths(paths)
        else:
            self.open_file(slot, paths[0])

    def dragEnterEvent(self, event):  # noqa: N802 - drops on the titles and docks
        if event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dropEvent(self, event):  # noqa: N802
        paths = [u.toLocalFile() for u in event.mimeData().urls() if u.isLocalFile()]
        if paths:
            x = event.position().x() if hasattr(event, "position") else event.pos().x()
            central = self.centralWidget()
            local = central.mapFrom(self, QPoint(int(x), 0)).x()
            self._on_drop(paths, 0 if local < central.width() / 2 else 1)
            event.acceptProposedAction()

    # ================================================================ pick, errors, pictures

    def _on_scene_pick(self, slot: int, vertex: int) -> None:
        message = self.waiting_pick.request(slot, vertex)
        if message is not None:
            self.show_message(message, 8000)

    def _computing_spectrum(self, slot: int) -> bool:
        mesh = self.session.slots[slot].mesh
        return mesh is not None and self._computing(mesh)

    def _computing(self, mesh) -> bool:
        """A spectrum job for ``mesh`` is running."""
        return any(job.kind is JobKind.SPECTRUM and job.mesh_hash == mesh.hash and job.running
                   for job in self.jobs)

    def show_message(self, text: str, timeout_ms: int = 5000) -> None:
        """A passing note in the status bar."""
        self.statusBar().showMessage(text, timeout_ms)

    def view_direction(self):
        """(position, focal point, view up) of A's camera (in linked mode both share it)."""
        camera = self.scene.renderers[0].GetActiveCamera()
        return camera.GetPosition(), camera.GetFocalPoint(), camera.GetViewUp()

    def show_error(self, text: str) -> None:
        """Plain words in the status bar and in a (non-blocking) dialog. Errors that come
        while the dialog is open are added to it (two bad files on the command line: both),
        never put in place of the first."""
        self.last_error = text
        box = self.error_dialog
        if box is None or not box.isVisible():
            self.errors = []
            box = QMessageBox(QMessageBox.Warning, "wksviewer", "", QMessageBox.Ok, self)
            box.setWindowModality(Qt.WindowModal)
            box.finished.connect(lambda _result: self.errors.clear())
            self.error_dialog = box
        if text not in self.errors:
            self.errors.append(text)
        if len(self.errors) == 1:
            box.setText(text)
            self.statusBar().showMessage(text, 15000)
        else:
            box.setText(f"{len(self.errors)} problems:\n\n" + "\n\n".join(self.errors))
            self.statusBar().showMessage(f"{text} (and {len(self.errors) - 1} more: see the "
                                         "dialog)", 15000)
        box.open()

    def save_screenshot(self, path: str, target: str = "window", scale: int = 1) -> bool:
        """A PNG of the window (or viewport "A"/"B") at ``scale`` × its size (written atomically)."""
        path = str(path) if str(path).lower().endswith(".png") else f"{path}.png"
        return self.export_menu.save_screenshot(path, target, scale)

    def screenshot_dialog(self) -> None:
        self.export_menu.screenshot_dialog("window")

    def shortcut_table(self) -> list[tuple[str, str]]:
        """(keys, what) for every action with a shortcut — the Help → Shortcuts list."""
        rows = []
        for action in self.actions():
            keys = action.shortcut().toString(QKeySequence.NativeText)
            if keys:
                rows.append((keys, action.text().replace("&", "")))
        rows += [("left click", "pick the vertex under the cursor"),
                 ("left drag", "rotate"), ("right drag / wheel", "zoom"),
                 ("middle drag, Shift + left drag", "pan")]
        return rows

    def show_shortcuts(self) -> None:
        rows = "".join(f"<tr><td><b>{_escape(k)}</b></td><td>&nbsp;&nbsp;{_escape(t)}</td></tr>"
                       for k, t in self.shortcut_table())
        box = QMessageBox(QMessageBox.Information, "Shortcuts", f"<table>{rows}</table>",
                          QMessageBox.Ok, self)
        box.setTextFormat(Qt.RichText)
        box.open()
        self.shortcuts_dialog = box

    def show_about(self) -> None:
        show_about(self)

    def closeEvent(self, event):  # noqa: N802
        self.dock_layout.save()
        for job in list(self.jobs):
            job.cancel()
        for dock in self.docks:
            teardown = getattr(dock, "teardown", None)
            if teardown is not None:
                teardown()
            if dock.isFloating():  # a window of its own: it goes with this one (its place saved)
                dock.hide()
        self.viewports.close()
        super().closeEvent(event)


def distance_caption(session) -> str:
    """The colorbar's caption: which distance, and on which color scale."""
    metric = "eq. (11)" if session.parameters.kind == "wks" else "L2"
    scale = "log scale" if session.parameters.log_scale else "linear scale"
    return f"{session.kind_name} distance, {metric}\n{scale}"


def _escape(text: str) -> str:
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;"))
