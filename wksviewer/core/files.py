"""Writing outputs safely: into a temporary file in the same folder, renamed into place, and never
over one of the command's inputs.

An interrupted write (Ctrl-C, a full disk, an exception in the writer) leaves the earlier file
at that path untouched and no temporary file behind; a ``kill -9`` can leave a temporary file,
named ``.tmp-*`` beside the output (the spectrum cache removes its own stale ones). An output
that is an input under another name (the same path, a symbolic link to it, or a hard link: the
same device and inode) is refused before any work.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path
from typing import Callable, Iterable, Iterator, Optional

from .progress import CancelFn, check_cancel

__all__ = ["OutputError", "TEMPORARY_PREFIX", "atomic_write", "write_atomic", "check_output",
           "same_file"]

#: Temporary files start with this, so that a leftover one is recognisable.
TEMPORARY_PREFIX = ".tmp-"


class OutputError(ValueError):
    """An output path that cannot or must not be written. The message names the path."""


def same_file(a, b) -> bool:
    """Whether two paths name one file: the same path once links are resolved, or (both
    existing) the same device and inode, which is what a hard link shares."""
    a, b = Path(a), Path(b)
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()


def check_output(path, inputs: Iterable = (), label: Optional[str] = None) -> Path:
    """Refuse an output path before any work is done.

    Refused: an output that is one of ``inputs`` (by path, symbolic link or hard link), a
    folder, an existing file that is not a regular file (a device, a FIFO), and a path whose
    folder does not exist or cannot be written. ``label`` (e.g. the option, ``--csv``) is
    added to the message.

    Returns
    -------
    Path
        ``path`` as given.

    Raises
    ------
    OutputError
    """
    path = Path(path)
    where = f" ({label})" if label else ""
    for source in inputs:
        if source is not None and same_file(path, source):
            raise OutputError(f"{path}: is the input {source}; refusing to overwrite it{where}")
    if path.is_dir():
        raise OutputError(f"{path}: is a folder; give a file name{where}")
    if path.exists() or path.is_symlink():
        try:
            mode = path.stat().st_mode
        except OSError as exc:
            raise OutputError(f"{path}: cannot be written ({exc.strerror or exc}){where}") from None
        if not stat.S_ISREG(mode):
            raise OutputError(f"{path}: is not a regular file; refusing to replace it{where}")
    folder = path.parent
    if not folder.is_dir():
        raise OutputError(f"{path}: the folder {folder} does not exist{where}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{path}: the folder {folder} is not writable{where}")
    return path


def _permissions(path: Path) -> int:
    """The mode the new file gets: the old file's, or what the umask allows for a new one."""
    try:
        return stat.S_IMODE(path.stat().st_mode)
    except OSError:
        return 0o666 & ~_umask()


def _umask() -> int:
    """The process's umask, read without changing it where the system says it (Linux's
    /proc/self/status): setting it to read it, as os.umask must, would for that instant give
    files that other threads of the app create the wrong mode."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_write(path, mode: str = "wb", cancel: Optional[CancelFn] = None,
                 **open_arguments) -> Iterator:
    """``with atomic_write(path) as handle:`` write to ``handle``; at the end of the block the
    file replaces ``path`` in one rename. An exception (or Ctrl-C) inside the block removes the
    temporary file and leaves ``path`` as it was, and so does a ``cancel`` that is true at the
    end of the block (:class:`~wksviewer.core.progress.Cancelled` is raised): a cancel asked
    while the last part was written still leaves the old file."""
    path = Path(path)
    target = path.resolve() if path.is_symlink() else path
    handle, temporary = tempfile.mkstemp(dir=target.parent, prefix=TEMPORARY_PREFIX + target.name + ".")
    try:
        with os.fdopen(handle, mode, **open_arguments) as out:
            yield out
            check_cancel(cancel)
            out.flush()
            os.fsync(out.fileno())
        os.chmod(temporary, _permissions(target))
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def write_atomic(path, write: Callable, mode: str = "wb", **open_arguments) -> None:
    """Call ``write(handle)`` inside :func:`atomic_write`."""
    with atomic_write(path, mode, **open_arguments) as handle:
        write(handle)
