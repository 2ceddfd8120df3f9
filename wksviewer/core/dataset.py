"""A data set: the mesh files of a folder (recursively, every format we read), files or globs,
each with its name in the set; and the one-line form of an error about one of them.

:mod:`.batch` computes a whole set (``wksviewer batch``); :mod:`.catalog` lists a folder or a
batch output for the viewer.
"""

from __future__ import annotations

import glob
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence


from .meshio import READ_FORMATS

__all__ = ["DatasetError", "MeshEntry", "find_meshes", "file_digest", "one_line_error"]


class DatasetError(ValueError):
    """An input, a manifest or a grid file that cannot be used; the message names it."""


# --- finding the meshes --------------------------------------------------------------------

@dataclass(frozen=True)
class MeshEntry:
    """One mesh file of a set.

    Attributes
    ----------
    path : Path
        Absolute path of the file.
    relative : str
        Its path relative to the set's folder, with ``/``: the name used in the manifest and
        for its outputs.
    """

    path: Path
    relative: str

    @property
    def root(self) -> Path:
        """The set's folder: what :attr:`relative` is relative to."""
        return self.path.parents[len(Path(self.relative).parts) - 1]


def _is_glob(text: str) -> bool:
    return any(c in text for c in "*?[")


def find_meshes(inputs: Sequence[str | os.PathLike]) -> list[MeshEntry]:
    """The mesh files named by ``inputs``: files, folders (searched recursively for
    :data:`~wksviewer.core.meshio.READ_FORMATS`, hidden folders skipped) and glob patterns
    (``**`` included).

    Each is named relative to the common folder of the inputs (a folder input counts as
    itself, a file as its folder). A file reached twice is listed once.

    Raises
    ------
    DatasetError
        An input that is neither, a pattern that matches nothing, or no mesh at all.
    """
    found: list[Path] = []
    roots: list[Path] = []
    for item in inputs:
        text = os.fspath(item)
        path = Path(text).absolute()
        if path.is_dir():
            roots.append(path)
            found.extend(_meshes_under(path))
        elif path.is_file():
            roots.append(path.parent)
            found.append(path)
        elif _is_glob(text):
            matches = sorted(Path(m).absolute() for m in glob.glob(text, recursive=True))
            files = [m for m in matches if m.is_file() and m.suffix.lower() in READ_FORMATS]
            if not files:
                raise DatasetError(f"{text}: matches no mesh file")
            roots.extend(f.parent for f in files)
            found.extend(files)
        else:
            raise DatasetError(f"{text}: no such file or folder")
    if not found:
        raise DatasetError(f"{', '.join(map(os.fspath, inputs))}: no mesh files "
                           f"({', '.join(READ_FORMATS)}) found")
    root = Path(os.path.commonpath([str(r) for r in roots]))
    entries, seen = [], set()
    for path in found:
        key = os.path.realpath(path)
        if key in seen:
            continue
        seen.add(key)
        entries.append(MeshEntry(path, path.relative_to(root).as_posix()))
    return sorted(entries, key=lambda e: e.relative)


def _meshes_under(folder: Path) -> list[Path]:
    files = []
    for directory, subfolders, names in os.walk(folder):
        subfolders[:] = sorted(d for d in subfolders if not d.startswith("."))
        files.extend(Path(directory) / n for n in sorted(names)
                     if not n.startswith(".") and Path(n).suffix.lower() in READ_FORMATS)
    return files


def file_digest(path: Path) -> str:
    """sha256 of the file's bytes (whether a file changed since a manifest row was written)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()



def one_line_error(exc: BaseException, path: str) -> str:
    """The error as one line that names the file (a MeshError already does)."""
    text = " ".join(str(exc).split())
    if not isinstance(exc, ValueError):
        text = f"{type(exc).__name__}: {text}"
    return text if text.startswith(path) else f"{path}: {text}"
