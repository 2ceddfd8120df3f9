"""File → Examples opens the demo pair, shapes made in code, and the demo with a perturbed copy."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from wksviewer.app.workers import JobKind  # noqa: E402
from wksviewer.core import demo  # noqa: E402
from .conftest import teaching_docks  # noqa: E402

pytestmark = pytest.mark.gui


def test_examples_menu_opens_shapes_made_in_code(window, qtbot):
    menu = window.examples_menu
    titles = [a.text() for a in menu.actions()]
    assert len(titles) == 6 and any("Torus" in t for t in titles)
    assert menu.menuAction() in window.menu("File").actions()
    torus = next(a for a in menu.actions() if a.objectName() == "example-torus")
    torus.trigger()
    s = window.session
    assert s.slots[0].mesh.name == "torus" and s.slots[0].mesh.n_vertices == 2560
    assert s.slots[1].mesh is None
    assert any(j.kind is JobKind.SPECTRUM and j.slot == 0 for j in window.jobs)


def test_examples_menu_opens_the_demo_pair(window, qtbot):
    action = next(a for a in window.examples_menu.actions() if a.objectName() == "example-demo")
    action.trigger()
    names = [p.name for p in demo.demo_files()]
    qtbot.waitUntil(lambda: [getattr(s.mesh, "name", None) for s in window.session.slots]
                    == names, timeout=20000)


def test_examples_menu_opens_the_demo_with_a_perturbed_copy(make_window, qtbot):
    from wksviewer.app.docks import PerturbDock

    w = make_window(docks=[*teaching_docks(), PerturbDock])
    action = next(a for a in w.examples_menu.actions() if a.objectName() == "example-demo-holes")
    action.trigger()
    s = w.session
    assert s.slots[0].mesh.name == demo.demo_files()[0].name
    qtbot.waitUntil(lambda: s.slots[1].mesh is not None and s.correspondence is not None,
                    timeout=120000)
    b = s.slots[1].mesh
    assert b.n_vertices < s.slots[0].mesh.n_vertices  # the holes took vertices away
    mapping = s.source_of_target()
    assert mapping.shape == (b.n_vertices,) and (mapping >= 0).all()
    np.testing.assert_array_equal(b.vertices, s.slots[0].mesh.vertices[mapping])
