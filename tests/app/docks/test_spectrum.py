"""The Spectrum dock (paper Fig. 3, the filter banks) draws the core's spectra and filters."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from ..conftest import dock, steer  # noqa: E402

pytestmark = pytest.mark.gui


def test_spectrum_plot_shows_both_spectra(window, shapes, qtbot):
    spectrum_dock = dock(window, "teaching-spectrum")
    spectrum_dock.raise_()  # a tab behind the Fields dock draws once it is in front
    qtbot.waitUntil(lambda: spectrum_dock.on_screen() and not spectrum_dock.stale, timeout=3000)
    plot = spectrum_dock.plot
    spectra = shapes[1]
    assert len(plot.drawing.eigenvalues) == 2
    for drawn, spectrum in zip(plot.drawing.eigenvalues, spectra):
        np.testing.assert_allclose(drawn, spectrum.evals)
    np.testing.assert_allclose(plot.drawing.ratio, np.log(spectra[1].evals / spectra[0].evals))
    np.testing.assert_allclose(plot.drawing.heat_curves,
                               np.exp(-np.outer(plot.drawing.filter_lambdas, plot.drawing.heat_times)))
    assert plot.ax_evals.get_yscale() == "log" and plot.ax_wks.get_xscale() == "log"
    for ax in (plot.ax_evals, plot.ax_ratio, plot.ax_wks, plot.ax_heat):
        assert ax.get_xlabel() and ax.get_ylabel()
    # the filters drawn are those of the band
    window.session.set_parameters(band=(float(window.session.descriptors.axis[30]),
                                        float(window.session.descriptors.axis[50])))
    axis = window.session.descriptors.axis
    assert plot.drawing.wks_energies.min() == pytest.approx(axis[30])
    assert plot.drawing.wks_energies.max() == pytest.approx(axis[50])
    # removing B leaves A's spectrum and no ratio
    window.session.set_mesh(1, None)
    assert len(plot.drawing.eigenvalues) == 1 and plot.drawing.ratio is None


def test_spectrum_dock_says_what_it_waits_for(window, qtbot, shapes):
    """B loaded and A still computing is not "open a second mesh" (issue 16, 5)."""
    spectrum_dock = dock(window, "teaching-spectrum")
    spectrum_dock.raise_()
    qtbot.waitUntil(lambda: not spectrum_dock.visibleRegion().isEmpty(), timeout=5000)
    plot = spectrum_dock.plot

    def said():
        return " ".join(t.get_text() for ax in plot.axes for t in ax.texts)

    assert "Waiting" not in said() and "second mesh" not in said()
    window.session.set_mesh(0, shapes[0][0], None)  # A again, its spectrum not yet there
    qtbot.waitUntil(lambda: "Waiting for the spectrum of A" in said(), timeout=5000)
    assert "second mesh" not in said()
    window.session.set_mesh(0, None)
    qtbot.waitUntil(lambda: "second mesh" in said(), timeout=5000)


def test_band_slider_and_filter_bank_span_the_whole_range(window, shapes, qtbot):
    # the default grid (issue 17): M = 100 cell centres over all of [log E_1, log E_N] of the
    # two spectra, σ = 7δ, computed here from the eigenvalues alone
    spectra = shapes[1]
    log_e1 = np.log(max(s.evals[0] for s in spectra))
    log_en = np.log(min(s.evals[-1] for s in spectra))
    delta = (log_en - log_e1) / 100
    ends = (log_e1 + delta / 2, log_en - delta / 2)
    slider = steer(window).band_slider
    assert (slider.minimum(), slider.maximum()) == pytest.approx(ends, abs=1e-9)
    assert tuple(slider.value()) == pytest.approx(ends, abs=1e-9)  # the whole band
    spectrum_dock = dock(window, "teaching-spectrum")
    spectrum_dock.raise_()  # behind the Fields tab it draws nothing
    qtbot.waitUntil(lambda: spectrum_dock.plot.drawing.sigma is not None, timeout=5000)
    drawing = spectrum_dock.plot.drawing
    assert drawing.sigma == pytest.approx(7 * delta)
    assert (drawing.wks_energies[0], drawing.wks_energies[-1]) == pytest.approx(ends, abs=1e-9)
    # the outermost filters peak at the first and last eigenvalue's cell: on the log-λ axis
    # drawn, each curve's maximum sits at its energy
    peaks = np.log(drawing.filter_lambdas[np.argmax(drawing.wks_curves, axis=0)])
    step = np.log(drawing.filter_lambdas[1] / drawing.filter_lambdas[0])
    np.testing.assert_allclose(peaks, drawing.wks_energies, atol=step)
