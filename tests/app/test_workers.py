"""Background jobs: a spectrum from the solver process equals the in-process one; cancel
stops the child; errors come back as plain words."""

from __future__ import annotations

import glob
import tempfile
import threading
from pathlib import Path

import numpy as np

from wksviewer.app.workers import _run_process, plain_error
from wksviewer.core import MeshError, compute_spectrum, load_mesh, mesh_from_arrays


def _leftover_folders():
    return set(glob.glob(str(Path(tempfile.gettempdir()) / "wksviewer-spectrum-*")))


def test_the_solver_process_returns_the_same_spectrum(meshes):
    mesh = load_mesh(meshes["c"])
    before = _leftover_folders()
    seen = []
    outcome, spectrum = _run_process(mesh, 40, False, lambda f, m: seen.append(f),
                                     threading.Event(), "fine.obj")
    assert outcome == "succeeded"
    reference = compute_spectrum(mesh, 40, cache=False)
    np.testing.assert_allclose(spectrum.evals, reference.evals, rtol=1e-9)
    np.testing.assert_allclose(np.abs(spectrum.evecs), np.abs(reference.evecs), atol=1e-7)
    assert spectrum.mesh_hash == mesh.hash
    assert seen and seen[0] == 0.0
    assert _leftover_folders() <= before  # the eigenvector file is removed


def test_cancel_terminates_the_child(meshes):
    mesh = load_mesh(meshes["c"])
    cancel = threading.Event()
    processes = []
    timer = threading.Timer(0.5, cancel.set)
    timer.start()
    outcome, payload = _run_process(mesh, 300, False, lambda f, m: None, cancel, "fine.obj",
                                    started=processes.append)
    assert outcome == "cancelled" and payload is None
    assert processes and not processes[0].is_alive()


def test_a_failing_solve_is_reported_in_words():
    mesh = mesh_from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], name="tiny")
    outcome, message = _run_process(mesh, 0, False, lambda f, m: None, threading.Event(),
                                    "tiny")
    assert outcome == "failed"
    assert message == "tiny: k must be at least 1, got 0"


def test_plain_error_names_the_file():
    assert plain_error(MeshError("a.obj: the file is empty"), "a.obj") == "a.obj: the file is empty"
    assert plain_error(ValueError("need 0 < k < n"), "b.ply") == "b.ply: need 0 < k < n"
    assert plain_error(KeyError("x"), "c.off").startswith("c.off: unexpected KeyError")
