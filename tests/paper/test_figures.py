"""Each figure is made with the right content, on small meshes: the curves drawn are the
descriptors, spectra and hit rates the core computes (Fig. 8's are those of `wksviewer eval`),
the panels are the ones the paper's figure has, and the numbers say what the figure claims."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wksviewer.core import compute_descriptors, compute_spectrum, load_mesh
from wksviewer.core.correspondence import Correspondence
from wksviewer.core.descriptors import DESCRIPTOR_KINDS
from wksviewer.paper.figures import FIG6_KINDS, FIGURES, STRONGEST, fig8_cases
from wksviewer.paper.report import INDEX, NUMBERS
from wksviewer.paper.workbench import Workbench

from .conftest import SMALL, lines_of, result_of


def _spectra(paths):
    return [compute_spectrum(load_mesh(p), SMALL.k) for p in paths]


def _descriptors(spectra, kind):
    return compute_descriptors(spectra, kind, SMALL.n_energies, SMALL.sigma_steps, SMALL.margin)


def _curves(ax, length):
    return [y for y in lines_of(ax) if y.shape == (length,)]


def test_every_figure_is_made_with_an_image_and_a_verdict(reproduction):
    out, made = reproduction
    assert made.failures == []
    assert sorted(r.number for r in made.results) == sorted(FIGURES)
    for result in made.results:
        image = out / result.image
        assert image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert result.verdict and result.caption and result.data
    numbers = json.loads((out / NUMBERS).read_text())
    assert len(numbers["figures"]) == len(FIGURES)
    assert (out / INDEX).is_file()


def test_fig1_draws_the_wks_of_four_distinct_points_chosen_by_their_scales(reproduction,
                                                                           small_dataset):
    result = result_of(reproduction, 1)
    points = result.numbers["alike"] + result.numbers["unlike"]
    assert len(set(points)) == 4
    spectrum = _spectra([small_dataset.single.poses[0].path])
    wks = _descriptors(spectrum, "wks")
    curves = _curves(result.figure.axes[1], wks.axis.shape[0])
    assert len(curves) == 4
    for curve, vertex in zip(curves, points):
        np.testing.assert_allclose(curve, wks.values[0][vertex], rtol=1e-12)
    n = result.numbers
    # the alike pair agrees at small energies better than a typical pair, and better than
    # the unlike pair does
    assert n["distance alike low"] < n["distance median low"] < n["distance unlike low"]
    assert n["distance alike high"] >= n["distance median high"]


def test_fig2_shows_two_energy_fields_that_are_probabilities(reproduction):
    result = result_of(reproduction, 2)
    assert len(result.parameters["energies"]) == 2
    e_low, e_high = result.parameters["energies"]
    assert e_low < e_high
    # Σ_x M_xx WKS(x, e) = 1 (DESIGN, testing tier 1)
    np.testing.assert_allclose(result.numbers["integral of M·WKS"], 1.0, rtol=1e-8)
    low, high = result.numbers["local maxima"]
    assert low < high  # a large energy resolves finer detail


def test_fig3_draws_every_pose_of_every_shape_with_its_spread(reproduction, small_dataset):
    result = result_of(reproduction, 3)
    shapes = small_dataset.poses
    assert len(result.figure.axes) == 2 * len(shapes)
    for column, shape in enumerate(shapes):
        spectra = _spectra([p.path for p in shape.poses])
        k = min(s.k for s in spectra)
        values_ax = result.figure.axes[column]
        curves = _curves(values_ax, k)
        assert len(curves) == len(shape.poses)
        for curve, spectrum in zip(curves, spectra):
            np.testing.assert_allclose(curve, spectrum.evals[:k], rtol=1e-12)
        spread_ax = result.figure.axes[len(shapes) + column]
        expected = np.log(np.array([s.evals[:k] for s in spectra])).std(axis=0, ddof=1)
        np.testing.assert_allclose(_curves(spread_ax, k)[0], expected, rtol=1e-12)
        assert result.numbers[shape.name]["poses"] == len(shape.poses)


def test_fig4_has_three_by_two_panels_of_the_right_descriptors_before_and_after(
        reproduction, small_dataset):
    result = result_of(reproduction, 4)
    figure = result.figure
    image_axes, panels = figure.axes[0], figure.axes[1:]
    assert image_axes.images and len(panels) == 6
    workbench = Workbench(SMALL)
    shape = small_dataset.pair
    other = workbench.others(shape)[0]
    spectra = _spectra([shape.poses[0].path, shape.poses[other].path])
    for column, kind in enumerate(("hks", "shks", "wks")):
        d = _descriptors(spectra, kind)
        for row in (0, 1):
            ax = panels[2 * column + row]
            vertex = result.numbers[f"{kind} point {row + 1}"]["vertex"]
            before, after = _curves(ax, d.axis.shape[0])
            np.testing.assert_allclose(before, d.values[0][vertex], rtol=1e-12)
            np.testing.assert_allclose(after, d.values[1][vertex], rtol=1e-12)
            assert ("energy" in ax.get_xlabel()) == (kind == "wks")
            assert ax.get_title().startswith({"hks": "HKS", "shks": "scaled HKS",
                                              "wks": "WKS"}[kind])


def test_fig5_shows_wks_and_hks_in_three_frames_and_a_closeup(reproduction):
    result = result_of(reproduction, 5)
    images = [ax for ax in result.figure.axes if ax.images]
    assert len(images) == 2 * 4  # WKS and HKS rows: the reference, two frames, a close-up
    frames = [key for key in result.numbers if key.startswith("wks ")]
    assert len(frames) == 2
    for key in frames + [f"hks {k[4:]}" for k in frames]:
        n = result.numbers[key]
        assert 0 <= n["false share"] <= 1 and n["rank"] >= 0 and n["median error"] >= 0
    assert len(result.data) == 3


def test_fig6_matches_on_the_strongest_noise_sampling_and_holes(reproduction):
    result = result_of(reproduction, 6)
    assert [key for key in result.numbers] == [f"{k} {STRONGEST}" for k in FIG6_KINDS]
    assert len([ax for ax in result.figure.axes if ax.images]) == len(FIG6_KINDS)
    noise, sampling, holes = (result.numbers[f"{k} {STRONGEST}"] for k in FIG6_KINDS)
    assert sampling["vertices"] < noise["vertices"]  # decimated
    assert holes["vertices"] < noise["vertices"]      # faces and vertices removed
    for n in (noise, sampling, holes):
        assert 0 <= n["share of the 50 within 0.1·√area"] <= 1


def test_fig7_matches_at_most_forty_feature_points(reproduction):
    result = result_of(reproduction, 7)
    n = result.numbers
    assert 1 <= n["pairs"] <= 40
    assert 0 <= n["within 0.05"] <= n["within 0.15"] <= 1


def test_fig8_left_curves_are_those_eval_computes(reproduction, small_dataset, tmp_path):
    from wksviewer.cli import main

    result = result_of(reproduction, 8)
    workbench = Workbench(SMALL)
    shape = small_dataset.pair
    a, b = shape.poses[0].path, shape.poses[workbench.others(shape)[0]].path
    table = tmp_path / "curve.csv"
    assert main(["eval", str(a), str(b), "--k", str(SMALL.k), "--energies",
                 str(SMALL.n_energies), "--geodesic", "none", "--csv", str(table)]) == 0
    rows = [line.split(",") for line in table.read_text().splitlines()[1:]]
    left_axes = result.figure.axes[0]
    drawn = _curves(left_axes, len(result.numbers["left"]["wks"]["curve"]))
    for number, kind in enumerate(DESCRIPTOR_KINDS):
        expected = np.array([float(r[4]) for r in rows if r[0] == "hit_rate_own" and r[1] == kind])
        ours = np.asarray(result.numbers["left"][kind]["curve"])
        np.testing.assert_allclose(ours, expected, atol=1e-5)
        np.testing.assert_allclose(drawn[number], 100 * ours, rtol=1e-12)


def test_fig8_right_averages_every_perturbation_kind_and_strength(reproduction, small_dataset):
    from wksviewer.core.evaluation import evaluate_pair
    from wksviewer.core.perturb import PERTURBATIONS, perturb

    result = result_of(reproduction, 8)
    cases = result.numbers["right cases"]
    made = {(c["kind"], c["strength"]) for c in cases}
    skipped = result.numbers["right not made"]
    generated = [k for k, entry in PERTURBATIONS.items() if entry.function]
    assert len(made) + len(skipped) == len(generated) * 5 + len(small_dataset.pair.poses) - 1
    assert {k for k, _ in made} >= set(generated) - {s.split()[0] for s in skipped}
    # the mean at 1 % is the mean of the cases' own hit rates
    for kind in DESCRIPTOR_KINDS:
        mean = np.mean([c[f"{kind} at 1%"] for c in cases])
        assert result.numbers["right"][kind]["hit rate at 1%"] == pytest.approx(mean, abs=0.02)
    # one case against the evaluation of the pair made independently
    reference = load_mesh(small_dataset.pair.poses[0].path)
    copy = perturb(reference, "holes", 3, SMALL.seed)
    spectra = [compute_spectrum(m, SMALL.k) for m in (reference, copy.mesh)]
    evaluation = evaluate_pair(reference, copy.mesh, *spectra,
                               Correspondence(copy.ground_truth, reference.n_vertices),
                               references="fps:100", geodesic=None, fps_space="union",
                               n_energies=SMALL.n_energies, sigma_steps=SMALL.sigma_steps)
    case = next(c for c in cases if (c["kind"], c["strength"]) == ("holes", 3))
    assert case["wks at 1%"] == evaluation["wks"].on_own_feature_points().hit_rate(1.0)


def test_fig8_cases_name_every_kind_and_strength_and_the_other_poses(small_dataset):
    cases = fig8_cases(Workbench(SMALL), small_dataset)
    isometry = [c for c in cases if c[0] == "isometry"]
    assert [c[1] for c in isometry] == list(range(1, len(small_dataset.pair.poses)))
    assert sorted(c[2] for c in isometry) == list(range(1, len(small_dataset.pair.poses)))
    assert len(cases) - len(isometry) == 8 * 5
