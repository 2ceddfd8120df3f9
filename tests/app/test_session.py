"""The session model without a display: what each change recomputes, and its numbers
against the core."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from wksviewer.app.session import Parameters, Session, fast_descriptors
from wksviewer.core.correspondence import Correspondence, CorrespondenceError
from wksviewer.core.distance import rank_of
from wksviewer.core import compute_descriptors, load_mesh


@pytest.fixture
def session(meshes, spectra):
    s = Session()
    s.set_mesh(0, load_mesh(meshes["a"]), str(meshes["a"]))
    s.set_mesh(1, load_mesh(meshes["b"]), str(meshes["b"]))
    s.set_spectrum(0, spectra["a"])
    s.set_spectrum(1, spectra["b"])
    return s


def test_session_imports_no_qt_or_vtk():
    code = ("import sys, wksviewer.app.session; "
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('qtpy', 'PySide6', 'PyQt5', 'PyQt6', 'vtk', 'vtkmodules', 'pyvista', 'superqt')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.parametrize("kind", ["wks", "hks", "shks"])
def test_fast_descriptors_equal_the_core(session, spectra, kind):
    session.set_parameters(kind=kind, variance=5.0)
    ours = session.descriptors
    core = compute_descriptors([spectra["a"], spectra["b"]], kind, 100, 5.0)
    np.testing.assert_allclose(ours.axis, core.axis)
    assert ours.delta == pytest.approx(core.delta)
    for mine, theirs in zip(ours.values, core.values):
        assert mine.dtype == np.float32
        np.testing.assert_allclose(mine, theirs, rtol=2e-4, atol=1e-6 * np.abs(theirs).max())


def test_scaled_hks_of_a_mesh_in_two_pieces_equals_the_core(tmp_path):
    # the heat trace counts one zero eigenvalue per component (Sun et al.): with two spheres
    # the session must divide by 2 + Σ exp(−λt) as the core does, not by 1 + …
    import trimesh

    from wksviewer.core import compute_spectrum, mesh_from_arrays

    ico = trimesh.creation.icosphere(subdivisions=2)
    vertices = np.concatenate([ico.vertices, ico.vertices * 0.6 + [3.0, 0.0, 0.0]])
    faces = np.concatenate([ico.faces, ico.faces + len(ico.vertices)])
    mesh = mesh_from_arrays(vertices, faces, name="two spheres")
    spectrum = compute_spectrum(mesh, k=30, cache=tmp_path)
    assert spectrum.n_components == 2
    s = Session()
    for slot in (0, 1):
        s.set_mesh(slot, mesh)
        s.set_spectrum(slot, spectrum)
    s.set_parameters(kind="shks")
    core = compute_descriptors([spectrum, spectrum], "shks", s.parameters.n_energies)
    np.testing.assert_allclose(s.descriptors.values[0], core.values[0], rtol=2e-4,
                               atol=1e-6 * np.abs(core.values[0]).max())


def test_pick_distances_equal_the_core(session, spectra):
    session.set_pick(0, 17)
    core = compute_descriptors([spectra["a"], spectra["b"]])
    expected = core.distances(0, 17)
    for slot in (0, 1):
        np.testing.assert_allclose(session.distances[slot], expected[slot], rtol=1e-4,
                                   atol=1e-7)
    assert session.distances[0][17] == 0
    k = session.parameters.n_matches
    assert session.matches.target == 1 and session.matches.indices.shape == (k,)
    # the matches are the k nearest by the core's float64 distances (up to float32 ties)
    nearest = np.sort(expected[1])[:k]
    np.testing.assert_allclose(np.sort(expected[1][session.matches.indices]), nearest, rtol=1e-4)


def test_each_change_recomputes_only_what_it_invalidates(session):
    session.set_pick(1, 5)
    counts = dict(session.counts)
    session.set_parameters(band=(session.descriptors.axis[10], session.descriptors.axis[40]))
    assert session.counts["descriptors"] == counts["descriptors"]
    assert session.counts["distances"] == counts["distances"] + 1
    assert session.band_columns == (10, 41)
    session.set_parameters(n_matches=7)
    assert session.counts["distances"] == counts["distances"] + 2
    assert session.matches.indices.shape == (7,)
    session.set_parameters(variance=3.0)
    assert session.counts["descriptors"] == counts["descriptors"] + 1
    assert session.counts["spectra"] == counts["spectra"]
    session.set_parameters(colormap="jet", log_scale=False)
    assert session.counts["descriptors"] == counts["descriptors"] + 1
    assert session.counts["distances"] == counts["distances"] + 3
    # fewer eigenpairs truncates the spectrum that is there: no new spectrum is needed
    session.set_parameters(n_eigenpairs=100)
    assert all(slot.spectrum.k == 100 for slot in session.slots)
    assert not session.needs_spectrum(0) and not session.needs_spectrum(1)
    session.set_parameters(n_eigenpairs=400)
    assert session.needs_spectrum(0)


def test_a_band_narrows_the_sum(session):
    session.set_pick(0, 3)
    whole = session.distances[1].copy()
    axis = session.descriptors.axis
    session.set_parameters(band=(axis[0], axis[49]))
    half = session.distances[1]
    assert (half <= whole + 1e-6).all() and (half < whole).any()


def test_events_fire(session):
    seen = []
    session.pick_changed.connect(lambda pick: seen.append(("pick", pick)))
    session.descriptors_changed.connect(lambda: seen.append(("descriptors",)))
    session.parameters_changed.connect(lambda names: seen.append(("parameters", names)))
    session.set_pick(0, 2)
    session.set_parameters(variance=6.0)
    assert ("pick", session.pick) in seen
    assert ("parameters", frozenset({"variance"})) in seen
    assert ("descriptors",) in seen


def test_true_correspondent_by_vertex_order_and_by_file(session, tmp_path):
    session.set_pick(0, 11)
    assert session.true_correspondent() == 11
    info = session.summary()
    assert info["true_rank"] == rank_of(session.distances[1], 11)  # 0 = the best match
    session.set_parameters(vertex_order=False)
    assert session.true_correspondent() is None
    n = session.slots[0].mesh.n_vertices
    source_of_target = np.roll(np.arange(n), 5)  # line j: the vertex of A that B's j is
    path = tmp_path / "map.txt"
    path.write_text("\n".join(str(i) for i in source_of_target))
    session.set_correspondence(Correspondence.read(path, n, n).source_of_target, str(path))
    assert session.true_correspondent() == int(np.flatnonzero(source_of_target == 11)[0]) == 16
    session.set_pick(1, 30)
    assert session.true_correspondent() == source_of_target[30] == 25


def _partial_map(n_a: int, n_b: int) -> np.ndarray:
    """B → A: B's 0 has no correspondent, B's 1 and 2 both come from A's 7, A's 3 has none."""
    mapping = np.arange(n_b) % n_a
    mapping[0] = -1
    mapping[[1, 2]] = 7
    mapping[mapping == 3] = -1
    return mapping


def test_minus_one_and_a_vertex_of_a_without_correspondent_give_none(session):
    n = session.slots[0].mesh.n_vertices
    session.set_correspondence(_partial_map(n, n))
    session.set_pick(1, 0)
    assert session.true_correspondent() is None
    assert session.summary()["true"] is None
    session.set_pick(1, 5)
    assert session.true_correspondent() == 5
    session.set_pick(0, 3)
    assert session.true_correspondent() is None  # no vertex of B comes from A's 3
    session.set_pick(0, 9)
    assert session.true_correspondent() == 9


def test_several_correspondents_give_the_nearest_in_feature_space(session):
    n = session.slots[0].mesh.n_vertices
    session.set_correspondence(_partial_map(n, n))
    session.set_pick(0, 7)
    d = session.distances[1]
    candidates = [1, 2, 7]
    assert session.true_correspondent() == candidates[int(np.argmin(d[candidates]))]


def test_swap_keeps_the_true_correspondent(session):
    n = session.slots[0].mesh.n_vertices
    mapping = _partial_map(n, n)
    session.set_correspondence(mapping)
    b_mesh = session.slots[1].mesh
    expected = {}
    for slot, vertex in [(1, 0), (1, 1), (1, 20), (0, 3), (0, 20), (0, 7)]:
        session.set_pick(slot, vertex)
        expected[(slot, vertex)] = session.true_correspondent()
    assert expected[(1, 1)] == 7 and expected[(1, 20)] == 20 and expected[(0, 20)] == 20
    session.swap()
    assert session.slots[0].mesh is b_mesh and session.correspondence is not None
    for (slot, vertex), true in expected.items():
        session.set_pick(1 - slot, vertex)  # the same vertex of the same mesh, in its new slot
        assert session.true_correspondent() == true, (slot, vertex)
    # the maps read from the meshes' new places: B (the old A) → A (the old B)
    assert session.target_of_source() is session.correspondence.source_of_target
    inverse = session.source_of_target()
    has = inverse >= 0
    assert np.array_equal(np.flatnonzero(has), np.unique(mapping[mapping >= 0]))
    assert np.array_equal(mapping[inverse[has]], np.flatnonzero(has))
    assert inverse[7] == 1  # the lowest of B's 1, 2 and 7, which all come from A's 7
    session.swap()
    assert np.array_equal(session.source_of_target(), mapping)


def test_a_ground_truth_belongs_to_its_meshes(session, meshes):
    n = session.slots[0].mesh.n_vertices
    session.set_correspondence(np.arange(n)[::-1].copy(), "map.txt")
    session.set_mesh(1, load_mesh(meshes["b"]), str(meshes["b"]))  # the same file again
    assert session.correspondence is not None and session.correspondence_path == "map.txt"
    session.set_mesh(1, session.slots[0].mesh)  # another mesh, with fitting vertex counts
    assert session.correspondence is None and session.correspondence_path is None
    with pytest.raises(CorrespondenceError, match="has 3 entries, but B has"):
        session.set_correspondence(np.arange(3))
    with pytest.raises(CorrespondenceError, match="-1 \\(none\\)"):
        session.set_correspondence(np.full(n, n))


def test_one_mesh_alone_colors_itself(meshes, spectra):
    s = Session()
    s.set_mesh(0, load_mesh(meshes["a"]))
    s.set_spectrum(0, spectra["a"])
    s.set_pick(0, 4)
    assert s.distances[0] is not None and s.distances[1] is None
    assert s.matches is None
    assert s.summary()["best"] is None


def test_swap_keeps_the_pick_on_its_mesh(session):
    session.set_pick(0, 9)
    mesh = session.slots[0].mesh
    session.swap()
    assert session.slots[1].mesh is mesh
    assert session.pick.slot == 1 and session.pick.vertex == 9
    assert session.matches.target == 0


def test_a_new_mesh_drops_only_its_own_pick(session, meshes):
    session.set_pick(0, 9)
    session.set_mesh(1, load_mesh(meshes["b"]))
    assert session.pick is not None and session.pick.slot == 0
    assert session.distances[1] is None  # B has no spectrum yet
    session.set_mesh(0, load_mesh(meshes["a"]))
    assert session.pick is None


def test_bad_parameters_are_refused(session):
    with pytest.raises(ValueError, match="σ must be"):
        session.set_parameters(variance=0.1)
    with pytest.raises(ValueError, match="unknown descriptor"):
        session.set_parameters(kind="sift")
    assert session.parameters == Parameters()


def test_fast_descriptors_is_what_the_session_uses(session):
    again = fast_descriptors(session.slots, session.parameters)
    for mine, theirs in zip(again.values, session.descriptors.values):
        np.testing.assert_array_equal(mine, theirs)


def test_descriptors_computed_before_are_shown_again_without_computing(session, monkeypatch):
    """σ dragged back to a value it passed, or a switch back to the WKS: the descriptors of
    that parameter set come from the session's cache, at once; new meshes or spectra forget
    them, and the cache keeps to its size."""
    import wksviewer.app.session as module

    asked = []
    session.descriptor_runner = asked.append
    session.set_pick(0, 5)
    first = session.descriptors

    def deliver():
        request = asked.pop()
        assert session.receive_descriptors(request, request.compute())

    session.set_parameters(variance=4.0)
    deliver()
    at_four = session.descriptors
    session.set_parameters(kind="hks")
    deliver()
    session.set_parameters(variance=7.0, kind="wks")  # the first parameter set: no request
    assert asked == [] and session.descriptors is first and not session.descriptors_pending
    session.set_parameters(variance=4.0)
    assert asked == [] and session.descriptors is at_four
    expected = fast_descriptors(session.slots, session.parameters)
    np.testing.assert_array_equal(session.descriptors.stacked, expected.stacked)
    # the distances follow the cached descriptors
    np.testing.assert_array_equal(session.distances[1],
                                  at_four.distances(0, 5, session.band_columns)[1])
    # a result asked for and overtaken by a cached one is dropped when it comes
    session.set_parameters(variance=9.0)
    late = asked.pop()
    session.set_parameters(variance=7.0)
    assert session.descriptors is first
    assert not session.receive_descriptors(late, late.compute())
    assert session.descriptors is first
    # new spectra: what was computed for the old ones is gone
    session.set_spectrum(1, session.slots[1].spectrum)
    session.set_parameters(variance=4.0)
    assert len(asked) == 1
    deliver()
    # a cache of one parameter set's size keeps only the newest
    monkeypatch.setattr(module, "DESCRIPTOR_CACHE_BYTES", session.descriptors.stacked.nbytes)
    session.set_parameters(variance=5.0)
    deliver()
    session.set_parameters(variance=4.0)
    assert len(asked) == 1
