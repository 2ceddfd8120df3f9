"""Fixtures for the app tests: real windows on a virtual X display (pytest-xvfb starts Xvfb;
``QT_QPA_PLATFORM=offscreen`` does not work for VTK's OpenGL widget), small meshes in tmp
files, and a fixture that closes every window and plotter after each test and checks that
none is left behind."""

from __future__ import annotations

import gc
import logging
import time
from pathlib import Path

import numpy as np
import pytest
import pyvista as pv
import trimesh

from wksviewer.core import compute_spectrum, load_mesh

#: Small enough for software rendering, large enough to have a real spectrum.
TEST_WINDOW_SIZE = (1100, 640)


def _write(path: Path, vertices, faces) -> Path:
    trimesh.Trimesh(vertices, faces, process=False).export(path)
    return path


@pytest.fixture(autouse=True)
def no_failing_subscriber(monkeypatch):
    """Every app test fails when a subscriber of a session event raised: the event logs it and
    goes on (one broken view must not take the window down), so without this a view that
    skips its update behind a traceback on stderr passes every test."""
    from wksviewer.app import events

    failures = []

    class Collect(logging.Handler):
        def emit(self, record):
            failures.append(self.format(record))

    handler = Collect(logging.ERROR)
    handler.setFormatter(logging.Formatter("%(message)s"))
    events.log.addHandler(handler)
    try:
        yield failures
    finally:
        events.log.removeHandler(handler)
    assert not failures, "a session event's subscriber raised:\n" + "\n".join(failures)


@pytest.fixture(scope="session")
def meshes(tmp_path_factory) -> dict:
    """Mesh files: ``a``/``b`` an ellipsoid and a bent copy (642 vertices, same order),
    ``c`` a 2562-vertex ellipsoid (its spectrum is sparse: a subprocess), ``alone`` an
    ellipsoid of another size (162 vertices), ``corrupt`` a file that is no mesh."""
    folder = tmp_path_factory.mktemp("meshes")
    sphere = trimesh.creation.icosphere(subdivisions=3)
    v = sphere.vertices * [1.0, 0.7, 0.5]
    bent = v.copy()
    bent[:, 0] += 0.35 * bent[:, 1] ** 2
    fine = trimesh.creation.icosphere(subdivisions=4)
    coarse = trimesh.creation.icosphere(subdivisions=2)
    files = {
        "a": _write(folder / "ellipsoid.obj", v, sphere.faces),
        "b": _write(folder / "bent.ply", bent, sphere.faces),
        "c": _write(folder / "fine.obj", fine.vertices * [1.0, 0.8, 0.6], fine.faces),
        "alone": _write(folder / "coarse.off", coarse.vertices * [1.2, 0.8, 0.5], coarse.faces),
    }
    corrupt = folder / "broken.ply"
    corrupt.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n\x00\x17garbage")
    files["corrupt"] = corrupt
    return files


@pytest.fixture(scope="session")
def spectra(meshes) -> dict:
    """Core spectra of ``a`` and ``b`` (fills the run's private cache, so windows read them)."""
    return {key: compute_spectrum(load_mesh(meshes[key]), 300) for key in ("a", "b")}


@pytest.fixture
def make_window(qtbot, tmp_path):
    """``make_window()`` → a shown MainWindow with private settings; all are closed after the
    test, their jobs cancelled and joined, and no plotter may survive."""
    from qtpy.QtCore import QSettings

    from wksviewer.app.window import MainWindow

    windows = []

    def make(**kwargs):
        settings = kwargs.pop("settings", None) or \
            QSettings(str(tmp_path / f"settings{len(windows)}.ini"), QSettings.IniFormat)
        window = MainWindow(settings=settings, **kwargs)
        window.resize(*TEST_WINDOW_SIZE)
        window.show()
        qtbot.waitExposed(window)
        windows.append(window)
        return window

    yield make
    for window in windows:
        jobs = list(window.jobs)
        for job in jobs:
            job.cancel()
        for job in jobs:
            job.wait(30)
        qtbot.wait(20)  # let the queued finish signals arrive while the window exists
        window.close()
        assert window.viewports._closed, "the plotter of a closed window must be closed"
        window.deleteLater()
    windows.clear()
    pv.close_all()
    qtbot.wait(10)
    gc.collect()


def wait_ready(qtbot, window, slots=(0, 1), timeout=60000):
    """Wait until the given slots have descriptors (spectra done)."""
    qtbot.waitUntil(lambda: all(window.session.slots[s].ready for s in slots), timeout=timeout)
    qtbot.waitUntil(lambda: not window.jobs, timeout=timeout)


def wait_descriptors(qtbot, window, timeout=10000):
    """Wait until the descriptors a parameter change asked for (computed in a thread) are in."""
    qtbot.waitUntil(lambda: not window.session.descriptors_pending, timeout=timeout)


def visible_vertex(window, slot: int) -> int:
    """A vertex of the mesh in ``slot`` that faces the camera near the viewport's centre."""
    renderer = window.scene.renderers[slot]
    mesh = window.session.slots[slot].mesh
    camera = np.array(renderer.GetActiveCamera().GetPosition())
    normals = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).vertex_normals
    towards = camera - mesh.vertices
    facing = np.einsum("ij,ij->i", normals, towards / np.linalg.norm(towards, axis=1)[:, None])
    candidates = np.flatnonzero(facing > 0.8)
    xy = np.array([display_point(renderer, mesh.vertices[i]) for i in candidates])
    x0, y0, x1, y1 = renderer.GetViewport()
    w, h = renderer.GetRenderWindow().GetSize()
    middle = np.array([(x0 + x1) / 2 * w, (y0 + y1) / 2 * h])
    return int(candidates[np.linalg.norm(xy - middle, axis=1).argmin()])


def display_point(renderer, xyz) -> tuple[float, float]:
    """VTK's own world → display transform (independent of the scene's numpy projection)."""
    renderer.SetWorldPoint(float(xyz[0]), float(xyz[1]), float(xyz[2]), 1.0)
    renderer.WorldToDisplay()
    x, y, _ = renderer.GetDisplayPoint()
    return x, y


def click_vertex(qtbot, window, slot: int, vertex: int) -> tuple[int, int]:
    """Press and release the left button at the display position of ``vertex`` through the
    VTK interactor (what a real click turns into). Returns the display position."""
    window.scene.render()
    renderer = window.scene.renderers[slot]
    x, y = display_point(renderer, window.session.slots[slot].mesh.vertices[vertex])
    x, y = int(round(x)), int(round(y))
    interactor = window.viewports.iren.interactor
    interactor.SetEventInformation(x, y, 0, 0, "\0", 0)
    interactor.InvokeEvent("LeftButtonPressEvent")
    interactor.SetEventInformation(x, y, 0, 0, "\0", 0)
    interactor.InvokeEvent("LeftButtonReleaseEvent")
    qtbot.wait(10)
    return x, y


def settle(qtbot, window, ms=60):
    """Let throttled slots fire and the deferred render happen."""
    qtbot.wait(ms)
    window.scene.render()
    time.sleep(0)


# ---------------------------------------------------------------- the teaching docks' window

#: Eigenpairs of the teaching shapes.
K = 30


def teaching_docks():
    """The viewer's docks and the three teaching docks."""
    from wksviewer.app.docks import VIEWER_DOCKS, FieldsDock, SignatureDock, SpectrumDock

    return [*VIEWER_DOCKS, FieldsDock, SpectrumDock, SignatureDock]


@pytest.fixture(scope="session")
def shapes():
    """A 162-vertex sphere and ellipsoid with the same vertex order, and their spectra."""
    from wksviewer.core import shapes as made

    meshes = [made.sphere(2), made.ellipsoid(subdivisions=2)]
    spectra = [compute_spectrum(m, K, cache=False) for m in meshes]
    return meshes, spectra


@pytest.fixture
def window(make_window, shapes, qtbot):
    """A window with the teaching docks holding both shapes with their spectra (handed over
    as the spectrum job would); ``make_window`` closes it and checks that no plotter is left."""
    w = make_window(docks=teaching_docks())
    meshes, spectra = shapes
    for slot, mesh in enumerate(meshes):
        w.session.set_mesh(slot, mesh, None)
    for slot, spectrum in enumerate(spectra):
        w.session.set_spectrum(slot, spectrum)
    fields = dock(w, "teaching-fields")
    # the Fields dock draws only on screen; the docks are arranged once the window shows
    qtbot.waitUntil(lambda: getattr(w, "docks_arranged", False), timeout=5000)
    # the Fields and Signature docks side by side (in the default layout they are tabs of one
    # group, and a dock behind a tab draws nothing), the Spectrum dock a tab behind the Fields
    from qtpy.QtCore import Qt

    signature, spectrum = dock(w, "teaching-signature"), dock(w, "teaching-spectrum")
    for d in (fields, signature, spectrum):
        w.removeDockWidget(d)
    w.addDockWidget(Qt.BottomDockWidgetArea, fields)
    w.splitDockWidget(fields, signature, Qt.Horizontal)
    w.tabifyDockWidget(fields, spectrum)
    for d in (fields, signature, spectrum):
        d.show()
    fields.raise_()
    qtbot.waitUntil(lambda: fields.on_screen() and not fields.stale, timeout=5000)
    qtbot.waitUntil(lambda: signature.on_screen() and not signature.stale, timeout=5000)
    return w


def dock(window, name):
    """The window's dock called ``name``."""
    return next(d for d in window.docks if d.objectName() == name)


def steer(window):
    return dock(window, "steer")


def core_descriptors(shapes, kind="wks", variance=7.0):
    """The core's float64 descriptors of the teaching shapes."""
    from wksviewer.core import compute_descriptors

    return compute_descriptors(shapes[1], kind, n_energies=100, sigma_steps=variance)
