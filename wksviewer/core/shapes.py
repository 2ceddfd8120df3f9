"""Shapes made in code: the examples menu's sphere, ellipsoid and torus, and the shapes the tests
and benchmarks use (bumpy ones without symmetry, a tube bent so that its ends nearly touch)."""

from __future__ import annotations

import numpy as np
import trimesh

from .mesh import Mesh, mesh_from_arrays

__all__ = ["icosphere", "sphere", "ellipsoid", "torus", "wavy_torus", "bumpy_ellipsoid",
           "bumpy_torus", "bent_tube", "EXAMPLES"]


def icosphere(subdivisions: int = 4, radius: float = 1.0, name: str | None = None) -> Mesh:
    """A subdivided icosahedron on the sphere of ``radius`` (2562 vertices at 4 subdivisions).
    The round sphere's eigenvalues are l(l+1)/r² with multiplicity 2l+1: its eigenfunctions
    within one eigenvalue are an arbitrary basis of that eigenspace."""
    shape = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return Mesh(np.asarray(shape.vertices), np.asarray(shape.faces),
                name=name or f"icosphere{subdivisions}")


def sphere(subdivisions: int = 4, radius: float = 1.0) -> Mesh:
    """The examples' sphere: :func:`icosphere` named ``sphere``."""
    return icosphere(subdivisions, radius, name="sphere")


def ellipsoid(axes=(1.0, 0.7, 0.5), subdivisions: int = 4) -> Mesh:
    """An icosphere stretched to semi-axes ``axes``: the sphere's repeated eigenvalues split."""
    base = sphere(subdivisions)
    return Mesh(base.vertices * np.asarray(axes, float), base.faces, name="ellipsoid")


def torus(major: float = 1.0, minor: float = 0.4, n_major: int = 80, n_minor: int = 32) -> Mesh:
    """A torus of revolution (n_major × n_minor vertices, 2560 by default): genus one, and a
    shape whose inner and outer sides differ in curvature."""
    u = 2 * np.pi * np.arange(n_major) / n_major
    v = 2 * np.pi * np.arange(n_minor) / n_minor
    uu, vv = np.meshgrid(u, v, indexing="ij")
    ring = major + minor * np.cos(vv)
    vertices = np.stack([ring * np.cos(uu), ring * np.sin(uu), minor * np.sin(vv)], -1)
    vertices = vertices.reshape(-1, 3)
    return Mesh(vertices, _torus_faces(n_major, n_minor), name="torus")


def _torus_faces(n_major: int, n_minor: int) -> np.ndarray:
    """Triangles of an n_major × n_minor grid closed in both directions (vertex i·n_minor + j)."""
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    a = i * n_minor + j
    b = ((i + 1) % n_major) * n_minor + j
    c = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
    d = i * n_minor + (j + 1) % n_minor
    return np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                           np.stack([a, c, d], -1).reshape(-1, 3)])


def wavy_torus(n_vertices: int, bend: float = 0.0) -> Mesh:
    """A torus whose tube swells three times around the ring and leans, about ``n_vertices``
    vertices; ``bend`` deforms it (another pose with the same vertex order)."""
    nu = int(round(np.sqrt(n_vertices * 1.25)))
    nv = int(round(n_vertices / nu))
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    v = np.linspace(0, 2 * np.pi, nv, endpoint=False)
    U, V = np.meshgrid(u, v, indexing="ij")
    r = 0.35 * (1 + 0.3 * np.cos(3 * U))
    x = (1 + r * np.cos(V)) * np.cos(U)
    y = (1 + r * np.cos(V)) * np.sin(U)
    z = r * np.sin(V) * (1 + 0.5 * np.sin(U)) + bend * x ** 2
    points = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    return mesh_from_arrays(points, _torus_faces(nu, nv),
                            name=f"torus{'-bent' if bend else ''}")


#: Teaching shapes made in code: name -> function returning a Mesh.
EXAMPLES = {"sphere": sphere, "ellipsoid": ellipsoid, "torus": torus}


def bumpy_ellipsoid(subdivisions: int = 3, seed: int = 0) -> Mesh:
    """An ellipsoid with a few bumps: no symmetry, so eigenvalues are simple."""
    shape = trimesh.creation.icosphere(subdivisions=subdivisions)
    v = shape.vertices * np.array([1.0, 0.7, 0.45])
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(5, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    bump = sum(0.15 * np.exp(-8 * ((shape.vertices - c) ** 2).sum(1)) for c in centres)
    v = v * (1 + bump)[:, None]
    return mesh_from_arrays(v, shape.faces, name="bumpy")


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


def bent_tube(n_along: int = 100, n_around: int = 50, gap: float = 0.12) -> Mesh:
    """A closed genus-0 tube bent into a C whose blunt ends face each other across ``gap``:
    close in space, about 2π apart on the surface (an articulated shape in miniature)."""
    radius, tube = 1.0, 0.3
    u = np.linspace(0.0, 1.0, n_along)
    theta = u * (2 * np.pi - gap / radius)
    profile = tube * np.clip(1 - np.abs(2 * u - 1) ** 12, 0, None) ** 0.5
    phi = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    centre = np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], 1) * radius
    radial = np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], 1)
    up = np.array([0.0, 0.0, 1.0])
    rings = centre[1:-1, None] + profile[1:-1, None, None] * (
        np.cos(phi)[None, :, None] * radial[1:-1, None] + np.sin(phi)[None, :, None] * up)
    vertices = np.concatenate([centre[:1], rings.reshape(-1, 3), centre[-1:]])
    rows = n_along - 2
    last = len(vertices) - 1

    def index(i, j):
        return 1 + i * n_around + (j % n_around)

    faces = []
    for j in range(n_around):
        faces.append((0, index(0, j), index(0, j + 1)))
        faces.append((last, index(rows - 1, j + 1), index(rows - 1, j)))
    for i in range(rows - 1):
        for j in range(n_around):
            a, b, c, d = index(i, j), index(i, j + 1), index(i + 1, j), index(i + 1, j + 1)
            faces += [(a, d, b), (a, c, d)]
    return mesh_from_arrays(vertices, np.array(faces), name="bent tube")
