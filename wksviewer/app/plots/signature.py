"""Paper Fig. 4: the signatures of the pick, its best match and its true correspondent against
the descriptor's axis (log energy for the WKS, log time for the HKS), the band of eq. (11)
shaded and the Fields dock's energy marked."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ...core.descriptors import DESCRIPTOR_NAMES

__all__ = ["SignatureDrawing", "signature_axes", "draw_signature", "draw_signatures",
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
    "shks": "HKS(x, t) / (c + Σ e^(−λt))   (1/area)",
}
_STYLES = {"pick": (PICK_COLOR, "-", 2.0), "best": (BEST_COLOR, "--", 1.6),
           "true": (TRUE_COLOR, ":", 2.2)}


@dataclass
class SignatureDrawing:
    """What :func:`draw_signature` drew.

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


def draw_signature(ax, axis: Optional[np.ndarray], kind: str, curves: dict, band=None,
                   marker: Optional[float] = None, log_y: bool = False,
                   message: str = "") -> SignatureDrawing:
    """Draw ``curves`` = {"pick" | "best" | "true": (label, (M,) values)} against ``axis``.

    ``band`` = (low, high) in axis units is shaded; ``marker`` draws a vertical line;
    ``log_y`` puts the values on a log scale (when all are positive). With no axis or no
    curves, ``message`` says what is missing.
    """
    drawn = SignatureDrawing()
    ax.clear()
    ax.set_xlabel(AXIS_LABELS.get(kind, "axis"))
    ax.set_ylabel(VALUE_LABELS.get(kind, "signature"))
    name = DESCRIPTOR_NAMES.get(kind, kind)
    if axis is None or not curves:
        ax.set_title(f"{name} signature (paper Fig. 4)", fontsize=10)
        ax.text(0.5, 0.5, message or "Pick a vertex to see its signature.",
                ha="center", va="center", transform=ax.transAxes, color="gray")
        return drawn
    for key in ("pick", "best", "true"):
        if key in curves:
            label, values = curves[key]
            values = np.asarray(values, np.float64)
            color, style, width = _STYLES[key]
            ax.plot(axis, values, style, color=color, lw=width, label=label)
            drawn.curves[key] = values
    if band is not None:
        ax.axvspan(band[0], band[1], color="#9aa5b1", alpha=0.25, lw=0,
                   label="band of eq. (11)" if kind == "wks" else "band of the L2 distance")
        drawn.band = (float(band[0]), float(band[1]))
    if marker is not None:
        ax.axvline(marker, color="#d0402b", lw=1.0, alpha=0.8,
                   label="e of the Fields dock" if kind == "wks" else "t of the Fields dock")
        drawn.marker = float(marker)
    if log_y:
        positive = [v[v > 0] for v in drawn.curves.values()]
        if all(p.size for p in positive):
            ax.set_yscale("log")
    ax.set_xlim(float(axis[0]), float(axis[-1]))
    ax.set_title(f"{name} signature of the picked vertex, its best match and its true "
                 f"correspondent (paper Fig. 4)", fontsize=10)
    ax.legend(fontsize=8, loc="best", framealpha=0.8)
    ax.grid(True, alpha=0.25)
    return drawn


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
