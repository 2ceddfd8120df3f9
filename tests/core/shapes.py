"""Small meshes made in code for the core tests."""

from __future__ import annotations

import numpy as np
import trimesh

from wksviewer.core import mesh_from_arrays


def icosphere(subdivisions: int = 4, radius: float = 1.0):
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return mesh_from_arrays(sphere.vertices, sphere.faces, name=f"icosphere{subdivisions}")


def bumpy_ellipsoid(subdivisions: int = 3, seed: int = 0):
    """An ellipsoid with a few bumps: no symmetry, so eigenvalues are simple."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    v = sphere.vertices * np.array([1.0, 0.7, 0.45])
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(5, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    bump = sum(0.15 * np.exp(-8 * ((sphere.vertices - c) ** 2).sum(1)) for c in centres)
    v = v * (1 + bump)[:, None]
    return mesh_from_arrays(v, sphere.faces, name="bumpy")


def rotation(seed: int = 1) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))
