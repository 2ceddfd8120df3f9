"""The Pick dock's go-to-vertex row and Copy (issue 16: pick by vertex index, copy the pick's
information as text)."""

from __future__ import annotations

import pytest
from qtpy.QtCore import Qt
from qtpy.QtWidgets import QApplication

from wksviewer.app.docks import PickDock
from wksviewer.app.docks.pick import pick_text, plain_text
from wksviewer.app.session import Parameters, Session

from ..conftest import K, dock

pytestmark = pytest.mark.gui


@pytest.fixture
def pick_window(make_window, shapes, qtbot):
    window = make_window(session=Session(Parameters(n_eigenpairs=K)), docks=[PickDock])
    meshes, spectra = shapes
    for slot, mesh in enumerate(meshes):
        window.session.set_mesh(slot, mesh, None)
        window.session.set_spectrum(slot, spectra[slot])
    return window


def test_go_to_vertex_picks_it_on_a_or_b(pick_window, qtbot):
    window = pick_window
    pick = dock(window, "pick")
    n_b = window.session.slots[1].mesh.n_vertices
    pick.slot_box.setCurrentIndex(1)
    assert pick.vertex_box.maximum() == n_b - 1
    pick.vertex_box.selectAll()
    qtbot.keyClicks(pick.vertex_box, "42")
    qtbot.keyClick(pick.vertex_box, Qt.Key_Return)
    assert (window.session.pick.slot, window.session.pick.vertex) == (1, 42)
    assert window.session.matches is not None and window.session.matches.target == 0
    assert "<b>Picked</b>: B, vertex 42" in pick.info_label.text()
    # a click's pick (here the session's) shows in the row
    window.session.set_pick(0, 7)
    assert (pick.slot_box.currentIndex(), pick.vertex_box.value()) == (0, 7)
    pick.vertex_box.setValue(9)
    qtbot.mouseClick(pick.go_button, Qt.LeftButton)
    assert (window.session.pick.slot, window.session.pick.vertex) == (0, 9)
    qtbot.keyClick(pick.vertex_box, Qt.Key_Up)
    assert pick.vertex_box.value() == 10
    pick.vertex_box.setValue(0)
    qtbot.keyClick(pick.vertex_box, Qt.Key_Down)  # stays in the mesh
    assert pick.vertex_box.value() == 0


@pytest.mark.parametrize("typed, said", [
    ("99999999", "there is no vertex 99,999,999"),
    ("-5", "no vertex index is a negative number"),
    ("12a", "'12a' is not a vertex index"),
    ("", "'' is not a vertex index")])
def test_an_index_beyond_the_mesh_is_refused_not_turned_into_another(pick_window, qtbot,
                                                                      typed, said):
    window = pick_window
    window.session.set_pick(0, 7)
    pick = dock(window, "pick")
    n = window.session.slots[0].mesh.n_vertices
    pick.vertex_box.clear()
    qtbot.keyClicks(pick.vertex_box, typed)
    assert pick.vertex_box.text() == typed  # kept as typed
    qtbot.keyClick(pick.vertex_box, Qt.Key_Return)
    assert (window.session.pick.slot, window.session.pick.vertex) == (0, 7)  # unchanged
    message = window.statusBar().currentMessage()
    assert f"A has {n:,} vertices, numbered 0 … {n - 1:,}: {said}" in message
    pick.vertex_box.setText(f"{n - 1:,}")  # thousands separators are fine
    assert pick.go_to_vertex() and window.session.pick.vertex == n - 1


def test_go_to_vertex_says_why_it_cannot_pick(make_window, shapes, qtbot):
    window = make_window(session=Session(Parameters(n_eigenpairs=K)), docks=[PickDock])
    meshes, _ = shapes
    window.session.set_mesh(0, meshes[0], None)  # no spectrum yet
    pick = dock(window, "pick")
    assert not pick.slot_box.currentIndex() and pick.go_button.isEnabled()
    pick.vertex_box.setValue(3)
    assert not pick.go_to_vertex()
    assert window.session.pick is None
    assert "cannot pick A vertex 3: A has no spectrum yet" in window.statusBar().currentMessage()
    pick.slot_box.setCurrentIndex(1)  # B holds no mesh: nothing to pick
    assert not pick.go_button.isEnabled() and not pick.vertex_box.isEnabled()


def test_copy_puts_the_pick_as_plain_text_on_the_clipboard(pick_window, qtbot):
    window = pick_window
    window.session.set_pick(0, 7)
    pick = dock(window, "pick")
    qtbot.mouseClick(pick.copy_button, Qt.LeftButton)
    text = QApplication.clipboard().text()
    assert text == plain_text(pick_text(window.session))
    lines = text.splitlines()
    assert lines[0] == "Picked: A, vertex 7"
    best = int(window.session.matches.indices[0])
    assert any(line.startswith(f"Best match: B, vertex {best} (distance ") for line in lines)
    assert "<" not in text and "True correspondent (vertex order): vertex 7, rank" in text


def test_the_match_lines_are_described_by_the_colormap_they_are_drawn_with(pick_window):
    window = pick_window
    window.session.set_parameters(colormap="viridis", n_matches=22)
    window.session.set_pick(0, 7)
    text = plain_text(pick_text(window.session))
    d = window.session.matches.distances
    assert (f"22 match lines, viridis's low end = best ({d[0]:.3g}) … high end = 22nd "
            f"({d[-1]:.3g}); white = best match") in text
    assert "blue" not in text and "red" not in text
