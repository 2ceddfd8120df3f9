"""The perturbation lab: maps, monotone strengths, seeds, topology, spectra, files and the CLI."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh
from scipy.sparse.csgraph import dijkstra

from wksviewer.cli import main
from wksviewer.core import compute_descriptors, compute_spectrum, load_mesh, mesh_from_arrays
from wksviewer.core.correspondence import (CorrespondenceError, ground_truth_path, read_ground_truth,
                                           write_ground_truth)
from wksviewer.core.meshio import write_mesh
from wksviewer.core.perturb import (
    BRIDGE_COUNT, HOLE_COUNT, LOCAL_SCALE, MICRO_FRACTION, NOISE_SIGMA, PERTURBATIONS,
    SAMPLING_KEEP, SHOT_FRACTION, PerturbError, holes, local_scale, micro_holes, noise, perturb,
    sampling, scale, shot_noise, topology)
from wksviewer.core.shapes import bent_tube

GENERATED = [name for name, kind in PERTURBATIONS.items() if kind.function is not None]


@pytest.fixture(scope="module")
def tube():
    return bent_tube()


def directed_edges_unique(mesh) -> bool:
    f = mesh.faces
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    keys = e[:, 0] * mesh.n_vertices + e[:, 1]
    return np.unique(keys).size == keys.size


def test_the_test_shape_is_closed_outward_and_genus_zero(tube):
    topo = tube.topology
    assert (topo.n_components, topo.boundary_edges, topo.nonmanifold_edges) == (1, 0, 0)
    assert tube.euler_characteristic == 2
    assert directed_edges_unique(tube)
    v = tube.vertices[tube.faces]
    assert np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() > 0  # outward


# ---------------------------------------------------------------------------- registry, arguments

def test_registry_names_every_shrec_class_and_isometry_is_not_generated(tube):
    assert set(PERTURBATIONS) == {"noise", "shotnoise", "holes", "microholes", "topology", "sampling",
                          "scale", "localscale", "isometry"}
    assert PERTURBATIONS["isometry"].function is None
    with pytest.raises(ValueError, match="another pose"):
        perturb(tube, "isometry", 3)
    with pytest.raises(ValueError, match="unknown perturbation"):
        perturb(tube, "blur", 3)
    for bad in (0, 6, 2.5, True):
        with pytest.raises(ValueError, match="strength"):
            perturb(tube, "noise", bad)
    with pytest.raises(ValueError, match="seed"):
        perturb(tube, "noise", 1, seed=-1)


@pytest.mark.parametrize("kind", GENERATED)
def test_same_seed_same_result_and_map_shape(tube, kind):
    first = perturb(tube, kind, 3, seed=7)
    second = perturb(tube, kind, 3, seed=7)
    assert first.mesh.hash == second.mesh.hash
    assert np.array_equal(first.ground_truth, second.ground_truth)
    truth = first.ground_truth
    assert truth.dtype == np.int64 and truth.shape == (first.mesh.n_vertices,)
    assert truth.min() >= -1 and truth.max() < tube.n_vertices
    assert (first.kind, first.strength, first.seed) == (kind, 3, 7)
    assert first.summary


@pytest.mark.parametrize("kind", ["noise", "shotnoise", "holes", "microholes", "localscale"])
def test_another_seed_gives_another_result(tube, kind):
    assert perturb(tube, kind, 3, seed=1).mesh.hash != perturb(tube, kind, 3, seed=2).mesh.hash


# ---------------------------------------------------------------------------- kinds that move

def test_noise_moves_along_normals_by_sigma_and_grows_with_strength(tube):
    edge = tube.mean_edge_length
    normals = tube.vertex_normals
    previous = None
    for s in (1, 2, 3, 4, 5):
        result = noise(tube, s, seed=3)
        assert np.array_equal(result.ground_truth, np.arange(tube.n_vertices))
        assert np.array_equal(result.mesh.faces, tube.faces)
        offset = result.mesh.vertices - tube.vertices
        along = np.einsum("ij,ij->i", offset, normals)
        assert np.allclose(offset, along[:, None] * normals, atol=1e-12)
        sigma = NOISE_SIGMA[s - 1] * edge
        assert along.std() == pytest.approx(sigma, rel=0.05)
        assert abs(along.mean()) < 0.1 * sigma
        size = np.linalg.norm(offset, axis=1)
        if previous is not None:  # one draw, scaled: every vertex moves further
            assert (size >= previous - 1e-15).all() and size.sum() > previous.sum()
        previous = size


def test_shot_noise_moves_a_few_vertices_far_and_more_of_them_when_stronger(tube):
    edge = tube.mean_edge_length
    moved_before = set()
    for s in (1, 2, 3, 4, 5):
        result = shot_noise(tube, s, seed=0)
        assert np.array_equal(result.ground_truth, np.arange(tube.n_vertices))
        size = np.linalg.norm(result.mesh.vertices - tube.vertices, axis=1)
        moved = np.flatnonzero(size > 0)
        assert moved.size == round(SHOT_FRACTION[s - 1] * tube.n_vertices)
        assert (size[moved] >= 5 * edge - 1e-9).all() and (size[moved] <= 10 * edge + 1e-9).all()
        assert moved_before <= set(moved.tolist())  # nested levels
        moved_before = set(moved.tolist())


def test_scale_is_uniform_and_invisible_to_the_unit_area_spectrum(tube):
    factors = []
    for s in (1, 3, 5):
        result = scale(tube, s, seed=0)
        assert np.array_equal(result.ground_truth, np.arange(tube.n_vertices))
        d_old = np.linalg.norm(tube.vertices[1:] - tube.vertices[0], axis=1)
        d_new = np.linalg.norm(result.mesh.vertices[1:] - result.mesh.vertices[0], axis=1)
        ratio = d_new / d_old
        assert np.allclose(ratio, ratio[0], rtol=1e-10)
        factors.append(ratio[0])
    assert np.all(np.diff(np.abs(np.log(factors))) > 0)
    assert {scale(tube, 2, seed=k).summary for k in range(8)} == {"scaled by 2", "scaled by 0.5"}
    spectrum = compute_spectrum(tube, 10, cache=False)
    scaled = compute_spectrum(scale(tube, 5, seed=0).mesh, 10, cache=False)
    assert np.allclose(scaled.evals, spectrum.evals, rtol=1e-7)


def test_local_scale_inflates_one_region_only_and_more_when_stronger(tube):
    reach = []
    for s in (1, 2, 3, 4, 5):
        result = local_scale(tube, s, seed=4)
        assert np.array_equal(result.ground_truth, np.arange(tube.n_vertices))
        size = np.linalg.norm(result.mesh.vertices - tube.vertices, axis=1)
        moved = size > 0
        # one region: a small share of the surface, and every moved vertex near the others
        assert 0.01 < moved.mean() < 0.2
        assert result.mesh.area() > tube.area()
        reach.append(size.max())
        assert f"by up to {LOCAL_SCALE[s - 1]:g}" in result.summary
    assert np.all(np.diff(reach) > 0)


# ---------------------------------------------------------------------------- kinds that cut

def assert_kept_vertices_are_source_vertices(source, result):
    truth = result.ground_truth
    assert (truth >= 0).all()
    assert np.unique(truth).size == truth.size
    assert np.array_equal(result.mesh.vertices, source.vertices[truth])
    assert np.all(np.diff(truth) > 0)  # the old order is kept


def source_faces(mesh):
    return {tuple(sorted(f)) for f in mesh.faces.tolist()}


def test_holes_remove_more_area_when_stronger_and_keep_every_other_face(tube):
    area = tube.area()
    lost_before = 0.0
    faces_before = None
    original = source_faces(tube)
    for s in (1, 2, 3, 4, 5):
        result = holes(tube, s, seed=0)
        assert_kept_vertices_are_source_vertices(tube, result)
        mapped = {tuple(sorted(f)) for f in result.ground_truth[result.mesh.faces].tolist()}
        assert mapped <= original
        lost = 1 - result.mesh.area() / area
        count = HOLE_COUNT[s - 1]
        assert 0.6 * count * 0.01 < lost < 1.4 * count * 0.01
        assert lost > lost_before
        if faces_before is not None:
            assert mapped <= faces_before  # nested: stronger holes contain the weaker ones
        faces_before, lost_before = mapped, lost
        # separate disks on a sphere-like surface: each one is a boundary loop, χ = 2 − holes
        assert result.mesh.euler_characteristic == 2 - count
        assert result.mesh.topology.n_components == 1
        assert result.mesh.topology.boundary_edges > 0


def test_holes_are_geodesic_disks_of_the_stated_radius(tube):
    result = holes(tube, 1, seed=5)
    gone = np.setdiff1d(np.arange(tube.n_vertices), result.ground_truth)
    radius = math.sqrt(0.01 * tube.area() / math.pi)
    # two disks: the removed vertices form two connected patches, each no wider than a disk
    # of that radius (measured with Dijkstra on the edge graph, an independent route)
    graph = edge_graph(tube)
    n, labels = sp.csgraph.connected_components(graph[gone][:, gone], directed=False)
    assert n == 2
    for label in range(n):
        members = gone[labels == label]
        spread = dijkstra(graph, indices=members)[:, members].max()
        assert spread < 2 * radius * 1.2  # a disk's diameter, with Dijkstra's overestimate


def edge_graph(mesh):
    f = mesh.faces
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    w = np.linalg.norm(mesh.vertices[e[:, 0]] - mesh.vertices[e[:, 1]], axis=1)
    g = sp.coo_matrix((w, (e[:, 0], e[:, 1])), shape=(mesh.n_vertices,) * 2).tocsr()
    return g.maximum(g.T)


def test_micro_holes_cut_one_rings_and_each_lowers_chi_by_one(tube):
    removed_before = 0
    for s in (1, 3, 5):
        result = micro_holes(tube, s, seed=2)
        assert_kept_vertices_are_source_vertices(tube, result)
        count = round(MICRO_FRACTION[s - 1] * tube.n_vertices)
        gone = np.setdiff1d(np.arange(tube.n_vertices), result.ground_truth)
        assert gone.size == count > removed_before
        removed_before = count
        # exactly the faces around the removed vertices went
        around = np.isin(tube.faces, gone).any(axis=1)
        assert result.mesh.n_faces == tube.n_faces - around.sum()
        assert result.mesh.euler_characteristic == 2 - count
        topo = result.mesh.topology
        assert topo.nonmanifold_edges == 0 and topo.n_components == 1


def test_topology_glues_close_but_intrinsically_far_parts_and_lowers_chi_by_two(tube):
    graph = edge_graph(tube)
    chi = []
    for s in (1, 2, 3, 4, 5):
        result = topology(tube, s, seed=0)
        count = BRIDGE_COUNT[s - 1]
        assert_kept_vertices_are_source_vertices(tube, result)
        assert result.mesh.euler_characteristic == 2 - 2 * count
        topo = result.mesh.topology
        assert (topo.n_components, topo.boundary_edges, topo.nonmanifold_edges) == (1, 0, 0)
        assert directed_edges_unique(result.mesh)  # still consistently oriented
        chi.append(result.mesh.euler_characteristic)
        gone = np.setdiff1d(np.arange(tube.n_vertices), result.ground_truth)
        assert gone.size == 2 * count
        # each removed vertex has a partner: close in space, far along the surface
        distance = dijkstra(graph, indices=gone)[:, gone]
        space = np.linalg.norm(tube.vertices[gone][:, None] - tube.vertices[gone][None], axis=2)
        for row in range(gone.size):
            partners = (distance[row] > 5 * space[row]) & (space[row] < 0.15 * math.sqrt(tube.area()))
            assert partners.any()
    assert np.all(np.diff(chi) < 0)
    # the first shortcut closes the C across its gap: the ends' tips are the nearest parts
    first = topology(tube, 1, seed=0)
    assert "gaps of 0.12" in first.summary


def test_topology_works_with_inward_faces_and_refuses_a_convex_shape(tube):
    inward = mesh_from_arrays(tube.vertices, tube.faces[:, ::-1], name="inward")
    result = topology(inward, 2, seed=0)
    assert result.mesh.euler_characteristic == -2
    assert result.mesh.topology.nonmanifold_edges == 0
    ball = trimesh.creation.icosphere(3)
    with pytest.raises(PerturbError, match="nearly touch"):
        topology(mesh_from_arrays(ball.vertices, ball.faces, name="ball"), 1, seed=0)


def test_topology_on_the_demo_pose_whose_legs_only_come_fairly_close():
    """Pose B of the bundled critter has no gap 5× shorter than the way around on the
    surface; the second tier (3×, within 0.25 √area) still finds five shortcuts."""
    from wksviewer.core.demo import demo_files

    try:
        _, path = demo_files()
    except FileNotFoundError as exc:
        pytest.skip(str(exc))
    pose = load_mesh(path)
    result = topology(pose, 5, seed=0)
    assert result.mesh.euler_characteristic == pose.euler_characteristic - 10
    topo = result.mesh.topology
    assert (topo.n_components, topo.boundary_edges, topo.nonmanifold_edges) == (1, 0, 0)
    spectrum = compute_spectrum(result.mesh, 30, cache=False)
    assert spectrum.k == 30 and np.all(spectrum.evals > 0)


def test_sampling_has_fewer_vertices_when_stronger_and_maps_to_nearby_source_points(tube):
    counts = []
    for s in (1, 2, 3, 4, 5):
        result = sampling(tube, s, seed=0)
        truth = result.ground_truth
        assert (truth >= 0).all() and np.unique(truth).size == truth.size
        n = result.mesh.n_vertices
        assert n == pytest.approx(SAMPLING_KEEP[s - 1] * tube.n_vertices, rel=0.1)
        counts.append(n)
        # the mapped source vertex lies near the new vertex: within an edge of the new mesh
        error = np.linalg.norm(result.mesh.vertices - tube.vertices[truth], axis=1)
        assert np.median(error) < 0.5 * result.mesh.mean_edge_length
        assert error.max() < 1.5 * result.mesh.mean_edge_length
        # and is almost always the nearest source vertex outright
        _, nearest = trimesh.proximity.cKDTree(tube.vertices).query(result.mesh.vertices)
        assert (nearest == truth).mean() > 0.9
    assert np.all(np.diff(counts) < 0)


@pytest.mark.parametrize("kind", GENERATED)
def test_every_kind_at_strength_five_still_has_a_spectrum_and_descriptors(tube, kind):
    result = perturb(tube, kind, 5, seed=0)
    spectrum = compute_spectrum(result.mesh, 30, cache=False)
    assert spectrum.k == 30 and spectrum.n_vertices == result.mesh.n_vertices
    assert np.all(spectrum.evals > 0) and np.all(np.isfinite(spectrum.evecs))
    for descriptor in ("wks", "hks"):
        values = compute_descriptors([compute_spectrum(tube, 30), spectrum], descriptor).values
        assert values[1].shape[0] == result.mesh.n_vertices
        assert np.isfinite(values[1]).all() and (values[1] > 0).any(axis=1).all()


# ---------------------------------------------------------------------------- maps and files

def test_the_inverse_of_a_perturbation_map():
    from wksviewer.core.correspondence import Correspondence

    truth = np.array([4, -1, 0, 4, 2])
    assert Correspondence(truth, 6).target_of_source().tolist() == [2, -1, 4, -1, 0, -1]


def test_ground_truth_round_trip_and_clear_errors(tmp_path):
    truth = np.array([3, -1, 0, 2], dtype=np.int64)
    path = tmp_path / "b.gt.txt"
    write_ground_truth(path, truth)
    assert path.read_text() == "3\n-1\n0\n2\n"
    assert np.array_equal(read_ground_truth(path, 4, n_source=4), truth)
    (tmp_path / "c.txt").write_text("# map of b\n3\n\n-1  # none\n0\n2\n")
    assert np.array_equal(read_ground_truth(tmp_path / "c.txt", 4), truth)
    cases = {
        "missing.txt": (None, "no such file"),
        "short.txt": ("1\n2\n", "holds 2 indices, but the mesh has 4"),
        "word.txt": ("1\n2\nthree\n4\n", "line 3: 'three' is not a vertex index"),
        "low.txt": ("1\n-2\n0\n0\n", "line 2: -2 is not a vertex index"),
        "high.txt": ("1\n2\n0\n9\n", "line 4: vertex 9, but the source mesh has only 4"),
        "empty.txt": ("", "holds no vertex indices"),
    }
    for name, (text, message) in cases.items():
        if text is not None:
            (tmp_path / name).write_text(text)
        with pytest.raises(CorrespondenceError, match=message) as info:
            read_ground_truth(tmp_path / name, 4, n_source=4)
        assert str(info.value).startswith(str(tmp_path / name))
    with pytest.raises(CorrespondenceError, match="folder"):
        read_ground_truth(tmp_path, 4)


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".off"])
def test_written_meshes_reload_to_the_same_arrays(tube, tmp_path, suffix):
    result = perturb(tube, "noise", 2, seed=1)
    path = tmp_path / f"b{suffix}"
    write_mesh(path, result.mesh)
    back = load_mesh(path)
    assert np.array_equal(back.vertices, result.mesh.vertices)
    assert np.array_equal(back.faces, result.mesh.faces)
    with pytest.raises(ValueError, match="use one of"):
        write_mesh(tmp_path / "b.stl", result.mesh)


# ---------------------------------------------------------------------------- command line

def test_cli_writes_the_mesh_and_its_map(tube, tmp_path, capsys):
    source = tmp_path / "tube.ply"
    write_mesh(source, tube)
    out = tmp_path / "holes3.ply"
    assert main(["perturb", str(source), "--kind", "holes", "--strength", "3", "--seed", "0",
                 "-o", str(out)]) == 0
    expected = holes(load_mesh(source), 3, seed=0)
    back = load_mesh(out)
    assert np.array_equal(back.vertices, expected.mesh.vertices)
    assert np.array_equal(back.faces, expected.mesh.faces)
    assert ground_truth_path(out) == tmp_path / "holes3.gt.txt"
    truth = read_ground_truth(tmp_path / "holes3.gt.txt", back.n_vertices, tube.n_vertices)
    assert np.array_equal(truth, expected.ground_truth)
    assert "removed 6 geodesic disks" in capsys.readouterr().err


def test_cli_lists_kinds_and_says_isometry_is_another_pose(tube, tmp_path, capsys):
    assert main(["perturb", "--kind", "list"]) == 0
    listing = capsys.readouterr().out
    for name in PERTURBATIONS:
        assert f"  {name} " in listing
    assert "another pose" in listing
    source = tmp_path / "tube.ply"
    write_mesh(source, tube)
    assert main(["perturb", str(source), "--kind", "isometry", "-o", str(tmp_path / "x.ply")]) == 2
    assert "another pose" in capsys.readouterr().err


def test_cli_errors_are_one_line(tube, tmp_path, capsys):
    source = tmp_path / "tube.ply"
    write_mesh(source, tube)
    ball = tmp_path / "ball.ply"
    sphere = trimesh.creation.icosphere(2)
    write_mesh(ball, mesh_from_arrays(sphere.vertices, sphere.faces))
    out = str(tmp_path / "x.ply")
    cases = [
        (["perturb", str(tmp_path / "none.ply"), "--kind", "noise", "-o", out], "no such file"),
        (["perturb", str(source), "--kind", "noise", "--strength", "6", "-o", out], "--strength"),
        (["perturb", str(source), "--kind", "fog", "-o", out], "unknown"),
        (["perturb", str(source), "--kind", "noise", "-o", str(tmp_path / "x.stl")], ".stl"),
        (["perturb", str(source), "--kind", "noise"], "-o OUT"),
        (["perturb", str(source), "--kind", "noise", "-o", str(tmp_path / "no" / "x.ply")],
         "does not exist"),
        (["perturb", str(ball), "--kind", "topology", "-o", out], "nearly touch"),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert err[-1].startswith("wksviewer: error:") and message in err[-1], (argv, err)
        assert not any("Traceback" in line for line in err)
