"""Benchmark meshes made in code, with a chosen number of vertices."""

from __future__ import annotations

import numpy as np

from wksviewer.core import Mesh, mesh_from_arrays


def bumpy_torus(n_vertices: int, seed: int = 0) -> Mesh:
    """A closed torus with smooth bumps (no symmetry), about ``n_vertices`` vertices.

    The grid is u × v with u ≈ 2v so triangles are close to equilateral-ish.
    """
    v_count = max(8, int(round(np.sqrt(n_vertices / 2.5))))
    u_count = max(8, int(round(n_vertices / v_count)))
    u = np.linspace(0, 2 * np.pi, u_count, endpoint=False)
    v = np.linspace(0, 2 * np.pi, v_count, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    rng = np.random.default_rng(seed)
    bumps = sum(a * np.cos(i * uu + p) * np.cos(j * vv + q)
                for a, i, j, p, q in zip(rng.uniform(0.02, 0.06, 6), rng.integers(1, 5, 6),
                                         rng.integers(1, 4, 6), rng.uniform(0, 6, 6),
                                         rng.uniform(0, 6, 6)))
    r = 0.4 * (1 + bumps)
    x = (1 + r * np.cos(vv)) * np.cos(uu)
    y = (1 + r * np.cos(vv)) * np.sin(uu)
    z = r * np.sin(vv)
    vertices = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    index = np.arange(u_count * v_count).reshape(u_count, v_count)
    a = index
    b = np.roll(index, -1, axis=0)
    c = np.roll(index, -1, axis=1)
    d = np.roll(np.roll(index, -1, axis=0), -1, axis=1)
    faces = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3),
                            np.stack([a, d, c], -1).reshape(-1, 3)])
    return mesh_from_arrays(vertices, faces, name=f"bumpy torus {len(vertices)}")
