"""What the window tells the user, and when (issue 16): every reason it cannot do what was
asked reaches the status bar or a dialog, every error of a burst stays in the dialog, the
colorbar caption names the scale the colors are on, the N box shows the N in use, and the
window's shortcuts still work from a floated dock."""

from __future__ import annotations

import numpy as np
import pytest
from qtpy.QtCore import Qt
from qtpy.QtWidgets import QApplication

from wksviewer.app.docks import VIEWER_DOCKS
from wksviewer.app.session import Parameters, Session
from wksviewer.app.sources import ShapeSource
from wksviewer.core import mesh_from_arrays, shapes

from .conftest import click_vertex, dock, settle, visible_vertex, wait_ready

pytestmark = pytest.mark.gui

K = 30


def _triangle():
    return mesh_from_arrays(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]), np.array([[0, 1, 2]]),
                            name="one triangle")


@pytest.fixture
def pair(make_window, qtbot):
    """A window (the viewer's docks) holding a sphere and an ellipsoid made in code, ready."""
    window = make_window(session=Session(Parameters(n_eigenpairs=K)), docks=VIEWER_DOCKS)
    window.put_mesh(0, ShapeSource(shapes.sphere(2)))
    window.put_mesh(1, ShapeSource(shapes.ellipsoid(subdivisions=2)))
    wait_ready(qtbot, window)
    settle(qtbot, window)
    return window


def test_a_pick_that_cannot_happen_says_the_real_reason(make_window, qtbot):
    # a one-triangle B has one eigenvalue, far above A's: the spectra share no range; A keeps
    # its descriptors alone (stranger F4: A lost its colors, and the files were not named)
    window = make_window(session=Session(Parameters(n_eigenpairs=K)), docks=VIEWER_DOCKS)
    window.put_mesh(0, ShapeSource(shapes.sphere(2)))
    window.put_mesh(1, ShapeSource(_triangle()))
    qtbot.waitUntil(lambda: all(s.spectrum is not None for s in window.session.slots)
                    and not window.jobs, timeout=30000)
    session = window.session
    assert session.slots[0].ready and not session.slots[1].ready
    # the failure itself reached the dialog and the status bar, not only the log, and names
    # the meshes
    for text in (window.last_error, session.descriptors_problem):
        assert "share no eigenvalue range" in text and "B's spectrum has only one" in text
        assert "B (one triangle)" in text and "A (" in text and "is shown alone" in text
    assert window.error_dialog.isVisible()
    settle(qtbot, window)
    click_vertex(qtbot, window, 0, visible_vertex(window, 0))
    qtbot.waitUntil(lambda: session.pick is not None, timeout=5000)
    assert session.distances[0] is not None and session.distances[1] is None
    window.scene.on_pick(1, 0)  # what a click on B calls
    message = window.statusBar().currentMessage()
    assert "share no eigenvalue range" in message and "no spectrum yet" not in message
    assert session.pick.slot == 0


def test_every_error_of_a_burst_stays_in_the_dialog(make_window, qtbot, tmp_path, meshes):
    # what `wksviewer missing.obj bad.ply` does: both files fail, both are said
    window = make_window(docks=VIEWER_DOCKS)
    missing = tmp_path / "missing.obj"
    window.open_paths([str(missing), str(meshes["corrupt"])])
    qtbot.waitUntil(lambda: len(window.errors) == 2 and not window.jobs, timeout=20000)
    text = window.error_dialog.text()
    assert "missing.obj" in text and "broken.ply" in text
    assert "2 problems" in text
    assert "1 more" in window.statusBar().currentMessage()
    # once the dialog is closed, the next error starts a fresh list
    window.error_dialog.done(0)
    window.show_error("something else")
    assert window.errors == ["something else"]
    assert window.error_dialog.text() == "something else"


def test_the_colorbar_caption_follows_the_color_scale(pair, qtbot):
    window = pair
    session = window.session
    session.set_pick(0, 5)
    settle(qtbot, window)
    caption = window.scene.scalar_title
    assert "log scale" in caption.GetInput()
    assert window.scene.lut.GetScale() == 1  # VTK_SCALE_LOG10
    steer = dock(window, "steer")
    steer.scale_box.setCurrentIndex(steer.scale_box.findData(False))
    settle(qtbot, window)
    assert window.scene.lut.GetScale() == 0  # VTK_SCALE_LINEAR
    assert "linear scale" in caption.GetInput() and "log" not in caption.GetInput()
    steer.scale_box.setCurrentIndex(steer.scale_box.findData(True))
    settle(qtbot, window)
    assert window.scene.lut.GetScale() == 1
    assert "log scale" in caption.GetInput() and "linear" not in caption.GetInput()


def test_a_cancelled_spectrum_gives_the_n_box_back_the_n_in_use(pair, qtbot, monkeypatch):
    window = pair
    steer = dock(window, "steer")
    held = window.session.slots[0].full_spectrum.k
    assert held == K
    # a larger N starts new spectra; cancelling them leaves the K there are
    from wksviewer.app import workers

    monkeypatch.setattr(workers, "SUBPROCESS_MIN_VERTICES", 0)  # slow enough to be cancelled
    steer.eigenpairs_box.setValue(K + 40)
    assert window.session.parameters.n_eigenpairs == K + 40
    qtbot.waitUntil(lambda: any(j.running for j in window.jobs), timeout=5000)
    window.cancel_jobs()
    qtbot.waitUntil(lambda: not window.jobs, timeout=30000)
    qtbot.wait(50)
    assert window.session.parameters.n_eigenpairs == K
    assert steer.eigenpairs_box.value() == K
    assert f"back to {K}" in window.statusBar().currentMessage()
    assert window.session.slots[0].ready  # the descriptors there stay in use


def test_shortcuts_work_from_a_floated_dock(pair, qtbot):
    window = pair
    names = [slot.mesh.name for slot in window.session.slots]
    steer = dock(window, "steer")
    steer.setFloating(True)
    steer.show()
    steer.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is steer, timeout=5000)
    qtbot.keyClick(steer.widget(), Qt.Key_X)  # X: swap A and B
    qtbot.waitUntil(lambda: [s.mesh.name for s in window.session.slots] == names[::-1],
                    timeout=3000)
    steer.setFloating(False)


def test_cancelled_spectra_are_all_named_and_reload_computes_them_even_for_shapes(
        make_window, qtbot, tmp_path, monkeypatch):
    """Both spectra cancelled: both meshes named (stranger F2: only the last one was); a mesh
    made in the session (a shape, a perturbed copy) has no file to read again, and Reload
    still computes its missing spectrum (stranger F12: it said so and did not)."""
    from wksviewer.app.workers import JobKind

    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path / "cache"))
    window = make_window(session=Session(Parameters(n_eigenpairs=300)), docks=VIEWER_DOCKS)
    window.put_mesh(0, ShapeSource(shapes.sphere(4)))
    window.put_mesh(1, ShapeSource(shapes.ellipsoid(subdivisions=4)))

    def spectra():
        return [j for j in window.jobs if j.kind is JobKind.SPECTRUM and j.running]

    qtbot.waitUntil(lambda: len(spectra()) == 2, timeout=20000)
    window.job_bar.cancel_all()
    qtbot.waitUntil(lambda: not spectra(), timeout=30000)
    qtbot.wait(50)
    message = window.statusBar().currentMessage()
    assert "A (" in message and "B (" in message and "spectra cancelled" in message
    assert "Reload (F5) computes them again" in message
    assert all(s.spectrum is None for s in window.session.slots)
    window.reload()
    qtbot.waitUntil(lambda: all(s.spectrum is not None for s in window.session.slots),
                    timeout=60000)
