"""The views in native windows (app/scene/render_widget.py): a window holding them is a raster
window (no OpenGL composition of the whole window on every update), the main view keeps its
meshes fitted through resizes until the user moves the camera, a window screenshot has every
view in it, and a process whose X server is gone before it ends still exits with 0."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from .conftest import dock  # noqa: E402

pytestmark = pytest.mark.gui

ROOT = Path(__file__).resolve().parents[2]


def test_no_widget_of_the_window_is_an_opengl_widget(window):
    """One QOpenGLWidget in a window makes Qt compose the whole window with OpenGL on every
    update (on llvmpipe, 1600×1000: as long as a frame, for a label's new text)."""
    from qtpy.QtCore import Qt
    from qtpy.QtOpenGLWidgets import QOpenGLWidget

    from wksviewer.app.scene.render_widget import RenderWidget

    assert window.findChildren(QOpenGLWidget) == []
    views = window.findChildren(RenderWidget)
    assert window.viewports in views and dock(window, "teaching-fields").view.plotter in views
    for view in views:
        assert view.testAttribute(Qt.WA_PaintOnScreen)
        assert view.ren_win.GetGenericWindowId() is not None


def _extent(window) -> np.ndarray:
    """The meshes' extent on screen, as a share of their viewport (x, y)."""
    from wksviewer.app.scene.lines import world_to_display

    scene = window.scene
    renderer = scene.renderers[0]
    points = np.vstack([m.vertices for m in scene.meshes if m is not None])
    xy = world_to_display(renderer, points)
    x0, y0, x1, y1 = renderer.GetViewport()
    width, height = renderer.GetRenderWindow().GetSize()
    return (xy.max(axis=0) - xy.min(axis=0)) / np.array([(x1 - x0) * width, (y1 - y0) * height])


def test_a_resize_fits_the_meshes_again_until_the_camera_is_moved(window, qtbot):
    scene = window.scene
    scene.reset_view()
    qtbot.wait(50)
    fitted = _extent(window)
    assert scene.camera_fitted and fitted.max() > 0.5
    window.resize(700, 640)  # a much narrower view: the same fit would cut the meshes off
    qtbot.waitUntil(lambda: window.viewports.ren_win.GetSize()[0] < 500, timeout=3000)
    qtbot.wait(50)
    narrow = _extent(window)
    assert narrow.max() <= 1.0, narrow  # nothing cut off at the sides
    assert narrow.max() > 0.5  # and still filling the view
    # the user zooms: from now on the camera is theirs, a resize leaves it where it is
    window.viewports.iren.interactor.GetInteractorStyle().InvokeEvent("StartInteractionEvent")
    assert not scene.camera_fitted
    camera = scene.renderers[0].GetActiveCamera()
    before = (camera.GetPosition(), camera.GetParallelScale(), camera.GetViewAngle())
    window.resize(1100, 640)
    qtbot.waitUntil(lambda: window.viewports.ren_win.GetSize()[0] > 500, timeout=3000)
    qtbot.wait(50)
    assert (camera.GetPosition(), camera.GetParallelScale(), camera.GetViewAngle()) == before
    scene.reset_view()
    assert scene.camera_fitted


def test_a_floated_and_resized_fields_view_keeps_both_meshes_whole(window, qtbot):
    """The Fields dock's view refits too while its camera is its own fit (stranger N1)."""
    from wksviewer.app.scene.lines import world_to_display

    fields = dock(window, "teaching-fields")
    fields.raise_()
    fields.setFloating(True)
    fields.resize(520, 420)  # each viewport taller than wide: a wide strip's fit cuts the tails
    qtbot.waitUntil(lambda: fields.view.plotter.ren_win.GetSize()[0] < 560, timeout=3000)
    qtbot.wait(100)
    pair = fields.view.pair
    assert pair.camera_fitted
    width, height = pair.plotter.ren_win.GetSize()
    for slot, renderer in enumerate(pair.renderers):
        xy = world_to_display(renderer, pair.meshes[slot].vertices)
        x0, y0, x1, y1 = renderer.GetViewport()
        assert xy[:, 0].min() >= x0 * width - 1 and xy[:, 0].max() <= x1 * width + 1, slot
        assert xy[:, 1].min() >= y0 * height - 1 and xy[:, 1].max() <= y1 * height + 1, slot
    fields.setFloating(False)


def test_a_window_screenshot_has_the_fields_view_in_it(window, qtbot, tmp_path):
    """Qt cannot paint a native window's picture: the screenshot paints each view in."""
    from qtpy.QtGui import QImage

    fields = dock(window, "teaching-fields")
    fields.raise_()
    window.session.set_pick(0, 5)
    qtbot.waitUntil(lambda: fields.view.plotter.isVisible(), timeout=3000)
    qtbot.wait(100)
    path = tmp_path / "window.png"
    assert window.save_screenshot(str(path)), window.last_error
    image = QImage(str(path))
    view = fields.view.plotter
    own = np.asarray(view.screenshot(None, return_img=True))[..., :3]
    origin = view.mapTo(window, view.rect().topLeft())
    height, width = own.shape[:2]
    shot = np.array([[image.pixelColor(origin.x() + x, origin.y() + y).getRgb()[:3]
                      for x in range(0, width, 7)] for y in range(0, height, 7)])
    assert np.abs(shot.astype(int) - own[::7, ::7].astype(int)).mean() < 3


def test_the_fields_view_draws_again_after_its_floating_dock_was_closed_and_reopened(window,
                                                                                   qtbot):
    """Reopening a floating dock makes its native windows again; the view must follow the
    new one (it kept drawing into the old, gone, window: stranger N4)."""
    fields = dock(window, "teaching-fields")
    view = fields.view.plotter
    fields.raise_()
    window.session.set_pick(0, 5)
    fields.setFloating(True)
    qtbot.waitUntil(lambda: view.isVisible(), timeout=3000)
    qtbot.wait(100)
    fields.close()
    qtbot.wait(100)
    fields.toggleViewAction().trigger()
    qtbot.waitUntil(lambda: view.isVisible(), timeout=3000)
    qtbot.wait(200)
    window_id = int(view.internalWinId())
    assert window_id and view.ren_win.GetGenericWindowId() == f"_{window_id:016x}_p_void"
    picture = np.asarray(view.screenshot(None, return_img=True))[..., :3].astype(int)
    background = picture[2, 2]
    assert (np.abs(picture - background).sum(axis=2) > 60).mean() > 0.02  # the meshes are there
    fields.setFloating(False)


CHILD = """
import sys, time
sys.path.insert(0, {root!r})
from qtpy.QtWidgets import QApplication
app = QApplication(sys.argv[:1])
from wksviewer.app.window import MainWindow
window = MainWindow()
window.show()
for _ in range(30):
    app.processEvents()
    time.sleep(0.01)
window.close()
for _ in range(10):
    app.processEvents()
print("closed", flush=True)
sys.stdin.readline()  # the X server is gone now
"""


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="needs Xvfb")
def test_the_app_exits_with_0_when_its_x_server_went_first(tmp_path):
    """pytest-xvfb stops its X server before the test process ends: VTK's connection to it
    must not be closed then (Xlib would end the process with status 1, failing the run)."""
    number = 90 + os.getpid() % 50
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "800x600x24",
                               "-nolisten", "tcp"], stderr=subprocess.DEVNULL)
    try:
        for _ in range(100):
            if Path(f"/tmp/.X11-unix/X{number}").exists():
                break
            time.sleep(0.05)
        env = dict(os.environ, DISPLAY=f":{number}", WKSVIEWER_CACHE_DIR=str(tmp_path),
                   XDG_CONFIG_HOME=str(tmp_path))
        child = subprocess.Popen([sys.executable, "-c", textwrap.dedent(CHILD.format(
            root=str(ROOT)))], env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True)
        assert child.stdout.readline().strip() == "closed"
    finally:
        server.terminate()
        server.wait(10)
    _, err = child.communicate("\n", timeout=60)
    assert child.returncode == 0, err[-2000:]
    assert "X11 connection broke" not in err


SCALED_CHILD = """
import sys, time
sys.path.insert(0, {root!r})
import numpy as np
from qtpy.QtWidgets import QApplication
app = QApplication(sys.argv[:1])
from wksviewer.app.window import MainWindow
from wksviewer.app.export_menu import window_image
window = MainWindow()
window.resize(700, 500)
window.show()
for _ in range(50):
    app.processEvents()
    time.sleep(0.01)
image = window_image(window, 1)
view = window.viewports
origin = view.mapTo(window, view.rect().topLeft())
inside = image.pixelColor(origin.x() + view.width() - 3, origin.y() + view.height() // 2)
outside = image.pixelColor(origin.x() + view.width() + 3, origin.y() + view.height() // 2)
print(view.devicePixelRatioF(), image.width() == window.width(), inside.name(), outside.name())
window.close()
"""


def test_a_window_screenshot_on_a_pixel_ratio_2_screen_puts_the_views_where_they_are():
    """A view renders in device pixels, twice the window's units at ratio 2: pasted as they
    came, they covered the docks (stranger N5)."""
    from wksviewer.app.scene.viewer import BACKGROUND

    env = dict(os.environ, QT_SCALE_FACTOR="2")
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(SCALED_CHILD.format(
        root=str(ROOT)))], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    ratio, same_size, inside, outside = done.stdout.split()
    assert float(ratio) == 2.0 and same_size == "True"
    def rgb(name):
        return np.array([int(name[i:i + 2], 16) for i in (1, 3, 5)])

    # the view's own background up to its right edge, and the dock beside it, not more view
    assert np.abs(rgb(inside) - rgb(BACKGROUND)).max() <= 3, inside
    assert np.abs(rgb(outside) - rgb(BACKGROUND)).max() > 30, outside


def test_markers_are_drawn_at_the_pictures_scale_and_put_back(window):
    """VTK sizes points in screen pixels: in a 2× picture the pick marker is twice as many
    pixels, and back to its size on screen afterwards (stranger N2)."""
    from wksviewer.app.export_menu import _sized_for

    _, actor = window.scene.pick_markers[0]
    size = actor.GetProperty().GetPointSize()
    with _sized_for(window.viewports.ren_win, 2):
        assert actor.GetProperty().GetPointSize() == 2 * size
    assert actor.GetProperty().GetPointSize() == size


def test_the_fields_captions_are_twice_as_big_in_a_2x_picture(window, qtbot):
    """A caption of the Fields view keeps its share of the view in a 2× picture (a corner
    annotation, sized from the tile it is drawn in, came out at half its size: stranger N2)."""
    from wksviewer.app.export_menu import _grab_image

    fields = dock(window, "teaching-fields")
    fields.raise_()
    window.session.set_pick(0, 5)
    view = fields.view.plotter
    qtbot.waitUntil(lambda: view.isVisible() and fields.view.captions[0].GetVisibility(),
                    timeout=3000)
    for _, marker in fields.view.markers:  # (white too, and also drawn at scale)
        marker.SetVisibility(False)
    qtbot.wait(100)

    def text_rows(scale):
        image = _grab_image(view.ren_win, scale)
        pixels = np.array([[image.pixelColor(x, y).getRgb()[:3]
                            for x in range(0, image.width() // 3, scale)]
                           for y in range(0, image.height() // 2)])
        # the caption is white on the dark background; the meshes are not that bright
        bright = (pixels.min(axis=2) > 200).any(axis=1)
        rows = np.flatnonzero(bright)
        return rows.max() - rows.min() + 1

    once, twice = text_rows(1), text_rows(2)
    view.render()
    assert 1.8 < twice / once < 2.2, (once, twice)
