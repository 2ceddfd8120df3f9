"""Which meshes the figures use, the demo's extra poses, how far poses are apart, and the points
the figures show."""

from __future__ import annotations

import numpy as np
import pytest

from wksviewer.core import compute_descriptors, compute_spectrum
from wksviewer.core.demo import demo_files
from wksviewer.core.meshio import load_mesh
from wksviewer.core.mesh import Mesh
from wksviewer.paper.data import (DEMO_EXTRA_POSES, DataError, demo_dataset, demo_pose,
                                  folder_dataset)
from wksviewer.paper.points import feature_points, four_points, leg_point
from wksviewer.paper.workbench import Workbench, pose_difference

from .conftest import SMALL


def _poses(folder, count, mesh):
    folder.mkdir(parents=True)
    for i in range(count):
        (folder / f"{i + 1}.obj").write_text("".join(f"v {x} {y} {z}\n" for x, y, z in
                                                     mesh.vertices) +
                                             "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in
                                                     mesh.faces))


def test_a_folder_gives_samba_the_pairs_cat_the_single_shape_and_up_to_four_shapes(tmp_path):
    from wksviewer.core.shapes import icosphere

    mesh = icosphere(1)
    for name, count in (("lion-poses", 5), ("cat-poses", 3), ("samba", 2), ("horse", 4),
                        ("zebra", 2)):
        _poses(tmp_path / name, count, mesh)
    (tmp_path / "empty").mkdir()
    _poses(tmp_path / "one-pose", 1, mesh)
    dataset = folder_dataset(tmp_path)
    assert dataset.pair.name == "samba" and dataset.single.name == "cat-poses"
    assert [s.name for s in dataset.poses] == ["samba", "cat-poses", "horse", "lion-poses"]
    names = [p.path.name for p in folder_dataset(tmp_path).poses[3].poses]
    assert names == ["1.obj", "2.obj", "3.obj", "4.obj", "5.obj"]


def test_without_samba_the_shape_with_most_poses_is_the_pair(tmp_path):
    from wksviewer.core.shapes import icosphere

    for name, count in (("a", 2), ("b", 3)):
        _poses(tmp_path / name, count, icosphere(1))
    dataset = folder_dataset(tmp_path)
    assert dataset.pair.name == "b" and dataset.single.name == "b"


def test_a_folder_without_shapes_is_one_clear_error(tmp_path):
    with pytest.raises(DataError, match="is not a folder"):
        folder_dataset(tmp_path / "missing")
    with pytest.raises(DataError, match="no folder with two or more mesh files"):
        folder_dataset(tmp_path)


def test_poses_of_one_shape_must_share_the_vertex_count(tmp_path):
    from wksviewer.core.shapes import icosphere

    _poses(tmp_path / "s", 1, icosphere(1))
    (tmp_path / "s" / "2.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                          "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    shape = folder_dataset(tmp_path).pair
    with pytest.raises(DataError, match="share one vertex order"):
        Workbench(SMALL).meshes(shape)


def test_the_demo_poses_share_the_bundled_files_vertex_order():
    dataset = demo_dataset()
    a = load_mesh(demo_files()[0])
    assert len(dataset.pair.poses) == 2 + len(DEMO_EXTRA_POSES)
    assert dataset.pair.partner == 1
    extra = demo_pose("c")
    assert np.array_equal(extra.faces, a.faces)
    assert extra.n_vertices == a.n_vertices
    assert 0.02 < pose_difference(a, extra) < 0.5  # another pose, not another shape


def test_pose_difference_ignores_rigid_motion_and_sees_articulation():
    from wksviewer.core.shapes import wavy_torus

    flat, bent = wavy_torus(600), wavy_torus(600, 0.5)
    angle = 0.7
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0],
                         [0, 0, 1]])
    moved = Mesh(flat.vertices @ rotation.T + [3.0, -1.0, 2.0], flat.faces)
    assert pose_difference(flat, moved) < 1e-12
    assert pose_difference(flat, bent) > 0.01


def test_the_others_come_partner_first_then_farthest_first(small_dataset):
    workbench = Workbench(SMALL)
    shape = small_dataset.pair
    others = workbench.others(shape)
    meshes = workbench.meshes(shape)
    gaps = [pose_difference(meshes[0], meshes[i]) for i in others]
    assert sorted(others) == list(range(1, len(shape.poses)))
    assert gaps == sorted(gaps, reverse=True)


def test_the_leg_point_is_on_a_leg_of_the_critter(small_dataset):
    workbench = Workbench(SMALL)
    mesh = workbench.meshes(small_dataset.pair)[0]
    wks = compute_descriptors([compute_spectrum(mesh, SMALL.k)], "wks", SMALL.n_energies)
    features = feature_points(wks, mesh)
    point = leg_point(mesh, features, np.array([0.0, 0.0, 1.0]))
    # the critter's body is about y = 1 high and its feet stand on y = 0: a leg point is
    # between them, and on the side facing +z
    assert 0.15 < mesh.vertices[point, 1] < 0.75
    assert mesh.vertices[point, 2] > 0
    assert point not in features


def test_four_points_pick_an_alike_and_an_unlike_pair(small_dataset):
    mesh = Workbench(SMALL).meshes(small_dataset.single)[0]
    wks = compute_descriptors([compute_spectrum(mesh, SMALL.k)], "wks", SMALL.n_energies)
    features = feature_points(wks, mesh)
    chosen = four_points(wks, features)
    d = chosen.distances
    assert len(set(chosen.alike + chosen.unlike)) == 4
    assert d["alike low"] <= d["unlike low"]
    assert d["alike high"] >= d["median high"]
    with pytest.raises(ValueError, match="WKS"):
        four_points(compute_descriptors([compute_spectrum(mesh, SMALL.k)], "hks"), features)
