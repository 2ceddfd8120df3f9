"""The child side of a spectrum computed in a subprocess (imports no Qt).

SciPy's ARPACK and SuperLU hold the GIL for long stretches, so a spectrum computed in a thread
of the GUI process freezes the window. :class:`~wksviewer.app.workers.SpectrumJob` runs
:func:`spectrum_child` in a ``spawn``-ed process instead; it talks back through a queue:

``("progress", fraction, message)`` and ``("warning", text)``, then one of
``("done", Spectrum, path)`` or ``("error", text)``. Cancel terminates the process.

The eigenvectors (n × k float64, large) do not travel through the queue: unpickling them in
the parent would hold its GIL. The child saves them as ``.npy`` in a folder the parent made,
and sends the spectrum without them; the parent reads the file (numpy reads files without
holding the GIL) and removes the folder.

A solver process can also be started before any spectrum is asked for (:func:`start_standbys`,
the viewer does it first thing): :func:`standby_child` imports the solver at low priority
while the window is still importing and building itself, then waits for one request and runs
it as :func:`spectrum_child`. A standby that nobody has asked within :data:`KERNELS_AFTER`
seconds also loads the solver's numba kernels (which larger meshes use, see
:data:`~wksviewer.core.eigen.fast.KERNELS_MIN`; on a fresh install that is their compile,
seconds), so the spectra a start asks for at once (the demo's) never wait for that compile.
:func:`take_standby` hands the parent one that is still alive.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import queue as queue_module
import time
import warnings
from typing import NamedTuple, Optional

import numpy as np

from ..core.progress import step_of

EVECS_FILE = "evecs.npy"
#: How much lower than the window the solver process runs (``os.nice``).
NICENESS = 10
#: Seconds a standby solver process waits for its request before it ends.
STANDBY_SECONDS = 120.0

_lowered = False


def _lower_priority() -> None:
    """Below the window's priority, once per process (only in a process of its own: called
    in-process, it would lower its caller)."""
    global _lowered
    if not _lowered and hasattr(os, "nice") and multiprocessing.parent_process() is not None:
        os.nice(NICENESS)
        _lowered = True


def receive(light, path: str):
    """The parent's side: the spectrum ``light`` with its eigenvectors read from ``path``."""
    evecs = np.load(path, allow_pickle=False)
    return dataclasses.replace(light, evecs=evecs)


def spectrum_child(queue, mesh, k: int, cache, folder: str, threads=None) -> None:
    """Compute ``compute_spectrum(mesh, k)`` and put progress and the result on ``queue``;
    the eigenvectors go to ``folder/evecs.npy``. ``threads``: at most this many BLAS threads
    (the solver then runs its own two-thread steps in one), e.g. 1 while another spectrum is
    computed beside it."""
    try:
        # below the window's priority: rotation and picks stay smooth while this computes
        _lower_priority()
        from threadpoolctl import threadpool_limits

        from ..core import compute_spectrum

        last = [0.0, -1.0, ""]

        def progress(fraction: float, message: str = "") -> None:
            now = time.monotonic()
            # a few messages a second is all a progress bar needs, but a new step is always
            # said: the parent shows the last one with the seconds it has been going (a
            # dropped "factorizing" left "ordering" on show through the factorization)
            step = step_of(message)
            if (now - last[0] >= 0.1 or fraction >= 1.0 or fraction - last[1] >= 0.05
                    or step != last[2]):
                last[:] = now, fraction, step
                queue.put(("progress", float(fraction), str(message)))

        def relay(message, category, filename, lineno, file=None, line=None):
            queue.put(("warning", f"{category.__name__}: {message}"))

        # the filters stay Python's (library deprecations stay quiet); this process does
        # nothing else, so swapping the hook upsets no other thread
        with warnings.catch_warnings():
            warnings.showwarning = relay
            with threadpool_limits(threads):  # (None: no limit)
                spectrum = compute_spectrum(mesh, k, cache=cache, progress=progress)
        path = os.path.join(folder, EVECS_FILE)
        np.save(path, spectrum.evecs)
        queue.put(("done", dataclasses.replace(spectrum, evecs=np.zeros((0, 0))), path))
    except BaseException as exc:  # noqa: BLE001 - the parent turns it into plain words
        queue.put(("error", f"{type(exc).__name__}: {exc}" if not str(exc) else str(exc)))


# ---------------------------------------------------------------- solver processes on standby

class Standby(NamedTuple):
    """A started solver process: its ``requests`` queue takes one ``(mesh, k, cache, folder,
    threads)``; it answers on ``channel`` as :func:`spectrum_child` does; its ``events`` are
    (ready, warmed), see :func:`standby_child` (kept here too: the child unpickles them after
    this process made them)."""

    process: multiprocessing.Process
    requests: multiprocessing.Queue
    channel: multiprocessing.Queue
    events: tuple


_standbys: list = []


def _warm_up(kernels: bool = False) -> None:
    """Load what a solve needs by solving a small mesh with the fast solver: the solver's
    modules, and with ``kernels`` its numba kernels too (from numba's cache, or compiled)."""
    from ..core.eigen import solve_lowest
    from ..core.laplacian import build_operators
    from ..core.shapes import icosphere

    operators = build_operators(icosphere(4), "cotan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        solve_lowest(operators.stiffness, operators.mass / operators.mass.sum(), 40,
                     solver="fast", solver_options={"kernels": kernels})


#: Seconds a standby waits for a request before it loads the solver's numba kernels.
KERNELS_AFTER = 10.0


def standby_child(requests, channel, before, events,
                  timeout: float = STANDBY_SECONDS,
                  kernels_after: float = KERNELS_AFTER) -> None:
    """At low priority: warm up (:func:`_warm_up`), then run the one request that comes
    within ``timeout`` seconds (None on the queue, or none in time: end).

    ``events`` are this standby's (ready, warmed), ``before`` those of the standby started
    just before it (None for the first): the warm-ups run one after the other (the window, starting on
    the other core, is slower by a third of a second with two at once beside it), and so do
    the kernels' loads (on a fresh install the first compiles them into numba's cache, the
    next only loads them: two compiles at once would take twice the CPU). A request that
    comes while this standby waits for the one before it runs at once, without a warm-up
    (someone waits for it now; its solve imports what the warm-up would have). ``ready`` is
    set after the warm-up (or instead of it). A request that comes within ``kernels_after``
    seconds runs at once; otherwise the standby first loads the numba kernels. ``warmed`` is
    set once this standby will not load them any more (loaded, or a request taken)."""
    _lower_priority()
    ready, warmed = events
    started = time.monotonic()
    request = _NOTHING
    if before is not None:
        request = _wait_for(before[0], requests, timeout)
    if request is _NOTHING:
        try:
            _warm_up()
        except Exception:  # noqa: BLE001 - a failed warm-up only costs the request its imports
            pass
        ready.set()
        try:
            request = requests.get(
                timeout=max(0.0, kernels_after - (time.monotonic() - started)))
        except queue_module.Empty:
            if before is not None:
                before[1].wait(timeout)
            try:
                _warm_up(kernels=True)
            except Exception:  # noqa: BLE001 - the request loads them otherwise
                pass
            warmed.set()
            try:
                request = requests.get(timeout=max(0.0, timeout - (time.monotonic() - started)))
            except queue_module.Empty:
                return
    ready.set()  # (taken a request: this standby warms up and compiles nothing more)
    warmed.set()
    if request is not None:
        spectrum_child(channel, *request)


#: What :func:`_wait_for` returns when no request came.
_NOTHING = object()


def _wait_for(event, requests, timeout: float):
    """Wait until ``event`` is set; a request that comes first ends the wait and is returned
    (else :data:`_NOTHING`)."""
    deadline = time.monotonic() + timeout
    while not event.wait(0.05):
        try:
            return requests.get_nowait()
        except queue_module.Empty:
            if time.monotonic() > deadline:
                break
    return _NOTHING


def start_standbys(count: int) -> None:
    """Start ``count`` solver processes on standby (as many as are not already waiting)."""
    context = multiprocessing.get_context("spawn")
    alive = [s for s in _standbys if s.process.is_alive()]
    _standbys[:] = alive
    before = alive[-1].events if alive else None
    for _ in range(count - len(alive)):
        requests, channel = context.Queue(), context.Queue()
        events = (context.Event(), context.Event())
        process = context.Process(target=standby_child,
                                  args=(requests, channel, before, events),
                                  name="wksviewer solver on standby", daemon=True)
        process.start()
        _standbys.append(Standby(process, requests, channel, events))
        before = events


def take_standby() -> Optional[Standby]:
    """A standby process still waiting (it is then the caller's), or None."""
    while _standbys:
        standby = _standbys.pop(0)
        if standby.process.is_alive():
            return standby
    return None


def stop_standbys() -> None:
    """End the standby processes nobody took."""
    while _standbys:
        standby = _standbys.pop()
        standby.requests.put(None)
        standby.process.join(1)
        if standby.process.is_alive():
            standby.process.terminate()
