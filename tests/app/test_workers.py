"""Background jobs: a spectrum from the solver process equals the in-process one; cancel
stops the child; errors come back as plain words."""

from __future__ import annotations

import glob
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from wksviewer.app.workers import _run_process, plain_error
from wksviewer.core import MeshError, compute_spectrum, load_mesh, mesh_from_arrays


def _leftover_folders():
    return set(glob.glob(str(Path(tempfile.gettempdir()) / "wksviewer-spectrum-*")))


@pytest.fixture
def private_temp(tmp_path, monkeypatch):
    """A temporary folder of this test's own, so that other programs' solver folders in /tmp
    (another wksviewer running) cannot come or go during it."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def test_the_solver_process_returns_the_same_spectrum(meshes, private_temp):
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


def _child_messages(monkeypatch, tmp_path, mesh, k, compute):
    """What spectrum_child, run in this process with ``compute`` as compute_spectrum, puts on
    its queue."""
    import queue

    import wksviewer.core as core
    from wksviewer.app._spectrum_process import spectrum_child

    monkeypatch.setattr(core, "compute_spectrum", compute)
    channel = queue.Queue()
    spectrum_child(channel, mesh, k, False, str(tmp_path))
    messages = []
    while not channel.empty():
        messages.append(channel.get())
    return messages


def test_the_solver_process_says_every_step_and_few_of_a_steps_counts(meshes, tmp_path,
                                                                       monkeypatch):
    """Progress from the solver: a new step is always sent, even right after another (the
    parent shows the last step with its seconds: a dropped "factorizing" left "ordering" on
    show through a whole factorization), while a step's changing counts are thinned."""
    import wksviewer.core as core

    mesh = load_mesh(meshes["a"])
    real = core.compute_spectrum

    def computing(mesh, k, cache=None, progress=None):
        progress(0.0, "building Laplacian")
        progress(0.02, "ordering 642 unknowns (METIS)")
        progress(0.021, "factorizing L - σM (SuperLU)")
        for m in range(16, 400, 16):
            progress(0.03, f"block Krylov: basis {m} (0 of {k} eigenpairs converged)")
        return real(mesh, k, cache=False)

    messages = _child_messages(monkeypatch, tmp_path, mesh, 10, computing)
    said = [m[2] for m in messages if m[0] == "progress"]
    assert said[:4] == ["building Laplacian", "ordering 642 unknowns (METIS)",
                        "factorizing L - σM (SuperLU)", "block Krylov: basis 16 (0 of 10 "
                        "eigenpairs converged)"]
    assert len(said) < 10  # not all 24 counts of the basis
    assert messages[-1][0] == "done"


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


def test_the_solver_process_relays_its_warnings(monkeypatch, tmp_path):
    """The child sends a warning of the solve (say the eigensolver's fallback to eigsh) as
    ("warning", text) before its result."""
    import warnings

    import wksviewer.core as core

    mesh = mesh_from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
                            [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], name="tet")
    real = core.compute_spectrum

    def warning_solve(*args, **kwargs):
        warnings.warn("could not certify: falling back to eigsh", UserWarning)
        return real(*args, **kwargs)

    messages = _child_messages(monkeypatch, tmp_path, mesh, 2, warning_solve)
    kinds = [m[0] for m in messages]
    assert "warning" in kinds and kinds[-1] == "done"
    assert messages[kinds.index("warning")][1] == ("UserWarning: could not certify: falling "
                                                   "back to eigsh")


def test_the_solver_process_keeps_to_its_thread_limit(monkeypatch, tmp_path):
    """Beside another spectrum the child solves with the BLAS threads it is given (the fast
    solver then runs its two-thread steps in one); without a limit with all of them."""
    import queue

    import wksviewer.core as core
    from wksviewer.app._spectrum_process import spectrum_child
    from wksviewer.core.eigen.threads import blas_threads

    mesh = mesh_from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
                            [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], name="tet")
    real, seen = core.compute_spectrum, []

    def counting_solve(*args, **kwargs):
        seen.append(blas_threads())
        return real(*args, **kwargs)

    monkeypatch.setattr(core, "compute_spectrum", counting_solve)
    for threads in (1, None):
        channel = queue.Queue()
        spectrum_child(channel, mesh, 2, False, str(tmp_path), threads)
        messages = []
        while not channel.empty():
            messages.append(channel.get())
        assert messages[-1][0] == "done"
    assert seen == [1, blas_threads()]


def test_a_thread_jobs_warning_comes_out_as_warned_and_others_print_as_before(qtbot, recwarn):
    import warnings

    from wksviewer.app.workers import ThreadJob

    def work(progress, cancel):
        warnings.warn("the solver fell back", RuntimeWarning)
        return 3

    job = ThreadJob("warn", work)
    heard = []
    job.warned.connect(heard.append)
    with qtbot.waitSignal(job.finished, timeout=5000):
        job.start()
    assert job.outcome == "succeeded"
    assert heard == ["RuntimeWarning: the solver fell back"] == job.warnings
    warnings.warn("on the main thread", UserWarning)  # not a job's: the usual way
    assert any("on the main thread" in str(w.message) for w in recwarn)


@pytest.mark.parametrize("writes", [False, True])
def test_a_result_after_cancel_is_dropped_unless_it_was_a_file_written(qtbot, writes):
    """A computation finished after Cancel is dropped (the state stays as it was); an export
    that wrote its file before it saw the cancel says it succeeded: the file is there."""
    from wksviewer.app.workers import ThreadJob

    started, go_on = threading.Event(), threading.Event()

    def work(progress, cancel):
        started.set()
        go_on.wait(5)
        return "written"

    job = ThreadJob("export", work, writes=writes)
    results = []
    job.succeeded.connect(results.append)
    with qtbot.waitSignal(job.finished, timeout=5000):
        job.start()
        assert started.wait(5)
        job.cancel()
        go_on.set()
    assert job.outcome == ("succeeded" if writes else "cancelled")
    assert results == (["written"] if writes else [])


def test_the_solver_process_runs_below_the_window(meshes):
    """The child lowers its own priority (os.nice) as it starts, so the window stays smooth."""
    import os

    from wksviewer.app._spectrum_process import NICENESS

    mine = os.getpriority(os.PRIO_PROCESS, 0)
    seen = []

    def started(process):
        # the child renices itself first, then imports the solver: poll while it does
        for _ in range(400):
            try:
                seen.append(os.getpriority(os.PRIO_PROCESS, process.pid))
            except OSError:  # gone
                break
            if seen[-1] != mine:
                break
            threading.Event().wait(0.005)

    outcome, _ = _run_process(load_mesh(meshes["c"]), 10, False, lambda f, m: None,
                              threading.Event(), "fine.obj", started=started)
    assert outcome == "succeeded"
    assert seen and seen[-1] == min(mine + NICENESS, 19)


def test_the_distance_kernels_are_loaded_off_the_gui_thread():
    """warm_kernels loads both distance kernels, in float32 (the app's) and float64, in a thread."""
    from wksviewer.app.workers import warm_kernels
    from wksviewer.core import _distance_kernels

    thread = warm_kernels()
    assert thread is not threading.current_thread()
    thread.join(120)
    assert not thread.is_alive()
    for kernel in (_distance_kernels.wks_kernel, _distance_kernels.l2_kernel):
        kinds = {str(signature[0]) for signature in kernel.signatures}
        assert {"array(float32, 1d, C)", "array(float64, 1d, C)"} <= kinds, kinds


def test_a_child_that_dies_or_will_not_stop_ends_its_job(qtbot, monkeypatch):
    from wksviewer.app import workers
    from wksviewer.app.workers import ProcessJob

    from ._children import deaf, die

    errors = []
    job = ProcessJob("figures", die, (3,))
    job.failed.connect(errors.append)
    job.start()
    qtbot.waitUntil(lambda: bool(errors), timeout=30000)
    assert job.outcome == "failed"
    assert errors == ["figures: the process stopped (exit code 3)"]
    monkeypatch.setattr(workers, "CANCEL_GRACE", 0.3)
    job = ProcessJob("figures", deaf)
    job.start()
    qtbot.waitUntil(lambda: job.process is not None and job.process.is_alive(), timeout=30000)
    job.cancel()
    qtbot.waitUntil(lambda: job.outcome == "cancelled", timeout=30000)
    assert not job.process.is_alive()


def test_a_standby_solver_process_computes_the_next_spectrum(meshes):
    """A solver process started ahead (the viewer starts two as it opens) is the one the next
    spectrum runs in, and its spectrum is the one computed in-process."""
    from wksviewer.app import _spectrum_process as standby_side

    standby_side.start_standbys(1)
    waiting = standby_side._standbys[0].process
    pids = []
    mesh = load_mesh(meshes["c"])
    outcome, spectrum = _run_process(mesh, 10, False, lambda f, m: None, threading.Event(),
                                     "fine.obj", started=lambda process: pids.append(process.pid))
    assert outcome == "succeeded"
    assert pids == [waiting.pid]
    assert standby_side.take_standby() is None  # it was used up
    waiting.join(10)
    assert not waiting.is_alive()
    reference = compute_spectrum(mesh, 10, cache=False)
    np.testing.assert_allclose(spectrum.evals, reference.evals, rtol=1e-9)
    overlap = np.abs(spectrum.evecs.T @ (reference.mass[:, None] * reference.evecs))
    np.testing.assert_allclose(np.sort(overlap.max(axis=0)), 1.0, atol=1e-6)


def _run_standby(monkeypatch, kernels_after, request=None, before=None):
    """standby_child in a thread of this process, its warm-up and its request recorded."""
    import queue

    from wksviewer.app import _spectrum_process as standby_side

    calls = []
    monkeypatch.setattr(standby_side, "_warm_up",
                        lambda kernels=False: calls.append("kernels" if kernels else "modules"))
    monkeypatch.setattr(standby_side, "spectrum_child",
                        lambda channel, *request: calls.append(("request",) + request))
    requests, events = queue.Queue(), (threading.Event(), threading.Event())
    if request is not None:
        requests.put(request)
    thread = threading.Thread(target=standby_side.standby_child,
                              args=(requests, queue.Queue(), before, events, 30.0,
                                    kernels_after), daemon=True)
    thread.start()
    return calls, requests, events, thread


def _wait_for(condition, seconds=10.0):
    deadline = time.monotonic() + seconds
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)  # (and nothing else happens meanwhile)


def test_a_standby_asked_at_once_computes_without_loading_the_numba_kernels(monkeypatch):
    """The demo's spectra are asked for as the window opens: they must not wait for the
    kernels' compile (seconds on a fresh install), which small meshes do not use."""
    calls, _, (ready, warmed), thread = _run_standby(monkeypatch, 30.0, request=("mesh", 300))
    thread.join(10)
    assert calls == ["modules", ("request", "mesh", 300)]
    assert ready.is_set() and warmed.is_set()  # the next standby need not wait for this one


def test_standbys_warm_up_and_load_the_kernels_one_after_the_other(monkeypatch):
    before = (threading.Event(), threading.Event())  # the standby started before this one
    calls, requests, (ready, warmed), thread = _run_standby(monkeypatch, 0.0, before=before)
    time.sleep(0.3)
    assert calls == [] and not ready.is_set()  # the one before is still warming up
    before[0].set()
    _wait_for(lambda: ready.is_set())
    assert calls == ["modules"] and not warmed.is_set()  # ... and still loading its kernels
    before[1].set()
    assert warmed.wait(10)
    assert calls == ["modules", "kernels"]
    requests.put(("mesh", 300))
    thread.join(10)
    assert calls[-1] == ("request", "mesh", 300)


def test_a_request_that_comes_while_a_standby_waits_for_the_one_before_runs_at_once(
        monkeypatch):
    """Someone waits for that spectrum now: it does not wait for the other standby's warm-up
    and its own (stranger F5: "starting the solver process (11 s)" under load)."""
    before = (threading.Event(), threading.Event())  # the one before: still warming up
    calls, requests, (ready, warmed), thread = _run_standby(monkeypatch, 30.0, before=before)
    time.sleep(0.2)
    requests.put(("mesh", 300))
    thread.join(10)
    assert calls == [("request", "mesh", 300)]  # no warm-up, no kernels first
    assert ready.is_set() and warmed.is_set() and not before[0].is_set()


def test_standbys_nobody_takes_are_ended():
    from wksviewer.app import _spectrum_process as standby_side

    standby_side.start_standbys(2)
    processes = [s.process for s in standby_side._standbys]
    assert len(processes) == 2 and all(p.is_alive() for p in processes)
    standby_side.stop_standbys()
    assert standby_side.take_standby() is None
    for process in processes:
        process.join(10)
        assert not process.is_alive()


def test_a_terminated_child_leaves_no_temporary_file(qtbot, monkeypatch, tmp_path):
    # the Paper dock's Cancel on a child busy rendering a figure: after the grace it is
    # terminated, and the picture it was writing left a .tmp-fig1-demo.png.XXXX (stranger G7)
    from wksviewer.app import workers
    from wksviewer.app.workers import ProcessJob

    from ._children import deaf_writer

    monkeypatch.setattr(workers, "CANCEL_GRACE", 0.3)
    job = ProcessJob("figures", deaf_writer, (str(tmp_path),))
    seen = []
    job.progressed.connect(lambda fraction, text: seen.append(text))
    job.start()
    qtbot.waitUntil(lambda: "writing" in seen, timeout=30000)
    assert [p.name for p in tmp_path.iterdir()][0].startswith(".tmp-figure.png.")
    job.cancel()
    qtbot.waitUntil(lambda: job.outcome == "cancelled", timeout=30000)
    job.process.join(10)
    assert not job.process.is_alive()
    assert list(tmp_path.iterdir()) == []


def test_the_subprocess_limit_is_the_dense_solvers_limit():
    """Meshes the dense solver takes are solved in a thread, the others in a child process."""
    from wksviewer.app import workers
    from wksviewer.core.eigen import DENSE_LIMIT

    assert workers.SUBPROCESS_MIN_VERTICES == DENSE_LIMIT


def test_a_jobs_text_is_shortened_in_the_middle_at_word_boundaries():
    """The status line gives each running job a share; a long one keeps its name's start and
    its step's end (stranger F1: one cut at 140 characters hid B's job behind A's)."""
    from wksviewer.app.job_bar import _shortened

    text = ("A: spectrum of mesh_0000.obj (300 eigenpairs): factorizing L - σM (SuperLU) and "
            "loading the solver's kernels (compiled once) (2 s)")
    short = _shortened(text, 72)
    assert short == "A: spectrum of mesh_0000.obj … kernels (compiled once) (2 s)"
    assert len(_shortened("x" * 200, 72)) == 72 and _shortened("short", 72) == "short"
