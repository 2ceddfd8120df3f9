"""What every perturbation shares: the result type, argument checks, and small mesh surgery
(sub-meshes that keep the map, debris removal, neighbourhoods)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Optional

import numpy as np

from ..mesh import Mesh, mesh_from_arrays

if TYPE_CHECKING:  # SciPy loads where it is used (see core/mesh.py)
    import scipy.sparse as sp

__all__ = ["STRENGTHS", "PerturbError", "Perturbation", "Kind", "check_arguments", "result_name",
           "submesh", "drop_fragments", "face_components", "neighbours_within"]

STRENGTHS = (1, 2, 3, 4, 5)
#: Fragments of fewer faces than this that a cut leaves behind are dropped with the cut.
MIN_FRAGMENT_FACES = 10


class PerturbError(ValueError):
    """A transformation that cannot be made on this mesh (the message says why)."""


@dataclass(frozen=True, eq=False)
class Perturbation:
    """A perturbed mesh and where its vertices came from.

    Attributes
    ----------
    mesh : Mesh
        The new mesh.
    ground_truth : (n_new,) int64
        For each vertex of ``mesh``, the source vertex it came from, or −1 where none.
    kind : str
    strength : int
        1 (mildest) to 5 (strongest).
    seed : int
    summary : str
        What was done, in words for the user (e.g. "removed 6 disks, 5.8 % of the area").
    """

    mesh: Mesh
    ground_truth: np.ndarray
    kind: str
    strength: int
    seed: int
    summary: str


@dataclass(frozen=True)
class Kind:
    """One transformation class: its name, what it means, and its function (None: not generated)."""

    name: str
    title: str
    meaning: str
    levels: str
    function: Optional[Callable] = None


def neighbours_within(graph: sp.csr_matrix, vertex: int, rings: int) -> np.ndarray:
    """Vertices at most ``rings`` edges from ``vertex`` (itself included)."""
    reached = np.array([vertex])
    frontier = reached
    for _ in range(rings):
        nxt = np.unique(np.concatenate([graph.indices[graph.indptr[v]:graph.indptr[v + 1]]
                                        for v in frontier]))
        frontier = np.setdiff1d(nxt, reached)
        reached = np.union1d(reached, frontier)
    return reached


def submesh(vertices: np.ndarray, faces: np.ndarray, source_index: np.ndarray, name: str,
             notes: tuple = ()) -> tuple[Mesh, np.ndarray]:
    """Keep only the vertices that ``faces`` use, renumbered in their old order.

    ``source_index[i]`` is the source vertex of current vertex ``i``; the returned map is the
    same for the kept vertices.
    """
    faces = np.asarray(faces, dtype=np.int64)
    mesh = mesh_from_arrays(vertices, faces, name=name, notes=notes)  # drops degenerate faces
    keep = np.flatnonzero(mesh.used_vertices)
    renumber = np.full(mesh.n_vertices, -1, dtype=np.int64)
    renumber[keep] = np.arange(keep.size)
    compact = Mesh(mesh.vertices[keep], renumber[mesh.faces], name=name,
                   notes=tuple(n for n in mesh.notes if "belong to no face" not in n))
    return compact, np.asarray(source_index, dtype=np.int64)[keep]


def drop_fragments(faces: np.ndarray, kept: np.ndarray, n: int,
                    source_component_faces: np.ndarray, face_component: np.ndarray) -> np.ndarray:
    """Remove tiny face islands that a cut separated from a larger part.

    ``kept`` is the (m,) bool mask of source faces that survive. A surviving component of
    fewer than MIN_FRAGMENT_FACES faces is dropped when its source component was bigger (it
    is debris of the cut, not a small part the source already had).
    """
    index = np.flatnonzero(kept)
    sub = faces[index]
    if sub.size == 0:
        return kept
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    graph = sp.coo_matrix((np.ones(2 * len(sub)),
                           (sub[:, :2].ravel(), sub[:, 1:].ravel())), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    face_label = labels[sub[:, 0]]
    _, inverse, counts = np.unique(face_label, return_inverse=True, return_counts=True)
    small = counts[inverse] < MIN_FRAGMENT_FACES
    debris = small & (source_component_faces[face_component[index]] >= MIN_FRAGMENT_FACES)
    kept = kept.copy()
    kept[index[debris]] = False
    return kept


def face_components(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(m,) component of each face and (c,) faces per component."""
    component = mesh.topology.component
    face_component = component[mesh.faces[:, 0]]
    return face_component, np.bincount(face_component)


def check_arguments(mesh: Mesh, strength: int, seed: int) -> int:
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
    if isinstance(strength, bool) or int(strength) != strength or strength not in STRENGTHS:
        raise ValueError(f"strength must be an integer from 1 to 5, got {strength!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(strength) - 1


def result_name(mesh: Mesh, kind: str, strength: int) -> str:
    stem = mesh.name.rsplit(".", 1)[0] if "." in mesh.name else mesh.name
    return f"{stem} {kind} {strength}"
