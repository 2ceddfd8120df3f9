"""What a user's action costs the screen (issue 13): renders per action and per viewport, a
slider drag whose last value is the one drawn, and linked cameras that never clip a mesh."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from wksviewer.core import compute_spectrum  # noqa: E402
from wksviewer.core import shapes as made  # noqa: E402
from wksviewer.core.mesh import mesh_from_arrays  # noqa: E402

from .conftest import (K, core_descriptors, display_point, dock, steer,  # noqa: E402
                       visible_vertex, wait_descriptors)

pytestmark = pytest.mark.gui


class RenderCount:
    """Counts the renders of each viewport of the main view and of the Fields dock's view."""

    def __init__(self, window):
        self.counts = {}
        views = {"main": window.viewports, "fields": dock(window, "teaching-fields").view.plotter}
        for name, plotter in views.items():
            for slot, renderer in enumerate(plotter.renderers[:2]):
                key = f"{name}-{'AB'[slot]}"
                renderer.AddObserver("StartEvent", lambda *_, k=key: self._count(k))

    def _count(self, key):
        self.counts[key] = self.counts.get(key, 0) + 1

    def reset(self):
        self.counts = {}


def quiet(qtbot, window, ms=250):
    """Let the event loop drain every frame and draw asked for (no render of our own)."""
    wait_descriptors(qtbot, window)
    qtbot.wait(ms)


def test_each_action_renders_each_viewport_at_most_once(window, qtbot):
    quiet(qtbot, window)
    count = RenderCount(window)
    vertex = visible_vertex(window, 0)
    # the first pick fills the Pick dock, whose new height lays the window out anew (a
    # resized view renders again): the picks after it are what is counted
    window.session.set_pick(1, 3)
    quiet(qtbot, window)
    window.scene.render()
    x, y = display_point(window.scene.renderers[0], window.session.slots[0].mesh.vertices[vertex])
    count.reset()
    interactor = window.viewports.iren.interactor
    for event in ("LeftButtonPressEvent", "LeftButtonReleaseEvent"):  # a click, as VTK hears it
        interactor.SetEventInformation(int(round(x)), int(round(y)), 0, 0, "\0", 0)
        interactor.InvokeEvent(event)
    quiet(qtbot, window)
    assert window.session.pick is not None and window.session.pick.vertex == vertex
    assert count.counts.get("main-A") == 1 and count.counts.get("main-B") == 1, count.counts
    assert max(count.counts.values()) == 1, count.counts
    actions = [lambda: window.session.set_parameters(variance=4.0),        # new descriptors
               lambda: window.session.set_parameters(band=(
                   float(window.session.descriptors.axis[5]),
                   float(window.session.descriptors.axis[-5]))),          # new distances
               lambda: window.session.set_parameters(n_matches=3),        # new lines
               lambda: window.session.set_parameters(kind="hks"),
               lambda: window.session.set_pick(1, 7)]
    for action in actions:
        count.reset()
        action()
        quiet(qtbot, window)
        assert count.counts.get("main-A") == 1 and count.counts.get("main-B") == 1, count.counts
        assert max(count.counts.values()) <= 1, count.counts


def _drag(qtbot, slider, values):
    """Press a slider, move it through ``values`` quicker than the window draws, release."""
    inner = getattr(slider, "_slider", slider)
    inner.setSliderDown(True)
    for value in values:
        slider.setValue(value)
        qtbot.wait(1)
    inner.setSliderDown(False)
    inner.sliderReleased.emit()


def test_a_sigma_drag_draws_its_last_value(window, qtbot, shapes):
    session = window.session
    session.set_pick(0, 9)
    quiet(qtbot, window)
    drawn = []
    # what each frame of the main view shows: the σ of the descriptors behind its colors
    window.viewports.ren_win.AddObserver(
        "EndEvent", lambda *_: drawn.append(session.descriptors.grid.sigma_steps))
    values = [3, 8, 12, 5, 15, 9, 14, 6]
    _drag(qtbot, steer(window).sigma_slider, values)
    quiet(qtbot, window, 400)
    assert session.parameters.variance == 6.0
    assert drawn and drawn[-1] == 6.0  # the last frame shows the last value
    expected = core_descriptors(shapes, variance=6.0)
    np.testing.assert_allclose(window.scene.surfaces[0].point_data["distance"],
                               session.distances[0], rtol=1e-6)
    np.testing.assert_allclose(session.slots[0].values32, expected.values[0], rtol=1e-4)
    np.testing.assert_allclose(dock(window, "teaching-signature").plot.curves["pick"],
                               expected.values[0][9], rtol=1e-4)


def test_a_band_drag_draws_its_last_value(window, qtbot):
    session = window.session
    session.set_pick(0, 9)
    quiet(qtbot, window)
    axis = session.descriptors.axis
    slider = steer(window).band_slider
    values = [(float(axis[0]), float(axis[j])) for j in (40, 20, 70, 30, 60, 50)]
    drawn = []
    window.viewports.ren_win.AddObserver("EndEvent", lambda *_: drawn.append(
        session.parameters.band))
    _drag(qtbot, slider, values)
    quiet(qtbot, window, 400)
    last = values[-1]
    assert session.parameters.band == pytest.approx(last)
    assert drawn[-1] == pytest.approx(last)
    start, stop = session.descriptors.band_columns(*last)
    expected = session.descriptors.distances(0, 9, (start, stop))
    np.testing.assert_allclose(window.scene.surfaces[1].point_data["distance"], expected[1],
                               rtol=1e-5)


def test_the_band_slider_answers_the_arrow_keys(window, qtbot):
    from qtpy.QtCore import Qt

    slider = steer(window).band_slider
    low, high = slider.value()
    step = slider.singleStep()
    slider.setFocus()
    qtbot.keyClick(slider, Qt.Key_Left)
    assert slider.value() == pytest.approx((low, high - step))
    qtbot.keyClick(slider, Qt.Key_Right, Qt.ShiftModifier)
    assert slider.value() == pytest.approx((low + step, high - step))
    qtbot.keyClick(slider, Qt.Key_End)
    assert slider.value() == pytest.approx((low + step, high))
    qtbot.wait(50)
    assert window.session.parameters.band == pytest.approx((low + step, high))


def test_the_band_slider_shows_its_ends_once_in_boxes_that_take_a_typed_end(window, qtbot):
    from qtpy.QtCore import Qt

    quiet(qtbot, window)
    session, dock_ = window.session, steer(window)
    slider = dock_.band_slider
    axis = session.descriptors.axis
    low_box, high_box = slider.end_boxes()
    # the boxes at the slider's ends show the band's ends; no labels over the handles
    assert not any(label.isVisible() for label in slider._handle_labels)
    assert low_box.isVisible() and high_box.isVisible()
    assert (low_box.value(), high_box.value()) == pytest.approx(slider.value(), abs=0.01)
    # typed into the upper box: the band's upper end (the lower one stays)
    high_box.selectAll()
    qtbot.keyClicks(high_box, f"{float(axis[60]):.2f}")
    qtbot.keyClick(high_box, Qt.Key_Return)
    quiet(qtbot, window)
    assert session.parameters.band == pytest.approx((float(axis[0]), float(axis[60])),
                                                    abs=0.01)
    assert high_box.value() == pytest.approx(float(axis[60]), abs=0.01)
    # the line below says what the boxes do not: how many samples the band holds
    start, stop = session.band_columns
    text = dock_.band_value.text()
    assert text == f"{stop - start} of the {axis.shape[0]} energies in the band"
    assert f"{float(axis[60]):.2f}" not in text


def _rotate_on(window, qtbot, slot: int) -> None:
    """A left-button drag in ``slot``'s viewport through the interactor (a camera rotation)."""
    renderer = window.scene.renderers[slot]
    width, height = window.viewports.ren_win.GetSize()
    x0, y0, x1, y1 = renderer.GetViewport()
    cx, cy = int((x0 + x1) / 2 * width), int((y0 + y1) / 2 * height)
    interactor = window.viewports.iren.interactor
    interactor.SetEventInformation(cx, cy, 0, 0, "\0", 0)
    interactor.InvokeEvent("LeftButtonPressEvent")
    for i in range(1, 13):
        interactor.SetEventInformation(cx + 9 * i, cy + 4 * i, 0, 0, "\0", 0)
        interactor.InvokeEvent("MouseMoveEvent")
    interactor.InvokeEvent("LeftButtonReleaseEvent")
    qtbot.wait(50)


def test_a_rotation_on_b_keeps_all_of_a_inside_the_clipping_range(make_window, qtbot):
    """A large A beside a small B, cameras linked: a rotation in B's viewport (where VTK fits
    the clipping range to B alone) must leave every vertex of A in front of the camera
    between the near and far planes."""
    window = make_window()
    small = made.ellipsoid(subdivisions=2)
    big = made.sphere(2)
    big = mesh_from_arrays(big.vertices * 6.0 + [0.0, 0.0, 2.0], big.faces, name="big")
    for slot, mesh in enumerate((big, small)):
        window.session.set_mesh(slot, mesh, None)
        window.session.set_spectrum(slot, compute_spectrum(mesh, K, cache=False))
    window.scene.reset_view()
    qtbot.wait(50)
    assert window.scene.linked
    _rotate_on(window, qtbot, 1)
    for renderer in window.scene.renderers:
        camera = renderer.GetActiveCamera()
        near, far = camera.GetClippingRange()
        depth = (big.vertices - np.array(camera.GetPosition())) @ \
            np.array(camera.GetDirectionOfProjection())
        front = depth[depth > 0]
        assert front.size == big.n_vertices  # the camera is outside A
        assert near <= front.min() and front.max() <= far, (near, far, front.min(), front.max())


def test_the_views_draw_with_one_headlight_on_a_flat_background(window, qtbot):
    """What a frame costs llvmpipe per pixel: one light (not pyvista's five-light kit), no
    gradient behind; an ambient share keeps the rims that face away from it colored."""
    from wksviewer.app.scene.viewer import AMBIENT

    quiet(qtbot, window)
    views = {"main": window.scene, "fields": dock(window, "teaching-fields").view.pair}
    for name, view in views.items():
        for slot, renderer in enumerate(view.renderers):
            lights = renderer.GetLights()
            assert lights.GetNumberOfItems() == 1, (name, slot)
            assert lights.GetItemAsObject(0).LightTypeIsHeadlight(), (name, slot)
            assert not renderer.GetGradientBackground(), (name, slot)
            actor = view.surface_actors[slot]
            assert actor is not None and actor.GetProperty().GetAmbient() == AMBIENT


def test_a_pick_paints_its_texts_with_its_frame(window, qtbot):
    """The Pick dock's new text is painted after the frame of the pick was rendered: the
    window composes the texts and the frame once (not the texts first with the old frame)."""
    from qtpy.QtCore import QEvent, QObject

    quiet(qtbot, window)
    label = dock(window, "pick").info_label
    order = []

    class Paints(QObject):
        def eventFilter(self, watched, event):  # noqa: N802 - Qt's name
            if watched is label and event.type() == QEvent.Paint:
                order.append("paint")
            return False

    paints = Paints()
    label.installEventFilter(paints)
    window.viewports.ren_win.AddObserver("StartEvent", lambda *_: order.append("render"))
    for vertex in (visible_vertex(window, 0), 3):
        order.clear()
        window.session.set_pick(0, vertex)
        qtbot.waitUntil(lambda: "paint" in order and "render" in order)
        assert order.index("render") < order.index("paint"), order
    label.removeEventFilter(paints)
