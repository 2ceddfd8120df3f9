"""The app shares the readers (issue 14): a bad file opened in the window gives the same one-line
reason as the command line, and the other mesh and the state stay."""

from __future__ import annotations

import os

import pytest

pytest.importorskip("pytestqt")

from wksviewer.app.docks import VIEWER_DOCKS  # noqa: E402
from wksviewer.core import MeshError, load_mesh  # noqa: E402

from .conftest import settle, wait_ready  # noqa: E402

pytestmark = pytest.mark.gui


def _bad_files(folder):
    truncated = folder / "truncated.off"
    truncated.write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n")
    zero = folder / "zero.obj"
    zero.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    not_ply = folder / "zeros.ply"
    not_ply.write_bytes(bytes(4096))
    pipe = folder / "pipe.obj"
    os.mkfifo(pipe)
    return [truncated, zero, not_ply, pipe]


def test_a_bad_file_gives_the_readers_reason_and_the_pair_stays(make_window, meshes, qtbot,
                                                                tmp_path):
    window = make_window(docks=VIEWER_DOCKS)
    window.open_paths([meshes["a"], meshes["b"]])
    wait_ready(qtbot, window)
    settle(qtbot, window)
    before = [slot.mesh for slot in window.session.slots]
    for path in _bad_files(tmp_path):
        with pytest.raises(MeshError) as info:
            load_mesh(path)
        reason = str(info.value)
        window.last_error = None
        window.open_file(1, str(path))
        qtbot.waitUntil(lambda: window.last_error is not None, timeout=10000)
        assert reason in window.last_error, (reason, window.last_error)
        assert "\n" not in reason and "Traceback" not in window.last_error
        assert [slot.mesh for slot in window.session.slots] == before
        if window.error_dialog is not None:
            window.error_dialog.close()
