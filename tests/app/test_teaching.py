"""The teaching docks follow picks and sliders with the numbers the core computes.

Small meshes (a 162-vertex sphere and ellipsoid with the same vertex order), spectra computed
here and handed to the session the way the window's background job does.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from wksviewer.core import compute_descriptors, compute_spectrum  # noqa: E402
from wksviewer.core import demo  # noqa: E402
from wksviewer.core import shapes as shapes_module  # noqa: E402
from wksviewer.core.teaching import log_normal_filters  # noqa: E402

pytestmark = pytest.mark.gui

K = 30


@pytest.fixture(scope="module")
def shapes():
    meshes = [shapes_module.sphere(2), shapes_module.ellipsoid(subdivisions=2)]
    spectra = [compute_spectrum(m, K, cache=False) for m in meshes]
    return meshes, spectra


def _teaching_window(make_window):
    """A window with the teaching docks (the viewer's test windows may leave panels out)."""
    import inspect

    from wksviewer.app.teaching import make_fields_dock, make_signature_dock, make_spectrum_dock
    from wksviewer.app.window import MainWindow

    if "dock_factories" in inspect.signature(MainWindow.__init__).parameters:
        return make_window(dock_factories=[make_fields_dock, make_signature_dock,
                                           make_spectrum_dock])
    return make_window()


@pytest.fixture
def window(make_window, shapes, qtbot):
    """A window holding both shapes with their spectra (handed over as the spectrum job
    would); tests/app/conftest.py closes it and checks that no plotter is left."""
    w = _teaching_window(make_window)
    meshes, spectra = shapes
    for slot, mesh in enumerate(meshes):
        w.session.set_mesh(slot, mesh, None)
    for slot, spectrum in enumerate(spectra):
        w.session.set_spectrum(slot, spectrum)
    fields = _dock(w, "teaching-fields")
    # the Fields dock draws only on screen; the docks are arranged once the window shows
    qtbot.waitUntil(lambda: getattr(w, "teaching_arranged", False), timeout=5000)
    qtbot.waitUntil(lambda: fields._on_screen() and not fields._stale, timeout=5000)
    return w


def _dock(window, name):
    return next(d for d in window.docks if d.objectName() == name)


def _core(shapes, kind="wks", variance=7.0):
    return compute_descriptors(shapes[1], kind, n_energies=100, variance=variance)


def test_teaching_docks_are_listed_and_hideable(window):
    names = {d.objectName() for d in window.docks}
    assert {"teaching-signature", "teaching-spectrum", "teaching-fields"} <= names
    view_actions = {a.text() for a in window.view_menu.actions()}
    for name in ("teaching-signature", "teaching-spectrum", "teaching-fields"):
        dock = _dock(window, name)
        assert dock.windowTitle() in view_actions
        dock.toggleViewAction().trigger()
        assert not dock.isVisible()
        dock.toggleViewAction().trigger()
        assert dock.isVisible()


def test_signature_follows_the_pick(window, shapes):
    plot = _dock(window, "teaching-signature").plot
    assert plot.curves == {}
    window.session.set_pick(0, 5)
    core = _core(shapes)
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
    plot = _dock(window, "teaching-signature").plot
    axis = window.session.descriptors.axis
    window.band_slider.setValue((float(axis[20]), float(axis[60])))
    qtbot.waitUntil(lambda: window.session.parameters.band is not None, timeout=3000)
    start, stop = window.session.band_columns
    assert plot.band == pytest.approx((axis[start], axis[stop - 1]))
    assert plot.band[0] == pytest.approx(axis[20], abs=axis[1] - axis[0])
    assert plot.band[1] == pytest.approx(axis[60], abs=axis[1] - axis[0])


def test_sigma_slider_updates_signature_and_filter_bank(window, qtbot, shapes):
    window.session.set_pick(0, 9)
    window.sigma_slider.setValue(12)
    qtbot.waitUntil(lambda: window.session.parameters.variance == 12.0, timeout=3000)
    core = _core(shapes, variance=12.0)
    signature = _dock(window, "teaching-signature").plot
    np.testing.assert_allclose(signature.curves["pick"], core.values[0][9], rtol=1e-4)
    spectrum = _dock(window, "teaching-spectrum").plot
    assert spectrum.sigma == pytest.approx(core.grid.sigma)
    expected = log_normal_filters(spectrum.filter_lambdas, spectrum.wks_energies, core.grid.sigma)
    np.testing.assert_allclose(spectrum.wks_curves, expected)
    assert set(np.round(spectrum.wks_energies, 9)) <= set(np.round(core.grid.energies, 9))


def test_hks_is_drawn_against_log_time(window, qtbot, shapes):
    window.session.set_pick(0, 3)
    window.kind_box.setCurrentIndex(window.kind_box.findData("shks"))
    qtbot.waitUntil(lambda: window.session.parameters.kind == "shks", timeout=3000)
    core = _core(shapes, kind="shks")
    plot = _dock(window, "teaching-signature").plot
    np.testing.assert_allclose(plot.curves["pick"], core.values[0][3], rtol=1e-4)
    assert "log time" in plot.axes.get_xlabel()
    assert "Σ" in plot.axes.get_ylabel()  # the scaled HKS says what it is divided by


def test_energy_field_follows_its_slider(window, qtbot, shapes):
    fields = _dock(window, "teaching-fields")
    assert fields.mode == "energy"
    core = _core(shapes)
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
    assert _dock(window, "teaching-signature").plot.marker == pytest.approx(core.axis[10])
    fields.set_index(70)
    assert _dock(window, "teaching-signature").plot.marker == pytest.approx(core.axis[70])
    np.testing.assert_allclose(fields.view.fields[1], core.values[1][:, 70], rtol=1e-4)


def test_energy_field_follows_sigma(window, qtbot, shapes):
    fields = _dock(window, "teaching-fields")
    fields.set_index(40)
    window.sigma_slider.setValue(3)
    qtbot.waitUntil(lambda: window.session.parameters.variance == 3.0, timeout=3000)
    core = _core(shapes, variance=3.0)
    np.testing.assert_allclose(fields.view.fields[0], core.values[0][:, 40], rtol=1e-4)


def test_eigenfunctions_and_the_arbitrary_basis_note(window, qtbot, shapes):
    fields = _dock(window, "teaching-fields")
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


def test_spectrum_plot_shows_both_spectra(window, shapes):
    plot = _dock(window, "teaching-spectrum").plot
    spectra = shapes[1]
    assert len(plot.eigenvalues) == 2
    for drawn, spectrum in zip(plot.eigenvalues, spectra):
        np.testing.assert_allclose(drawn, spectrum.evals)
    np.testing.assert_allclose(plot.ratio, np.log(spectra[1].evals / spectra[0].evals))
    np.testing.assert_allclose(plot.heat_curves,
                               np.exp(-np.outer(plot.filter_lambdas, plot.heat_times)))
    assert plot.ax_evals.get_yscale() == "log" and plot.ax_wks.get_xscale() == "log"
    for ax in (plot.ax_evals, plot.ax_ratio, plot.ax_wks, plot.ax_heat):
        assert ax.get_xlabel() and ax.get_ylabel()
    # the filters drawn are those of the band
    window.session.set_parameters(band=(float(window.session.descriptors.axis[30]),
                                        float(window.session.descriptors.axis[50])))
    axis = window.session.descriptors.axis
    assert plot.wks_energies.min() == pytest.approx(axis[30])
    assert plot.wks_energies.max() == pytest.approx(axis[50])
    # removing B leaves A's spectrum and no ratio
    window.session.set_mesh(1, None)
    assert len(plot.eigenvalues) == 1 and plot.ratio is None


def test_examples_menu_opens_shapes_made_in_code(window, qtbot):
    menu = window.examples_menu
    titles = [a.text() for a in menu.actions()]
    assert len(titles) == 6 and any("Torus" in t for t in titles)
    assert menu.menuAction() in window.menu("File").actions()
    torus = next(a for a in menu.actions() if a.objectName() == "example-torus")
    torus.trigger()
    s = window.session
    assert s.slots[0].mesh.name == "torus" and s.slots[0].mesh.n_vertices == 2560
    assert s.slots[1].mesh is None
    assert any(getattr(j, "stage", "") == "spectrum" for j in window.jobs)


def test_examples_menu_opens_the_demo_pair(window, qtbot):
    action = next(a for a in window.examples_menu.actions() if a.objectName() == "example-demo")
    action.trigger()
    names = [p.name for p in demo.demo_files()]
    qtbot.waitUntil(lambda: [getattr(s.mesh, "name", None) for s in window.session.slots]
                    == names, timeout=20000)


def test_examples_menu_opens_the_demo_with_a_perturbed_copy(make_window, qtbot):
    from wksviewer.app.perturb_panel import make_perturb_dock
    from wksviewer.app.teaching import make_fields_dock, make_signature_dock, make_spectrum_dock

    w = make_window(dock_factories=[make_fields_dock, make_signature_dock, make_spectrum_dock,
                                    make_perturb_dock])
    action = next(a for a in w.examples_menu.actions() if a.objectName() == "example-demo-holes")
    action.trigger()
    s = w.session
    assert s.slots[0].mesh.name == demo.demo_files()[0].name
    qtbot.waitUntil(lambda: s.slots[1].mesh is not None and s.correspondence is not None,
                    timeout=120000)
    b = s.slots[1].mesh
    assert b.n_vertices < s.slots[0].mesh.n_vertices  # the holes took vertices away
    mapping = s.source_of_target()
    assert mapping.shape == (b.n_vertices,) and (mapping >= 0).all()
    np.testing.assert_array_equal(b.vertices, s.slots[0].mesh.vertices[mapping])


def test_fields_plotter_closes_with_the_window(make_window):
    w = _teaching_window(make_window)
    fields = _dock(w, "teaching-fields")
    w.close()
    assert fields.view.plotter._closed


def test_fields_dock_behind_a_tab_catches_up_when_shown(window, qtbot, shapes):
    fields, spectrum = _dock(window, "teaching-fields"), _dock(window, "teaching-spectrum")
    fields.set_index(40)
    spectrum.raise_()
    qtbot.waitUntil(lambda: not fields._on_screen(), timeout=3000)
    window.session.set_parameters(variance=4.0)
    assert fields._stale  # nothing rendered while hidden
    fields.raise_()
    qtbot.waitUntil(lambda: not fields._stale, timeout=3000)
    core = _core(shapes, variance=4.0)
    np.testing.assert_allclose(fields.view.fields[0], core.values[0][:, 40], rtol=1e-4)
