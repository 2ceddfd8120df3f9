"""Background jobs with progress and cancel: loading a mesh, computing a spectrum.

A :class:`Job` is a QObject living on the GUI thread. Its work runs elsewhere — a Python
thread (:class:`ThreadJob`) or a ``spawn``-ed process (:class:`ProcessJob`) — and reports back
only through Qt signals, which Qt queues onto the GUI thread. So slots connected to a job's
signals may touch widgets and VTK; the work itself never does (DESIGN: threading).

Signals: ``progressed(fraction, message)`` while running, then exactly one of
``succeeded(result)``, ``failed(message)``, ``cancelled()``, and then ``finished()``.
``failed`` carries plain words for the user, never a traceback (that goes to the log).

Which spectra go to a subprocess: SciPy's ARPACK/SuperLU hold the GIL (a 50k-vertex ``eigsh``
froze a heartbeat thread for 31 s), so every sparse solve — meshes above
:data:`SUBPROCESS_MIN_VERTICES` — runs in a child process; small meshes, solved densely in
well under a second, stay in a thread and skip the process start-up (about 1–2 s of imports).
A spectrum already in the on-disk cache is read in a thread either way.
"""

from __future__ import annotations

import logging
import multiprocessing
import queue as queue_module
import shutil
import tempfile
import threading
from typing import Callable, Optional

from qtpy.QtCore import QObject, Qt, Signal, Slot

from ..core import Cancelled, MeshError, compute_spectrum
from ..core.eigen import DENSE_LIMIT

__all__ = ["Job", "ThreadJob", "ProcessJob", "load_job", "spectrum_job", "plain_error",
           "SUBPROCESS_MIN_VERTICES"]

log = logging.getLogger(__name__)

#: Meshes with more vertices than this get their spectrum computed in a subprocess.
SUBPROCESS_MIN_VERTICES = DENSE_LIMIT


def plain_error(exc: BaseException, label: str) -> str:
    """One line for the user. MeshError and ValueError messages already name the file."""
    if isinstance(exc, MeshError):
        return str(exc)
    if isinstance(exc, MemoryError):
        return f"{label}: not enough memory"
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    if isinstance(exc, (ValueError, OSError)):
        return f"{label}: {text}"
    return f"{label}: unexpected {type(exc).__name__}: {text}"


class Job(QObject):
    """A long computation with progress and cancel. Start it with :meth:`start`."""

    progressed = Signal(float, str)
    succeeded = Signal(object)
    failed = Signal(str)
    cancelled = Signal()
    finished = Signal()
    # the worker side emits these two; queued connections bring them to this object's
    # (the GUI) thread, where the public signals are emitted
    _progress_from_worker = Signal(float, str)
    _finish_from_worker = Signal(str, object)

    def __init__(self, label: str, parent: Optional[QObject] = None):
        super().__init__(parent)
        self.label = label
        self.fraction = 0.0
        self.message = ""
        self._cancel = threading.Event()
        self._running = False
        self._outcome: Optional[str] = None
        self._progress_from_worker.connect(self._relay_progress, Qt.QueuedConnection)
        self._finish_from_worker.connect(self._relay_finish, Qt.QueuedConnection)

    @Slot(float, str)
    def _relay_progress(self, fraction: float, message: str) -> None:
        if not self._running:
            return
        self.fraction, self.message = fraction, message
        self.progressed.emit(fraction, message)

    @Slot(str, object)
    def _relay_finish(self, outcome: str, payload) -> None:
        if outcome == "succeeded" and self._cancel.is_set():
            outcome = "cancelled"  # a result that arrives after Cancel is dropped
        self._outcome = outcome
        self._running = False
        if outcome == "succeeded":
            self.succeeded.emit(payload)
        elif outcome == "failed":
            self.failed.emit(payload)
        else:
            self.cancelled.emit()
        self.finished.emit()

    @property
    def running(self) -> bool:
        return self._running

    @property
    def outcome(self) -> Optional[str]:
        """``"succeeded"``, ``"failed"``, ``"cancelled"`` or None while running."""
        return self._outcome

    def cancel(self) -> None:
        """Ask the job to stop; ``cancelled`` follows (soon, not necessarily at once)."""
        self._cancel.set()

    def is_cancelled(self) -> bool:
        return self._cancel.is_set()

    def start(self) -> "Job":
        self._running = True
        self._start()
        return self

    def _start(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    # called from the worker side
    def _finish(self, outcome: str, payload=None) -> None:
        try:
            self._finish_from_worker.emit(outcome, payload)
        except RuntimeError:  # the window (and this object) was closed meanwhile
            log.debug("job %s finished after its window closed", self.label)


def _run_work(work: Callable, report: Callable, cancel: Callable, label: str):
    """Call ``work(report, cancel)``; returns (outcome, payload) for :meth:`Job._finish`."""
    try:
        result = work(report, cancel)
    except Cancelled:
        return "cancelled", None
    except BaseException as exc:  # noqa: BLE001 - shown to the user in plain words
        log.info("job %s failed", label, exc_info=True)
        return "failed", plain_error(exc, label)
    return "succeeded", result


def _run_process(mesh, k: int, cache, report: Callable, cancel: threading.Event, label: str,
                 started: Callable = lambda process: None):
    """Compute a spectrum in a spawned child (see :mod:`._spectrum_process`); returns
    (outcome, payload). Setting ``cancel`` terminates the child."""
    folder = tempfile.mkdtemp(prefix="wksviewer-spectrum-")  # the child's eigenvectors
    try:
        return _supervise(folder, mesh, k, cache, report, cancel, label, started)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _supervise(folder, mesh, k, cache, report, cancel, label, started):
    from ._spectrum_process import receive, spectrum_child

    context = multiprocessing.get_context("spawn")
    channel = context.Queue()
    report(0.0, "starting the solver process")
    try:
        process = context.Process(target=spectrum_child, name=f"wksviewer {label}",
                                  args=(channel, mesh, int(k), cache, folder), daemon=True)
        process.start()
    except BaseException as exc:  # noqa: BLE001
        return "failed", plain_error(exc, label)
    started(process)
    outcome, payload = None, None
    while outcome is None:
        if cancel.is_set():
            process.terminate()
            outcome = "cancelled"
            break
        try:
            message = channel.get(timeout=0.05)
        except queue_module.Empty:
            if process.is_alive():
                continue
            try:  # the last message may still be in the pipe
                message = channel.get(timeout=0.5)
            except queue_module.Empty:
                outcome, payload = "failed", (f"{label}: the solver process stopped (exit code "
                                              f"{process.exitcode}); the mesh may be too large "
                                              "for the memory")
                break
        if message[0] == "progress":
            report(message[1], message[2])
        elif message[0] == "done":
            try:
                outcome, payload = "succeeded", receive(message[1], message[2])
            except (OSError, ValueError) as exc:
                outcome, payload = "failed", plain_error(exc, label)
        else:
            outcome, payload = "failed", f"{label}: {message[1]}"
    process.join(5)
    if process.is_alive():  # pragma: no cover - SIGTERM is not ignored by the child
        process.kill()
        process.join(1)
    channel.close()
    channel.join_thread()
    return outcome, payload


class _ThreadedJob(Job):
    """A job whose body runs in one Python thread: subclasses define :meth:`_body`."""

    def __init__(self, label: str, parent: Optional[QObject] = None):
        super().__init__(label, parent)
        self._thread: Optional[threading.Thread] = None

    def _start(self) -> None:
        self._thread = threading.Thread(target=self._run, name=f"job {self.label}", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            outcome, payload = self._body()
        except BaseException as exc:  # noqa: BLE001 - a bug here must still end the job
            log.exception("job %s broke", self.label)
            outcome, payload = "failed", plain_error(exc, self.label)
        self._finish(outcome, payload)

    def _body(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _report(self, fraction: float, message: str = "") -> None:
        try:
            self._progress_from_worker.emit(float(fraction), str(message))
        except RuntimeError:  # closed meanwhile; the job is being cancelled
            pass

    def wait(self, timeout: Optional[float] = None) -> bool:
        """Block until the worker thread ends (for scripts and benchmarks)."""
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True


class ThreadJob(_ThreadedJob):
    """Runs ``work(progress, cancel)`` in a Python thread.

    ``work`` gets the core's progress/cancel protocol (:mod:`wksviewer.core.progress`) and returns
    the result; raising :class:`~wksviewer.core.Cancelled` ends as ``cancelled``.
    """

    def __init__(self, label: str, work: Callable, parent: Optional[QObject] = None):
        super().__init__(label, parent)
        self._work = work

    def _body(self):
        return _run_work(self._work, self._report, self.is_cancelled, self.label)


class ProcessJob(_ThreadedJob):
    """Computes a spectrum in a ``spawn``-ed child process (see the module docstring).

    A monitor thread in this process relays the child's queue to the signals; Cancel
    terminates the child, which stops ARPACK at once wherever it is.
    """

    def __init__(self, label: str, mesh, k: int, cache=True, parent: Optional[QObject] = None):
        super().__init__(label, parent)
        self._mesh, self._k, self._cache = mesh, int(k), cache
        self.process = None

    def _body(self):
        def started(process):
            self.process = process

        return _run_process(self._mesh, self._k, self._cache, self._report, self._cancel,
                            self.label, started)


def load_job(path: str, parent: Optional[QObject] = None) -> ThreadJob:
    """Read a mesh file in a thread. Result: :class:`~wksviewer.core.Mesh`."""
    from ..core import load_mesh

    def work(progress, cancel):
        progress(0.0, "reading")
        mesh = load_mesh(path)
        progress(1.0, f"{mesh.n_vertices} vertices")
        return mesh

    return ThreadJob(f"{path}", work, parent)


def _cached_spectrum(mesh, k: int, cache):
    """The cached spectrum, or None: ``compute_spectrum`` checks ``cancel`` only after the
    cache lookup, so a cancel that is always true reads the cache and computes nothing."""
    if not cache:
        return None
    try:
        return compute_spectrum(mesh, k, cache=cache, cancel=lambda: True)
    except Cancelled:
        return None


class _SpectrumJob(_ThreadedJob):
    """Cache lookup, then the solve in this thread or in a child process (by mesh size)."""

    def __init__(self, label, mesh, k, cache, parent=None):
        super().__init__(label, parent)
        self._mesh, self._k, self._cache = mesh, int(k), cache
        self.in_subprocess = False
        self.process = None

    def _body(self):
        self._report(0.0, "looking in the spectrum cache")
        cached = _cached_spectrum(self._mesh, self._k, self._cache)
        if cached is not None:
            return "succeeded", cached
        if self._cancel.is_set():
            return "cancelled", None
        if self._mesh.n_vertices > SUBPROCESS_MIN_VERTICES:
            self.in_subprocess = True

            def started(process):
                self.process = process

            return _run_process(self._mesh, self._k, self._cache, self._report, self._cancel,
                                self.label, started)
        mesh, k, cache = self._mesh, self._k, self._cache
        return _run_work(lambda p, c: compute_spectrum(mesh, k, cache=cache, progress=p,
                                                       cancel=c),
                         self._report, self.is_cancelled, self.label)


def spectrum_job(mesh, k: int, label: str, cache=True, parent: Optional[QObject] = None) -> Job:
    """The spectrum of ``mesh`` with ``k`` eigenpairs. Result: :class:`~wksviewer.core.Spectrum`."""
    return _SpectrumJob(label, mesh, k, cache, parent)
