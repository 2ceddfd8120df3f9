"""The Match dock: the greedy matching of Sec. 3.4 between A and B, drawn as lines (Fig. 7).

*Match* computes, in the background (progress and Cancel in the status bar), N feature points
on each mesh by farthest-point sampling in the current descriptor's feature space, and the
greedy matching of :func:`wksviewer.core.matching.greedy_matching` with heat-method geodesics.
The pairs are drawn as lines from A's viewport to B's. When the ground truth is known (a
correspondence file, or the vertex order of two meshes with equal vertex counts) each line is
colored by the geodesic distance, at unit area, between the matched vertex and the true one:
green within 0.05, orange within 0.15, red beyond. A partial ground truth (holes, topology,
resampling) judges the pairs whose vertex of A has a known counterpart and says how many it
could not; those lines, and all of them without a ground truth, are one plain color. The
readout also gives the pair's hit rate: the share of random reference vertices of A whose true
correspondent is among the best 1 % of B's vertices (:func:`~wksviewer.core.evaluation.match_ranks`).

:func:`compute_matching` is the work and has no Qt in it. Its result is session state
(:attr:`Session.match <wksviewer.app.session.Session.match>`), which the window draws as lines
across the viewports; the session drops it when the pair, its descriptors or the ground truth
change.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Optional

import numpy as np
from qtpy.QtCore import Qt
from qtpy.QtWidgets import (QCheckBox, QFormLayout, QLabel, QPushButton, QScrollArea, QSpinBox,
                            QVBoxLayout, QWidget)

from ...core.correspondence import Correspondence
from ...core.evaluation import random_hit_rate
from ...core.matching import Matching, match_pair
from ...core.progress import sub_progress
from ..scene.lines import FAIR_ERROR, GOOD_ERROR, match_colors
from ..workers import JobKind, ThreadJob
from ._base import Dock

__all__ = ["MatchResult", "compute_matching", "truth_from_session", "MatchDock", "GOOD_ERROR",
           "FAIR_ERROR"]

log = logging.getLogger(__name__)

#: Random reference vertices for the hit-rate readout, and the share of B (%) that counts.
REFERENCE_COUNT = 300
HIT_PERCENT = 1.0


@dataclass(frozen=True)
class MatchResult:
    """A computed matching, and how it compares with the ground truth.

    Attributes
    ----------
    matching : Matching
    errors : (m,) float64 or None
        Geodesic distance on B, divided by √area, from each matched vertex to the true
        correspondent of its source; NaN where the source has none known (a partial ground
        truth), None without ground truth.
    hit_rate : float or None
        Share of ``n_references`` random vertices of A whose true correspondent is among the
        best 1 % of B's vertices.
    n_references : int
    kind : str
        The descriptor kind used.
    """

    matching: Matching
    errors: Optional[np.ndarray]
    hit_rate: Optional[float]
    n_references: int
    kind: str

    @property
    def judged(self) -> np.ndarray:
        """(m,) bool: the pairs the ground truth could judge (their vertex of A has a known
        correspondent on B)."""
        if self.errors is None:
            return np.zeros(len(self.matching), bool)
        return ~np.isnan(self.errors)

    def colors(self) -> np.ndarray:
        """(m, 3) uint8 line colors: by error where it is known, one plain color elsewhere
        (see :func:`~wksviewer.app.scene.lines.match_colors`)."""
        return match_colors(self.errors, len(self.matching))

    def describe(self) -> str:
        m = len(self.matching)
        parts = [f"{m} pairs matched ({self.kind.upper()})"]
        if self.errors is not None:
            judged = self.judged
            n = int(judged.sum())
            errors = self.errors[judged]
            good = int(np.count_nonzero(errors <= GOOD_ERROR))
            fair = int(np.count_nonzero(errors <= FAIR_ERROR))
            if n:
                parts.append(f"{good} of {n} within {GOOD_ERROR:g}·√area of the truth, {fair} "
                             f"within {FAIR_ERROR:g}")
            if n < m:
                parts.append(f"{m - n} of {m} not judged: their vertex of A has no known "
                             "counterpart on B (blue lines)")
        else:
            parts.append("no ground truth: lines not judged")
        if self.hit_rate is not None:
            parts.append(f"hit rate at {HIT_PERCENT:g} %: {100 * self.hit_rate:.0f} % of "
                         f"{self.n_references} random vertices of A")
        return "\n".join(parts)


def truth_from_session(session) -> Optional[Correspondence]:
    """The session's ground truth B → A as a core Correspondence (a loaded file wins over
    vertex order), or None."""
    a, b = (slot.mesh for slot in session.slots)
    if session.correspondence is not None and a is not None:
        if session.correspondence_slot == 1:
            return session.correspondence
        return Correspondence(session.source_of_target(), a.n_vertices)  # swapped: A → B
    if session.parameters.vertex_order and session.vertex_order_applies():
        return Correspondence.identity(a.n_vertices, b.n_vertices)
    return None


def compute_matching(mesh_a, mesh_b, values_a, values_b, metric: str, delta: float, band,
                     count: int = 40, candidates: int = 5,
                     truth: Optional[Correspondence] = None, kind: str = "wks", seed: int = 0,
                     progress=None, cancel=None) -> MatchResult:
    """The dock's job: the core's pair matching (:func:`~wksviewer.core.matching.match_pair`)
    and, where it could judge the pairs, the pair's hit rate
    (:func:`~wksviewer.core.evaluation.random_hit_rate`)."""
    pair = match_pair(mesh_a, mesh_b, values_a, values_b, metric, delta, band, count,
                      candidates, truth, sub_progress(progress, 0.0, 0.85), cancel)
    hit, n_references = None, 0
    if truth is not None and truth.has_target.any():
        hit, n_references = random_hit_rate(values_a, values_b, truth, metric, delta, band,
                                            REFERENCE_COUNT, HIT_PERCENT, seed,
                                            usable_a=mesh_a.used_vertices,
                                            usable_b=mesh_b.used_vertices, cancel=cancel)
    if progress:
        progress(1.0, "done")
    return MatchResult(pair.matching, pair.errors, hit, n_references, kind)


class MatchDock(Dock):
    """The dock's widgets and the job that fills them."""

    name = "match"
    title = "Match"
    area = "right"
    tabify = True  # a tab beside the Pick dock

    def __init__(self, window):
        super().__init__(window)
        self.job = None

        body = QWidget(self)
        layout = QVBoxLayout(body)
        form = QFormLayout()
        self.count_box = QSpinBox(body)
        self.count_box.setRange(3, 300)
        self.count_box.setValue(40)  # Fig. 7 uses 40 feature points
        self.count_box.setToolTip("feature points on each mesh (farthest-point sampling in "
                                  "feature space)")
        self.candidates_box = QSpinBox(body)
        self.candidates_box.setRange(1, 50)
        self.candidates_box.setValue(5)
        self.candidates_box.setToolTip("best matching feature points of B kept for each of A")
        form.addRow("Feature points", self.count_box)
        form.addRow("Candidates (k)", self.candidates_box)
        layout.addLayout(form)
        self.match_button = QPushButton("Match A → B", body)
        self.match_button.setToolTip("greedy matching of Sec. 3.4 in the background")
        self.match_button.clicked.connect(self.start)
        layout.addWidget(self.match_button)
        self.show_box = QCheckBox("Show lines", body)
        self.show_box.setChecked(True)
        self.show_box.toggled.connect(self.session.show_match_lines)
        layout.addWidget(self.show_box)
        self.readout = QLabel(body)
        self.readout.setWordWrap(True)
        layout.addWidget(self.readout)
        layout.addStretch(1)
        # a long readout scrolls inside the dock instead of stretching it
        scroll = QScrollArea(self)
        scroll.setWidgetResizable(True)
        scroll.setFrameShape(QScrollArea.NoFrame)
        scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarAlwaysOff)
        scroll.setWidget(body)
        self.setWidget(scroll)

        # the session drops its match when the pair, the descriptors or the ground truth
        # change; a matching still running for the old pair is of no use either
        for event in (self.session.mesh_changed, self.session.descriptors_changed,
                      self.session.slots_swapped, self.session.correspondence_changed):
            event.connect(self._cancel)
        self.session.match_changed.connect(self._show)
        self._connect("mesh_changed", "descriptors_changed", slot=lambda *_: self._show_idle())
        self._shown = None
        self._show_idle()

    # ---------------------------------------------------------------- actions

    def start(self) -> None:
        s = self.session
        if not all(slot.ready for slot in s.slots) or s.descriptors is None:
            self.host.show_error("Match needs two meshes with their descriptors")
            return
        if self.job is not None and self.job.running:
            return
        meshes = [slot.mesh for slot in s.slots]
        values = [slot.values32 for slot in s.slots]
        d = s.descriptors
        band = s.band_columns
        truth = truth_from_session(s)
        count, candidates = self.count_box.value(), self.candidates_box.value()
        kind = s.parameters.kind

        def work(progress, cancel):
            return compute_matching(meshes[0], meshes[1], values[0], values[1], d.metric,
                                    d.delta, band, count, candidates, truth, kind,
                                    progress=progress, cancel=cancel)

        self.job = ThreadJob("match", work, JobKind.MATCH, parent=self)
        self.job.succeeded.connect(self._done)
        self.job.failed.connect(self.host.show_error)
        self.job.cancelled.connect(lambda: self.readout.setText("Matching cancelled."))
        self.match_button.setEnabled(False)
        self.job.finished.connect(lambda: self.match_button.setEnabled(True))
        self.readout.setText("Matching…")
        self.host.run_job(self.job, "Match")

    @property
    def result(self) -> Optional[MatchResult]:
        """The session's match (what this dock computed last, while it still applies)."""
        return self.session.match

    def _done(self, result: MatchResult) -> None:
        self.session.set_match(result)

    def _cancel(self, *_) -> None:
        if self.job is not None and self.job.running:
            self.job.cancel()

    def idle_text(self) -> str:
        """What the readout says while there is no match: what Match still needs, or that it
        can run (again, after the pair or its descriptors changed)."""
        s = self.session
        missing = [name for name, slot in zip("AB", s.slots) if slot.mesh is None]
        if missing:
            return f"Open {' and '.join(missing)}, then Match."
        waiting = [name for name, slot in zip("AB", s.slots) if slot.spectrum is None]
        if waiting:
            return (f"Waiting for the spectrum of {' and '.join(waiting)}; then Match.")
        if s.descriptors is None:
            return s.descriptors_problem or "No descriptors: Match cannot run."
        if self._shown is not None:
            return "The pair or its descriptors changed: Match again."
        return "Ready: Match A → B."

    def _show_idle(self) -> None:
        if self.session.match is None and not (self.job is not None and self.job.running):
            self.readout.setText(self.idle_text())

    def _show(self) -> None:
        result = self.session.match
        if result is not None:
            self.readout.setText(result.describe())
        else:
            self.readout.setText(self.idle_text())
        self._shown = result if result is not None else self._shown
        self.show_box.blockSignals(True)
        self.show_box.setChecked(self.session.match_lines_visible)
        self.show_box.blockSignals(False)
