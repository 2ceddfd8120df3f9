"""What the commands share: the user-error type, the progress bar, the spectrum options, loading
spectra, and checks of output paths. Command modules import this; it imports no command."""

from __future__ import annotations

import sys
import time
from pathlib import Path

__all__ = ["CommandError", "TextProgress", "add_spectrum_arguments", "load_spectra",
           "writable_output"]


class CommandError(Exception):
    """A user error: printed as one line, exit status 2."""


class TextProgress:
    """A progress bar on stderr for the ``progress(fraction, message)`` protocol."""

    def __init__(self, label: str, stream=None, width: int = 30):
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self._last = (-1, "")
        self._tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._start = time.perf_counter()

    def __call__(self, fraction: float, message: str = "") -> None:
        percent = int(round(100 * min(max(fraction, 0.0), 1.0)))
        step = 1 if self._tty else 10
        if percent // step == self._last[0] // step and (self._tty or percent < 100):
            if not self._tty or message == self._last[1]:
                return
        self._last = (percent, message)
        filled = int(self.width * percent / 100)
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = time.perf_counter() - self._start
        line = f"{self.label} [{bar}] {percent:3d}% {elapsed:5.1f}s {message}"
        if self._tty:
            self.stream.write("\r" + line[:110].ljust(110))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def done(self, message: str = "done") -> None:
        self(1.0, message)
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()


def add_spectrum_arguments(p) -> None:
    """The options every command that computes spectra and descriptors shares."""
    p.add_argument("--k", type=int, default=300, help="number of eigenpairs (default 300)")
    p.add_argument("--energies", type=int, default=100,
                   help="number of energies or times (default 100)")
    p.add_argument("--variance", type=float, default=7.0,
                   help="σ as a multiple of the energy step δ (default 7)")
    p.add_argument("--laplacian", choices=("auto", "cotan", "robust"), default="auto")
    p.add_argument("--solver", default="auto", help="eigensolver (default auto)")
    p.add_argument("--no-cache", action="store_true",
                   help="do not read or write the spectrum cache")


def load_spectra(paths, k, laplacian="auto", solver="auto", cache=True, quiet=False):
    """Load meshes and compute their spectra with a progress bar each (shared by commands)."""
    from ..core import compute_spectrum, load_mesh

    meshes, spectra = [], []
    for path in paths:
        mesh = load_mesh(path)
        for note in mesh.notes:
            print(f"wksviewer: {path}: {note}", file=sys.stderr)
        bar = TextProgress(f"spectrum {Path(path).name}", stream=_null() if quiet else None)
        try:
            spectrum = compute_spectrum(mesh, k, laplacian=laplacian, solver=solver, cache=cache,
                                        progress=bar)
        except ValueError as exc:
            raise CommandError(f"{path}: {exc}") from None
        bar.done(f"{spectrum.k} eigenpairs")
        if not quiet:
            print(f"wksviewer: {path}: {spectrum.describe()}", file=sys.stderr)
        meshes.append(mesh)
        spectra.append(spectrum)
    return meshes, spectra


class _null:
    def write(self, _):
        pass

    def flush(self):
        pass


def writable_output(path: str | None, option: str) -> Path | None:
    """``path`` as a Path whose folder exists (None stays None), else a CommandError."""
    if path is None:
        return None
    path = Path(path)
    if not path.parent.exists():
        raise CommandError(f"{path}: the folder {path.parent} does not exist ({option})")
    return path
