"""The Data set dock: the meshes of a folder or of a ``wksviewer batch`` output, as a list to
pick pairs from.

Each row is a mesh: its name in the set, its vertex count, whether its spectrum is in the
cache (for the session's N: then opening it is instant), and for a batch output its status in
the manifest. A filter box narrows the list by name. Two rows chosen and *Open pair* put them
into A and B through the window's ``put_mesh`` (one row: *Open as A* / *Open as B*); the pick
and the parameters stay (a pick is put back on the same vertex of the new mesh). A pair from
one batch output is compared on the batch's grid (the session's data-set grid), as the batch's
files are.

A plain folder is listed at once and then read in the background (vertices and content hash,
which the cache flag needs); a batch output's manifest already says both.
"""

from __future__ import annotations

from typing import Optional

from qtpy.QtCore import Qt
from qtpy.QtWidgets import (QAbstractItemView, QFileDialog, QHBoxLayout, QHeaderView, QLabel,
                            QLineEdit, QPushButton, QTableWidget, QTableWidgetItem, QVBoxLayout,
                            QWidget)

from ...core.catalog import Dataset, open_dataset, read_items
from ...core.dataset import DatasetError
from ..sources import FileSource
from ..workers import JobKind, ThreadJob
from ._base import Dock

__all__ = ["DatasetDock", "COLUMNS"]

#: The table's columns.
COLUMNS = ("mesh", "vertices", "cached", "status")


class DatasetDock(Dock):
    name = "datasets"
    title = "Data set"
    area = "right"
    tabify = True  # a tab beside Pick, Match and Perturb: it needs height, not a column

    def __init__(self, host):
        super().__init__(host)
        self.dataset: Optional[Dataset] = None
        self._pending_pick = None  # (slot, vertex, paths) to put back once the pair is in
        self._read_job = None

        body = QWidget(self)
        layout = QVBoxLayout(body)
        layout.setContentsMargins(6, 6, 6, 6)
        top = QHBoxLayout()
        self.open_button = QPushButton("Open folder…", body)
        self.open_button.setToolTip("A folder of meshes, or the output folder of "
                                    "`wksviewer batch` (its manifest and shared grid)")
        self.open_button.clicked.connect(self.open_dialog)
        top.addWidget(self.open_button)
        self.folder_label = QLabel("no data set", body)
        self.folder_label.setWordWrap(True)
        top.addWidget(self.folder_label, 1)
        layout.addLayout(top)
        self.filter_edit = QLineEdit(body)
        self.filter_edit.setPlaceholderText("filter by name (e.g. cat, 0001)")
        self.filter_edit.setClearButtonEnabled(True)
        self.filter_edit.textChanged.connect(self._apply_filter)
        layout.addWidget(self.filter_edit)
        self.table = QTableWidget(0, len(COLUMNS), body)
        self.table.setHorizontalHeaderLabels(["Mesh", "Vertices", "Cached", "Status"])
        self.table.setSelectionBehavior(QAbstractItemView.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.ExtendedSelection)
        self.table.setEditTriggers(QAbstractItemView.NoEditTriggers)
        self.table.verticalHeader().setVisible(False)
        self.table.setWordWrap(False)
        self.table.setTextElideMode(Qt.ElideLeft)  # the end of a long name is what tells apart
        self.table.horizontalHeader().setSectionResizeMode(0, QHeaderView.Stretch)
        for column in range(1, len(COLUMNS)):
            self.table.horizontalHeader().setSectionResizeMode(column,
                                                               QHeaderView.ResizeToContents)
        self.table.itemSelectionChanged.connect(self._sync_buttons)
        self.table.itemDoubleClicked.connect(lambda *_: self.open_selected())
        layout.addWidget(self.table, 1)
        buttons = QHBoxLayout()
        self.pair_button = QPushButton("Open pair (A, B)", body)
        self.pair_button.setToolTip("The two chosen meshes into A and B (Ctrl+click chooses "
                                    "two)")
        self.pair_button.clicked.connect(lambda: self.open_selected())
        self.a_button = QPushButton("Open as A", body)
        self.a_button.clicked.connect(lambda: self.open_selected(slot=0))
        self.b_button = QPushButton("Open as B", body)
        self.b_button.clicked.connect(lambda: self.open_selected(slot=1))
        for button in (self.pair_button, self.a_button, self.b_button):
            buttons.addWidget(button)
        layout.addLayout(buttons)
        self.grid_label = QLabel("", body)
        self.grid_label.setWordWrap(True)
        layout.addWidget(self.grid_label)
        self.setWidget(body)
        self._connect("descriptors_changed", slot=lambda *_: self._on_descriptors())
        self._connect("spectrum_changed", slot=lambda *_: self._refresh_cached())
        self._connect("parameters_changed", slot=lambda *_: self._refresh_cached())
        self._connect("cache_changed", slot=lambda *_: self._refresh_cached())
        self._sync_buttons()

    # ---------------------------------------------------------------- opening a set

    def open_dialog(self) -> None:
        start = str(self.dataset.folder) if self.dataset is not None else ""
        folder = QFileDialog.getExistingDirectory(self, "Open data set", start)
        if folder:
            self.open_folder(folder)

    def open_folder(self, folder) -> bool:
        """List the meshes of ``folder`` (a batch output or a plain folder); False and a
        one-line error when it cannot be opened (the list shown before stays)."""
        try:
            dataset = open_dataset(folder)
        except DatasetError as exc:
            self.host.show_error(str(exc))
            return False
        if self._read_job is not None:
            self._read_job.cancel()
            self._read_job = None
        self.dataset = dataset
        self.show()
        self.raise_()
        kind = "batch output" if dataset.is_batch else "folder"
        self.folder_label.setText(f"{kind} {dataset.folder.name}: {len(dataset.items)} meshes")
        self.folder_label.setToolTip(str(dataset.folder))
        if dataset.is_batch:
            self.session.set_dataset_grid(dataset.grid, dataset.members())
        else:
            self.session.set_dataset_grid(None)
            self._read_in_background(dataset)
        self._fill()
        return True

    def _read_in_background(self, dataset: Dataset) -> None:
        job = ThreadJob(f"reading the meshes of {dataset.folder.name}",
                        lambda progress, cancel: read_items(dataset.items, progress, cancel),
                        JobKind.OTHER, parent=self)

        def done(items, dataset=dataset):
            if self.dataset is dataset:
                self.dataset = Dataset(dataset.folder, items, None)
                self._fill()

        job.succeeded.connect(done)
        job.failed.connect(self.host.show_error)
        job.finished.connect(lambda job=job: self._read_finished(job))
        self._read_job = job
        self.host.run_job(job)

    def _read_finished(self, job) -> None:
        if self._read_job is job:
            self._read_job = None

    # ---------------------------------------------------------------- the list

    def _fill(self) -> None:
        items = self.dataset.items if self.dataset is not None else ()
        self.table.setSortingEnabled(False)
        self.table.setRowCount(len(items))
        for row, item in enumerate(items):
            cells = [item.relative, "" if item.vertices is None else f"{item.vertices:,}",
                     "", item.status or "reading…"]
            for column, text in enumerate(cells):
                cell = QTableWidgetItem(text)
                if column == 0:
                    cell.setData(Qt.UserRole, row)
                if column in (1, 2):
                    cell.setTextAlignment(Qt.AlignRight | Qt.AlignVCenter)
                if item.error:
                    cell.setToolTip(item.error)
                self.table.setItem(row, column, cell)
        self._refresh_cached()
        self._apply_filter(self.filter_edit.text())
        self._sync_buttons()

    def _refresh_cached(self) -> None:
        if self.dataset is None:
            return
        k = self.session.parameters.n_eigenpairs
        for row in range(self.table.rowCount()):
            item = self.dataset.items[self.table.item(row, 0).data(Qt.UserRole)]
            text = "" if not item.hash else "yes" if item.cached(k) else "no"
            self.table.item(row, 2).setText(text)
        self._show_grid()

    def _apply_filter(self, text: str) -> None:
        words = text.lower().split()
        for row in range(self.table.rowCount()):
            name = self.table.item(row, 0).text().lower()
            self.table.setRowHidden(row, not all(w in name for w in words))

    def visible_names(self) -> list[str]:
        """The names of the rows the filter shows, in order."""
        return [self.table.item(r, 0).text() for r in range(self.table.rowCount())
                if not self.table.isRowHidden(r)]

    def select(self, *names: str) -> None:
        """Choose the rows of these names (what a click and a Ctrl+click do)."""
        self.table.clearSelection()
        mode = self.table.selectionMode()
        self.table.setSelectionMode(QAbstractItemView.MultiSelection)
        for row in range(self.table.rowCount()):
            if self.table.item(row, 0).text() in names:
                self.table.selectRow(row)
        self.table.setSelectionMode(mode)

    def _chosen(self) -> list:
        rows = sorted({index.row() for index in self.table.selectedIndexes()
                       if not self.table.isRowHidden(index.row())})
        return [self.dataset.items[self.table.item(r, 0).data(Qt.UserRole)] for r in rows]

    def _sync_buttons(self) -> None:
        chosen = self._chosen() if self.dataset is not None else []
        usable = [c for c in chosen if c.status != "failed"]
        self.pair_button.setEnabled(len(usable) == 2 and len(chosen) == 2)
        self.a_button.setEnabled(len(usable) == 1 and len(chosen) == 1)
        self.b_button.setEnabled(len(usable) == 1 and len(chosen) == 1)

    # ---------------------------------------------------------------- into the slots

    def open_selected(self, slot: Optional[int] = None) -> None:
        """Two chosen rows into A and B (in list order), or one into ``slot`` (A by default)."""
        chosen = self._chosen()
        failed = [c for c in chosen if c.status == "failed"]
        if failed:
            self.host.show_error(failed[0].error or f"{failed[0].relative}: cannot be read")
            return
        if len(chosen) == 2 and slot is None:
            targets = list(zip((0, 1), chosen))
        elif len(chosen) == 1:
            targets = [(0 if slot is None else slot, chosen[0])]
        else:
            return
        pick = self.session.pick
        if pick is not None:
            self._pending_pick = (pick.slot, pick.vertex,
                                  {s: str(c.path) for s, c in targets})
        for target, item in targets:
            self.host.put_mesh(target, FileSource(str(item.path)))

    def _on_descriptors(self) -> None:
        self._show_grid()
        if self._pending_pick is None:
            return
        slot, vertex, paths = self._pending_pick
        slots = self.session.slots
        if any(slots[s].path != p for s, p in paths.items()) or not slots[slot].ready:
            return  # the new meshes are not all in yet
        self._pending_pick = None
        if vertex < slots[slot].mesh.n_vertices and self.session.pick is None:
            self.session.set_pick(slot, vertex)

    def _show_grid(self) -> None:
        s = self.session
        if s.dataset_grid is None:
            self.grid_label.setText("")
        elif s.dataset_grid_in_use:
            self.grid_label.setText(f"A and B are compared on the data set's grid "
                                    f"({s.dataset_grid.meshes} meshes), as in its files.")
        else:
            made = s.dataset_grid.settings
            self.grid_label.setText(
                "A and B are compared on their own grid: the data set's applies to two of "
                f"its meshes with N = {made.k}, M = {made.n_energies}, σ = "
                f"{made.sigma_steps:g} δ.")

    def teardown(self) -> None:
        if self._read_job is not None:
            self._read_job.cancel()
            self._read_job = None

