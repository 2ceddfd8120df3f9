"""The Perturb dock: make B from A by one of SHREC 2010's transformations, and see what it
does to the matches.

The dock runs :func:`wksviewer.core.perturb.perturb` on A in the background (progress and
Cancel in the status bar), puts the result into slot B, and keeps its ground-truth map. With
the map it shows, for the current pick, the true correspondent on the other mesh and its rank,
and for the whole pair the hit rate within the best 1 % over random reference vertices
(:func:`wksviewer.core.evaluation.match_ranks`, on the session's descriptors and band). The
strength box's arrows step the strength (the dock says when B is not the one chosen), *Make B
from A* makes it; *Compare 1–5* makes all five in turn; every
measured hit rate is kept in the table, so the strengths can be compared side by side.

:class:`PerturbLab` is the bookkeeping (which slot holds the source, which the perturbed copy,
the map between them) and has no Qt in it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Optional

import numpy as np
from qtpy.QtCore import Qt, QTimer
from qtpy.QtWidgets import (QComboBox, QFileDialog, QFormLayout, QHBoxLayout,
                            QHeaderView, QLabel, QPushButton, QScrollArea, QSpinBox,
                            QTableWidget,
                            QTableWidgetItem, QVBoxLayout, QWidget)

from ...core.correspondence import Correspondence, ground_truth_path
from ...core.perturb import PERTURBATIONS, STRENGTHS, Perturbation
from ..session import SLOT_NAMES
from ..sources import FROM_FILE, PerturbationSource
from ..workers import Job, JobKind, ThreadJob
from ._base import Dock

__all__ = ["PerturbLab", "HitRate", "PerturbDock", "HIT_PERCENT", "REFERENCE_COUNT"]

log = logging.getLogger(__name__)

#: The hit-rate readout counts a hit when the true correspondent is among this share (%) of
#: the other mesh's vertices (the paper's 1 %).
HIT_PERCENT = 1.0
#: Random reference vertices of the source for the hit rate.
REFERENCE_COUNT = 300
#: Wait this long (ms) after the last band or σ change before measuring the hit rate again.
HIT_RATE_DELAY_MS = 400

GENERATED = [name for name, kind in PERTURBATIONS.items() if kind.function is not None]


@dataclass(frozen=True)
class HitRate:
    """One measured hit rate of a perturbed pair."""

    kind: str
    strength: int
    seed: int
    n_vertices: int
    descriptor: str
    band: Optional[tuple]
    rate: float
    n_references: int


def top_count(n_vertices: int, percent: float = HIT_PERCENT) -> int:
    """How many best matches count as a hit: max(1, round(percent · n / 100)), the
    convention of :func:`wksviewer.core.evaluation.hit_rate_at`."""
    return max(1, int(round(percent * n_vertices / 100.0)))


class PerturbLab:
    """Readouts of the session's perturbed pair (:attr:`Session.perturbation
    <wksviewer.app.session.Session.perturbation>`); no Qt, no state of its own.

    Parameters
    ----------
    session : wksviewer.app.session.Session
    """

    def __init__(self, session):
        self.session = session

    @property
    def result(self) -> Optional[Perturbation]:
        """The perturbed copy last made or read (whether or not it is still in a slot)."""
        pair = self.session.perturbation
        return None if pair is None else pair.result

    @property
    def n_source(self) -> int:
        return self.session.perturbation.truth.n_source

    def slots(self) -> Optional[tuple[int, int]]:
        """(source slot, perturbed slot) when both meshes are in the session, else None."""
        return self.session.perturbation_slots()

    def targets(self, source_vertex: int) -> np.ndarray:
        """Vertices of the perturbed mesh that came from ``source_vertex`` (maybe none)."""
        return self.session.perturbation.truth.targets(source_vertex)

    def true_correspondents(self) -> Optional[np.ndarray]:
        """The pick's true correspondents on the other mesh ((t,) int64, maybe empty), or None
        when there is no pick or the session does not hold this pair."""
        pick, slots = self.session.pick, self.slots()
        if pick is None or slots is None:
            return None
        if pick.slot == slots[0]:
            return self.targets(pick.vertex)
        source = int(self.result.ground_truth[pick.vertex])
        return np.array([source] if source >= 0 else [], dtype=np.int64)

    def pick_readout(self) -> Optional[dict]:
        """What the dock says about the pick: ``true`` (vertex or None), ``rank`` (1 = best,
        ties share the better rank), ``n`` (vertices of the other mesh), ``top`` (the 1 %
        count) and ``hit``. None without a pick on this pair."""
        true = self.true_correspondents()
        if true is None:
            return None
        s = self.session
        other = 1 - s.pick.slot
        n = s.slots[other].mesh.n_vertices
        readout = {"true": None, "rank": None, "n": n, "top": top_count(n), "hit": None,
                   "from_source": s.pick.slot == self.slots()[0]}
        if true.size == 0:
            return readout
        d = s.distances[other]
        if d is None:
            readout["true"] = int(true[0])
            return readout
        ranks = np.array([np.count_nonzero(d < d[t]) + 1 for t in true])
        best = int(ranks.argmin())
        readout.update(true=int(true[best]), rank=int(ranks[best]))
        readout["hit"] = readout["rank"] <= readout["top"]
        return readout

    def hit_rate_inputs(self):
        """Everything the hit-rate job needs, captured now (arrays are not copied: the session
        replaces them, it never writes into them). None when the pair is not ready."""
        slots = self.slots()
        s = self.session
        if slots is None or s.descriptors is None:
            return None
        source, target = slots
        if not (s.slots[source].ready and s.slots[target].ready):
            return None
        d = s.descriptors
        return dict(values_source=s.slots[source].values32, values_target=s.slots[target].values32,
                    truth=self.result.ground_truth, n_source=self.n_source, metric=d.metric,
                    delta=d.delta, band=s.band_columns, descriptor=s.parameters.kind,
                    band_value=s.parameters.band, result=self.result,
                    source_mass=s.slots[source].spectrum.mass)


def measure_hit_rate(inputs: dict, count: int = REFERENCE_COUNT, seed: int = 0,
                     progress=None, cancel=None) -> HitRate:
    """The hit rate within the best :data:`HIT_PERCENT` of ``count`` random source vertices
    that have a correspondent (:func:`~wksviewer.core.evaluation.random_hit_rate`)."""
    from ...core.evaluation import random_hit_rate

    truth = Correspondence(inputs["truth"], inputs["n_source"])
    rate, n_references = random_hit_rate(
        inputs["values_source"], inputs["values_target"], truth, inputs["metric"],
        inputs["delta"], inputs["band"], count, HIT_PERCENT, seed,
        usable_a=inputs["source_mass"] > 0, progress=progress, cancel=cancel)
    n_target = inputs["values_target"].shape[0]
    result = inputs["result"]
    return HitRate(result.kind, result.strength, result.seed, n_target, inputs["descriptor"],
                   inputs["band_value"], rate, n_references)


class PerturbDock(Dock):
    """The dock. Once the window has added it, it shares a tab with the Match dock (both are
    tools for a pair; stacked under Steer, Pick and Match its rows would be squeezed flat)."""

    name = "perturb"
    title = "Perturb"
    area = "right"
    tabify = True  # a tab beside the Pick and Match docks

    def __init__(self, window):
        super().__init__(window)
        self.lab = PerturbLab(self.session)
        self.history: list[HitRate] = []
        self.hit_job: Optional[ThreadJob] = None
        self.measured_key = None
        self._sweep: list[int] = []

        body = QWidget(self)
        layout = QVBoxLayout(body)
        form = QFormLayout()
        self.kind_box = QComboBox(body)
        for name in GENERATED:
            kind = PERTURBATIONS[name]
            self.kind_box.addItem(kind.title, name)
            self.kind_box.setItemData(self.kind_box.count() - 1,
                                      f"{kind.meaning}\nstrengths 1–5: {kind.levels}",
                                      Qt.ToolTipRole)
        self.kind_box.setToolTip("SHREC 2010 transformation class. Isometry is not made here: "
                                 "open another pose of the same shape as B.")
        form.addRow("Kind", self.kind_box)

        # its arrows step the value only: Make B from A makes it, so quick steps never start
        # (and throw away) a B for every strength passed; the dock says when B is not the one
        # chosen
        self.strength_box = QSpinBox(body)
        self.strength_box.setRange(STRENGTHS[0], STRENGTHS[-1])
        self.strength_box.setValue(3)
        self.strength_box.setToolTip("1 (mildest) to 5 (strongest); Make B from A makes it")
        form.addRow("Strength", self.strength_box)

        self.seed_box = QSpinBox(body)
        self.seed_box.setRange(0, 2 ** 31 - 1)
        self.seed_box.setToolTip("The same seed gives the same B")
        form.addRow("Seed", self.seed_box)
        layout.addLayout(form)

        buttons = QHBoxLayout()
        self.make_button = QPushButton("Make B from A", body)
        self.make_button.setToolTip("Perturb mesh A and put the result into B, with its "
                                    "ground truth")
        self.compare_button = QPushButton("Compare 1–5", body)
        self.compare_button.setToolTip("Make B at strengths 1 to 5 in turn and measure the hit "
                                       "rate of each")
        buttons.addWidget(self.make_button)
        buttons.addWidget(self.compare_button)
        layout.addLayout(buttons)
        self.open_button = QPushButton("Open B with its ground truth…", body)
        self.open_button.setToolTip("Open a mesh written by 'wksviewer perturb' from A as B, "
                                    "with its map OUT.gt.txt (one source index per line)")
        layout.addWidget(self.open_button)

        self.summary_label = QLabel(body)
        self.summary_label.setWordWrap(True)
        self.pick_label = QLabel(body)
        self.pick_label.setWordWrap(True)
        self.pick_label.setTextFormat(Qt.RichText)
        self.rate_label = QLabel(body)
        self.rate_label.setWordWrap(True)
        self.rate_label.setTextFormat(Qt.RichText)
        for label in (self.summary_label, self.pick_label, self.rate_label):
            label.setTextInteractionFlags(Qt.TextSelectableByMouse)
            layout.addWidget(label)

        # the hit rate first (the number the table is for: never the column cut off at the
        # dock's edge), short headers, the descriptor (with its band, the widest) stretched last
        self.table = QTableWidget(0, 5, body)
        self.table.setHorizontalHeaderLabels([f"hit {HIT_PERCENT:g} %", "kind", "str.", "B verts",
                                              "descriptor"])
        header_tips = [f"Share of random vertices of A whose true correspondent is among the "
                       f"best {HIT_PERCENT:g} % of B", "Perturbation kind", "Strength (1–5)",
                       "Vertices of B", "Descriptor and band"]
        for column, tip in enumerate(header_tips):
            self.table.horizontalHeaderItem(column).setToolTip(tip)
        self.table.verticalHeader().setVisible(False)
        header = self.table.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.ResizeToContents)
        header.setStretchLastSection(True)
        self.table.setEditTriggers(QTableWidget.NoEditTriggers)
        self.table.setMinimumHeight(90)
        layout.addWidget(self.table, 1)
        # a crowded dock column would squeeze the rows into each other: scroll instead
        scroll = QScrollArea(self)
        scroll.setWidgetResizable(True)
        scroll.setFrameShape(QScrollArea.NoFrame)
        scroll.setWidget(body)
        self.setWidget(scroll)

        self._hit_timer = QTimer(self, singleShot=True, interval=HIT_RATE_DELAY_MS)
        self._hit_timer.timeout.connect(self._start_hit_rate)

        self.make_button.clicked.connect(lambda: self.make())
        self.open_button.clicked.connect(self.open_dialog)
        self.compare_button.clicked.connect(self.compare_all)
        self.kind_box.currentIndexChanged.connect(lambda _: self._refresh())
        self.strength_box.valueChanged.connect(lambda _: self._refresh())
        self.seed_box.valueChanged.connect(lambda _: self._refresh())
        s = self.session
        s.mesh_changed.connect(lambda slot: self._refresh())
        s.perturbation_changed.connect(self._on_perturbation)
        s.distances_changed.connect(self._refresh_pick)
        s.descriptors_changed.connect(self._schedule_hit_rate)
        s.parameters_changed.connect(self._on_parameters)
        self._refresh()

    # ---------------------------------------------------------------- actions

    @property
    def kind(self) -> str:
        return self.kind_box.currentData()

    def make(self, strength: Optional[int] = None) -> Optional[Job]:
        """Perturb A in the background; the result goes into B. Returns the job."""
        source = self.session.slots[0].mesh
        if source is None:
            self.host.show_error("Perturb: open a mesh as A first")
            self._sweep = []
            return None
        if strength is not None:
            self.strength_box.setValue(strength)
        kind, level, seed = self.kind, self.strength_box.value(), self.seed_box.value()
        self.summary_label.setText(f"making {PERTURBATIONS[kind].title} {level} from "
                                   f"{source.name}…")
        return self._put(PerturbationSource(source, kind, level, seed))

    def _put(self, source: PerturbationSource) -> Optional[Job]:
        """B from ``source`` through the window's one way in; a failed or cancelled read
        stops a comparison."""
        job = self.host.put_mesh(1, source)
        if job is not None:
            job.failed.connect(self._on_failed)
            job.cancelled.connect(lambda: self._stop_sweep("cancelled"))
        return job

    def open_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open B (a perturbed copy of A)", "",
                                              "Meshes (*.ply *.obj *.off);;All files (*)")
        if not path:
            return
        truth = ground_truth_path(path)
        if not truth.exists():
            chosen, _ = QFileDialog.getOpenFileName(self, f"Ground truth of {truth.stem}", "",
                                                    "Text (*.txt);;All files (*)")
            if not chosen:
                return
            truth = chosen
        self.open_perturbed(path, truth)

    def open_perturbed(self, mesh_path, truth_path=None) -> Optional[Job]:
        """Read a perturbed copy of A and its map (``OUT.gt.txt`` beside it by default) in
        the background; B becomes that mesh, with the map as its ground truth."""
        source = self.session.slots[0].mesh
        if source is None:
            self.host.show_error("Perturb: open A (the mesh it was made from) first")
            return None
        return self._put(PerturbationSource(source, path=str(mesh_path),
                                            truth_path=None if truth_path is None
                                            else str(truth_path)))

    def compare_all(self) -> None:
        """Make B at every strength in turn; each one's hit rate lands in the table."""
        self._sweep = list(STRENGTHS[1:])
        self.make(STRENGTHS[0])

    def _stop_sweep(self, why: str) -> None:
        if self._sweep:
            self.host.show_message(f"Perturb: comparison stopped ({why})", 6000)
        self._sweep = []

    def _on_failed(self, message: str) -> None:
        self._stop_sweep("failed")
        self.summary_label.setText(message)  # the window has shown the error

    def _on_perturbation(self) -> None:
        """A new perturbed copy is in B: measure it afresh and show how it was made."""
        self.measured_key = None
        result = self.lab.result
        if result is not None and result.kind in GENERATED:
            self.kind_box.setCurrentIndex(self.kind_box.findData(result.kind))
            self.strength_box.setValue(result.strength)
            self.seed_box.setValue(result.seed)
        # the rate shown was the previous B's
        if self.hit_job is not None and self.hit_job.running:
            self.hit_job.cancel()
        self.rate_label.setText("<b>Hit rate</b>: measured once B's spectrum is there")
        job = self.host.start_spectrum(1)
        if job is not None:  # a comparison cannot go on without B's spectrum
            job.cancelled.connect(lambda: self._no_spectrum("cancelled",
                                                            "its computation was cancelled"))
            job.failed.connect(lambda _message: self._no_spectrum("the spectrum failed",
                                                                  "its computation failed"))
        self._refresh()

    def _no_spectrum(self, stopped: str, why: str) -> None:
        """B's spectrum will not come: a comparison stops (``stopped`` says why), and the rate
        line says B has none (``why``)."""
        self._stop_sweep(stopped)
        if self.lab.hit_rate_inputs() is None:
            self.rate_label.setText(f"<b>Hit rate</b>: none, B has no spectrum ({why})")

    def _on_parameters(self, names) -> None:
        if names & {"band", "kind", "variance", "n_energies", "n_eigenpairs"}:
            self._schedule_hit_rate()

    # ---------------------------------------------------------------- hit rate

    def _schedule_hit_rate(self) -> None:
        if self.lab.hit_rate_inputs() is not None:
            self._hit_timer.start()

    def _key(self, inputs) -> tuple:
        r = inputs["result"]
        return (r.mesh.hash, inputs["descriptor"], inputs["band_value"], inputs["metric"],
                id(inputs["values_source"]), id(inputs["values_target"]))

    def _start_hit_rate(self) -> Optional[ThreadJob]:
        inputs = self.lab.hit_rate_inputs()
        if inputs is None:
            return None
        key = self._key(inputs)
        if key == self.measured_key:
            return None
        if self.hit_job is not None and self.hit_job.running:
            self.hit_job.cancel()

        def work(progress, cancel):
            return measure_hit_rate(inputs, progress=progress, cancel=cancel)

        job = ThreadJob("hit rate", work, JobKind.HIT_RATE, parent=self)
        job.succeeded.connect(lambda rate, key=key: self._on_hit_rate(key, rate))
        job.failed.connect(self._on_failed)
        job.cancelled.connect(lambda: self._stop_sweep("cancelled"))
        self.hit_job = job
        self.rate_label.setText("measuring the hit rate…")
        self.host.run_job(job, f"Perturb: hit rate over {REFERENCE_COUNT} references")
        return job

    def _on_hit_rate(self, key, rate: HitRate) -> None:
        inputs = self.lab.hit_rate_inputs()
        if inputs is None or self._key(inputs) != key:
            return  # the pair or its descriptors changed meanwhile; a new job follows
        self.measured_key = key
        self.history = [h for h in self.history if (h.kind, h.strength, h.seed, h.descriptor,
                                                    h.band) != (rate.kind, rate.strength,
                                                                rate.seed, rate.descriptor,
                                                                rate.band)]
        self.history.append(rate)
        self.history.sort(key=lambda h: (h.kind, h.descriptor, str(h.band), h.seed, h.strength))
        self._fill_table()
        self._show_rate(rate)
        if self._sweep:
            self.make(self._sweep.pop(0))

    def _show_rate(self, rate: HitRate) -> None:
        name = {"wks": "WKS", "hks": "HKS", "shks": "scaled HKS"}.get(rate.descriptor,
                                                                      rate.descriptor)
        band = "whole band" if rate.band is None else f"band {rate.band[0]:.2f} … {rate.band[1]:.2f}"
        self.rate_label.setText(
            f"<b>Hit rate</b> ({name}, {band}): <b>{100 * rate.rate:.1f} %</b> of "
            f"{rate.n_references} random vertices of A find their true correspondent among "
            f"the best {HIT_PERCENT:g} % ({top_count(rate.n_vertices)}) of B")

    def _fill_table(self) -> None:
        self.table.setRowCount(len(self.history))
        for row, h in enumerate(self.history):
            band = "" if h.band is None else f" [{h.band[0]:.1f}, {h.band[1]:.1f}]"
            cells = [f"{100 * h.rate:.1f} %", _title(h.kind), str(h.strength) if h.strength
                     else "—", f"{h.n_vertices:,}", h.descriptor.upper() + band]
            for column, text in enumerate(cells):
                item = QTableWidgetItem(text)
                if column in (0, 2, 3):
                    item.setTextAlignment(Qt.AlignRight | Qt.AlignVCenter)
                self.table.setItem(row, column, item)

    # ---------------------------------------------------------------- readouts

    def _refresh(self) -> None:
        has_a = self.session.slots[0].mesh is not None
        for widget in (self.make_button, self.compare_button, self.open_button):
            widget.setEnabled(has_a)
        slots = self.lab.slots()
        if self.lab.result is None:
            self.summary_label.setText("Open a mesh as A, choose a kind and a strength, and "
                                       "make B from it." if not has_a else
                                       "Choose a kind and a strength and make B from A.")
        elif slots is None:
            self.summary_label.setText("B is no longer the perturbed copy of A (a mesh was "
                                       "opened or swapped away); make B again.")
            self.rate_label.setText("")
        else:
            r = self.lab.result
            what = (f"{r.mesh.name}, a perturbed copy" if r.kind == FROM_FILE else
                    f"{PERTURBATIONS[r.kind].title}, strength {r.strength}, seed {r.seed}")
            text = (f"{SLOT_NAMES[slots[1]]} = {what} of {SLOT_NAMES[slots[0]]}: {r.summary}. "
                    f"{int((r.ground_truth >= 0).sum()):,} of {r.mesh.n_vertices:,} vertices "
                    "know their source.")
            chosen = (self.kind, self.strength_box.value(), self.seed_box.value())
            if r.kind != FROM_FILE and (r.kind, r.strength, r.seed) != chosen:
                text += (f"\nChosen now: {PERTURBATIONS[chosen[0]].title}, strength "
                         f"{chosen[1]}, seed {chosen[2]}: Make B from A to make it.")
            self.summary_label.setText(text)
        self._refresh_pick()

    def _refresh_pick(self) -> None:
        readout = self.lab.pick_readout()
        if readout is None:
            self.pick_label.setText("" if self.lab.slots() is None else
                                    "Click a vertex to see its true correspondent and rank.")
            return
        pick = self.session.pick
        here, there = SLOT_NAMES[pick.slot], SLOT_NAMES[1 - pick.slot]
        if readout["true"] is None:
            what = ("was removed by the perturbation" if readout["from_source"] else
                    "was made by the perturbation")
            self.pick_label.setText(f"<b>True correspondent</b>: none — vertex {pick.vertex} "
                                    f"of {here} {what} and has no counterpart on {there}.")
            return
        text = f"<b>True correspondent</b> (ground truth): {there}, vertex {readout['true']}"
        if readout["rank"] is not None:
            verdict = ("<span style='color:#00a040'>a hit</span>" if readout["hit"] else
                       "<span style='color:#c03000'>a miss</span>")
            text += (f", rank {readout['rank']:,} of {readout['n']:,} — {verdict} within the "
                     f"best {HIT_PERCENT:g} % ({readout['top']})")
        self.pick_label.setText(text)


def _title(kind: str) -> str:
    return "from file" if kind == FROM_FILE else PERTURBATIONS[kind].title
