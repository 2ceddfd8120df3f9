"""Geodesic distances on a mesh, for the Princeton error measure and the greedy matching.

Two methods, chosen by name:

``"heat"``
    The heat method of Crane, Weischedel and Wardetzky (2013) through ``potpourri3d``
    (one sparse factorization per mesh, then two linear solves per source). Smooth and close
    to the true geodesic distance; a few per cent off near the source and at cut loci.
``"graph"``
    Exact shortest paths along the edges (SciPy's Dijkstra, edge length weights). An upper
    bound of the surface geodesic: zig-zag paths make it a few per cent too long on typical
    meshes (about 2 % on the samba frames), but it is exact for its own graph and needs no
    solver.

Distances are in the mesh's own units; divide by ``sqrt(mesh.area())`` for the unit-area scale
that Kim et al. (2011) use for errors.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from .progress import CancelFn, ProgressFn, check_cancel
from .mesh import Mesh

__all__ = ["GEODESIC_METHODS", "GeodesicSolver", "geodesic_distances", "edge_graph"]

GEODESIC_METHODS = ("heat", "graph")
GEODESIC_NAMES = {"heat": "heat method (potpourri3d)", "graph": "exact on the edge graph (Dijkstra)"}


def edge_graph(mesh: Mesh) -> sp.csr_matrix:
    """The symmetric (n, n) sparse matrix of edge lengths."""
    faces = mesh.faces
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    lengths = np.linalg.norm(mesh.vertices[edges[:, 0]] - mesh.vertices[edges[:, 1]], axis=1)
    return _symmetric_min(mesh, edges, lengths)


def _symmetric_min(mesh: Mesh, edges: np.ndarray, lengths: np.ndarray) -> sp.csr_matrix:
    # every interior edge appears in two faces; keep it once (a plain coo→csr would add them)
    n = mesh.n_vertices
    low = np.minimum(edges[:, 0], edges[:, 1])
    high = np.maximum(edges[:, 0], edges[:, 1])
    key = low * n + high
    _, first = np.unique(key, return_index=True)
    rows, cols, weights = low[first], high[first], lengths[first]
    graph = sp.coo_matrix((np.concatenate([weights, weights]),
                           (np.concatenate([rows, cols]), np.concatenate([cols, rows]))),
                          shape=(n, n))
    return graph.tocsr()


class GeodesicSolver:
    """Geodesic distances from chosen sources on one mesh, with the set-up done once.

    Parameters
    ----------
    mesh : Mesh
    method : {"heat", "graph"}
    """

    def __init__(self, mesh: Mesh, method: str = "heat"):
        if method not in GEODESIC_METHODS:
            raise ValueError(f"unknown geodesic method {method!r}; choose from {GEODESIC_METHODS}")
        self.mesh = mesh
        self.method = method
        self._cache: dict[int, np.ndarray] = {}
        if method == "heat":
            import potpourri3d

            self._solver = potpourri3d.MeshHeatMethodDistanceSolver(mesh.vertices, mesh.faces)
        else:
            self._graph = edge_graph(mesh)

    @property
    def description(self) -> str:
        return GEODESIC_NAMES[self.method]

    def from_source(self, source: int, keep: bool = True) -> np.ndarray:
        """(n,) float64 distances from one vertex; unreachable vertices are inf.

        ``keep=False`` does not store the result (for one pass over many sources, where a
        cache of n floats per source would grow large).
        """
        source = int(source)
        hit = self._cache.get(source)
        if hit is not None:
            return hit
        if self.method == "heat":
            d = np.asarray(self._solver.compute_distance(source), np.float64)
            # the heat method has no notion of components: another component's values are noise
            d = np.where(np.isfinite(d), d, np.inf)
            d[source] = 0.0
        else:
            d = csgraph.dijkstra(self._graph, indices=source)
        if keep:
            self._cache[source] = d
        return d

    def from_sources(self, sources: Sequence[int], progress: Optional[ProgressFn] = None,
                     cancel: Optional[CancelFn] = None) -> np.ndarray:
        """(len(sources), n) float64 distances, one row per source."""
        sources = np.asarray(sources, np.int64).ravel()
        out = np.empty((sources.shape[0], self.mesh.n_vertices))
        for row, source in enumerate(sources):
            if row % 16 == 0:
                check_cancel(cancel)
                if progress:
                    progress(row / max(len(sources), 1), "geodesic distances")
            out[row] = self.from_source(source)
        if progress:
            progress(1.0, "geodesic distances")
        return out


def geodesic_distances(mesh: Mesh, sources: Sequence[int], method: str = "heat",
                       progress: Optional[ProgressFn] = None,
                       cancel: Optional[CancelFn] = None) -> np.ndarray:
    """Geodesic distances from each source vertex to every vertex.

    Parameters
    ----------
    mesh : Mesh
    sources : (s,) int
    method : {"heat", "graph"}
        See the module docstring.

    Returns
    -------
    (s, n) float64
        In the mesh's units; ``inf`` where a vertex cannot be reached (another component,
        graph method).
    """
    return GeodesicSolver(mesh, method).from_sources(sources, progress, cancel)
