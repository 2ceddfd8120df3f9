"""Sessions (issue 16): File → Save session… writes the meshes' sources, the parameters, the
pick and the cameras as a small JSON file; File → Open session… (and ``wksviewer
session.json``) restores them; a file that cannot be used is one clear line, and the window
keeps what it had."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wksviewer.app.session import Parameters, Session
from wksviewer.app.session_file import (SessionFileError, is_session_file, read_session,
                                        write_session)
from wksviewer.app.session_menu import cameras_of, open_session, save_session
from wksviewer.app.sources import PerturbationSource, ShapeSource
from wksviewer.core import shapes as made

from .conftest import K, wait_ready

pytestmark = pytest.mark.gui


def _restored(qtbot, window, pick):
    wait_ready(qtbot, window)
    qtbot.waitUntil(lambda: window.session.pick is not None, timeout=30000)
    assert (window.session.pick.slot, window.session.pick.vertex) == pick


def test_a_saved_session_comes_back_whole(make_window, meshes, spectra, qtbot, tmp_path):
    first = make_window()
    first.open_paths([meshes["a"], meshes["b"]])
    wait_ready(qtbot, first)
    axis = first.session.descriptors.axis
    first.session.set_parameters(variance=9.0, n_matches=20, colormap="viridis",
                                 log_scale=False, band=(float(axis[10]), float(axis[60])))
    n = first.session.slots[1].mesh.n_vertices
    truth = tmp_path / "truth.txt"  # a ground truth that is not the vertex order
    truth.write_text("".join(f"{(j + 1) % n}\n" for j in range(n)))
    assert first.load_correspondence_file(str(truth))
    first.session.set_pick(1, 42)
    first.scene_set_linked(False)
    first.scene.renderers[1].GetActiveCamera().Azimuth(40)
    first.scene.renderers[0].GetActiveCamera().Elevation(25)
    path = tmp_path / "kept.json"
    assert save_session(first, path)
    data = json.loads(path.read_text())
    assert data["wksviewer_session"] == 1 and data["pick"] == {"mesh": "B", "vertex": 42}
    assert data["meshes"][0]["file"] == str(meshes["a"]) and data["linked"] is False
    assert data["correspondence"] == "truth.txt"

    second = make_window()
    assert open_session(second, str(path)) is not None
    _restored(qtbot, second, (1, 42))
    assert second.last_error is None
    s1, s2 = first.session, second.session
    assert s2.parameters == s1.parameters
    assert [s.mesh.hash for s in s2.slots] == [s.mesh.hash for s in s1.slots]
    assert not second.scene.linked and not second.link_action.isChecked()
    for saved, now in zip(cameras_of(first), cameras_of(second)):
        for field in ("position", "focal_point", "view_up"):
            assert np.allclose(getattr(saved, field), getattr(now, field))
    assert s2.correspondence_path == str(truth)
    assert np.array_equal(s2.correspondence.source_of_target, s1.correspondence.source_of_target)
    assert s2.summary()["true"] == 43 == s1.summary()["true"]
    assert np.array_equal(s2.matches.indices, s1.matches.indices)
    assert np.allclose(s2.distances[0], s1.distances[0])


def test_a_ground_truth_loaded_before_a_swap_is_saved_for_the_mesh_it_lists(
        make_window, meshes, spectra, qtbot, tmp_path):
    first = make_window()
    first.open_paths([meshes["a"], meshes["b"]])
    wait_ready(qtbot, first)
    n = first.session.slots[1].mesh.n_vertices
    truth = tmp_path / "truth.txt"  # line j: the vertex of A that vertex j of B is
    truth.write_text("".join(f"{(j + 3) % n}\n" for j in range(n)))
    assert first.load_correspondence_file(str(truth))
    first.swap()  # the file's lines are now the vertices of the mesh in A
    first.session.set_pick(0, 10)
    path = tmp_path / "swapped.json"
    assert save_session(first, path)
    data = json.loads(path.read_text())
    assert data["correspondence"] == "truth.txt" and data["correspondence_of"] == "A"
    assert data["meshes"][0]["file"] == str(meshes["b"])

    second = make_window()
    open_session(second, str(path))
    _restored(qtbot, second, (0, 10))
    assert second.last_error is None
    s1, s2 = first.session, second.session
    assert s2.correspondence_slot == 0 == s1.correspondence_slot
    assert np.array_equal(s2.source_of_target(), s1.source_of_target())
    assert s2.summary()["true"] == s1.summary()["true"] == 13
    # and a file that says something else is one clear line
    data["correspondence_of"] = "C"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(SessionFileError, match="correspondence_of"):
        read_session(bad)


def test_a_perturbed_copy_and_a_shape_made_in_code_are_saved_by_their_recipe_and_a_file(
        make_window, qtbot, tmp_path):
    first = make_window(session=Session(Parameters(n_eigenpairs=K)))
    shape = made.bumpy_ellipsoid(2)
    first.put_mesh(0, ShapeSource(shape))
    qtbot.waitUntil(lambda: first.session.slots[0].mesh is not None, timeout=5000)
    first.put_mesh(1, PerturbationSource(shape, "holes", 2, 3))
    wait_ready(qtbot, first)
    assert first.session.correspondence is not None
    first.session.set_pick(0, 5)
    path = tmp_path / "lab.json"
    assert save_session(first, path)
    assert (tmp_path / "lab.A.ply").is_file()  # the shape, written beside its session
    data = json.loads(path.read_text())
    assert data["meshes"][0]["file"] == "lab.A.ply"  # relative: the folder moves as one
    assert data["meshes"][1]["perturbation"] == {"kind": "holes", "strength": 2, "seed": 3}
    assert data["meshes"][1]["of"] == "A"

    second = make_window(session=Session(Parameters(n_eigenpairs=K)))
    open_session(second, str(path))
    _restored(qtbot, second, (0, 5))
    assert second.last_error is None  # the shape's PLY file gives the same mesh (its hash)
    s1, s2 = first.session, second.session
    assert s2.slots[1].mesh.hash == s1.slots[1].mesh.hash
    assert s2.slots[0].mesh.n_vertices == shape.n_vertices
    assert np.allclose(s2.slots[0].mesh.vertices, shape.vertices)
    # the copy's ground truth came with it: the true correspondent and its rank show
    assert np.array_equal(s2.correspondence.source_of_target,
                          s1.correspondence.source_of_target)
    assert s2.summary()["true"] == s1.summary()["true"]
    assert s2.perturbation is not None and s2.perturbation_slots() == (0, 1)


def test_a_session_that_cannot_be_used_is_one_line_and_the_window_keeps_its_meshes(
        make_window, meshes, spectra, qtbot, tmp_path):
    window = make_window()
    window.open_paths([meshes["a"], meshes["b"]])
    wait_ready(qtbot, window)
    hashes = [s.mesh.hash for s in window.session.slots]
    good = tmp_path / "good.json"
    assert save_session(window, good)
    data = json.loads(good.read_text())
    cases = {
        "garbage.json": ("{ not json", "not a session file (not JSON"),
        "other.json": ('{"name": "something else"}', "not a wksviewer session file"),
        "gone.json": (json.dumps({**data, "meshes": [{"file": "nowhere.ply"}, None]}),
                      "nowhere.ply: no such file"),
        "param.json": (json.dumps({**data, "parameters": {"sigma": 3}}),
                       "unknown parameter 'sigma'"),
        "range.json": (json.dumps({**data, "parameters": {"variance": 500}}),
                       "σ must be between 1 and 50"),
        "pick.json": (json.dumps({**data, "pick": {"mesh": "C", "vertex": 1}}), "pick:"),
    }
    for name, (text, expected) in cases.items():
        path = tmp_path / name
        path.write_text(text)
        assert open_session(window, str(path)) is None
        assert window.last_error.startswith(str(path)) and expected in window.last_error, \
            window.last_error
    assert [s.mesh.hash for s in window.session.slots] == hashes
    assert not window.jobs
    # a pick that no longer fits its mesh is dropped with a word, the rest is restored
    path = tmp_path / "far.json"
    path.write_text(json.dumps({**data, "pick": {"mesh": "A", "vertex": 10 ** 6}}))
    window.error_dialog and window.error_dialog.close()
    assert open_session(window, str(path)) is not None
    wait_ready(qtbot, window)
    qtbot.waitUntil(lambda: window.last_error and "far.json" in window.last_error,
                    timeout=10000)
    assert "does not fit" in window.last_error and window.session.pick is None


def test_saving_never_writes_over_an_input(meshes, tmp_path):
    from wksviewer.core import load_mesh

    session = Session()
    session.set_mesh(0, load_mesh(meshes["a"]), str(meshes["a"]))
    with pytest.raises(SessionFileError, match="ellipsoid.obj"):
        write_session(meshes["a"], session)
    assert load_mesh(meshes["a"]).n_vertices == session.slots[0].mesh.n_vertices
    assert is_session_file("x/s.JSON") and not is_session_file("mesh.ply")
    out = tmp_path / "only-a.json"
    write_session(out, session)
    saved = read_session(out)
    assert saved.meshes[1] is None and saved.pick is None and saved.parameters == Parameters()
