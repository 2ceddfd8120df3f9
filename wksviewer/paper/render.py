"""Off-screen pictures drawn by the app's own scene code.

The viewer's :class:`~wksviewer.app.scene.viewer.Scene` (meshes colored by feature distance,
the pick, its best matches and the lines to them, the Match dock's pairs) and its
:class:`~wksviewer.app.scene.viewer.PairView` (two meshes side by side, point markers) are
built here on an off-screen pyvista plotter instead of the window's Qt widget, so a figure
shows what the app shows. Without an X display VTK renders through EGL.

Each function returns an (h, w, 3) uint8 image. A picture of two viewports is ``w`` wide; the
figures cut it in halves where they show one mesh per panel (:func:`halves`).
"""

from __future__ import annotations

import contextlib
import os
from typing import Optional, Sequence

import numpy as np

__all__ = ["offscreen", "distance_view", "field_view", "points_view", "match_view", "halves",
           "side_direction", "COLORMAP"]

#: The app's default distance colormap (blue near, red far).
COLORMAP = "turbo"
#: Pixels of one viewport (a two-viewport picture is twice as wide).
PANEL = (560, 560)


def _use_egl_without_display() -> None:
    # VTK's wheels pick an X window by default and log a warning before falling back to EGL
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


@contextlib.contextmanager
def offscreen(panel: tuple[int, int] = PANEL):
    """An off-screen pyvista plotter of two viewports (1 × 2), closed afterwards."""
    _use_egl_without_display()
    import pyvista as pv

    plotter = pv.Plotter(off_screen=True, shape=(1, 2), window_size=(2 * panel[0], panel[1]),
                         border=False)
    try:
        yield plotter
    finally:
        plotter.close()


def side_direction(meshes) -> tuple[np.ndarray, np.ndarray]:
    """(view direction, view up): look along the horizontal axis (x or z) in which the meshes
    are thinnest, y up, so that a shape standing on y = 0 shows its broad side (a quadruped
    from the side, a person from the front)."""
    points = np.vstack([m.vertices for m in meshes if m is not None])
    extent = points.max(axis=0) - points.min(axis=0)
    axis = 0 if extent[0] < extent[2] else 2
    direction = np.zeros(3)
    direction[axis] = -1.0
    return direction, np.array([0.0, 1.0, 0.0])


def _aim(pair, meshes, direction=None, zoom: float = 0.92, focus=None, slots=(0, 1)) -> None:
    """Point each viewport's camera at its mesh along ``direction`` (default
    :func:`side_direction` of all meshes shown), fit it, zoom; ``focus`` = (slot, point,
    width): look at that point and show ``width`` model units across."""
    pair.set_linked(False)
    shown = [m for m in meshes if m is not None]
    if direction is None:
        direction, up = side_direction(shown)
    else:
        direction, up = np.asarray(direction[0], float), np.asarray(direction[1], float)
    for slot in slots:
        mesh = meshes[slot] if slot < len(meshes) else None
        if mesh is None:
            continue
        renderer = pair.renderers[slot]
        camera = renderer.GetActiveCamera()
        unit = direction / np.linalg.norm(direction)
        if focus is not None and focus[0] == slot:
            _, point, width = focus
            distance = width / (2 * np.tan(np.radians(camera.GetViewAngle()) / 2))
            camera.SetFocalPoint(*np.asarray(point, float))
            camera.SetPosition(*(np.asarray(point, float) - unit * distance))
            camera.SetViewUp(*up)
        else:
            centre = 0.5 * (mesh.vertices.min(axis=0) + mesh.vertices.max(axis=0))
            camera.SetFocalPoint(*centre)
            camera.SetPosition(*(centre - unit))
            camera.SetViewUp(*up)
            renderer.ResetCamera(_bounds(mesh))
            _fit(renderer, mesh, zoom)
        renderer.camera_set = True  # or pyvista turns it to its isometric view at first render
        renderer.ResetCameraClippingRange()


def _fit(renderer, mesh, fill: float) -> None:
    """Zoom so that ``mesh`` spans ``fill`` (≤ 1) of the viewport's width or height."""
    from ..app.scene.lines import world_to_display

    points = mesh.vertices[:: max(1, mesh.n_vertices // 4000)]
    xy = world_to_display(renderer, points)
    x0, y0, x1, y1 = renderer.GetViewport()
    width, height = renderer.GetRenderWindow().GetSize()
    centre = np.array([(x0 + x1) / 2 * width, (y0 + y1) / 2 * height])
    half = np.array([(x1 - x0) / 2 * width, (y1 - y0) / 2 * height])
    reach = np.abs(xy - centre).max(axis=0)
    if (reach > 0).all():
        renderer.GetActiveCamera().Zoom(float(fill * (half / reach).min()))


def _bounds(mesh) -> list:
    low, high = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    return [low[0], high[0], low[1], high[1], low[2], high[2]]


def _render(pair) -> np.ndarray:
    for renderer in pair.renderers:
        renderer.ResetCameraClippingRange()
    pair.plotter.render()
    return np.asarray(pair.screenshot())[..., :3].copy()


def distance_view(meshes, distances, pick=None, matches=None, true_vertex: Optional[int] = None,
                  color_range: Optional[tuple[float, float]] = None, log_scale: bool = True,
                  direction=None, focus=None, zoom: float = 0.92,
                  panel: tuple[int, int] = PANEL) -> np.ndarray:
    """Both meshes colored by feature distance as the viewer colors them (Fig. 5), with the
    pick, its best matches, their lines and the true correspondent (Fig. 6).

    Parameters
    ----------
    meshes : (Mesh or None, Mesh or None)
    distances : (array or None, array or None)
        (n_i,) feature distances per mesh.
    pick, matches : :class:`~wksviewer.app.session.Pick`, :class:`~wksviewer.app.session.Matches`
    true_vertex : int, optional
        The pick's true correspondent on the matches' mesh.
    color_range : (low, high), optional
        One color range for several pictures (default: the scene's own from these distances).
    focus : (slot, point, width), optional
        A close-up: that viewport looks at ``point`` and shows ``width`` model units across.
    """
    from ..app.scene.viewer import Scene

    with offscreen(panel) as plotter:
        scene = Scene(plotter)
        scene.set_log_scale(log_scale)
        scene.set_colormap(COLORMAP)
        for slot in (0, 1):
            scene.set_mesh(slot, meshes[slot])
        scene.show_distances(list(distances), color_range=color_range)
        scene.scalar_bar.SetVisibility(False)  # the figure draws one bar for all its panels
        scene.scalar_title.SetVisibility(False)
        if pick is not None:
            scene.show_pick(pick, matches, true_vertex)
        _aim(scene, meshes, direction, zoom, focus)
        return _render(scene)


def field_view(meshes, fields, colormap: str = COLORMAP,
               color_range: Optional[tuple[float, float]] = None, direction=None,
               zoom: float = 0.92, panel: tuple[int, int] = PANEL) -> np.ndarray:
    """Each mesh colored by one (n,) field, in one shared color range (Fig. 2: the energy
    field WKS(·, e) for one energy per viewport)."""
    from ..app.scene.viewer import PairView

    present = [np.asarray(f, np.float64) for f in fields if f is not None]
    low = min(float(f.min()) for f in present) if color_range is None else color_range[0]
    high = max(float(f.max()) for f in present) if color_range is None else color_range[1]
    with offscreen(panel) as plotter:
        pair = PairView(plotter)
        for slot in (0, 1):
            actor = pair.put_surface(slot, meshes[slot], f"field-{slot}", "field",
                                     scalars="field", cmap=colormap, clim=(low, high),
                                     pickable=False, smooth_shading=True)
            if actor is not None and fields[slot] is not None:
                pair.surfaces[slot].point_data["field"] = np.asarray(fields[slot], np.float64)
                actor.GetMapper().SetScalarRange(low, high)
        _aim(pair, meshes, direction, zoom)
        return _render(pair)


def points_view(meshes, markers: Sequence[tuple[int, np.ndarray, str]], directions=None,
                zoom: float = 0.92, size: float = 22, panel: tuple[int, int] = PANEL) -> np.ndarray:
    """Plain meshes with colored point markers: ``markers`` = [(slot, xyz, color)].

    ``directions`` = one (view direction, view up) per viewport (say the same mesh from both
    sides); by default both look along :func:`side_direction`.
    """
    from ..app.scene.viewer import SURFACE_COLOR, PairView

    with offscreen(panel) as plotter:
        pair = PairView(plotter)
        for slot in (0, 1):
            pair.put_surface(slot, meshes[slot], f"surface-{slot}", "plain",
                             color=SURFACE_COLOR, pickable=False, smooth_shading=True)
        for number, (slot, xyz, color) in enumerate(markers):
            poly, actor = pair.marker(slot, f"point{number}", color, size)
            poly.points = np.asarray(xyz, np.float64).reshape(1, 3)
            actor.SetVisibility(True)
        if directions is None:
            _aim(pair, meshes, None, zoom)
        else:
            for slot in (0, 1):
                _aim(pair, meshes, directions[slot], zoom, slots=(slot,))
        return _render(pair)


def match_view(meshes, starts: np.ndarray, ends: np.ndarray, colors: np.ndarray,
               direction=None, zoom: float = 0.92, panel: tuple[int, int] = PANEL) -> np.ndarray:
    """The Match dock's picture (Fig. 7): a line from each matched point of A (left) to its
    match on B (right), in the (m, 3) uint8 ``colors``, with a dot at both ends."""
    from ..app.scene.viewer import Scene

    with offscreen(panel) as plotter:
        scene = Scene(plotter)
        for slot in (0, 1):
            scene.set_mesh(slot, meshes[slot])
        scene.show_distances([None, None])
        for slot, points in ((0, starts), (1, ends)):
            for number, (xyz, color) in enumerate(zip(points, colors)):
                poly, actor = scene.marker(slot, f"end{number}", tuple(int(c) for c in color), 11)
                poly.points = np.asarray(xyz, np.float64).reshape(1, 3)
                actor.SetVisibility(True)
        scene.show_match_lines(np.asarray(starts), np.asarray(ends), np.asarray(colors))
        _aim(scene, meshes, direction, zoom)
        return _render(scene)


def halves(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The left and right viewport of a two-viewport picture."""
    middle = image.shape[1] // 2
    return image[:, :middle], image[:, middle:]
