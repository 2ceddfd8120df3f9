"""The Match dock: greedy matching in the background, drawn as lines between the viewports,
colored by agreement with the ground truth, with a hit-rate readout."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from qtpy.QtCore import Qt  # noqa: E402

from wksviewer.app.docks.match import (GOOD_ERROR, compute_matching,  # noqa: E402
                                      truth_from_session)
from wksviewer.app.session import Parameters, Session  # noqa: E402
from wksviewer.core import compute_descriptors, compute_spectrum, mesh_from_arrays  # noqa: E402
from wksviewer.core.correspondence import Correspondence  # noqa: E402
from wksviewer.core.meshio import write_mesh  # noqa: E402
from wksviewer.core.shapes import bumpy_ellipsoid  # noqa: E402

from ..conftest import display_point, settle, wait_descriptors, wait_ready  # noqa: E402


K = 40


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """A bumpy ellipsoid (no symmetry) and the same shape with its vertices in another order."""
    mesh = bumpy_ellipsoid(3)
    perm = np.random.default_rng(0).permutation(mesh.n_vertices)
    other = mesh_from_arrays(mesh.vertices[perm], np.argsort(perm)[mesh.faces], name="shuffled")
    folder = tmp_path_factory.mktemp("match")
    a, b = folder / "bumpy.ply", folder / "shuffled.ply"
    write_mesh(a, mesh)
    write_mesh(b, other)
    truth = np.argsort(perm)  # vertex i of A is vertex truth[i] of B
    gt = folder / "b.gt.txt"  # line j: the vertex of A that vertex j of B is
    gt.write_text("\n".join(str(int(t)) for t in perm) + "\n")
    return {"a": a, "b": b, "mesh": mesh, "other": other, "truth": truth, "gt": gt}


def test_compute_matching_of_a_shuffled_copy_is_exact(pair):
    mesh, other, truth = pair["mesh"], pair["other"], pair["truth"]
    descriptors = compute_descriptors([compute_spectrum(mesh, K), compute_spectrum(other, K)])
    values_a, values_b = descriptors.values
    source_of_target = np.empty_like(truth)
    source_of_target[truth] = np.arange(truth.size)  # the file's direction: B → A
    result = compute_matching(mesh, other, values_a, values_b, "wks", descriptors.delta, None,
                              count=20, candidates=4,
                              truth=Correspondence(source_of_target, mesh.n_vertices))
    assert len(result.matching) == 20
    assert (truth[result.matching.source] == result.matching.target).all()
    assert np.allclose(result.errors, 0) and result.hit_rate == 1.0
    assert (result.colors() == [46, 204, 64]).all()  # every line green
    # judged against a wrong truth (the plain vertex order) the same lines are errors
    wrong = compute_matching(mesh, other, values_a, values_b, "wks", descriptors.delta, None,
                             count=20, candidates=4,
                             truth=Correspondence.identity(mesh.n_vertices, other.n_vertices))
    assert (wrong.errors > GOOD_ERROR).mean() > 0.8 and wrong.hit_rate < 0.2


def _window(make_window):
    """A window with the viewer's docks and the Match dock."""
    from wksviewer.app.docks import VIEWER_DOCKS, MatchDock

    return make_window(session=Session(Parameters(n_eigenpairs=K)),
                       docks=[*VIEWER_DOCKS, MatchDock])


@pytest.mark.gui
def test_match_dock_draws_judged_lines_between_the_meshes(qtbot, make_window, pair, tmp_path):
    window = _window(make_window)
    window.open_file(0, str(pair["a"]))
    window.open_file(1, str(pair["b"]))
    wait_ready(qtbot, window)
    session = window.session
    truth = Correspondence.read(pair["gt"], pair["mesh"].n_vertices, pair["other"].n_vertices)
    session.set_correspondence(truth.source_of_target, str(pair["gt"]))
    assert (truth_from_session(session).target_of_source() == pair["truth"]).all()
    dock = next(d for d in window.docks if d.objectName() == "match")
    dock.count_box.setValue(15)
    qtbot.mouseClick(dock.match_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: dock.result is not None and not window.jobs, timeout=60000)
    settle(qtbot, window)
    result = dock.result
    assert len(result.matching) == 15
    assert (pair["truth"][result.matching.source] == result.matching.target).all()
    assert "15 of 15 within" in dock.readout.text() and "hit rate at 1 %: 100 %" in dock.readout.text()
    # one line per pair, from the source's place in A's viewport to the target's in B's
    ends = window.scene.match_lines.end_points()
    assert ends.shape == (15, 2, 2)
    for (start, end), a, b in zip(ends, result.matching.source, result.matching.target):
        assert np.allclose(start, display_point(window.scene.renderers[0],
                                                pair["mesh"].vertices[a]), atol=1.0)
        assert np.allclose(end, display_point(window.scene.renderers[1],
                                              pair["other"].vertices[b]), atol=1.0)
    path = tmp_path / "match.png"
    assert window.save_screenshot(str(path)) and path.stat().st_size > 10000
    # the lines follow the camera
    window.scene.renderers[0].GetActiveCamera().Azimuth(30)
    settle(qtbot, window)
    moved = window.scene.match_lines.end_points()
    assert not np.allclose(moved[:, 0], ends[:, 0], atol=1.0)
    # hiding, and a new σ (new descriptors) takes the stale lines away
    dock.show_box.setChecked(False)
    assert not window.scene.match_lines.visible
    dock.show_box.setChecked(True)
    assert window.scene.match_lines.visible
    session.set_parameters(variance=5.0)
    wait_descriptors(qtbot, window)
    settle(qtbot, window)
    assert dock.result is None and not window.scene.match_lines.visible
    assert "Match again" in dock.readout.text()


@pytest.mark.gui
def test_match_needs_two_meshes(qtbot, make_window, pair):
    window = _window(make_window)
    window.open_file(0, str(pair["a"]))
    wait_ready(qtbot, window, slots=(0,))
    dock = next(d for d in window.docks if d.objectName() == "match")
    qtbot.mouseClick(dock.match_button, Qt.LeftButton)
    assert window.last_error is not None and "two meshes" in window.last_error
    assert dock.result is None and not window.jobs


@pytest.mark.gui
def test_match_judges_a_topology_perturbed_pair_by_its_partial_ground_truth(qtbot, make_window):
    """Perturb → topology → Make B from A → Match: the glued vertices of A have no counterpart,
    so the truth is partial; the pairs it knows are judged, the rest counted (issue 16, 1)."""
    from wksviewer.app.docks import VIEWER_DOCKS, MatchDock, PerturbDock
    from wksviewer.app.sources import ShapeSource
    from wksviewer.core.shapes import bent_tube

    window = make_window(session=Session(Parameters(n_eigenpairs=30, n_matches=10)),
                         docks=[*VIEWER_DOCKS, MatchDock, PerturbDock])
    window.put_mesh(0, ShapeSource(bent_tube(30, 18)))
    wait_ready(qtbot, window, slots=(0,))
    perturb_dock = next(d for d in window.docks if d.objectName() == "perturb")
    perturb_dock.kind_box.setCurrentIndex(perturb_dock.kind_box.findData("topology"))
    perturb_dock.strength_box.setValue(3)
    qtbot.mouseClick(perturb_dock.make_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: len(perturb_dock.history) == 1 and not window.jobs, timeout=60000)
    truth = window.session.perturbation.truth
    assert not truth.has_target.all()  # glued: some vertices of A have no counterpart
    dock = next(d for d in window.docks if d.objectName() == "match")
    dock.count_box.setValue(40)
    qtbot.mouseClick(dock.match_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: dock.result is not None and not window.jobs, timeout=60000)
    result = dock.result
    text = dock.readout.text()
    assert "no ground truth" not in text
    known = truth.has_target[result.matching.source]
    assert (result.judged == known).all() and known.sum() >= 30
    assert f"of {int(known.sum())} within" in text and "hit rate at 1 %" in text
    unjudged = int((~known).sum())
    assert (f"{unjudged} of {len(result.matching)} not judged" in text) == (unjudged > 0)
    # each judged error is the geodesic distance to the true correspondent (the core's own)
    from wksviewer.core.geodesic import GeodesicSolver

    mesh_b = window.session.slots[1].mesh
    solver = GeodesicSolver(mesh_b, "heat")
    for error, a, b in list(zip(result.errors, result.matching.source,
                                result.matching.target))[:5]:
        if np.isnan(error):
            continue
        expected = min(solver.from_source(int(t))[b] for t in truth.targets(int(a)))
        assert np.isclose(error, expected / np.sqrt(mesh_b.area()))
    # a line is colored only where it was judged
    plain = (result.colors() == [90, 200, 250]).all(axis=1)
    assert (plain == ~known).all()


@pytest.mark.gui
def test_the_readout_says_what_match_waits_for(qtbot, make_window, pair):
    """Two meshes loaded is not "Load two meshes" (issue 16, 5)."""
    window = _window(make_window)
    dock = next(d for d in window.docks if d.objectName() == "match")
    assert dock.readout.text() == "Open A and B, then Match."
    window.open_file(0, str(pair["a"]))
    wait_ready(qtbot, window, slots=(0,))
    assert dock.readout.text() == "Open B, then Match."
    window.open_file(1, str(pair["b"]))
    qtbot.waitUntil(lambda: window.session.slots[1].mesh is not None, timeout=10000)
    if window.session.slots[1].spectrum is None:
        assert dock.readout.text() == "Waiting for the spectrum of B; then Match."
    wait_ready(qtbot, window)
    assert dock.readout.text() == "Ready: Match A → B."
