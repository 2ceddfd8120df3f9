"""The curves of the teaching views (wksviewer.core.teaching)."""

from __future__ import annotations

import numpy as np
import pytest

from wksviewer.core import compute_spectrum, energy_grid, time_grid
from wksviewer.core.shapes import sphere
from wksviewer.core.signatures import hks_filters, wks_filters
from wksviewer.core.teaching import (band_samples, eigenvalue_cluster, heat_filters,
                                     log_eigenvalue_ratio, log_normal_filters)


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


def test_band_samples_spread_inside_the_band():
    picks = band_samples(100, (20, 41), at_most=5)
    np.testing.assert_array_equal(picks, [20, 25, 30, 35, 40])
    assert band_samples(100, None, at_most=3).tolist() == [0, 50, 99]
    assert band_samples(100, (7, 8)).tolist() == [7]


def test_sphere_clusters_have_multiplicity_2l_plus_1(sphere_spectrum):
    # non-zero eigenvalues: l = 1 (3 times), l = 2 (5), l = 3 (7), l = 4 (9)
    assert eigenvalue_cluster(sphere_spectrum.evals, 0, rtol=0.02) == (0, 3)
    assert eigenvalue_cluster(sphere_spectrum.evals, 5, rtol=0.02) == (3, 8)
    assert eigenvalue_cluster(sphere_spectrum.evals, 8, rtol=0.02) == (8, 15)
    with pytest.raises(IndexError):
        eigenvalue_cluster(sphere_spectrum.evals, 400)


def test_single_eigenvalue_is_its_own_cluster():
    assert eigenvalue_cluster(np.array([1.0, 2.0, 3.0]), 1) == (1, 2)


def test_log_ratio_of_a_scaled_spectrum_is_constant():
    a = np.array([1.0, 2.0, 5.0, 9.0])
    np.testing.assert_allclose(log_eigenvalue_ratio(a, 3 * a[:3]), np.log(3.0))
    assert log_eigenvalue_ratio(a, 3 * a[:3]).shape == (3,)
