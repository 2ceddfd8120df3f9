"""WKS and HKS: the default grid and the paper text's, the mass identity, invariances, the
shared grid."""

from __future__ import annotations

import types

import numpy as np
import pytest

from wksviewer.core import compute_descriptors, compute_spectrum, energy_grid, hks, time_grid, wks
from wksviewer.core.shapes import bumpy_ellipsoid, sphere
from wksviewer.core.signatures import (MARGIN, MARGIN_NAMES, PAPER_TEXT_MARGIN, TimeGrid,
                                      heat_filters, hks_filters, log_normal_filters, wks_filters)


@pytest.fixture(scope="module")
def mesh():
    return bumpy_ellipsoid(4)


@pytest.fixture(scope="module")
def spectrum(mesh):
    return compute_spectrum(mesh, 60, cache=False)


def rotation(seed: int = 1) -> np.ndarray:
    """A random proper rotation (3, 3)."""
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_default_grid_is_the_whole_range_at_cell_centres(spectrum):
    # the default reading, computed here from the eigenvalues alone: M cells of width
    # δ = (log λ_N − log λ_1)/M tile [log λ_1, log λ_N]; the energies are their centres;
    # σ = 7δ
    log_e1, log_en = np.log(spectrum.evals[0]), np.log(spectrum.evals[-1])
    edges = np.linspace(log_e1, log_en, 100 + 1)
    centres = (edges[:-1] + edges[1:]) / 2
    width = edges[1] - edges[0]
    grid = energy_grid(spectrum)
    assert MARGIN == 0 and grid.margin == 0 and len(grid) == 100
    np.testing.assert_allclose(grid.energies, centres, rtol=0, atol=1e-12)
    assert grid.delta == pytest.approx(width, rel=1e-12)
    assert grid.sigma == pytest.approx(7 * width, rel=1e-12)
    assert (grid.e_min, grid.e_max) == pytest.approx((log_e1, log_en), rel=1e-12)
    # ... and it is what every default path uses
    assert np.array_equal(compute_descriptors([spectrum], "wks").axis, grid.energies)
    assert MARGIN_NAMES == {"whole-range": 0.0, "paper-text": 2.0}
    # the authors' MATLAB code spans linspace(log λ_1, log λ_N/1.02, M) with σ = 6 steps: the
    # same span but for its two constants (an end 2.5δ lower at unit area, N = 60 here; a σ
    # 0.85 of ours), so the two grids agree at the low end and within a few δ at the top
    code = np.linspace(log_e1, log_en / 1.02, 100)
    assert abs(code[0] - grid.energies[0]) <= width
    assert 0 < grid.energies[-1] - code[-1] < 0.02 * log_en + width


def test_paper_text_grid_follows_its_rule(spectrum):
    grid = energy_grid(spectrum, n_energies=100, sigma_steps=7, margin=PAPER_TEXT_MARGIN)
    log_e1, log_en = np.log(spectrum.evals[0]), np.log(spectrum.evals[-1])
    assert len(grid) == 100
    assert np.isclose(grid.sigma, 7 * grid.delta)
    # e_min = log E_1 + 2σ, e_max = log E_N − 2σ, δ = (e_max − e_min)/M
    assert np.isclose(grid.e_min, log_e1 + 2 * grid.sigma)
    assert np.isclose(grid.e_max, log_en - 2 * grid.sigma)
    assert np.isclose(grid.delta, (grid.e_max - grid.e_min) / 100)
    assert np.isclose(grid.delta, (log_en - log_e1) / (100 + 4 * 7))  # the circle solved
    # energies are the centres of the M cells of [e_min, e_max]
    np.testing.assert_allclose(np.diff(grid.energies), grid.delta)
    assert np.isclose(grid.energies[0] - grid.delta / 2, grid.e_min)
    assert np.isclose(grid.energies[-1] + grid.delta / 2, grid.e_max)


def test_shared_grid_lies_inside_both_spectra(spectrum):
    other = compute_spectrum(bumpy_ellipsoid(4, seed=3), 40, cache=False)
    grid = energy_grid(spectrum, other)
    assert np.isclose(grid.log_e1, np.log(max(spectrum.evals[0], other.evals[0])))
    assert np.isclose(grid.log_en, np.log(min(spectrum.evals[-1], other.evals[-1])))
    pair = compute_descriptors([spectrum, other], "wks")
    assert pair.values[0].shape[1] == pair.values[1].shape[1] == 100
    np.testing.assert_array_equal(pair.axis, grid.energies)


def test_wks_mass_identity(spectrum):
    values = wks(spectrum, energy_grid(spectrum))
    np.testing.assert_allclose(spectrum.mass @ values, 1.0, rtol=1e-10)
    assert (values >= 0).all()


def test_wks_matches_equation_10_written_out(spectrum):
    grid = energy_grid(spectrum, n_energies=20, sigma_steps=5)
    e = grid.energies[7]
    g = np.exp(-(e - np.log(spectrum.evals)) ** 2 / (2 * grid.sigma ** 2))
    direct = (spectrum.evecs ** 2 @ g) / g.sum()
    np.testing.assert_allclose(wks(spectrum, grid)[:, 7], direct, rtol=1e-10)
    np.testing.assert_allclose(wks_filters(spectrum.evals, grid).sum(axis=0), 1.0)


def test_hks_and_scaled_hks(spectrum):
    grid = time_grid(spectrum)
    assert np.isclose(grid.times[0], 4 * np.log(10) / spectrum.evals[-1])
    assert np.isclose(grid.times[-1], 4 * np.log(10) / spectrum.evals[0])
    raw = hks(spectrum, grid)
    t = grid.times[10]
    np.testing.assert_allclose(raw[:, 10], spectrum.evecs ** 2 @ np.exp(-spectrum.evals * t))
    scaled = hks(spectrum, grid, scaled=True)
    # Sun et al.'s heat trace runs over the whole spectrum: the zero eigenvalue adds e^0 = 1
    trace = spectrum.n_components + np.exp(-np.outer(spectrum.evals, grid.times)).sum(axis=0)
    np.testing.assert_allclose(scaled, raw / trace, rtol=1e-12)
    np.testing.assert_allclose(spectrum.mass @ scaled, (trace - spectrum.n_components) / trace,
                               rtol=1e-10)


def test_scaled_hks_divides_by_the_whole_heat_trace_of_two_components():
    # independent of the eigensolver: the heat operator exp(−t M⁻¹L) of a two-sphere mesh, whose
    # trace is Sun et al.'s heat trace over the whole spectrum (the two zero modes add 1 each)
    import scipy.linalg

    from wksviewer.core import mesh_from_arrays
    from wksviewer.core.laplacian import build_operators

    from wksviewer.core.shapes import icosphere

    parts = [icosphere(1, radius=r) for r in (1.0, 0.5)]
    vertices = np.concatenate([parts[0].vertices, parts[1].vertices + [3.0, 0, 0]])
    faces = np.concatenate([parts[0].faces, parts[1].faces + parts[0].n_vertices])
    mesh = mesh_from_arrays(vertices, faces, "two spheres")
    s = compute_spectrum(mesh, 60, cache=False)
    assert s.n_components == 2
    t = time_grid(s).times[-1]  # large t: the eigenpairs above the 60 computed add nothing
    ops = build_operators(mesh)
    mass = ops.mass / ops.mass.sum()  # unit area; the cotangent L is scale-free
    heat = scipy.linalg.expm(-t * ops.stiffness.toarray() / mass[:, None])
    component = np.repeat([0, 1], [parts[0].n_vertices, parts[1].n_vertices])
    constant = 1.0 / np.bincount(component, weights=mass)[component]  # Σ φ_0² of the zero modes
    expected = (np.diag(heat) / mass - constant) / np.trace(heat)
    scaled = hks(s, TimeGrid(np.array([t])), scaled=True)[:, 0]
    # (the small sphere has all but decayed: compare against the largest value)
    np.testing.assert_allclose(scaled, expected, rtol=1e-8, atol=1e-9 * expected.max())


@pytest.mark.parametrize("kind", ["wks", "hks", "shks"])
def test_invariant_under_rotation_translation_and_scale(mesh, spectrum, kind):
    moved = mesh.with_vertices(2.5 * mesh.vertices @ rotation(4).T + [3.0, -1.0, 7.0])
    spectrum_moved = compute_spectrum(moved, 60, cache=False)
    np.testing.assert_allclose(spectrum_moved.evals, spectrum.evals, rtol=1e-9)
    a = compute_descriptors([spectrum], kind).values[0]
    b = compute_descriptors([spectrum_moved], kind).values[0]
    np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-6 * np.abs(a).max())


def test_bad_grid_arguments(spectrum):
    with pytest.raises(ValueError, match="sigma_steps"):
        energy_grid(spectrum, sigma_steps=0)
    with pytest.raises(ValueError, match="n_energies"):
        energy_grid(spectrum, n_energies=0)
    with pytest.raises(ValueError, match="margin"):
        energy_grid(spectrum, margin=-1)
    with pytest.raises(ValueError, match="unknown descriptor"):
        compute_descriptors([spectrum], "xyz")


# ---------------------------------------------------------------- the teaching plots' filter curves

@pytest.fixture(scope="module")
def sphere_spectrum():
    return compute_spectrum(sphere(3), 40, cache=False)


def test_log_normal_filters_are_eq10_before_normalization(sphere_spectrum):
    grid = energy_grid(sphere_spectrum, n_energies=20)
    curves = log_normal_filters(sphere_spectrum.evals, grid.energies, grid.sigma)
    # normalizing each column over the eigenvalues gives the core's C_e-weighted filters
    np.testing.assert_allclose(curves / curves.sum(axis=0, keepdims=True),
                               wks_filters(sphere_spectrum.evals, grid), rtol=1e-9, atol=1e-300)


def test_log_normal_filter_peaks_at_its_energy():
    energies = np.array([1.0, 2.5])
    lambdas = np.exp(np.array([1.0, 2.5, 2.5 + 0.3]))
    curves = log_normal_filters(lambdas, energies, sigma=0.3)
    assert curves[0, 0] == pytest.approx(1.0)
    assert curves[1, 1] == pytest.approx(1.0)
    assert curves[2, 1] == pytest.approx(np.exp(-0.5))  # one σ away


def test_heat_filters_are_the_hks_weights(sphere_spectrum):
    grid = time_grid(sphere_spectrum, n_times=10)
    np.testing.assert_allclose(heat_filters(sphere_spectrum.evals, grid.times),
                               hks_filters(sphere_spectrum.evals, grid))
    curves = heat_filters(np.array([1.0, 10.0]), np.array([0.1]))
    np.testing.assert_allclose(curves[:, 0], np.exp([-0.1, -1.0]))


def test_a_grid_that_cannot_be_made_says_why():
    # a one-triangle mesh's spectrum: one distinct eigenvalue; alone it is not "the spectra"
    flat = types.SimpleNamespace(evals=np.array([1.5, 1.5]))
    wide = types.SimpleNamespace(evals=np.array([1.0, 5.0]))
    high = types.SimpleNamespace(evals=np.array([6.0, 9.0]))
    with pytest.raises(ValueError, match=r"^the spectrum has only one distinct non-zero "
                                         r"eigenvalue \(λ = 1.5, 2 eigenpairs\)"):
        energy_grid(flat)
    with pytest.raises(ValueError, match="share no eigenvalue range: B's spectrum has only one"):
        energy_grid(wide, flat)
    with pytest.raises(ValueError, match="share no eigenvalue range: the largest first "
                                         "eigenvalue, 6, is above the smallest last one, 5"):
        energy_grid(wide, high)
