"""Feature points, geodesics and the greedy matching of Sec. 3.4."""

from __future__ import annotations

import numpy as np
import pytest

from wksviewer.core import compute_descriptors, compute_spectrum, mesh_from_arrays
from wksviewer.core.distance import feature_distance
from wksviewer.core.geodesic import GeodesicSolver, geodesic_distances
from wksviewer.core.matching import dense_map, farthest_point_features, greedy_matching

from wksviewer.core.shapes import bumpy_ellipsoid, icosphere


@pytest.fixture(scope="module")
def bumpy():
    mesh = bumpy_ellipsoid(3)
    spectrum = compute_spectrum(mesh, 40)
    return mesh, spectrum, compute_descriptors([spectrum, spectrum], "wks")


def unit_geodesics(mesh, sources, method="heat"):
    return geodesic_distances(mesh, sources, method) / np.sqrt(mesh.area())


# ------------------------------------------------------------------ geodesics


def test_geodesics_on_the_sphere_are_great_circles():
    sphere = icosphere(4)
    v = sphere.vertices
    source = 0
    exact = np.arccos(np.clip(v @ v[source], -1, 1))
    heat = geodesic_distances(sphere, [source], "heat")[0]
    graph = geodesic_distances(sphere, [source], "graph")[0]
    far = exact > 0.3
    assert np.abs(heat - exact)[far].max() < 0.03 * np.pi
    # shortest edge paths are never shorter than the surface geodesic (up to the chords'
    # shortfall against the arc, under 0.1 % here) and only a few per cent longer
    ratio = graph[far] / exact[far]
    assert ratio.min() > 0.995 and np.median(ratio) < 1.08
    assert heat[source] == 0 and graph[source] == 0


def test_edge_graph_keeps_each_edge_once():
    mesh = icosphere(1)
    graph = mesh.edge_graph
    assert (graph != graph.T).nnz == 0
    f = mesh.faces[0]
    assert graph[f[0], f[1]] == pytest.approx(np.linalg.norm(mesh.vertices[f[0]] -
                                                             mesh.vertices[f[1]]))
    assert graph.nnz == 2 * (mesh.n_vertices + mesh.n_faces - 2)  # Euler: E = V + F − 2


def test_graph_geodesics_unreachable_are_inf():
    one = icosphere(1)
    two = mesh_from_arrays(np.vstack([one.vertices, one.vertices + 5]),
                           np.vstack([one.faces, one.faces + one.n_vertices]))
    d = GeodesicSolver(two, "graph").from_source(0)
    assert np.isinf(d[one.n_vertices:]).all() and np.isfinite(d[:one.n_vertices]).all()


def test_unknown_geodesic_method():
    with pytest.raises(ValueError, match="heat"):
        GeodesicSolver(icosphere(1), "fast")


# ------------------------------------------------------------------ feature points


def test_farthest_points_on_a_line():
    values = np.arange(11, dtype=float)[:, None]  # mean 5: both ends are farthest
    chosen = farthest_point_features(values, 3, "l2")
    assert list(chosen) == [0, 10, 5]


def test_farthest_points_respect_candidates_and_duplicates():
    values = np.repeat(np.arange(4, dtype=float), 3)[:, None]  # 4 distinct values, 3 copies
    allowed = np.ones(12, bool)
    allowed[9:] = False  # the copies of value 3
    chosen = farthest_point_features(values, 10, "l2", candidates=allowed)
    assert sorted(values[chosen, 0]) == [0.0, 1.0, 2.0]  # stops at the distinct ones
    assert allowed[chosen].all()


def test_farthest_points_in_wks_space_are_spread_and_distinct(bumpy):
    mesh, spectrum, descriptors = bumpy
    values = descriptors.values[0]
    chosen = farthest_point_features(values, 30, "wks", descriptors.delta)
    assert len(set(chosen)) == 30
    # farthest-point order: the distance of each new point to the points before it never grows
    gaps = [feature_distance("wks", values[c], values[chosen[:i]], descriptors.delta).min()
            for i, c in enumerate(chosen) if i > 0]
    assert (np.diff(gaps) <= 1e-12).all() and gaps[-1] > 0
    # and the first one is the farthest from the mean descriptor
    far = feature_distance("wks", values.mean(axis=0), values, descriptors.delta)
    assert chosen[0] == far.argmax()


# ------------------------------------------------------------------ greedy matching


def test_greedy_matching_of_a_mesh_with_itself_is_the_identity(bumpy):
    mesh, spectrum, descriptors = bumpy
    values = descriptors.values[0]
    features = farthest_point_features(values, 40, "wks", descriptors.delta)
    geodesics = unit_geodesics(mesh, features)[:, features]
    matching = greedy_matching(values, values, features, features, geodesics, geodesics,
                               candidates=5, metric="wks", delta=descriptors.delta)
    assert len(matching) == 40
    assert (matching.source == matching.target).all()
    assert np.allclose(matching.disagreement, 0) and np.allclose(matching.feature_distance, 0)


def test_greedy_matching_recovers_a_permutation(bumpy):
    mesh, spectrum, _ = bumpy
    perm = np.random.default_rng(2).permutation(mesh.n_vertices)
    other = mesh_from_arrays(mesh.vertices[perm], np.argsort(perm)[mesh.faces])
    spectrum_b = compute_spectrum(other, 40)
    descriptors = compute_descriptors([spectrum, spectrum_b], "wks")
    values_a, values_b = descriptors.values
    features_a = farthest_point_features(values_a, 30, "wks", descriptors.delta)
    features_b = farthest_point_features(values_b, 30, "wks", descriptors.delta)
    matching = greedy_matching(values_a, values_b, features_a, features_b,
                               unit_geodesics(mesh, features_a)[:, features_a],
                               unit_geodesics(other, features_b)[:, features_b],
                               metric="wks", delta=descriptors.delta)
    assert len(matching) == 30
    assert (perm[matching.target] == matching.source).all()


def test_geodesic_consistency_overrides_a_misleading_descriptor():
    # four points on a line at 0, 1, 3, 7 on both shapes; B's descriptors of points 2 and 3
    # are swapped, so feature distance alone would match 2 ↔ 3 and 3 ↔ 2
    positions = np.array([0.0, 1.0, 3.0, 7.0])
    values_a = np.array([[0.0], [10.0], [20.0], [21.0]])
    values_b = np.array([[0.0], [10.0], [21.0], [20.0]])
    geodesics = np.abs(positions[:, None] - positions[None, :])
    features = np.arange(4)
    matching = greedy_matching(values_a, values_b, features, features, geodesics, geodesics,
                               candidates=2, metric="l2")
    assert matching.source[0] == 0 and matching.target[0] == 0  # zero feature distance first
    assert dict(zip(matching.source, matching.target)) == {0: 0, 1: 1, 2: 2, 3: 3}
    # with one candidate each there is no choice left: the descriptor's mistake stays
    greedy = greedy_matching(values_a, values_b, features, features, geodesics, geodesics,
                             candidates=1, metric="l2")
    assert dict(zip(greedy.source, greedy.target)) == {0: 0, 1: 1, 2: 3, 3: 2}


def test_greedy_matching_is_one_to_one():
    rng = np.random.default_rng(3)
    values_a, values_b = rng.random((20, 4)), rng.random((25, 4))
    geo_a = rng.random((8, 8)); geo_a = geo_a + geo_a.T
    geo_b = rng.random((10, 10)); geo_b = geo_b + geo_b.T
    matching = greedy_matching(values_a, values_b, np.arange(8), np.arange(10), geo_a, geo_b,
                               candidates=3, metric="l2")
    assert len(set(matching.source)) == len(matching) == len(set(matching.target))
    assert 1 <= len(matching) <= 8


def test_greedy_matching_checks_shapes():
    with pytest.raises(ValueError, match=r"\(3, 3\)"):
        greedy_matching(np.ones((5, 2)), np.ones((5, 2)), [0, 1, 2], [0, 1, 2], np.ones((2, 2)),
                        np.ones((3, 3)))


# ------------------------------------------------------------------ dense map


def test_dense_map_of_a_mesh_with_itself(bumpy):
    mesh, spectrum, descriptors = bumpy
    features = farthest_point_features(descriptors.values[0], 20, "wks", descriptors.delta)
    g = unit_geodesics(mesh, features)
    mapped = dense_map(g, g, chunk=100)
    assert (mapped == np.arange(mesh.n_vertices)).all()


def test_dense_map_follows_a_permutation(bumpy):
    mesh, _, descriptors = bumpy
    perm = np.random.default_rng(4).permutation(mesh.n_vertices)
    other = mesh_from_arrays(mesh.vertices[perm], np.argsort(perm)[mesh.faces])
    sources = farthest_point_features(descriptors.values[0], 20, "wks", descriptors.delta)
    g_a = unit_geodesics(mesh, sources, "graph")
    g_b = unit_geodesics(other, np.argsort(perm)[sources], "graph")
    mapped = dense_map(g_a, g_b)
    assert (perm[mapped] == np.arange(mesh.n_vertices)).all()


def test_match_pair_of_a_shuffled_copy_is_exact_and_judges_what_a_partial_truth_knows():
    from wksviewer.core.correspondence import Correspondence
    from wksviewer.core.matching import match_pair

    mesh = bumpy_ellipsoid(3)
    perm = np.random.default_rng(2).permutation(mesh.n_vertices)  # B's j is A's perm[j]
    inverse = np.argsort(perm)
    other = mesh_from_arrays(mesh.vertices[perm], inverse[mesh.faces])
    d = compute_descriptors([compute_spectrum(mesh, 40), compute_spectrum(other, 40)])
    truth = Correspondence(perm, mesh.n_vertices)
    pair = match_pair(mesh, other, *d.values, "wks", d.delta, None, count=15, candidates=4,
                      truth=truth)
    assert len(pair.matching) == 15
    assert (inverse[pair.matching.source] == pair.matching.target).all()
    assert np.allclose(pair.errors, 0) and pair.judged.all()
    # the truth forgets the correspondents of three matched sources (and of one vertex that
    # is no feature point): exactly those pairs go unjudged, the others keep their errors
    forgotten = pair.matching.source[[0, 4, 9]]
    partial = perm.copy()
    partial[inverse[forgotten]] = -1
    spare = np.setdiff1d(np.arange(mesh.n_vertices), pair.matching.source)[0]
    partial[inverse[spare]] = -1
    judged = match_pair(mesh, other, *d.values, "wks", d.delta, None, count=15, candidates=4,
                        truth=Correspondence(partial, mesh.n_vertices))
    assert (judged.matching.target == pair.matching.target).all()
    expected = ~np.isin(judged.matching.source, forgotten)
    assert (judged.judged == expected).all() and judged.judged.sum() == 12
    assert np.isnan(judged.errors[~expected]).all()
    assert np.allclose(judged.errors[expected], 0)
    # a wrong partial truth (each known vertex of B given the source of the next one) is
    # judged where it knows something, and the errors are not zero
    shifted = np.where(partial >= 0, perm[(np.arange(perm.size) + 1) % perm.size], -1)
    wrong = match_pair(mesh, other, *d.values, "wks", d.delta, None, count=15, candidates=4,
                       truth=Correspondence(shifted, mesh.n_vertices))
    known = wrong.judged
    assert known.sum() >= 10 and (wrong.errors[known] > 0).all()
    # without a ground truth nothing is judged
    plain = match_pair(mesh, other, *d.values, "wks", d.delta, None, count=15, candidates=4)
    assert plain.errors is None and not plain.judged.any()
