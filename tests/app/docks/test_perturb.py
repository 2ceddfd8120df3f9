"""The Perturb dock makes B from A in the background, keeps the ground truth, and reports the
true correspondent, its rank and the hit rate — checked against the core and plain numpy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from qtpy.QtCore import Qt  # noqa: E402

from wksviewer.app.session import Parameters, Session  # noqa: E402
from wksviewer.core import load_mesh  # noqa: E402
from wksviewer.core.correspondence import Correspondence  # noqa: E402
from wksviewer.core.meshio import write_mesh  # noqa: E402
from wksviewer.core.perturb import perturb  # noqa: E402
from wksviewer.core.shapes import bent_tube  # noqa: E402

from ..conftest import dock as window_dock, settle, visible_vertex, wait_ready  # noqa: E402


pytestmark = pytest.mark.gui

K = 30


@pytest.fixture(scope="module")
def tube_file(tmp_path_factory) -> Path:
    """A small bent tube (506 vertices: its spectrum is solved densely, in a thread)."""
    path = tmp_path_factory.mktemp("perturb") / "tube.ply"
    write_mesh(path, bent_tube(30, 18))
    return path


def _dock(window):
    return next(d for d in window.docks if d.objectName() == "perturb")


def _open(qtbot, make_window, tube_file):
    window = make_window(session=Session(Parameters(n_eigenpairs=K, n_matches=10)))
    window.open_file(0, str(tube_file))
    wait_ready(qtbot, window, slots=(0,))
    return window, _dock(window)


def _make(qtbot, window, dock, kind, strength, count=None):
    dock.kind_box.setCurrentIndex(dock.kind_box.findData(kind))
    dock.strength_box.setValue(strength)
    before = len(dock.history) if count is None else count
    qtbot.mouseClick(dock.make_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: len(dock.history) > before and not window.jobs, timeout=60000)


def _ranks_by_numpy(values_a, values_b, references, targets_of, band):
    """Eq. (11) and the rank of the best true correspondent, in plain numpy."""
    start, stop = band
    ranks = []
    for a in references:
        q = values_a[a, start:stop].astype(np.float64)
        v = values_b[:, start:stop].astype(np.float64)
        s = q + v
        d = np.where(s > 0, np.abs(q - v) / np.where(s > 0, s, 1), 0).sum(axis=1)
        ranks.append(min(np.count_nonzero(d < d[t]) for t in targets_of(a)))
    return np.asarray(ranks)


def test_make_b_keeps_the_ground_truth_and_reports_rank_and_hit_rate(qtbot, make_window,
                                                                     tube_file, tmp_path):
    window, dock = _open(qtbot, make_window, tube_file)
    assert "make B" in dock.summary_label.text()
    _make(qtbot, window, dock, "holes", 3)
    session = window.session
    source = load_mesh(tube_file)
    expected = perturb(source, "holes", 3, seed=0)
    assert session.slots[1].mesh.hash == expected.mesh.hash
    assert np.array_equal(dock.lab.result.ground_truth, expected.ground_truth)
    assert "6 geodesic disks" in dock.summary_label.text()

    # a pick on A: the true correspondent and its rank, from the distances on screen
    inverse = Correspondence(expected.ground_truth, source.n_vertices).target_of_source()
    vertex = visible_vertex(window, 0)
    if inverse[vertex] < 0:  # the vertex facing the camera fell into a hole: take a kept one
        vertex = int(np.flatnonzero(inverse >= 0)[0])
    session.set_pick(0, vertex)
    settle(qtbot, window)
    true = int(inverse[vertex])
    d = session.distances[1]
    rank = int(np.count_nonzero(d < d[true])) + 1
    top = max(1, round(0.01 * expected.mesh.n_vertices))
    text = dock.pick_label.text()
    assert f"vertex {true}, rank {rank:,} of {expected.mesh.n_vertices:,}" in text
    assert ("a hit" if rank <= top else "a miss") in text

    # the session holds B's map to A, so the viewer's green marker sits on the true match
    assert np.array_equal(session.correspondence.source_of_target, expected.ground_truth)
    assert session.true_correspondent() == true
    poly, actor = window.scene.true_markers[1]
    assert actor.GetVisibility()
    np.testing.assert_allclose(poly.points[0], expected.mesh.vertices[true])
    assert f"<b>True correspondent</b> (ground truth): vertex {true}" in window_dock(window, "pick").info_label.text()

    # a pick on B maps back through the ground truth
    session.set_pick(1, 5)
    assert f"A, vertex {expected.ground_truth[5]}, rank" in dock.pick_label.text()
    settle(qtbot, window)
    poly, actor = window.scene.true_markers[0]
    assert actor.GetVisibility()
    np.testing.assert_allclose(poly.points[0], source.vertices[expected.ground_truth[5]])

    # a vertex of A that the holes removed has no counterpart, and no green marker
    removed = int(np.flatnonzero(inverse < 0)[0])
    session.set_pick(0, removed)
    assert "was removed by the perturbation" in dock.pick_label.text()
    settle(qtbot, window)
    assert session.true_correspondent() is None
    assert not any(actor.GetVisibility() for _, actor in window.scene.true_markers)

    # the hit rate: the same 300 references ranked in plain numpy on the session's values
    rate = dock.history[-1]
    assert (rate.kind, rate.strength, rate.descriptor, rate.n_references) == ("holes", 3, "wks", 300)
    has = (np.bincount(expected.ground_truth, minlength=source.n_vertices) > 0)
    pool = np.flatnonzero(has & (session.slots[0].spectrum.mass > 0))
    references = np.sort(np.random.default_rng(0).choice(pool, size=300, replace=False))
    ranks = _ranks_by_numpy(session.slots[0].values32, session.slots[1].values32, references,
                            lambda a: np.flatnonzero(expected.ground_truth == a),
                            session.band_columns)
    assert abs(rate.rate - np.mean(ranks < top)) <= 2 / 300  # float32 near-ties may flip
    assert f"{100 * rate.rate:.1f} %" in dock.rate_label.text()
    assert dock.table.rowCount() == 1 and dock.table.item(0, 0).text() == f"{100 * rate.rate:.1f} %"

    # the picture: the pair with the lines to the best matches
    session.set_pick(0, vertex)
    settle(qtbot, window)
    assert session.matches is not None and session.matches.indices.size == 10
    picture = tmp_path / "perturbed.png"
    assert window.save_screenshot(str(picture))
    assert picture.stat().st_size > 10000

    # a narrower band measures again, and the table keeps both
    axis = session.descriptors.axis
    session.set_parameters(band=(float(axis[10]), float(axis[60])))
    qtbot.waitUntil(lambda: len(dock.history) == 2 and not window.jobs, timeout=30000)
    assert {h.band for h in dock.history} == {None, (float(axis[10]), float(axis[60]))}


def test_compare_and_step_through_strengths(qtbot, make_window, tube_file):
    window, dock = _open(qtbot, make_window, tube_file)
    dock.kind_box.setCurrentIndex(dock.kind_box.findData("microholes"))
    qtbot.mouseClick(dock.compare_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: len(dock.history) == 5 and not dock._sweep and not window.jobs,
                    timeout=120000)
    assert [h.strength for h in dock.history] == [1, 2, 3, 4, 5]
    # stronger: more one-ring holes, so fewer vertices left on B
    assert np.all(np.diff([h.n_vertices for h in dock.history]) < 0)
    assert dock.table.rowCount() == 5
    assert [dock.table.item(row, 2).text() for row in range(5)] == ["1", "2", "3", "4", "5"]
    assert all(dock.table.item(row, 0).text().endswith(" %") for row in range(5))
    # a step down to strength 4 starts nothing, and the dock says B is not the one chosen;
    # Make makes it again: B is that mesh, and the table keeps one row per strength
    qtbot.keyClick(dock.strength_box, Qt.Key_Down)
    assert dock.strength_box.value() == 4 and not window.jobs
    assert ("Chosen now: micro-holes, strength 4, seed 0: Make B from A to make it."
            in dock.summary_label.text())
    qtbot.mouseClick(dock.make_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: dock.lab.result.strength == 4 and window.session.slots[1].ready
                    and not window.jobs, timeout=60000)
    assert dock.strength_box.value() == 4
    source = load_mesh(tube_file)
    assert window.session.slots[1].mesh.hash == perturb(source, "microholes", 4).mesh.hash
    assert dock.table.rowCount() == 5


def test_a_kind_the_shape_does_not_allow_is_an_error_not_a_crash(qtbot, make_window, meshes):
    window = make_window(session=Session(Parameters(n_eigenpairs=K)))
    window.open_file(0, str(meshes["a"]))  # an ellipsoid: no parts that nearly touch
    wait_ready(qtbot, window, slots=(0,))
    dock = _dock(window)
    dock.kind_box.setCurrentIndex(dock.kind_box.findData("topology"))
    qtbot.mouseClick(dock.make_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: window.last_error is not None and not window.jobs, timeout=30000)
    assert "nearly touch" in window.last_error
    assert window.session.slots[1].mesh is None
    assert dock.lab.result is None


def test_cancel_stops_a_comparison_and_keeps_what_is_on_screen(qtbot, make_window, tube_file):
    window, dock = _open(qtbot, make_window, tube_file)
    _make(qtbot, window, dock, "noise", 1)
    shown = window.session.slots[1].mesh.hash
    dock.compare_all()
    window.cancel_jobs()  # the first job of the comparison (or the spectrum after it)
    qtbot.waitUntil(lambda: not window.jobs, timeout=30000)
    qtbot.wait(200)
    assert not dock._sweep
    assert len(dock.history) <= 2
    # B is either the old one or strength 1 of the comparison; both are the lab's result
    assert window.session.slots[1].mesh.hash in {shown, dock.lab.result.mesh.hash}


def test_open_b_written_by_the_command_line_with_its_ground_truth(qtbot, make_window, tube_file,
                                                                 tmp_path):
    from wksviewer.cli import main

    out = tmp_path / "sampled.ply"
    assert main(["perturb", str(tube_file), "--kind", "sampling", "--strength", "2",
                 "-o", str(out)]) == 0
    window, dock = _open(qtbot, make_window, tube_file)
    dock.open_perturbed(out)
    qtbot.waitUntil(lambda: len(dock.history) == 1 and not window.jobs, timeout=60000)
    expected = perturb(load_mesh(tube_file), "sampling", 2)
    session = window.session
    assert session.slots[1].mesh.n_vertices == expected.mesh.n_vertices
    assert np.array_equal(dock.lab.result.ground_truth, expected.ground_truth)
    assert "a perturbed copy" in dock.summary_label.text()
    assert dock.table.item(0, 1).text() == "from file"
    session.set_pick(1, 3)
    assert f"A, vertex {expected.ground_truth[3]}, rank" in dock.pick_label.text()

    # a map that does not fit B is refused with the file's name; B stays
    bad = tmp_path / "bad.ply"
    bad.write_bytes(out.read_bytes())
    (tmp_path / "bad.gt.txt").write_text("0\n1\n")
    shown = session.slots[1].mesh.hash
    dock.open_perturbed(bad)
    qtbot.waitUntil(lambda: window.last_error is not None and not window.jobs, timeout=30000)
    assert "bad.gt.txt" in window.last_error and "holds 2 indices" in window.last_error
    assert session.slots[1].mesh.hash == shown
    assert np.array_equal(session.correspondence.source_of_target, expected.ground_truth)  # B's map stays too

    # another B replaces the perturbed one: its ground truth goes with it
    session.set_mesh(1, load_mesh(tube_file))
    assert session.correspondence is None


def test_quick_steps_move_the_strength_and_make_nothing(qtbot, make_window, tube_file):
    """Two quick steps used to make strength 4 and 5 and throw 4 away (issue 16, 6): now
    they step the value, and Make B from A makes the one chosen."""
    window, dock = _open(qtbot, make_window, tube_file)
    dock.kind_box.setCurrentIndex(dock.kind_box.findData("noise"))
    dock.strength_box.setValue(3)
    for _ in range(3):
        qtbot.keyClick(dock.strength_box, Qt.Key_Up)  # 5 is the strongest
    assert dock.strength_box.value() == 5
    assert not window.jobs and window.session.slots[1].mesh is None
    qtbot.keyClick(dock.strength_box, Qt.Key_Down)
    assert dock.strength_box.value() == 4 and not window.jobs
    qtbot.mouseClick(dock.make_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: len(dock.history) == 1 and not window.jobs, timeout=60000)
    assert [h.strength for h in dock.history] == [4]


def test_a_full_size_b_after_a_decimated_one_with_a_pick_on_a(qtbot, make_window, tube_file):
    """B went from a decimated copy (fewer vertices) to a full-size one while A held a pick:
    the views looked the new ground truth up in the old B's distances (three IndexErrors
    behind the window's back, stranger G9). The autouse no_failing_subscriber fails on any."""
    window, dock = _open(qtbot, make_window, tube_file)
    session = window.session
    _make(qtbot, window, dock, "sampling", 5)
    small = session.slots[1].mesh.n_vertices
    assert small < session.slots[0].mesh.n_vertices
    vertex = next(v for v in range(small, session.slots[0].mesh.n_vertices)
                  if session.target_of_source()[v] < 0)  # beyond the small B, and removed
    session.set_pick(0, vertex)
    assert session.true_correspondent() is None
    _make(qtbot, window, dock, "noise", 1)
    assert session.slots[1].mesh.n_vertices == session.slots[0].mesh.n_vertices
    qtbot.waitUntil(lambda: session.distances[1] is not None, timeout=30000)
    assert session.true_correspondent() == vertex  # noise moves no vertex
    assert session.summary()["true_rank"] is not None


def test_a_new_b_does_not_show_the_previous_bs_hit_rate(qtbot, make_window, tube_file):
    # a comparison cancelled during the new B's spectrum kept the old B's rate on screen
    # (stranger G10): the rate line clears as the new copy arrives, and says why it stays empty
    window, dock = _open(qtbot, make_window, tube_file)
    _make(qtbot, window, dock, "noise", 1)
    old = dock.rate_label.text()
    assert "%" in old
    seen = []
    window.session.perturbation_changed.connect(lambda: seen.append(dock.rate_label.text()))
    dock.make(2)
    qtbot.waitUntil(lambda: bool(seen), timeout=30000)
    assert seen[0] == "<b>Hit rate</b>: measured once B's spectrum is there"
    qtbot.waitUntil(lambda: len(dock.history) == 2 and not window.jobs, timeout=60000)
    rate = next(h for h in dock.history if h.strength == 2)
    assert f"<b>{100 * rate.rate:.1f} %</b>" in dock.rate_label.text()  # then the new one
