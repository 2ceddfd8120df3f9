"""Paper Fig. 4: the signatures of the pick, its best match and its true correspondent against
the descriptor's axis (log energy for the WKS, log time for the HKS), the band of eq. (11)
shaded and the Fields dock's energy marked.

:class:`SignatureArtists` makes the axes' artists once and afterwards changes only their data
(what a live view wants: a pick moves three curves, nothing is cleared and laid out again);
:func:`draw_signature` draws the figure in one go with it (what a saved figure wants).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from matplotlib.font_manager import FontProperties

from ...core.descriptors import DESCRIPTOR_NAMES

__all__ = ["SignatureDrawing", "SignatureArtists", "signature_axes", "draw_signature",
           "draw_signatures", "row_major",
           "PICK_COLOR", "BEST_COLOR", "TRUE_COLOR"]

#: Curve colors: the pick, its best match, its true correspondent (the paper's Fig. 4 draws
#: a point before the deformation in blue and after it in red).
PICK_COLOR = "#1f5fbf"
BEST_COLOR = "#d9a400"
TRUE_COLOR = "#1a9e3f"

AXIS_LABELS = {
    "wks": "log energy  e = log E   (E in 1/area, meshes at unit area)",
    "hks": "log time  log t   (t in area units, meshes at unit area)",
    "shks": "log time  log t   (t in area units, meshes at unit area)",
}
VALUE_LABELS = {
    "wks": "WKS(x, e)   (1/area)",
    "hks": "HKS(x, t)   (1/area)",
    # two short lines: a dock's axes are too short for the formula and its unit in one
    "shks": "HKS / (c + Σ e^(−λt))\n(1/area)",
}
_STYLES = {"pick": (PICK_COLOR, "-", 2.0), "best": (BEST_COLOR, "--", 1.6),
           "true": (TRUE_COLOR, ":", 2.2)}
_KEYS = ("pick", "best", "true")


@dataclass
class SignatureDrawing:
    """What was drawn.

    Attributes
    ----------
    curves : dict[str, (M,) float64]
        ``"pick"``, ``"best"``, ``"true"`` → the values drawn.
    band : (float, float) or None
        The shaded band, in axis units.
    marker : float or None
        The axis value of the vertical marker.
    """

    curves: dict = field(default_factory=dict)
    band: Optional[tuple[float, float]] = None
    marker: Optional[float] = None


def signature_axes(figure):
    """The one axes of the signature figure."""
    return figure.add_subplot()


class SignatureArtists:
    """The artists of the signature figure on ``ax``, made once; :meth:`update` changes them."""

    def __init__(self, ax):
        self.ax = ax
        self.lines = {}
        for key in _KEYS:
            color, style, width = _STYLES[key]
            (self.lines[key],) = ax.plot([], [], style, color=color, lw=width, visible=False)
        # the band: x in data units, y over the whole axes
        self.band = ax.axvspan(0.0, 1.0, color="#9aa5b1", alpha=0.25, lw=0, visible=False)
        self.marker = ax.axvline(0.0, color="#d0402b", lw=1.0, alpha=0.8, visible=False)
        self.message = ax.text(0.5, 0.5, "", ha="center", va="center", transform=ax.transAxes,
                               color="gray")
        ax.grid(True, alpha=0.25)
        self._kind = None
        self._titled = None
        self._legend_labels = None
        self._legend_handles = ()
        self._legend_columns = 3
        self._fits: dict = {}  # (label lengths, figure width) → columns that fit

    def update(self, axis: Optional[np.ndarray], kind: str, curves: dict, band=None,
               marker: Optional[float] = None, log_y: bool = False,
               message: str = "") -> SignatureDrawing:
        """Show ``curves`` = {"pick" | "best" | "true": (label, (M,) values)} against ``axis``.

        ``band`` = (low, high) in axis units is shaded; ``marker`` draws a vertical line;
        ``log_y`` puts the values on a log scale (when all are positive). With no axis or no
        curves, ``message`` says what is missing.
        """
        ax = self.ax
        drawn = SignatureDrawing()
        if kind != self._kind:
            ax.set_xlabel(AXIS_LABELS.get(kind, "axis"))
            ax.set_ylabel(VALUE_LABELS.get(kind, "signature"), fontsize=9)
            self._kind = kind
        name = DESCRIPTOR_NAMES.get(kind, kind)
        empty = axis is None or not curves
        # short: the legend above the axes says whose curves they are
        title = f"{name} signature (paper Fig. 4)" if empty else ""
        if title != self._titled:
            ax.set_title(title, fontsize=10)
            self._titled = title
        self.message.set_text(message or "Pick a vertex to see its signature." if empty else "")
        self.message.set_visible(empty)
        for key, line in self.lines.items():
            if not empty and key in curves:
                label, values = curves[key]
                values = np.asarray(values, np.float64)
                line.set_data(axis, values)
                line.set_label(label)
                line.set_visible(True)
                drawn.curves[key] = values
            else:
                line.set_visible(False)
                line.set_label("_hidden")
        show_band = not empty and band is not None
        if show_band:
            self.band.set_x(float(band[0]))
            self.band.set_width(float(band[1]) - float(band[0]))
            self.band.set_label("band of eq. (11)" if kind == "wks" else
                                "band of the L2 distance")
            drawn.band = (float(band[0]), float(band[1]))
        self.band.set_visible(show_band)
        if not show_band:
            self.band.set_label("_hidden")
        show_marker = not empty and marker is not None
        if show_marker:
            self.marker.set_xdata([marker, marker])
            self.marker.set_label("e of the Fields dock" if kind == "wks" else
                                  "t of the Fields dock")
            drawn.marker = float(marker)
        self.marker.set_visible(show_marker)
        if not show_marker:
            self.marker.set_label("_hidden")
        scale = "linear"
        if not empty and log_y:
            positive = [v[v > 0] for v in drawn.curves.values()]
            if all(p.size for p in positive):
                scale = "log"
        if ax.get_yscale() != scale:
            ax.set_yscale(scale)
        if not empty:
            ax.set_xlim(float(axis[0]), float(axis[-1]))
            self._value_limits(drawn.curves.values(), scale)
        self._legend(empty)
        return drawn

    def _value_limits(self, curves, scale: str) -> None:
        """The value axis: on a linear scale from 0 to a top that grows at once when a curve
        needs more and shrinks only when the curves use less than half of it (so picks one
        after the other keep their axis, and a live view redraws only its curves)."""
        ax = self.ax
        if scale == "log":
            ax.relim(visible_only=True)
            ax.autoscale_view(scalex=False)
            return
        values = [v[np.isfinite(v)] for v in curves]
        values = [v for v in values if v.size]
        if not values:
            return
        low = min(0.0, min(float(v.min()) for v in values))
        high = max(float(v.max()) for v in values)
        bottom, top = ax.get_ylim()
        if not (high <= top and high >= low + 0.5 * (top - low) and bottom <= low):
            top = high + 0.06 * (high - low) if high > low else low + 1.0
        ax.set_ylim(low - 0.04 * (top - low), top)

    def animated(self) -> list:
        """The artists a pick changes (drawn over a cached background by a live view)."""
        legend = self.ax.get_legend()
        return [*self.lines.values(), self.band, self.marker] + ([legend] if legend else [])

    def _legend(self, empty: bool, refit: bool = False) -> None:
        """The legend, above the axes (never over the curves), in as many columns (three at
        most) as fit the figure's width: made again when the artists it lists or its columns
        change, its texts changed in place when only they do. ``refit``: the figure was
        resized, count the columns again."""
        ax = self.ax
        handles = tuple([] if empty else [a for a in (*self.lines.values(), self.band,
                                                      self.marker) if a.get_visible()])
        labels = tuple(h.get_label() for h in handles)
        legend = ax.get_legend()
        if labels == self._legend_labels and not refit:
            return
        columns = self._columns_that_fit(labels) if handles else 3
        order = row_major(len(handles), columns)
        if legend is not None and handles == self._legend_handles \
                and columns == self._legend_columns:
            for text, i in zip(legend.get_texts(), order):
                text.set_text(labels[i])
        else:
            if legend is not None:
                legend.remove()
            if handles:
                ax.legend([handles[i] for i in order], [labels[i] for i in order],
                          ncols=columns, mode="expand", **LEGEND_STYLE)
        self._legend_handles = handles
        self._legend_labels = labels
        self._legend_columns = columns

    def refit_legend(self) -> bool:
        """After a resize: the legend's columns for the new width. True if they changed."""
        before = self._legend_columns
        self._legend(not any(line.get_visible() for line in self.lines.values()), refit=True)
        return self._legend_columns != before

    def _columns_that_fit(self, labels) -> int:
        """The most columns (3, 2, 1) whose widest entries, side by side, fit the axes' likely
        width: a narrow dock puts the legend on more rows instead of
        printing its entries over each other (and squeezing the axes to make room)."""
        figure = self.ax.figure
        # one measurement per length of labels and width, not one per pick (~1.7 ms each)
        key = (tuple(len(label) for label in labels), round(figure.bbox.width))
        if key not in self._fits:
            self._fits[key] = self._measure_columns(labels)
        return self._fits[key]

    def _measure_columns(self, labels) -> int:
        figure = self.ax.figure
        renderer = figure.canvas.get_renderer()
        # the legend spans the axes (mode "expand"), which get what the y label and its ticks
        # leave of the figure; a fit counted on more room left the widest entries overlapping
        # at the edge, and the layout then squeezed the axes to make room for them
        available = 0.75 * figure.bbox.width
        font = FontProperties(size=LEGEND_STYLE["fontsize"])
        sizes = [renderer.get_text_width_height_descent(label, font, ismath=False)[0]
                 for label in labels]
        points = figure.dpi / 72.0
        unit = LEGEND_STYLE["fontsize"] * points  # legend spacings are in font sizes
        entry = (LEGEND_STYLE["handlelength"] + 0.8) * unit  # the line sample and its gap
        for columns in (3, 2, 1):
            rows = [sizes[i::columns] for i in range(columns)]
            widest = [max(r) for r in rows if r]
            need = sum(w + entry for w in widest) + (len(widest) - 1) * \
                LEGEND_STYLE["columnspacing"] * unit + 0.8 * unit  # (its border pad)
            if need <= available:
                return columns
        return 1


def row_major(n: int, columns: int) -> list:
    """The order to give a legend of ``n`` entries in ``columns`` so that they read along its
    rows (pick, best match, true correspondent on the first): matplotlib fills its columns
    top to bottom, the first ``n % columns`` one entry longer (``np.array_split``)."""
    return [i for j in range(columns) for i in range(j, n, columns)]


#: How the Signature legend above the axes looks (its columns are counted to fit).
LEGEND_STYLE = dict(fontsize=7.5, loc="lower left", bbox_to_anchor=(0.0, 1.01, 1.0, 0.1),
                    frameon=False, borderaxespad=0.0, handlelength=1.8, columnspacing=1.0)


def draw_signature(ax, axis: Optional[np.ndarray], kind: str, curves: dict, band=None,
                   marker: Optional[float] = None, log_y: bool = False,
                   message: str = "") -> SignatureDrawing:
    """Draw the signature figure on ``ax`` in one go (see :meth:`SignatureArtists.update`)."""
    return SignatureArtists(ax).update(axis, kind, curves, band, marker, log_y, message)


def draw_signatures(ax, axis: np.ndarray, kind: str, curves, title: str = "",
                    divider: Optional[float] = None, log_y: bool = False) -> SignatureDrawing:
    """Draw any number of signatures against ``axis`` (the paper's Fig. 1: four points of one
    shape).

    Parameters
    ----------
    curves : sequence of (label, (M,) values, color, line style)
    divider : float, optional
        An axis value marked by a vertical line (e.g. where small energies end).
    log_y : bool
        Values on a log scale (when all are positive).

    Returns
    -------
    SignatureDrawing
        ``curves`` keyed by label.
    """
    drawn = SignatureDrawing()
    ax.clear()
    ax.set_xlabel(AXIS_LABELS.get(kind, "axis"))
    ax.set_ylabel(VALUE_LABELS.get(kind, "signature"))
    for label, values, color, style in curves:
        values = np.asarray(values, np.float64)
        ax.plot(axis, values, style, color=color, lw=1.8, label=label)
        drawn.curves[label] = values
    if divider is not None:
        ax.axvline(divider, color="0.45", lw=0.9, ls=":")
        drawn.marker = float(divider)
    if log_y and all((v > 0).all() for v in drawn.curves.values()):
        ax.set_yscale("log")
    ax.set_xlim(float(axis[0]), float(axis[-1]))
    ax.set_title(title or f"{DESCRIPTOR_NAMES.get(kind, kind)} signatures", fontsize=10)
    ax.legend(fontsize=8, loc="best", framealpha=0.8)
    ax.grid(True, alpha=0.25)
    return drawn
