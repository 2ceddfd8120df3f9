"""A click on a mesh whose spectrum is being computed is picked once the spectrum is in (the
status bar says so), and is forgotten when the computation ends without one (stranger F6:
the message promised the pick, which never came)."""

from __future__ import annotations

import pytest

from wksviewer.app.session import Parameters, Session
from wksviewer.app.workers import JobKind

pytestmark = pytest.mark.gui


def _spectrum_job(window):
    jobs = [j for j in window.jobs if j.kind is JobKind.SPECTRUM and j.running]
    return jobs[0] if jobs else None


def test_a_click_before_the_spectrum_is_picked_when_it_is_in(make_window, meshes, qtbot,
                                                              tmp_path, monkeypatch):
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path / "cache"))
    window = make_window(session=Session(Parameters(n_eigenpairs=40)))
    window.open_paths([str(meshes["c"])])
    qtbot.waitUntil(lambda: window.session.slots[0].mesh is not None, timeout=20000)
    assert _spectrum_job(window) is not None and not window.session.slots[0].ready
    window.scene.on_pick(0, 7)  # what a click on A calls
    assert "vertex 7 is picked once it is computed" in window.statusBar().currentMessage()
    assert window.session.pick is None
    qtbot.waitUntil(lambda: window.session.pick is not None, timeout=60000)
    assert (window.session.pick.slot, window.session.pick.vertex) == (0, 7)
    assert all(d is not None for d in window.session.distances[:1])


def test_a_click_that_waits_for_a_cancelled_spectrum_is_forgotten(make_window, meshes, qtbot,
                                                                 tmp_path, monkeypatch):
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path / "cache"))
    window = make_window(session=Session(Parameters(n_eigenpairs=300)))
    window.open_paths([str(meshes["c"])])
    qtbot.waitUntil(lambda: _spectrum_job(window) is not None, timeout=20000)
    window.scene.on_pick(0, 7)
    assert window.waiting_pick.waiting is not None
    job = _spectrum_job(window)
    with qtbot.waitSignal(job.finished, timeout=30000):
        job.cancel()
    assert window.waiting_pick.waiting is None
    window.scene.on_pick(0, 7)  # nothing computes now: no promise
    message = window.statusBar().currentMessage()
    assert "none is being computed" in message and "Reload (F5)" in message
    assert window.waiting_pick.waiting is None
    window.start_spectrum(0)  # e.g. Reload: the spectrum comes, no old click is picked
    qtbot.waitUntil(lambda: window.session.slots[0].ready, timeout=60000)
    assert window.session.pick is None
