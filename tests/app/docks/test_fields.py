"""The Fields dock (paper Fig. 2, eigenfunctions): the fields that reach its surfaces are the core's."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from ..conftest import K, core_descriptors, dock, steer, teaching_docks  # noqa: E402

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
    qtbot.waitUntil(lambda: not fields._on_screen(), timeout=3000)
    window.session.set_parameters(variance=4.0)
    assert fields._stale  # nothing rendered while hidden
    fields.raise_()
    qtbot.waitUntil(lambda: not fields._stale, timeout=3000)
    core = core_descriptors(shapes, variance=4.0)
    np.testing.assert_allclose(fields.view.fields[0], core.values[0][:, 40], rtol=1e-4)
