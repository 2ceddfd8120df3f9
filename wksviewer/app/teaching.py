"""The teaching views: what the WKS is, not only what it does.

Three docks, each a view of the session (they read it and never compute a descriptor of
their own; the few curves they draw come from :mod:`wksviewer.core.teaching`):

* **Signature** (paper Fig. 4): the picked vertex's signature, its best match's and its true
  correspondent's against log energy (WKS) or log time (HKS, scaled HKS), the band of
  eq. (11) shaded, the energy of the Fields dock marked.
* **Spectrum** (Fig. 3 and Sec. 1.3): both meshes' eigenvalues on a log scale, their
  log-ratio against the σ of the filters, and the filter banks over λ: the WKS's log-normal
  band-pass filters f_E² for energies of the band beside the HKS's low-pass e^(−λt).
* **Fields** (Fig. 2 and the eigenfunctions): both meshes colored by WKS(·, e) for one energy
  e on a slider (or HKS(·, t)), or by φ_k for k on a slider, with the note that φ_k's sign
  and, for repeated eigenvalues, its basis are arbitrary.

File → Examples opens the demo pair and the teaching shapes made in code (sphere, ellipsoid,
torus). The window offers no menu hook besides ``window.menu(title)``, so the first teaching
dock factory adds that submenu to the File menu (:func:`install_examples_menu`).

The plotting widgets take arrays (``SignaturePlot.show``, ``SpectrumPlot.show``,
``FieldView.show_field``) and hold what they drew in attributes, so tests can compare it
with what the core computes.
"""

from __future__ import annotations

import logging
from typing import Optional, Sequence

import numpy as np
from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter
from qtpy.QtCore import QEvent, Qt, QTimer
from qtpy.QtWidgets import (QCheckBox, QComboBox, QDockWidget, QHBoxLayout, QLabel, QMenu,
                            QVBoxLayout, QWidget)
from superqt import QLabeledSlider
from superqt.utils import qthrottled

from ..core.descriptors import DESCRIPTOR_NAMES
from ..core.teaching import (band_samples, eigenvalue_cluster, heat_filters,
                             log_eigenvalue_ratio, log_normal_filters)

__all__ = ["SignaturePlot", "SpectrumPlot", "FieldView", "SignatureDock", "SpectrumDock",
           "FieldsDock", "make_signature_dock", "make_spectrum_dock", "make_fields_dock",
           "install_examples_menu", "open_example", "EXAMPLE_TITLES", "register"]

log = logging.getLogger(__name__)

SLOT_NAMES = ("A", "B")
#: Curve colors: the pick, its best match, its true correspondent (the paper's Fig. 4 draws
#: a point before the deformation in blue and after it in red).
PICK_COLOR = "#1f5fbf"
BEST_COLOR = "#d9a400"
TRUE_COLOR = "#1a9e3f"
SLOT_COLORS = ("#1f5fbf", "#d0402b")
HEAT_COLOR = "#8a3fbf"
SLIDER_THROTTLE_MS = 40

_AXIS_LABELS = {
    "wks": "log energy  e = log E   (E in 1/area, meshes at unit area)",
    "hks": "log time  log t   (t in area units, meshes at unit area)",
    "shks": "log time  log t   (t in area units, meshes at unit area)",
}
_VALUE_LABELS = {
    "wks": "WKS(x, e)   (1/area)",
    "hks": "HKS(x, t)   (1/area)",
    "shks": "HKS(x, t) / (c + Σ e^(−λt))   (1/area)",
}


def _draw(widget) -> None:
    """Draw a plot widget's canvas now if it is on screen, else when it is shown (a hidden
    tab has no size to lay the axes out in, and drawing it costs time for nothing)."""
    if widget.isVisible() and widget.canvas.width() > 0 and widget.canvas.height() > 0:
        widget.canvas.draw_idle()
    else:
        widget.canvas_dirty = True


class _PlotWidget(QWidget):
    canvas_dirty = False

    def showEvent(self, event):  # noqa: N802 - Qt's name
        super().showEvent(event)
        if self.canvas_dirty:
            self.canvas_dirty = False
            self.canvas.draw_idle()


def _canvas(parent, width=6.0, height=3.0):
    figure = Figure(figsize=(width, height), layout="constrained")
    canvas = FigureCanvasQTAgg(figure)
    canvas.setParent(parent)
    canvas.setMinimumHeight(170)
    return figure, canvas


# ============================================================================ plot widgets

class SignaturePlot(_PlotWidget):
    """Signature curves against the descriptor axis (paper Fig. 4).

    Attributes
    ----------
    curves : dict[str, ndarray]
        What was drawn last: ``"pick"``, ``"best"``, ``"true"`` → (M,) values.
    band : (float, float) or None
        The shaded band, in axis units.
    marker : float or None
        The axis value of the vertical marker (the Fields dock's energy).
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        self.figure, self.canvas = _canvas(self, 6.0, 2.8)
        self.axes = self.figure.add_subplot()
        self.log_y = QCheckBox("log scale", self)
        self.log_y.setToolTip("Draw the signature values on a log scale")
        self.log_y.toggled.connect(lambda _: self._redraw())
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.canvas, 1)
        row = QHBoxLayout()
        row.addStretch(1)
        row.addWidget(self.log_y)
        layout.addLayout(row)
        self.curves: dict[str, np.ndarray] = {}
        self.band = None
        self.marker = None
        self._last = None
        self.show(None, "wks", {}, None)

    def show(self, axis: Optional[np.ndarray], kind: str, curves: dict, band=None,
             marker: Optional[float] = None, message: str = "") -> None:
        """Draw ``curves`` = {"pick" | "best" | "true": (label, (M,) values)} against ``axis``.

        ``band`` = (low, high) in axis units is shaded; ``marker`` draws a vertical line.
        With no axis, ``message`` says what is missing.
        """
        self._last = (axis, kind, curves, band, marker, message)
        self._redraw()

    def _redraw(self) -> None:
        axis, kind, curves, band, marker, message = self._last
        ax = self.axes
        ax.clear()
        self.curves = {}
        self.band = None
        self.marker = None
        ax.set_xlabel(_AXIS_LABELS.get(kind, "axis"))
        ax.set_ylabel(_VALUE_LABELS.get(kind, "signature"))
        name = DESCRIPTOR_NAMES.get(kind, kind)
        if axis is None or not curves:
            ax.set_title(f"{name} signature (paper Fig. 4)", fontsize=10)
            ax.text(0.5, 0.5, message or "Pick a vertex to see its signature.",
                    ha="center", va="center", transform=ax.transAxes, color="gray")
            _draw(self)
            return
        styles = {"pick": (PICK_COLOR, "-", 2.0), "best": (BEST_COLOR, "--", 1.6),
                  "true": (TRUE_COLOR, ":", 2.2)}
        for key in ("pick", "best", "true"):
            if key in curves:
                label, values = curves[key]
                values = np.asarray(values, np.float64)
                color, style, width = styles[key]
                ax.plot(axis, values, style, color=color, lw=width, label=label)
                self.curves[key] = values
        if band is not None:
            ax.axvspan(band[0], band[1], color="#9aa5b1", alpha=0.25, lw=0,
                       label="band of eq. (11)" if kind == "wks" else "band of the L2 distance")
            self.band = (float(band[0]), float(band[1]))
        if marker is not None:
            ax.axvline(marker, color="#d0402b", lw=1.0, alpha=0.8,
                       label="e of the Fields dock" if kind == "wks" else "t of the Fields dock")
            self.marker = float(marker)
        if self.log_y.isChecked():
            positive = [v[v > 0] for v in self.curves.values()]
            if all(p.size for p in positive):
                ax.set_yscale("log")
        ax.set_xlim(float(axis[0]), float(axis[-1]))
        ax.set_title(f"{name} signature of the picked vertex, its best match and its true "
                     f"correspondent (paper Fig. 4)", fontsize=10)
        ax.legend(fontsize=8, loc="best", framealpha=0.8)
        ax.grid(True, alpha=0.25)
        _draw(self)


class SpectrumPlot(_PlotWidget):
    """Eigenvalues (Fig. 3), their log-ratio, and the filter banks of the WKS and the HKS.

    Attributes
    ----------
    eigenvalues : list of (k,) arrays as drawn, one per mesh
    ratio : (k,) array or None, log(λ_B/λ_A)
    wks_curves : (L, F) array or None, f_E(λ)² on :attr:`filter_lambdas` for :attr:`wks_energies`
    heat_curves : (L, T) array or None, exp(−λ t) on :attr:`filter_lambdas` for :attr:`heat_times`
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        self.figure, self.canvas = _canvas(self, 9.0, 4.6)
        grid = self.figure.add_gridspec(2, 2)
        self.ax_evals = self.figure.add_subplot(grid[0, 0])
        self.ax_ratio = self.figure.add_subplot(grid[0, 1])
        self.ax_wks = self.figure.add_subplot(grid[1, 0])
        self.ax_heat = self.figure.add_subplot(grid[1, 1], sharex=self.ax_wks)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.canvas, 1)
        self.canvas.setMinimumHeight(260)
        self.eigenvalues: list[np.ndarray] = []
        self.ratio = None
        self.filter_lambdas = None
        self.wks_energies = None
        self.wks_curves = None
        self.heat_times = None
        self.heat_curves = None
        self.sigma = None
        self.show([], [], None, None, None)

    def show(self, spectra_evals: Sequence[np.ndarray], names: Sequence[str], energies,
             sigma: Optional[float], times, band_energies=None) -> None:
        """Draw the eigenvalues of each mesh and the two filter banks.

        Parameters
        ----------
        spectra_evals : list of (k_i,) eigenvalues (unit area), one per mesh
        names : list of str, one per mesh
        energies : (F,) log energies of the WKS filters to draw, or None
        sigma : float or None, the filters' width (log-energy units)
        times : (T,) diffusion times of the HKS filters to draw, or None
        band_energies : (low, high) or None, the band in log energy, shaded in the ratio plot
        """
        for ax in (self.ax_evals, self.ax_ratio, self.ax_wks, self.ax_heat):
            ax.clear()
        self.eigenvalues = [np.asarray(e, np.float64) for e in spectra_evals]
        self.ratio = None
        self.filter_lambdas = self.wks_curves = self.heat_curves = None
        self.wks_energies = None if energies is None else np.asarray(energies, np.float64)
        self.heat_times = None if times is None else np.asarray(times, np.float64)
        self.sigma = sigma

        ax = self.ax_evals
        ax.set_title("Eigenvalues λ_k, log scale (paper Fig. 3)", fontsize=9)
        ax.set_xlabel("index k", fontsize=8)
        ax.set_ylabel("λ_k  (1/area)", fontsize=8)
        if not self.eigenvalues:
            for a in (self.ax_evals, self.ax_ratio, self.ax_wks, self.ax_heat):
                a.text(0.5, 0.5, "No spectrum yet.", ha="center", va="center",
                       transform=a.transAxes, color="gray")
            _draw(self)
            return
        for i, (values, name) in enumerate(zip(self.eigenvalues, names)):
            k = np.arange(1, values.shape[0] + 1)
            ax.plot(k, values, "o", ms=3.0 if i == 0 else 2.2, mfc="none" if i == 0 else None,
                    color=SLOT_COLORS[i % 2], label=name)
        ax.set_yscale("log")
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.legend(fontsize=7, loc="lower right")
        ax.grid(True, which="both", alpha=0.2)

        ax = self.ax_ratio
        ax.set_title("How far each eigenvalue moved from A to B", fontsize=9)
        ax.set_xlabel("index k", fontsize=8)
        ax.set_ylabel("log(λ_k(B)/λ_k(A))", fontsize=8)
        if len(self.eigenvalues) >= 2:
            self.ratio = log_eigenvalue_ratio(self.eigenvalues[0], self.eigenvalues[1])
            k = np.arange(1, self.ratio.shape[0] + 1)
            ax.plot(k, self.ratio, ".", ms=3, color="#444444", label="one dot per k")
            ax.axhline(0.0, color="black", lw=0.6)
            if sigma is not None:
                ax.axhspan(-sigma, sigma, color=SLOT_COLORS[0], alpha=0.12,
                           label=f"±σ of the WKS filters (σ = {sigma:.3g})")
            ax.legend(fontsize=7, loc="upper right", framealpha=0.7)
            ax.grid(True, alpha=0.2)
        else:
            ax.text(0.5, 0.5, "Open a second mesh to compare spectra.", ha="center",
                    va="center", transform=ax.transAxes, color="gray")

        first = min(float(v[0]) for v in self.eigenvalues)
        last = max(float(v[-1]) for v in self.eigenvalues)
        lambdas = np.geomspace(first / 2, last * 2, 600)
        self.filter_lambdas = lambdas
        reference = self.eigenvalues[0]
        ax = self.ax_wks
        ax.set_title("WKS: band-pass filters f_E(λ)², energies of the band", fontsize=9)
        ax.set_xlabel("eigenvalue λ  (1/area)", fontsize=8)
        ax.set_ylabel("weight", fontsize=8)
        if self.wks_energies is not None and sigma is not None:
            self.wks_curves = log_normal_filters(lambdas, self.wks_energies, sigma)
            colors = _ramp(len(self.wks_energies))
            for j, e in enumerate(self.wks_energies):
                ax.plot(lambdas, self.wks_curves[:, j], color=colors[j], lw=1.3,
                        label=f"e = {e:.2f}" if j in (0, len(self.wks_energies) - 1) else None)
            ax.legend(fontsize=6, loc="upper left")
        else:
            ax.text(0.5, 0.5, "Choose the WKS to see its filters.", ha="center", va="center",
                    transform=ax.transAxes, color="gray")
        _rug(ax, reference, SLOT_COLORS[0])
        ax.set_xscale("log")
        ax.set_ylim(-0.08, 1.08)
        ax.grid(True, which="major", alpha=0.2)

        ax = self.ax_heat
        ax.set_title("HKS: low-pass filters e^(−λt), all keep the lowest λ", fontsize=9)
        ax.set_xlabel("eigenvalue λ  (1/area)", fontsize=8)
        ax.set_ylabel("weight", fontsize=8)
        if self.heat_times is not None:
            self.heat_curves = heat_filters(lambdas, self.heat_times)
            colors = _ramp(len(self.heat_times), "Purples")
            for j, t in enumerate(self.heat_times):
                ax.plot(lambdas, self.heat_curves[:, j], color=colors[j], lw=1.3,
                        label=f"t = {t:.2g}" if j in (0, len(self.heat_times) - 1) else None)
            ax.legend(fontsize=6, loc="upper right")
        _rug(ax, reference, SLOT_COLORS[0])
        ax.set_xscale("log")
        ax.set_ylim(-0.08, 1.08)
        ax.grid(True, which="major", alpha=0.2)
        for a in (self.ax_evals, self.ax_ratio, self.ax_wks, self.ax_heat):
            a.tick_params(labelsize=7)
        _draw(self)


def _ramp(n: int, name: str = "Blues"):
    import matplotlib

    cmap = matplotlib.colormaps[name]
    return [cmap(0.35 + 0.6 * i / max(n - 1, 1)) for i in range(n)]


def _rug(ax, values, color) -> None:
    """Ticks at the eigenvalues along the bottom: where the filters pick up weight."""
    ax.plot(values, np.full(values.shape[0], -0.04), "|", color=color, ms=6, alpha=0.6,
            label=None)


class FieldView(QWidget):
    """Both meshes side by side, colored by one scalar field each (own viewports, so the main
    view's distances stay as they are).

    Attributes
    ----------
    fields : list of (n,) float64 or None
        The arrays that reached the two surfaces.
    color_range : (float, float)
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        from pyvistaqt import QtInteractor

        self.plotter = QtInteractor(self, shape=(1, 2), border=False, auto_update=False)
        self.plotter.setMinimumSize(320, 160)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.plotter, 1)
        self.meshes = [None, None]
        self.surfaces = [None, None]
        self.actors = [None, None]
        self.fields: list[Optional[np.ndarray]] = [None, None]
        self.color_range = (0.0, 1.0)
        self.colormap = "inferno"
        self.title = ""
        self.log_scale = False
        self._markers = [None, None]
        for renderer in self.plotter.renderers:
            renderer.set_background("#26292e", top="#3b4048")
        # VTK's own one-letter keys (w, s, e, q, …) must not steal the window's shortcuts
        self.plotter.iren.interactor.RemoveObservers("CharEvent")
        self.plotter.renderers[1].camera = self.plotter.renderers[0].camera

    def set_meshes(self, meshes, camera=None) -> None:
        """Show the two meshes (core Meshes or None), uncolored; a new mesh resets the view
        (from ``camera``'s direction when given)."""
        import pyvista as pv

        changed = False
        for slot in (0, 1):
            mesh = meshes[slot] if slot < len(meshes) else None
            if mesh is self.meshes[slot]:
                continue
            self.plotter.subplot(0, slot)
            name = f"field-surface-{slot}"
            self.plotter.remove_actor(name, reset_camera=False)
            self.plotter.remove_actor(f"field-marker-{slot}", reset_camera=False)
            self._markers[slot] = None
            self.meshes[slot] = mesh
            self.fields[slot] = None
            changed = True
            if mesh is None:
                self.surfaces[slot] = self.actors[slot] = None
                continue
            surface = pv.PolyData.from_regular_faces(np.asarray(mesh.vertices),
                                                     np.asarray(mesh.faces))
            surface.point_data["field"] = np.zeros(mesh.n_vertices)
            actor = self.plotter.add_mesh(surface, scalars="field", cmap=self.colormap,
                                          name=name, show_scalar_bar=False, reset_camera=False,
                                          pickable=False, smooth_shading=True)
            actor.GetMapper().ScalarVisibilityOff()
            self.surfaces[slot], self.actors[slot] = surface, actor
        if changed:
            self.reset_view(camera)

    def reset_view(self, camera=None) -> None:
        """Fit both meshes; with ``camera`` (a vtkCamera, say the main view's) look from
        its direction first, so both views show the meshes the same way round."""
        renderer = self.plotter.renderers[0]
        if camera is not None:
            own = renderer.GetActiveCamera()
            own.SetPosition(camera.GetPosition())
            own.SetFocalPoint(camera.GetFocalPoint())
            own.SetViewUp(camera.GetViewUp())
        present = [m for m in self.meshes if m is not None]
        if present:
            points = np.vstack([m.vertices for m in present])
            low, high = points.min(axis=0), points.max(axis=0)
            renderer.ResetCamera([low[0], high[0], low[1], high[1], low[2], high[2]])
            renderer.GetActiveCamera().Zoom(1.4)  # the bounding sphere leaves wide margins
        self.render()

    def show_field(self, fields, title: str, colormap: str = "inferno",
                   symmetric: bool = False, shared: bool = True, log_scale: bool = False) -> None:
        """Color each surface by its (n,) field (None leaves it plain gray).

        ``symmetric`` centres the color range on zero (for φ_k); ``shared`` gives both
        surfaces one range (equal colors mean equal values), otherwise each its own;
        ``log_scale`` maps colors on a log scale (positive fields only).
        """
        self.title = title
        self.log_scale = bool(log_scale) and not symmetric and all(
            f is None or float(np.min(f)) > 0 for f in fields)
        for actor in self.actors:
            if actor is not None:
                # linear first: a log table must never hold the previous (signed) range
                actor.GetMapper().GetLookupTable().SetScaleToLinear()
        if colormap != self.colormap:
            self.colormap = colormap
            for actor in self.actors:
                if actor is not None:
                    actor.mapper.lookup_table.apply_cmap(colormap)
        present = [np.asarray(f, np.float64) for f in fields if f is not None]
        ranges = []
        for slot in (0, 1):
            field = fields[slot] if slot < len(fields) else None
            surface, actor = self.surfaces[slot], self.actors[slot]
            if surface is None:
                self.fields[slot] = None
                continue
            if field is None:
                self.fields[slot] = None
                actor.GetMapper().ScalarVisibilityOff()
                continue
            values = np.asarray(field, np.float64)
            self.fields[slot] = values
            surface.point_data["field"] = values
            actor.GetMapper().ScalarVisibilityOn()
            ranges.append(_range([values] if not shared else present, symmetric))
            actor.GetMapper().SetScalarRange(*ranges[-1])
            table = actor.GetMapper().GetLookupTable()
            table.SetRange(*ranges[-1])
            if self.log_scale:
                table.SetScaleToLog10()
        if ranges:
            self.color_range = ranges[0]
        for slot in (0, 1):
            self._caption(slot)
        self.render()

    def _caption(self, slot: int) -> None:
        """Top-left text of a viewport: which mesh, which field, its color range."""
        self.plotter.subplot(0, slot)
        name = f"field-caption-{slot}"
        mesh = self.meshes[slot]
        if mesh is None:
            self.plotter.remove_actor(name, reset_camera=False)
            return
        text = f"{SLOT_NAMES[slot]}: {mesh.name}"
        field = self.fields[slot]
        if field is not None and self.title:
            low, high = self.actors[slot].GetMapper().GetScalarRange()
            scale = "log colors" if self.log_scale else "colors"
            text += f"\n{self.title}\n{scale} {low:.3g} … {high:.3g}"
        self.plotter.add_text(text, position="upper_left", font_size=8, color="white",
                              name=name)

    def show_markers(self, points) -> None:
        """One white dot per viewport at ``points[slot]`` ((3,) or None): the pick."""
        import pyvista as pv

        for slot in (0, 1):
            point = points[slot] if slot < len(points) else None
            name = f"field-marker-{slot}"
            if point is None or self.meshes[slot] is None:
                if self._markers[slot] is not None:
                    self._markers[slot].SetVisibility(False)
                continue
            self.plotter.subplot(0, slot)
            self._markers[slot] = self.plotter.add_mesh(
                pv.PolyData(np.asarray(point, np.float64).reshape(1, 3)), color="white",
                point_size=14, render_points_as_spheres=True, name=name, pickable=False,
                reset_camera=False, show_scalar_bar=False)
        self.render()

    def render(self) -> None:
        for renderer in self.plotter.renderers:
            renderer.ResetCameraClippingRange()
        self.plotter.render()

    def screenshot(self) -> np.ndarray:
        return self.plotter.screenshot(None, return_img=True)

    def close_plotter(self) -> None:
        if not getattr(self.plotter, "_closed", False):
            self.plotter.close()


def _range(values, symmetric: bool) -> tuple[float, float]:
    low = min(float(v.min()) for v in values)
    high = max(float(v.max()) for v in values)
    if symmetric:
        bound = max(abs(low), abs(high)) or 1.0
        return -bound, bound
    if not high > low:
        high = low + (abs(low) or 1.0) * 1e-6
    return low, high


# ============================================================================ docks

class _SessionDock(QDockWidget):
    """A dock that follows a window's session; subclasses implement :meth:`refresh`."""

    def __init__(self, title: str, name: str, window, area: str):
        super().__init__(title, window)
        self.setObjectName(name)
        self.setProperty("dock_area", area)
        self.window_ = window
        self.session = window.session

    def _connect(self, *event_names, slot=None) -> None:
        slot = slot or (lambda *_: self.refresh())
        for name in event_names:
            getattr(self.session, name).connect(slot)


class SignatureDock(_SessionDock):
    """Paper Fig. 4 for the pick: its signature, its best match's, its true correspondent's."""

    def __init__(self, window, fields: Optional["FieldsDock"] = None):
        super().__init__("Signature", "teaching-signature", window, "bottom")
        self.plot = SignaturePlot(self)
        self.setWidget(self.plot)
        self.fields = fields
        # the session recomputes distances after every pick, band, descriptor or
        # correspondence change, so this one event covers them all
        self._connect("distances_changed")
        self.refresh()

    def refresh(self) -> None:
        s = self.session
        d = s.descriptors
        kind = s.parameters.kind
        if d is None:
            self.plot.show(None, kind, {}, message="No descriptors yet: open a mesh and wait "
                                                   "for its spectrum.")
            return
        pick = s.pick
        if pick is None or not s.slots[pick.slot].ready:
            self.plot.show(d.axis, d.kind, {}, message="Click a vertex to see its signature.")
            return
        curves = {"pick": (f"picked: {SLOT_NAMES[pick.slot]} vertex {pick.vertex}",
                           s.slots[pick.slot].values32[pick.vertex])}
        other = 1 - pick.slot
        if s.matches is not None and s.matches.indices.size and s.slots[other].ready:
            best = int(s.matches.indices[0])
            curves["best"] = (f"best match: {SLOT_NAMES[other]} vertex {best} "
                              f"(d = {float(s.matches.distances[0]):.3g})",
                              s.slots[other].values32[best])
        true = s.true_correspondent()
        if true is not None and s.slots[other].ready:
            rank = s.rank_of(true)
            text = f"true correspondent: {SLOT_NAMES[other]} vertex {true}"
            if rank is not None:
                text += f" (rank {rank})"
            curves["true"] = (text, s.slots[other].values32[true])
        start, stop = s.band_columns
        band = (float(d.axis[start]), float(d.axis[stop - 1]))
        marker = self.fields.marker_value() if self.fields is not None else None
        self.plot.show(d.axis, d.kind, curves, band, marker)


class SpectrumDock(_SessionDock):
    """Paper Fig. 3 and the filter banks of Sec. 1.3."""

    def __init__(self, window):
        super().__init__("Spectrum", "teaching-spectrum", window, "bottom")
        self.plot = SpectrumPlot(self)
        self.setWidget(self.plot)
        # new meshes and spectra end in new descriptors; of the parameters only the band
        # (which changes no descriptor) needs its own event
        self._connect("descriptors_changed")
        self._connect("parameters_changed",
                      slot=lambda names: self.refresh() if "band" in names else None)
        self.refresh()

    def refresh(self) -> None:
        s = self.session
        evals, names = [], []
        for slot, current in enumerate(s.slots):
            if current.spectrum is not None and current.mesh is not None:
                evals.append(current.spectrum.evals)
                names.append(f"{SLOT_NAMES[slot]}: {current.mesh.name}")
        d = s.descriptors
        energies = sigma = times = band = None
        if d is not None:
            from ..core.signatures import EnergyGrid, energy_grid, time_grid

            spectra = [c.spectrum for c in s.slots if c.spectrum is not None]
            columns = s.band_columns
            picks = band_samples(d.axis.shape[0], columns)
            if isinstance(d.grid, EnergyGrid):
                energies, sigma = d.grid.energies[picks], d.grid.sigma
                band = (float(d.axis[columns[0]]), float(d.axis[columns[1] - 1]))
                time = time_grid(*spectra, n_times=s.parameters.n_energies)
            else:
                time = d.grid
                # the WKS filters of the paper's σ, for comparison with the HKS's
                grid = energy_grid(*spectra, n_energies=s.parameters.n_energies,
                                   variance=s.parameters.variance)
                energies = grid.energies[band_samples(len(grid), None)]
                sigma = grid.sigma
            times = time.times[band_samples(len(time), None, at_most=7)]
        self.plot.show(evals, names, energies, sigma, times, band)


class FieldsDock(_SessionDock):
    """Both meshes colored by WKS(·, e) (paper Fig. 2) or by an eigenfunction φ_k."""

    MODES = ("energy", "eigenfunction")

    def __init__(self, window):
        super().__init__("Fields", "teaching-fields", window, "bottom")
        body = QWidget(self)
        layout = QVBoxLayout(body)
        layout.setContentsMargins(4, 2, 4, 2)
        layout.setSpacing(2)
        top = QHBoxLayout()
        self.mode_box = QComboBox(body)
        self.mode_box.addItem("Energy field: WKS(·, e) (paper Fig. 2)", "energy")
        self.mode_box.addItem("Eigenfunction φ_k", "eigenfunction")
        self.mode_box.currentIndexChanged.connect(lambda _: self.refresh())
        top.addWidget(self.mode_box)
        self.slider_label = QLabel(body)
        top.addWidget(self.slider_label, 1)
        layout.addLayout(top)
        self.view = FieldView(body)
        layout.addWidget(self.view, 1)
        self.slider = QLabeledSlider(Qt.Horizontal, body)
        self.slider.setRange(0, 0)
        self._throttled = qthrottled(lambda _: self.refresh(), timeout=SLIDER_THROTTLE_MS,
                                     parent=self)
        self.slider.valueChanged.connect(self._throttled)
        layout.addWidget(self.slider)
        self.note = QLabel(body)
        self.note.setWordWrap(True)
        self.note.setTextFormat(Qt.RichText)
        font = self.note.font()
        font.setPointSizeF(font.pointSizeF() * 0.9)
        self.note.setFont(font)
        layout.addWidget(self.note)
        self.setWidget(body)
        # each mode keeps its own place: (energy column, k counting from 1)
        self._index = {"energy": None, "eigenfunction": 1}
        self._slider_mode = None  # the mode whose value the slider holds now
        self.signature: Optional[SignatureDock] = None
        window.installEventFilter(self)
        self._stale = False
        self.visibilityChanged.connect(self._on_visibility)
        # meshes, spectra and swaps all end in new descriptors
        self._connect("descriptors_changed")
        self._connect("pick_changed", "correspondence_changed", slot=lambda *_: self._markers())
        self.refresh()

    def _on_visibility(self, visible: bool) -> None:
        # Qt says here when the dock is shown again, or its tab comes to the front
        if visible and self._stale:
            self.refresh()

    def resizeEvent(self, event):  # noqa: N802 - Qt's name
        super().resizeEvent(event)
        # a dock laid out for the first time gets its size here, maybe after a refresh
        # found it without one
        if self._stale and self._on_screen():
            self.refresh()

    def _on_screen(self) -> bool:
        """Shown and not a tab behind another (that one is "visible" but has no region)."""
        return self.isVisible() and not self.visibleRegion().isEmpty()

    def _main_camera(self):
        scene = getattr(self.window_, "scene", None)
        try:
            return scene.renderers[0].GetActiveCamera()
        except (AttributeError, IndexError):
            return None

    @property
    def mode(self) -> str:
        return self.mode_box.currentData()

    def set_mode(self, mode: str) -> None:
        self.mode_box.setCurrentIndex(self.MODES.index(mode))

    def set_index(self, value: int) -> None:
        """Move the slider (an energy column, or k counting from 1) and redraw now."""
        self.slider.setValue(int(value))
        self.refresh()

    def marker_value(self) -> Optional[float]:
        """The energy (or log t) now shown, for the Signature dock's marker; None in the
        eigenfunction mode."""
        d = self.session.descriptors
        j = self._index["energy"]
        if self.mode != "energy" or d is None or j is None:
            return None
        return float(d.axis[min(j, d.axis.shape[0] - 1)])

    def refresh(self) -> None:
        """Redraw the field; a hidden dock (closed, or a tab behind another) waits until it
        is shown, so it costs no rendering meanwhile."""
        if not self._on_screen():
            self._stale = True
            return
        self._stale = False
        s = self.session
        self.view.set_meshes([c.mesh for c in s.slots], self._main_camera())
        if self.mode == "energy":
            self._show_energy()
        else:
            self._show_eigenfunction()
        self._markers()
        signature = self.signature
        if signature is not None and signature.plot.marker != self.marker_value():
            signature.refresh()

    def _markers(self) -> None:
        """White dots at the pick and at its true correspondent."""
        s = self.session
        if self._stale or self.view.plotter is None:
            return
        pick_points = [None, None]
        if s.pick is not None and s.slots[s.pick.slot].mesh is not None:
            pick_points[s.pick.slot] = s.slots[s.pick.slot].mesh.vertices[s.pick.vertex]
            true = s.true_correspondent()
            other = 1 - s.pick.slot
            if true is not None and s.slots[other].mesh is not None:
                pick_points[other] = s.slots[other].mesh.vertices[true]
        self.view.show_markers(pick_points)

    def _take_slider(self, low: int, high: int, default: int) -> int:
        """The slider's value for the current mode, with its range set to [low, high]:
        the user's value if the slider already holds this mode, else the mode's stored one
        (or ``default``)."""
        mode = self.mode
        if self._slider_mode == mode:
            value = self.slider.value()
        else:
            value = self._index[mode] if self._index[mode] is not None else default
        value = int(min(max(value, low), high))
        self.slider.blockSignals(True)
        self.slider.setRange(low, high)
        self.slider.setValue(value)
        self.slider.blockSignals(False)
        self.slider.setEnabled(high > low)
        self._slider_mode = mode
        self._index[mode] = value
        return value

    def _show_energy(self) -> None:
        s = self.session
        d = s.descriptors
        if d is None:
            self.slider_label.setText("Energy: (no descriptors yet)")
            self.note.setText("")
            self.view.show_field([None, None], "")
            return
        n = d.axis.shape[0]
        start, stop = s.band_columns
        j = self._take_slider(0, n - 1, (start + stop) // 2)
        fields = [c.values32[:, j] if c.ready else None for c in s.slots]
        if d.kind == "wks":
            energy = float(d.axis[j])
            self.slider_label.setText(f"Energy: column {j} of {n}, e = log E = {energy:.3f} "
                                      f"(E = {np.exp(energy):.4g} per unit area)")
            title = f"WKS(x, e = {energy:.2f})"
            self.note.setText(
                "Where a quantum particle of energy E ≈ e<sup>e</sup> (spread σ = "
                f"{d.grid.sigma:.3g} in log E) is likely to be measured, averaged over time "
                "(paper Fig. 2; bright = likely; colors on a log scale). Low e: broad, global "
                "structure (the big "
                "parts); high e: fine, local detail. Both meshes share one color range.")
        else:
            log_t = float(d.axis[j])
            self.slider_label.setText(f"Time: column {j} of {n}, log t = {log_t:.3f} "
                                      f"(t = {np.exp(log_t):.3g} area units)")
            title = f"{DESCRIPTOR_NAMES[d.kind]}(x, log t = {log_t:.2f})"
            self.note.setText(
                "Heat left at each point after time t, starting from a unit of heat there "
                "(Sun et al.). Small t: local; large t: every point looks alike, dominated by "
                "the lowest eigenfunctions. Both meshes share one color range.")
        self.view.show_field(fields, title, colormap="inferno", symmetric=False, shared=True,
                             log_scale=True)

    def _show_eigenfunction(self) -> None:
        s = self.session
        spectra = [c.spectrum for c in s.slots]
        present = [sp for sp in spectra if sp is not None]
        if not present:
            self.slider_label.setText("k: (no spectrum yet)")
            self.note.setText("")
            self.view.show_field([None, None], "")
            return
        k_max = max(sp.k for sp in present)
        k = self._take_slider(1, k_max, 1)
        fields, parts, repeated = [], [], []
        for slot, sp in enumerate(spectra):
            if sp is None or k > sp.k:
                fields.append(None)
                continue
            fields.append(sp.evecs[:, k - 1])
            neighbours = sp.evals[max(k - 2, 0):k + 1]
            gaps = np.abs(neighbours - sp.evals[k - 1])
            gap = float(gaps[gaps > 0].min() / sp.evals[k - 1]) if (gaps > 0).any() else 0.0
            parts.append(f"{SLOT_NAMES[slot]}: λ_{k} = {sp.evals[k - 1]:.4g} "
                         f"(next {100 * gap:.2g} % away)")
            first, stop = eigenvalue_cluster(sp.evals, k - 1)
            if stop - first > 1:
                repeated.append(f"{SLOT_NAMES[slot]} has λ_{first + 1} … λ_{stop} within 1 % "
                                f"({stop - first} times)")
        self.slider_label.setText(f"Eigenfunction k = {k} (λ_0 = 0, the constant, is left out) "
                                  f"· " + " · ".join(parts))
        note = ("Blue negative, red positive. <b>The sign of φ_k is arbitrary</b> (here the "
                "largest entry is made positive), so A and B may show the same pattern with "
                "colors swapped. ")
        if repeated:
            note += ("<b>Repeated eigenvalue</b>: " + "; ".join(repeated) + ". Inside such an "
                     "eigenspace any rotation of the basis is as valid, so φ_k need not look "
                     "alike on the two meshes at all. ")
        else:
            note += ("Where eigenvalues repeat (the sphere: 3, 5, 7, … times), even the "
                     "pattern is arbitrary inside the eigenspace; where they lie close "
                     "together, a small deformation mixes them, so φ_k can change from pose "
                     "to pose. ")
        note += ("The WKS and HKS use only φ_k² summed over nearby eigenvalues, which do not "
                 "depend on these choices.")
        self.note.setText(note)
        # VTK's default font has no Greek letters
        self.view.show_field(fields, f"eigenfunction phi_{k}", colormap="coolwarm",
                             symmetric=True, shared=False)

    def eventFilter(self, watched, event):  # noqa: N802 - Qt's name
        # the window closes its own plotter on close; this dock's plotter must go with it
        if watched is self.window_ and event.type() == QEvent.Close and event.isAccepted():
            self.view.close_plotter()
        return False


# ============================================================================ factories

def make_fields_dock(window) -> QDockWidget:
    install_examples_menu(window)
    dock = FieldsDock(window)
    window._teaching_fields = dock  # the Signature dock marks this dock's energy
    signature = getattr(window, "_teaching_signature", None)
    if signature is not None:
        signature.fields = dock
        dock.signature = signature
    return dock


def make_signature_dock(window) -> QDockWidget:
    install_examples_menu(window)
    dock = SignatureDock(window, getattr(window, "_teaching_fields", None))
    window._teaching_signature = dock
    fields = getattr(window, "_teaching_fields", None)
    if fields is not None:
        fields.signature = dock
    return dock


def make_spectrum_dock(window) -> QDockWidget:
    install_examples_menu(window)
    dock = SpectrumDock(window)
    # once every dock is in: Fields and Spectrum share the bottom right as tabs
    QTimer.singleShot(0, lambda: arrange_docks(window))
    return dock


def arrange_docks(window) -> None:
    """Bottom row: Signature on the left, Fields and Spectrum as tabs on the right."""
    docks = {d.objectName(): d for d in getattr(window, "docks", [])}
    signature, fields, spectrum = (docks.get(name) for name in
                                   ("teaching-signature", "teaching-fields", "teaching-spectrum"))
    if fields is not None and spectrum is not None:
        window.tabifyDockWidget(fields, spectrum)
        fields.raise_()
    window.teaching_arranged = True
    bottom = [d for d in (signature, fields) if d is not None]
    if bottom:
        width = max(window.width(), 800)
        window.resizeDocks(bottom, [width // 2] * len(bottom), Qt.Horizontal)
        window.resizeDocks(bottom, [340] * len(bottom), Qt.Vertical)


# ============================================================================ examples

#: Menu entries of File → Examples, in order: key → title.
EXAMPLE_TITLES = {
    "demo": "Critter in two poses (the demo pair)",
    "sphere-ellipsoid": "Sphere and ellipsoid (repeated eigenvalues split)",
    "sphere": "Sphere (repeated eigenvalues)",
    "ellipsoid": "Ellipsoid",
    "torus": "Torus",
    "demo-holes": "Critter and a copy with holes (strength 3, with ground truth)",
}


def open_example(window, key: str) -> None:
    """Open an example into the window: the demo files, or shapes made in code (A, and B for
    the pair; B is emptied for a single shape)."""
    from ..core import demo, shapes

    if key not in EXAMPLE_TITLES:
        raise ValueError(f"unknown example {key!r}; choose from {tuple(EXAMPLE_TITLES)}")
    if key == "demo":
        try:
            paths = demo.demo_files()
        except FileNotFoundError as exc:
            window.show_error(str(exc))
            return
        window.open_paths([str(p) for p in paths])
        return
    if key == "demo-holes":
        _open_perturbed_demo(window, "holes", 3)
        return
    meshes = {"sphere-ellipsoid": (shapes.sphere(), shapes.ellipsoid()),
              "sphere": (shapes.sphere(), None), "ellipsoid": (shapes.ellipsoid(), None),
              "torus": (shapes.torus(), None)}[key]
    # a file still being read would land on top of the example
    for job in list(getattr(window, "jobs", [])):
        if getattr(job, "stage", "") == "load":
            job.cancel()
    for slot, mesh in enumerate(meshes):
        window.session.set_mesh(slot, mesh, None)
        if mesh is not None:
            window.start_spectrum(slot)


def _open_perturbed_demo(window, kind: str, strength: int) -> None:
    """Demo pose A as A, and B made from it by the Perturb dock (background job, with its
    ground truth, so the true correspondent and the hit rate show)."""
    from ..core import demo
    from ..core.mesh import MeshError
    from ..core.meshio import load_mesh

    dock = next((d for d in getattr(window, "docks", []) if d.objectName() == "perturb"), None)
    if dock is None:
        window.show_error("this example needs the Perturb dock, which is not loaded")
        return
    try:
        path = demo.demo_files()[0]
        mesh = load_mesh(path)
    except (FileNotFoundError, MeshError) as exc:
        window.show_error(str(exc))
        return
    for job in list(getattr(window, "jobs", [])):
        if getattr(job, "stage", "") == "load":
            job.cancel()
    window.session.set_mesh(0, mesh, str(path))
    window.session.set_mesh(1, None, None)
    window.start_spectrum(0)
    dock.kind_box.setCurrentIndex(dock.kind_box.findData(kind))
    dock.seed_box.setValue(0)
    dock.show()
    dock.raise_()
    dock.make(strength)


def install_examples_menu(window) -> QMenu:
    """Add File → Examples to ``window`` (once) and return that menu."""
    existing = getattr(window, "examples_menu", None)
    if existing is not None:
        return existing
    file_menu = window.menu("&File")
    menu = QMenu("&Examples", file_menu)
    for key, title in EXAMPLE_TITLES.items():
        action = menu.addAction(title)
        action.setObjectName(f"example-{key}")
        action.triggered.connect(lambda _=False, key=key: open_example(window, key))
    recent = getattr(window, "recent_menu", None)
    if recent is not None:
        file_menu.insertMenu(recent.menuAction(), menu)
    else:
        file_menu.addMenu(menu)
    window.examples_menu = menu
    return menu


def register() -> None:
    """Register the three teaching docks with the window's dock registry."""
    from .docks import register_dock

    for factory in (make_fields_dock, make_signature_dock, make_spectrum_dock):
        register_dock(factory)
