"""Spectra against analytic values, orthonormality, components, the robust fallback, the cache."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from wksviewer.core import Cancelled, compute_spectrum, mesh_from_arrays
from wksviewer.core.laplacian import build_operators, cotan_laplacian, lumped_mass

from wksviewer.core.shapes import bumpy_ellipsoid, icosphere, sphere
from wksviewer.core.spectrum import eigenvalue_cluster, log_eigenvalue_ratio


@pytest.fixture(scope="module")
def sphere_spectrum():
    return compute_spectrum(icosphere(5), 30, cache=False)


def test_unit_area_sphere_eigenvalues_and_multiplicities(sphere_spectrum):
    # unit area: r² = 1/(4π), so λ = l(l+1)/r² = 4π l(l+1), each 2l+1 times (l ≥ 1)
    degrees = np.concatenate([[l] * (2 * l + 1) for l in range(1, 6)])[:25]
    expected = 4 * np.pi * degrees * (degrees + 1)
    np.testing.assert_allclose(sphere_spectrum.evals[:25], expected, rtol=0.01)
    # the clusters are separated: the gap between degrees is far larger than the spread within
    for l in range(1, 5):
        cluster = sphere_spectrum.evals[:25][degrees == l]
        assert np.ptp(cluster) < 0.01 * cluster.mean()


def test_eigenvectors_are_mass_orthonormal(sphere_spectrum):
    s = sphere_spectrum
    gram = s.evecs.T @ (s.mass[:, None] * s.evecs)
    assert np.abs(gram - np.eye(s.k)).max() < 1e-8
    assert np.isclose(s.mass.sum(), 1.0)


def test_residuals_small(sphere_spectrum):
    mesh = icosphere(5)
    s = sphere_spectrum
    L = cotan_laplacian(mesh.vertices, mesh.faces)
    residual = L @ s.evecs - s.mass[:, None] * s.evecs * s.evals
    assert np.abs(residual).max() / s.evals.max() < 1e-8


def test_laplacian_conventions():
    mesh = bumpy_ellipsoid(2)
    L = cotan_laplacian(mesh.vertices, mesh.faces)
    assert abs(L - L.T).max() < 1e-12
    np.testing.assert_allclose(L @ np.ones(mesh.n_vertices), 0, atol=1e-10)
    assert (L.diagonal() > 0).all()
    # Dirichlet energy of a linear function equals ∫|∇f|² = area for f = x on a plane patch
    plane = trimesh.creation.box().subdivide().subdivide()
    plane_mesh = mesh_from_arrays(plane.vertices, plane.faces)
    np.testing.assert_allclose(lumped_mass(plane_mesh.vertices, plane_mesh.faces).sum(),
                               plane_mesh.area())


def test_scale_gives_same_spectrum():
    mesh = bumpy_ellipsoid(3)
    a = compute_spectrum(mesh, 20, cache=False)
    b = compute_spectrum(mesh.with_vertices(mesh.vertices * 3.7), 20, cache=False)
    np.testing.assert_allclose(a.evals, b.evals, rtol=1e-9)
    assert np.isclose(b.area / a.area, 3.7 ** 2)


def test_three_components_drop_three_zero_modes():
    parts = [icosphere(2, radius=r) for r in (1.0, 0.6, 0.3)]
    offsets = np.cumsum([0] + [p.n_vertices for p in parts[:-1]])
    vertices = np.concatenate([p.vertices + [3 * i, 0, 0] for i, p in enumerate(parts)])
    faces = np.concatenate([p.faces + o for p, o in zip(parts, offsets)])
    mesh = mesh_from_arrays(vertices, faces, "three spheres")
    s = compute_spectrum(mesh, 12, cache=False)
    assert s.n_components == 3
    assert s.k == 12
    assert s.evals[0] > 1.0  # no zero eigenvalue left
    # a union's spectrum is the union of its parts' spectra (scaled by their share of the area)
    total = sum(p.area() for p in parts)
    part_evals = np.sort(np.concatenate([
        compute_spectrum(p, 12, cache=False).evals * total / p.area() for p in parts]))
    np.testing.assert_allclose(s.evals, part_evals[:12], rtol=1e-8)


def test_unreferenced_vertices_keep_indices_and_get_zero_rows():
    base = bumpy_ellipsoid(2)
    vertices = np.vstack([base.vertices, [[10.0, 10.0, 10.0]]])
    mesh = mesh_from_arrays(vertices, base.faces)
    s = compute_spectrum(mesh, 10, cache=False)
    assert s.evecs.shape == (base.n_vertices + 1, 10)
    assert s.mass[-1] == 0 and np.all(s.evecs[-1] == 0)
    np.testing.assert_allclose(s.evals, compute_spectrum(base, 10, cache=False).evals, rtol=1e-9)


def test_nonmanifold_mesh_uses_robust_laplacian():
    base = icosphere(2)
    # a fin: a triangle glued to an existing edge makes that edge non-manifold
    i, j = base.faces[0, 0], base.faces[0, 1]
    tip = (base.vertices[i] + base.vertices[j]) * 0.8
    vertices = np.vstack([base.vertices, tip])
    faces = np.vstack([base.faces, [[i, j, len(base.vertices)]]])
    mesh = mesh_from_arrays(vertices, faces, "fin")
    ops = build_operators(mesh)
    assert ops.laplacian == "robust" and "non-manifold" in ops.reason
    s = compute_spectrum(mesh, 10, cache=False)
    assert s.laplacian == "robust"
    gram = s.evecs.T @ (s.mass[:, None] * s.evecs)
    assert np.abs(gram - np.eye(s.k)).max() < 1e-8


def test_progress_and_cancel():
    mesh = icosphere(5)  # above the dense limit: goes through eigsh and its solve callback
    seen = []
    compute_spectrum(mesh, 20, cache=False, solver="eigsh",
                     progress=lambda f, m: seen.append(f))
    assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)
    calls = [0]

    def cancel():
        calls[0] += 1
        return calls[0] > 5

    with pytest.raises(Cancelled):
        compute_spectrum(mesh, 20, cache=False, solver="eigsh", cancel=cancel)


# ---------------------------------------------------------------- eigenvalue clusters, ratios

@pytest.fixture(scope="module")
def sphere3_spectrum():
    return compute_spectrum(sphere(3), 40, cache=False)


def test_sphere_clusters_have_multiplicity_2l_plus_1(sphere3_spectrum):
    # non-zero eigenvalues: l = 1 (3 times), l = 2 (5), l = 3 (7), l = 4 (9)
    assert eigenvalue_cluster(sphere3_spectrum.evals, 0, rtol=0.02) == (0, 3)
    assert eigenvalue_cluster(sphere3_spectrum.evals, 5, rtol=0.02) == (3, 8)
    assert eigenvalue_cluster(sphere3_spectrum.evals, 8, rtol=0.02) == (8, 15)
    with pytest.raises(IndexError):
        eigenvalue_cluster(sphere3_spectrum.evals, 400)


def test_single_eigenvalue_is_its_own_cluster():
    assert eigenvalue_cluster(np.array([1.0, 2.0, 3.0]), 1) == (1, 2)


def test_log_ratio_of_a_scaled_spectrum_is_constant():
    a = np.array([1.0, 2.0, 5.0, 9.0])
    np.testing.assert_allclose(log_eigenvalue_ratio(a, 3 * a[:3]), np.log(3.0))
    assert log_eigenvalue_ratio(a, 3 * a[:3]).shape == (3,)
