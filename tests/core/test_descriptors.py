"""The float32 descriptor path (the app's): its filters hold no subnormal numbers, and its
values are the float64 ones to float32 precision."""

from __future__ import annotations

import numpy as np
import pytest

from wksviewer.core import compute_descriptors, compute_spectrum
from wksviewer.core.descriptors import FLOAT32_FILTER_FLOOR, filters_in
from wksviewer.core.shapes import icosphere
from wksviewer.core.signatures import hks_filters, time_grid


@pytest.fixture(scope="module")
def spectrum():
    return compute_spectrum(icosphere(3), 100, cache=False)


def _subnormal(values: np.ndarray) -> int:
    tiny = np.finfo(values.dtype).tiny
    return int(((values != 0) & (np.abs(values) < tiny)).sum())


def test_float32_filters_have_no_subnormal_values(spectrum):
    # exp(−λt) at the largest times of the grid: far below float32's smallest normal number
    filters = hks_filters(spectrum.evals, time_grid(spectrum))
    assert _subnormal(filters.astype(np.float32)) > 0  # what the plain conversion gives
    flushed = filters_in(filters, np.float32)
    assert flushed.dtype == np.float32 and _subnormal(flushed) == 0
    kept = np.abs(filters) >= 2 * FLOAT32_FILTER_FLOOR
    np.testing.assert_array_equal(flushed[kept], filters[kept].astype(np.float32))
    # float64 filters are passed on as they are
    np.testing.assert_array_equal(filters_in(filters, np.float64), filters)


@pytest.mark.parametrize("kind", ["wks", "hks", "shks"])
def test_float32_descriptors_are_the_float64_ones(spectrum, kind):
    exact = compute_descriptors([spectrum], kind).values[0]
    fast = compute_descriptors([spectrum], kind, dtype=np.float32).values[0]
    assert fast.dtype == np.float32
    # to float32 precision of each column's largest value
    scale = np.abs(exact).max(axis=0)
    assert np.abs(fast - exact).max(axis=0).max() <= 1e-5 * scale.max()
    assert (np.abs(fast - exact) <= 1e-5 * scale).all()
