"""Resampling: fewer vertices by quadric edge-collapse decimation (fast-simplification); each
new vertex maps to the nearest of the source vertices it absorbed."""

from __future__ import annotations

import threading
from typing import Optional

import numpy as np

from ..mesh import Mesh
from ..progress import CancelFn, ProgressFn, check_cancel
from .base import Perturbation, PerturbError, check_arguments, result_name, submesh

__all__ = ["sampling"]

SAMPLING_KEEP = (1 / 2, 1 / 3, 1 / 5, 1 / 10, 1 / 20)  # of the vertices


def sampling(mesh: Mesh, strength: int = 3, seed: int = 0, *,
             progress: Optional[ProgressFn] = None,
             cancel: Optional[CancelFn] = None) -> Perturbation:
    """Fewer vertices: quadric edge-collapse decimation (fast-simplification).

    Keeps about ``SAMPLING_KEEP[strength - 1]`` of the vertices. Each new vertex is the
    survivor of a cluster of collapsed source vertices; its map entry is the cluster's source
    vertex nearest to its new position (so the map never jumps across a thin gap to another
    part). The decimation is deterministic; the seed is not used.
    """
    level = check_arguments(mesh, strength, seed)
    if mesh.n_faces < 8:
        raise PerturbError(f"{mesh.name}: has {mesh.n_faces} faces; decimation needs at least 8 "
                           "(it keeps at least 4)")
    check_cancel(cancel)
    import fast_simplification

    used = np.flatnonzero(mesh.used_vertices)
    renumber = np.full(mesh.n_vertices, -1, dtype=np.int64)
    renumber[used] = np.arange(used.size)
    points = np.ascontiguousarray(mesh.vertices[used])
    triangles = np.ascontiguousarray(renumber[mesh.faces])
    target = max(4, int(round(SAMPLING_KEEP[level] * triangles.shape[0])))
    with _SIMPLIFY_LOCK:  # the library keeps its mesh in a global: one call at a time
        _, _, collapses = fast_simplification.simplify(points, triangles, target_count=target,
                                                       return_collapses=True)
        new_points, new_faces, cluster = fast_simplification.replay_simplification(
            points, triangles, collapses)
    check_cancel(cancel)
    new_points = np.asarray(new_points, dtype=np.float64)
    cluster = np.asarray(cluster, dtype=np.int64)  # (n_used,) new vertex of each old one
    # per new vertex, the member of its cluster nearest to where it ended up
    offset = np.linalg.norm(points - new_points[cluster], axis=1)
    order = np.lexsort((offset, cluster))
    first = np.ones(order.size, dtype=bool)
    first[1:] = cluster[order[1:]] != cluster[order[:-1]]
    nearest = np.full(new_points.shape[0], -1, dtype=np.int64)
    nearest[cluster[order[first]]] = used[order[first]]
    result, truth = submesh(new_points, new_faces, nearest, result_name(mesh, "sampling", strength))
    return Perturbation(result, truth, "sampling", strength, seed,
                        f"decimated to {result.n_vertices} of {used.size} vertices "
                        f"({100 * result.n_vertices / used.size:.3g} %)")


_SIMPLIFY_LOCK = threading.Lock()
