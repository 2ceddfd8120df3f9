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

from typing import Optional

from ..mesh import Mesh
from ..progress import CancelFn, ProgressFn
from .base import STRENGTHS, Kind, Perturbation, PerturbError
from .displacement import (LOCAL_AREA, LOCAL_SCALE, NOISE_SIGMA, SCALE_EXPONENT, SHOT_DISTANCE,
                           SHOT_FRACTION, local_scale, noise, scale, shot_noise)
from .holes import HOLE_AREA, HOLE_COUNT, MICRO_FRACTION, holes, micro_holes
from .sampling import SAMPLING_KEEP, sampling
from .topology import BRIDGE_COUNT, SHORTCUT_TIERS, topology

__all__ = [
    "PERTURBATIONS", "STRENGTHS", "Kind", "Perturbation", "PerturbError", "perturb",
    "noise", "shot_noise", "holes", "micro_holes", "topology", "sampling", "scale",
    "local_scale", "NOISE_SIGMA", "SHOT_FRACTION", "SHOT_DISTANCE", "HOLE_COUNT", "HOLE_AREA",
    "MICRO_FRACTION", "BRIDGE_COUNT", "SHORTCUT_TIERS", "SAMPLING_KEEP", "SCALE_EXPONENT",
    "LOCAL_SCALE", "LOCAL_AREA",
]

PERTURBATIONS: dict[str, Kind] = {k.name: k for k in (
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
        A key of :data:`PERTURBATIONS` other than ``"isometry"``.
    strength : int
        1 (mildest) to 5 (strongest); see the module docstring for what each level means.
    seed : int
        Non-negative; the same seed gives the same result.
    progress, cancel : callables, optional
        The :mod:`~wksviewer.core.progress` protocol.

    Raises
    ------
    ValueError
        Unknown kind, ``"isometry"``, or a strength outside 1–5.
    PerturbError
        The mesh does not allow this transformation (the message says why).
    """
    if kind not in PERTURBATIONS:
        raise ValueError(f"unknown perturbation {kind!r}; choose from {', '.join(PERTURBATIONS)}")
    entry = PERTURBATIONS[kind]
    if entry.function is None:
        raise ValueError(f"{kind} is not generated: {entry.meaning.split(': ', 1)[-1]}")
    return entry.function(mesh, strength, seed, progress=progress, cancel=cancel)
