"""File → Export ▸: the session's arrays (:mod:`.exports`), the meshes as PLY colored as on screen,
and screenshots of the window or of one viewport at a chosen resolution.

Screenshots are rendered again at the size asked for, not enlarged: the viewports through VTK's
tiled rendering (the lines across the viewports are projected again for each tile), the rest
of the window painted by Qt at the same scale. Every file goes through
:func:`~wksviewer.core.files.atomic_write` and never over one of the session's inputs.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import numpy as np
from qtpy.QtCore import QBuffer, QByteArray, QIODevice, QPoint, QPointF, QSize, Qt
from qtpy.QtGui import QColor, QImage, QPainter, QPen, QPixmap
from qtpy.QtWidgets import QFileDialog, QInputDialog, QMenu

from ._vtk import vtk, vtk_to_numpy
from ..core.files import OutputError, atomic_write, check_output
from .exports import (EXPORTS, ExportUnavailable, check_export_path, export_table,
                      session_inputs, unavailable_reason, write_colored_ply, write_table)
from .scene.render_widget import RenderWidget
from .scene.viewer import SURFACE_COLOR
from .session import SLOT_NAMES
from .workers import ThreadJob

__all__ = ["ExportMenu", "install_export_menu", "screen_colors", "viewport_image",
           "window_image", "save_png", "SCALES", "SCREENSHOT_TARGETS"]

#: The resolutions offered: multiples of the size on screen.
SCALES = (1, 2, 3, 4)
#: What a screenshot shows: key → menu text.
SCREENSHOT_TARGETS = {"window": "Screenshot of the window…", "A": "Screenshot of viewport A…",
                      "B": "Screenshot of viewport B…"}


def screen_colors(scene, slot: int) -> np.ndarray:
    """(n, 3) uint8: the color each vertex of the mesh in ``slot`` has on screen before
    lighting: its distance through the scene's lookup table (colormap, range and log or
    linear scale), or the plain surface color where the surface shows no distances."""
    surface, actor = scene.surfaces[slot], scene.surface_actors[slot]
    if surface is None:
        raise ExportUnavailable(f"no mesh in {SLOT_NAMES[slot]}")
    n = surface.n_points
    if not actor.GetMapper().GetScalarVisibility() or "distance" not in surface.point_data:
        plain = np.array([int(SURFACE_COLOR[i:i + 2], 16) for i in (1, 3, 5)], np.uint8)
        return np.tile(plain, (n, 1))
    values = vtk.vtkDoubleArray()
    values.DeepCopy(surface.point_data.VTKObject.GetArray("distance"))
    colors = scene.lut.MapScalars(values, vtk.VTK_COLOR_MODE_MAP_SCALARS, -1)
    return vtk_to_numpy(colors)[:, :3].astype(np.uint8).copy()


def _line_sets(scene) -> list:
    """The scene's sets of lines across the viewports, in drawing order."""
    return [lines for lines in (scene.best_line, scene.pick_lines, scene.match_lines)
            if lines.n_lines and lines.visible]


def _line_colors(lines) -> np.ndarray:
    """(m, 3) uint8: the color of each line of a :class:`~.scene.lines.CrossLines` as VTK
    draws it (one color, colors given, or scalars through its lookup table)."""
    mapper, m = lines.actor.GetMapper(), lines.n_lines
    scalars = lines.poly.GetCellData().GetScalars()
    if not mapper.GetScalarVisibility() or scalars is None:
        rgb = np.array(lines.actor.GetProperty().GetColor()) * 255
        return np.tile(np.round(rgb).astype(np.uint8), (m, 1))
    if scalars.GetNumberOfComponents() == 3 and scalars.GetDataType() == vtk.VTK_UNSIGNED_CHAR:
        return vtk_to_numpy(scalars).reshape(-1, 3).astype(np.uint8)
    colors = mapper.GetLookupTable().MapScalars(scalars, vtk.VTK_COLOR_MODE_MAP_SCALARS, -1)
    return vtk_to_numpy(colors)[:, :3].astype(np.uint8)


def _paint_lines(image: QImage, scene, scale: int) -> None:
    """Draw the lines across the viewports onto ``image`` (the render window at ``scale``):
    VTK's tiled rendering shifts 2D actors by each tile's offset, which would lose them."""
    height = image.height()
    painter = QPainter(image)
    painter.setRenderHint(QPainter.Antialiasing)
    for lines in _line_sets(scene):
        points = lines.end_points() * scale
        colors = _line_colors(lines)
        width = lines.actor.GetProperty().GetLineWidth() * scale
        for (start, end), color in zip(points, colors):
            pen = QPen(QColor(int(color[0]), int(color[1]), int(color[2])))
            pen.setWidthF(width)
            painter.setPen(pen)
            painter.drawLine(QPointF(start[0], height - start[1]),
                             QPointF(end[0], height - end[1]))
    painter.end()


def _grab(render_window, scale: int):
    """VTK's picture of ``render_window`` at ``scale`` times its size (rendered again, in
    tiles when larger than the window)."""
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(render_window)
    grab.SetScale(int(scale), int(scale))
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.ShouldRerenderOn()
    return grab


@contextmanager
def _sized_for(render_window, scale: int):
    """The markers' points, which VTK sizes in pixels of the screen, at ``scale`` times that
    while a picture ``scale`` times the window is rendered (the tiles would draw them at their
    size on screen: half as big in a 2× picture); the texts are drawn again at the tiles'
    resolution (not their pictures from the screen reused), and again after."""
    if scale == 1:
        yield
        return
    kept = []
    renderers = render_window.GetRenderers()
    for r in range(renderers.GetNumberOfItems()):
        renderer = renderers.GetItemAsObject(r)
        props = renderer.GetViewProps()
        for i in range(props.GetNumberOfItems()):
            prop = props.GetItemAsObject(i)
            if isinstance(prop, vtk.vtkTextActor):
                text = prop.GetTextProperty()
                text.Modified()
                kept.append(text.Modified)
            elif hasattr(prop, "GetProperty") and hasattr(prop.GetProperty(), "GetPointSize"):
                prop_property = prop.GetProperty()
                size = prop_property.GetPointSize()
                prop_property.SetPointSize(size * scale)
                kept.append(lambda p=prop_property, v=size: p.SetPointSize(v))
    try:
        yield
    finally:
        for restore in kept:
            restore()


def _grab_image(render_window, scale: int) -> QImage:
    """``render_window`` rendered again at ``scale`` times its size (:func:`_grab`), its
    markers at that scale too, as an RGB image."""
    grab = _grab(render_window, scale)
    with _sized_for(render_window, scale):
        grab.Update()
    output = grab.GetOutput()
    width, height, _ = output.GetDimensions()
    pixels = vtk_to_numpy(output.GetPointData().GetScalars()).reshape(height, width, -1)
    return _qimage(np.ascontiguousarray(pixels[::-1, :, :3]))


def _render_window_image(scene, scale: int) -> QImage:
    """The render window rendered at ``scale`` times its size, as on screen: in tiles by VTK
    (the lines across the viewports hidden there, painted afterwards at that scale)."""
    scene.render()
    hidden = _line_sets(scene) if scale > 1 else []
    opacities = [lines.actor.GetProperty().GetOpacity() for lines in hidden]
    try:
        for lines in hidden:
            lines.actor.GetProperty().SetOpacity(0.0)
        image = _grab_image(scene.plotter.ren_win, scale)
    finally:
        for lines, opacity in zip(hidden, opacities):
            lines.actor.GetProperty().SetOpacity(opacity)
    scene.render()  # back to the window's own size for the screen (and the lines' 1× ends)
    if hidden:
        _paint_lines(image, scene, scale)
    return image


def viewport_image(scene, slot: int, scale: int = 1) -> QImage:
    """Viewport ``slot`` (0 = A, 1 = B) with its part of the overlay (lines) and the whole
    color bar, moved inside it for the picture, at ``scale`` times its size on screen."""
    x0, y0, x1, y1 = scene.renderers[slot].GetViewport()
    with _color_bar_within(scene, x0, x1):
        image = _render_window_image(scene, scale)
    scene.render()  # the bar back where it is on screen
    height, width = image.height(), image.width()
    # rows run top to bottom here, the viewport's y bottom to top
    top, bottom = round((1 - y1) * height), round((1 - y0) * height)
    left, right = round(x0 * width), round(x1 * width)
    return image.copy(left, top, right - left, bottom - top)


@contextmanager
def _color_bar_within(scene, x0: float, x1: float):
    """The color bar and its caption inside ``x0 … x1`` of the window (one viewport): on
    screen they lie across both, and a viewport's picture had half a bar (stranger F8)."""
    bar, title = scene.scalar_bar, scene.scalar_title
    kept = (bar.GetPosition(), bar.GetWidth(), title.GetPosition())
    width = x1 - x0
    bar.SetPosition(x0 + 0.05 * width, kept[0][1])
    bar.SetWidth(0.6 * width)
    title.SetPosition(x0 + 0.67 * width, kept[2][1])
    try:
        yield
    finally:
        bar.SetPosition(*kept[0])
        bar.SetWidth(kept[1])
        title.SetPosition(*kept[2])


def _qimage(pixels: np.ndarray) -> QImage:
    h, w = pixels.shape[:2]
    pixels = np.ascontiguousarray(pixels)
    return QImage(pixels.data, w, h, 3 * w, QImage.Format_RGB888).copy()


def window_image(window, scale: int = 1) -> QImage:
    """The whole window at ``scale`` times its size: Qt paints the widgets at that scale (text
    and lines stay sharp), every view on screen (the main one, the Fields dock's) is rendered
    again at it by VTK and painted in (Qt cannot paint a native window's picture)."""
    # a view renders in device pixels: on a screen of pixel ratio 2 its picture is twice its
    # size in the window's units already, and is rendered at scale / 2 of that
    main = window.viewports
    views = [(main, _render_window_image(window.scene, _render_scale(main, scale)))]
    for view in window.findChildren(RenderWidget):
        if view is not main and view.isVisible() and view.window() is window:
            views.append((view, _grab_image(view.ren_win, _render_scale(view, scale))))
            view.render()  # back to its own size on screen
    ratio = float(scale)
    pixmap = QPixmap(int(window.width() * ratio), int(window.height() * ratio))
    pixmap.setDevicePixelRatio(ratio)
    pixmap.fill()
    window.render(pixmap)
    image = pixmap.toImage()
    # the 3D parts in device pixels, where the rendering has exactly that size
    image.setDevicePixelRatio(1.0)
    painter = QPainter(image)
    for view, rendered in views:
        origin = view.mapTo(window, QPoint(0, 0))
        size = QSize(round(view.width() * ratio), round(view.height() * ratio))
        if rendered.size() != size:  # (a pixel ratio that does not divide the scale)
            rendered = rendered.scaled(size, Qt.IgnoreAspectRatio, Qt.SmoothTransformation)
        painter.drawImage(int(origin.x() * ratio), int(origin.y() * ratio), rendered)
    painter.end()
    return image


def _render_scale(view, scale: int) -> int:
    """The factor to render ``view`` at for a picture ``scale`` times the window's size."""
    return max(1, round(scale / view.devicePixelRatioF()))


def save_png(image: QImage, path, inputs=()) -> Path:
    """Write ``image`` as a PNG at ``path`` atomically, never over one of ``inputs``.

    Raises
    ------
    OutputError
    """
    path = Path(path)
    check_output(path, inputs)
    data = QByteArray()
    buffer = QBuffer(data)
    buffer.open(QIODevice.WriteOnly)
    if not image.save(buffer, "PNG"):
        raise OutputError(f"{path}: the image could not be encoded as PNG")
    buffer.close()
    with atomic_write(path, "wb") as out:
        out.write(bytes(data))
    return path


def _png_path(path: str) -> str:
    return path if path.lower().endswith(".png") else f"{path}.png"


class ExportMenu:
    """The File → Export ▸ submenu of ``window`` and what its entries do.

    Each entry says in its status tip why it is off when the session has nothing of that
    kind; triggered anyway (by a shortcut or a script) it says so in the status bar.
    """

    def __init__(self, window):
        self.window = window
        file_menu = window.menu("&File")
        self.menu = QMenu("E&xport", file_menu)
        self.menu.setObjectName("export-menu")
        self.actions = {}
        for key, title in EXPORTS.items():
            action = self.menu.addAction(f"{title} (CSV, NPZ)…")
            action.setObjectName(f"export-{key}")
            action.triggered.connect(lambda _=False, key=key: self.export_dialog(key))
            self.actions[key] = action
        self.menu.addSeparator()
        for slot, name in enumerate(SLOT_NAMES):
            action = self.menu.addAction(f"Mesh {name} colored as on screen (PLY)…")
            action.setObjectName(f"export-ply-{name}")
            action.triggered.connect(lambda _=False, slot=slot: self.ply_dialog(slot))
            self.actions[f"ply-{name}"] = action
        self.menu.addSeparator()
        for key, title in SCREENSHOT_TARGETS.items():
            action = self.menu.addAction(title)
            action.setObjectName(f"screenshot-{key}")
            action.triggered.connect(lambda _=False, key=key: self.screenshot_dialog(key))
            self.actions[f"screenshot-{key}"] = action
        self.menu.aboutToShow.connect(self.sync)
        screenshot = getattr(window, "screenshot_action", None)
        if screenshot is not None:
            file_menu.insertMenu(screenshot, self.menu)
        else:
            file_menu.addMenu(self.menu)

    # ------------------------------------------------------------------ state

    def reason(self, key: str) -> Optional[str]:
        """Why the entry ``key`` is off, or None when it can be used."""
        session = self.window.session
        if key in EXPORTS:
            return unavailable_reason(session, key)
        if key.startswith("ply-") or key in ("screenshot-A", "screenshot-B"):
            slot = SLOT_NAMES.index(key[-1])
            return None if session.slots[slot].mesh is not None else \
                f"no mesh in {SLOT_NAMES[slot]}"
        return None

    def sync(self) -> None:
        for key, action in self.actions.items():
            why = self.reason(key)
            action.setEnabled(why is None)
            action.setStatusTip(why or "")
            action.setToolTip(why or action.text())
        self.menu.setToolTipsVisible(True)

    def _refused(self, key: str) -> bool:
        why = self.reason(key)
        if why is not None:
            self.window.show_message(f"Nothing to export: {why}")
        return why is not None

    def _save_name(self, title: str, default: str, filters: str) -> str:
        path, _ = QFileDialog.getSaveFileName(self.window, title, default, filters)
        return path

    # ------------------------------------------------------------------ the entries

    def export_dialog(self, key: str) -> None:
        if self._refused(key):
            return
        path = self._save_name(f"Export {EXPORTS[key].lower()}", f"wksviewer-{key}.csv",
                               "CSV table (*.csv);;NumPy arrays (*.npz)")
        if path:
            self.export(key, path)

    def export(self, key: str, path: str, wait: bool = False) -> Optional[ThreadJob]:
        """Write export ``key`` to ``path`` in a background job (progress and Cancel in the
        status bar); a refused path or an empty session is one message, no job."""
        window = self.window
        try:
            table = export_table(window.session, key)
            path = check_export_path(path, window.session)
        except (ExportUnavailable, OutputError) as exc:
            window.show_error(str(exc))
            return None
        inputs = session_inputs(window.session)
        job = ThreadJob(f"export {table.name}",
                        lambda progress, cancel: write_table(path, table, inputs, progress, cancel),
                        parent=window, writes=True)
        job.succeeded.connect(lambda written: window.show_message(f"saved {written}"))
        job.failed.connect(lambda text: window.show_error(
            text if str(path) in text else f"{path}: {text}"))
        window.run_job(job, f"exporting {table.name}")
        if wait:
            job.wait()
        return job

    def ply_dialog(self, slot: int) -> None:
        if self._refused(f"ply-{SLOT_NAMES[slot]}"):
            return
        path = self._save_name(f"Export mesh {SLOT_NAMES[slot]} colored as on screen",
                               f"wksviewer-{SLOT_NAMES[slot]}.ply", "PLY mesh (*.ply)")
        if path:
            self.export_ply(slot, path)

    def _write(self, path: str, write) -> bool:
        """Run ``write()`` (which returns what to add to "saved PATH"); a refused path or a
        failed write is one message naming the file, never a traceback."""
        window = self.window
        try:
            detail = write()
        except (ExportUnavailable, OutputError, ValueError) as exc:
            window.show_error(str(exc))
            return False
        except OSError as exc:
            window.show_error(f"{path}: cannot be written ({exc.strerror or exc})")
            return False
        window.show_message(f"saved {path}{detail}")
        return True

    def export_ply(self, slot: int, path: str) -> bool:
        """Mesh ``slot`` as PLY with the colors it has on screen (and its distances)."""
        session = self.window.session

        def write():
            mesh = session.slots[slot].mesh
            if mesh is None:
                raise ExportUnavailable(f"no mesh in {SLOT_NAMES[slot]}")
            write_colored_ply(path, mesh, screen_colors(self.window.scene, slot),
                              session.distances[slot], inputs=session_inputs(session))
            return ""

        return self._write(path, write)

    def screenshot_sizes(self, target: str) -> list[tuple[int, int]]:
        """(width, height) in pixels of a screenshot of ``target`` at each of :data:`SCALES`."""
        window = self.window
        if target == "window":
            return [(window.width() * s, window.height() * s) for s in SCALES]
        x0, y0, x1, y1 = window.scene.renderers[SLOT_NAMES.index(target)].GetViewport()
        width, height = window.scene.plotter.ren_win.GetSize()
        return [(round(x1 * width * s) - round(x0 * width * s),
                 round((1 - y0) * height * s) - round((1 - y1) * height * s)) for s in SCALES]

    def screenshot_dialog(self, target: str = "window") -> None:
        if self._refused(f"screenshot-{target}"):
            return
        sizes = self.screenshot_sizes(target)
        items = [f"{w} × {h} pixels ({s}× the screen)" for s, (w, h) in zip(SCALES, sizes)]
        choice, ok = QInputDialog.getItem(self.window, "Screenshot resolution",
                                          "Resolution:", items, 0, False)
        if not ok:
            return
        scale = SCALES[items.index(choice)]
        name = "wksviewer.png" if target == "window" else f"wksviewer-{target}.png"
        path = self._save_name("Save screenshot", name, "PNG image (*.png)")
        if path:
            self.save_screenshot(_png_path(path), target, scale)

    def save_screenshot(self, path: str, target: str = "window", scale: int = 1) -> bool:
        """Save a PNG of ``target`` ("window", "A" or "B") at ``scale`` times its size."""
        window = self.window

        def write():
            if target == "window":
                image = window_image(window, scale)
            else:
                image = viewport_image(window.scene, SLOT_NAMES.index(target), scale)
            save_png(image, path, session_inputs(window.session))
            return f" ({image.width()} × {image.height()})"

        return self._write(path, write)


def install_export_menu(window) -> ExportMenu:
    """Add File → Export ▸ to ``window`` (before its screenshot entry) and return it."""
    return ExportMenu(window)
