"""The child side of a spectrum computed in a subprocess (imports no Qt).

SciPy's ARPACK and SuperLU hold the GIL for long stretches (31 s without a single Python
thread switch on a 50k-vertex mesh, measured with a heartbeat), so a spectrum computed in a
thread of the GUI process freezes the window. :class:`~wksviewer.app.workers.ProcessJob`
runs :func:`spectrum_child` in a ``spawn``-ed process instead; it talks back through a queue:

``("progress", fraction, message)``, then one of ``("done", Spectrum)`` or ``("error", text)``.
Cancel terminates the process.
"""

from __future__ import annotations

import time


def spectrum_child(queue, mesh, k: int, cache) -> None:
    """Compute ``compute_spectrum(mesh, k)`` and put progress and the result on ``queue``."""
    try:
        from ..core import compute_spectrum

        last = [0.0, -1.0]

        def progress(fraction: float, message: str = "") -> None:
            now = time.monotonic()
            # a few messages a second is all a progress bar needs
            if now - last[0] >= 0.1 or fraction >= 1.0 or fraction - last[1] >= 0.05:
                last[0], last[1] = now, fraction
                queue.put(("progress", float(fraction), str(message)))

        spectrum = compute_spectrum(mesh, k, cache=cache, progress=progress)
        queue.put(("done", spectrum))
    except BaseException as exc:  # noqa: BLE001 - the parent turns it into plain words
        queue.put(("error", f"{type(exc).__name__}: {exc}" if not str(exc) else str(exc)))
