"""The triangle mesh: an immutable :class:`Mesh` whose derived quantities (edges, areas, mass,
normals, topology, the edge graph) are computed once and cached, and validating arrays into one.

The one rule that matters here: vertex indices stay those of the file. Correspondences
between poses (vertex i of one file is vertex i of the other) depend on it, so nothing here
merges, drops or reorders vertices. Faces are triangulated and degenerate faces removed;
vertices that no face uses are kept (with zero mass) and reported.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

# SciPy loads where a sparse matrix is first made, not when this module is imported (0.3 s of
# the viewer's start, which reads its spectra from the cache and needs none)
if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["Mesh", "MeshError", "mesh_from_arrays", "Topology", "unique_edges", "face_areas",
           "lumped_mass"]


class MeshError(ValueError):
    """A file that cannot be used as a triangle mesh. The message names the file and the problem."""


@dataclass(frozen=True, eq=False)
class Mesh:
    """An immutable triangle mesh.

    Attributes
    ----------
    vertices : (n, 3) float64
        Vertex positions in the file's units and order.
    faces : (m, 3) int64
        Triangles indexing ``vertices``; degenerate triangles are already removed.
    name : str
        A short display name (the file name for loaded meshes).
    notes : tuple of str
        What loading did to the data (triangulation, removed faces, unused vertices).
    source : str or None
        The path the mesh was read from.
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = "mesh"
    notes: tuple[str, ...] = ()
    source: str | None = None
    _hash: str = field(default="", repr=False)

    def __post_init__(self):
        vertices = np.ascontiguousarray(self.vertices, dtype=np.float64)
        faces = np.ascontiguousarray(self.faces, dtype=np.int64)
        vertices.setflags(write=False)
        faces.setflags(write=False)
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)
        digest = hashlib.sha256()
        digest.update(np.asarray(vertices.shape, np.int64).tobytes())
        digest.update(vertices.tobytes())
        digest.update(np.asarray(faces.shape, np.int64).tobytes())
        digest.update(faces.tobytes())
        object.__setattr__(self, "_hash", digest.hexdigest())

    @property
    def hash(self) -> str:
        """Content hash (sha256 of vertices and faces): the key of the spectrum cache."""
        return self._hash

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @cached_property
    def used_vertices(self) -> np.ndarray:
        """(n,) bool, read-only: True for vertices that belong to at least one face."""
        used = np.zeros(self.n_vertices, dtype=bool)
        used[self.faces.ravel()] = True
        return _frozen(used)

    def face_areas(self) -> np.ndarray:
        """(m,) float64 triangle areas (read-only)."""
        return self._face_areas

    @cached_property
    def _face_areas(self) -> np.ndarray:
        return _frozen(face_areas(self.vertices, self.faces))

    def area(self) -> float:
        """Total surface area."""
        return float(self.face_areas().sum())

    @cached_property
    def mass(self) -> np.ndarray:
        """(n,) float64, read-only: the lumped (barycentric) mass, one third of the area of
        every face around a vertex; zero for vertices on no face (:func:`lumped_mass`)."""
        return _frozen(lumped_mass(self.vertices, self.faces))

    @cached_property
    def _edges_and_counts(self) -> tuple[np.ndarray, np.ndarray]:
        edges, counts = unique_edges(self.faces, self.n_vertices, return_counts=True)
        return _frozen(edges), _frozen(counts)

    @property
    def edges(self) -> np.ndarray:
        """(e, 2) int64, read-only: every edge once, lower index first, sorted."""
        return self._edges_and_counts[0]

    @property
    def edge_face_counts(self) -> np.ndarray:
        """(e,) int64, read-only: faces around each edge of :attr:`edges` (1 on a boundary,
        2 inside, more where the surface is not manifold)."""
        return self._edges_and_counts[1]

    @cached_property
    def edge_lengths(self) -> np.ndarray:
        """(e,) float64, read-only: the length of each edge of :attr:`edges`."""
        edges = self.edges
        return _frozen(np.linalg.norm(self.vertices[edges[:, 0]] - self.vertices[edges[:, 1]],
                                      axis=1))

    @property
    def mean_edge_length(self) -> float:
        """Mean length of the mesh's edges (each counted once)."""
        return float(self.edge_lengths.mean())

    @cached_property
    def edge_graph(self) -> sp.csr_matrix:
        """The symmetric (n, n) sparse matrix of edge lengths (each edge once in each
        direction): the graph of exact shortest paths along the edges."""
        import scipy.sparse as sp

        edges, lengths, n = self.edges, self.edge_lengths, self.n_vertices
        graph = sp.coo_matrix((np.concatenate([lengths, lengths]),
                               (np.concatenate([edges[:, 0], edges[:, 1]]),
                                np.concatenate([edges[:, 1], edges[:, 0]]))), shape=(n, n))
        return graph.tocsr()

    @cached_property
    def vertex_normals(self) -> np.ndarray:
        """(n, 3) float64, read-only: area-weighted unit vertex normals; zero for vertices on
        no face."""
        v = self.vertices[self.faces]
        face_normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])  # length = 2 × area
        normals = np.zeros_like(self.vertices)
        for corner in range(3):
            np.add.at(normals, self.faces[:, corner], face_normals)
        length = np.linalg.norm(normals, axis=1)
        nonzero = length > 0
        normals[nonzero] /= length[nonzero, None]
        return _frozen(normals)

    @cached_property
    def topology(self) -> "Topology":
        """Connected components (over faces) and boundary / non-manifold edge counts."""
        import scipy.sparse as sp
        from scipy.sparse.csgraph import connected_components

        n = self.n_vertices
        edges, counts = self.edges, self.edge_face_counts
        graph = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
        _, labels = connected_components(graph, directed=False)
        used = self.used_vertices
        component = np.full(n, -1, dtype=np.int64)
        _, component[used] = np.unique(labels[used], return_inverse=True)
        return Topology(n_components=int(component.max() + 1), component=_frozen(component),
                        boundary_edges=int((counts == 1).sum()),
                        nonmanifold_edges=int((counts > 2).sum()))

    @property
    def euler_characteristic(self) -> int:
        """χ = V − E + F, counting only vertices that belong to a face."""
        return int(self.used_vertices.sum()) - int(self.edges.shape[0]) + self.n_faces

    @cached_property
    def interior_vertices(self) -> np.ndarray:
        """(n,) bool, read-only: used vertices on no boundary or non-manifold edge."""
        bad = self.edges[self.edge_face_counts != 2]
        interior = self.used_vertices.copy()
        interior[bad.ravel()] = False
        return _frozen(interior)

    def with_vertices(self, vertices: np.ndarray, name: str | None = None) -> "Mesh":
        """The same connectivity with new vertex positions."""
        return Mesh(vertices, self.faces, name or self.name, self.notes, self.source)

    def __repr__(self) -> str:
        return f"Mesh({self.name!r}, {self.n_vertices} vertices, {self.n_faces} faces)"


@dataclass(frozen=True)
class Topology:
    """Counts that decide which Laplacian to use and what to tell the user.

    Attributes
    ----------
    n_components : int
        Connected components (over faces).
    component : (n,) int64
        Each vertex's component, −1 for vertices on no face.
    boundary_edges, nonmanifold_edges : int
        Edges with one face, and with more than two.
    """

    n_components: int
    component: np.ndarray
    boundary_edges: int
    nonmanifold_edges: int


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m,) float64 areas of the triangles ``faces`` (m, 3) over ``vertices`` (n, 3)."""
    v = vertices[faces]
    return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)


def lumped_mass(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Barycentric lumped mass: one third of each incident triangle's area. (n,) float64."""
    return np.bincount(faces.ravel(), weights=np.repeat(face_areas(vertices, faces) / 3.0, 3),
                       minlength=vertices.shape[0])


def unique_edges(faces: np.ndarray, n: int, return_counts: bool = False):
    """The edges of triangles, each once: the one routine every edge list comes from.

    Parameters
    ----------
    faces : (m, 3) int
    n : int
        Number of vertices (indices are below it).
    return_counts : bool
        Also return how many triangles share each edge.

    Returns
    -------
    edges : (e, 2) int64
        Lower index first, sorted by (lower, higher).
    counts : (e,) int64, with ``return_counts`` only
    """
    faces = np.asarray(faces, np.int64)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    keys, counts = np.unique(edges[:, 0] * n + edges[:, 1], return_counts=True)
    pairs = np.stack([keys // n, keys % n], axis=1)
    return (pairs, counts) if return_counts else pairs


def mesh_from_arrays(vertices, faces, name: str = "mesh", source: str | None = None,
                     notes: tuple[str, ...] = ()) -> Mesh:
    """Validate and clean arrays into a :class:`Mesh`.

    Parameters
    ----------
    vertices : (n, 3) array_like of float
    faces : (m, 3) array_like of int, or a list of polygons (sequences of vertex indices)
        Polygons with more than three corners are fan-triangulated.
    name : str
        Used in messages and as the display name.

    Raises
    ------
    MeshError
        With a message that starts with ``name`` and says what is wrong.
    """
    label = source or name
    notes = list(notes)
    try:
        vertices = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MeshError(f"{label}: vertex coordinates are not numbers ({exc})") from None
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise MeshError(f"{label}: expected vertices of shape (n, 3), got {vertices.shape}")
    if vertices.shape[0] == 0:
        raise MeshError(f"{label}: the file has no vertices")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{label}: {int(bad.sum())} vertices have NaN or infinite coordinates "
                        f"(the first is vertex {first})")

    faces, n_polygons = _triangulate(faces, label)
    if n_polygons:
        notes.append(f"triangulated {n_polygons} polygons with more than three corners")
    if faces.shape[0] == 0:
        raise MeshError(f"{label}: the file has {vertices.shape[0]} vertices but no faces "
                        "(a point cloud or a line set is not a surface)")
    if faces.min() < 0 or faces.max() >= vertices.shape[0]:
        worst = int(faces.max()) if faces.max() >= vertices.shape[0] else int(faces.min())
        raise MeshError(f"{label}: a face uses vertex index {worst}, but the file has only "
                        f"{vertices.shape[0]} vertices (valid indices are 0..{vertices.shape[0] - 1})")

    areas = face_areas(vertices, faces)
    if not np.isfinite(areas).all():
        big = float(np.abs(vertices).max())
        raise MeshError(f"{label}: coordinates as large as {big:.3g} make the face areas "
                        "overflow; scale the mesh down")
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    scale = float(np.median(areas[~repeated])) if (~repeated).any() else 0.0
    degenerate = repeated | (areas <= 1e-12 * scale)
    if degenerate.all():
        raise MeshError(f"{label}: all {faces.shape[0]} faces have zero area")
    if degenerate.any():
        notes.append(f"removed {int(degenerate.sum())} faces of zero area")
        faces = faces[~degenerate]

    used = np.zeros(vertices.shape[0], dtype=bool)
    used[faces.ravel()] = True
    if not used.all():
        notes.append(f"{int((~used).sum())} vertices belong to no face; they keep their index "
                     "but get no mass and no descriptor")
    return Mesh(vertices, faces, name=name, notes=tuple(notes), source=source)


def _triangulate(faces, label: str) -> tuple[np.ndarray, int]:
    """Faces as an (m, 3) int64 array; polygons fan-triangulated. Returns (faces, n_polygons)."""
    if isinstance(faces, np.ndarray) and faces.dtype != object:
        if faces.size == 0:
            return np.zeros((0, 3), np.int64), 0
        if faces.ndim != 2 or faces.shape[1] < 3:
            raise MeshError(f"{label}: expected faces of shape (m, 3), got {faces.shape}")
        if not np.issubdtype(faces.dtype, np.integer):
            if not np.isfinite(faces).all() or (faces != np.round(faces)).any():
                raise MeshError(f"{label}: face indices are not integers")
        faces = faces.astype(np.int64)
        if faces.shape[1] == 3:
            return faces, 0
        polygons = list(faces)
    else:
        polygons = list(faces)
    triangles = []
    n_polygons = 0
    for polygon in polygons:
        polygon = [int(i) for i in polygon]
        if len(polygon) < 3:
            continue
        if len(polygon) > 3:
            n_polygons += 1
        for j in range(1, len(polygon) - 1):
            triangles.append((polygon[0], polygon[j], polygon[j + 1]))
    return np.asarray(triangles, dtype=np.int64).reshape(-1, 3), n_polygons
