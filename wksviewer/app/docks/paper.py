"""The Paper dock (Help → Reproduce the paper's figures…): every figure of the paper made by
``wksviewer paper``'s code from the app, and each figure's view opened live.

*Reproduce* renders the chosen figures on the bundled demo (and on a data folder in the
layout of ``../shared/data``, if one is given) into an output folder and writes its
``index.html``, in a child process (the figures render off screen with their own OpenGL
context and the spectra hold the GIL), with progress and Cancel in the status bar through
the window's job runner. *Open page* opens the report in the system's browser.

*Show live* puts the figure's meshes into A and B (a perturbed copy made as the figure made
it), sets the figure's parameters (N, M, σ, the descriptor, log scale, the number of
matches), picks its point and brings the docks that show it to the front; the list says what
to look at. A figure not yet made in this session is made first (that figure alone).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Optional

from qtpy.QtCore import QUrl
from qtpy.QtGui import QDesktopServices
from qtpy.QtWidgets import (QAbstractItemView, QAction, QComboBox, QFileDialog, QFormLayout,
                            QHBoxLayout, QLabel, QLineEdit, QListWidget, QListWidgetItem,
                            QPushButton, QToolButton, QVBoxLayout, QWidget)
from qtpy.QtCore import Qt

from ...core.correspondence import Correspondence
from ...core.meshio import load_mesh
from ...core.perturb import perturb
from ...paper.data import demo_pose
from ...paper.figures import FIGURES, TITLES
from ...paper.run import reproduce_child
from ...paper.workbench import Settings
from ..sources import ShapeSource
from ..workers import JobKind, ProcessJob, ThreadJob
from ._base import Dock

__all__ = ["PaperDock", "MENU_TEXT", "live_meshes"]

#: The Help menu's entry.
MENU_TEXT = "Reproduce the paper's &figures…"
#: Data set keys as the figures name them (paper.data): the demo, and a data folder.
DEMO, DATA = "demo", "data"


def live_meshes(view, seed: int, progress=None, cancel=None) -> list:
    """The meshes of a :class:`~wksviewer.paper.figures.LiveView`'s slots, read or made (the
    work of the live view's job): [(mesh, ground truth or None)] for A and B."""
    meshes = []
    for number, slot in enumerate(view.slots):
        if progress:
            progress(number / len(view.slots), slot.pose.label)
        pose = slot.pose
        mesh = load_mesh(pose.path) if pose.path is not None else demo_pose(pose.demo_key)
        truth = None
        if slot.perturbation is not None:
            kind, strength = slot.perturbation
            result = perturb(mesh, kind, strength, seed, cancel=cancel)
            mesh, truth = result.mesh, result.ground_truth
        meshes.append((mesh, truth))
    return meshes


class PaperDock(Dock):
    """The dock; a tab in the bottom row (beside the Signature, Fields and Spectrum docks),
    brought to the front by Help → Reproduce the paper's figures…."""

    name = "paper"
    title = "Paper"
    area = "bottom"
    tabify = True

    def __init__(self, host):
        super().__init__(host)
        #: The run's parameters (tests make them small).
        self.settings = Settings()
        #: (figure, data set key) → FigureResult made in this session (without its picture).
        self.results: dict = {}
        self.index: Optional[Path] = None
        self.job: Optional[ProcessJob] = None
        self._live_after: Optional[tuple] = None  # (figure, key) to show once made

        body = QWidget(self)
        row = QHBoxLayout(body)
        row.setContentsMargins(6, 6, 6, 6)
        figures_column, layout = QVBoxLayout(), QVBoxLayout()
        row.addLayout(figures_column, 3)
        row.addLayout(layout, 2)
        self.figure_list = QListWidget(body)
        self.figure_list.setSelectionMode(QAbstractItemView.SingleSelection)
        for number in FIGURES:
            item = QListWidgetItem(f"Fig. {number}. {TITLES[number]}")
            item.setData(Qt.UserRole, number)
            item.setFlags(item.flags() | Qt.ItemIsUserCheckable)
            item.setCheckState(Qt.Checked)
            self.figure_list.addItem(item)
        self.figure_list.setCurrentRow(4)
        self.figure_list.setToolTip("Checked: the figures Reproduce makes. Selected: the one "
                                    "Show live opens.")
        heading = QLabel("The figures of Aubry, Schlickewei, Cremers (2011):", body)
        heading.setWordWrap(True)
        figures_column.addWidget(heading)
        figures_column.addWidget(self.figure_list, 1)

        form = QFormLayout()
        data_row = QHBoxLayout()
        self.data_edit = QLineEdit(body)
        self.data_edit.setPlaceholderText("optional: a folder of shape folders in poses")
        self.data_edit.setToolTip("Besides the bundled demo: a folder of shape folders, each "
                                  "holding two or more poses in one vertex order (the layout "
                                  "of ../shared/data)")
        data_button = QToolButton(body)
        data_button.setText("…")
        data_button.clicked.connect(self._choose_data)
        data_row.addWidget(self.data_edit, 1)
        data_row.addWidget(data_button)
        form.addRow("Data", data_row)
        out_row = QHBoxLayout()
        self.out_edit = QLineEdit(str(Path.home() / "wksviewer-paper"), body)
        self.out_edit.setToolTip("The folder the pictures, index.html and numbers.json go to "
                                 "(made if missing; its files of the same names are replaced)")
        out_button = QToolButton(body)
        out_button.setText("…")
        out_button.clicked.connect(self._choose_output)
        out_row.addWidget(self.out_edit, 1)
        out_row.addWidget(out_button)
        form.addRow("Output", out_row)
        self.live_box = QComboBox(body)
        self.live_box.addItem("the bundled demo", DEMO)
        self.live_box.addItem("the data folder", DATA)
        self.live_box.setToolTip("Which data Show live opens the figure on")
        form.addRow("Show on", self.live_box)
        layout.addLayout(form)

        buttons = QHBoxLayout()
        self.run_button = QPushButton("Reproduce", body)
        self.run_button.setToolTip("Make the checked figures and the report page (progress "
                                   "and Cancel in the status bar)")
        self.run_button.clicked.connect(self.reproduce)
        self.live_button = QPushButton("Show live", body)
        self.live_button.setToolTip("Open the selected figure's view here: its meshes, point "
                                    "and parameters")
        self.live_button.clicked.connect(self.show_live)
        self.page_button = QPushButton("Open page", body)
        self.page_button.setToolTip("Open index.html in the web browser")
        self.page_button.setEnabled(False)
        self.page_button.clicked.connect(self.open_page)
        for button in (self.run_button, self.live_button, self.page_button):
            buttons.addWidget(button)
        layout.addLayout(buttons)
        self.status_label = QLabel("Nothing made yet.", body)
        self.status_label.setWordWrap(True)
        self.status_label.setTextInteractionFlags(Qt.TextSelectableByMouse)
        layout.addWidget(self.status_label)
        layout.addStretch(1)
        self.setWidget(body)

        self.menu_action = QAction(MENU_TEXT, self)
        self.menu_action.setToolTip("Every figure of the paper from our data, and each view "
                                    "live in the app")
        self.menu_action.triggered.connect(self.bring_to_front)
        host.menu("&Help").addAction(self.menu_action)

    # ------------------------------------------------------------------ choices

    def bring_to_front(self) -> None:
        self.show()
        self.raise_()

    def _choose_data(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Data folder (shape folders in poses)",
                                                  self.data_edit.text())
        if folder:
            self.data_edit.setText(folder)

    def _choose_output(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Output folder for the report",
                                                  self.out_edit.text())
        if folder:
            self.out_edit.setText(folder)

    def checked_figures(self) -> list[int]:
        return [self.figure_list.item(row).data(Qt.UserRole)
                for row in range(self.figure_list.count())
                if self.figure_list.item(row).checkState() == Qt.Checked]

    def selected_figure(self) -> int:
        item = self.figure_list.currentItem() or self.figure_list.item(0)
        return int(item.data(Qt.UserRole))

    def _data(self) -> Optional[str]:
        return self.data_edit.text().strip() or None

    # ------------------------------------------------------------------ making figures

    def reproduce(self) -> Optional[ProcessJob]:
        """Make the checked figures into the output folder and write the page."""
        figures = self.checked_figures()
        if not figures:
            self.host.show_error("Reproduce: check at least one figure")
            return None
        out = Path(self.out_edit.text().strip() or ".").expanduser()
        return self._start(out, figures, self._data())

    def _start(self, out: Path, figures, data: Optional[str]) -> Optional[ProcessJob]:
        if self.job is not None and self.job.running:
            self.host.show_message("The paper's figures are being made already", 5000)
            return None
        if data is not None and not Path(data).is_dir():
            self.host.show_error(f"{data}: is not a folder (Data names a folder of shape "
                                 "folders in poses)")
            return None
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            self.host.show_error(f"{out}: cannot make the folder ({exc.strerror or exc})")
            return None
        job = ProcessJob(f"Paper: Fig. {', '.join(map(str, figures))}", reproduce_child,
                         (str(out), data, list(figures), self.settings), JobKind.PAPER,
                         parent=self)
        job.succeeded.connect(self._made)
        job.failed.connect(self._failed)
        job.cancelled.connect(self._cancelled)
        self.job = job
        self.run_button.setEnabled(False)
        job.finished.connect(lambda: self.run_button.setEnabled(True))
        self._set_status(f"Making Fig. {', '.join(map(str, figures))} into {out}…")
        return self.host.run_job(job)

    def _set_status(self, text: str) -> None:
        self.status_label.setText(text)

    def _cancelled(self) -> None:
        if self._live_after is not None:  # Show live's figure, made in a scratch folder
            self._live_after = None
            self._set_status("Show live cancelled; A and B are as they were.")
        else:
            self._set_status("Cancelled; what was made stays, the page was not written.")

    def _failed(self, message: str) -> None:
        self._live_after = None
        self._set_status(f"Not made: {message}")
        self.host.show_error(message)

    def _made(self, made) -> None:
        for result in made.results:
            self.results[(result.number, result.dataset)] = result
        lines = [f"Made {len(made.results)} figures: {made.index}. {made.timing()}"]
        lines += [f"Fig. {n} on {key} not made: {message}" for n, key, message in made.failures]
        self._set_status("\n".join(lines))
        if made.failures:
            self.host.show_error("; ".join(f"Fig. {n} on {key}: {m}"
                                           for n, key, m in made.failures))
        if self._live_after is not None:
            wanted, self._live_after = self._live_after, None
            if wanted in self.results:
                self.apply_live(self.results[wanted])
            return
        self.index = made.index
        self.page_button.setEnabled(made.index is not None)

    def open_page(self) -> None:
        if self.index is not None:
            QDesktopServices.openUrl(QUrl.fromLocalFile(str(self.index)))

    # ------------------------------------------------------------------ live views

    def show_live(self) -> None:
        """Open the selected figure's view on the chosen data (made first if need be)."""
        number, key = self.selected_figure(), self.live_box.currentData()
        if key == DATA and self._data() is None:
            self.host.show_error("Show live on the data folder: name the folder under Data")
            return
        if (number, key) in self.results:
            self.apply_live(self.results[(number, key)])
            return
        self._live_after = (number, key)
        scratch = Path(tempfile.mkdtemp(prefix="wksviewer-paper-live-"))
        if self._start(scratch, [number], self._data() if key == DATA else None) is None:
            self._live_after = None

    def apply_live(self, result) -> Optional[ThreadJob]:
        """Put ``result``'s live view into the session: read or make its meshes in the
        background, then fill A and B, the correspondence, the parameters and the pick."""
        view = result.live
        if view is None:
            self.host.show_message(f"Fig. {result.number} has no live view", 5000)
            return None
        seed = self.settings.seed
        job = ThreadJob(f"Fig. {result.number} live: the meshes",
                        lambda progress, cancel: live_meshes(view, seed, progress, cancel),
                        JobKind.OTHER, parent=self)
        job.succeeded.connect(lambda meshes: self._install_live(result, meshes))
        job.failed.connect(self.host.show_error)
        return self.host.run_job(job)

    def _install_live(self, result, meshes) -> None:
        view, s = result.live, self.settings
        session = self.session
        session.set_parameters(n_eigenpairs=s.k, n_energies=s.n_energies,
                               variance=s.sigma_steps, **view.parameters)
        for slot, (mesh, _) in enumerate(meshes):
            self.host.put_mesh(slot, ShapeSource(mesh))
        truth = meshes[1][1]
        if view.truth_from_perturbation and truth is not None:
            session.set_correspondence(Correspondence(truth, meshes[0][0].n_vertices))
        if view.pick is not None:
            session.set_pick(*view.pick)
        for name in view.docks:
            self.host.raise_dock(name)
        text = f"Fig. {result.number} live ({result.dataset}): {view.note}"
        self._set_status(text)
        self.host.show_message(text, 15000)
