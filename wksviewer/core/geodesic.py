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

Both keep to the source's connected component: every vertex of another component (and every
vertex on no face) is at ∞. Where the heat method cannot run on a mesh (the library rejects it,
or a solve gives nothing finite) the edge graph serves instead, and :attr:`GeodesicSolver.method`
says so. Distances are in the mesh's own units; divide by ``sqrt(mesh.area())`` for the
unit-area scale that Kim et al. (2011) use for errors.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from .mesh import Mesh
from .progress import CancelFn, ProgressFn, check_cancel

__all__ = ["GEODESIC_METHODS", "GEODESIC_NAMES", "GeodesicSolver", "geodesic_distances"]

GEODESIC_METHODS = ("heat", "graph")
GEODESIC_NAMES = {"heat": "heat method (potpourri3d)", "graph": "exact on the edge graph (Dijkstra)"}


class GeodesicSolver:
    """Geodesic distances from chosen sources on one mesh, with the set-up done once.

    Parameters
    ----------
    mesh : Mesh
    method : {"heat", "graph"}
        The method asked for; :attr:`method` is the one in use (``"graph"`` where the heat
        method cannot be set up on this mesh).
    """

    def __init__(self, mesh: Mesh, method: str = "heat"):
        if method not in GEODESIC_METHODS:
            raise ValueError(f"unknown geodesic method {method!r}; choose from {GEODESIC_METHODS}")
        self.mesh = mesh
        self.method = method
        self._cache: dict[int, np.ndarray] = {}
        self._used = np.flatnonzero(mesh.used_vertices)
        self._index = np.full(mesh.n_vertices, -1, dtype=np.int64)
        self._index[self._used] = np.arange(self._used.size)
        self._heat = None
        if method == "heat":
            import potpourri3d

            try:  # on the vertices that faces use: the library wants no isolated vertex
                self._heat = potpourri3d.MeshHeatMethodDistanceSolver(
                    np.ascontiguousarray(mesh.vertices[self._used]),
                    np.ascontiguousarray(self._index[mesh.faces]))
            except Exception:  # noqa: BLE001 - an odd mesh the library rejects: graph distances
                self.method = "graph"

    @property
    def description(self) -> str:
        return GEODESIC_NAMES[self.method]

    def from_source(self, source: int, keep: bool = True) -> np.ndarray:
        """(n,) float64 distances from one vertex; ∞ off its component and on no face.

        ``keep=False`` does not store the result (for one pass over many sources, where a
        cache of n floats per source would grow large).
        """
        source = int(source)
        hit = self._cache.get(source)
        if hit is not None:
            return hit
        d = self._heat_distances(source) if self._heat is not None else None
        if d is None:
            from scipy.sparse import csgraph  # (SciPy loads where it is used: core/mesh.py)

            d = csgraph.dijkstra(self.mesh.edge_graph, indices=source)
        d = np.where(np.isfinite(d), np.maximum(d, 0.0), np.inf)
        # the heat method has no notion of components: another component's values are noise
        component = self.mesh.topology.component
        d[component != component[source]] = np.inf
        d[source] = 0.0
        if keep:
            self._cache[source] = d
        return d

    def _heat_distances(self, source: int) -> Optional[np.ndarray]:
        """The heat method's distances, or None where it gives nothing finite (the graph then
        serves)."""
        if self._index[source] < 0:
            return None
        try:
            inside = np.asarray(self._heat.compute_distance(int(self._index[source])), np.float64)
        except Exception:  # noqa: BLE001 - a solve the library cannot do: graph distances
            return None
        if not np.isfinite(inside).any():
            return None
        d = np.full(self.mesh.n_vertices, np.inf)
        d[self._used] = inside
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
    """Geodesic distances from each source vertex to every vertex (a one-off
    :class:`GeodesicSolver`).

    Parameters
    ----------
    mesh : Mesh
    sources : (s,) int
    method : {"heat", "graph"}
        See the module docstring.

    Returns
    -------
    (s, n) float64
        In the mesh's units; ``inf`` off the source's component.
    """
    return GeodesicSolver(mesh, method).from_sources(sources, progress, cancel)
