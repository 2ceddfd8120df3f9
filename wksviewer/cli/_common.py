"""What the commands share: the user-error type, the progress bar, the spectrum options, loading
spectra, and checks of output paths. Command modules import this; it imports no command."""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Optional

from ..core.progress import step_of

__all__ = ["CommandError", "TextProgress", "add_spectrum_arguments", "check_spectrum_options",
           "add_margin_argument", "margin_of", "check_range", "load_spectra", "output_path",
           "write_output", "write_outputs", "K_RANGE"]

#: --k: the eigenpairs a command may ask for (fewer are computed where a mesh has fewer).
K_RANGE = (1, 10000)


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
            # a log (no terminal) gets a line per tenth and per new step (the steps below
            # 10 %, ordering, factorizing, were not said at all); a terminal every change
            if message == self._last[1] or not self._tty and step_of(message) == step_of(
                    self._last[1]):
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


def _margin_value(text: str):
    """``--margin``: a number of σ, or a reading by name (core.signatures.MARGIN_NAMES)."""
    import argparse

    from ..core.signatures import MARGIN_NAMES

    named = MARGIN_NAMES.get(text.strip().lower())
    if named is not None:
        return named
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number of σ or one of {', '.join(MARGIN_NAMES)}, got {text!r}") from None


def add_margin_argument(p) -> None:
    """``--margin``: where the WKS energy grid ends, shared by the commands that make one.
    The default (None) is the core's :data:`~wksviewer.core.signatures.MARGIN`
    (:func:`margin_of`); the core is imported only when the option is parsed."""
    p.add_argument("--margin", type=_margin_value, default=None,
                   metavar="σ|whole-range|paper-text",
                   help="ends of the WKS energy grid from log E_1 and log E_N, in σ: "
                   "'whole-range' = 0, the default (M energies at the cell centres of all of "
                   "[log E_1, log E_N], σ = 7δ: the span of the authors' public code), "
                   "'paper-text' = 2 (log E_1 + 2σ to log E_N − 2σ, as the paper's Sec. 2.3 "
                   "writes), or any number from 0 to 10")


def margin_of(args) -> float:
    """The ``--margin`` of :func:`add_margin_argument` as a number (the core's default when
    not given), range-checked."""
    from ..core.signatures import MARGIN, MARGIN_RANGE

    margin = MARGIN if args.margin is None else float(args.margin)
    check_range("--margin", margin, *MARGIN_RANGE)
    return margin


def check_range(option: str, value, low, high, what: str = "a number") -> None:
    """A :class:`CommandError` that names the option and its allowed range unless
    low ≤ value ≤ high (NaN and ∞ never are)."""
    if not low <= value <= high:
        raise CommandError(f"{option} must be {what} from {low:g} to {high:g}, got {value}")


def check_spectrum_options(args) -> None:
    """Range-check the options of :func:`add_spectrum_arguments` before any work."""
    from ..core.signatures import N_ENERGIES_RANGE, SIGMA_STEPS_RANGE

    check_range("--k", args.k, *K_RANGE, what="an integer")
    check_range("--energies", args.energies, *N_ENERGIES_RANGE, what="an integer")
    check_range("--variance", args.variance, *SIGMA_STEPS_RANGE)


def load_spectra(paths, k, laplacian="auto", solver="auto", cache=True, quiet=False):
    """Load meshes and compute their spectra with a progress bar each (shared by commands)."""
    from ..core import compute_spectrum, load_mesh

    meshes, spectra = [], []
    for path in paths:
        mesh = load_mesh(path)
        for note in mesh.notes:
            print(f"wksviewer: {path}: {note}", file=sys.stderr)
        used = int(mesh.used_vertices.sum())
        most = used - mesh.topology.n_components - 1
        if k > most:
            print(f"wksviewer: {path}: --k {k}: the mesh has {used} vertices on faces in "
                  f"{mesh.topology.n_components} component(s), so at most {max(most, 0)} "
                  "non-zero eigenpairs; computing those", file=sys.stderr)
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


def output_path(path, option: str, inputs=(), others=(), suffix: str = "") -> Optional[Path]:
    """An output the command may write, checked before any work (None stays None).

    Refused with a :class:`CommandError` (see :func:`wksviewer.core.files.check_output`): an
    output that is one of ``inputs`` by path, symbolic link or hard link, a folder, a device or
    other non-regular file, a missing or read-only folder, and one that is the same file as
    another output of the command (``others``). With ``suffix``, a path that does not end in it
    gets it added (after the path as given has passed the same checks).
    """
    from ..core.files import OutputError, check_output, same_file

    if path is None:
        return None
    if suffix and not str(path).endswith(suffix):
        # the path as given must not be a folder or a device either (``-o DIR`` would have
        # written DIR.npz, ``-o /dev/full`` /dev/full.npz)
        output_path(path, option, inputs, others)
        path = Path(str(path) + suffix)
    try:
        path = check_output(path, [p for p in inputs if p is not None], option)
    except OutputError as exc:
        raise CommandError(str(exc)) from None
    for other in others:
        if other is not None and same_file(path, other):
            raise CommandError(f"{path}: is also the output {other}; give two files ({option})")
    return path


def write_outputs(outputs, report: bool = True) -> None:
    """Write several outputs as one (a mesh and its map, a table and its plot): ``outputs``
    are ``(path, write)`` pairs as for :func:`write_output`; each is written to a temporary
    file beside it, and only when all are written are they renamed into place, so an error or
    Ctrl-C on the way leaves every old file as it was (not a new table beside an old plot, or
    a new mesh beside its old map); with ``report``, ``wrote PATH`` for each."""
    from ..core.files import TEMPORARY_PREFIX

    staged = []
    try:
        for path, write in outputs:
            # the real suffix last: writers choose the format by it (matplotlib does)
            temporary = path.with_name(f"{TEMPORARY_PREFIX}{path.stem}.{os.getpid()}"
                                       f"{path.suffix}")
            staged.append((temporary, path))
            try:
                write(temporary)
            except OSError as exc:
                raise CommandError(f"{path}: cannot write ({exc.strerror or exc})") from None
        for temporary, path in staged:
            try:
                if path.exists():  # an old file's mode is kept, as atomic_write keeps it
                    shutil.copymode(path, temporary)
                os.replace(temporary, path)
            except OSError as exc:
                raise CommandError(f"{path}: cannot write ({exc.strerror or exc})") from None
    finally:
        for temporary, _ in staged:
            with contextlib.suppress(OSError):
                temporary.unlink()
    if report:
        for _, path in staged:
            print(f"wrote {path}", file=sys.stderr)


def write_output(path: Path, write, what: str = "", report: bool = True) -> None:
    """Call ``write(path)``, which writes ``path`` atomically; an OSError becomes one line
    (:class:`CommandError`); with ``report``, success says ``wrote PATH`` (and ``what``) on
    stderr."""
    try:
        write(path)
    except OSError as exc:
        raise CommandError(f"{path}: cannot write ({exc.strerror or exc})") from None
    if report:
        print(f"wrote {path}{': ' + what if what else ''}", file=sys.stderr)
