"""Perturbations that only move vertices (the map is the identity): normal noise, shot noise,
uniform scaling and one inflated region."""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..geodesic import GeodesicSolver
from ..mesh import Mesh
from ..progress import CancelFn, ProgressFn, check_cancel
from .base import Perturbation, check_arguments, result_name

__all__ = ["noise", "shot_noise", "scale", "local_scale"]

NOISE_SIGMA = (0.1, 0.2, 0.3, 0.4, 0.5)              # × mean edge length
SHOT_FRACTION = (0.002, 0.004, 0.006, 0.008, 0.010)  # of the vertices
SHOT_DISTANCE = (5.0, 10.0)                          # × mean edge length, uniform in this range
SCALE_EXPONENT = (0.5, 1.0, 1.5, 2.0, 2.5)           # factor = 2 ** exponent
LOCAL_SCALE = (1.2, 1.4, 1.6, 1.8, 2.0)              # at the region's centre
LOCAL_AREA = 0.06                                    # of the total area


def noise(mesh: Mesh, strength: int = 3, seed: int = 0, *, progress: Optional[ProgressFn] = None,
          cancel: Optional[CancelFn] = None) -> Perturbation:
    """Gaussian displacement of every vertex along its normal.

    The standard deviation is ``NOISE_SIGMA[strength - 1]`` mean edge lengths. The map is the
    identity.
    """
    level = check_arguments(mesh, strength, seed)
    rng = np.random.default_rng(seed)
    sigma = NOISE_SIGMA[level] * mesh.mean_edge_length
    # one draw per vertex, scaled by the level: strengths of one seed are nested
    amount = rng.standard_normal(mesh.n_vertices) * sigma
    moved = mesh.vertices + amount[:, None] * mesh.vertex_normals
    result = mesh.with_vertices(moved, name=result_name(mesh, "noise", strength))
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
    level = check_arguments(mesh, strength, seed)
    rng = np.random.default_rng(seed)
    used = np.flatnonzero(mesh.used_vertices)
    order = rng.permutation(used)
    size = rng.uniform(*SHOT_DISTANCE, size=order.size) * rng.choice([-1.0, 1.0], size=order.size)
    count = min(order.size, max(strength, int(round(SHOT_FRACTION[level] * used.size))))
    edge = mesh.mean_edge_length
    hit = order[:count]
    moved = np.array(mesh.vertices)
    moved[hit] += (size[:count] * edge)[:, None] * mesh.vertex_normals[hit]
    result = mesh.with_vertices(moved, name=result_name(mesh, "shotnoise", strength))
    return Perturbation(result, np.arange(mesh.n_vertices, dtype=np.int64), "shotnoise",
                        strength, seed, f"moved {count} vertices by 5–10 mean edge lengths "
                        f"({100 * count / used.size:.2g} % of the vertices)")


def scale(mesh: Mesh, strength: int = 3, seed: int = 0, *, progress: Optional[ProgressFn] = None,
          cancel: Optional[CancelFn] = None) -> Perturbation:
    """Uniform scaling about the area centroid by 2^(±SCALE_EXPONENT[strength − 1]).

    The seed decides the sign (even draw: grow, odd: shrink). The map is the identity. The WKS
    and the HKS here are computed at unit area, so both should be blind to it.
    """
    level = check_arguments(mesh, strength, seed)
    grow = np.random.default_rng(seed).random() < 0.5
    factor = 2.0 ** (SCALE_EXPONENT[level] if grow else -SCALE_EXPONENT[level])
    mass = mesh.mass
    centre = (mass[:, None] * mesh.vertices).sum(axis=0) / mass.sum()
    moved = centre + factor * (mesh.vertices - centre)
    result = mesh.with_vertices(moved, name=result_name(mesh, "scale", strength))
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
    level = check_arguments(mesh, strength, seed)
    rng = np.random.default_rng(seed)
    radius = math.sqrt(LOCAL_AREA * mesh.area() / math.pi)
    mass = mesh.mass
    candidates = np.flatnonzero(mass > 0)
    centre = int(rng.choice(candidates, p=mass[candidates] / mass[candidates].sum()))
    check_cancel(cancel)
    distance = GeodesicSolver(mesh).from_source(centre, keep=False)
    inside = distance < radius
    weight = np.zeros(mesh.n_vertices)
    weight[inside] = (1.0 - (distance[inside] / radius) ** 2) ** 2
    centroid = (mass[inside, None] * mesh.vertices[inside]).sum(axis=0) / mass[inside].sum()
    factor = 1.0 + (LOCAL_SCALE[level] - 1.0) * weight[inside]
    moved = np.array(mesh.vertices)  # outside the disk every coordinate stays bit for bit
    moved[inside] = centroid + factor[:, None] * (mesh.vertices[inside] - centroid)
    result = mesh.with_vertices(moved, name=result_name(mesh, "localscale", strength))
    return Perturbation(result, np.arange(mesh.n_vertices, dtype=np.int64), "localscale",
                        strength, seed, f"scaled a disk of radius {radius:.4g} around vertex "
                        f"{centre} by up to {LOCAL_SCALE[level]:g}")
