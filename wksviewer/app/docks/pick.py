"""The Pick dock: what the pick is, its best match, its true correspondent and rank, the
descriptor's grid and both spectra, in words."""

from __future__ import annotations

from qtpy.QtCore import Qt
from qtpy.QtWidgets import QLabel, QScrollArea

from ..session import SLOT_NAMES
from ._base import Dock

__all__ = ["PickDock", "pick_text"]


def pick_text(session) -> str:
    """The dock's text (rich text, lines joined by ``<br>``) for ``session`` as it is now."""
    s = session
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
                text += (f", rank {info['true_rank'] + 1:,} of {n:,} "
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
    return "<br>".join(lines)


class PickDock(Dock):
    name = "pick"
    title = "Pick"
    area = "right"
    front = True  # in front of the tabs of the pair's tools below Steer

    def __init__(self, host):
        super().__init__(host)
        self.info_label = QLabel(self)
        self.info_label.setTextFormat(Qt.RichText)
        self.info_label.setTextInteractionFlags(Qt.TextSelectableByMouse)
        self.info_label.setAlignment(Qt.AlignTop | Qt.AlignLeft)
        self.info_label.setWordWrap(True)
        self.info_label.setMargin(6)
        # the text grows and shrinks with every pick: it scrolls inside the dock instead of
        # resizing it (which pushed and clipped the docks beside it)
        self.scroll = QScrollArea(self)
        self.scroll.setWidgetResizable(True)
        self.scroll.setFrameShape(QScrollArea.NoFrame)
        self.scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarAlwaysOff)
        self.scroll.setWidget(self.info_label)
        self.setWidget(self.scroll)
        self._connect("distances_changed", "correspondence_changed")
        self.refresh()

    def refresh(self) -> None:
        self.info_label.setText(pick_text(self.session))
