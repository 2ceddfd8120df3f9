"""The Fields dock's view: both meshes side by side, each colored by one scalar field, in a
second :class:`~.viewer.Viewports` widget of its own (so the main view's distances stay as
they are), drawn by the same :class:`~.viewer.PairView` as the main view."""

from __future__ import annotations

from typing import Optional

import numpy as np
from qtpy.QtWidgets import QVBoxLayout, QWidget

from .._vtk import vtk
from .viewer import PairView, Viewports, fill_viewport, set_point_array

__all__ = ["FieldView"]

SLOT_NAMES = ("A", "B")
MARKER_COLOR = "white"
#: Points of the viewports' captions (which mesh, which field, its color range).
CAPTION_FONT_SIZE = 13


class FieldView(QWidget):
    """Both meshes colored by one field each.

    Attributes
    ----------
    fields : list of (n,) float64 or None
        The arrays that reached the two surfaces.
    color_range : (float, float)
    surfaces : list of pyvista.PolyData or None
        The surfaces (their point array ``"field"`` is what is drawn).
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        self.plotter = Viewports(self)
        self.plotter.setMinimumSize(320, 160)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.plotter, 1)
        self.pair = PairView(self.plotter)
        self.pair.set_linked(True)
        self.pair.follow_resizes(self.reset_view)  # a floated or resized dock stays fitted
        self.fields: list[Optional[np.ndarray]] = [None, None]
        self.color_range = (0.0, 1.0)
        self.colormap = "inferno"
        self.title = ""
        self.log_scale = False
        self.markers = [self.pair.marker(slot, "field-marker", MARKER_COLOR, 14)
                        for slot in (0, 1)]
        # a text actor of a fixed size in the top left corner of each viewport (a corner
        # annotation sizes its font from the viewport: drawn in tiles, as in a 2× picture,
        # it came out at half its size)
        self.captions = []
        for slot in (0, 1):
            caption = vtk.vtkTextActor()
            caption.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
            caption.SetPosition(0.008, 0.975)
            prop = caption.GetTextProperty()
            prop.SetFontSize(CAPTION_FONT_SIZE)
            prop.SetColor(1, 1, 1)
            prop.SetVerticalJustificationToTop()
            caption.PickableOff()
            caption.SetVisibility(False)
            self.plotter.renderers[slot].AddViewProp(caption)
            self.captions.append(caption)

    @property
    def meshes(self) -> list:
        return self.pair.meshes

    @property
    def surfaces(self) -> list:
        return self.pair.surfaces

    @property
    def actors(self) -> list:
        return self.pair.surface_actors

    def set_meshes(self, meshes, direction=None) -> None:
        """Show the two meshes (core Meshes or None), uncolored; a new mesh resets the view
        (looking as ``direction`` = (position, focal point, view up) does, when given)."""
        changed = False
        for slot in (0, 1):
            mesh = meshes[slot] if slot < len(meshes) else None
            if mesh is self.meshes[slot]:
                continue
            self.markers[slot][1].SetVisibility(False)
            self.fields[slot] = None
            changed = True
            actor = self.pair.put_surface(slot, mesh, f"field-surface-{slot}", "field",
                                          scalars="field", cmap=self.colormap, pickable=False,
                                          smooth_shading=True)
            if actor is not None:
                actor.GetMapper().ScalarVisibilityOff()
        if changed:
            self.reset_view(direction)

    def reset_view(self, direction=None) -> None:
        """Fit both meshes; with ``direction`` = (position, focal point, view up), say the
        main view's, look from there first, so both views show the meshes the same way round."""
        renderer = self.pair.renderers[0]
        if direction is not None:
            position, focal, up = direction
            own = renderer.GetActiveCamera()
            own.SetPosition(position)
            own.SetFocalPoint(focal)
            own.SetViewUp(up)
        bounds = self.pair.bounds()
        if bounds is not None:
            renderer.ResetCamera(bounds)
            # the bounding sphere leaves wide margins: both meshes fill their viewports
            fill_viewport(renderer, [m for m in self.pair.meshes if m is not None])
        self.pair.camera_fitted = bounds is not None
        self.pair.request_render()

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
            set_point_array(surface, "field", values)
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
        self.pair.request_render()

    def _caption(self, slot: int) -> None:
        """Top-left text of a viewport: which mesh, which field, its color range (one text
        actor per viewport, its text changed in place)."""
        caption = self.captions[slot]
        mesh = self.meshes[slot]
        if mesh is None:
            caption.SetVisibility(False)
            return
        text = f"{SLOT_NAMES[slot]}: {mesh.name}"
        field = self.fields[slot]
        if field is not None and self.title:
            low, high = self.actors[slot].GetMapper().GetScalarRange()
            scale = "log colors" if self.log_scale else "colors"
            text += f"\n{self.title}\n{scale} {low:.3g} … {high:.3g}"
        caption.SetInput(text)
        caption.SetVisibility(True)

    def show_markers(self, points) -> None:
        """One white dot per viewport at ``points[slot]`` ((3,) or None): the pick."""
        for slot in (0, 1):
            point = points[slot] if slot < len(points) else None
            poly, actor = self.markers[slot]
            if point is None or self.meshes[slot] is None:
                actor.SetVisibility(False)
                continue
            poly.points = np.asarray(point, np.float64).reshape(1, 3)
            actor.SetVisibility(True)
        self.pair.request_render()

    def render(self) -> None:
        """Render now (a frame asked for is otherwise drawn when the event loop comes round)."""
        self.pair.render()

    def screenshot(self) -> np.ndarray:
        return self.pair.screenshot()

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
