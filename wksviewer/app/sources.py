"""Where a slot's mesh comes from, and reading it (no Qt).

Every way into a slot — File → Open, drag and drop, Open Recent, the command line, File →
Examples, the Perturb dock — names a source and hands it to the window's one
``put_mesh(slot, source)``, which reads it in the background with :func:`load_source` and then
puts the mesh into the session and starts its spectrum:

* :class:`FileSource`: a mesh file.
* :class:`ShapeSource`: a mesh made in code (the examples).
* :class:`PerturbationSource`: a perturbed copy of a mesh, made here (kind, strength, seed) or
  read from a file written by ``wksviewer perturb`` with its ground truth beside it.

A slot remembers its source, so Reload reads it again.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Union

from ..core.correspondence import Correspondence, ground_truth_path
from ..core.mesh import Mesh
from ..core.meshio import load_mesh
from ..core.perturb import PERTURBATIONS, Perturbation, perturb

__all__ = ["FileSource", "ShapeSource", "PerturbationSource", "MeshSource", "Loaded",
           "load_source", "FROM_FILE"]

#: The ``kind`` of a perturbed copy read from files (``wksviewer perturb`` output).
FROM_FILE = "file"


@dataclass(frozen=True)
class FileSource:
    """A mesh file."""

    path: str

    @property
    def label(self) -> str:
        return f"reading {Path(self.path).name}"


@dataclass(frozen=True, eq=False)
class ShapeSource:
    """A mesh made in code."""

    mesh: Mesh

    @property
    def path(self) -> None:
        return None

    @property
    def label(self) -> str:
        return self.mesh.name


@dataclass(frozen=True, eq=False)
class PerturbationSource:
    """A perturbed copy of ``source``: made by ``perturb(source, kind, strength, seed)``, or,
    with ``path``, read from that file and its ground truth (``truth_path``, by default
    ``OUT.gt.txt`` beside ``OUT.ply``)."""

    source: Mesh
    kind: str = FROM_FILE
    strength: int = 0
    seed: int = 0
    path: Optional[str] = None
    truth_path: Optional[str] = None

    @property
    def label(self) -> str:
        if self.path is not None:
            return f"reading {Path(self.path).name} and its ground truth"
        return f"{PERTURBATIONS[self.kind].title}, strength {self.strength}"


MeshSource = Union[FileSource, ShapeSource, PerturbationSource]


@dataclass(frozen=True, eq=False)
class Loaded:
    """What a source gave: the mesh, and for a perturbation its result (ground truth included)
    and the mesh it was made from."""

    source: MeshSource
    mesh: Mesh
    perturbation: Optional[Perturbation] = None


def load_source(source: MeshSource, progress=None, cancel=None) -> Loaded:
    """Read or make the mesh of ``source`` (the work of the window's load job).

    Raises
    ------
    MeshError, CorrespondenceError, ValueError
        With a message that names the file (or the perturbation) and the problem.
    """
    report = progress or (lambda *_: None)
    if isinstance(source, ShapeSource):
        return Loaded(source, source.mesh)
    if isinstance(source, FileSource):
        report(0.0, "reading")
        mesh = load_mesh(source.path)
        report(1.0, f"{mesh.n_vertices} vertices")
        return Loaded(source, mesh)
    if isinstance(source, PerturbationSource):
        if source.path is None:
            result = perturb(source.source, source.kind, source.strength, source.seed,
                             progress=progress, cancel=cancel)
            return Loaded(source, result.mesh, result)
        report(0.0, "reading")
        truth_path = source.truth_path or ground_truth_path(source.path)
        mesh = load_mesh(source.path)
        truth = Correspondence.read(truth_path, source.source.n_vertices,
                                    mesh.n_vertices).source_of_target
        result = Perturbation(mesh, truth, FROM_FILE, 0, 0, f"read with {Path(truth_path).name}")
        return Loaded(source, mesh, result)
    raise TypeError(f"not a mesh source: {source!r}")
