"""Mesh loading: formats, vertex order, and one clear error per kind of bad input."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from wksviewer.core import MeshError, load_mesh, mesh_from_arrays
from wksviewer.core.laplacian import build_operators

from wksviewer.core.shapes import bumpy_ellipsoid


def write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".off", ".stl", ".glb"])
def test_formats_round_trip(tmp_path, suffix):
    mesh = bumpy_ellipsoid(2)
    path = tmp_path / f"shape{suffix}"
    trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(path)
    loaded = load_mesh(path)
    assert loaded.name == path.name
    assert loaded.n_faces == mesh.n_faces
    if suffix == ".stl":  # no shared vertices in STL: merged, same surface
        assert loaded.n_vertices == mesh.n_vertices
        assert np.isclose(loaded.area(), mesh.area(), rtol=1e-5)
    else:
        np.testing.assert_allclose(loaded.vertices, mesh.vertices, rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(loaded.faces, mesh.faces)


def test_obj_keeps_file_vertex_order_with_texture_coordinates_and_polygons(tmp_path):
    path = write(tmp_path / "quad.obj", """# a quad with uvs and an unused vertex
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 5 5 5
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 4/4 1/1 2/2 3/3
""")
    mesh = load_mesh(path)
    np.testing.assert_array_equal(mesh.vertices[4], [5, 5, 5])
    np.testing.assert_array_equal(mesh.vertices[3], [0, 1, 0])
    np.testing.assert_array_equal(mesh.faces, [[3, 0, 1], [3, 1, 2]])
    assert any("triangulated 1 polygons" in note for note in mesh.notes)
    assert any("1 vertices belong to no face" in note for note in mesh.notes)
    assert mesh.used_vertices.tolist() == [True, True, True, True, False]


def test_obj_negative_indices(tmp_path):
    path = write(tmp_path / "neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n")
    np.testing.assert_array_equal(load_mesh(path).faces, [[0, 1, 2]])


def test_zero_area_faces_removed_and_mass_positive(tmp_path):
    path = write(tmp_path / "degenerate.obj", """v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
v 2 0 0
f 1 2 3
f 1 3 4
f 1 4 2
f 2 4 3
f 1 2 5
f 2 2 3
""")
    mesh = load_mesh(path)
    assert mesh.n_faces == 4
    assert any("removed 2 faces of zero area" in note for note in mesh.notes)
    operators = build_operators(mesh)
    used = mesh.used_vertices
    assert (operators.mass[used] > 0).all()
    assert not used[4]


def test_hash_depends_on_content_only():
    a = bumpy_ellipsoid(1)
    b = mesh_from_arrays(a.vertices.copy(), a.faces.copy(), name="other")
    assert a.hash == b.hash
    assert a.with_vertices(a.vertices * 2).hash != a.hash


def test_mesh_is_immutable():
    mesh = bumpy_ellipsoid(1)
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0
    with pytest.raises(AttributeError):
        mesh.name = "x"


# one test per kind of bad input: the message names the file and the problem

def test_missing_file(tmp_path):
    path = tmp_path / "nothere.obj"
    with pytest.raises(MeshError, match=f"{path}: no such file"):
        load_mesh(path)


def test_empty_file(tmp_path):
    path = write(tmp_path / "empty.ply", "")
    with pytest.raises(MeshError, match=f"{path}: the file is empty"):
        load_mesh(path)


def test_unreadable_file(tmp_path):
    path = tmp_path / "garbage.ply"
    path.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(MeshError, match=f"{path}: does not start with 'ply'"):
        load_mesh(path)


def test_folder_instead_of_file(tmp_path):
    with pytest.raises(MeshError, match="is a folder"):
        load_mesh(tmp_path)


def test_point_cloud(tmp_path):
    path = tmp_path / "cloud.ply"
    trimesh.PointCloud(np.random.default_rng(0).normal(size=(20, 3))).export(path)
    with pytest.raises(MeshError, match=f"{path}: is a point cloud"):
        load_mesh(path)


def test_line_set(tmp_path):
    path = write(tmp_path / "lines.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nl 1 2\nl 2 3\n")
    with pytest.raises(MeshError, match=f"{path}: the file has 3 vertices but no faces"):
        load_mesh(path)


def test_empty_scene(tmp_path):
    path = write(tmp_path / "empty.gltf", '{"asset": {"version": "2.0"}, "scene": 0, '
                 '"scenes": [{"nodes": []}]}')
    with pytest.raises(MeshError, match=f"{path}: the scene holds no triangle mesh"):
        load_mesh(path)


def test_nan_coordinates(tmp_path):
    path = write(tmp_path / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(MeshError, match=f"{path}: 1 vertices have NaN or infinite coordinates "
                                        r"\(the first is vertex 1\)"):
        load_mesh(path)


def test_infinite_coordinates(tmp_path):
    path = write(tmp_path / "inf.off", "OFF\n3 1 0\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n")
    with pytest.raises(MeshError, match=f"{path}: .*NaN or infinite"):
        load_mesh(path)


def test_no_faces(tmp_path):
    path = write(tmp_path / "nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(MeshError, match=f"{path}: .*no faces"):
        load_mesh(path)


def test_face_index_past_vertices(tmp_path):
    path = write(tmp_path / "past.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
    with pytest.raises(MeshError, match=f"{path}: line 4: vertex index 7, but the file has 3 "
                                        "vertices"):
        load_mesh(path)


def test_face_index_past_vertices_ply(tmp_path):
    path = write(tmp_path / "past.ply", "ply\nformat ascii 1.0\nelement vertex 3\n"
                 "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                 "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n")
    with pytest.raises(MeshError, match=f"{path}: a face uses vertex index 9"):
        load_mesh(path)


def test_all_faces_degenerate(tmp_path):
    path = write(tmp_path / "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")
    with pytest.raises(MeshError, match="zero area"):
        load_mesh(path)


def test_bad_index_token(tmp_path):
    path = write(tmp_path / "token.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n")
    with pytest.raises(MeshError, match=f"{path}: line 4: 'x' is not a vertex index"):
        load_mesh(path)
