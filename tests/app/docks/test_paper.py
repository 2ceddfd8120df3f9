"""The Paper dock (Help → Reproduce the paper's figures…): the figures made from the app in a
child process with progress and Cancel, and a figure's view opened live ("show me Fig. 5
live": its meshes in the slots, its point picked, its parameters set)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from qtpy.QtCore import Qt  # noqa: E402

from wksviewer.core.correspondence import Correspondence  # noqa: E402
from wksviewer.core.perturb import perturb  # noqa: E402

from ...paper.conftest import SMALL, write_small_data  # noqa: E402
from ..conftest import wait_ready  # noqa: E402


@pytest.fixture(scope="module")
def small_data(tmp_path_factory):
    return write_small_data(tmp_path_factory.mktemp("app-paper-data"))


@pytest.fixture(scope="module")
def made(small_data, tmp_path_factory):
    """Figs. 5 and 6 on the small data (the command's code, in this process)."""
    from wksviewer.paper.data import folder_dataset
    from wksviewer.paper.run import reproduce

    out = tmp_path_factory.mktemp("app-paper")
    made = reproduce(out, [folder_dataset(small_data)], figures=[5, 6], settings=SMALL)
    assert made.failures == []
    return {r.number: r for r in made.results}


def _paper_window(make_window, qtbot):
    window = make_window()
    qtbot.waitUntil(lambda: getattr(window, "docks_arranged", False), timeout=5000)
    dock = window.dock("paper")
    dock.settings = SMALL
    return window, dock


def test_help_menu_brings_the_dock_to_the_front(make_window, qtbot):
    from wksviewer.app.docks.paper import MENU_TEXT

    window, dock = _paper_window(make_window, qtbot)
    help_menu = window.menu("&Help")
    action = next(a for a in help_menu.actions() if a.text() == MENU_TEXT)
    window.dock("datasets").raise_()  # the tab in front of it
    qtbot.waitUntil(lambda: dock.visibleRegion().isEmpty(), timeout=5000)
    action.trigger()
    qtbot.waitUntil(lambda: dock.isVisible() and not dock.visibleRegion().isEmpty(),
                    timeout=5000)
    assert [dock.figure_list.item(r).text()[:8] for r in range(8)] == [
        f"Fig. {n}. " for n in range(1, 9)]


def test_show_fig5_live_puts_its_frames_point_and_parameters_in_the_app(make_window, qtbot,
                                                                        made):
    window, dock = _paper_window(make_window, qtbot)
    result = made[5]
    view = result.live
    dock.apply_live(result)
    wait_ready(qtbot, window)
    s = window.session
    assert [slot.mesh.n_vertices for slot in s.slots] == [_vertices(slot.pose.path)
                                                          for slot in view.slots]
    assert s.slots[1].mesh.name != s.slots[0].mesh.name
    assert (s.pick.slot, s.pick.vertex) == view.pick
    assert view.pick[1] == int(result.parameters["point"].split()[1])
    p = s.parameters
    assert (p.kind, p.log_scale, p.n_eigenpairs, p.n_energies) == ("wks", True, SMALL.k,
                                                                   SMALL.n_energies)
    # the app's distances from that point are the figure's: its true correspondent (the same
    # vertex, the poses share one vertex order) ranks where the figure says
    from wksviewer.core.distance import rank_of

    key = next(k for k in result.numbers if k.startswith("wks "))
    rank = rank_of(s.distances[1], view.pick[1])
    assert rank <= max(5, 2 * result.numbers[key]["rank"] + 5)
    assert view.note in dock.status_label.text()


def _vertices(path) -> int:
    from wksviewer.core.meshio import load_mesh

    return load_mesh(path).n_vertices


def test_show_fig6_live_makes_the_perturbed_copy_with_its_ground_truth(make_window, qtbot,
                                                                       made):
    from wksviewer.core.meshio import load_mesh

    window, dock = _paper_window(make_window, qtbot)
    result = made[6]
    view = result.live
    dock.apply_live(result)
    wait_ready(qtbot, window)
    s = window.session
    kind, strength = view.slots[1].perturbation
    expected = perturb(load_mesh(view.slots[1].pose.path), kind, strength, SMALL.seed)
    assert s.slots[1].mesh.hash == expected.mesh.hash
    np.testing.assert_array_equal(s.correspondence.source_of_target, expected.ground_truth)
    assert isinstance(s.correspondence, Correspondence)
    assert s.matches is not None and len(s.matches.indices) == 50


def test_reproduce_from_the_dock_writes_the_page_and_cancel_stops_it(make_window, qtbot,
                                                                     small_data, tmp_path):
    window, dock = _paper_window(make_window, qtbot)
    for row in range(dock.figure_list.count()):
        item = dock.figure_list.item(row)
        item.setCheckState(Qt.Checked if row == 1 else Qt.Unchecked)  # Fig. 2 only
    assert dock.checked_figures() == [2]
    dock.data_edit.setText(str(small_data))
    dock.out_edit.setText(str(tmp_path / "report"))
    job = dock.reproduce()
    assert job is not None and job in window.jobs
    qtbot.waitUntil(lambda: not job.running, timeout=180000)
    assert job.outcome == "succeeded", dock.status_label.text()
    assert (tmp_path / "report" / "index.html").is_file()
    assert sorted(p.name for p in (tmp_path / "report").glob("fig*.png")) == [
        "fig2-data.png", "fig2-demo.png"]
    assert dock.page_button.isEnabled()
    assert {(2, "demo"), (2, "data")} <= set(dock.results)

    # all eight again into another folder, cancelled at once: no page, no temporary file
    for row in range(dock.figure_list.count()):
        dock.figure_list.item(row).setCheckState(Qt.Checked)
    dock.out_edit.setText(str(tmp_path / "cancelled"))
    job = dock.reproduce()
    qtbot.waitUntil(lambda: job.fraction > 0 or not job.running, timeout=120000)
    job.cancel()
    qtbot.waitUntil(lambda: not job.running, timeout=60000)
    assert job.outcome == "cancelled"
    assert not (tmp_path / "cancelled" / "index.html").exists()
    assert not list((tmp_path / "cancelled").glob(".tmp-*"))
    assert "Cancelled" in dock.status_label.text()


def test_a_cancelled_show_live_says_so_and_changes_nothing(make_window, qtbot):
    """Show live makes its figure first (in a scratch folder): cancelled, it wrote no page to
    speak of, and A and B stay as they were (stranger G13)."""
    window, dock = _paper_window(make_window, qtbot)
    meshes = [slot.mesh for slot in window.session.slots]
    dock.show_live()
    job = dock.job
    assert job is not None and job.running
    window.cancel_jobs()  # the status bar's Cancel
    qtbot.waitUntil(lambda: not job.running, timeout=60000)
    assert job.outcome == "cancelled"
    assert dock.status_label.text() == "Show live cancelled; A and B are as they were."
    assert [slot.mesh for slot in window.session.slots] == meshes
    qtbot.wait(50)
    assert window.statusBar().currentMessage() != "Cancelling…"


def test_a_data_folder_that_is_not_one_is_said(make_window, qtbot, tmp_path):
    window, dock = _paper_window(make_window, qtbot)
    dock.data_edit.setText(str(tmp_path / "nowhere"))
    assert dock.reproduce() is None
    assert "nowhere: is not a folder" in window.last_error
