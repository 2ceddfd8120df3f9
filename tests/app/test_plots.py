"""The plot modules' pure helpers (no Qt, no display)."""

from __future__ import annotations

import numpy as np

from wksviewer.app.plots.spectrum import band_samples


def test_band_samples_spread_inside_the_band():
    picks = band_samples(100, (20, 41), at_most=5)
    np.testing.assert_array_equal(picks, [20, 25, 30, 35, 40])
    assert band_samples(100, None, at_most=3).tolist() == [0, 50, 99]
    assert band_samples(100, (7, 8)).tolist() == [7]
