"""The bundled demo pair and the teaching shapes (wksviewer.core.demo)."""

from __future__ import annotations

import numpy as np
import pytest

from wksviewer.core import compute_spectrum, load_mesh
from wksviewer.core import demo
from wksviewer.core import shapes


@pytest.fixture(scope="module")
def pair():
    return demo.make_demo_pair()


def _edges(faces):
    return np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]),
                             axis=1), axis=0)


def _single_fan_everywhere(n, faces) -> bool:
    """Every vertex's link (the opposite edges of its faces) is one closed cycle."""
    links = [[] for _ in range(n)]
    for a, b, c in faces.tolist():
        links[a].append((b, c))
        links[b].append((c, a))
        links[c].append((a, b))
    for link in links:
        if not link:
            return False
        successor = dict(link)
        if len(successor) != len(link) or set(successor) != set(successor.values()):
            return False
        start = link[0][0]
        steps, current = 0, successor[start]
        while current != start:
            current = successor[current]
            steps += 1
        if steps + 1 != len(link):  # more than one cycle: a pinched (non-manifold) vertex
            return False
    return True


def _min_angles(mesh):
    p = mesh.vertices[mesh.faces]
    out = []
    for i in range(3):
        a = p[:, (i + 1) % 3] - p[:, i]
        b = p[:, (i + 2) % 3] - p[:, i]
        out.append(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1),
                                         (a * b).sum(axis=1))))
    return np.min(out, axis=0)


def _procrustes_residual(x, y):
    """RMS distance after the best rotation and translation, relative to y's RMS radius."""
    x = x - x.mean(axis=0)
    y = y - y.mean(axis=0)
    u, _, vt = np.linalg.svd(x.T @ y)
    d = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    rotation = u @ d @ vt
    residual = np.sqrt(((x @ rotation - y) ** 2).sum(axis=1).mean())
    return residual / np.sqrt((y ** 2).sum(axis=1).mean())


def test_poses_share_one_mesh(pair):
    a, b = pair
    assert np.array_equal(a.faces, b.faces)
    assert a.n_vertices == b.n_vertices
    assert 5000 <= a.n_vertices <= 15000


@pytest.mark.parametrize("index", [0, 1])
def test_pose_is_a_closed_manifold_sphere(pair, index):
    mesh = pair[index]
    topology = mesh.topology
    assert topology.n_components == 1
    assert topology.boundary_edges == 0
    assert topology.nonmanifold_edges == 0
    assert mesh.used_vertices.all()
    assert _single_fan_everywhere(mesh.n_vertices, mesh.faces)
    n_edges = len(_edges(mesh.faces))
    assert mesh.n_vertices - n_edges + mesh.n_faces == 2  # genus zero
    # outward orientation: positive enclosed volume
    p = mesh.vertices[mesh.faces]
    assert np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() > 0


@pytest.mark.parametrize("index", [0, 1])
def test_triangles_have_no_slivers(pair, index):
    angles = _min_angles(pair[index])
    assert angles.min() > 10.0
    assert np.percentile(angles, 1) > 25.0


def test_poses_differ_by_more_than_a_rigid_motion(pair):
    a, b = pair
    assert _procrustes_residual(a.vertices, b.vertices) > 0.1
    # and a rigid motion of a pose would give (close to) zero: the measure can tell
    rotation = demo._rotation((1, 2, 3), 40.0)
    assert _procrustes_residual(a.vertices, a.vertices @ rotation.T + 3.0) < 1e-9


def test_deformation_is_close_to_isometric(pair):
    a, b = pair
    edges = _edges(a.faces)
    length_a = np.linalg.norm(a.vertices[edges[:, 0]] - a.vertices[edges[:, 1]], axis=1)
    length_b = np.linalg.norm(b.vertices[edges[:, 0]] - b.vertices[edges[:, 1]], axis=1)
    change = np.abs(length_b - length_a) / length_a
    assert np.median(change) < 0.10
    assert abs(b.area() / a.area() - 1) < 0.05


def test_shipped_files_are_the_generated_pair(pair, tmp_path):
    """The committed assets are what the generator makes now, read back in vertex order."""
    for path, mesh in zip(demo.demo_files(), pair):
        loaded = load_mesh(path)
        assert np.array_equal(loaded.vertices, mesh.vertices)
        assert np.array_equal(loaded.faces, mesh.faces)
        assert loaded.hash == mesh.hash
        fresh = tmp_path / path.name
        demo.write_ply(fresh, mesh)
        assert fresh.read_bytes() == path.read_bytes()


def test_rest_mesh_is_deterministic():
    first = demo.make_rest_mesh(spacing=0.07, iterations=3)
    second = demo.make_rest_mesh(spacing=0.07, iterations=3)
    assert np.array_equal(first[0], second[0]) and np.array_equal(first[1], second[1])


def test_script_writes_the_shipped_files(pair, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(demo, "make_demo_pair", lambda: pair)
    assert demo.main(["--out", str(tmp_path / "out")]) == 0
    for path in demo.demo_files():
        assert (tmp_path / "out" / path.name).read_bytes() == path.read_bytes()
    assert f"{pair[0].n_vertices} vertices" in capsys.readouterr().err


def test_missing_demo_files_say_how_to_regenerate(tmp_path, monkeypatch):
    monkeypatch.setattr(demo, "assets_dir", lambda: tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError, match="python -m wksviewer.core.demo"):
        demo.demo_files()


def test_skinning_weights_are_a_partition_of_unity():
    rest, faces = demo.make_rest_mesh(spacing=0.07, iterations=3)
    weights = demo.skinning_weights(rest, faces, demo._skeleton())
    assert (weights >= 0).all()
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-12)
    # the empty pose leaves the rest mesh where it is
    np.testing.assert_allclose(demo.pose_vertices(rest, faces, {}), rest, atol=1e-12)


# ---------------------------------------------------------------------------- teaching shapes

@pytest.mark.parametrize("name", sorted(shapes.EXAMPLES))
def test_teaching_shapes_are_closed_manifolds(name):
    mesh = shapes.EXAMPLES[name]()
    assert 2000 <= mesh.n_vertices <= 5000
    topology = mesh.topology
    assert (topology.n_components, topology.boundary_edges, topology.nonmanifold_edges) == (1, 0, 0)
    assert _single_fan_everywhere(mesh.n_vertices, mesh.faces)
    genus = {"sphere": 0, "ellipsoid": 0, "torus": 1}[name]
    euler = mesh.n_vertices - len(_edges(mesh.faces)) + mesh.n_faces
    assert euler == 2 - 2 * genus
    assert _min_angles(mesh).min() > 25.0


def test_torus_area_is_analytic():
    mesh = shapes.torus(major=1.0, minor=0.4)
    assert mesh.area() == pytest.approx(4 * np.pi ** 2 * 1.0 * 0.4, rel=0.01)


def test_sphere_has_repeated_eigenvalues_and_ellipsoid_splits_them():
    """At unit area the sphere's eigenvalues are 4π·l(l+1) with multiplicity 2l+1."""
    sphere = compute_spectrum(shapes.sphere(), 15, cache=False)
    np.testing.assert_allclose(sphere.evals[:3], 4 * np.pi * 2, rtol=0.01)
    np.testing.assert_allclose(sphere.evals[3:8], 4 * np.pi * 6, rtol=0.02)
    np.testing.assert_allclose(sphere.evals[8:15], 4 * np.pi * 12, rtol=0.03)
    ellipsoid = compute_spectrum(shapes.ellipsoid(), 3, cache=False)
    spread = (ellipsoid.evals[2] - ellipsoid.evals[0]) / ellipsoid.evals[0]
    assert spread > 0.2  # the triple eigenvalue of the sphere is split
