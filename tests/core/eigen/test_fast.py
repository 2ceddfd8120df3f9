"""The certified fast eigensolver against dense LAPACK, analytic spectra and the fallback."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import trimesh
from threadpoolctl import threadpool_limits

from wksviewer.core.eigen import certificate as certificate_module
from wksviewer.core.eigen import fast as fast_module
from wksviewer.core.eigen import ordering, products, refinement, supernodal
from wksviewer.core.eigen.orthogonalization import orthonormalize
from wksviewer.core.eigen.products import BlockProduct
from wksviewer.core.eigen import (DENSE_LIMIT, CertificationWarning, SOLVERS,
                                         eigsh_lowest, solve_lowest)
from wksviewer.core.eigen.certificate import CertificationError, count_below
from wksviewer.core.eigen.fast import fast_lowest
from wksviewer.core.progress import Cancelled
from wksviewer.core.laplacian import cotan_laplacian, lumped_mass
from wksviewer.core.mesh import mesh_from_arrays
from wksviewer.core.spectrum import compute_spectrum


def operators(vertices, faces):
    """Cotangent L and lumped M of the mesh scaled to unit area."""
    mass = lumped_mass(vertices, faces)
    return cotan_laplacian(vertices, faces).tocsc(), mass / mass.sum()


def dense_eigh(stiffness, mass, k=None, vectors=False):
    """LAPACK on M^-1/2 L M^-1/2 (M is diagonal), one BLAS thread: on a shared 2-core
    machine two OpenBLAS threads made this 20x slower."""
    scale = 1.0 / np.sqrt(mass)
    matrix = stiffness.toarray() * scale[:, None] * scale[None, :]
    subset = None if k is None else [0, k - 1]
    with threadpool_limits(1):
        result = scipy.linalg.eigh(matrix, subset_by_index=subset, eigvals_only=not vectors)
    if vectors:
        return result[0], result[1] * scale[:, None]
    return result


def dense_reference(stiffness, mass, k):
    return dense_eigh(stiffness, mass, k)


def relative_difference(evals, reference):
    # zero modes are compared on the scale of the largest eigenvalue (as the zero test is)
    return np.abs(evals - reference) / np.maximum(np.abs(reference), 1e-3 * reference[-1])


def assert_eigenpairs(stiffness, mass, evals, evecs):
    gram = evecs.T @ (mass[:, None] * evecs)
    assert np.abs(gram - np.eye(evals.size)).max() < 1e-10
    residual = stiffness @ evecs - (mass[:, None] * evecs) * evals
    scale = np.maximum(np.abs(evals), 1e-3 * evals[-1]) * np.linalg.norm(mass[:, None] * evecs,
                                                                         axis=0)
    # the solver promises residuals below RESIDUAL_LIMIT = 1e-6 and certifies the eigenvalue
    # error separately (the callers compare eigenvalues with a reference to 1e-8)
    assert (np.linalg.norm(residual, axis=0) / scale).max() < 1e-6
    assert (np.diff(evals) >= 0).all()


def sphere(subdivisions=3):
    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(ico.vertices, float), np.asarray(ico.faces, np.int64)


def square_grid(cells=40):
    """The unit square as a triangulated grid: a mesh with boundary."""
    t = np.linspace(0.0, 1.0, cells + 1)
    x, y = np.meshgrid(t, t, indexing="ij")
    vertices = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
    p = (i * (cells + 1) + j).ravel()
    q, r, s = p + cells + 1, p + 1, p + cells + 2
    faces = np.concatenate([np.stack([p, q, s], 1), np.stack([p, s, r], 1)])
    return vertices, faces


def three_components():
    """Three icospheres of different sizes, apart: three zero eigenvalues."""
    parts, faces, offset = [], [], 0
    for radius, centre in ((1.0, 0.0), (0.7, 3.0), (1.3, 7.0)):
        v, f = sphere(3)
        parts.append(v * radius + [centre, 0.0, 0.0])
        faces.append(f + offset)
        offset += v.shape[0]
    return np.concatenate(parts), np.concatenate(faces)


@pytest.fixture(autouse=True)
def solves_in_the_kernels(monkeypatch):
    """The meshes here are below KERNELS_MIN, where the solver leaves the numba kernels out;
    the kernels are what most of these tests check, so they are used at every size (the
    tests of the path without them say so)."""
    monkeypatch.setattr(fast_module, "KERNELS_MIN", 0)


@pytest.fixture(scope="module")
def sphere_problem():
    stiffness, mass = operators(*sphere(3))
    return stiffness, mass, dense_reference(stiffness, mass, 64)


def test_registered_and_used_by_auto_above_the_dense_limit():
    assert SOLVERS["fast"] is fast_lowest
    stiffness, mass = operators(*sphere(4))
    assert stiffness.shape[0] > DENSE_LIMIT
    with warnings.catch_warnings():
        warnings.simplefilter("error", CertificationWarning)
        evals, evecs, used = solve_lowest(stiffness, mass, 30)
    assert used == "fast"
    reference, _ = eigsh_lowest(stiffness, mass, 30)
    assert relative_difference(evals, reference).max() < 1e-8
    assert_eigenpairs(stiffness, mass, evals, evecs)


def test_sphere_multiplicities_come_out_exactly(sphere_problem):
    stiffness, mass, reference = sphere_problem
    k = 49  # l = 0 … 6
    evals, evecs = fast_lowest(stiffness, mass, k)
    assert relative_difference(evals, reference[:k]).max() < 1e-8
    assert_eigenpairs(stiffness, mass, evals, evecs)
    # unit area: the round sphere's eigenvalues are 4π·l(l+1) with multiplicity 2l+1
    degree = np.rint(0.5 * (np.sqrt(1.0 + 4.0 * evals / (4.0 * np.pi)) - 1.0)).astype(int)
    assert np.bincount(degree).tolist() == [2 * l + 1 for l in range(7)]
    analytic = 4.0 * np.pi * degree * (degree + 1.0)
    assert np.abs(evals[1:] - analytic[1:]).max() / analytic[-1] < 0.08  # 642 vertices


@pytest.mark.parametrize("k", [20, 37])
def test_band_edge_inside_a_degenerate_cluster(sphere_problem, k):
    # k = 20 cuts the l = 4 cluster (indices 16 … 24) after 4 of its 9 pairs; k = 37 cuts the
    # l = 6 cluster (36 … 48) after one of 13, more than the guard band of 10 can hold
    stiffness, mass, reference = sphere_problem
    evals, evecs, certificate = fast_lowest(stiffness, mass, k, return_certificate=True)
    assert relative_difference(evals, reference[:k]).max() < 1e-8
    assert_eigenpairs(stiffness, mass, evals, evecs)
    assert certificate.count_below == certificate.returned_below >= k
    assert reference[certificate.returned_below - 1] < certificate.count_shift
    assert reference[certificate.returned_below] > certificate.count_shift
    # the vectors cut out of the cluster lie in its eigenspace: none is doubled or foreign
    first = np.searchsorted(evals, evals[-1] * (1 - 1e-3))
    _, full = dense_eigh(stiffness, mass, vectors=True)
    in_cluster = np.abs(reference - evals[-1]) < 1e-3 * evals[-1]
    basis = full[:, np.flatnonzero(in_cluster)]
    part = evecs[:, first:]
    projection = basis @ (basis.T @ (mass[:, None] * part))
    assert np.abs(projection - part).max() < 1e-6 * np.abs(part).max()


def test_mesh_with_boundary_matches_dense_and_the_neumann_square():
    stiffness, mass = operators(*square_grid(40))
    k = 40
    evals, evecs = fast_lowest(stiffness, mass, k)
    reference = dense_reference(stiffness, mass, k)
    assert relative_difference(evals, reference).max() < 1e-8
    assert_eigenpairs(stiffness, mass, evals, evecs)
    # Neumann eigenvalues of the unit square: π²(i² + j²)
    i, j = np.meshgrid(np.arange(10), np.arange(10))
    analytic = np.sort((np.pi ** 2 * (i ** 2 + j ** 2)).ravel())[:k]
    assert abs(evals[0]) < 1e-8 * evals[-1]
    assert np.abs(evals[1:] - analytic[1:]).max() / analytic[-1] < 0.02


def test_three_components_at_the_solver_and_through_compute_spectrum(tmp_path):
    vertices, faces = three_components()
    stiffness, mass = operators(vertices, faces)
    k = 40
    reference = dense_reference(stiffness, mass, k + 3)
    evals, evecs = fast_lowest(stiffness, mass, k)
    assert relative_difference(evals, reference[:k]).max() < 1e-8
    assert_eigenpairs(stiffness, mass, evals, evecs)
    assert (np.abs(evals) < 1e-8 * evals[-1]).sum() == 3

    mesh = mesh_from_arrays(vertices, faces, name="three spheres")
    assert mesh.n_vertices > DENSE_LIMIT
    spectrum = compute_spectrum(mesh, k=k, cache=tmp_path)
    assert spectrum.solver == "fast"
    assert spectrum.n_components == 3
    assert relative_difference(spectrum.evals, reference[3:k + 3]).max() < 1e-8


def test_residual_estimates_equal_the_explicit_residuals(sphere_problem):
    # a Krylov basis built as the solver builds it, stopped early so that most Ritz pairs
    # have not converged: the estimate from one product with the next block is exact where
    # they have not, and where they have both are below the basis's rounding
    stiffness, mass, _ = sphere_problem
    rng = np.random.default_rng(3)
    shift = -2.0 * np.pi
    shifted = (stiffness - shift * sp.diags(mass)).tocsc()
    factorization = supernodal.Factorization(shifted)
    n, b = stiffness.shape[0], 8
    V = np.empty((n, 200), order="F")
    T = np.zeros((200, 200))
    V[:, :b], _, _ = orthonormalize(V, 0, rng.standard_normal((n, b)), mass)
    m = b
    while True:
        W = factorization.solve(mass[:, None] * V[:, m - b:m], None)
        Q, C, R = orthonormalize(V, m, W, mass, recent=2 * b)
        T[:m, m - b:m] = C
        if m == 104:
            break  # Q, R: the next block, OP V = V T + Q R E_lastᵀ
        V[:, m:m + b], T[m:m + b, m - b:m] = Q, R
        m += b
    theta, Y = scipy.linalg.eigh(0.5 * (T[:m, :m] + T[:m, :m].T))
    theta, Y = theta[::-1][:40], Y[:, ::-1][:, :40]
    estimate = fast_module.ritz_residuals(BlockProduct(shifted), mass, Q, R, Y[m - b:m], theta)
    ritz = shift + 1.0 / theta
    X = V[:, :m] @ Y
    explicit = stiffness @ X - (mass[:, None] * X) * ritz
    explicit = np.sqrt((explicit ** 2 / mass[:, None]).sum(axis=0))
    scale = np.maximum(ritz, 1e-3 * ritz[-1])
    unconverged = explicit > 1e-8 * scale
    assert 10 < unconverged.sum() < 40
    assert np.allclose(estimate[unconverged], explicit[unconverged], rtol=1e-5)
    assert (np.abs(estimate - explicit) <= 1e-5 * explicit + 1e-8 * scale).all()


def test_block_product_equals_scipy(monkeypatch):
    stiffness, _ = operators(*sphere(4))
    X = np.asfortranarray(np.random.default_rng(0).standard_normal((stiffness.shape[0], 24)))
    for threshold in (0, 10 ** 12):  # two halves at once, and one thread
        monkeypatch.setattr(products, "PARALLEL_PRODUCT_MIN", threshold)
        product = BlockProduct(stiffness)
        assert np.allclose(product @ X, stiffness @ X, rtol=1e-14, atol=1e-12)
        assert np.allclose(product @ X[:, 3], stiffness @ X[:, 3], rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("ordered", [False, True])
def test_count_below_is_sylvesters_inertia(sphere_problem, ordered):
    stiffness, mass, reference = sphere_problem
    order = ordering.fill_reducing_order(stiffness) if ordered else None
    assert (order is not None) == ordered
    for shift in (0.5 * (reference[15] + reference[16]), 0.5 * (reference[35] + reference[36]),
                  -1.0):
        assert count_below(stiffness, mass, shift, order=order) == int((reference < shift).sum())


def test_cancel_stops_it(sphere_problem):
    stiffness, mass, _ = sphere_problem
    calls = []

    def cancel():
        calls.append(1)
        return len(calls) > 3

    with pytest.raises(Cancelled):
        fast_lowest(stiffness, mass, 40, cancel=cancel)
    assert len(calls) == 4  # raised at the first check that said yes


def test_progress_names_each_step_and_grows_with_the_basis(sphere_problem):
    stiffness, mass, _ = sphere_problem
    seen = []
    fast_lowest(stiffness, mass, 30, progress=lambda fraction, message: seen.append(
        (fraction, message)))
    fractions = [fraction for fraction, _ in seen]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0
    assert all(0.0 <= f <= 1.0 for f in fractions)
    assert all(b >= a for a, b in zip(fractions, fractions[1:]))
    messages = [message for _, message in seen]
    # the ordering and the factorization are said before they start, and each block of the
    # basis moves the bar before the first Rayleigh–Ritz step can say how many converged
    assert "METIS" in messages[0] and "factorizing" in messages[1]
    growing = [f for f, message in seen if "(0 of 30" in message]
    assert len(growing) >= 3 and growing[-1] > growing[0]
    assert any("counting the eigenvalues" in message for message in messages)


def test_limited_to_one_thread_it_solves_in_one(sphere_problem, monkeypatch):
    # two spectra at once, one thread each: the solver must not start its helper thread
    stiffness, mass, reference = sphere_problem
    monkeypatch.setattr(supernodal, "PARALLEL_SOLVE_MIN", 0)
    monkeypatch.setattr(products, "PARALLEL_PRODUCT_MIN", 0)

    def no_helper(first, second):
        raise AssertionError("a second thread was used")

    monkeypatch.setattr(supernodal, "in_parallel", no_helper)
    monkeypatch.setattr(products, "in_parallel", no_helper)
    with threadpool_limits(1):
        evals, evecs = fast_lowest(stiffness, mass, 30)
    assert relative_difference(evals, reference[:30]).max() < 1e-8
    # and with two it uses them (the sphere's factor splits). Said to the solver, not set in
    # BLAS: threadpoolctl's limits are process-wide, and a thread of an earlier test still
    # inside a limit of its own can leave the count at one after the limit above ends (seen
    # twice in full CI runs: "DID NOT RAISE"; see the lead's note on serial_blas)
    monkeypatch.setattr(fast_module, "blas_threads", lambda: 2)
    with pytest.raises(AssertionError, match="second thread"):
        fast_lowest(stiffness, mass, 30)


def test_uncertified_result_raises(sphere_problem):
    stiffness, mass, _ = sphere_problem
    with pytest.raises(CertificationError, match="Krylov basis"):
        fast_lowest(stiffness, mass, 40, max_basis=45)


def test_certification_failure_falls_back_to_eigsh_and_warns():
    stiffness, mass = operators(*sphere(4))
    with pytest.warns(CertificationWarning, match="could not certify"):
        evals, evecs, used = solve_lowest(stiffness, mass, 30, solver_options={"max_basis": 40})
    assert used.startswith("eigsh (fallback: no certificate within a Krylov basis")
    reference, _ = eigsh_lowest(stiffness, mass, 30)
    assert np.allclose(evals, reference, rtol=1e-12, atol=1e-9)
    assert_eigenpairs(stiffness, mass, evals, evecs)


def test_bad_input_is_refused():
    stiffness, mass = operators(*sphere(2))
    with pytest.raises(ValueError, match="0 < k < n"):
        fast_lowest(stiffness, mass, stiffness.shape[0])
    with pytest.raises(ValueError, match="mass"):
        fast_lowest(stiffness, np.zeros_like(mass), 5)


@pytest.mark.parametrize("ordered", [False, True])
@pytest.mark.parametrize("shift", [-1.0, 250.0])
def test_block_solves_equal_superlu_for_definite_and_indefinite_shifts(shift, ordered):
    # the supernodal kernel (a symmetric factorization) against SciPy's own solve, with
    # SuperLU's ordering and with nested dissection
    stiffness, mass = operators(*sphere(3))
    matrix = (stiffness - shift * sp.diags(mass)).tocsc()
    order = ordering.fill_reducing_order(stiffness) if ordered else None
    factorization = supernodal.Factorization(matrix, order)
    assert factorization._supernodes is not None
    rhs = np.random.default_rng(1).standard_normal((matrix.shape[0], 21))
    ours = factorization.solve(rhs, None)
    theirs = spla.spsolve(matrix, rhs)
    assert np.abs(ours - theirs).max() < 1e-10 * np.abs(theirs).max()


def test_large_graphs_are_ordered_in_a_child_process_that_cancel_stops(monkeypatch):
    # METIS holds the GIL: with a cancel, large graphs go to a child Python (here all)
    stiffness, _ = operators(*sphere(3))
    here = ordering.fill_reducing_order(stiffness)
    monkeypatch.setattr(ordering, "ORDER_IN_CHILD_MIN", 0)
    started = []
    popen = ordering.subprocess.Popen

    def spy(*args, **kwargs):
        started.append(popen(*args, **kwargs))
        return started[-1]

    monkeypatch.setattr(ordering.subprocess, "Popen", spy)
    there = ordering.fill_reducing_order(stiffness, cancel=lambda: False)
    assert len(started) == 1 and started[0].returncode == 0
    assert np.array_equal(np.sort(there), np.arange(stiffness.shape[0]))
    assert np.array_equal(there, here)  # seeded: the same order
    with pytest.raises(Cancelled):
        ordering.fill_reducing_order(stiffness, cancel=lambda: True)
    assert started[1].returncode is not None  # the child did not outlive the cancel


@pytest.mark.parametrize("components", [1, 3])
def test_block_solves_on_two_cores_equal_superlu(monkeypatch, components):
    # the factor split into two independent subtrees and the top separator (small factors
    # are solved in one thread unless told otherwise)
    monkeypatch.setattr(supernodal, "PARALLEL_SOLVE_MIN", 0)
    stiffness, mass = operators(*sphere(3))
    stiffness = sp.block_diag([stiffness] * components, format="csc")
    mass = np.tile(mass, components)
    matrix = (stiffness + 0.5 * sp.diags(mass)).tocsc()
    factorization = supernodal.Factorization(
        matrix, ordering.fill_reducing_order(stiffness))
    if components == 1:  # (several components may interleave in the postorder: no split)
        assert factorization._split is not None
        middle, top = factorization._split
        assert 0 < middle < top < factorization._supernodes[0].size
    rhs = np.random.default_rng(3).standard_normal((matrix.shape[0], 21))
    ours = factorization.solve(rhs, None)
    theirs = spla.spsolve(matrix, rhs)
    assert np.abs(ours - theirs).max() < 1e-10 * np.abs(theirs).max()


def test_block_solves_with_off_diagonal_pivots():
    # zeros on the diagonal force SuperLU off it (perm_r ≠ perm_c): the solves stay right
    rng = np.random.default_rng(2)
    swap = np.array([[0.0, 1.0], [1.0, 0.0]])
    blocks = [swap * rng.uniform(1, 2)] * 10 + [np.eye(3) * rng.uniform(1, 2, 3)[:, None]]
    dense = scipy.linalg.block_diag(*blocks)
    order = rng.permutation(dense.shape[0])
    for factorization in (supernodal.Factorization(sp.csc_matrix(dense)),
                          supernodal.Factorization(sp.csc_matrix(dense), order)):
        rhs = rng.standard_normal((dense.shape[0], 5))
        assert np.abs(dense @ factorization.solve(rhs, None) - rhs).max() < 1e-12


def test_error_bounds_are_kato_temple_where_eigenvalues_are_apart():
    # L = diag(1 … 20), M = I: perturb eigenvector 5 towards 6 and measure ρ, η directly
    n = 20
    stiffness = sp.diags(np.arange(1.0, n + 1.0)).tocsc()
    mass = np.ones(n)
    X = np.eye(n)[:, :8].copy()
    X[5, 4] = 1e-3  # x_4 = e_4 + 1e-3 e_5: λ = 5, neighbours 4 and 6
    X[:, 4] /= np.linalg.norm(X[:, 4])
    X[:, 5] = np.eye(n)[:, 5] - 1e-3 * np.eye(n)[:, 4]
    X[:, 5] /= np.linalg.norm(X[:, 5])
    rho, eta = certificate_module.residuals(stiffness, mass, X)
    bound = certificate_module.error_bounds(rho, eta, 8.5)
    error = np.abs(rho - np.arange(1.0, 9.0))
    assert (error <= bound * (1 + 1e-9) + 1e-15).all()
    assert bound[4] < 1e-2 * eta[4]  # quadratic: η² / gap, not η
    # two overlapping intervals form a cluster: its residual norm (Σ η²)^½ over its gap to
    # the rest, or that norm itself where the gap is not larger
    eta2 = np.array([1e-8, 1e-8])
    apart = certificate_module.error_bounds(np.array([1.0, 1.0 + 1e-9, 3.0]),
                                           np.array([1e-8, 1e-8, 1e-8]), 4.0)
    np.testing.assert_allclose(apart[:2], 2e-16 / (3.0 - 1e-8 - (1.0 + 1e-9)), rtol=1e-6)
    close = certificate_module.error_bounds(np.array([1.0, 1.0 + 1e-9]), eta2,
                                           1.0 + 1.5e-8)
    np.testing.assert_allclose(close, np.sqrt(2) * 1e-8)


def test_the_eigsh_reference_is_accurate_on_three_components():
    # a shift near 0 made the three zero modes 1e8 in ARPACK's operator and cost the other
    # pairs their accuracy (residuals of 4e-4 at 20k vertices); the reference must match LAPACK
    stiffness, mass = operators(*three_components())
    k = 40
    evals, evecs = eigsh_lowest(stiffness, mass, k)
    reference = dense_reference(stiffness, mass, k)
    assert relative_difference(evals, reference).max() < 1e-8
    assert_eigenpairs(stiffness, mass, evals, evecs)
    residual = stiffness @ evecs - (mass[:, None] * evecs) * evals
    scale = np.maximum(np.abs(evals), 1e-3 * evals[-1]) * np.linalg.norm(mass[:, None] * evecs,
                                                                         axis=0)
    assert (np.linalg.norm(residual, axis=0) / scale).max() < 1e-9


def test_an_interior_shift_that_cannot_be_certified_restarts_below_the_spectrum(
        sphere_problem, monkeypatch, caplog):
    """Where the first certificate with σ inside the spectrum fails, the solve starts again
    with σ below it (the definite shift) and its result is certified; the certificate and the
    log say so, and why."""
    stiffness, mass, reference = sphere_problem
    monkeypatch.setattr(fast_module, "INTERIOR_MIN_K", 30)
    caplog.set_level("INFO", logger="wksviewer.core.eigen.fast")
    real, calls = fast_module.certify, []

    def first_fails(*args, **kwargs):
        calls.append(args[3])
        return "residual 2.0e-06 above 1e-06" if len(calls) == 1 else real(*args, **kwargs)

    monkeypatch.setattr(fast_module, "certify", first_fails)
    messages = []
    evals, evecs, certificate = fast_lowest(stiffness, mass, 36, return_certificate=True,
                                            progress=lambda f, m: messages.append(m))
    assert len(calls) == 2
    assert any(m.startswith("restarting with σ below the spectrum") for m in messages)
    assert relative_difference(evals, reference[:36]).max() < 1e-8
    assert certificate.max_relative_error <= 1e-8
    assert certificate.restart.startswith("residual 2.0e-06 above 1e-06, basis ")
    assert certificate.shift == fast_module.definite_shift(mass) < 0
    restarts = [r for r in caplog.records if "restarting with σ below" in r.getMessage()]
    assert len(restarts) == 1 and restarts[0].levelname == "INFO"
    assert "residual 2.0e-06" in restarts[0].getMessage()


def test_a_certified_interior_basis_says_it_was_not_restarted(sphere_problem, monkeypatch):
    stiffness, mass, _ = sphere_problem
    monkeypatch.setattr(fast_module, "INTERIOR_MIN_K", 30)
    _, _, certificate = fast_lowest(stiffness, mass, 36, return_certificate=True)
    assert certificate.restart is None
    assert certificate.shift == fast_module.interior_shift(mass, 36) > 0


def test_the_shift_is_inside_the_spectrum_only_from_interior_min_k(sphere_problem):
    stiffness, mass, reference = sphere_problem
    below = fast_module.definite_shift(mass)
    assert fast_module.INTERIOR_MIN_K == 200
    assert fast_module.krylov_shifts(mass, 199) == (
        (False, below), (True, fast_module.interior_shift(mass, 199)))
    assert fast_module.krylov_shifts(mass, 200) == (
        (True, fast_module.interior_shift(mass, 200)), (False, below))
    evals, _, certificate = fast_lowest(stiffness, mass, 36, return_certificate=True)
    assert certificate.shift == below and certificate.restart is None
    assert relative_difference(evals, reference[:36]).max() < 1e-8


def test_refine_removes_what_lies_along_high_eigenvectors(sphere_problem):
    """The interior shift's rounding, as refine meets it: the lowest pairs (the zero mode,
    λ₂) contaminated along eigenvectors far above them. One definite inverse-iteration step
    and Rayleigh–Ritz take the residual down by orders, keep X M-orthonormal and leave the
    Ritz values those of the dense solver."""
    stiffness, mass, _ = sphere_problem
    evals, evecs = dense_eigh(stiffness, mass, vectors=True)
    j = 40
    X = np.asfortranarray(evecs[:, :j].copy())
    rng = np.random.default_rng(3)
    high = evecs[:, 300:] @ rng.standard_normal(evecs.shape[1] - 300)
    high /= np.sqrt(mass @ high ** 2)
    bad = np.array([0, 1, 5])
    X[:, bad] += 1e-5 * high[:, None] * rng.standard_normal(3)
    X[:, bad] -= X[:, 6:] @ (X[:, 6:].T @ (mass[:, None] * X[:, bad]))
    q, _ = np.linalg.qr(np.sqrt(mass)[:, None] * X[:, bad])  # M-orthonormal again
    X[:, bad] = q / np.sqrt(mass)[:, None]
    rho, eta = certificate_module.residuals(stiffness, mass, X)
    floor = 1e-3 * rho.max()
    before = eta[bad] / np.maximum(rho[bad], floor)
    assert before.min() > 1e-4
    lu = spla.splu((stiffness - fast_module.definite_shift(mass) * sp.diags(mass)).tocsc())
    theta = refinement.refine(stiffness, mass, X, bad, lu.solve)
    rho, eta = certificate_module.residuals(stiffness, mass, X)
    after = eta[bad] / np.maximum(rho[bad], floor)
    assert after.max() < 1e-3 * before.min()
    assert np.abs(X.T @ (mass[:, None] * X) - np.eye(j)).max() < 1e-12
    assert np.allclose(np.sort(theta), evals[bad], rtol=1e-8, atol=1e-9)


def test_pairs_short_of_the_residual_limit_are_refined_then_certified(sphere_problem,
                                                                      monkeypatch):
    """With σ inside the spectrum, a pair whose explicit residual is above the limit (as the
    zero mode's at 150k vertices) is refined, its residual computed again, and the result
    certified without a restart."""
    stiffness, mass, reference = sphere_problem
    monkeypatch.setattr(fast_module, "INTERIOR_MIN_K", 30)
    real, calls = certificate_module.residuals, []

    def first_too_large(stiffness, mass, X, **kwargs):
        rho, eta = real(stiffness, mass, X, **kwargs)
        calls.append(X.shape[1])
        if len(calls) == 1:
            eta[1] = 3e-6 * rho[1]  # λ₂ short of the limit, as rounding left it at 150k
        return rho, eta

    monkeypatch.setattr(certificate_module, "residuals", first_too_large)
    messages = []
    evals, evecs, certificate = fast_lowest(stiffness, mass, 36, return_certificate=True,
                                            progress=lambda f, m: messages.append(m))
    assert calls[1] == 1  # the refined pair alone, again
    assert certificate.refined == 1 and certificate.restart is None
    assert certificate.shift == fast_module.interior_shift(mass, 36)
    assert any(m.startswith("certifying: refining 1 eigenpairs") for m in messages)
    assert relative_difference(evals, reference[:36]).max() < 1e-8
    assert_eigenpairs(stiffness, mass, evals, evecs)


def test_too_many_pairs_short_of_the_limit_are_not_refined(sphere_problem, monkeypatch):
    stiffness, mass, _ = sphere_problem
    monkeypatch.setattr(fast_module, "INTERIOR_MIN_K", 30)
    real = certificate_module.residuals
    calls = []

    def all_too_large(stiffness, mass, X, **kwargs):
        rho, eta = real(stiffness, mass, X, **kwargs)
        calls.append(X.shape[1])
        if len(calls) == 1:
            eta[:] = 3e-6 * np.maximum(rho, 1e-3 * rho.max())
        return rho, eta

    monkeypatch.setattr(certificate_module, "residuals", all_too_large)
    _, _, certificate = fast_lowest(stiffness, mass, 36, return_certificate=True)
    assert certificate.refined == 0
    assert certificate.restart.startswith("residual 3.0e-06 above 1e-06 (pair ")


def test_the_iteration_stops_where_the_certificate_would_pass():
    """A pair apart from its neighbours needs only its residual below the limit (Kato–Temple
    makes its eigenvalue error η²/g); one inside a cluster needs η itself below the
    tolerance; zero modes are measured on 1e-3 of the largest Ritz value."""
    ritz = np.array([0.0, 10.0, 20.0, 20.0 + 1e-9, 30.0])
    residual = np.array([1e-6, 5e-7, 5e-7, 5e-10, 3e-6])  # absolute
    good = fast_module.would_certify(ritz, residual, 1e-7, 1e-9)
    # zero mode: 1e-6 / (1e-3 · 30) = 3e-5 relative: no; λ = 10: 5e-8 relative, error
    # 2.5e-14: yes; λ = 20 in a cluster: error 5e-7, no; its twin, 5e-10 / 20: yes;
    # λ = 30: 1e-7 relative: yes (at the limit), error 9e-13
    assert good.tolist() == [False, True, False, True, True]
    assert not fast_module.would_certify(ritz, residual * 1.01, 1e-7, 1e-9)[4]


def test_where_sigma_below_the_spectrum_cannot_certify_sigma_inside_it_does():
    # the 2562-vertex sphere, k = 15 (16 with the zero mode: its clusters 1 + 3 + 5 + 7 end at
    # the last): σ below the spectrum converges too slowly for its basis of 100 and the solve
    # fell back to eigsh; it restarts with σ inside the spectrum and is certified
    stiffness, mass = operators(*sphere(4))
    assert stiffness.shape[0] == 2562
    evals, _, certificate = fast_lowest(stiffness, mass, 16, return_certificate=True)
    assert certificate.restart is not None and "no certificate within" in certificate.restart
    assert certificate.shift == fast_module.interior_shift(mass, 16)
    reference, _ = eigsh_lowest(stiffness, mass, 16)
    assert relative_difference(evals, reference).max() < 1e-8


def test_a_first_solve_below_kernels_min_uses_no_numba_kernel_and_agrees_with_them(
        sphere_problem, monkeypatch):
    """A process's first small problem is solved and multiplied by SciPy (a process that
    solves once saves the kernels' loading, and on a fresh install their compile); the
    result is the kernels' to rounding. Its next solve, a large problem, or kernels loaded
    already, use the kernels."""
    stiffness, mass, reference = sphere_problem
    with_kernels, vectors = fast_lowest(stiffness, mass, 25, kernels=True)

    def no_kernel(*args):
        raise AssertionError("a numba kernel was called")

    for module, name in ((supernodal, "_supernode_layout"), (supernodal, "_supernode_fill"),
                         (supernodal, "_forward_kernel"), (supernodal, "_backward_kernel"),
                         (products, "_csr_times_block")):
        monkeypatch.setattr(module, name, no_kernel)
    n = stiffness.shape[0]
    monkeypatch.setattr(fast_module, "KERNELS_MIN", n + 1)
    monkeypatch.setattr(fast_module, "kernels_loaded", lambda: False)
    monkeypatch.setattr(fast_module, "_solved", 0)  # (a new process)
    evals, evecs = fast_lowest(stiffness, mass, 25)
    assert_eigenpairs(stiffness, mass, evals, evecs)
    assert relative_difference(evals, reference[:25]).max() < 1e-8
    assert relative_difference(evals, with_kernels).max() < 1e-12
    # the same eigenspaces (the sphere's eigenvalues come in clusters, 25 = l ≤ 4 whole)
    overlap = vectors.T @ (mass[:, None] * evecs)
    np.testing.assert_allclose(np.linalg.svd(overlap, compute_uv=False), 1.0, atol=1e-8)
    with pytest.raises(AssertionError, match="numba kernel"):
        fast_lowest(stiffness, mass, 25)  # the process's second solve
    for minimum, loaded in ((n, False), (n + 1, True)):
        monkeypatch.setattr(fast_module, "_solved", 0)
        monkeypatch.setattr(fast_module, "KERNELS_MIN", minimum)
        monkeypatch.setattr(fast_module, "kernels_loaded", lambda loaded=loaded: loaded)
        with pytest.raises(AssertionError, match="numba kernel"):
            fast_lowest(stiffness, mass, 25)


def test_one_blas_thread_ends_with_the_last_thread_that_asked_for_it():
    """BLAS's thread count is the process's: where two threads' serial contexts overlap and
    end out of order, the count from before comes back when the last one ends (each
    threadpoolctl context restoring what it found left the process at one thread)."""
    from wksviewer.core.eigen import threads

    with threadpool_limits(2, user_api="blas"):
        assert threads.blas_threads() == 2
        first, second = threads.serial_blas(), threads.serial_blas()
        first.__enter__()
        second.__enter__()  # (another thread's, entered while the first holds one thread)
        assert threads.blas_threads() == 1
        first.__exit__(None, None, None)
        assert threads.blas_threads() == 1  # the second still needs it
        second.__exit__(None, None, None)
        assert threads.blas_threads() == 2
