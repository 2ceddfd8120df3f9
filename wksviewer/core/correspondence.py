"""Ground truth between two meshes: the :class:`Correspondence` type and its file format.

The project's one convention: ``source_of_target[j]`` is the vertex of A that vertex j of B
corresponds to, −1 for none; the file holds one such integer per line, one line per vertex of B
(what ``wksviewer perturb`` writes as ``OUT.gt.txt``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from .files import atomic_write

__all__ = ["Correspondence", "CorrespondenceError", "read_ground_truth", "write_ground_truth",
           "ground_truth_path"]


class CorrespondenceError(ValueError):
    """A ground-truth (correspondence) file or map that cannot be used. The message names the
    file (and line) and the problem. The one error class for such files and maps: the reader,
    the evaluation and the viewer raise it, the command line catches it by name."""


@dataclass(frozen=True)
class Correspondence:
    """Ground truth between mesh A (reference points) and mesh B (matches).

    Attributes
    ----------
    source_of_target : (n_b,) int64
        For vertex j of B, the vertex of A it corresponds to, or −1 for none.
    n_source : int
        n_a, the number of vertices of A.
    """

    source_of_target: np.ndarray
    n_source: int
    _order: np.ndarray = field(init=False, repr=False)
    _starts: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        truth = np.asarray(self.source_of_target, np.int64).ravel()
        if truth.size and (truth.min() < -1 or truth.max() >= self.n_source):
            raise CorrespondenceError(f"indices must be −1 or in 0..{self.n_source - 1}, got "
                                      f"{truth.min()}..{truth.max()}")
        object.__setattr__(self, "source_of_target", truth)
        order = np.argsort(truth, kind="stable")
        starts = np.searchsorted(truth[order], np.arange(self.n_source + 1))
        object.__setattr__(self, "_order", order)
        object.__setattr__(self, "_starts", starts)

    @classmethod
    def identity(cls, n_a: int, n_b: int) -> "Correspondence":
        """Vertex i of A ↔ vertex i of B; both meshes must have the same vertex count."""
        if n_a != n_b:
            raise CorrespondenceError(f"the identity map needs equal vertex counts, but A has {n_a} "
                                      f"and B has {n_b}; give a ground-truth file with --gt")
        return cls(np.arange(n_b), n_a)

    @classmethod
    def read(cls, path, n_a: int, n_b: int) -> "Correspondence":
        """Read a ground-truth file: line j holds the vertex of A that vertex j of B corresponds
        to (−1: none); blank lines and ``#`` comments are ignored; exactly n_b values. See
        :func:`read_ground_truth`, which does the reading and raises :class:`CorrespondenceError`
        naming the file (and line)."""
        return cls(read_ground_truth(path, n_b, n_a), n_a)

    def targets(self, source: int) -> np.ndarray:
        """Vertices of B that correspond to vertex ``source`` of A (often one, maybe none)."""
        return self._order[self._starts[source]:self._starts[source + 1]]

    def target_of_source(self) -> np.ndarray:
        """The inverse map: (n_a,) int64, for each vertex of A a vertex of B that corresponds
        to it, −1 where none does; where several do, the lowest index."""
        inverse = np.full(self.n_source, -1, dtype=np.int64)
        valid = np.flatnonzero(self.source_of_target >= 0)
        # assign in reverse so that the lowest index wins
        inverse[self.source_of_target[valid[::-1]]] = valid[::-1]
        return inverse

    @property
    def has_target(self) -> np.ndarray:
        """(n_a,) bool: vertices of A with at least one counterpart on B."""
        return np.diff(self._starts) > 0

    @property
    def n_target(self) -> int:
        return int(self.source_of_target.shape[0])


def ground_truth_path(mesh_path) -> Path:
    """Where the map of a perturbed mesh lives: ``OUT.ply`` → ``OUT.gt.txt``."""
    mesh_path = Path(mesh_path)
    return mesh_path.with_suffix(".gt.txt")


def write_ground_truth(path, ground_truth: np.ndarray) -> None:
    """Write a map as text, one source index (or −1) per line, in the new mesh's vertex order
    (atomically: :func:`~wksviewer.core.files.atomic_write`)."""
    ground_truth = np.asarray(ground_truth)
    if ground_truth.ndim != 1 or not np.issubdtype(ground_truth.dtype, np.integer):
        raise ValueError(f"a ground-truth map is a (n,) integer array, got {ground_truth.dtype} "
                         f"{ground_truth.shape}")
    with atomic_write(path, "w", encoding="ascii", newline="\n") as out:
        out.write("".join(f"{int(i)}\n" for i in ground_truth))


def read_ground_truth(path, n_vertices: int, n_source: Optional[int] = None) -> np.ndarray:
    """Read a correspondence (ground-truth) file and check it fits its meshes.

    The project's one convention for such files, written by :func:`write_ground_truth` and read
    by ``wksviewer eval --gt``, :class:`Correspondence` and the
    viewer: line j holds the vertex of A (the source) that vertex j of B (the perturbed or
    target mesh) corresponds to, counting from 0, or −1 for none; exactly n_B lines. Blank
    lines and text after ``#`` are ignored.

    Parameters
    ----------
    path : str or Path
    n_vertices : int
        n_B, vertices of the perturbed (target) mesh: the file must have exactly this many
        indices.
    n_source : int, optional
        n_A, vertices of the source mesh: every index must be below it.

    Returns
    -------
    (n_vertices,) int64
        Source vertex of each vertex, −1 where none.

    Raises
    ------
    CorrespondenceError
        Missing or unreadable file, a line that is not an integer, the wrong number of lines,
        or an index out of range; the message names the file (and line).
    """
    path = Path(path)
    label = str(path)
    if not path.exists():
        raise CorrespondenceError(f"{label}: no such file (the ground truth of a perturbed mesh "
                                  "OUT.ply is OUT.gt.txt beside it)")
    if path.is_dir():
        raise CorrespondenceError(f"{label}: is a folder, not a ground-truth file")
    if not path.is_file():
        raise CorrespondenceError(f"{label}: is not a regular file (a pipe or a device cannot be "
                                  "read as a ground truth)")
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise CorrespondenceError(f"{label}: cannot be read ({exc.strerror or exc})") from None
    numbers, values = [], []
    for number, line in enumerate(text.splitlines(), 1):
        token = line.split("#", 1)[0].strip()  # blank lines and # comments are allowed
        if not token:
            continue
        try:
            value = int(token)
            if not -(2 ** 62) < value < 2 ** 62:
                raise ValueError
            values.append(value)
        except ValueError:
            raise CorrespondenceError(f"{label}: line {number}: {token[:40]!r} is not a vertex "
                                      "index (one integer per line, -1 for none)") from None
        numbers.append(number)
    if not values:
        raise CorrespondenceError(f"{label}: the file holds no vertex indices")
    values = np.asarray(values, dtype=np.int64)
    if values.size != n_vertices:
        raise CorrespondenceError(f"{label}: holds {values.size} indices, but the mesh has "
                                  f"{n_vertices} vertices (one line per vertex of B, in B's order, "
                               "holding its vertex on A or -1)")
    low = values < -1
    if low.any():
        first = int(np.flatnonzero(low)[0])
        raise CorrespondenceError(f"{label}: line {numbers[first]}: {values[first]} is not a vertex "
                                  "index (-1 means none; other indices count from 0)")
    if n_source is not None:
        high = values >= n_source
        if high.any():
            first = int(np.flatnonzero(high)[0])
            raise CorrespondenceError(f"{label}: line {numbers[first]}: vertex {values[first]}, but "
                                      f"the source mesh has only {n_source} vertices")
    return values
