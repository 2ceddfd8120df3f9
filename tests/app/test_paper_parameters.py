"""View → Reset to the paper's parameters, and a new pair saying which band and σ it kept
from the old one (issue 16, "Defaults and undo")."""

from __future__ import annotations

import pytest

from wksviewer.app.session import PAPER_PARAMETERS, Parameters, Session
from wksviewer.app.sources import ShapeSource
from wksviewer.core import shapes as made

from .conftest import K, wait_ready

pytestmark = pytest.mark.gui


def test_a_new_pair_says_it_kept_the_band_and_sigma_and_reset_gives_the_papers(
        make_window, shapes, qtbot):
    window = make_window(session=Session(Parameters(n_eigenpairs=K)))
    meshes, spectra = shapes
    for slot, mesh in enumerate(meshes):
        window.session.set_mesh(slot, mesh, None)
        window.session.set_spectrum(slot, spectra[slot])
    s = window.session
    axis = s.descriptors.axis
    s.set_parameters(variance=12.0, band=(float(axis[5]), float(axis[40])), n_matches=9,
                     colormap="plasma")
    window.statusBar().clearMessage()
    window.put_mesh(1, ShapeSource(made.torus()))
    message = window.statusBar().currentMessage()
    assert message.startswith(f"band {axis[5]:.2f} … {axis[40]:.2f} (log E) and σ = 12 δ kept "
                              "for the new pair"), message
    assert "Reset to the paper's parameters" in message
    assert s.parameters.variance == 12.0  # kept, and said so
    # the paper's parameters: the view's own choices stay
    actions = {a.text().replace("&", ""): a for a in window.view_menu.actions()}
    actions["Reset to the paper's parameters"].trigger()
    for name, value in PAPER_PARAMETERS.items():
        assert getattr(s.parameters, name) == value
    assert (s.parameters.n_matches, s.parameters.colormap) == (9, "plasma")
    assert "the paper's parameters" in window.statusBar().currentMessage()
    qtbot.waitUntil(lambda: not window.jobs, timeout=60000)  # N = 300 for the torus
    # with the paper's band and σ, a new pair has nothing to say
    window.statusBar().clearMessage()
    window.put_mesh(1, ShapeSource(made.ellipsoid(subdivisions=2)))
    assert "kept for the new pair" not in window.statusBar().currentMessage()
    wait_ready(qtbot, window)
