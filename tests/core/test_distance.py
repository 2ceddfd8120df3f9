"""Eq. (11), L2, best-k matches: hand-computed values and self-matching."""

from __future__ import annotations

import numpy as np
import pytest

from wksviewer.core import best_matches, compute_descriptors, compute_spectrum, l2_distance, wks_distance
from wksviewer.core.distance import rank_of

from wksviewer.core.shapes import bumpy_ellipsoid


def test_wks_distance_by_hand():
    query = np.array([1.0, 2.0, 0.0, 4.0])
    others = np.array([[1.0, 2.0, 0.0, 4.0],   # itself
                       [3.0, 2.0, 0.0, 0.0],   # |−2/4| + 0 + (0/0 → 0) + |4/4|
                       [0.0, 0.0, 1.0, 4.0]])  # 1 + 1 + 1 + 0
    d = wks_distance(query, others, delta=0.5)
    np.testing.assert_allclose(d, [0.0, 0.75, 1.5])
    # a band of columns 1..2 only
    np.testing.assert_allclose(wks_distance(query, others, 0.5, band=(1, 3)), [0, 0, 1.0])


def test_l2_by_hand():
    query = np.array([0.0, 3.0, 4.0])
    others = np.array([[0.0, 0.0, 0.0], [0.0, 3.0, 4.0]])
    np.testing.assert_allclose(l2_distance(query, others), [5.0, 0.0])
    np.testing.assert_allclose(l2_distance(query, others, band=slice(0, 2)), [3.0, 0.0])


def numpy_wks_distance(query, descriptors, delta, start, stop):
    """Eq. (11) written plainly in float64, 0/0 read as 0: the kernels' reference."""
    a = np.asarray(query, np.float64)[None, start:stop]
    b = np.asarray(descriptors, np.float64)[:, start:stop]
    s = a + b
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(s > 0, np.abs(a - b) / np.where(s > 0, s, 1), 0)
    return ratio.sum(axis=1) * delta


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_parallel_kernels_agree_with_plain_numpy(dtype):
    rng = np.random.default_rng(0)
    values = rng.random((500, 30)).astype(dtype)
    values[:, 5] = 0
    fast = wks_distance(values[3], values, 0.1, band=(2, 20))
    fast_l2 = l2_distance(values[3], values, band=(2, 20))
    slow = numpy_wks_distance(values[3], values, 0.1, 2, 20)
    slow_l2 = np.linalg.norm(values[:, 2:20].astype(np.float64) - values[3, 2:20], axis=1)
    np.testing.assert_allclose(fast, slow, rtol=1e-5)
    np.testing.assert_allclose(fast_l2, slow_l2, rtol=1e-5)


def test_rank_counts_the_vertices_ahead_in_distance_then_index_order():
    d = np.array([5.0, 1.0, np.nan, 0.5, 3.0, 1.0])
    order = best_matches(d, d.size)
    assert [rank_of(d, v) for v in order] == list(range(d.size))
    assert rank_of(d, 3) == 0 and rank_of(d, 1) == 1 and rank_of(d, 5) == 2
    assert rank_of(d, 2) == 5  # NaN is never ahead of anything


def test_best_matches_sorted_and_partial():
    d = np.array([5.0, 1.0, np.nan, 0.5, 3.0, 1.0])
    np.testing.assert_array_equal(best_matches(d, 3), [3, 1, 5])
    np.testing.assert_array_equal(best_matches(d, 10), [3, 1, 5, 4, 0, 2])
    assert best_matches(d, 0).size == 0


@pytest.mark.parametrize("kind", ["wks", "hks", "shks"])
def test_best_match_on_own_mesh_is_itself(kind):
    spectrum = compute_spectrum(bumpy_ellipsoid(3), 50, cache=False)
    descriptors = compute_descriptors([spectrum], kind)
    rng = np.random.default_rng(1)
    for vertex in rng.choice(spectrum.n_vertices, 20, replace=False):
        best, distances = descriptors.matches(0, int(vertex), 5)
        assert best[0] == vertex and distances[0] == 0.0
        assert (np.diff(distances) >= 0).all()


def test_band_columns():
    spectrum = compute_spectrum(bumpy_ellipsoid(3), 50, cache=False)
    descriptors = compute_descriptors([spectrum], "wks")
    axis = descriptors.axis
    assert descriptors.band_columns() == (0, 100)
    start, stop = descriptors.band_columns(axis[10], axis[19])
    assert (start, stop) == (10, 20)
    # a band narrower than one step still has a column
    middle = 0.5 * (axis[40] + axis[41])
    start, stop = descriptors.band_columns(middle, middle)
    assert stop - start == 1


@pytest.fixture(scope="module")
def wks_of_a_shape():
    mesh = bumpy_ellipsoid(2)
    spectrum = compute_spectrum(mesh, 60, cache=False)
    return compute_descriptors([spectrum], "wks", n_energies=50).values[0]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("metric", ["wks", "l2"])
def test_the_numpy_path_the_viewer_starts_on_gives_the_kernels_numbers(wks_of_a_shape, dtype,
                                                                        metric):
    """While the numba kernels load (distance.defer_kernels: the viewer's first picks) numpy
    computes the distances: the same numbers to float rounding, the same best matches."""
    from wksviewer.core import distance

    kernels = distance.load_kernels()
    many = np.ascontiguousarray(wks_of_a_shape, dtype)
    for vertex, band in [(0, (0, 50)), (17, (5, 31)), (100, (49, 50))]:
        query = many[vertex]
        numba_out = np.empty(len(many))
        numpy_out = np.empty(len(many))
        if metric == "wks":
            kernels.wks_kernel(query, many, band[0], band[1], 0.3, numba_out)
            distance._wks_numpy(query, many, band[0], band[1], 0.3, numpy_out)
        else:
            kernels.l2_kernel(query, many, band[0], band[1], numba_out)
            distance._l2_numpy(query, many, band[0], band[1], numpy_out)
        rtol = 2e-6 if dtype == np.float32 else 1e-13
        np.testing.assert_allclose(numpy_out, numba_out, rtol=rtol, atol=rtol * numba_out.max())
        assert numpy_out[vertex] == 0.0
        assert np.array_equal(best_matches(numpy_out, 10), best_matches(numba_out, 10))


def test_deferred_kernels_leave_the_distances_to_numpy_until_loaded(monkeypatch):
    from wksviewer.core import distance

    monkeypatch.setattr(distance, "_kernels", None)
    monkeypatch.setattr(distance, "_deferred", True)
    called = []
    monkeypatch.setattr(distance, "_wks_numpy", lambda *a: called.append("numpy"))
    wks_distance(np.ones(3), np.ones((2, 3)))
    assert called == ["numpy"] and not distance.kernels_loaded()
    distance.load_kernels_in_background().join(120)
    assert distance.kernels_loaded()
    np.testing.assert_allclose(wks_distance(np.ones(3), np.ones((2, 3))), [0.0, 0.0])
