"""Topology shortcuts: two one-rings that are close in space but far apart on the surface cut
out and joined by a tube of triangles (each tube lowers the Euler characteristic by 2)."""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..mesh import Mesh, unique_edges
from ..progress import CancelFn, ProgressFn, check_cancel, no_progress
from .base import (Perturbation, PerturbError, check_arguments, neighbours_within, result_name,
                   submesh)

__all__ = ["topology"]

BRIDGE_COUNT = (1, 2, 3, 4, 5)
#: Shortcut search: (reach, ratio) tiers tried in order. A pair is at most reach · √area apart
#: in space and more than max(ratio × that, 0.1 √area) apart on the surface.
SHORTCUT_TIERS = ((0.15, 5.0), (0.25, 3.0))


def topology(mesh: Mesh, strength: int = 3, seed: int = 0, *,
             progress: Optional[ProgressFn] = None,
             cancel: Optional[CancelFn] = None) -> Perturbation:
    """Shortcuts: parts close in space but far apart on the surface, joined by tubes.

    For each of ``BRIDGE_COUNT[strength - 1]`` pairs (p, q) of vertices that face each other
    across a gap (normals pointing at each other, within 0.15 √area) while their distance on
    the surface is over max(5 |p − q|, 0.1 √area) — or, where a shape has too few of those,
    within 0.25 √area and over max(3 |p − q|, 0.1 √area) (``SHORTCUT_TIERS``); nearest gaps
    first — the faces around p and around q are removed
    and the two boundary loops joined by a strip of triangles, oriented like the mesh. Each
    tube adds a handle (or joins two components): χ falls by 2. p and q are dropped from the
    vertex list; every other vertex keeps its source index in the map.

    Raises
    ------
    PerturbError
        When no part of the mesh comes close to another part that is far away on the surface
        (a convex shape, for instance).
    """
    level = check_arguments(mesh, strength, seed)
    progress = progress or no_progress
    rng = np.random.default_rng(seed)
    count = BRIDGE_COUNT[level]
    progress(0.0, "looking for parts that nearly touch")
    pairs = _shortcut_pairs(mesh, count, rng, cancel)
    if not pairs:
        raise PerturbError(
            f"{mesh.name}: no two parts of the surface come close in space while being far "
            "apart on it; topology shortcuts need a shape whose parts nearly touch "
            "(a hand near the body, a tail near a leg)")
    progress(0.8, "gluing")
    faces = mesh.faces
    ends = np.asarray([v for pair in pairs for v in pair[:2]], dtype=np.int64)
    removed = np.isin(faces, ends).any(axis=1)
    new_faces = np.concatenate([faces[~removed]] + [tube for *_, tube in pairs])
    result, truth = submesh(mesh.vertices, new_faces, np.arange(mesh.n_vertices),
                             result_name(mesh, "topology", strength))
    gaps = ", ".join(f"{gap:.3g}" for _, _, gap, _ in pairs)
    summary = f"glued {len(pairs)} shortcut{'s' if len(pairs) != 1 else ''} across gaps of {gaps}"
    if len(pairs) < count:
        summary += f" (the shape has room for only {len(pairs)} of {count})"
    return Perturbation(result, truth, "topology", strength, seed, summary)


def _link(faces: np.ndarray, vertex: int) -> Optional[np.ndarray]:
    """The one-ring of ``vertex`` as a cycle in the faces' orientation, or None.

    For each face (vertex, a, b) the link runs a → b. None where the one-ring is not a single
    closed disk (a boundary or non-manifold vertex).
    """
    around = faces[(faces == vertex).any(axis=1)]
    if len(around) < 3:
        return None
    following = {}
    for face in around:
        k = int(np.flatnonzero(face == vertex)[0])
        a, b = int(face[(k + 1) % 3]), int(face[(k + 2) % 3])
        if a in following:
            return None
        following[a] = b
    start = next(iter(following))
    cycle = [start]
    while True:
        nxt = following.get(cycle[-1])
        if nxt is None:
            return None
        if nxt == start:
            break
        if len(cycle) > len(following):
            return None
        cycle.append(nxt)
    if len(cycle) != len(following):
        return None
    return np.asarray(cycle, dtype=np.int64)


def _zip_loops(loop_p: np.ndarray, loop_q: np.ndarray, vertices: np.ndarray,
               axis: np.ndarray) -> Optional[np.ndarray]:
    """Triangles joining two boundary loops into a tube, oriented with the mesh, or None.

    ``loop_p`` and ``loop_q`` run in the orientation of the faces that were removed, so the
    strip must use each loop edge in that same direction: walking forward on one loop means
    walking backward on the other (the surfaces face each other across the gap, so both
    walks turn the same way about ``axis``, the direction from p to q). The two walks are
    merged by their angle about that axis, which keeps the tube untwisted. None when the
    loops do not wind once about the axis in that sense (the strip would fold on itself).
    """
    loop_q = loop_q[::-1]
    helper = np.eye(3)[int(np.abs(axis).argmin())]
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)

    def unwrapped(loop):
        offset = vertices[loop] - vertices[loop].mean(axis=0)
        angle = np.mod(np.arctan2(offset @ w, offset @ u), 2 * np.pi)
        start = int(angle.argmin())
        loop = np.roll(loop, -start)
        angle = np.roll(angle, -start)
        if (np.diff(angle) <= 0).any():
            return None, None
        return loop, np.append(angle, angle[0] + 2 * np.pi)

    loop_p, angle_p = unwrapped(loop_p)
    loop_q, angle_q = unwrapped(loop_q)
    if loop_p is None or loop_q is None:
        return None
    k, l = len(loop_p), len(loop_q)
    triangles = []
    i = j = 0
    while i < k or j < l:
        if j == l or (i < k and angle_p[i + 1] <= angle_q[j + 1]):
            triangles.append((loop_p[i], loop_p[(i + 1) % k], loop_q[j % l]))
            i += 1
        else:
            # loop_q is reversed: its original edge runs from q[j + 1] to q[j]
            triangles.append((loop_q[(j + 1) % l], loop_q[j], loop_p[i % k]))
            j += 1
    return np.asarray(triangles, dtype=np.int64)


def _valid_tube(tube: np.ndarray, mesh: Mesh) -> bool:
    """True when the tube's new edges are not edges of the mesh nor used more than twice."""
    n = mesh.n_vertices
    edges, counts = unique_edges(tube, n, return_counts=True)
    if (counts > 2).any():
        return False
    diagonals = edges[counts == 2]
    return not np.isin(diagonals[:, 0] * n + diagonals[:, 1],
                       mesh.edges[:, 0] * n + mesh.edges[:, 1]).any()


def _shortcut_pairs(mesh: Mesh, count: int, rng: np.random.Generator,
                    cancel: Optional[CancelFn]) -> list[tuple[int, int, float, np.ndarray]]:
    """Up to ``count`` (p, q, gap, tube): vertices that face each other across a gap but are
    far apart on the surface, nearest gaps first, at least three edges from each other, with
    the triangles that join their one-rings."""
    from scipy.spatial import cKDTree  # here: SciPy's spatial module is 0.2 s of an import

    vertices = mesh.vertices
    area = mesh.area()
    reach = max(r for r, _ in SHORTCUT_TIERS) * math.sqrt(area)
    normals = mesh.vertex_normals
    signed_volume = np.einsum("ij,ij->i", vertices[mesh.faces[:, 0]],
                              np.cross(vertices[mesh.faces[:, 1]], vertices[mesh.faces[:, 2]])).sum()
    # faces wound inward: the gap is where their normals point apart, and the loops turn the
    # other way about the gap's axis
    sense = -1.0 if signed_volume < 0 else 1.0
    normals = sense * normals
    interior = mesh.interior_vertices
    candidates = np.flatnonzero(interior)
    if candidates.size < 2:
        return []
    sample = rng.choice(candidates, size=min(candidates.size, 2500), replace=False)
    pairs = cKDTree(vertices[sample]).query_pairs(reach, output_type="ndarray")
    if len(pairs) == 0:
        return []
    p, q = sample[pairs[:, 0]], sample[pairs[:, 1]]
    offset = vertices[q] - vertices[p]
    gap = np.linalg.norm(offset, axis=1)
    direction = offset / gap[:, None]
    facing = ((np.einsum("ij,ij->i", normals[p], direction) > 0.5)
              & (np.einsum("ij,ij->i", normals[q], -direction) > 0.5))
    p, q, gap = p[facing], q[facing], gap[facing]
    order = np.argsort(gap, kind="stable")
    graph = mesh.edge_graph
    tree = cKDTree(vertices)
    blocked = ~interior
    chosen: list[tuple[int, int, float, np.ndarray]] = []
    tried = 0
    for tier_reach, ratio in SHORTCUT_TIERS:
        for index in order[gap[order] <= tier_reach * math.sqrt(area)][:4000]:
            if len(chosen) == count:
                break
            tried += 1
            if tried % 50 == 0:
                check_cancel(cancel)
            pair = _try_shortcut(mesh, int(p[index]), int(q[index]), float(gap[index]),
                                 max(ratio * gap[index], 0.1 * math.sqrt(area)), graph, tree,
                                 interior, blocked, sense)
            if pair is None:
                continue
            chosen.append(pair)
            for end in pair[:2]:
                blocked[neighbours_within(graph, end, 2)] = True
    return chosen


def _try_shortcut(mesh, a, b, gap, far, graph, tree, interior, blocked, sense):
    """(a, b', gap, tube) when a and b are more than ``far`` apart on the surface and their
    one-rings can be joined; b' is the vertex across the gap nearest to a."""
    from scipy.sparse.csgraph import dijkstra

    vertices = mesh.vertices
    if blocked[a] or blocked[b]:
        return None
    distance = dijkstra(graph, indices=a, limit=far)
    if np.isfinite(distance[b]):
        return None  # a crease, not a gap: the two sides are close on the surface too
    # the sample is coarse: take the nearest vertex across the gap instead of b
    _, near = tree.query(vertices[a], k=min(32, mesh.n_vertices))
    across = [int(v) for v in np.atleast_1d(near)
              if not np.isfinite(distance[v]) and interior[v] and not blocked[v]]
    if across:
        b = across[0]
    loop_a, loop_b = _link(mesh.faces, a), _link(mesh.faces, b)
    if loop_a is None or loop_b is None:
        return None
    axis = sense * (vertices[b] - vertices[a])
    tube = _zip_loops(loop_a, loop_b, vertices, axis / np.linalg.norm(axis))
    if tube is None or not _valid_tube(tube, mesh):
        return None
    return a, b, float(np.linalg.norm(vertices[b] - vertices[a])), tube
