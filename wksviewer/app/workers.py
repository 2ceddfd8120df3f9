"""Background jobs with progress, cancel and warnings: reading a mesh (from any
:data:`~wksviewer.app.session.MeshSource`), computing a spectrum, and any other work a dock
hands over (matching, hit rates).

A :class:`Job` is a QObject living on the GUI thread. Its work runs in a Python thread — and,
for a sparse spectrum, in a ``spawn``-ed child process the thread supervises — and reports
back only through Qt signals, which Qt queues onto the GUI thread. So slots connected to a
job's signals may touch widgets and VTK; the work itself never does.

Signals: ``progressed(fraction, message)`` and ``warned(text)`` while running, then exactly
one of ``succeeded(result)``, ``failed(message)``, ``cancelled()``, and then ``finished()``.
``failed`` carries plain words for the user, never a traceback (that goes to the log). A
warning the work raises (say the eigensolver's ``CertificationWarning`` when it falls back to
``eigsh``) comes out as ``warned``, in the thread's job or from the child process.

Each job says what it is in typed fields: :attr:`Job.kind` (a :class:`JobKind`),
:attr:`Job.slot` and :attr:`Job.mesh_hash` where they apply. After ``finished`` a job lets go
of its work (the closure and the mesh it holds), and the window releases it (``deleteLater``).

Which spectra go to a child process: SciPy's SuperLU and ARPACK hold the GIL for seconds, so
every sparse solve (meshes above :data:`SUBPROCESS_MIN_VERTICES`) runs in a child process;
small meshes, solved densely, stay in the thread and skip the process start-up. A spectrum
already in the on-disk cache is read in the thread either way.
"""

from __future__ import annotations

import enum
import logging
import multiprocessing
import queue as queue_module
import shutil
import tempfile
import threading
import time
import warnings
from typing import Callable, Optional

from qtpy.QtCore import QObject, Qt, Signal, Slot

from ..core import Cancelled, MeshError, compute_spectrum
from ..core.correspondence import CorrespondenceError

__all__ = ["Job", "JobKind", "ThreadJob", "SpectrumJob", "spectrum_job", "ProcessJob",
           "DescriptorRunner", "warm_kernels", "plain_error", "SUBPROCESS_MIN_VERTICES",
           "PAIR_THREADS"]

log = logging.getLogger(__name__)

#: Meshes with more vertices than this get their spectrum computed in a subprocess.
#: It is core.eigen.DENSE_LIMIT (tests/app/test_workers.py checks), written out: importing the
#: solvers for it would cost the window half a second of SciPy and numba it never uses (the
#: solve runs in the child, a spectrum read from the cache needs neither).
SUBPROCESS_MIN_VERTICES = 1200


class JobKind(enum.Enum):
    """What a job does (how the window finds the jobs it must cancel or reuse)."""

    LOAD = "load"          # a mesh into a slot, from a file, a shape or a perturbation
    SPECTRUM = "spectrum"  # the spectrum of one mesh
    DESCRIPTORS = "descriptors"  # the descriptors of a new σ, kind or N
    MATCH = "match"        # the Match dock's greedy matching
    HIT_RATE = "hit rate"  # the Perturb dock's hit rate
    PAPER = "paper"        # the paper's figures (Help → Reproduce the paper's figures…)
    OTHER = "other"


def plain_error(exc: BaseException, label: str) -> str:
    """One line for the user. MeshError and CorrespondenceError messages already name the file."""
    if isinstance(exc, (MeshError, CorrespondenceError)):
        return str(exc)
    if isinstance(exc, MemoryError):
        return f"{label}: not enough memory"
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    if isinstance(exc, (ValueError, OSError)):
        return f"{label}: {text}"
    return f"{label}: unexpected {type(exc).__name__}: {text}"


# ---------------------------------------------------------------- warnings of worker threads

_route = threading.local()
_routing_lock = threading.Lock()
_previous_showwarning = warnings.showwarning


def _showwarning(message, category, filename, lineno, file=None, line=None):
    relay = getattr(_route, "relay", None)
    if relay is None:
        _previous_showwarning(message, category, filename, lineno, file, line)
    else:
        relay(f"{category.__name__}: {message}")


def _install_routing() -> None:
    """Send warnings raised in a job's thread to that job; every other thread's go where they
    went before. Checked at each job's start, since a ``warnings.catch_warnings`` block
    (a test runner's, say) puts its own hook back when it ends. (Wrapping the work itself in
    ``catch_warnings`` would swap the process-wide hook under the other threads' feet.)"""
    global _previous_showwarning
    with _routing_lock:
        if warnings.showwarning is not _showwarning:
            _previous_showwarning = warnings.showwarning
            warnings.showwarning = _showwarning


class Job(QObject):
    """A long computation with progress and cancel. Start it with :meth:`start`.

    Attributes
    ----------
    label : str
        What the status bar calls it.
    kind : JobKind
    slot : int or None
        The slot it fills (loads) or was started for (spectra).
    mesh_hash : str or None
        The mesh it works on (spectra).
    writes : bool
        Its work ends by writing a file (an export): a result that arrives after Cancel was
        written, and is reported as succeeded. Other jobs' late results are dropped.
    """

    progressed = Signal(float, str)
    warned = Signal(str)
    succeeded = Signal(object)
    failed = Signal(str)
    cancelled = Signal()
    finished = Signal()
    # the worker side emits these; queued connections bring them to this object's (the GUI)
    # thread, where the public signals are emitted
    _progress_from_worker = Signal(float, str)
    _warning_from_worker = Signal(str)
    _finish_from_worker = Signal(str, object)

    def __init__(self, label: str, kind: JobKind = JobKind.OTHER, slot: Optional[int] = None,
                 mesh_hash: Optional[str] = None, parent: Optional[QObject] = None,
                 writes: bool = False):
        super().__init__(parent)
        self.label = label
        self.writes = writes
        self.kind = kind
        self.slot = slot
        self.mesh_hash = mesh_hash
        self.fraction = 0.0
        self.message = ""
        self.warnings: list[str] = []
        self._cancel = threading.Event()
        self._running = False
        self._outcome: Optional[str] = None
        self._thread: Optional[threading.Thread] = None
        self._progress_from_worker.connect(self._relay_progress, Qt.QueuedConnection)
        self._warning_from_worker.connect(self._relay_warning, Qt.QueuedConnection)
        self._finish_from_worker.connect(self._relay_finish, Qt.QueuedConnection)

    @Slot(float, str)
    def _relay_progress(self, fraction: float, message: str) -> None:
        if not self._running:
            return
        self.fraction, self.message = fraction, message
        self.progressed.emit(fraction, message)

    @Slot(str)
    def _relay_warning(self, text: str) -> None:
        self.warnings.append(text)
        self.warned.emit(text)

    @Slot(str, object)
    def _relay_finish(self, outcome: str, payload) -> None:
        if outcome == "succeeded" and self._cancel.is_set() and not self.writes:
            outcome = "cancelled"  # a result that arrives after Cancel is dropped
        self._outcome = outcome
        self._running = False
        self._release()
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
        self._thread = threading.Thread(target=self._run, name=f"job {self.label}", daemon=True)
        self._thread.start()
        return self

    def wait(self, timeout: Optional[float] = None) -> bool:
        """Block until the worker thread ends (for scripts, tests and benchmarks)."""
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True

    # ------------------------------------------------------------ the worker side

    def _body(self):  # pragma: no cover - abstract
        """The work: returns (outcome, payload) for :meth:`_finish`."""
        raise NotImplementedError

    def _release(self) -> None:
        """Drop what the work held (subclasses: their inputs), so a finished job keeps no
        mesh alive."""

    def _run(self) -> None:
        _install_routing()
        _route.relay = self._warn
        try:
            outcome, payload = self._body()
        except BaseException as exc:  # noqa: BLE001 - a bug here must still end the job
            log.exception("job %s broke", self.label)
            outcome, payload = "failed", plain_error(exc, self.label)
        finally:
            _route.relay = None
        self._finish(outcome, payload)

    def _report(self, fraction: float, message: str = "") -> None:
        try:
            self._progress_from_worker.emit(float(fraction), str(message))
        except RuntimeError:  # closed meanwhile; the job is being cancelled
            pass

    def _warn(self, text: str) -> None:
        try:
            self._warning_from_worker.emit(str(text))
        except RuntimeError:
            pass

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


class ThreadJob(Job):
    """Runs ``work(progress, cancel)`` in a Python thread.

    ``work`` gets the core's progress/cancel protocol (:mod:`wksviewer.core.progress`) and
    returns the result; raising :class:`~wksviewer.core.Cancelled` ends as ``cancelled``.
    """

    def __init__(self, label: str, work: Callable, kind: JobKind = JobKind.OTHER,
                 slot: Optional[int] = None, mesh_hash: Optional[str] = None,
                 parent: Optional[QObject] = None, writes: bool = False):
        super().__init__(label, kind, slot, mesh_hash, parent, writes)
        self._work = work

    def _body(self):
        return _run_work(self._work, self._report, self.is_cancelled, self.label)

    def _release(self) -> None:
        self._work = None


# ---------------------------------------------------------------- spectra

def _run_process(mesh, k: int, cache, report: Callable, cancel: threading.Event, label: str,
                 started: Callable = lambda process: None, warn: Callable = lambda text: None,
                 threads: Optional[int] = None):
    """Compute a spectrum in a spawned child (see :mod:`._spectrum_process`) with at most
    ``threads`` BLAS threads; returns (outcome, payload). Setting ``cancel`` terminates the
    child."""
    folder = tempfile.mkdtemp(prefix="wksviewer-spectrum-")  # the child's eigenvectors
    try:
        return _supervise(folder, mesh, k, cache, report, cancel, label, started, warn,
                          threads)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _supervise(folder, mesh, k, cache, report, cancel, label, started, warn, threads=None):
    from ._spectrum_process import receive, spectrum_child, take_standby

    report(0.0, "starting the solver process")
    standby = take_standby()  # one started at the app's start has its solver loaded already
    try:
        if standby is not None:
            process, channel = standby.process, standby.channel
            standby.requests.put((mesh, int(k), cache, folder, threads))
            standby.requests.cancel_join_thread()  # a child that died unread must not hold exit
        else:
            context = multiprocessing.get_context("spawn")
            channel = context.Queue()
            process = context.Process(target=spectrum_child, name=f"wksviewer {label}",
                                      args=(channel, mesh, int(k), cache, folder, threads),
                                      daemon=True)
            process.start()
    except BaseException as exc:  # noqa: BLE001
        return "failed", plain_error(exc, label)
    started(process)

    def result(message):
        try:
            return "succeeded", receive(message[1], message[2])
        except (OSError, ValueError) as exc:
            return "failed", plain_error(exc, label)

    return _follow(process, channel, cancel, label, report, warn, result,
                   "the solver process stopped (exit code {code}); the mesh may be too large "
                   "for the memory", stage="starting the solver process")


def _follow(process, channel, cancel: threading.Event, label: str, report: Callable,
            warn: Callable, result: Callable, died: str, stop=None, stage: str = ""):
    """Follow a started child's messages on ``channel`` until it ends; returns (outcome,
    payload). The one supervision loop of the spectrum job and :class:`ProcessJob`.

    ``("progress", fraction, text)`` is reported (and while a stage sends nothing for two
    seconds or more, its text with the seconds since it began: one long factorization still
    shows that time passes), ``("warning", text)`` warned, ``("done", ...)`` turned into the
    outcome by ``result(message)``, ``("cancelled",)`` ends it cancelled and ``("error",
    text)`` failed. Cancel terminates the child at once, or, given the child's ``stop``
    event, sets it and terminates the child only if it is still busy :data:`CANCEL_GRACE`
    seconds later. A child that ends without a word fails with ``died`` (``{code}``: its exit
    code)."""
    outcome, payload, deadline = None, None, None
    since, shown, fraction = time.monotonic(), 0, 0.0
    while outcome is None:
        if cancel.is_set():
            if stop is not None and deadline is None:
                stop.set()
                deadline = time.monotonic() + CANCEL_GRACE
            elif stop is None or time.monotonic() > deadline:
                process.terminate()
                outcome = "cancelled"
                break
        try:
            message = channel.get(timeout=0.05)
        except queue_module.Empty:
            waited = int(time.monotonic() - since)
            if stage and waited >= 2 and waited != shown:
                shown = waited
                report(fraction, f"{stage} ({waited} s)")
            if process.is_alive():
                continue
            try:  # the last message may still be in the pipe
                message = channel.get(timeout=0.5)
            except queue_module.Empty:
                outcome, payload = "failed", f"{label}: {died.format(code=process.exitcode)}"
                break
        if message[0] == "progress":
            if message[2] != stage:
                since, shown = time.monotonic(), 0
            fraction, stage = message[1], message[2]
            report(message[1], message[2])
        elif message[0] == "warning":
            warn(message[1])
        elif message[0] == "done":
            outcome, payload = result(message)
        elif message[0] == "cancelled":
            outcome = "cancelled"
        else:
            outcome, payload = "failed", f"{label}: {message[1]}"
    _reap(process, channel)
    return outcome, payload


def _reap(process, channel) -> None:
    """Wait for a finished (or terminated) child and release its message queue."""
    process.join(5)
    if process.is_alive():  # pragma: no cover - SIGTERM is not ignored by the child
        process.kill()
        process.join(1)
    channel.close()
    channel.join_thread()


def _cached_spectrum(mesh, k: int, cache):
    """The cached spectrum, or None: ``compute_spectrum`` checks ``cancel`` only after the
    cache lookup, so a cancel that is always true reads the cache and computes nothing."""
    if not cache:
        return None
    try:
        return compute_spectrum(mesh, k, cache=cache, cancel=lambda: True)
    except Cancelled:
        return None


class SpectrumJob(Job):
    """The spectrum of ``mesh`` with ``k`` eigenpairs: the cache, else a solve in this thread
    (small meshes) or in a child process (see the module docstring).

    Attributes
    ----------
    k : int
    threads : int or None
        At most this many BLAS threads in the child process (None: all); see
        :data:`PAIR_THREADS`.
    in_subprocess : bool
        The solve runs in a child process.
    process : multiprocessing.Process or None
        That child, once started.
    """

    def __init__(self, label: str, mesh, k: int, cache=True, slot: Optional[int] = None,
                 parent: Optional[QObject] = None, threads: Optional[int] = None):
        super().__init__(label, JobKind.SPECTRUM, slot, mesh.hash, parent)
        self._mesh, self.k, self._cache = mesh, int(k), cache
        self.threads = threads
        self.in_subprocess = False
        self.process = None

    def _release(self) -> None:
        self._mesh = None

    def _body(self):
        mesh, k, cache = self._mesh, self.k, self._cache
        self._report(0.0, "looking in the spectrum cache")
        cached = _cached_spectrum(mesh, k, cache)
        if cached is not None:
            return "succeeded", cached
        if self._cancel.is_set():
            return "cancelled", None
        if mesh.n_vertices > SUBPROCESS_MIN_VERTICES:
            self.in_subprocess = True

            def started(process):
                self.process = process

            return _run_process(mesh, k, cache, self._report, self._cancel, self.label, started,
                                self._warn, self.threads)
        return _run_work(lambda p, c: compute_spectrum(mesh, k, cache=cache, progress=p,
                                                       cancel=c),
                         self._report, self.is_cancelled, self.label)


#: BLAS threads of each solver process when two spectra are computed at once (the usual
#: pair). On two cores, two one-thread processes side by side finish first (bench_spectrum
#: --pair, quiet, a closed and a cut-open torus, k = 300: 20k: 4.3 s against 5.7 s for two
#: two-thread processes at once and 6.1 s one after the other; 50k: 9.5 s against 11.0 and
#: 13.1 s): the solver keeps two cores busy only part of the time, and two processes fill
#: each other's gaps without two threads' waiting on each other.
PAIR_THREADS = 1


def spectrum_job(mesh, k: int, label: str, cache=True, slot: Optional[int] = None,
                 parent: Optional[QObject] = None, threads: Optional[int] = None) -> SpectrumJob:
    """The spectrum of ``mesh`` with ``k`` eigenpairs (a child process with at most
    ``threads`` BLAS threads). Result: :class:`~wksviewer.core.Spectrum`."""
    return SpectrumJob(label, mesh, k, cache, slot, parent, threads)


# ---------------------------------------------------------------- any work in a child process

#: Seconds a :class:`ProcessJob`'s child has to stop by itself after Cancel.
CANCEL_GRACE = 3.0


class ProcessJob(Job):
    """Runs ``target(channel, *args)`` in a ``spawn``-ed child process: work that holds the
    GIL for long stretches or renders with its own OpenGL context off screen (the paper's
    figures), which a thread of the GUI process must not do.

    ``target(channel, stop, *args)`` (importable without Qt, its arguments picklable) puts on
    ``channel`` ``("progress", fraction, message)`` and ``("warning", text)`` while it works,
    then one of ``("done", result)``, ``("cancelled",)`` or ``("error", text)`` (plain words).
    Cancel sets the event ``stop`` (the child's cancel: it stops between steps, its outputs
    whole); a child still busy :data:`CANCEL_GRACE` seconds later is terminated, and unwinds
    (:mod:`._child`: a file it was writing atomically leaves no temporary behind). A child that
    dies without a word fails the job with its exit code.
    """

    def __init__(self, label: str, target: Callable, args: tuple = (),
                 kind: JobKind = JobKind.OTHER, parent: Optional[QObject] = None):
        super().__init__(label, kind, parent=parent)
        self._target, self._args = target, tuple(args)
        self.process = None

    def _release(self) -> None:
        self._target, self._args = None, ()

    def _body(self):
        from ._child import run_child

        context = multiprocessing.get_context("spawn")
        channel, stop = context.Queue(), context.Event()
        try:
            process = context.Process(target=run_child,
                                      args=(self._target, channel, stop, *self._args),
                                      name=f"wksviewer {self.label}", daemon=True)
            process.start()
        except BaseException as exc:  # noqa: BLE001
            return "failed", plain_error(exc, self.label)
        self.process = process
        return _follow(process, channel, self._cancel, self.label, self._report, self._warn,
                       lambda message: ("succeeded", message[1]),
                       "the process stopped (exit code {code})", stop=stop)


# ---------------------------------------------------------------- descriptors

class DescriptorRunner:
    """Computes the session's descriptors for a parameter change in a thread: the session's
    :attr:`~wksviewer.app.session.Session.descriptor_runner`. At most one computation runs;
    requests that come meanwhile replace each other, and only the latest is computed next (a
    drag of σ never queues stale work). Results go back through
    :meth:`~wksviewer.app.session.Session.receive_descriptors`, which also drops a result
    that a newer request made stale.
    """

    def __init__(self, session, parent: Optional[QObject] = None):
        self.session = session
        self.parent = parent
        self.job: Optional[Job] = None
        self._running = None
        self._latest = None
        session.descriptor_runner = self.ask

    def ask(self, request) -> None:
        self._latest = request
        if self.job is None:
            self._start(request)

    def _start(self, request) -> None:
        self._running = request
        job = ThreadJob("descriptors", lambda progress, cancel: request.compute(),
                        JobKind.DESCRIPTORS, parent=self.parent)
        job.succeeded.connect(lambda descriptors: self.session.receive_descriptors(
            request, descriptors))
        job.failed.connect(lambda message: self._failed(request, message))
        job.finished.connect(self._finished)
        self.job = job
        job.start()

    def _failed(self, request, message: str) -> None:
        self.session.receive_descriptors(request, None, f"no descriptors: {message}")

    def _finished(self) -> None:
        done, self.job = self.job, None
        if done is not None:
            done.deleteLater()
        if self._latest is not None and self._latest is not self._running:
            self._start(self._latest)
        else:
            self._latest = self._running = None

    def wait(self, timeout: float = 30.0) -> bool:
        """Block until no computation runs (for scripts and tests)."""
        job = self.job
        return True if job is None else job.wait(timeout)


# ---------------------------------------------------------------- compiled kernels

def warm_kernels() -> threading.Thread:
    """Load the distance kernels (numba, cached on disk; compiled on a fresh install) in a
    background thread; until they are in, distances are computed with numpy (the window
    calls :func:`~wksviewer.core.distance.defer_kernels` as it opens, and this once the
    first distances are on screen: numba's import and load, half a second of the GIL, and on
    a fresh install seconds of compiling, then do not delay the first pick)."""
    from ..core.distance import load_kernels_in_background

    return load_kernels_in_background()
