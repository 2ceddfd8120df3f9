"""File → Export ▸ on a real window: each format read back against the session's arrays, the
PLY's colors against the screen, refusals over an input, screenshots at a chosen resolution."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh
from qtpy.QtGui import QImage

from wksviewer.app.docks import VIEWER_DOCKS
from wksviewer.app.export_menu import screen_colors
from wksviewer.core.matching import Matching

from .conftest import display_point, settle, visible_vertex, wait_ready

pytestmark = pytest.mark.gui
#: Where the screenshot test leaves copies of its pictures, when the folder exists.
OUT = Path(os.environ.get("WKSVIEWER_TEST_PICTURES", "/nonexistent"))


@pytest.fixture
def picked(make_window, meshes, spectra, qtbot):
    """A window with A and B ready and a vertex of A picked."""
    window = make_window(docks=VIEWER_DOCKS)
    window.open_paths([meshes["a"], meshes["b"]])
    wait_ready(qtbot, window)
    settle(qtbot, window)
    window.session.set_pick(0, visible_vertex(window, 0))
    settle(qtbot, window)
    return window


def read_csv(path):
    """(notes, column names, rows) of an exported CSV."""
    lines = path.read_text(encoding="utf-8").splitlines()
    notes = dict(line[2:].split(": ", 1) for line in lines if line.startswith("# ") and ": " in line)
    body = [line for line in lines if not line.startswith("#")]
    names = body[0].split(",")
    rows = np.loadtxt(body[1:], delimiter=",", ndmin=2)
    return notes, names, rows


def export(qtbot, window, key, path):
    job = window.export_menu.export(key, str(path))
    assert job is not None, window.last_error
    qtbot.waitUntil(lambda: not job.running and path.exists(), timeout=20000)
    assert job.outcome == "succeeded"
    return path


def test_each_export_reads_back_the_sessions_arrays(picked, qtbot, tmp_path):
    window, session = picked, picked.session
    pick = session.pick
    # the distance field: both meshes, every vertex, the exact float64 values
    notes, names, rows = read_csv(export(qtbot, window, "distances", tmp_path / "d.csv"))
    assert names == ["mesh", "vertex", "distance"]
    assert notes["pick"] == f"A {pick.vertex}" and notes["descriptor"] == "WKS"
    for slot in (0, 1):
        mine = rows[rows[:, 0] == slot]
        np.testing.assert_array_equal(mine[:, 1], np.arange(session.slots[slot].mesh.n_vertices))
        np.testing.assert_array_equal(mine[:, 2], session.distances[slot])
    with np.load(export(qtbot, window, "distances", tmp_path / "d.npz")) as data:
        np.testing.assert_array_equal(data["distance_A"], session.distances[0])
        np.testing.assert_array_equal(data["distance_B"], session.distances[1])
        assert str(data["pick_vertex"]) == str(pick.vertex)
    # descriptors: the app's float32 values, read back bit for bit
    notes, names, rows = read_csv(export(qtbot, window, "descriptors", tmp_path / "w.csv"))
    m = session.descriptors.axis.shape[0]
    assert len(names) == 2 + m and names[2].startswith("e=")
    for slot in (0, 1):
        values = rows[rows[:, 0] == slot][:, 2:].astype(np.float32)
        np.testing.assert_array_equal(values, session.slots[slot].values32)
    with np.load(export(qtbot, window, "descriptors", tmp_path / "w.npz")) as data:
        np.testing.assert_array_equal(data["A"], session.slots[0].values32)
        np.testing.assert_array_equal(data["B"], session.slots[1].values32)
        np.testing.assert_array_equal(data["energies"], session.descriptors.axis)
        np.testing.assert_array_equal(data["evals_B"], session.slots[1].spectrum.evals)
        assert str(data["kind"]) == "wks"
    # best matches: rank 1 is the best, as the Pick dock counts
    notes, names, rows = read_csv(export(qtbot, window, "matches", tmp_path / "m.csv"))
    assert names[:3] == ["rank", "vertex", "distance"] and notes["matches_on"] == "B"
    np.testing.assert_array_equal(rows[:, 0], np.arange(1, session.matches.indices.size + 1))
    np.testing.assert_array_equal(rows[:, 1], session.matches.indices)
    np.testing.assert_array_equal(rows[:, 2], session.matches.distances)
    np.testing.assert_array_equal(rows[:, 3:], session.slots[1].mesh.vertices[session.matches.indices])
    true = session.true_correspondent()
    assert notes["true_vertex"] == str(true)
    assert notes["true_rank"] == str(session.rank_of(true) + 1)


def test_match_pairs_export_with_unjudged_pairs(picked, qtbot, tmp_path):
    from wksviewer.app.docks.match import MatchResult

    session = picked.session
    matching = Matching(np.array([3, 7, 11]), np.array([4, 7, 10]), np.array([0.5, 0.25, 1.0]),
                        np.array([0.0, 0.01, 0.02]))
    session.set_match(MatchResult(matching, np.array([0.02, np.nan, 0.3]), 0.75, 40, "wks"))
    notes, names, rows = read_csv(export(qtbot, picked, "pairs", tmp_path / "p.csv"))
    assert names == ["vertex_A", "vertex_B", "feature_distance", "disagreement", "geodesic_error"]
    np.testing.assert_array_equal(rows[:, 0], matching.source)
    np.testing.assert_array_equal(rows[:, 1], matching.target)
    np.testing.assert_array_equal(rows[:, 2], matching.feature_distance)
    np.testing.assert_array_equal(rows[:, 4], [0.02, np.nan, 0.3])
    assert notes["judged"] == "2 of 3" and notes["hit_rate_1pc"].startswith("0.75 over 40")
    with np.load(export(qtbot, picked, "pairs", tmp_path / "p.npz")) as data:
        np.testing.assert_array_equal(data["vertex_B"], matching.target)
        np.testing.assert_array_equal(data["geodesic_error"], [0.02, np.nan, 0.3])


def test_the_ply_is_colored_as_on_screen(picked, qtbot, tmp_path):
    """The PLY's colors are the lookup table's colors of the distances the surface shows, and
    those are the pixels on screen: with lighting off, the pixel at a vertex facing the
    camera has the vertex's color."""
    window, session = picked, picked.session
    path = tmp_path / "a.ply"
    assert window.export_menu.export_ply(0, str(path)), window.last_error
    mesh = trimesh.load(path, process=False)
    colors = np.asarray(mesh.visual.vertex_colors)[:, :3]
    np.testing.assert_array_equal(mesh.vertices, session.slots[0].mesh.vertices)
    np.testing.assert_array_equal(mesh.faces, session.slots[0].mesh.faces)
    np.testing.assert_array_equal(colors, screen_colors(window.scene, 0))
    assert len(np.unique(colors, axis=0)) > 20  # a colored field, not one plain color
    raw = mesh.metadata["_ply_raw"]["vertex"]["data"]
    np.testing.assert_array_equal(raw["distance"], session.distances[0])

    scene = window.scene
    actor = scene.surface_actors[0]
    actor.GetProperty().LightingOff()
    scene.render()
    image = np.asarray(scene.screenshot())
    height = image.shape[0]
    renderer = scene.renderers[0]
    vertices = session.slots[0].mesh.vertices
    camera = np.array(renderer.GetActiveCamera().GetPosition())
    normals = trimesh.Trimesh(vertices, session.slots[0].mesh.faces, process=False).vertex_normals
    towards = (camera - vertices) / np.linalg.norm(camera - vertices, axis=1)[:, None]
    facing = np.flatnonzero(np.einsum("ij,ij->i", normals, towards) > 0.9)
    differences = []
    for v in facing[:: max(1, facing.size // 60)]:
        x, y = display_point(renderer, vertices[v])
        pixel = image[height - 1 - int(round(y)), int(round(x))].astype(int)
        differences.append(np.abs(pixel - colors[v]).max())
    assert len(differences) > 20
    assert np.median(differences) <= 12, differences
    actor.GetProperty().LightingOn()

    # the colormap and the log scale are the scene's: switching them changes the file
    session.set_parameters(colormap="viridis", log_scale=False)
    settle(qtbot, window)
    assert window.export_menu.export_ply(0, str(path))
    recolored = np.asarray(trimesh.load(path, process=False).visual.vertex_colors)[:, :3]
    np.testing.assert_array_equal(recolored, screen_colors(window.scene, 0))
    assert (recolored != colors).any()
    import matplotlib

    low, high = window.scene.scalar_range
    expected = matplotlib.colormaps["viridis"](
        np.clip((session.distances[0] - low) / (high - low), 0, 1))[:, :3] * 255
    assert np.abs(recolored - expected).max() <= 4  # one step of the 256-entry table


def test_an_export_over_an_input_is_refused(picked, qtbot, tmp_path, meshes):
    window = picked
    before = {key: meshes[key].read_bytes() for key in ("a", "b")}
    assert window.export_menu.export("distances", str(meshes["a"])) is None
    assert "ellipsoid.obj" in window.last_error and "refusing to overwrite" in window.last_error
    window.error_dialog.close()
    assert not window.export_menu.export_ply(1, str(meshes["b"]))
    assert "bent.ply" in window.last_error and "is the input" in window.last_error
    window.error_dialog.close()
    link = tmp_path / "same.ply"
    os.link(meshes["b"], link)  # another name for the same file
    assert not window.export_menu.export_ply(1, str(link))
    assert "is the input" in window.last_error
    window.error_dialog.close()
    assert not window.export_menu.save_screenshot(str(meshes["b"]), "A")
    assert "bent.ply" in window.last_error and "is the input" in window.last_error
    window.error_dialog.close()
    assert not window.export_menu.export_ply(0, str(tmp_path / "a.obj"))
    assert "written as .ply" in window.last_error
    window.error_dialog.close()
    # a suffix no export has: refused before any job starts, the path said once (F14)
    assert window.export_menu.export("distances", str(tmp_path / "d.txt")) is None
    assert "cannot write .txt" in window.last_error
    assert window.last_error.count("d.txt") == 1
    window.error_dialog.close()
    assert {key: meshes[key].read_bytes() for key in ("a", "b")} == before
    assert not (tmp_path / "d.txt").exists()


def test_nothing_to_export_says_why(make_window, meshes, qtbot):
    window = make_window(docks=VIEWER_DOCKS)
    menu = window.export_menu
    menu.sync()
    assert not menu.actions["distances"].isEnabled()
    assert "pick a vertex first" in menu.actions["distances"].statusTip()
    assert "no mesh in A" in menu.reason("ply-A")
    assert "run Match" in menu.reason("pairs")
    menu.export_dialog("matches")  # by a shortcut or a script: a message, no dialog
    assert "Nothing to export: no best matches" in window.statusBar().currentMessage()


def test_screenshots_at_a_chosen_resolution(picked, qtbot, tmp_path):
    window = picked
    menu = window.export_menu
    sizes = menu.screenshot_sizes("A")
    assert abs(sizes[1][0] - 2 * sizes[0][0]) <= 1 and sizes[1][1] == 2 * sizes[0][1]
    path = tmp_path / "a2.png"
    assert window.save_screenshot(str(path), "A", 2), window.last_error
    image = QImage(str(path))
    assert (image.width(), image.height()) == sizes[1]
    pixels = [image.pixelColor(x, y) for x in range(5, image.width(), 23)
              for y in range(5, image.height(), 23)]
    assert sum(1 for c in pixels if c.red() > 150 and c.blue() < 90 and c.green() < 120) > 20
    assert sum(1 for c in pixels if c.blue() > 150 and c.red() < 90) > 3
    path = tmp_path / "w2.png"
    assert window.save_screenshot(str(path), "window", 2)
    image = QImage(str(path))
    assert (image.width(), image.height()) == (2 * window.width(), 2 * window.height())
    # the lines from the pick to its matches cross the gap between the meshes, where the
    # background is grey (#303439), at twice their width
    (start, end), = window.scene.best_line.end_points()
    origin = window.viewports.mapTo(window, window.viewports.rect().topLeft())
    height = window.scene.plotter.ren_win.GetSize()[1]
    for t in (0.4, 0.5, 0.6):
        x, y = start + t * (end - start)
        color = image.pixelColor(round(2 * (origin.x() + x)), round(2 * (origin.y() + height - y)))
        r, g, b = color.red(), color.green(), color.blue()
        background = abs(r - g) < 12 and abs(g - b) < 16 and max(r, g, b) < 90
        assert not background, (t, (r, g, b))
    assert not any(p.name.startswith(".tmp-") for p in tmp_path.iterdir())
    if OUT.is_dir():  # copies to look at
        for name in ("a2.png", "w2.png"):
            (OUT / name).write_bytes((tmp_path / name).read_bytes())


def test_a_viewports_picture_has_the_whole_color_bar_and_the_screen_keeps_its_own(
        picked, monkeypatch):
    """On screen the color bar lies across both viewports; a viewport's picture had half of
    it (stranger F8): for the picture it is drawn inside that viewport, then put back."""
    from wksviewer.app import export_menu

    scene = picked.scene
    bar, title = scene.scalar_bar, scene.scalar_title
    on_screen = (bar.GetPosition(), bar.GetWidth(), title.GetPosition())
    real = export_menu._render_window_image
    seen = []

    def rendering(scene, scale):
        seen.append((bar.GetPosition()[0], bar.GetWidth(), title.GetPosition()[0]))
        return real(scene, scale)

    monkeypatch.setattr(export_menu, "_render_window_image", rendering)
    for slot in (0, 1):
        x0, _, x1, _ = scene.renderers[slot].GetViewport()
        image = export_menu.viewport_image(scene, slot)
        left, width, caption = seen[-1]
        assert x0 <= left and left + width < caption < x1  # bar, then its caption, inside
        assert image.width() > 0
        assert (bar.GetPosition(), bar.GetWidth(), title.GetPosition()) == on_screen


def test_the_cache_dialog_shows_clears_and_caps(make_window, qtbot, tmp_path, monkeypatch):
    from wksviewer.app.cache_dialog import SETTING, CacheDialog, apply_cache_setting
    from wksviewer.core import compute_spectrum
    from wksviewer.core.cache import LIMIT_ENV, cache_files, format_size
    from wksviewer.core.shapes import bumpy_ellipsoid

    folder = tmp_path / "spectra"
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(folder))
    monkeypatch.setenv(LIMIT_ENV, "none")
    for seed in range(3):
        compute_spectrum(bumpy_ellipsoid(2, seed=seed), 8)
    (folder / "mine.txt").write_text("a user's file")
    rows = cache_files()
    for i, (path, _, _) in enumerate(rows):
        os.utime(path, (1_000_000 + i, 1_000_000 + i))
    window = make_window(docks=VIEWER_DOCKS)
    window.cache_action.trigger()
    dialog = window.cache_dialog
    assert isinstance(dialog, CacheDialog) and dialog.isVisible()
    assert dialog.place.text() == str(folder)
    assert dialog.size.text().startswith("3 spectra") and "1 other file" in dialog.size.text()
    assert dialog.unlimited.isChecked()
    dialog.limit_edit.setText("lots")
    dialog.unlimited.setChecked(False)
    assert not dialog.apply_limit() and "'lots' is not a size" in dialog.note.text()
    dialog.limit_edit.setText(str(2 * rows[0][1] + rows[0][1] // 2))
    asked = []
    dialog.confirm = lambda question: asked.append(question) or False  # No: nothing changes
    assert not dialog.apply_limit()
    assert len(cache_files()) == 3 and window.settings.value(SETTING) is None
    assert asked == [f"A cap of {format_size(2 * rows[0][1] + rows[0][1] // 2)} removes 1 of "
                     f"the 3 cached spectra ({format_size(rows[0][1])}) now, the least "
                     "recently used first; they are computed again when next needed."]
    assert dialog.note.text() == "The cap was not changed; nothing was removed."
    dialog.confirm = lambda question: True  # Yes
    assert dialog.apply_limit()
    assert [p for p, _, _ in cache_files()] == [rows[1][0], rows[2][0]]  # the oldest went
    assert "removed 1 least recently used" in dialog.note.text()
    assert dialog.size.text().startswith("2 spectra")
    # kept between runs: a new window (the same settings) puts it into the environment
    saved = window.settings.value(SETTING)
    monkeypatch.setenv(LIMIT_ENV, "none")
    assert apply_cache_setting(window.settings) == int(saved) and os.environ[LIMIT_ENV] == saved
    dialog.clear()
    assert cache_files() == [] and dialog.size.text().startswith("0 spectra")
    assert (folder / "mine.txt").read_text() == "a user's file"
    assert not dialog.clear_button.isEnabled()
    dialog.close()


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_an_export_cancelled_at_its_last_rows_leaves_the_old_file(tmp_path, suffix):
    """Cancel pressed while the last rows are written: the old file stays (the write checked
    cancel only before each chunk, then replaced the file: stranger F10), and a long table is
    written in several chunks, each a chance to stop."""
    from wksviewer.app.exports import Table, write_table
    from wksviewer.core.progress import Cancelled

    path = tmp_path / f"old{suffix}"
    path.write_bytes(b"old")
    table = Table("descriptors", {"vertex": np.arange(8000), "wks": np.ones((8000, 100))})
    reports = []

    def cancel():
        if suffix == ".csv":  # pressed once the last rows are out (no check came after them)
            return bool(reports) and reports[-1] >= 1.0
        # pressed while the archive is written (one call, checked when it is done)
        return any(p.name != path.name for p in tmp_path.iterdir())

    with pytest.raises(Cancelled):
        write_table(path, table, progress=lambda f, m: reports.append(f), cancel=cancel)
    assert path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]
    if suffix == ".csv":
        assert len(reports) >= 4  # 800k values: several chunks
