"""The main window: two viewports, the Steer and Pick docks, menus, and a status bar with
progress and Cancel.

The window is the controller: it turns user actions into :class:`~.state.Session` calls and
background jobs (:mod:`.workers`), and session events into scene and widget updates. It holds
no numerics.
"""

from __future__ import annotations

import importlib
import logging
import pkgutil
from pathlib import Path
from typing import Optional

import numpy as np
from qtpy.QtCore import QPoint, QSettings, Qt, QTimer
from qtpy.QtGui import QAction, QImage, QKeySequence, QPainter, QPixmap
from qtpy.QtWidgets import (QCheckBox, QComboBox, QDockWidget, QFileDialog, QFormLayout,
                            QHBoxLayout, QLabel, QMainWindow, QMenu, QMessageBox, QProgressBar,
                            QPushButton, QSpinBox, QVBoxLayout, QWidget)
from pyvistaqt import QtInteractor
from superqt import QDoubleRangeSlider, QLabeledSlider
from superqt.utils import qthrottled

from ..core.descriptors import DESCRIPTOR_KINDS, DESCRIPTOR_NAMES
from .docks import DOCK_FACTORIES
from .scene import Scene
from .state import (COLORMAPS, SLOT_NAMES, GroundTruthError, Session, load_correspondence)
from .workers import Job, load_job, spectrum_job

__all__ = ["MainWindow", "MESH_FILTER", "RECENT_LIMIT"]

log = logging.getLogger(__name__)

MESH_FILTER = "Meshes (*.obj *.ply *.off *.stl *.glb *.gltf);;All files (*)"
RECENT_LIMIT = 8
#: Throttle of the slider slots (ms): σ recomputes descriptors, band and k only distances.
SIGMA_THROTTLE_MS = 150
DISTANCE_THROTTLE_MS = 40


class Viewports(QtInteractor):
    """The render widget; files dropped on its left half go to A, on its right half to B."""

    def __init__(self, parent=None, on_drop=None):
        super().__init__(parent, shape=(1, 2), border=False, auto_update=False,
                         multi_samples=4)
        self.on_drop = on_drop
        self.setAcceptDrops(True)

    def dragEnterEvent(self, event):  # noqa: N802 - Qt's name
        if event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dragMoveEvent(self, event):  # noqa: N802
        if event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dropEvent(self, event):  # noqa: N802
        paths = [u.toLocalFile() for u in event.mimeData().urls() if u.isLocalFile()]
        if paths and self.on_drop is not None:
            x = event.position().x() if hasattr(event, "position") else event.pos().x()
            self.on_drop(paths, 0 if x < self.width() / 2 else 1)
            event.acceptProposedAction()


class MainWindow(QMainWindow):
    """The viewer.

    Parameters
    ----------
    session : Session, optional
    settings : QSettings, optional
        Where File → Recent is kept (the user's settings by default).
    dock_factories : list of callables, optional
        The extra docks to add; by default every module of :mod:`wksviewer.app.panels` is
        imported and :data:`~.docks.DOCK_FACTORIES` is used.
    """

    def __init__(self, session: Optional[Session] = None, settings: Optional[QSettings] = None,
                 dock_factories=None):
        super().__init__()
        self.setWindowTitle("wksviewer")
        self.resize(1400, 820)
        self.setAcceptDrops(True)
        self.session = session or Session()
        self.settings = settings or QSettings("wksviewer", "wksviewer")
        self.jobs: list[Job] = []
        self.error_dialog: Optional[QMessageBox] = None
        self.last_error: Optional[str] = None
        self._updating_widgets = False
        self._render_timer = QTimer(self, singleShot=True, interval=0)
        self._render_timer.timeout.connect(self._render_now)
        self._menus: dict[str, QMenu] = {}

        self._build_central()
        self.scene = Scene(self.viewports, on_pick=self._on_scene_pick,
                           request_render=self.request_render)
        self._build_status_bar()
        self._build_actions()
        self._build_menus()
        self.docks: list[QDockWidget] = []
        self._add_dock(self._make_steer_dock())
        self._add_dock(self._make_pick_dock())
        self._add_extension_docks(dock_factories)
        self._connect_session()
        self._update_titles()
        self._update_info()
        self._sync_widgets()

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
        self.viewports = Viewports(central, on_drop=self._on_drop)
        layout.addWidget(self.viewports, 1)
        self.setCentralWidget(central)

    def _build_status_bar(self) -> None:
        bar = self.statusBar()
        self.progress_bar = QProgressBar(self)
        self.progress_bar.setRange(0, 1000)
        self.progress_bar.setFixedWidth(220)
        self.progress_bar.setTextVisible(True)
        self.progress_label = QLabel(self)
        self.cancel_button = QPushButton("Cancel", self)
        self.cancel_button.setToolTip("Stop the running computations (Esc stops nothing else)")
        self.cancel_button.clicked.connect(self.cancel_jobs)
        for widget in (self.progress_label, self.progress_bar, self.cancel_button):
            bar.addPermanentWidget(widget)
            widget.setVisible(False)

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
        self.shortcuts_action = self._action("&Shortcuts", self.show_shortcuts, "F1")
        self.about_action = self._action("&About wksviewer", self.show_about)

    def _build_menus(self) -> None:
        file_menu = self.menu("&File")
        for action in self.open_actions:
            file_menu.addAction(action)
        self.recent_menu = file_menu.addMenu("Open &Recent")
        self.recent_menu.aboutToShow.connect(self._fill_recent_menu)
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
        view.addSeparator()
        self.view_menu = view
        help_menu = self.menu("&Help")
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

    def _add_dock(self, dock: QDockWidget) -> None:
        area = {"left": Qt.LeftDockWidgetArea, "bottom": Qt.BottomDockWidgetArea,
                "top": Qt.TopDockWidgetArea}.get(str(dock.property("dock_area") or "right"),
                                                 Qt.RightDockWidgetArea)
        self.addDockWidget(area, dock)
        self.view_menu.addAction(dock.toggleViewAction())
        self.docks.append(dock)

    def _add_extension_docks(self, factories=None) -> None:
        """Import the modules of :mod:`wksviewer.app.panels` (they register factories), then
        add every dock of :data:`~.docks.DOCK_FACTORIES` (or of ``factories``)."""
        problems = []
        if factories is None:
            from . import panels

            for info in pkgutil.iter_modules(panels.__path__):
                try:
                    importlib.import_module(f"{panels.__name__}.{info.name}")
                except Exception as exc:  # noqa: BLE001 - a broken panel must not stop the app
                    log.exception("panel module %s failed to import", info.name)
                    problems.append(f"{info.name}: {exc}")
            factories = DOCK_FACTORIES
        for factory in list(factories):
            try:
                dock = factory(self)
            except Exception as exc:  # noqa: BLE001
                log.exception("dock factory %r failed", factory)
                problems.append(f"{getattr(factory, '__name__', factory)}: {exc}")
                continue
            self._add_dock(dock)
        if problems:
            self.statusBar().showMessage("Some panels could not be added: " + "; ".join(problems))

    # ---------------------------------------------------------------- Steer dock

    def _make_steer_dock(self) -> QDockWidget:
        dock = QDockWidget("Steer", self)
        dock.setObjectName("steer")
        body = QWidget(dock)
        form = QFormLayout(body)
        p = self.session.parameters

        self.kind_box = QComboBox(body)
        for kind in DESCRIPTOR_KINDS:
            self.kind_box.addItem(DESCRIPTOR_NAMES[kind], kind)
        self.kind_box.setToolTip("WKS: eq. (10), distance eq. (11). HKS: eqs. (2–3), L2 distance.")
        self.kind_box.currentIndexChanged.connect(
            lambda _: self._set(kind=self.kind_box.currentData(), band=None))
        form.addRow("Descriptor", self.kind_box)

        self.band_label = QLabel("Energy band (log E)", body)
        self.band_slider = QDoubleRangeSlider(Qt.Horizontal, body)
        self.band_slider.setToolTip("The energies (or times) eq. (11) sums over")
        self.band_value = QLabel(body)
        self.band_slider.valueChanged.connect(self._show_band)
        self._throttled_band = qthrottled(self._apply_band, timeout=DISTANCE_THROTTLE_MS,
                                          parent=self)
        self.band_slider.valueChanged.connect(self._on_band_moved)
        form.addRow(self.band_label)
        form.addRow(self.band_slider)
        form.addRow(self.band_value)

        self.sigma_slider = QLabeledSlider(Qt.Horizontal, body)
        self.sigma_slider.setRange(1, 20)
        self.sigma_slider.setValue(int(p.variance))
        self.sigma_slider.setToolTip("σ of the log-normal energy filters, in multiples of δ "
                                     "(paper: 7)")
        self._throttled_sigma = qthrottled(lambda v: self._set(variance=float(v)),
                                           timeout=SIGMA_THROTTLE_MS, parent=self)
        self.sigma_slider.valueChanged.connect(self._on_sigma_moved)
        form.addRow("σ / δ", self.sigma_slider)

        self.k_slider = QLabeledSlider(Qt.Horizontal, body)
        self.k_slider.setRange(1, 200)
        self.k_slider.setValue(p.n_matches)
        self.k_slider.setToolTip("How many best matches get a line")
        self._throttled_k = qthrottled(lambda v: self._set(n_matches=int(v)),
                                       timeout=DISTANCE_THROTTLE_MS, parent=self)
        self.k_slider.valueChanged.connect(self._on_k_moved)
        form.addRow("Matches k", self.k_slider)

        self.scale_box = QComboBox(body)
        self.scale_box.addItem("log", True)
        self.scale_box.addItem("linear", False)
        self.scale_box.currentIndexChanged.connect(
            lambda _: self._set(log_scale=self.scale_box.currentData()))
        form.addRow("Color scale", self.scale_box)

        self.colormap_box = QComboBox(body)
        for name in COLORMAPS:
            self.colormap_box.addItem(name)
        self.colormap_box.currentTextChanged.connect(lambda name: self._set(colormap=name))
        form.addRow("Colormap", self.colormap_box)

        self.eigenpairs_box = QSpinBox(body)
        self.eigenpairs_box.setRange(10, 1000)
        self.eigenpairs_box.setSingleStep(50)
        self.eigenpairs_box.setValue(p.n_eigenpairs)
        self.eigenpairs_box.setKeyboardTracking(False)
        self.eigenpairs_box.setToolTip("N, the eigenpairs the descriptors use (paper: 300). "
                                       "More than were computed starts a new spectrum in the "
                                       "background; fewer reuses the one there is.")
        self.eigenpairs_box.valueChanged.connect(lambda v: self._set(n_eigenpairs=int(v)))
        form.addRow("Eigenpairs N", self.eigenpairs_box)

        self.vertex_order_box = QCheckBox("vertex i of A is vertex i of B", body)
        self.vertex_order_box.setChecked(p.vertex_order)
        self.vertex_order_box.setToolTip("Show the true correspondent (the meshes are poses "
                                         "with one vertex order)")
        self.vertex_order_box.toggled.connect(lambda on: self._set(vertex_order=bool(on)))
        form.addRow("Ground truth", self.vertex_order_box)
        dock.setWidget(body)
        return dock

    def _make_pick_dock(self) -> QDockWidget:
        dock = QDockWidget("Pick", self)
        dock.setObjectName("pick")
        self.info_label = QLabel(dock)
        self.info_label.setTextFormat(Qt.RichText)
        self.info_label.setTextInteractionFlags(Qt.TextSelectableByMouse)
        self.info_label.setAlignment(Qt.AlignTop | Qt.AlignLeft)
        self.info_label.setWordWrap(True)
        self.info_label.setMargin(6)
        self.info_label.setMinimumWidth(260)
        dock.setWidget(self.info_label)
        return dock

    # ---------------------------------------------------------------- slider slots

    def _set(self, **changes) -> None:
        if self._updating_widgets:
            return
        try:
            self.session.set_parameters(**changes)
        except ValueError as exc:
            self.show_error(str(exc))

    def _show_band(self, value) -> None:
        d = self.session.descriptors
        if d is None:
            self.band_value.setText("")
            return
        start, stop = d.band_columns(float(value[0]), float(value[1]))
        self.band_value.setText(f"{value[0]:.2f} … {value[1]:.2f}  ({stop - start} of "
                                f"{d.axis.shape[0]} samples)")

    def _on_band_moved(self, value) -> None:
        if not self._updating_widgets:
            self._throttled_band(tuple(value))

    def _on_sigma_moved(self, value) -> None:
        if not self._updating_widgets:
            self._throttled_sigma(value)

    def _on_k_moved(self, value) -> None:
        if not self._updating_widgets:
            self._throttled_k(value)

    def _apply_band(self, value) -> None:
        d = self.session.descriptors
        if d is None:
            return
        low, high = float(value[0]), float(value[1])
        step = 0.5 * float(d.axis[1] - d.axis[0]) if d.axis.shape[0] > 1 else 0.0
        whole = low <= d.axis[0] + step and high >= d.axis[-1] - step
        self._set(band=None if whole else (low, high))

    def scene_set_linked(self, linked: bool) -> None:
        self.scene.set_linked(bool(linked))
        self.link_action.setChecked(bool(linked))
        self.scene.reset_view()

    # ================================================================ session → view

    def _connect_session(self) -> None:
        s = self.session
        s.mesh_changed.connect(self._on_mesh_changed)
        s.spectrum_changed.connect(lambda slot: self._update_titles())
        s.descriptors_changed.connect(self._on_descriptors_changed)
        s.parameters_changed.connect(self._on_parameters_changed)
        s.distances_changed.connect(self._on_distances_changed)
        s.correspondence_changed.connect(self._on_distances_changed)

    def _on_mesh_changed(self, slot: int) -> None:
        self.scene.set_mesh(slot, self.session.slots[slot].mesh)
        self._update_titles()
        self._sync_widgets()
        self.request_render()

    def _on_descriptors_changed(self) -> None:
        self._sync_widgets()
        self._update_titles()

    def _on_parameters_changed(self, names) -> None:
        if "colormap" in names:
            self.scene.set_colormap(self.session.parameters.colormap)
        if "log_scale" in names:
            self.scene.set_log_scale(self.session.parameters.log_scale)
            self.scene.show_distances(self.session.distances)
        if "n_eigenpairs" in names:
            self._start_missing_spectra()
        self._sync_widgets()
        self.request_render()

    def _on_distances_changed(self) -> None:
        s = self.session
        self.scene.set_log_scale(s.parameters.log_scale)
        metric = "eq. (11)" if s.parameters.kind == "wks" else "L2"
        scale = "log scale" if s.parameters.log_scale else "linear"
        self.scene.set_scalar_title(f"{s.kind_name} distance, {metric}\n{scale}")
        self.scene.show_distances(s.distances)
        self.scene.show_pick(s.pick, s.matches, s.true_correspondent())
        self._update_info()
        self.request_render()

    def request_render(self) -> None:
        """Render once the current burst of updates is over (one frame, not one per change)."""
        self._render_timer.start()

    def _render_now(self) -> None:
        self.scene.render()

    def _sync_widgets(self) -> None:
        """Put the session's parameters into the widgets without feeding them back."""
        s, p = self.session, self.session.parameters
        self._updating_widgets = True
        try:
            self.kind_box.setCurrentIndex(DESCRIPTOR_KINDS.index(p.kind))
            self.sigma_slider.setValue(int(round(p.variance)))
            self.sigma_slider.setEnabled(p.kind == "wks")
            self.k_slider.setValue(p.n_matches)
            self.scale_box.setCurrentIndex(0 if p.log_scale else 1)
            self.colormap_box.setCurrentText(p.colormap)
            self.eigenpairs_box.setValue(p.n_eigenpairs)
            applies = s.vertex_order_applies()
            self.vertex_order_box.setEnabled(applies)
            self.vertex_order_box.setChecked(p.vertex_order)
            d = s.descriptors
            self.band_label.setText("Energy band (log E)" if p.kind == "wks"
                                    else "Time band (log t)")
            self.band_slider.setEnabled(d is not None)
            if d is not None:
                low, high = float(d.axis[0]), float(d.axis[-1])
                self.band_slider.setRange(low, high)
                if d.axis.shape[0] > 1:
                    self.band_slider.setSingleStep(float(d.axis[1] - d.axis[0]))
                band = p.band or (low, high)
                self.band_slider.setValue((max(low, band[0]), min(high, band[1])))
            self._show_band(self.band_slider.value())
            has_both = all(slot.mesh is not None for slot in s.slots)
            self.correspondence_action.setEnabled(has_both)
            self.clear_correspondence_action.setEnabled(s.correspondence is not None)
            self.swap_action.setEnabled(any(slot.mesh is not None for slot in s.slots))
            self.reload_action.setEnabled(any(slot.path for slot in s.slots))
        finally:
            self._updating_widgets = False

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

    def _update_info(self) -> None:
        s = self.session
        info = s.summary()
        lines = []
        if info["pick"] is None:
            ready = [SLOT_NAMES[i] for i, slot in enumerate(s.slots) if slot.ready]
            if ready:
                lines.append("Click a vertex (a left click without dragging).")
            else:
                lines.append("Open a mesh; once its spectrum is there, click a vertex.")
        else:
            pick = info["pick"]
            x, y, z = info["position"]
            lines.append(f"<b>Picked</b>: {SLOT_NAMES[pick.slot]}, vertex {pick.vertex}")
            lines.append(f"at ({x:.4g}, {y:.4g}, {z:.4g})")
            if info["best"] is not None:
                other = SLOT_NAMES[1 - pick.slot]
                lines.append(f"<b>Best match</b>: {other}, vertex {info['best']} "
                             f"(distance {info['best_distance']:.4g})")
                k = s.matches.indices.size
                lines.append(f"{k} match line{'s' if k != 1 else ''}: blue = best "
                             f"({s.matches.distances[0]:.3g}) … red = k-th "
                             f"({s.matches.distances[-1]:.3g}); white = best match")
            if info["true"] is not None:
                how = ("file" if s.correspondence_path else "ground truth"
                       if s.correspondence is not None else "vertex order")
                text = f"<b>True correspondent</b> ({how}): vertex {info['true']}"
                if info["true_rank"] is not None:
                    n = s.distances[s.matches.target].shape[0]
                    text += (f", rank {info['true_rank']:,} of {n:,} "
                             f"(distance {info['true_distance']:.4g})")
                lines.append(text)
            lines.append("<span style='color:gray'>markers: magenta = pick, white = best "
                         "match, green = true correspondent</span>")
        d = s.descriptors
        if d is not None:
            start, stop = s.band_columns
            lines.append("")
            text = (f"{s.kind_name}: {d.axis.shape[0]} samples, band {d.axis[start]:.2f} … "
                    f"{d.axis[stop - 1]:.2f} ({stop - start} used)")
            if d.sigma is not None:
                text += f", σ = {s.parameters.variance:g} δ = {d.sigma:.3g}"
            lines.append(text)
        for i, slot in enumerate(s.slots):
            if slot.spectrum is not None:
                sp = slot.spectrum
                comps = f", {sp.n_components} components" if sp.n_components > 1 else ""
                lines.append(f"{SLOT_NAMES[i]}: {sp.k} eigenpairs, λ₁ = {sp.evals[0]:.4g}, "
                             f"λ_N = {sp.evals[-1]:.4g}{comps}")
        self.info_label.setText("<br>".join(lines))

    # ================================================================ files and jobs

    def open_dialog(self, slot: int) -> None:
        start = self.session.slots[slot].path or str(self._recent()[0] if self._recent() else "")
        path, _ = QFileDialog.getOpenFileName(self, f"Open mesh {SLOT_NAMES[slot]}",
                                              str(Path(start).parent) if start else "",
                                              MESH_FILTER)
        if path:
            self.open_file(slot, path)

    def open_paths(self, paths) -> None:
        """Open one or two files into A (and B): what the command line does."""
        for slot, path in enumerate(list(paths)[:2]):
            self.open_file(slot, str(path))

    def open_file(self, slot: int, path: str) -> Job:
        """Load ``path`` into ``slot`` in the background, then compute its spectrum.

        On failure the slot keeps what it had and the error is shown.
        """
        for job in list(self.jobs):
            if getattr(job, "slot", None) == slot and getattr(job, "stage", "") == "load":
                job.cancel()
        job = load_job(str(path), parent=self)
        job.slot, job.stage = slot, "load"
        job.succeeded.connect(lambda mesh, slot=slot, path=str(path):
                              self._on_loaded(slot, path, mesh))
        job.failed.connect(self.show_error)
        self.run_job(job, f"{SLOT_NAMES[slot]}: reading {Path(path).name}")
        return job

    def _on_loaded(self, slot: int, path: str, mesh) -> None:
        self.session.set_mesh(slot, mesh, path)
        self._add_recent(path)
        if mesh.notes:
            self.statusBar().showMessage(f"{mesh.name}: " + "; ".join(mesh.notes), 8000)
        self.start_spectrum(slot)

    def start_spectrum(self, slot: int) -> Optional[Job]:
        """Compute the spectrum of the mesh in ``slot`` in the background."""
        mesh = self.session.slots[slot].mesh
        if mesh is None:
            return None
        k = self.session.parameters.n_eigenpairs
        for job in list(self.jobs):
            if getattr(job, "mesh_hash", None) == mesh.hash and job.running:
                if job.k == k:
                    return job  # the same mesh in both slots: one job fills both
                job.cancel()
        job = spectrum_job(mesh, k, label=f"{mesh.name}", parent=self)
        job.mesh_hash, job.stage, job.k = mesh.hash, "spectrum", k
        job.succeeded.connect(self._on_spectrum)
        job.failed.connect(self.show_error)
        job.cancelled.connect(lambda name=mesh.name: self.statusBar().showMessage(
            f"{name}: spectrum cancelled; Reload (F5) computes it again", 8000))
        self.run_job(job, f"{SLOT_NAMES[slot]}: spectrum of {mesh.name} ({k} eigenpairs)")
        return job

    def _on_spectrum(self, spectrum) -> None:
        # by content, not by slot: the user may have swapped A and B meanwhile
        for slot, current in enumerate(self.session.slots):
            if current.mesh is not None and current.mesh.hash == spectrum.mesh_hash:
                self.session.set_spectrum(slot, spectrum)
                notes = [f"{current.mesh.name}: {spectrum.k} eigenpairs"]
                if spectrum.n_components > 1:
                    notes.append(f"{spectrum.n_components} connected components")
                self.statusBar().showMessage(", ".join(notes), 6000)

    def _start_missing_spectra(self) -> None:
        for slot in (0, 1):
            if self.session.needs_spectrum(slot):
                self.start_spectrum(slot)

    def run_job(self, job: Job, text: Optional[str] = None) -> Job:
        """Run ``job`` with the status-bar progress bar and Cancel button."""
        job.display = text or job.label
        self.jobs.append(job)
        job.progressed.connect(lambda *_: self._update_progress())
        job.finished.connect(lambda job=job: self._job_finished(job))
        job.start()
        self._update_progress()
        return job

    def _job_finished(self, job: Job) -> None:
        if job in self.jobs:
            self.jobs.remove(job)
        self._update_progress()

    def _update_progress(self) -> None:
        running = [j for j in self.jobs if j.running]
        visible = bool(running)
        for widget in (self.progress_label, self.progress_bar, self.cancel_button):
            widget.setVisible(visible)
        if not running:
            return
        fraction = sum(j.fraction for j in running) / len(running)
        self.progress_bar.setValue(int(1000 * fraction))
        text = " · ".join(f"{j.display}{': ' + j.message if j.message else ''}" for j in running)
        self.progress_label.setText(text[:140])

    def cancel_jobs(self) -> None:
        """Cancel every running job; what is on screen stays."""
        for job in list(self.jobs):
            job.cancel()
        self.statusBar().showMessage("Cancelling…", 3000)

    def reload(self) -> None:
        """Read both files again (and recompute what changed)."""
        for slot, current in enumerate(self.session.slots):
            if current.path:
                self.open_file(slot, current.path)

    def swap(self) -> None:
        self.session.swap()

    def correspondence_dialog(self) -> None:
        # the one convention of the project, the one `wksviewer perturb` writes as OUT.gt.txt
        path, _ = QFileDialog.getOpenFileName(self, "Load correspondence (line j: the vertex of "
                                              "A that vertex j of B is, from 0; -1 for none)", "",
                                              "Text (*.txt *.csv *.vts *.map);;All files (*)")
        if path:
            self.load_correspondence_file(path)

    def load_correspondence_file(self, path: str) -> bool:
        a, b = (slot.mesh for slot in self.session.slots)
        if a is None or b is None:
            self.show_error(f"{path}: open both meshes before their correspondence")
            return False
        try:
            mapping = load_correspondence(path, a.n_vertices, b.n_vertices)
        except GroundTruthError as exc:
            self.show_error(str(exc))
            return False
        self.session.set_correspondence(mapping, path)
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

    # ---------------------------------------------------------------- recent files

    def _recent(self) -> list[str]:
        value = self.settings.value("recent", [])
        if isinstance(value, str):
            value = [value]
        return [str(v) for v in (value or [])]

    def _add_recent(self, path: str) -> None:
        path = str(Path(path).resolve())
        recent = [p for p in self._recent() if p != path]
        self.settings.setValue("recent", [path] + recent[: RECENT_LIMIT - 1])
        self.settings.sync()

    def _fill_recent_menu(self) -> None:
        self.recent_menu.clear()
        recent = self._recent()
        if not recent:
            action = self.recent_menu.addAction("(no recent files)")
            action.setEnabled(False)
            return
        for path in recent:
            sub = self.recent_menu.addMenu(f"{Path(path).name}   —   {Path(path).parent}")
            for slot in (0, 1):
                sub.addAction(f"Open as {SLOT_NAMES[slot]}",
                              lambda slot=slot, path=path: self.open_file(slot, path))
        self.recent_menu.addSeparator()
        self.recent_menu.addAction("Clear list", lambda: self.settings.setValue("recent", []))

    # ================================================================ pick, errors, pictures

    def _on_scene_pick(self, slot: int, vertex: int) -> None:
        current = self.session.slots[slot]
        if not current.ready:
            self.statusBar().showMessage(f"{SLOT_NAMES[slot]} has no spectrum yet; the pick "
                                         "waits until it is computed", 5000)
            return
        self.session.set_pick(slot, vertex)

    def show_error(self, text: str) -> None:
        """Plain words in the status bar and in a (non-blocking) dialog."""
        self.last_error = text
        self.statusBar().showMessage(text, 15000)
        if self.error_dialog is not None:
            self.error_dialog.close()
        box = QMessageBox(QMessageBox.Warning, "wksviewer", text, QMessageBox.Ok, self)
        box.setWindowModality(Qt.WindowModal)
        box.open()
        self.error_dialog = box

    def grab_window(self) -> QImage:
        """The whole window as an image, with the 3D viewports painted in (a plain widget
        grab leaves the OpenGL area empty on many systems)."""
        self._render_now()
        pixmap: QPixmap = self.grab()
        image = np.ascontiguousarray(self.scene.screenshot())
        h, w = image.shape[:2]
        rendered = QImage(image.data, w, h, 3 * w, QImage.Format_RGB888).copy()
        painter = QPainter(pixmap)
        origin = self.viewports.mapTo(self, QPoint(0, 0))
        ratio = pixmap.devicePixelRatio()
        size = self.viewports.size()
        painter.drawImage(origin.x(), origin.y(),
                          rendered.scaled(int(size.width() * ratio), int(size.height() * ratio)))
        painter.end()
        return pixmap.toImage()

    def save_screenshot(self, path: str) -> bool:
        if not str(path).lower().endswith(".png"):
            path = f"{path}.png"
        ok = self.grab_window().save(str(path), "PNG")
        if ok:
            self.statusBar().showMessage(f"saved {path}", 5000)
        else:
            self.show_error(f"{path}: cannot write the screenshot (is the folder writable?)")
        return ok

    def screenshot_dialog(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save screenshot", "wksviewer.png",
                                              "PNG image (*.png)")
        if path:
            self.save_screenshot(path)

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
        QMessageBox.about(self, "About wksviewer",
                          "wksviewer shows the Wave Kernel Signature (Aubry, Schlickewei, "
                          "Cremers 2011): click a vertex to see its feature distance to every "
                          "vertex of both meshes (Fig. 5) and lines to its best matches "
                          "(Fig. 6).")

    def closeEvent(self, event):  # noqa: N802
        for job in list(self.jobs):
            job.cancel()
        self._render_timer.stop()
        self.viewports.close()
        super().closeEvent(event)


def _escape(text: str) -> str:
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;"))
