"""The perturbation lab: SHREC 2010's transformation classes, with ground truth.

The SHREC 2010 feature-descriptor benchmark (Bronstein et al. 2010; the paper's ref. [5],
Sec. 3.2 and the right graph of Fig. 8) perturbs a shape by nine transformation classes, each
at five increasing strengths. :func:`perturb` makes any of them from any mesh and returns the
new mesh with its **ground-truth map**: a ``(n_new,)`` int64 array that gives, for each vertex
of the new mesh, the vertex of the source mesh it came from (−1 where there is none).

Vertices that a transformation removes (holes, micro-holes, the one-rings a shortcut replaces)
are dropped and the rest renumbered, so the new mesh has no vertex without mass and no
descriptor of a vertex that is not on the surface; the map says where every remaining vertex
came from. Kinds that only move vertices keep the source's order (the map is the identity).

=============  ===========================================  ==================================
kind           what it does                                 strength 1 · 2 · 3 · 4 · 5
=============  ===========================================  ==================================
noise          Gaussian displacement of every vertex        σ = 0.1 · 0.2 · 0.3 · 0.4 · 0.5
               along its normal                             mean edge lengths
shotnoise      a few vertices displaced far along their     0.2 · 0.4 · 0.6 · 0.8 · 1 % of the
               normals (5–10 mean edge lengths, either      vertices
               side)
holes          faces removed in geodesic disks of 1 % of    2 · 4 · 6 · 8 · 10 disks
               the area each (heat-method distance)
microholes     many one-ring holes (a vertex and its        0.8 · 1.6 · 2.4 · 3.2 · 4 % of the
               faces removed), three edges apart or more    vertices
topology       shortcuts: two one-rings that are close in   1 · 2 · 3 · 4 · 5 tubes; each one
               space but far apart on the surface are cut   lowers the Euler characteristic
               out and joined by a tube of triangles        by 2
sampling       fewer vertices: quadric edge-collapse        1/2 · 1/3 · 1/5 · 1/10 · 1/20 of
               decimation; each new vertex maps to the      the vertices kept
               nearest of the source vertices it absorbed
scale          uniform scaling about the centroid; the      factor 2^(s/2): 1.41 · 2 · 2.83 ·
               seed decides between growing and shrinking   4 · 5.66 (or its inverse)
localscale     one geodesic disk (6 % of the area, centre   scale 1.2 · 1.4 · 1.6 · 1.8 · 2 at
               drawn by the seed) scaled about its          the centre, smoothly 1 at the rim
               centroid, a region inflated
isometry       not generated: use another pose of the       —
               same shape (files with the same vertex
               order, identity correspondence)
=============  ===========================================  ==================================

Every kind is deterministic for a given seed, and the strengths of one seed are nested (the
holes of strength 2 contain those of strength 1, and so on), so a stronger level is never
a different random draw. Results may be non-manifold (decimation can make a few non-manifold
edges); :func:`~wksviewer.core.laplacian.build_operators` then switches to the robust
Laplacian on its own.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.spatial import cKDTree

from .jobs import CancelFn, ProgressFn, check_cancel, no_progress
from .laplacian import mesh_topology
from .mesh import Mesh, MeshError, mesh_from_arrays

__all__ = [
    "KINDS", "STRENGTHS", "Kind", "Perturbation", "PerturbError", "GroundTruthError", "perturb",
    "noise", "shot_noise", "holes", "micro_holes", "topology", "sampling", "scale",
    "local_scale", "read_ground_truth", "write_ground_truth", "correspondents",
    "euler_characteristic", "mean_edge_length", "vertex_normals", "geodesic_distance",
    "ground_truth_path", "write_mesh", "MESH_FORMATS",
]

STRENGTHS = (1, 2, 3, 4, 5)

# Level parameters; index s - 1 for strength s. The module docstring's table states them.
NOISE_SIGMA = (0.1, 0.2, 0.3, 0.4, 0.5)              # × mean edge length
SHOT_FRACTION = (0.002, 0.004, 0.006, 0.008, 0.010)  # of the vertices
SHOT_DISTANCE = (5.0, 10.0)                          # × mean edge length, uniform in this range
HOLE_COUNT = (2, 4, 6, 8, 10)
HOLE_AREA = 0.01                                     # of the total area, per disk
MICRO_FRACTION = (0.008, 0.016, 0.024, 0.032, 0.040)  # of the vertices
BRIDGE_COUNT = (1, 2, 3, 4, 5)
SAMPLING_KEEP = (1 / 2, 1 / 3, 1 / 5, 1 / 10, 1 / 20)  # of the vertices
SCALE_EXPONENT = (0.5, 1.0, 1.5, 2.0, 2.5)           # factor = 2 ** exponent
LOCAL_SCALE = (1.2, 1.4, 1.6, 1.8, 2.0)              # at the region's centre
LOCAL_AREA = 0.06                                    # of the total area
#: Shortcut search: (reach, ratio) tiers tried in order. A pair is at most reach · √area apart
#: in space and more than max(ratio × that, 0.1 √area) apart on the surface.
SHORTCUT_TIERS = ((0.15, 5.0), (0.25, 3.0))
#: Fragments of fewer faces than this that a cut leaves behind are dropped with the cut.
MIN_FRAGMENT_FACES = 10


class PerturbError(ValueError):
    """A transformation that cannot be made on this mesh (the message says why)."""


class GroundTruthError(MeshError):
    """A ground-truth (correspondence) file or map that cannot be used. The message names the
    file and the problem. The one error class for such files: :mod:`.evaluate` and the viewer
    raise it too."""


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


# ---------------------------------------------------------------------------- small geometry


def mean_edge_length(mesh: Mesh) -> float:
    """Mean length of the mesh's (unique) edges."""
    edges = _unique_edges(mesh.faces, mesh.n_vertices)
    return float(np.linalg.norm(mesh.vertices[edges[:, 0]] - mesh.vertices[edges[:, 1]],
                                axis=1).mean())


def vertex_normals(mesh: Mesh) -> np.ndarray:
    """Area-weighted unit vertex normals, (n, 3) float64; zero for vertices on no face."""
    v = mesh.vertices[mesh.faces]
    face_normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])  # length = 2 × area
    normals = np.zeros_like(mesh.vertices)
    for corner in range(3):
        np.add.at(normals, mesh.faces[:, corner], face_normals)
    length = np.linalg.norm(normals, axis=1)
    nonzero = length > 0
    normals[nonzero] /= length[nonzero, None]
    return normals


def euler_characteristic(mesh: Mesh) -> int:
    """χ = V − E + F, counting only vertices that belong to a face."""
    edges = _unique_edges(mesh.faces, mesh.n_vertices)
    return int(mesh.used_vertices.sum()) - int(edges.shape[0]) + mesh.n_faces


def _unique_edges(faces: np.ndarray, n: int) -> np.ndarray:
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    keys = np.unique(edges[:, 0] * n + edges[:, 1])
    return np.stack([keys // n, keys % n], axis=1)


def _edge_graph(mesh: Mesh) -> sp.csr_matrix:
    """Symmetric (n, n) graph of the mesh's edges weighted by their lengths."""
    n = mesh.n_vertices
    edges = _unique_edges(mesh.faces, n)
    length = np.linalg.norm(mesh.vertices[edges[:, 0]] - mesh.vertices[edges[:, 1]], axis=1)
    graph = sp.coo_matrix((length, (edges[:, 0], edges[:, 1])), shape=(n, n))
    return (graph + graph.T).tocsr()


def _neighbours_within(graph: sp.csr_matrix, vertex: int, rings: int) -> np.ndarray:
    """Vertices at most ``rings`` edges from ``vertex`` (itself included)."""
    reached = np.array([vertex])
    frontier = reached
    for _ in range(rings):
        nxt = np.unique(np.concatenate([graph.indices[graph.indptr[v]:graph.indptr[v + 1]]
                                        for v in frontier]))
        frontier = np.setdiff1d(nxt, reached)
        reached = np.union1d(reached, frontier)
    return reached


def _vertex_mass(mesh: Mesh) -> np.ndarray:
    return np.bincount(mesh.faces.ravel(), weights=np.repeat(mesh.face_areas() / 3.0, 3),
                       minlength=mesh.n_vertices)


def _interior_vertices(mesh: Mesh) -> np.ndarray:
    """(n,) bool: used vertices on no boundary or non-manifold edge."""
    n = mesh.n_vertices
    faces = mesh.faces
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    keys, counts = np.unique(edges[:, 0] * n + edges[:, 1], return_counts=True)
    bad = keys[counts != 2]
    interior = mesh.used_vertices.copy()
    interior[bad // n] = False
    interior[bad % n] = False
    return interior


class _Geodesics:
    """Geodesic distance from single vertices, computed on one mesh many times.

    The heat method (Crane et al. 2013, through potpourri3d, on the robust intrinsic
    triangulation) where it runs, Dijkstra on the edge graph otherwise (a slight overestimate).
    Vertices in other components than the source, and unused vertices, are at ∞.
    """

    def __init__(self, mesh: Mesh):
        self.mesh = mesh
        self.used = np.flatnonzero(mesh.used_vertices)
        index = np.full(mesh.n_vertices, -1, dtype=np.int64)
        index[self.used] = np.arange(self.used.size)
        self.index = index
        self.component = mesh_topology(mesh).component
        self.method = "heat"
        try:
            import potpourri3d

            self._solver = potpourri3d.MeshHeatMethodDistanceSolver(
                np.ascontiguousarray(mesh.vertices[self.used]),
                np.ascontiguousarray(index[mesh.faces]))
        except Exception:  # an odd mesh the library rejects: exact graph distances instead
            self._solver = None
            self.method = "dijkstra"
            self._graph = _edge_graph(mesh)

    def __call__(self, vertex: int) -> np.ndarray:
        distance = None
        if self._solver is not None:
            try:
                inside = np.asarray(self._solver.compute_distance(int(self.index[vertex])), float)
                distance = np.full(self.mesh.n_vertices, np.inf)
                distance[self.used] = inside
            except Exception:
                distance = None
        if distance is None or not np.isfinite(distance[self.used]).any():
            if not hasattr(self, "_graph"):
                self._graph = _edge_graph(self.mesh)
            distance = dijkstra(self._graph, indices=int(vertex))
        distance = np.where(np.isfinite(distance), np.maximum(distance, 0.0), np.inf)
        distance[self.component != self.component[vertex]] = np.inf
        return distance


def geodesic_distance(mesh: Mesh, vertex: int) -> np.ndarray:
    """Geodesic distance from one vertex to all, (n,) float64 (∞ off its component).

    Heat method (potpourri3d) where it runs, Dijkstra on the edge graph otherwise.
    """
    return _Geodesics(mesh)(int(vertex))


# ---------------------------------------------------------------------------- building results


def _submesh(vertices: np.ndarray, faces: np.ndarray, source_index: np.ndarray, name: str,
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


def _drop_fragments(faces: np.ndarray, kept: np.ndarray, n: int,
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


def _face_components(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(m,) component of each face and (c,) faces per component."""
    component = mesh_topology(mesh).component
    face_component = component[mesh.faces[:, 0]]
    return face_component, np.bincount(face_component)


def _check(mesh: Mesh, strength: int, seed: int) -> int:
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
    if isinstance(strength, bool) or int(strength) != strength or strength not in STRENGTHS:
        raise ValueError(f"strength must be an integer from 1 to 5, got {strength!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(strength) - 1


def _name(mesh: Mesh, kind: str, strength: int) -> str:
    stem = mesh.name.rsplit(".", 1)[0] if "." in mesh.name else mesh.name
    return f"{stem} {kind} {strength}"


# ---------------------------------------------------------------------------- the kinds


def noise(mesh: Mesh, strength: int = 3, seed: int = 0, *, progress: Optional[ProgressFn] = None,
          cancel: Optional[CancelFn] = None) -> Perturbation:
    """Gaussian displacement of every vertex along its normal.

    The standard deviation is ``NOISE_SIGMA[strength - 1]`` mean edge lengths. The map is the
    identity.
    """
    level = _check(mesh, strength, seed)
    rng = np.random.default_rng(seed)
    sigma = NOISE_SIGMA[level] * mean_edge_length(mesh)
    # one draw per vertex, scaled by the level: strengths of one seed are nested
    amount = rng.standard_normal(mesh.n_vertices) * sigma
    moved = mesh.vertices + amount[:, None] * vertex_normals(mesh)
    result = mesh.with_vertices(moved, name=_name(mesh, "noise", strength))
    return Perturbation(result, np.arange(mesh.n_vertices, dtype=np.int64), "noise", strength,
                        seed, f"normal noise σ = {sigma:.4g} ({NOISE_SIGMA[level]:g} mean edge "
                        "lengths)")


def shot_noise(mesh: Mesh, strength: int = 3, seed: int = 0, *,
               progress: Optional[ProgressFn] = None,
               cancel: Optional[CancelFn] = None) -> Perturbation:
    """A few vertices displaced far along their normals (spikes in or out).

    ``SHOT_FRACTION[strength - 1]`` of the used vertices (at least ``strength``) move by 5 to
    10 mean edge lengths, outward or inward at random. The map is the identity.
    """
    level = _check(mesh, strength, seed)
    rng = np.random.default_rng(seed)
    used = np.flatnonzero(mesh.used_vertices)
    order = rng.permutation(used)
    size = rng.uniform(*SHOT_DISTANCE, size=order.size) * rng.choice([-1.0, 1.0], size=order.size)
    count = min(order.size, max(strength, int(round(SHOT_FRACTION[level] * used.size))))
    edge = mean_edge_length(mesh)
    hit = order[:count]
    moved = np.array(mesh.vertices)
    moved[hit] += (size[:count] * edge)[:, None] * vertex_normals(mesh)[hit]
    result = mesh.with_vertices(moved, name=_name(mesh, "shotnoise", strength))
    return Perturbation(result, np.arange(mesh.n_vertices, dtype=np.int64), "shotnoise",
                        strength, seed, f"moved {count} vertices by 5–10 mean edge lengths "
                        f"({100 * count / used.size:.2g} % of the vertices)")


def holes(mesh: Mesh, strength: int = 3, seed: int = 0, *, progress: Optional[ProgressFn] = None,
          cancel: Optional[CancelFn] = None) -> Perturbation:
    """Faces removed in geodesic disks.

    ``HOLE_COUNT[strength - 1]`` disks of geodesic radius √(HOLE_AREA · area / π) each; centres
    drawn area-uniformly by the seed, at least 2.5 radii apart, each one a vertex on no
    boundary. A face goes when the mean geodesic distance of its corners to a centre is under
    the radius. Vertices left on no face are dropped and the rest renumbered.
    """
    level = _check(mesh, strength, seed)
    progress = progress or no_progress
    rng = np.random.default_rng(seed)
    count = HOLE_COUNT[level]
    radius = math.sqrt(HOLE_AREA * mesh.area() / math.pi)
    geodesics = _Geodesics(mesh)
    mass = _vertex_mass(mesh)
    eligible = _interior_vertices(mesh)
    nearest = np.full(mesh.n_vertices, np.inf)
    removed = np.zeros(mesh.n_faces, dtype=bool)
    made = 0
    for made in range(count):
        check_cancel(cancel)
        progress(made / count, f"hole {made + 1} of {count}")
        candidates = np.flatnonzero(eligible & (nearest > 2.5 * radius))
        if candidates.size == 0:
            break
        weight = mass[candidates]
        centre = int(rng.choice(candidates, p=weight / weight.sum()))
        distance = geodesics(centre)
        nearest = np.minimum(nearest, distance)
        removed |= distance[mesh.faces].mean(axis=1) < radius
    else:
        made = count
    face_component, component_faces = _face_components(mesh)
    kept = _drop_fragments(mesh.faces, ~removed, mesh.n_vertices, component_faces, face_component)
    if not kept.any():
        raise PerturbError(f"{mesh.name}: the holes would remove the whole surface")
    lost = 1.0 - mesh.face_areas()[kept].sum() / mesh.area()
    result, truth = _submesh(mesh.vertices, mesh.faces[kept],
                             np.arange(mesh.n_vertices), _name(mesh, "holes", strength))
    summary = f"removed {made} geodesic disks of radius {radius:.4g}, {100 * lost:.3g} % of the area"
    if made < count:
        summary += f" (room for only {made} of {count} disks)"
    return Perturbation(result, truth, "holes", strength, seed, summary)


def micro_holes(mesh: Mesh, strength: int = 3, seed: int = 0, *,
                progress: Optional[ProgressFn] = None,
                cancel: Optional[CancelFn] = None) -> Perturbation:
    """Many one-ring holes: a vertex and the faces around it removed.

    ``MICRO_FRACTION[strength - 1]`` of the vertices are picked by the seed among the
    vertices on no boundary, at least three edges from each other (so that the holes stay
    apart and every remaining vertex keeps a manifold neighbourhood).
    """
    level = _check(mesh, strength, seed)
    rng = np.random.default_rng(seed)
    used = np.flatnonzero(mesh.used_vertices)
    count = max(1, int(round(MICRO_FRACTION[level] * used.size)))
    graph = _edge_graph(mesh)
    interior = _interior_vertices(mesh)
    blocked = ~interior
    centres = []
    for step, vertex in enumerate(rng.permutation(used)):
        if len(centres) == count:
            break
        if step % 2000 == 0:
            check_cancel(cancel)
        if blocked[vertex]:
            continue
        centres.append(int(vertex))
        blocked[_neighbours_within(graph, int(vertex), 2)] = True
    centres = np.asarray(centres, dtype=np.int64)
    removed = np.isin(mesh.faces, centres).any(axis=1)
    lost = mesh.face_areas()[removed].sum() / mesh.area()
    result, truth = _submesh(mesh.vertices, mesh.faces[~removed], np.arange(mesh.n_vertices),
                             _name(mesh, "microholes", strength))
    summary = f"cut {centres.size} one-ring holes, {100 * lost:.3g} % of the area"
    if centres.size < count:
        summary += f" (room for only {centres.size} of {count})"
    return Perturbation(result, truth, "microholes", strength, seed, summary)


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
    level = _check(mesh, strength, seed)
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
    result, truth = _submesh(mesh.vertices, new_faces, np.arange(mesh.n_vertices),
                             _name(mesh, "topology", strength))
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


def _valid_tube(tube: np.ndarray, faces: np.ndarray, n: int) -> bool:
    """True when the tube's new edges are not edges of the mesh nor used more than twice."""
    edges = np.sort(np.concatenate([tube[:, [0, 1]], tube[:, [1, 2]], tube[:, [2, 0]]]), axis=1)
    keys, counts = np.unique(edges[:, 0] * n + edges[:, 1], return_counts=True)
    if (counts > 2).any():
        return False
    existing = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]),
                       axis=1)
    existing = existing[:, 0] * n + existing[:, 1]
    diagonals = keys[counts == 2]
    return not np.isin(diagonals, existing).any()


def _shortcut_pairs(mesh: Mesh, count: int, rng: np.random.Generator,
                    cancel: Optional[CancelFn]) -> list[tuple[int, int, float, np.ndarray]]:
    """Up to ``count`` (p, q, gap, tube): vertices that face each other across a gap but are
    far apart on the surface, nearest gaps first, at least three edges from each other, with
    the triangles that join their one-rings."""
    vertices = mesh.vertices
    area = mesh.area()
    reach = max(r for r, _ in SHORTCUT_TIERS) * math.sqrt(area)
    normals = vertex_normals(mesh)
    signed_volume = np.einsum("ij,ij->i", vertices[mesh.faces[:, 0]],
                              np.cross(vertices[mesh.faces[:, 1]], vertices[mesh.faces[:, 2]])).sum()
    # faces wound inward: the gap is where their normals point apart, and the loops turn the
    # other way about the gap's axis
    sense = -1.0 if signed_volume < 0 else 1.0
    normals = sense * normals
    interior = _interior_vertices(mesh)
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
    graph = _edge_graph(mesh)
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
                blocked[_neighbours_within(graph, end, 2)] = True
    return chosen


def _try_shortcut(mesh, a, b, gap, far, graph, tree, interior, blocked, sense):
    """(a, b', gap, tube) when a and b are more than ``far`` apart on the surface and their
    one-rings can be joined; b' is the vertex across the gap nearest to a."""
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
    if tube is None or not _valid_tube(tube, mesh.faces, mesh.n_vertices):
        return None
    return a, b, float(np.linalg.norm(vertices[b] - vertices[a])), tube


def sampling(mesh: Mesh, strength: int = 3, seed: int = 0, *,
             progress: Optional[ProgressFn] = None,
             cancel: Optional[CancelFn] = None) -> Perturbation:
    """Fewer vertices: quadric edge-collapse decimation (fast-simplification).

    Keeps about ``SAMPLING_KEEP[strength - 1]`` of the vertices. Each new vertex is the
    survivor of a cluster of collapsed source vertices; its map entry is the cluster's source
    vertex nearest to its new position (so the map never jumps across a thin gap to another
    part). The decimation is deterministic; the seed is not used.
    """
    level = _check(mesh, strength, seed)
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
    result, truth = _submesh(new_points, new_faces, nearest, _name(mesh, "sampling", strength))
    return Perturbation(result, truth, "sampling", strength, seed,
                        f"decimated to {result.n_vertices} of {used.size} vertices "
                        f"({100 * result.n_vertices / used.size:.3g} %)")


_SIMPLIFY_LOCK = threading.Lock()


def scale(mesh: Mesh, strength: int = 3, seed: int = 0, *, progress: Optional[ProgressFn] = None,
          cancel: Optional[CancelFn] = None) -> Perturbation:
    """Uniform scaling about the area centroid by 2^(±SCALE_EXPONENT[strength − 1]).

    The seed decides the sign (even draw: grow, odd: shrink). The map is the identity. The WKS
    and the HKS here are computed at unit area, so both should be blind to it.
    """
    level = _check(mesh, strength, seed)
    grow = np.random.default_rng(seed).random() < 0.5
    factor = 2.0 ** (SCALE_EXPONENT[level] if grow else -SCALE_EXPONENT[level])
    mass = _vertex_mass(mesh)
    centre = (mass[:, None] * mesh.vertices).sum(axis=0) / mass.sum()
    moved = centre + factor * (mesh.vertices - centre)
    result = mesh.with_vertices(moved, name=_name(mesh, "scale", strength))
    return Perturbation(result, np.arange(mesh.n_vertices, dtype=np.int64), "scale", strength,
                        seed, f"scaled by {factor:.4g}")


def local_scale(mesh: Mesh, strength: int = 3, seed: int = 0, *,
                progress: Optional[ProgressFn] = None,
                cancel: Optional[CancelFn] = None) -> Perturbation:
    """One region inflated: a geodesic disk scaled about its centroid.

    The disk (``LOCAL_AREA`` of the total area, centre drawn area-uniformly by the seed) is
    scaled by ``1 + (LOCAL_SCALE[s−1] − 1)·w`` with w = (1 − (d/r)²)², which is 1 at the
    centre and falls smoothly to 0 at the rim, so the surface stays connected and smooth.
    The map is the identity.
    """
    level = _check(mesh, strength, seed)
    rng = np.random.default_rng(seed)
    radius = math.sqrt(LOCAL_AREA * mesh.area() / math.pi)
    mass = _vertex_mass(mesh)
    candidates = np.flatnonzero(mass > 0)
    centre = int(rng.choice(candidates, p=mass[candidates] / mass[candidates].sum()))
    check_cancel(cancel)
    distance = _Geodesics(mesh)(centre)
    inside = distance < radius
    weight = np.zeros(mesh.n_vertices)
    weight[inside] = (1.0 - (distance[inside] / radius) ** 2) ** 2
    centroid = (mass[inside, None] * mesh.vertices[inside]).sum(axis=0) / mass[inside].sum()
    factor = 1.0 + (LOCAL_SCALE[level] - 1.0) * weight[inside]
    moved = np.array(mesh.vertices)  # outside the disk every coordinate stays bit for bit
    moved[inside] = centroid + factor[:, None] * (mesh.vertices[inside] - centroid)
    result = mesh.with_vertices(moved, name=_name(mesh, "localscale", strength))
    return Perturbation(result, np.arange(mesh.n_vertices, dtype=np.int64), "localscale",
                        strength, seed, f"scaled a disk of radius {radius:.4g} around vertex "
                        f"{centre} by up to {LOCAL_SCALE[level]:g}")


KINDS: dict[str, Kind] = {k.name: k for k in (
    Kind("noise", "noise", "Gaussian displacement of every vertex along its normal",
         "σ = 0.1, 0.2, 0.3, 0.4, 0.5 mean edge lengths", noise),
    Kind("shotnoise", "shot noise", "a few vertices displaced far (5–10 mean edge lengths)",
         "0.2, 0.4, 0.6, 0.8, 1 % of the vertices", shot_noise),
    Kind("holes", "holes", "faces removed in geodesic disks of 1 % of the area each",
         "2, 4, 6, 8, 10 disks", holes),
    Kind("microholes", "micro-holes", "many one-ring holes (a vertex and its faces removed)",
         "0.8, 1.6, 2.4, 3.2, 4 % of the vertices", micro_holes),
    Kind("topology", "topology", "shortcuts: parts close in space but far apart on the surface "
         "joined by tubes (χ falls by 2 each)", "1, 2, 3, 4, 5 tubes", topology),
    Kind("sampling", "sampling", "fewer vertices by quadric decimation; map to the nearest "
         "absorbed source vertex", "1/2, 1/3, 1/5, 1/10, 1/20 of the vertices kept", sampling),
    Kind("scale", "scale", "uniform scaling (the seed picks grow or shrink)",
         "factor 1.41, 2, 2.83, 4, 5.66 (or its inverse)", scale),
    Kind("localscale", "local scale", "one geodesic disk (6 % of the area) inflated about its "
         "centroid", "scale 1.2, 1.4, 1.6, 1.8, 2 at the centre", local_scale),
    Kind("isometry", "isometry", "not generated: use another pose of the same shape (files "
         "with the same vertex order; the correspondence is the identity)", "—", None),
)}


def perturb(mesh: Mesh, kind: str, strength: int = 3, seed: int = 0, *,
            progress: Optional[ProgressFn] = None,
            cancel: Optional[CancelFn] = None) -> Perturbation:
    """Apply the transformation ``kind`` at ``strength`` (1–5) with ``seed``.

    Parameters
    ----------
    mesh : Mesh
    kind : str
        A key of :data:`KINDS` other than ``"isometry"``.
    strength : int
        1 (mildest) to 5 (strongest); see the module docstring for what each level means.
    seed : int
        Non-negative; the same seed gives the same result.
    progress, cancel : callables, optional
        The :mod:`~wksviewer.core.jobs` protocol.

    Raises
    ------
    ValueError
        Unknown kind, ``"isometry"``, or a strength outside 1–5.
    PerturbError
        The mesh does not allow this transformation (the message says why).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown perturbation {kind!r}; choose from {', '.join(KINDS)}")
    entry = KINDS[kind]
    if entry.function is None:
        raise ValueError(f"{kind} is not generated: {entry.meaning.split(': ', 1)[-1]}")
    return entry.function(mesh, strength, seed, progress=progress, cancel=cancel)


# ---------------------------------------------------------------------------- ground-truth files


#: Formats :func:`write_mesh` writes, all re-read by :func:`~wksviewer.core.mesh.load_mesh` to
#: the same float64 arrays in the same vertex order.
MESH_FORMATS = (".ply", ".obj", ".off")


def write_mesh(path, mesh: Mesh) -> None:
    """Write a mesh so that it re-loads to exactly the same arrays, in the same vertex order.

    PLY is binary little-endian with double coordinates (trimesh's exporter writes float32,
    which would move every vertex by up to 1e-7 relative); OBJ and OFF are text with 17
    significant digits.

    Raises
    ------
    ValueError
        An extension other than those in :data:`MESH_FORMATS`.
    OSError
        The file cannot be written.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_FORMATS:
        raise ValueError(f"{path}: cannot write {suffix or 'files without an extension'}; "
                         f"use one of {', '.join(MESH_FORMATS)}")
    vertices, faces = mesh.vertices, mesh.faces
    if suffix == ".ply":
        header = ("ply\nformat binary_little_endian 1.0\ncomment written by wksviewer\n"
                  f"element vertex {len(vertices)}\nproperty double x\nproperty double y\n"
                  f"property double z\nelement face {len(faces)}\n"
                  "property list uchar int vertex_indices\nend_header\n")
        records = np.empty(len(faces), dtype=[("count", "u1"), ("corners", "<i4", (3,))])
        records["count"] = 3
        records["corners"] = faces
        with open(path, "wb") as out:
            out.write(header.encode("ascii"))
            out.write(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
            out.write(records.tobytes())
        return
    lines = []
    if suffix == ".off":
        lines.append(f"OFF\n{len(vertices)} {len(faces)} 0\n")
        lines.extend(f"{x!r} {y!r} {z!r}\n" for x, y, z in vertices.tolist())
        lines.extend(f"3 {a} {b} {c}\n" for a, b, c in faces.tolist())
    else:
        lines.append("# written by wksviewer\n")
        lines.extend(f"v {x!r} {y!r} {z!r}\n" for x, y, z in vertices.tolist())
        lines.extend(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces.tolist())
    path.write_text("".join(lines))


def ground_truth_path(mesh_path) -> Path:
    """Where the map of a perturbed mesh lives: ``OUT.ply`` → ``OUT.gt.txt``."""
    mesh_path = Path(mesh_path)
    return mesh_path.with_suffix(".gt.txt")


def write_ground_truth(path, ground_truth: np.ndarray) -> None:
    """Write a map as text, one source index (or −1) per line, in the new mesh's vertex order."""
    ground_truth = np.asarray(ground_truth)
    if ground_truth.ndim != 1 or not np.issubdtype(ground_truth.dtype, np.integer):
        raise ValueError(f"a ground-truth map is a (n,) integer array, got {ground_truth.dtype} "
                         f"{ground_truth.shape}")
    Path(path).write_text("".join(f"{int(i)}\n" for i in ground_truth))


def read_ground_truth(path, n_vertices: int, n_source: Optional[int] = None) -> np.ndarray:
    """Read a correspondence (ground-truth) file and check it fits its meshes.

    The project's one convention for such files, written by :func:`write_ground_truth` and read
    by ``wksviewer eval --gt``, :class:`~wksviewer.core.evaluate.Correspondence` and the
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
    GroundTruthError
        Missing or unreadable file, a line that is not an integer, the wrong number of lines,
        or an index out of range; the message names the file (and line).
    """
    path = Path(path)
    label = str(path)
    if not path.exists():
        raise GroundTruthError(f"{label}: no such file (the ground truth of a perturbed mesh "
                               "OUT.ply is OUT.gt.txt beside it)")
    if path.is_dir():
        raise GroundTruthError(f"{label}: is a folder, not a ground-truth file")
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise GroundTruthError(f"{label}: cannot be read ({exc.strerror or exc})") from None
    numbers, values = [], []
    for number, line in enumerate(text.splitlines(), 1):
        token = line.split("#", 1)[0].strip()  # blank lines and # comments are allowed
        if not token:
            continue
        try:
            values.append(int(token))
        except ValueError:
            raise GroundTruthError(f"{label}: line {number}: {token[:40]!r} is not a vertex "
                                   "index (one integer per line, -1 for none)") from None
        numbers.append(number)
    if not values:
        raise GroundTruthError(f"{label}: the file holds no vertex indices")
    values = np.asarray(values, dtype=np.int64)
    if values.size != n_vertices:
        raise GroundTruthError(f"{label}: holds {values.size} indices, but the mesh has "
                               f"{n_vertices} vertices (one line per vertex of B, in B's order, "
                               "holding its vertex on A or -1)")
    low = values < -1
    if low.any():
        first = int(np.flatnonzero(low)[0])
        raise GroundTruthError(f"{label}: line {numbers[first]}: {values[first]} is not a vertex "
                               "index (-1 means none; other indices count from 0)")
    if n_source is not None:
        high = values >= n_source
        if high.any():
            first = int(np.flatnonzero(high)[0])
            raise GroundTruthError(f"{label}: line {numbers[first]}: vertex {values[first]}, but "
                                   f"the source mesh has only {n_source} vertices")
    return values


def correspondents(ground_truth: np.ndarray, n_source: int) -> np.ndarray:
    """The inverse map: for each source vertex, a new vertex that came from it, or −1.

    Where several new vertices came from one source vertex, the lowest index is taken.

    Returns
    -------
    (n_source,) int64
    """
    ground_truth = np.asarray(ground_truth, dtype=np.int64)
    inverse = np.full(n_source, -1, dtype=np.int64)
    valid = np.flatnonzero(ground_truth >= 0)
    # assign in reverse so that the lowest new index wins
    inverse[ground_truth[valid[::-1]]] = valid[::-1]
    return inverse
