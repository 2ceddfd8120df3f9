"""The viewer driven as a user drives it, on a real window under Xvfb."""

from __future__ import annotations

import numpy as np
import pytest
from qtpy.QtCore import QMimeData, QPointF, Qt, QUrl
from qtpy.QtGui import QDropEvent, QImage

from wksviewer.app import workers
from wksviewer.app.workers import JobKind
from wksviewer.app.docks import VIEWER_DOCKS
from wksviewer.core import compute_descriptors

from .conftest import (click_vertex, display_point, dock, settle, steer, visible_vertex,
                       wait_descriptors, wait_ready)

pytestmark = pytest.mark.gui


@pytest.fixture
def make_window(make_window):
    """The viewer alone: the panels of other modules test themselves (and cost seconds)."""
    def make(**kwargs):
        kwargs.setdefault("docks", VIEWER_DOCKS)
        return make_window(**kwargs)

    return make


@pytest.fixture
def two(make_window, meshes, spectra, qtbot):
    """A window with A and B open (through the command line's code path) and ready."""
    window = make_window()
    window.open_paths([meshes["a"], meshes["b"]])
    wait_ready(qtbot, window)
    settle(qtbot, window)
    return window


def _surface_scalars(window, slot):
    """The distance array the mapper of the surface actor actually reads."""
    mapper = window.scene.surface_actors[slot].GetMapper()
    assert mapper.GetScalarVisibility()
    array = mapper.GetInput().GetPointData().GetArray("distance")
    return np.array([array.GetValue(i) for i in range(array.GetNumberOfTuples())])


def _n_props(window):
    return [r.GetViewProps().GetNumberOfItems() for r in (*window.scene.renderers,
                                                          window.scene.overlay)]


def test_click_picks_the_vertex_and_colors_both_meshes(two, qtbot, spectra):
    window = two
    assert "ellipsoid.obj" in window.titles[0].text() and "642 vertices" in window.titles[0].text()
    assert "bent.ply" in window.titles[1].text()
    props = _n_props(window)
    vertex = visible_vertex(window, 0)
    click_vertex(qtbot, window, 0, vertex)
    qtbot.waitUntil(lambda: window.session.pick is not None, timeout=5000)
    assert (window.session.pick.slot, window.session.pick.vertex) == (0, vertex)

    # the scalars on both actors are the core's eq. (11) distances from that vertex
    core = compute_descriptors([spectra["a"], spectra["b"]]).distances(0, vertex)
    for slot in (0, 1):
        np.testing.assert_allclose(_surface_scalars(window, slot), core[slot], rtol=1e-4,
                                   atol=1e-7)
    # k lines, ending where the k best matches of B are on screen
    settle(qtbot, window)
    k = window.session.parameters.n_matches
    assert window.scene.pick_lines.n_lines == k
    best = np.argsort(core[1], kind="stable")[:k]
    np.testing.assert_allclose(np.sort(core[1][window.scene.line_targets]), core[1][best],
                               rtol=1e-4)
    target = window.session.slots[1].mesh.vertices
    expected = np.array([display_point(window.scene.renderers[1], target[i])
                         for i in window.scene.line_targets])
    np.testing.assert_allclose(window.scene.line_end_points(), expected, atol=1.0)
    assert "vertex " + str(vertex) in dock(window, "pick").info_label.text()
    assert "True correspondent" in dock(window, "pick").info_label.text()  # same vertex count: identity

    # a second pick adds no actor, and a drag picks nothing
    other = visible_vertex(window, 1)
    click_vertex(qtbot, window, 1, other)
    qtbot.waitUntil(lambda: window.session.pick.slot == 1, timeout=5000)
    assert window.session.pick.vertex == other
    assert _n_props(window) == props
    interactor = window.viewports.iren.interactor
    before = window.session.pick
    interactor.SetEventInformation(300, 300, 0, 0, "\0", 0)
    interactor.InvokeEvent("LeftButtonPressEvent")
    interactor.SetEventInformation(340, 320, 0, 0, "\0", 0)
    interactor.InvokeEvent("MouseMoveEvent")
    interactor.InvokeEvent("LeftButtonReleaseEvent")
    qtbot.wait(20)
    assert window.session.pick is before
    # markers and lines are not pickable
    for poly, actor in (*window.scene.pick_markers, *window.scene.match_markers):
        assert not actor.GetPickable()
    assert not window.scene.pick_lines.actor.GetPickable()
    assert not window.scene.best_line.actor.GetPickable()


def test_sliders_recompute_only_what_they_change(two, qtbot):
    window = two
    window.session.set_pick(0, 5)
    counts = dict(window.session.counts)

    steer(window).sigma_slider.setValue(3)  # σ: new descriptors, same spectra
    qtbot.waitUntil(lambda: window.session.counts["descriptors"] == counts["descriptors"] + 1,
                    timeout=5000)
    assert window.session.parameters.variance == 3.0
    assert window.session.counts["spectra"] == counts["spectra"]
    counts = dict(window.session.counts)

    axis = window.session.descriptors.axis
    steer(window).band_slider.setValue((float(axis[20]), float(axis[60])))  # band: distances only
    qtbot.waitUntil(lambda: window.session.parameters.band is not None, timeout=5000)
    qtbot.wait(100)
    assert window.session.counts["descriptors"] == counts["descriptors"]
    assert window.session.counts["distances"] > counts["distances"]
    start, stop = window.session.band_columns
    assert (start, stop) == (20, 61)
    np.testing.assert_allclose(
        _surface_scalars(window, 1),
        window.session.descriptors.distances(0, 5, (start, stop))[1], rtol=1e-5, atol=1e-7)

    # dragging: many values in a burst, throttled, and the last one wins
    for value in (10, 20, 30, 40, 12):
        steer(window).k_slider.setValue(value)
    qtbot.waitUntil(lambda: window.session.parameters.n_matches == 12, timeout=5000)
    settle(qtbot, window)
    assert window.scene.pick_lines.n_lines == 12
    assert window.session.counts["descriptors"] == counts["descriptors"]

    steer(window).colormap_box.setCurrentText("viridis")
    steer(window).scale_box.setCurrentIndex(1)
    assert window.scene.colormap == "viridis" and not window.scene.log_scale
    assert window.session.counts["descriptors"] == counts["descriptors"]


def test_descriptor_kinds_switch(two, qtbot):
    window = two
    window.session.set_pick(0, 8)
    steer(window).kind_box.setCurrentIndex(1)  # HKS
    assert window.session.parameters.kind == "hks"
    wait_descriptors(qtbot, window)  # computed in a thread
    assert window.session.descriptors.metric == "l2"
    assert "Time band" in steer(window).band_label.text()
    assert not steer(window).sigma_slider.isEnabled()
    assert window.session.distances[1] is not None


def test_cancel_a_running_spectrum(make_window, meshes, qtbot, monkeypatch):
    monkeypatch.setattr(workers, "SUBPROCESS_MIN_VERTICES", 100)  # force the child process
    window = make_window()
    window.open_file(0, str(meshes["c"]))
    qtbot.waitUntil(lambda: any(j.kind is JobKind.SPECTRUM for j in window.jobs),
                    timeout=20000)
    job = next(j for j in window.jobs if j.kind is JobKind.SPECTRUM)
    qtbot.waitUntil(lambda: job.process is not None, timeout=30000)
    assert job.in_subprocess
    assert window.job_bar.cancel_button.isVisible() and window.job_bar.progress_bar.isVisible()
    qtbot.mouseClick(window.job_bar.cancel_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: not job.running, timeout=20000)
    assert job.outcome == "cancelled"
    assert not job.process.is_alive()
    assert window.session.slots[0].mesh is not None and window.session.slots[0].spectrum is None
    assert not window.job_bar.cancel_button.isVisible()
    assert "no spectrum" in window.titles[0].text()
    # the status bar said "Cancelling…" until the job had ended, not for its 3 s whatever
    assert window.statusBar().currentMessage() != "Cancelling…"


def test_a_corrupt_file_is_reported_and_changes_nothing(two, qtbot, meshes):
    window = two
    window.session.set_pick(0, 12)
    mesh_b = window.session.slots[1].mesh
    distances = window.session.distances[1].copy()
    window.open_file(1, str(meshes["corrupt"]))
    qtbot.waitUntil(lambda: window.last_error is not None, timeout=10000)
    assert "broken.ply" in window.last_error
    assert "Traceback" not in window.last_error
    assert window.error_dialog.isVisible() and "broken.ply" in window.error_dialog.text()
    assert "broken.ply" in window.statusBar().currentMessage()
    assert window.session.slots[1].mesh is mesh_b
    assert window.session.pick.slot == 0 and window.session.pick.vertex == 12
    np.testing.assert_array_equal(window.session.distances[1], distances)
    window.error_dialog.close()


def test_one_mesh_alone(make_window, meshes, qtbot):
    window = make_window()
    window.open_paths([meshes["alone"]])
    wait_ready(qtbot, window, slots=(0,))
    settle(qtbot, window)
    vertex = visible_vertex(window, 0)
    click_vertex(qtbot, window, 0, vertex)
    qtbot.waitUntil(lambda: window.session.pick is not None, timeout=5000)
    assert window.session.pick.vertex == vertex
    assert _surface_scalars(window, 0)[vertex] == 0
    assert window.scene.surface_actors[1] is None
    assert window.scene.line_end_points().shape == (0, 2)


def test_swap_reload_recent_and_cameras(two, qtbot, meshes):
    window = two
    window.session.set_pick(0, 3)
    window.swap_action.trigger()
    assert "bent.ply" in window.titles[0].text() and "ellipsoid.obj" in window.titles[1].text()
    assert window.session.pick.slot == 1 and window.session.matches.target == 0
    recent = window.recent.paths()
    assert str(meshes["a"].resolve()) in recent and str(meshes["b"].resolve()) in recent

    window.activateWindow()  # shortcuts go to the active window
    qtbot.waitUntil(window.isActiveWindow, timeout=5000)
    window.viewports.setFocus()
    qtbot.keyClick(window.viewports, Qt.Key_L)  # the shortcut, typed on the 3D view
    assert not window.scene.linked
    cameras = [r.GetActiveCamera() for r in window.scene.renderers]
    assert cameras[0] is not cameras[1]
    window.link_action.trigger()
    cameras = [r.GetActiveCamera() for r in window.scene.renderers]
    assert cameras[0] is cameras[1]
    qtbot.keyClick(window.viewports, Qt.Key_Escape)
    assert window.session.pick is None

    spectra_before = window.session.counts["spectra"]
    window.reload_action.trigger()  # the cache makes this quick
    qtbot.waitUntil(lambda: window.session.counts["spectra"] >= spectra_before + 2 and
                    not window.jobs, timeout=30000)
    assert all(slot.ready for slot in window.session.slots)


def _recent_entries(window) -> dict:
    """File → Open Recent as a user sees it: entry text → its submenu."""
    window.recent_menu.aboutToShow.emit()
    return {action.text(): action.menu() for action in window.recent_menu.actions()
            if action.menu() is not None}


def test_open_recent_opens_as_a_or_b_and_shows_a_missing_file_as_gone(two, qtbot, meshes,
                                                                       tmp_path):
    window = two
    entries = _recent_entries(window)
    bent = next(name for name in entries if name.startswith("bent.ply"))
    assert any(name.startswith("ellipsoid.obj") for name in entries)
    open_as = {a.text(): a for a in entries[bent].actions()}
    open_as["Open as A"].trigger()  # bent.ply into A as well
    qtbot.waitUntil(lambda: "bent.ply" in window.titles[0].text(), timeout=10000)
    wait_ready(qtbot, window)
    assert list(_recent_entries(window))[0].startswith("bent.ply")  # the newest first

    # a file opened once and deleted since: listed as not found, not offered
    copy = tmp_path / "gone.off"
    copy.write_bytes(meshes["alone"].read_bytes())
    window.open_file(1, str(copy))
    qtbot.waitUntil(lambda: "gone.off" in window.titles[1].text(), timeout=10000)
    wait_ready(qtbot, window)
    copy.unlink()
    entries = _recent_entries(window)
    gone = next(name for name in entries if name.startswith("gone.off"))
    assert gone.endswith("(not found)") and not entries[gone].isEnabled()
    assert all(menu.isEnabled() for name, menu in entries.items() if name != gone)

    clear = next(a for a in window.recent_menu.actions() if a.text() == "Clear list")
    clear.trigger()
    window.recent_menu.aboutToShow.emit()
    texts = [a.text() for a in window.recent_menu.actions()]
    assert texts == ["(no recent files)"] and window.recent.paths() == []


def test_drop_a_file_on_the_right_half(make_window, meshes, qtbot):
    window = make_window()
    data = QMimeData()
    data.setUrls([QUrl.fromLocalFile(str(meshes["alone"]))])
    right = QPointF(window.viewports.width() * 0.75, window.viewports.height() / 2)
    event = QDropEvent(right, Qt.CopyAction, data, Qt.LeftButton, Qt.NoModifier)
    window.viewports.dropEvent(event)
    qtbot.waitUntil(lambda: window.session.slots[1].mesh is not None, timeout=10000)
    assert window.session.slots[0].mesh is None
    assert "coarse.off" in window.titles[1].text()


def test_correspondence_file_marks_the_true_match(two, qtbot, tmp_path):
    window = two
    n = window.session.slots[0].mesh.n_vertices
    source_of_target = np.roll(np.arange(n), 1)  # line j: the vertex of A that B's j is
    source_of_target[7] = -1  # B's 7 has none (A's 6 then has none either)
    path = tmp_path / "b.gt.txt"
    path.write_text("\n".join(map(str, source_of_target)))
    assert window.load_correspondence_file(str(path))
    window.session.set_pick(0, 40)
    settle(qtbot, window)
    assert window.session.true_correspondent() == 41
    poly, actor = window.scene.true_markers[1]
    assert actor.GetVisibility()
    np.testing.assert_allclose(poly.points[0], window.session.slots[1].mesh.vertices[41])
    assert "(file)" in dock(window, "pick").info_label.text()
    window.session.set_pick(1, 7)
    settle(qtbot, window)
    assert window.session.true_correspondent() is None
    assert not any(actor.GetVisibility() for _, actor in window.scene.true_markers)
    bad = tmp_path / "bad.txt"
    bad.write_text("1\n2\n")
    assert not window.load_correspondence_file(str(bad))
    assert "bad.txt" in window.last_error and f"the mesh has {n} vertices" in window.last_error
    window.error_dialog.close()


def test_screenshot_shows_the_colored_meshes(two, qtbot, tmp_path):
    window = two
    vertex = visible_vertex(window, 0)
    window.session.set_pick(0, vertex)
    settle(qtbot, window)
    path = tmp_path / "shot.png"
    assert window.save_screenshot(str(path))
    image = QImage(str(path))
    assert (image.width(), image.height()) == (window.width(), window.height())
    # the 3D area holds the colormap's blue (near) and red (far), not an empty widget
    origin = window.viewports.mapTo(window, window.viewports.rect().topLeft())
    w, h = window.viewports.width(), window.viewports.height()
    pixels = [image.pixelColor(origin.x() + x, origin.y() + y)
              for x in range(5, w, 7) for y in range(5, h, 7)]
    reds = sum(1 for c in pixels if c.red() > 150 and c.blue() < 90 and c.green() < 120)
    blues = sum(1 for c in pixels if c.blue() > 150 and c.red() < 90)
    assert reds > 20 and blues > 3


def test_help_lists_the_shortcuts(make_window):
    window = make_window()
    table = dict(window.shortcut_table())
    assert table["Ctrl+O"] == "Open A…" and table["Ctrl+Shift+O"] == "Open B…"
    for keys in ("R", "L", "X", "F5", "Ctrl+P", "F1"):
        assert keys in table
    names = [d.windowTitle() for d in window.docks]
    assert names[:2] == ["Steer", "Pick"]
    view = [a.text() for a in window.view_menu.actions()]
    assert all(name in view for name in names)


def test_a_real_mouse_click_picks(make_window, meshes, qtbot):
    """A Qt mouse click on the widget (not a VTK event): press and release at one spot."""
    from qtpy.QtCore import QPoint

    window = make_window()
    window.open_paths([meshes["alone"]])
    wait_ready(qtbot, window, slots=(0,))
    settle(qtbot, window)
    vertex = visible_vertex(window, 0)
    x, y = display_point(window.scene.renderers[0], window.session.slots[0].mesh.vertices[vertex])
    ratio = window.viewports.devicePixelRatioF()
    position = QPoint(int(round(x / ratio)), int(round(window.viewports.height() - y / ratio)))
    qtbot.mouseClick(window.viewports, Qt.LeftButton, pos=position)
    qtbot.waitUntil(lambda: window.session.pick is not None, timeout=5000)
    assert window.session.pick.vertex == vertex


def test_extension_docks_are_added_and_listed(make_window):
    from qtpy.QtWidgets import QDockWidget, QLabel

    seen = []

    def good(window):
        dock = QDockWidget("Extra", window)
        dock.setObjectName("extra")
        dock.setWidget(QLabel("hello"))
        window.session.pick_changed.connect(seen.append)
        return dock

    def broken(window):
        raise RuntimeError("no luck")

    window = make_window(docks=[*VIEWER_DOCKS, good, broken])
    assert [d.objectName() for d in window.docks] == ["steer", "pick", "extra"]
    action = next(a for a in window.view_menu.actions() if a.text() == "Extra")
    action.trigger()  # hide it
    assert not window.docks[2].isVisible()
    assert "broken: no luck" in window.statusBar().currentMessage()


def test_run_app_opens_the_command_line_files(qtbot, meshes, monkeypatch, tmp_path):
    """``wksviewer A B`` → run_app([A, B]): the files open in A and B."""
    from qtpy.QtCore import QEventLoop, QSettings, QTimer

    from wksviewer.app import main, window as window_module

    made = []
    original = window_module.MainWindow

    class Recorded(original):
        def __init__(self, **kwargs):
            kwargs.setdefault("settings", QSettings(str(tmp_path / "s.ini"), QSettings.IniFormat))
            kwargs.setdefault("docks", VIEWER_DOCKS)
            super().__init__(**kwargs)
            made.append(self)

    loop = QEventLoop()

    class App:
        """run_app's application, whose exec() is a local loop: QApplication.quit() would
        leave every later nested loop (pytest-qt's waits) returning at once."""

        def exec(self):
            return loop.exec()

    monkeypatch.setattr(window_module, "MainWindow", Recorded)
    monkeypatch.setattr(main, "make_app", App)
    state = {}

    def check():
        if made and all(slot.ready for slot in made[0].session.slots) and not made[0].jobs:
            state["titles"] = [label.text() for label in made[0].titles]
            made[0].close()
            loop.quit()
        else:
            QTimer.singleShot(100, check)

    QTimer.singleShot(100, check)
    guard = QTimer(singleShot=True, interval=60000)  # never hang the suite
    guard.timeout.connect(loop.quit)
    guard.start()
    try:
        assert main.run_app([str(meshes["a"]), str(meshes["b"])]) == 0
    finally:
        guard.stop()
    assert "ellipsoid.obj" in state["titles"][0] and "bent.ply" in state["titles"][1]


def test_run_app_without_a_display_says_so(monkeypatch, capsys):
    from wksviewer.app import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main.run_app([]) == 2
    assert "no display" in capsys.readouterr().err


def test_eigenpairs_fewer_truncate_more_recompute(two, qtbot):
    window = two
    spectra = window.session.counts["spectra"]
    steer(window).eigenpairs_box.setValue(60)
    assert not window.jobs  # fewer eigenpairs: the spectrum there is truncated
    assert all(slot.spectrum.k == 60 for slot in window.session.slots)
    assert window.session.counts["spectra"] == spectra
    steer(window).eigenpairs_box.setValue(320)  # more than were computed: new spectra, in the background
    assert window.jobs and window.job_bar.cancel_button.isVisible()
    qtbot.waitUntil(lambda: not window.jobs, timeout=60000)
    assert all(slot.spectrum.k == 320 for slot in window.session.slots)
    assert window.session.counts["spectra"] == spectra + 2


def test_two_spectra_run_side_by_side_with_one_thread_each(two, qtbot, monkeypatch):
    """Two meshes' spectra start together, each solver process with workers.PAIR_THREADS
    BLAS threads (bench_spectrum --pair: the least total time on two cores); a mesh alone
    keeps them all."""
    monkeypatch.setattr(workers, "SUBPROCESS_MIN_VERTICES", 100)  # the solver processes
    # (N values no other test asks for: the run's cache must not answer)
    window = two
    steer(window).eigenpairs_box.setValue(333)
    jobs = [j for j in window.jobs if j.kind is JobKind.SPECTRUM]
    assert len(jobs) == 2 and {j.threads for j in jobs} == {workers.PAIR_THREADS}
    qtbot.waitUntil(lambda: not window.jobs, timeout=60000)
    assert all(job.in_subprocess and job.outcome == "succeeded" for job in jobs)
    assert all(slot.spectrum.k == 333 for slot in window.session.slots)
    window.put_mesh(1, None)
    steer(window).eigenpairs_box.setValue(337)
    (alone,) = [j for j in window.jobs if j.kind is JobKind.SPECTRUM]
    assert alone.threads is None
    qtbot.waitUntil(lambda: not window.jobs, timeout=60000)
    assert window.session.slots[0].spectrum.k == 337


def test_a_jobs_warning_reaches_the_status_bar_and_finished_jobs_are_released(make_window,
                                                                              qtbot, meshes):
    import gc
    import warnings
    import weakref

    import shiboken6

    from wksviewer.app.workers import ThreadJob
    from wksviewer.core import load_mesh

    window = make_window()
    mesh = load_mesh(meshes["alone"])
    alive = weakref.ref(mesh)

    def work(progress, cancel, mesh=mesh):
        warnings.warn(f"{mesh.name}: could not certify the spectrum, used eigsh", UserWarning)
        return mesh.n_vertices

    job = ThreadJob("check", work, parent=window)
    del work, mesh
    window.run_job(job)
    qtbot.waitUntil(lambda: not window.jobs, timeout=5000)
    assert "check: UserWarning: coarse.off: could not certify" in \
        window.statusBar().currentMessage()
    # released: Qt deletes it, and nothing holds the mesh its work closed over
    qtbot.waitUntil(lambda: not shiboken6.isValid(job), timeout=5000)
    gc.collect()
    assert alive() is None


def test_put_mesh_cancels_the_read_it_replaces(make_window, meshes, qtbot):
    window = make_window()
    first = window.open_file(1, str(meshes["c"]))
    second = window.open_file(1, str(meshes["alone"]))
    assert first.kind is JobKind.LOAD and first.slot == 1 and first.is_cancelled()
    assert not second.is_cancelled()
    qtbot.waitUntil(lambda: window.session.slots[1].mesh is not None and not window.jobs,
                    timeout=30000)
    assert window.session.slots[1].mesh.name == "coarse.off"
    assert window.session.slots[1].path == str(meshes["alone"])
