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
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import time
import warnings

import numpy as np

EVECS_FILE = "evecs.npy"
#: How much lower than the window the solver process runs (``os.nice``).
NICENESS = 10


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
        # (only in a process of its own: called in-process, it would lower its caller)
        if hasattr(os, "nice") and multiprocessing.parent_process() is not None:
            os.nice(NICENESS)
        from threadpoolctl import threadpool_limits

        from ..core import compute_spectrum

        last = [0.0, -1.0]

        def progress(fraction: float, message: str = "") -> None:
            now = time.monotonic()
            # a few messages a second is all a progress bar needs
            if now - last[0] >= 0.1 or fraction >= 1.0 or fraction - last[1] >= 0.05:
                last[0], last[1] = now, fraction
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
