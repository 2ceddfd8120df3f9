"""The Signature dock (paper Fig. 4) follows picks and sliders with the numbers the core computes."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from wksviewer.core.signatures import log_normal_filters  # noqa: E402
from ..conftest import core_descriptors, dock, steer, wait_descriptors  # noqa: E402

pytestmark = pytest.mark.gui


def test_signature_follows_the_pick(window, shapes):
    plot = dock(window, "teaching-signature").plot
    assert plot.curves == {}
    window.session.set_pick(0, 5)
    core = core_descriptors(shapes)
    s = window.session
    np.testing.assert_allclose(plot.curves["pick"], core.values[0][5], rtol=1e-4)
    best = int(s.matches.indices[0])
    np.testing.assert_allclose(plot.curves["best"], core.values[1][best], rtol=1e-4)
    np.testing.assert_allclose(plot.curves["true"], core.values[1][5], rtol=1e-4)
    assert plot.band == pytest.approx((core.axis[0], core.axis[-1]))
    lines = plot.axes.get_lines()
    np.testing.assert_allclose(lines[0].get_xdata(), core.axis)
    assert "log energy" in plot.axes.get_xlabel()

    window.session.set_pick(1, 17)  # a pick on B: its curve comes from B, the rest from A
    np.testing.assert_allclose(plot.curves["pick"], core.values[1][17], rtol=1e-4)
    np.testing.assert_allclose(plot.curves["true"], core.values[0][17], rtol=1e-4)


def test_signature_band_follows_the_band_slider(window, qtbot, shapes):
    window.session.set_pick(0, 5)
    plot = dock(window, "teaching-signature").plot
    axis = window.session.descriptors.axis
    steer(window).band_slider.setValue((float(axis[20]), float(axis[60])))
    qtbot.waitUntil(lambda: window.session.parameters.band is not None, timeout=3000)
    start, stop = window.session.band_columns
    assert plot.band == pytest.approx((axis[start], axis[stop - 1]))
    assert plot.band[0] == pytest.approx(axis[20], abs=axis[1] - axis[0])
    assert plot.band[1] == pytest.approx(axis[60], abs=axis[1] - axis[0])


def test_sigma_slider_updates_signature_and_filter_bank(window, qtbot, shapes):
    window.session.set_pick(0, 9)
    steer(window).sigma_slider.setValue(12)
    qtbot.waitUntil(lambda: window.session.parameters.variance == 12.0, timeout=3000)
    wait_descriptors(qtbot, window)
    core = core_descriptors(shapes, variance=12.0)
    signature = dock(window, "teaching-signature").plot
    np.testing.assert_allclose(signature.curves["pick"], core.values[0][9], rtol=1e-4)
    # the Spectrum dock is a tab behind the Fields dock: it drew nothing meanwhile, and
    # catches up once in front
    spectrum_dock = dock(window, "teaching-spectrum")
    assert spectrum_dock.stale
    spectrum_dock.raise_()
    qtbot.waitUntil(lambda: not spectrum_dock.stale, timeout=3000)
    spectrum = spectrum_dock.plot
    assert spectrum.drawing.sigma == pytest.approx(core.grid.sigma)
    expected = log_normal_filters(spectrum.drawing.filter_lambdas,
                                  spectrum.drawing.wks_energies, core.grid.sigma)
    np.testing.assert_allclose(spectrum.drawing.wks_curves, expected)
    assert set(np.round(spectrum.drawing.wks_energies, 9)) <= set(np.round(core.grid.energies, 9))


def test_hks_is_drawn_against_log_time(window, qtbot, shapes):
    window.session.set_pick(0, 3)
    steer(window).kind_box.setCurrentIndex(steer(window).kind_box.findData("shks"))
    qtbot.waitUntil(lambda: window.session.parameters.kind == "shks", timeout=3000)
    wait_descriptors(qtbot, window)
    core = core_descriptors(shapes, kind="shks")
    plot = dock(window, "teaching-signature").plot
    np.testing.assert_allclose(plot.curves["pick"], core.values[0][3], rtol=1e-4)
    assert "log time" in plot.axes.get_xlabel()
    assert "Σ" in plot.axes.get_ylabel()  # the scaled HKS says what it is divided by


def test_the_legend_is_drawn_anew_only_when_its_texts_change(window, qtbot):
    """Its picture is put back over the kept background while the texts stay; what is on the
    canvas is then what a full draw gives, pixel for pixel. The texts name the curves, not
    their vertices, so a pick elsewhere on the same mesh keeps them."""
    plot = dock(window, "teaching-signature").plot
    session = window.session
    session.set_pick(0, 5)
    qtbot.waitUntil(lambda: plot.axes.get_legend() is not None)
    qtbot.wait(100)
    legend = plot.axes.get_legend()
    drawn = []
    original = legend.draw
    legend.draw = lambda renderer: (drawn.append(1), original(renderer))[1]
    blits = plot.draws["blit"]
    session.set_parameters(n_matches=7)  # new distances, same labels
    qtbot.waitUntil(lambda: plot.draws["blit"] > blits)
    assert plot.axes.get_legend() is legend and drawn == []
    kept = np.asarray(plot.canvas.buffer_rgba()).copy()
    plot.canvas.draw()  # a full draw, the legend drawn anew
    assert drawn == [1]
    np.testing.assert_array_equal(np.asarray(plot.canvas.buffer_rgba()), kept)
    blits = plot.draws["blit"]
    session.set_pick(0, 9)  # another vertex of A: the same labels, the picture kept
    qtbot.waitUntil(lambda: plot.draws["blit"] > blits)
    assert len(drawn) == 1
    blits = plot.draws["blit"]
    session.set_pick(1, 9)  # a pick on B: new labels
    qtbot.waitUntil(lambda: plot.draws["blit"] > blits)
    texts = [t.get_text() for t in legend.get_texts()]
    assert texts[0] == "the pick (on B)" and "(on A)" in texts[1] and len(drawn) == 2
