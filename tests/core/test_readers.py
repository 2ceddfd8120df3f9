"""The readers follow the formats as other readers accept them, refuse what is short of its
header, apply scene transforms, and turn any corruption into one line (issue 14, classes 5, 6,
8; a Hypothesis property test of all of it)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wksviewer.core import MeshError, compute_spectrum, load_mesh, mesh_from_arrays
from wksviewer.core.meshio import MESH_FORMATS, write_mesh
from wksviewer.core.shapes import bumpy_ellipsoid, icosphere


@pytest.fixture(scope="module")
def small():
    return bumpy_ellipsoid(1)


def _obj(mesh, vertex, face, before="", between="\n"):
    lines = [before]
    lines += [vertex(i, x, y, z) for i, (x, y, z) in enumerate(mesh.vertices.tolist())]
    lines += [face(j, a + 1, b + 1, c + 1) for j, (a, b, c) in enumerate(mesh.faces.tolist())]
    return between.join(lines) + "\n"


VARIANTS = {
    "tabs": (lambda i, x, y, z: f"v\t{x!r}\t{y!r}\t{z!r}", lambda j, a, b, c: f"f\t{a}\t{b}\t{c}"),
    "leading spaces": (lambda i, x, y, z: f"   v  {x!r} {y!r}  {z!r}  ",
                       lambda j, a, b, c: f"  f {a} {b} {c}"),
    "one leading space in the middle": (
        lambda i, x, y, z: (" " if i == 7 else "") + f"v {x!r} {y!r} {z!r}",
        lambda j, a, b, c: f"f {a} {b} {c}"),
    "w and colours": (lambda i, x, y, z: f"v {x!r} {y!r} {z!r} " + ("1.0" if i % 2 else
                                                                     "0.5 0.25 1"),
                      lambda j, a, b, c: f"f {a} {b} {c}"),
    "v/vt/vn, v//vn, v/vt": (lambda i, x, y, z: f"v {x!r} {y!r} {z!r}\nvt 0 0\nvn 0 0 1",
                             lambda j, a, b, c: [f"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}",
                                                 f"f {a}//{a} {b}//{b} {c}//{c}",
                                                 f"f {a}/{a} {b}/{b} {c}/{c}"][j % 3]),
    "continuations and comments": (lambda i, x, y, z: f"v {x!r} \\\n  {y!r} {z!r}  # vertex {i}",
                                   lambda j, a, b, c: f"# face {j}\nf {a} \\\n{b} {c}"),
}


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_class5_obj_is_read_as_other_readers_read_it(tmp_path, small, variant):
    vertex, face = VARIANTS[variant]
    path = tmp_path / "m.obj"
    path.write_text(_obj(small, vertex, face, before="# made by a test\nmtllib x.mtl\no thing"))
    mesh = load_mesh(path)
    np.testing.assert_array_equal(mesh.vertices, small.vertices)
    np.testing.assert_array_equal(mesh.faces, small.faces)


def test_class5_negative_indices_count_back_from_the_latest_vertex(tmp_path, small):
    # each face right after its own three vertices, with relative indices: -3 -2 -1
    lines = []
    for a, b, c in small.faces.tolist():
        for v in (a, b, c):
            lines.append("v " + " ".join(repr(x) for x in small.vertices[v].tolist()))
        lines.append("f -3 -2 -1")
    path = tmp_path / "relative.obj"
    path.write_text("\n".join(lines) + "\n")
    mesh = load_mesh(path)
    assert mesh.n_vertices == 3 * small.n_faces
    np.testing.assert_array_equal(mesh.faces, np.arange(3 * small.n_faces).reshape(-1, 3))


def test_class5_a_skipped_vertex_line_changed_the_spectrum(tmp_path):
    """The case seen: one indented ``v`` line shifted later indices, and the spectrum with it."""
    sphere = icosphere(2)
    text = _obj(sphere, lambda i, x, y, z: ("  " if i == 5 else "") + f"v {x!r} {y!r} {z!r}",
                lambda j, a, b, c: f"f {a} {b} {c}")
    (tmp_path / "s.obj").write_text(text)
    mesh = load_mesh(tmp_path / "s.obj")
    evals = compute_spectrum(mesh, 3, cache=False).evals
    np.testing.assert_array_equal(evals, compute_spectrum(sphere, 3, cache=False).evals)
    assert evals[0] == pytest.approx(8 * np.pi, rel=0.03)  # the unit-area sphere's λ₁ = 8π


def _ascii_ply(mesh, drop_vertices=0, drop_faces=0):
    head = (f"ply\nformat ascii 1.0\nelement vertex {mesh.n_vertices}\nproperty float x\n"
            f"property float y\nproperty float z\nelement face {mesh.n_faces}\n"
            "property list uchar int vertex_indices\nend_header\n")
    vertices = [" ".join(map(repr, v)) for v in mesh.vertices.tolist()]
    faces = [f"3 {a} {b} {c}" for a, b, c in mesh.faces.tolist()]
    vertices = vertices[:len(vertices) - drop_vertices]
    faces = faces[:len(faces) - drop_faces]
    return head + "\n".join(vertices + faces) + "\n"


def _off(mesh, drop_vertices=0, drop_faces=0):
    vertices = [" ".join(map(repr, v)) for v in mesh.vertices.tolist()]
    faces = [f"3 {a} {b} {c}" for a, b, c in mesh.faces.tolist()]
    return (f"OFF\n{mesh.n_vertices} {mesh.n_faces} 0\n" +
            "\n".join(vertices[:len(vertices) - drop_vertices] +
                      faces[:len(faces) - drop_faces]) + "\n")


@pytest.mark.parametrize("write, suffix", [(_ascii_ply, ".ply"), (_off, ".off")])
def test_class6_fewer_elements_than_the_header_declares_are_refused(tmp_path, small, write,
                                                                    suffix):
    whole = tmp_path / f"whole{suffix}"
    whole.write_text(write(small))
    assert load_mesh(whole).n_faces == small.n_faces
    for drop in ({"drop_faces": 1}, {"drop_faces": 5}, {"drop_vertices": 1, "drop_faces": 80}):
        short = tmp_path / f"short{suffix}"
        short.write_text(write(small, **drop))
        with pytest.raises(MeshError, match=r"declares .*(truncated\?)"):
            load_mesh(short)


def test_class8_scene_transforms_are_applied(tmp_path):
    sphere = icosphere(2)
    scene = trimesh.Scene()
    stretch = np.diag([3.0, 1.0, 1.0, 1.0])
    stretch[:3, 3] = [0.5, 0.0, -2.0]
    scene.add_geometry(trimesh.Trimesh(sphere.vertices, sphere.faces, process=False),
                       transform=stretch)
    path = tmp_path / "scaled.glb"
    scene.export(path)
    mesh = load_mesh(path)
    np.testing.assert_allclose(mesh.vertices, sphere.vertices * [3, 1, 1] + [0.5, 0, -2],
                               atol=1e-6)
    assert any("transforms" in note for note in mesh.notes)
    # and the spectrum is the ellipsoid's, not the sphere's (whose λ₁ is 8π at unit area)
    assert compute_spectrum(mesh, 3, cache=False).evals[0] < 0.8 * 8 * np.pi


# ------------------------------------------------------------------------- property tests

@st.composite
def meshes(draw):
    """A random valid mesh: a jittered icosphere (vertices in file order, any scale)."""
    subdivisions = draw(st.integers(0, 1))
    base = icosphere(subdivisions)
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    scale = draw(st.sampled_from([1e-3, 1.0, 250.0]))
    vertices = scale * (base.vertices + 0.1 * rng.standard_normal(base.vertices.shape))
    order = rng.permutation(base.n_vertices)  # any vertex order must survive
    inverse = np.argsort(order)
    return mesh_from_arrays(vertices[order], inverse[base.faces])


PROPERTY = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@PROPERTY
@given(mesh=meshes(), suffix=st.sampled_from(MESH_FORMATS))
def test_random_valid_meshes_read_back_identically_in_every_format(tmp_path, mesh, suffix):
    path = tmp_path / f"m{suffix}"
    write_mesh(path, mesh)
    back = load_mesh(path)
    np.testing.assert_array_equal(back.vertices, mesh.vertices)
    np.testing.assert_array_equal(back.faces, mesh.faces)


@PROPERTY
@given(mesh=meshes(), suffix=st.sampled_from(MESH_FORMATS), data=st.data())
def test_corrupted_files_give_a_mesh_or_a_one_line_mesh_error(tmp_path, mesh, suffix, data):
    path = tmp_path / f"m{suffix}"
    write_mesh(path, mesh)
    raw = bytearray(path.read_bytes())
    for _ in range(data.draw(st.integers(1, 8))):
        kind = data.draw(st.sampled_from(["flip", "cut", "insert"]))
        at = data.draw(st.integers(0, len(raw) - 1))
        if kind == "flip":
            raw[at] = data.draw(st.integers(0, 255))
        elif kind == "cut":
            del raw[at:at + data.draw(st.integers(1, 64))]
        else:
            raw[at:at] = data.draw(st.binary(min_size=1, max_size=16))
        if not raw:
            raw = bytearray(b"\0")
    path.write_bytes(bytes(raw))
    try:
        back = load_mesh(path)
    except MeshError as exc:
        message = str(exc)
        assert message.startswith(str(path)) and "\n" not in message
    else:  # whatever it read is a valid mesh: finite coordinates, indices in range
        assert np.isfinite(back.vertices).all()
        assert back.faces.min() >= 0 and back.faces.max() < back.n_vertices


# ---------------------------------------------------------------- the plain binary PLY reader

def _plain_ply(mesh, order="<", extra_vertex=(), count="u1", index="i4"):
    """A binary PLY with x y z floats (and ``extra_vertex`` (name, numpy type) properties
    after them), then one list of triangles."""
    kinds = {"f4": "float", "f8": "double", "u1": "uchar", "i4": "int", "u4": "uint",
             "i2": "short"}
    fmt = {"<": "binary_little_endian", ">": "binary_big_endian"}[order]
    head = (f"ply\nformat {fmt} 1.0\ncomment a test\nelement vertex {mesh.n_vertices}\n"
            "property float x\nproperty float y\nproperty float z\n"
            + "".join(f"property {kinds[t]} {name}\n" for name, t in extra_vertex)
            + f"element face {mesh.n_faces}\nproperty list {kinds[count]} {kinds[index]} "
            "vertex_indices\nend_header\n")
    vertex = np.zeros(mesh.n_vertices, [(a, order + "f4") for a in "xyz"]
                      + [(name, order + t) for name, t in extra_vertex])
    for axis, column in zip("xyz", mesh.vertices.T):
        vertex[axis] = column
    for name, _ in extra_vertex:
        vertex[name] = 1
    face = np.zeros(mesh.n_faces, [("n", order + count), ("v", order + index, (3,))])
    face["n"], face["v"] = 3, mesh.faces
    return head.encode() + vertex.tobytes() + face.tobytes()


@pytest.mark.parametrize("layout", [
    {}, {"order": ">"}, {"extra_vertex": (("red", "u1"), ("distance", "f8"))},
    {"count": "i4", "index": "u4"}])
def test_a_plain_binary_ply_is_read_without_trimesh_to_the_arrays_trimesh_reads(
        tmp_path, small, layout):
    path = tmp_path / "plain.ply"
    path.write_bytes(_plain_ply(small, **layout))
    mesh = load_mesh(path)
    with_trimesh = trimesh.load(str(path), process=False)
    assert np.array_equal(mesh.vertices, np.asarray(with_trimesh.vertices, np.float64))
    assert np.array_equal(mesh.faces, np.asarray(with_trimesh.faces))
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64


def test_the_files_write_mesh_writes_and_the_demo_take_the_plain_reader(tmp_path, small):
    from wksviewer.core.demo import demo_files
    from wksviewer.core.meshio import _read_plain_ply

    path = write_mesh(tmp_path / "written.ply", small, vertex_values={"v": small.vertices[:, 0]},
                      vertex_colors=np.zeros((small.n_vertices, 3), np.uint8))
    for file in (path, *demo_files()):
        vertices, faces = _read_plain_ply(file)
        reference = trimesh.load(str(file), process=False)
        assert np.array_equal(vertices, reference.vertices)
        assert np.array_equal(faces, reference.faces)


def test_a_ply_the_plain_reader_does_not_take_goes_to_trimesh(tmp_path, small):
    from wksviewer.core.meshio import _read_plain_ply

    data = bytearray(_plain_ply(small))
    quads = tmp_path / "quad.ply"  # the last face a quad: trimesh's business (it splits it)
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
            "property float y\nproperty float z\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n").encode()
    quads.write_bytes(head + np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
                                      "<f4").tobytes() + bytes([4]) + np.arange(4, dtype="<i4").tobytes())
    assert _read_plain_ply(quads) is None
    assert load_mesh(quads).n_faces == 2
    trailing = tmp_path / "trailing.ply"
    trailing.write_bytes(bytes(data) + b"\0" * 4)
    assert _read_plain_ply(trailing) is None
    edges = tmp_path / "edges.ply"  # a third element
    edges.write_bytes(bytes(data).replace(b"end_header", b"element edge 0\nproperty int v\nend_header"))
    assert _read_plain_ply(edges) is None
