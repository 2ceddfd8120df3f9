"""Perturbations that remove faces: geodesic disks (holes) and one-ring micro-holes. Vertices
left on no face are dropped and the rest renumbered; the map says where each came from."""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..geodesic import GeodesicSolver
from ..mesh import Mesh
from ..progress import CancelFn, ProgressFn, check_cancel, no_progress
from .base import (Perturbation, PerturbError, check_arguments, drop_fragments, face_components,
                   neighbours_within, result_name, submesh)

__all__ = ["holes", "micro_holes"]

HOLE_COUNT = (2, 4, 6, 8, 10)
HOLE_AREA = 0.01                                     # of the total area, per disk
MICRO_FRACTION = (0.008, 0.016, 0.024, 0.032, 0.040)  # of the vertices


def holes(mesh: Mesh, strength: int = 3, seed: int = 0, *, progress: Optional[ProgressFn] = None,
          cancel: Optional[CancelFn] = None) -> Perturbation:
    """Faces removed in geodesic disks.

    ``HOLE_COUNT[strength - 1]`` disks of geodesic radius √(HOLE_AREA · area / π) each; centres
    drawn area-uniformly by the seed, at least 2.5 radii apart, each one a vertex on no
    boundary. A face goes when the mean geodesic distance of its corners to a centre is under
    the radius. Vertices left on no face are dropped and the rest renumbered.
    """
    level = check_arguments(mesh, strength, seed)
    progress = progress or no_progress
    rng = np.random.default_rng(seed)
    count = HOLE_COUNT[level]
    radius = math.sqrt(HOLE_AREA * mesh.area() / math.pi)
    geodesics = GeodesicSolver(mesh)
    mass = mesh.mass
    eligible = mesh.interior_vertices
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
        distance = geodesics.from_source(centre, keep=False)
        nearest = np.minimum(nearest, distance)
        removed |= distance[mesh.faces].mean(axis=1) < radius
    else:
        made = count
    face_component, component_faces = face_components(mesh)
    kept = drop_fragments(mesh.faces, ~removed, mesh.n_vertices, component_faces, face_component)
    if not kept.any():
        raise PerturbError(f"{mesh.name}: the holes would remove the whole surface")
    lost = 1.0 - mesh.face_areas()[kept].sum() / mesh.area()
    result, truth = submesh(mesh.vertices, mesh.faces[kept],
                             np.arange(mesh.n_vertices), result_name(mesh, "holes", strength))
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
    level = check_arguments(mesh, strength, seed)
    rng = np.random.default_rng(seed)
    used = np.flatnonzero(mesh.used_vertices)
    count = max(1, int(round(MICRO_FRACTION[level] * used.size)))
    graph = mesh.edge_graph
    interior = mesh.interior_vertices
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
        blocked[neighbours_within(graph, int(vertex), 2)] = True
    centres = np.asarray(centres, dtype=np.int64)
    removed = np.isin(mesh.faces, centres).any(axis=1)
    lost = mesh.face_areas()[removed].sum() / mesh.area()
    result, truth = submesh(mesh.vertices, mesh.faces[~removed], np.arange(mesh.n_vertices),
                             result_name(mesh, "microholes", strength))
    summary = f"cut {centres.size} one-ring holes, {100 * lost:.3g} % of the area"
    if centres.size < count:
        summary += f" (room for only {centres.size} of {count})"
    return Perturbation(result, truth, "microholes", strength, seed, summary)
