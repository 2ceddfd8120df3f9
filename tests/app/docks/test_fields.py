"""The Fields dock (paper Fig. 2, eigenfunctions): the fields that reach its surfaces are the core's."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from ..conftest import (K, core_descriptors, dock, settle, steer,  # noqa: E402
                        teaching_docks, wait_descriptors)

pytestmark = pytest.mark.gui


def test_energy_field_follows_its_slider(window, qtbot, shapes):
    fields = dock(window, "teaching-fields")
    assert fields.mode == "energy"
    core = core_descriptors(shapes)
    fields.slider.setValue(10)
    qtbot.waitUntil(lambda: fields._index["energy"] == 10, timeout=3000)
    for slot in (0, 1):
        np.testing.assert_allclose(fields.view.fields[slot], core.values[slot][:, 10], rtol=1e-4)
        reached = np.asarray(fields.view.surfaces[slot].point_data["field"])
        np.testing.assert_allclose(reached, core.values[slot][:, 10], rtol=1e-4)
    # one color range for both meshes, spanning both fields
    low, high = fields.view.color_range
    both = np.concatenate([core.values[0][:, 10], core.values[1][:, 10]])
    assert low == pytest.approx(both.min(), rel=1e-4)
    assert high == pytest.approx(both.max(), rel=1e-4)
    # the Signature dock marks that energy once there is a pick
    window.session.set_pick(0, 5)
    assert dock(window, "teaching-signature").plot.marker == pytest.approx(core.axis[10])
    fields.set_index(70)
    assert dock(window, "teaching-signature").plot.marker == pytest.approx(core.axis[70])
    np.testing.assert_allclose(fields.view.fields[1], core.values[1][:, 70], rtol=1e-4)


def test_energy_field_follows_sigma(window, qtbot, shapes):
    fields = dock(window, "teaching-fields")
    fields.set_index(40)
    steer(window).sigma_slider.setValue(3)
    qtbot.waitUntil(lambda: window.session.parameters.variance == 3.0, timeout=3000)
    wait_descriptors(qtbot, window)
    core = core_descriptors(shapes, variance=3.0)
    np.testing.assert_allclose(fields.view.fields[0], core.values[0][:, 40], rtol=1e-4)


def test_eigenfunctions_and_the_arbitrary_basis_note(window, qtbot, shapes):
    fields = dock(window, "teaching-fields")
    fields.set_mode("eigenfunction")
    fields.slider.setValue(2)
    qtbot.waitUntil(lambda: fields._index["eigenfunction"] == 2, timeout=3000)
    spectra = shapes[1]
    for slot in (0, 1):
        np.testing.assert_allclose(fields.view.fields[slot], spectra[slot].evecs[:, 1])
    low, high = fields.view.color_range
    assert low == pytest.approx(-high)
    note = fields.note.text()
    assert "sign of φ_k is arbitrary" in note
    assert "Repeated eigenvalue" in note and "λ_1 … λ_3" in note  # the sphere's l = 1 triple
    assert "φ_k²" in note
    fields.set_index(K)
    np.testing.assert_allclose(fields.view.fields[0], spectra[0].evecs[:, K - 1])
    # switching back keeps the energy where it was
    fields.set_mode("energy")
    assert fields.slider.maximum() == 99


def test_fields_plotter_closes_with_the_window(make_window):
    w = make_window(docks=teaching_docks())
    fields = dock(w, "teaching-fields")
    w.close()
    assert fields.view.plotter._closed


def test_fields_dock_behind_a_tab_catches_up_when_shown(window, qtbot, shapes):
    fields, spectrum = dock(window, "teaching-fields"), dock(window, "teaching-spectrum")
    fields.set_index(40)
    spectrum.raise_()
    qtbot.waitUntil(lambda: not fields.on_screen(), timeout=3000)
    window.session.set_parameters(variance=4.0)
    wait_descriptors(qtbot, window)
    assert fields.stale  # nothing rendered while hidden
    fields.raise_()
    qtbot.waitUntil(lambda: not fields.stale, timeout=3000)
    core = core_descriptors(shapes, variance=4.0)
    np.testing.assert_allclose(fields.view.fields[0], core.values[0][:, 40], rtol=1e-4)


def test_the_mode_box_names_the_descriptor_shown(window, qtbot):
    """In HKS mode the field is HKS(·, t), and the box says so (issue 16, 5)."""
    fields = dock(window, "teaching-fields")
    assert fields.mode_box.itemText(0).startswith("Energy field: WKS")
    window.session.set_parameters(kind="hks")
    qtbot.waitUntil(lambda: fields.mode_box.itemText(0) == "Time field: HKS(·, t)",
                    timeout=5000)
    assert "log t" in fields.slider_label.text()
    window.session.set_parameters(kind="wks")
    qtbot.waitUntil(lambda: fields.mode_box.itemText(0).startswith("Energy field: WKS"),
                    timeout=5000)


def test_a_long_eigenfunction_readout_does_not_widen_the_dock(window, qtbot):
    """The eigenfunction readout (λ of both meshes, a repeated-eigenvalue note) wraps; the
    dock keeps its width, so the Signature dock beside it keeps its title (issue 16, 3)."""
    fields = dock(window, "teaching-fields")
    signature = dock(window, "teaching-signature")
    settle(qtbot, window)
    widths = fields.width(), signature.width()
    fields.set_mode("eigenfunction")
    fields.set_index(3)
    settle(qtbot, window)
    assert len(fields.slider_label.text()) > 100
    assert (fields.width(), signature.width()) == widths
    # the content asks for no more width than the dock has: nothing is cut or pushed
    assert fields.widget().minimumSizeHint().width() <= fields.width()
