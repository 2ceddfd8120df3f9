"""The main view, with pyvista/VTK: two viewports (A left, B right) in one render window.

Every actor is made once — the surfaces when a mesh is loaded, the markers, the lines and
the scalar bar when the scene is built — and afterwards only its data changes (new scalars,
new points), so a pick adds no actor. The lines from the pick to its best matches and the
Match dock's pairs join points in the two viewports: two :class:`~.lines.CrossLines` on one
overlay renderer.

The surfaces are pickable; markers and lines are not.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np
import pyvista as pv
from qtpy.QtCore import QTimer

from .._vtk import vtk
from ..soon import Soon
from .lines import CrossLines, world_to_display
from .render_widget import RenderWidget

__all__ = ["Scene", "PairView", "Viewports", "lookup_table", "set_point_array", "fill_viewport",
           "world_to_display", "distance_range", "SURFACE_COLOR", "BACKGROUND", "AMBIENT"]

SURFACE_COLOR = "#d8d8d8"
#: The viewports' background: one flat color (a gradient costs Mesa's llvmpipe a quarter of
#: a frame: 2×8.3k demo, 44 → 31 ms with the light below).
BACKGROUND = "#303439"
#: A surface's light: its own color times this everywhere, the rest from one headlight (one
#: light: pyvista's five-light kit made every pixel five lights' work, 31 → 19 ms a frame);
#: the ambient share keeps the colors of the rims, which face away from the headlight,
#: readable.
AMBIENT = 0.2
PICK_COLOR = "#ff2bd6"
BEST_COLOR = "#ffffff"
TRUE_COLOR = "#00e05a"
#: On the log scale, colors start at this quantile of the positive distances (darkest blue).
LOG_FLOOR_QUANTILE = 0.005
#: The most a reset view zooms in after fitting the bounding sphere.
FIT_ZOOM = 1.6
#: A press and release further apart than this (pixels) is a drag, not a pick.
CLICK_TOLERANCE = 3


def lookup_table(colormap: str) -> vtk.vtkLookupTable:
    import matplotlib

    cmap = matplotlib.colormaps[colormap]
    table = vtk.vtkLookupTable()
    table.SetNumberOfTableValues(256)
    for i, rgba in enumerate(cmap(np.linspace(0, 1, 256))):
        table.SetTableValue(i, *rgba)
    table.Build()
    return table


def _points(points: np.ndarray) -> pv.PolyData:
    points = np.asarray(points, np.float64).reshape(-1, 3)
    poly = pv.PolyData(points) if len(points) else pv.PolyData()
    return poly


def set_point_array(surface: pv.PolyData, name: str, values) -> None:
    """Write ``values`` into the surface's point array ``name`` in place (no new VTK array,
    the mapper sees one modified array), or add it if its size differs."""
    values = np.asarray(values)
    array = surface.point_data.get(name)
    if array is not None and array.shape == values.shape:
        array[...] = values
        surface.point_data.VTKObject.GetArray(name).Modified()
    else:
        surface.point_data[name] = np.asarray(values, np.float64)


def mesh_bounds(meshes) -> Optional[list]:
    """[x0, x1, y0, y1, z0, z1] around the meshes given (None entries skipped), or None."""
    present = [m for m in meshes if m is not None]
    if not present:
        return None
    low = np.min([m.vertices.min(axis=0) for m in present], axis=0)
    high = np.max([m.vertices.max(axis=0) for m in present], axis=0)
    return [low[0], high[0], low[1], high[1], low[2], high[2]]


def distance_range(distances, log_scale: bool = True) -> tuple[float, float]:
    """The color range of feature distances (a list of (n_i,) arrays), shared by all of them.

    Linear: 0 to the largest distance. Log (Fig. 5): from the :data:`LOG_FLOOR_QUANTILE`
    quantile of the positive distances to the largest; the nearest vertices (the pick's
    neighbours, distances near 0) would otherwise stretch the scale over decades and leave the
    rest of both shapes one shade of red.
    """
    values = np.concatenate([np.asarray(d, np.float64) for d in distances])
    high = float(values.max())
    positive = values[values > 0]
    if log_scale and positive.size:
        index = int(LOG_FLOOR_QUANTILE * (positive.size - 1))
        low = float(np.partition(positive, index)[index])
    else:
        low = 0.0 if not log_scale else high * 1e-3
    if not high > low:
        high = low + 1.0 if low == 0 else low * 10
    return low, high


def fill_viewport(renderer, meshes) -> None:
    """Zoom so the meshes fill the viewport (ResetCamera fits their bounding sphere, which
    leaves a long shape small), with a margin; never more than FIT_ZOOM."""
    points = np.vstack([m.vertices[:: max(1, m.n_vertices // 3000)] for m in meshes])
    xy = world_to_display(renderer, points)
    x0, y0, x1, y1 = renderer.GetViewport()
    width, height = renderer.GetRenderWindow().GetSize()
    if width < 2 or height < 2:
        return
    centre = np.array([(x0 + x1) / 2 * width, (y0 + y1) / 2 * height])
    half = np.array([(x1 - x0) / 2 * width, (y1 - y0) / 2 * height])
    reach = np.abs(xy - centre).max(axis=0)
    if not (reach > 0).all():
        return
    renderer.GetActiveCamera().Zoom(float(min(FIT_ZOOM, 0.9 * (half / reach).min())))


class Viewports(RenderWidget):
    """A render widget (a native window VTK draws in, :mod:`.render_widget`) with two
    viewports side by side (A left, B right); files dropped on its left half go to A, on its
    right half to B (when ``on_drop`` is given).

    :meth:`request_render` asks for a frame: however many times it is called, the window is
    rendered once, later in this turn of the event loop and before the window paints
    (:class:`~wksviewer.app.soon.Soon`), so an action that changes colors, markers and lines
    costs one render per viewport, and its frame reaches the screen with the docks' texts.
    """

    def __init__(self, parent=None, on_drop=None, multi_samples: Optional[int] = None):
        if multi_samples is None:
            multi_samples = pv.global_theme.multi_samples
        super().__init__(parent, multi_samples=multi_samples, shape=(1, 2), border=False)
        self.on_drop = on_drop
        self.setAcceptDrops(on_drop is not None)
        self._frame = Soon(self.render_now, self)

    def request_render(self) -> None:
        """Render once the current turn of the event loop is over (one frame for many asks)."""
        if not getattr(self, "_closed", False):
            self._frame.ask()

    def render_now(self) -> None:
        """Render at once (a frame asked for and not yet drawn is drawn now)."""
        self._frame.cancel()
        self.iren.interactor.EnableRenderOn()
        if not getattr(self, "_closed", False):
            self.render()

    def suppress_interactor_render(self) -> None:
        """Until the next frame of :meth:`render_now` (or the next turn of the event loop),
        the interactor's own renders (its style's, at the end of a mouse gesture) do nothing."""
        self.iren.interactor.EnableRenderOff()
        QTimer.singleShot(0, self.iren.interactor.EnableRenderOn)

    def close(self) -> None:
        self._frame.cancel()
        super().close()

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


class PairView:
    """Both meshes side by side in the two viewports of a :class:`Viewports` widget: one
    surface actor per mesh, point markers, one camera when linked, and rendering. The main
    view (:class:`Scene`) and the Fields dock's view (:mod:`.field_view`) are both built on it.

    Parameters
    ----------
    plotter : Viewports (or any pyvista plotter of shape (1, 2))
    """

    def __init__(self, plotter):
        self.plotter = plotter
        self.renderers = [plotter.renderers[0], plotter.renderers[1]]
        self.meshes = [None, None]
        self.surfaces: list[Optional[pv.PolyData]] = [None, None]
        self.surface_actors = [None, None]
        self._bounds = [None, None]  # of each mesh, computed once
        self.linked = True
        #: The cameras are where the view's last fit put them (no rotation, zoom or pan
        #: since): a resized view is fitted again (:meth:`follow_resizes`)
        self.camera_fitted = False
        for renderer in self.renderers:
            renderer.set_background(BACKGROUND)
            renderer.remove_all_lights()
            renderer.add_light(pv.Light(light_type="headlight"))
        # VTK's own one-letter keys (w: wireframe, e/q: exit, …) and pyvista's would fight the
        # window's shortcuts; the window offers what matters through its menus
        plotter.iren.interactor.RemoveObservers("CharEvent")
        plotter.iren.clear_key_event_callbacks()
        # Every frame, however it was asked for (ours, or the interactor's while rotating),
        # first fits each camera's clipping range to what it must show: with linked cameras
        # both meshes, so a rotation in B's viewport (where VTK fits the range to B alone)
        # cannot cut away the front of A.
        plotter.ren_win.AddObserver("StartEvent", lambda *_: self.fit_clipping())
        style = plotter.iren.interactor.GetInteractorStyle()
        if style is not None:
            style.SetAutoAdjustCameraClippingRange(False)

    def put_surface(self, slot: int, mesh, name: str, array: str, normals: bool = False,
                    **add_mesh):
        """Show ``mesh`` (a core Mesh, or None) in viewport ``slot`` as one new surface actor
        called ``name`` (replacing the one there), with a zero point array ``array`` to color
        later (and vertex normals, with ``normals``); returns the actor (None for None)."""
        self.plotter.subplot(0, slot)
        self.meshes[slot] = mesh
        self._bounds[slot] = None if mesh is None else mesh_bounds([mesh])
        if self.surface_actors[slot] is not None:
            self.plotter.remove_actor(name, reset_camera=False, render=False)
        self.surfaces[slot] = self.surface_actors[slot] = None
        if mesh is None:
            return None
        surface = pv.PolyData.from_regular_faces(np.asarray(mesh.vertices),
                                                 np.asarray(mesh.faces))
        if normals:
            surface.compute_normals(cell_normals=False, split_vertices=False, inplace=True,
                                    auto_orient_normals=False, consistent_normals=False)
        surface.point_data[array] = np.zeros(mesh.n_vertices)
        if normals:
            surface.set_active_scalars(None)
        # render=False: pyvista would render the whole window for each actor it adds
        actor = self.plotter.add_mesh(surface, name=name, reset_camera=False,
                                      show_scalar_bar=False, render=False, **add_mesh)
        prop = actor.GetProperty()
        prop.SetAmbient(AMBIENT)
        prop.SetDiffuse(1.0 - AMBIENT)
        self.surfaces[slot], self.surface_actors[slot] = surface, actor
        return actor

    def follow_resizes(self, refit: Callable[[], None]) -> None:
        """Call ``refit`` (which fits the cameras and sets :attr:`camera_fitted`) when the
        view is resized while its cameras are where the last fit put them; a rotation, zoom
        or pan makes the camera the user's, and a resize then leaves it alone."""
        iren = getattr(self.plotter, "iren", None)
        if iren is None or iren.interactor is None:
            return  # an off-screen plotter keeps its size
        style = iren.interactor.GetInteractorStyle()
        if style is not None:
            style.AddObserver("StartInteractionEvent", self._camera_moved)
        # the render widget tells its interactor of every new size
        iren.interactor.AddObserver("ConfigureEvent", lambda *_: self.camera_fitted and refit())

    def _camera_moved(self, *_) -> None:
        self.camera_fitted = False

    def marker(self, slot: int, name: str, color, size: float):
        """(points, actor): a point marker in viewport ``slot``, made once and hidden; move it
        by ``points.shallow_copy(...)`` and show it with the actor's visibility."""
        poly = _points(np.zeros((1, 3)))
        self.plotter.subplot(0, slot)
        actor = self.plotter.add_mesh(poly, color=color, point_size=size,
                                      render_points_as_spheres=True, pickable=False,
                                      name=f"{name}-{slot}", reset_camera=False,
                                      show_scalar_bar=False, render=False)
        actor.SetVisibility(False)
        return poly, actor

    def bounds(self, slot: Optional[int] = None) -> Optional[list]:
        """Bounds of the mesh in ``slot``, or of both meshes (None if there is none)."""
        if slot is not None:
            return self._bounds[slot]
        present = [b for b in self._bounds if b is not None]
        if not present:
            return None
        low = np.min([b[0::2] for b in present], axis=0)
        high = np.max([b[1::2] for b in present], axis=0)
        return [low[0], high[0], low[1], high[1], low[2], high[2]]

    def fit_clipping(self) -> None:
        """Fit each renderer's clipping range to the meshes its camera shows: both when the
        cameras are linked (one camera), else its own."""
        both = self.bounds()
        for slot, renderer in enumerate(self.renderers):
            bounds = both if self.linked else self._bounds[slot]
            if bounds is not None:
                renderer.ResetCameraClippingRange(bounds)
            else:
                renderer.ResetCameraClippingRange()

    def request_render(self) -> None:
        """One frame, when the event loop comes round (see :class:`Viewports`); a plain
        pyvista plotter (off screen, the paper's pictures) renders when its picture is taken."""
        ask = getattr(self.plotter, "request_render", None)
        if ask is not None:
            ask()

    def set_linked(self, linked: bool) -> None:
        """Share one camera between A and B (linked) or give B its own copy (free)."""
        self.linked = bool(linked)
        if self.linked:
            self.renderers[1].camera = self.renderers[0].camera
        else:
            self.renderers[1].camera = self.renderers[0].camera.copy()

    def render(self) -> None:
        """Render now (screenshots and tests want the frame; others ask for one with
        :meth:`request_render`). The clipping range is fitted as the frame starts."""
        now = getattr(self.plotter, "render_now", None)
        (now or self.plotter.render)()

    def screenshot(self) -> np.ndarray:
        """(h, w, 3) uint8 image of the render window as it is now."""
        return self.plotter.screenshot(None, return_img=True)


class Scene(PairView):
    """The main view: both meshes colored by feature distance, markers for the pick and its
    matches, the lines across the viewports, the scalar bar, and picking.

    Parameters
    ----------
    plotter : Viewports
    on_pick : callable(slot, vertex), optional
        Called when a left click without drag lands on a surface.
    """

    def __init__(self, plotter, on_pick: Optional[Callable[[int, int], None]] = None):
        super().__init__(plotter)
        self.on_pick = on_pick
        self.log_scale = True
        self.colormap = "turbo"
        self.lut = lookup_table(self.colormap)
        # the k matches span a narrow part of the surface range; their own table spreads
        # them from best (blue) to k-th (red)
        self.match_lut = lookup_table(self.colormap)
        self.scalar_range = (1.0, 2.0)
        self.match_range = (0.0, 1.0)
        self.line_targets = np.zeros(0, np.int64)  # match indices the lines end at
        self._build_markers()
        self._build_overlay()
        self._install_picking()
        self.follow_resizes(self.reset_view)
        self.set_linked(True)

    # ------------------------------------------------------------------ building

    def _marker(self, slot: int, name: str, color, size: float, scalars: bool = False):
        poly, actor = self.marker(slot, name, color, size)
        if scalars:
            mapper = actor.GetMapper()
            mapper.SetLookupTable(self.match_lut)
            mapper.UseLookupTableScalarRangeOn()
            mapper.SetScalarModeToUsePointFieldData()
            mapper.SelectColorArray("distance")
        return poly, actor

    def _build_markers(self) -> None:
        self.pick_markers = [self._marker(s, "pick", PICK_COLOR, 18) for s in (0, 1)]
        self.match_markers = [self._marker(s, "matches", "white", 9, scalars=True)
                              for s in (0, 1)]
        self.best_markers = [self._marker(s, "best", BEST_COLOR, 17) for s in (0, 1)]
        self.true_markers = [self._marker(s, "true", TRUE_COLOR, 15) for s in (0, 1)]

    def _build_overlay(self) -> None:
        window = self.plotter.ren_win
        # pyvista keeps its shadow renderer on layer 1 and its border overlay on layer 2: keep
        # every layer it made (fewer and VTK refuses to render the border overlay, and says so)
        window.SetNumberOfLayers(max(2, window.GetNumberOfLayers()))
        overlay = vtk.vtkRenderer()
        overlay.SetLayer(1)
        overlay.SetViewport(0, 0, 1, 1)
        overlay.InteractiveOff()
        overlay.SetPreserveColorBuffer(True)
        window.AddRenderer(overlay)
        self.overlay = overlay

        # the pick's best-match line first (under the rest), then its lines to the k best
        self.best_line = CrossLines(overlay, self.renderers, 5.0, color=BEST_COLOR)
        self.pick_lines = CrossLines(overlay, self.renderers, 1.5, lookup_table=self.match_lut)

        bar = vtk.vtkScalarBarActor()
        bar.SetLookupTable(self.lut)
        bar.SetOrientationToHorizontal()
        bar.SetPosition(0.3, 0.01)
        bar.SetWidth(0.4)
        bar.SetHeight(0.1)
        bar.SetTextPositionToSucceedScalarBar()  # labels above the bar, clear of the title
        bar.SetNumberOfLabels(5)
        bar.SetLabelFormat("%.3g")
        bar.SetTitle("")  # VTK puts a horizontal bar's title over its labels; see below
        bar.UnconstrainedFontSizeOn()
        bar.GetTitleTextProperty().SetFontSize(13)
        bar.GetLabelTextProperty().SetFontSize(11)
        for prop in (bar.GetTitleTextProperty(), bar.GetLabelTextProperty()):
            prop.ShadowOff()
            prop.ItalicOff()
            prop.BoldOff()
        bar.PickableOff()
        bar.SetVisibility(False)
        overlay.AddViewProp(bar)
        self.scalar_bar = bar
        title = vtk.vtkTextActor()
        title.SetInput("feature distance")
        title.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
        title.SetPosition(0.715, 0.025)
        prop = title.GetTextProperty()
        prop.SetFontSize(13)
        prop.SetColor(1, 1, 1)
        title.PickableOff()
        title.SetVisibility(False)
        overlay.AddViewProp(title)
        self.scalar_title = title
        # the Match dock's pairs, on top
        self.match_lines = CrossLines(overlay, self.renderers, 2.0)
        overlay.AddObserver("StartEvent", lambda *_: self._project_lines())

    def _install_picking(self) -> None:
        interactor = self.plotter.iren.interactor
        self._press_position = None
        self.picker = vtk.vtkCellPicker()
        self.picker.SetTolerance(0.0005)
        self.picker.PickFromListOn()
        # On the style, not the interactor: a press makes the style grab the focus, and from
        # then on only the style hears the mouse (vtkSubjectHelper's focus), release included.
        # Ahead of pyvista's own observers (priority), so that a click can tell the style's
        # release not to render: the pick asks for the one frame it needs.
        style = interactor.GetInteractorStyle()
        style.AddObserver("LeftButtonPressEvent", self._on_press, 1.0)
        style.AddObserver("LeftButtonReleaseEvent", self._on_release, 1.0)

    # ------------------------------------------------------------------ picking

    def _on_press(self, _style, _event) -> None:
        self._press_position = self.plotter.iren.interactor.GetEventPosition()

    def _on_release(self, _style, _event) -> None:
        start, self._press_position = self._press_position, None
        x, y = self.plotter.iren.interactor.GetEventPosition()
        if start is None or abs(x - start[0]) > CLICK_TOLERANCE or \
                abs(y - start[1]) > CLICK_TOLERANCE:
            return  # a drag: the camera moved, nothing is picked
        # a click moved nothing the last frame did not show: the style's frame at the end of
        # its rotation would be a copy (the next frame switches rendering back on)
        self.plotter.suppress_interactor_render()
        hit = self.pick_at(x, y)
        if hit is not None and self.on_pick is not None:
            self.on_pick(*hit)

    def pick_at(self, x: int, y: int) -> Optional[tuple[int, int]]:
        """The (slot, vertex) under display position (x, y), or None.

        The cell picker finds the front-most triangle under the cursor; of its three corners
        the one nearest to the hit point is the picked vertex.
        """
        renderer = self.plotter.iren.interactor.FindPokedRenderer(x, y)
        if renderer not in self.renderers:
            return None
        slot = self.renderers.index(renderer)
        if self.surface_actors[slot] is None:
            return None
        self.picker.InitializePickList()
        self.picker.AddPickList(self.surface_actors[slot])
        if not self.picker.Pick(x, y, 0, renderer) or self.picker.GetCellId() < 0:
            return None
        mesh = self.meshes[slot]
        corners = mesh.faces[self.picker.GetCellId()]
        hit = np.array(self.picker.GetPickPosition())
        nearest = corners[np.linalg.norm(mesh.vertices[corners] - hit, axis=1).argmin()]
        return slot, int(nearest)

    # ------------------------------------------------------------------ content

    def set_mesh(self, slot: int, mesh) -> None:
        """Show ``mesh`` (a core Mesh, or None) in viewport ``slot``: one new actor per load."""
        actor = self.put_surface(slot, mesh, f"surface-{slot}", "distance", normals=True,
                                 color=SURFACE_COLOR, pickable=True, smooth_shading=False)
        if actor is not None:
            actor.GetProperty().SetInterpolationToPhong()
            actor.GetProperty().SetSpecular(0.15)
            mapper = actor.GetMapper()
            mapper.SetLookupTable(self.lut)
            mapper.UseLookupTableScalarRangeOn()
            mapper.SetScalarModeToUsePointFieldData()
            mapper.SelectColorArray("distance")
            mapper.InterpolateScalarsBeforeMappingOn()
            mapper.ScalarVisibilityOff()
        self.hide_pick()
        self.reset_view()

    def show_distances(self, distances, color_range: Optional[tuple[float, float]] = None
                       ) -> None:
        """Color each surface by its (n,) distances, or plain where the entry is None.

        Both surfaces share one color range, so equal colors mean equal distances: by default
        :func:`distance_range` of these distances; ``color_range`` = (low, high) gives one range
        to several pictures (the paper's Fig. 5 draws three frames).
        """
        present = [d for d in distances if d is not None and d.size]
        if present:
            self.scalar_range = distance_range(present, self.log_scale) \
                if color_range is None else (float(color_range[0]), float(color_range[1]))
            self._apply_scale()
        for slot in (0, 1):
            surface, actor = self.surfaces[slot], self.surface_actors[slot]
            if surface is None:
                continue
            d = distances[slot] if slot < len(distances) else None
            if d is None:
                actor.GetMapper().ScalarVisibilityOff()
            else:
                set_point_array(surface, "distance", d)
                actor.GetMapper().ScalarVisibilityOn()
        self.scalar_bar.SetVisibility(bool(present))
        self.scalar_title.SetVisibility(bool(present))

    def show_pick(self, pick, matches, true_vertex: Optional[int]) -> None:
        """Markers for the pick, its matches (colored by distance), the best match and the
        true correspondent; lines from the pick to every match."""
        self.hide_pick()
        if pick is None or self.meshes[pick.slot] is None:
            return
        source = self.meshes[pick.slot]
        xyz = source.vertices[pick.vertex]
        poly, actor = self.pick_markers[pick.slot]
        poly.shallow_copy(_points(xyz))
        actor.SetVisibility(True)
        if matches is not None and matches.indices.size and self.meshes[matches.target] is not None:
            target = self.meshes[matches.target]
            ends = target.vertices[matches.indices]
            poly, actor = self.match_markers[matches.target]
            points = _points(ends)
            points.point_data["distance"] = np.asarray(matches.distances, np.float64)
            poly.shallow_copy(points)
            actor.GetMapper().ScalarVisibilityOn()
            actor.SetVisibility(True)
            poly, actor = self.best_markers[matches.target]
            poly.shallow_copy(_points(ends[0]))
            actor.SetVisibility(True)
            self.pick_lines.set(pick.slot, xyz, matches.target, ends,
                                scalars=np.asarray(matches.distances, np.float64))
            self.best_line.set(pick.slot, xyz, matches.target, ends[:1])
            low, high = float(matches.distances[0]), float(matches.distances[-1])
            self.match_range = (low, high if high > low else low + 1e-12)
            self.match_lut.SetRange(*self.match_range)
            self.match_lut.Modified()
            self.line_targets = np.asarray(matches.indices, np.int64).copy()
            if true_vertex is not None:
                poly, actor = self.true_markers[matches.target]
                poly.shallow_copy(_points(target.vertices[true_vertex]))
                actor.SetVisibility(True)

    def hide_pick(self) -> None:
        for poly, actor in (*self.pick_markers, *self.match_markers, *self.best_markers,
                            *self.true_markers):
            actor.SetVisibility(False)
        self.line_targets = np.zeros(0, np.int64)
        self.pick_lines.clear()
        self.best_line.clear()

    def show_match_lines(self, starts: np.ndarray, ends: np.ndarray, colors: np.ndarray) -> None:
        """The Match dock's pairs: a line from ``starts[i]`` in A to ``ends[i]`` in B, (m, 3)
        each, in the (m, 3) uint8 ``colors``."""
        self.match_lines.set(0, starts, 1, ends, colors=colors)

    def hide_match_lines(self) -> None:
        self.match_lines.clear()

    def _project_lines(self) -> None:
        """Recompute the 2D end points of every line from the current cameras."""
        for lines in (self.best_line, self.pick_lines, self.match_lines):
            lines.project()

    def line_end_points(self) -> np.ndarray:
        """(k, 2) display coordinates where the pick's lines end (for tests and tools)."""
        return self.pick_lines.end_points()[:, 1]

    # ------------------------------------------------------------------ appearance

    def set_colormap(self, name: str) -> None:
        fresh = lookup_table(name)
        for table in (self.lut, self.match_lut):
            for i in range(256):
                table.SetTableValue(i, *fresh.GetTableValue(i))
            table.Modified()
        self.colormap = name

    def set_log_scale(self, log_scale: bool) -> None:
        self.log_scale = bool(log_scale)

    def set_scalar_title(self, title: str) -> None:
        self.scalar_title.SetInput(title)

    def _apply_scale(self) -> None:
        low, high = self.scalar_range
        if self.log_scale:
            self.lut.SetScaleToLog10()
        else:
            self.lut.SetScaleToLinear()
        self.lut.SetRange(low, high)
        self.lut.Modified()

    # ------------------------------------------------------------------ cameras

    def reset_view(self) -> None:
        """Front view (looking down −z, y up: how most scanned shapes are stored), fitting the
        meshes; in linked mode one camera fits both."""
        for renderer in self.renderers[: 1 if self.linked else 2]:
            camera = renderer.GetActiveCamera()
            camera.SetFocalPoint(0, 0, 0)
            camera.SetPosition(0, 0, 1)
            camera.SetViewUp(0, 1, 0)
        if self.linked:
            bounds = self.bounds()
            if bounds is not None:
                self.renderers[0].ResetCamera(bounds)
                self.renderers[0].ResetCameraClippingRange(bounds)
                fill_viewport(self.renderers[0], [m for m in self.meshes if m is not None])
        else:
            for slot, renderer in enumerate(self.renderers):
                if self.meshes[slot] is not None:
                    renderer.ResetCamera(self.bounds(slot))
                    fill_viewport(renderer, [self.meshes[slot]])
        self.camera_fitted = self.bounds() is not None
        self.request_render()

    def set_linked(self, linked: bool) -> None:
        super().set_linked(linked)
        self.request_render()
