"""The Data set dock: a batch output and a plain folder listed, filtered, and pairs opened from
them into A and B (the pick and parameters kept, the batch's grid used)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from wksviewer.cli import main  # noqa: E402
from wksviewer.core import compute_descriptors, compute_spectrum, load_mesh  # noqa: E402
from wksviewer.core.batch import read_grid  # noqa: E402
from wksviewer.core.meshio import write_mesh  # noqa: E402
from wksviewer.core.shapes import bumpy_ellipsoid  # noqa: E402

from ..conftest import wait_ready  # noqa: E402


@pytest.fixture(scope="module")
def batch_output(tmp_path_factory):
    """Four 642-vertex shapes (two in a sub-folder) and their batch output (k = 300, the app's
    N, into the run's private cache, which the window reads)."""
    folder = tmp_path_factory.mktemp("set")
    (folder / "poses").mkdir()
    paths = []
    for seed in range(4):
        path = folder / ("poses" if seed >= 2 else "") / f"shape{seed}.obj"
        write_mesh(path, bumpy_ellipsoid(3, seed=seed))
        paths.append(path)
    out = tmp_path_factory.mktemp("out")
    assert main(["batch", str(folder), "-o", str(out), "--workers", "1"]) == 0
    return folder, out, paths


def test_a_batch_output_is_listed_filtered_and_opened_as_a_pair(make_window, qtbot,
                                                                 batch_output):
    folder, out, paths = batch_output
    window = make_window()
    dock = window.dock("datasets")
    assert window.open_dataset(str(out))
    assert dock.isVisible()
    assert dock.visible_names() == ["poses/shape2.obj", "poses/shape3.obj", "shape0.obj",
                                    "shape1.obj"]
    rows = {dock.table.item(r, 0).text(): [dock.table.item(r, c).text() for c in (1, 2, 3)]
            for r in range(dock.table.rowCount())}
    assert rows["shape0.obj"] == ["642", "yes", "ok"]  # the batch cached every spectrum
    dock.filter_edit.setText("poses 3")
    assert dock.visible_names() == ["poses/shape3.obj"]
    dock.filter_edit.setText("")

    window.session.set_parameters(n_matches=7)
    dock.select("shape0.obj", "poses/shape3.obj")
    assert dock.pair_button.isEnabled() and not dock.a_button.isEnabled()
    dock.pair_button.click()
    wait_ready(qtbot, window)
    s = window.session
    assert [slot.path for slot in s.slots] == [str(paths[3]), str(paths[0])]  # list order
    assert s.parameters.n_matches == 7
    # the pair is on the batch's grid: the descriptors are the batch's files' (float32)
    assert s.dataset_grid_in_use
    grid = read_grid(out / "grid.npz")
    np.testing.assert_array_equal(s.descriptors.grid.energies, grid.energy.energies)
    with np.load(out / "shape0.obj.npz") as data:
        np.testing.assert_allclose(s.slots[1].values32, data["A"], rtol=2e-5, atol=1e-9)
    pair_grid = compute_descriptors([compute_spectrum(load_mesh(p), 300) for p in
                                     (paths[3], paths[0])], "wks").grid
    assert not np.array_equal(pair_grid.energies, grid.energy.energies)
    assert "data set's grid" in dock.grid_label.text()

    # a pick survives the next pair: it is put back on the same vertex of the new A
    s.set_pick(0, 123)
    dock.select("shape1.obj", "poses/shape2.obj")
    dock.pair_button.click()
    qtbot.waitUntil(lambda: s.slots[0].path == str(paths[2]) and s.slots[1].path
                    == str(paths[1]), timeout=60000)
    wait_ready(qtbot, window)
    qtbot.waitUntil(lambda: s.pick is not None, timeout=10000)
    assert (s.pick.slot, s.pick.vertex) == (0, 123)
    assert s.distances[1] is not None and s.parameters.n_matches == 7

    # another σ than the batch's: the pair's own grid, and the dock says so
    s.set_parameters(variance=5.0)
    assert not s.dataset_grid_in_use
    assert "their own grid" in dock.grid_label.text()
    assert not window.last_error


def test_a_plain_folder_is_read_in_the_background_and_one_mesh_opened(make_window, qtbot,
                                                                      batch_output, tmp_path):
    folder, _, paths = batch_output
    (folder / "notes").mkdir(exist_ok=True)
    broken = folder / "notes" / "broken.obj"
    broken.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    window = make_window()
    dock = window.dock("datasets")
    assert dock.open_folder(folder)
    qtbot.waitUntil(lambda: dock.table.item(0, 3).text() != "reading…", timeout=30000)
    rows = {dock.table.item(r, 0).text(): [dock.table.item(r, c).text() for c in (1, 2, 3)]
            for r in range(dock.table.rowCount())}
    assert rows["shape1.obj"] == ["642", "yes", "ok"]
    assert rows["notes/broken.obj"][2] == "failed"
    assert window.session.dataset_grid is None  # a plain folder has no shared grid
    dock.select("notes/broken.obj")
    assert not dock.a_button.isEnabled()
    dock.select("shape1.obj")
    dock.b_button.click()
    wait_ready(qtbot, window, slots=(1,))
    assert window.session.slots[1].path == str(paths[1])
    # a folder that is not one: one line, and the list stays
    assert not dock.open_folder(tmp_path / "missing")
    assert "missing: is not a folder" in window.last_error
    assert dock.table.rowCount() == 5
    broken.unlink()


def test_the_cached_column_follows_the_cache_dialog(make_window, qtbot, batch_output, tmp_path,
                                                    monkeypatch):
    from wksviewer.core.cache import LIMIT_ENV

    folder, _, paths = batch_output
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path / "spectra"))  # a cache of its own
    monkeypatch.setenv(LIMIT_ENV, "none")
    compute_spectrum(load_mesh(paths[0]), 300)  # the app's N: shape0 cached, the rest not
    window = make_window()
    dock = window.dock("datasets")
    assert dock.open_folder(folder)
    qtbot.waitUntil(lambda: dock.table.item(0, 3).text() != "reading…", timeout=30000)

    def cached():
        return {dock.table.item(r, 0).text(): dock.table.item(r, 2).text()
                for r in range(dock.table.rowCount())}

    assert cached()["shape0.obj"] == "yes" and cached()["shape1.obj"] == "no"
    window.cache_action.trigger()
    window.cache_dialog.clear()
    assert cached()["shape0.obj"] == "no"  # said at once, not at the next parameter change
    window.cache_dialog.close()
