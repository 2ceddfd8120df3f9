"""Reading and writing triangle mesh files.

The one rule that matters here: vertex indices stay those of the file. Correspondences
between poses (vertex i of one file is vertex i of the other) depend on it, so nothing here
merges, drops or reorders vertices (STL, which has no shared vertices, is the exception).
:func:`write_mesh` writes files that :func:`load_mesh` reads back to the same arrays.
"""

from __future__ import annotations

import os
import stat
import warnings
from pathlib import Path
from typing import Optional

import numpy as np

from .files import atomic_write
from .mesh import Mesh, MeshError, mesh_from_arrays

__all__ = ["load_mesh", "write_mesh", "MESH_FORMATS", "READ_FORMATS"]

#: The suffixes of the mesh files :func:`load_mesh` is meant for (what folders are searched for).
READ_FORMATS = (".obj", ".ply", ".off", ".stl", ".glb", ".gltf")

# Formats that store no shared vertices: vertex order is meaningless, identical ones are merged.
_SOUP_FORMATS = {".stl"}


def load_mesh(path, name: str | None = None) -> Mesh:
    """Read a triangle mesh from a file, keeping the file's vertex order.

    OBJ and OFF are read by our own parsers (trimesh's OBJ reader reorders vertices that carry
    texture coordinates and drops unused ones); PLY, STL, GLB/GLTF and the rest through trimesh
    with ``process=False``, after a check of the PLY header against the file's size. A scene's
    node transforms are applied. STL stores each triangle with its own corners, so identical
    corners are merged there (the format has no vertex order to keep).

    Raises
    ------
    MeshError
        Missing, empty, unreadable or not a regular file; a file that is not what its
        extension says or holds less than its header declares; not a surface; bad coordinates
        or indices. The message is one line that starts with the path.
    """
    path = Path(path)
    label = str(path)
    name = name or path.name
    if not path.exists():
        raise MeshError(f"{label}: no such file")
    if path.is_dir():
        raise MeshError(f"{label}: is a folder, not a mesh file")
    try:
        info = path.stat()
    except OSError as exc:
        raise MeshError(f"{label}: cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise MeshError(f"{label}: is not a regular file (a pipe or a device cannot be read as a "
                        "mesh)")
    if info.st_size == 0:
        raise MeshError(f"{label}: the file is empty")
    if not os.access(path, os.R_OK):
        raise MeshError(f"{label}: cannot be read (permission denied)")

    suffix = path.suffix.lower()
    try:
        if suffix == ".obj":
            vertices, faces = _read_obj(path, label)
            return mesh_from_arrays(vertices, faces, name=name, source=label)
        if suffix == ".off":
            vertices, faces = _read_off(path, label)
            return mesh_from_arrays(vertices, faces, name=name, source=label)
        if suffix == ".ply":
            _check_ply(path, label, info.st_size)
            arrays = _read_plain_ply(path)
            if arrays is not None:
                return mesh_from_arrays(*arrays, name=name, source=label)
    except OSError as exc:
        raise MeshError(f"{label}: cannot be read ({exc.strerror or exc})") from None
    return _load_with_trimesh(path, label, name, suffix)


def _lines(path: Path):
    """(line number, tokens) of a text mesh file: comments after ``#`` and blank lines dropped,
    a line ending in a backslash continued on the next."""
    with open(path, "r", encoding="utf-8", errors="replace") as handle:
        pending, first = "", 0
        for number, line in enumerate(handle, 1):
            line = line.split("#", 1)[0].rstrip()
            if line.endswith("\\"):
                pending += line[:-1] + " "
                first = first or number
                continue
            text, where = pending + line, first or number
            pending, first = "", 0
            tokens = text.split()
            if tokens:
                yield where, tokens
        if pending.split():
            yield first, pending.split()


def _number_error(label, number, token):
    return MeshError(f"{label}: line {number}: {token[:40]!r} is not a number")


def _read_obj(path: Path, label: str):
    """Vertices and polygons of an OBJ file, as other readers accept it: any whitespace, ``v``
    with 3 to 7 numbers (w, colours), ``f v``, ``f v/vt``, ``f v//vn``, ``f v/vt/vn``, negative
    indices relative to the latest vertex, line continuations, ``#`` comments."""
    vertices, polygons, face_lines = [], [], []
    for number, tokens in _lines(path):
        keyword = tokens[0]
        if keyword == "v":
            if len(tokens) < 4:
                raise MeshError(f"{label}: line {number}: a vertex needs three coordinates, got "
                                f"{len(tokens) - 1}")
            try:
                vertices.append([float(t) for t in tokens[1:4]])
                [float(t) for t in tokens[4:8]]  # w or a colour: numbers, unused
            except ValueError:
                bad = next(t for t in tokens[1:8] if not _is_number(t))
                raise _number_error(label, number, bad) from None
        elif keyword == "f":
            if len(tokens) < 4:
                raise MeshError(f"{label}: line {number}: a face needs three corners, got "
                                f"{len(tokens) - 1}")
            corners = []
            for token in tokens[1:]:
                try:
                    k = int(token.split("/", 1)[0])
                except ValueError:
                    raise MeshError(f"{label}: line {number}: {token[:40]!r} is not a vertex "
                                    "index") from None
                if k == 0:
                    raise MeshError(f"{label}: line {number}: vertex index 0 (OBJ counts from 1)")
                if k < 0:  # relative: -1 is the latest vertex
                    if -k > len(vertices):
                        raise MeshError(f"{label}: line {number}: relative vertex index {k}, but "
                                        f"only {len(vertices)} vertices come before it")
                    corners.append(len(vertices) + k)
                else:
                    corners.append(k - 1)
            polygons.append(corners)
            face_lines.append(number)
    if not vertices:
        raise MeshError(f"{label}: no vertices found (is this an OBJ file?)")
    n = len(vertices)
    for corners, number in zip(polygons, face_lines):
        if max(corners) >= n:
            raise MeshError(f"{label}: line {number}: vertex index {max(corners) + 1}, but the "
                            f"file has {n} vertices (OBJ counts from 1)")
    vertices = np.array(vertices, dtype=np.float64)
    if polygons and all(len(p) == 3 for p in polygons):
        faces = np.array(polygons, dtype=np.int64)
    else:
        faces = polygons
    return vertices, faces


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _read_off(path: Path, label: str):
    """Vertices and polygons of an OFF file (``OFF``, ``COFF``, ``NOFF``… header, counts on the
    header line or the next, colours after the coordinates ignored); a file with fewer
    vertices or faces than its counts is refused."""
    lines = _lines(path)
    try:
        number, tokens = next(lines)
    except StopIteration:
        raise MeshError(f"{label}: holds no OFF header") from None
    if not tokens[0].upper().endswith("OFF"):
        raise MeshError(f"{label}: does not start with OFF (is this an OFF file?)")
    counts = tokens[1:]
    if not counts:
        try:
            number, counts = next(lines)
        except StopIteration:
            raise MeshError(f"{label}: the header has no vertex and face counts") from None
    try:
        n_vertices, n_faces = int(counts[0]), int(counts[1])
    except (ValueError, IndexError):
        raise MeshError(f"{label}: line {number}: expected the counts 'vertices faces edges', "
                        f"got {' '.join(counts)[:40]!r}") from None
    if n_vertices < 0 or n_faces < 0:
        raise MeshError(f"{label}: line {number}: negative counts {n_vertices} {n_faces}")
    vertices, polygons = [], []
    for number, tokens in lines:
        if len(vertices) < n_vertices:
            if len(tokens) < 3:
                raise MeshError(f"{label}: line {number}: a vertex needs three coordinates")
            try:
                vertices.append([float(t) for t in tokens[:3]])
            except ValueError:
                bad = next(t for t in tokens[:3] if not _is_number(t))
                raise _number_error(label, number, bad) from None
        elif len(polygons) < n_faces:
            try:
                k = int(tokens[0])
                corners = [int(t) for t in tokens[1:1 + k]]
            except ValueError:
                raise MeshError(f"{label}: line {number}: {' '.join(tokens)[:40]!r} is not a "
                                "face (a count, then that many vertex indices)") from None
            if k < 3 or len(corners) < k:
                raise MeshError(f"{label}: line {number}: a face of {k} corners lists "
                                f"{len(corners)}")
            bad = [c for c in corners if not 0 <= c < n_vertices]
            if bad:
                raise MeshError(f"{label}: line {number}: vertex index {bad[0]}, but the file "
                                f"has {n_vertices} vertices (OFF counts from 0)")
            polygons.append(corners)
        else:
            break
    if len(vertices) < n_vertices or len(polygons) < n_faces:
        raise MeshError(f"{label}: the header declares {n_vertices} vertices and {n_faces} "
                        f"faces, but the file holds {len(vertices)} and {len(polygons)} "
                        "(truncated?)")
    vertices = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    if polygons and all(len(p) == 3 for p in polygons):
        return vertices, np.array(polygons, dtype=np.int64)
    return vertices, polygons


#: Bytes of each PLY scalar type.
_PLY_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2,
              "int16": 2, "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4,
              "float": 4, "float32": 4, "double": 8, "float64": 8}


def _check_ply(path: Path, label: str, size: int) -> None:
    """Read the PLY header (at most 64 KiB) and refuse, before trimesh reads the whole file, one
    that is no PLY file or holds less than its header declares: a binary file smaller than the
    smallest size its element counts imply, an ASCII file with fewer element lines."""
    with open(path, "rb") as handle:
        head = handle.read(65536)
    if not head.startswith(b"ply"):
        raise MeshError(f"{label}: does not start with 'ply' (is this a PLY file?)")
    end = head.find(b"end_header")
    if end < 0:
        raise MeshError(f"{label}: no end_header in the first 64 KiB (not a PLY header)")
    body_start = head.index(b"\n", end) + 1 if b"\n" in head[end:] else len(head)
    try:
        header = head[:end].decode("ascii")
    except UnicodeDecodeError:
        raise MeshError(f"{label}: the PLY header is not ASCII text") from None
    fmt, elements = None, []
    for line in header.splitlines()[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        try:
            if words[0] == "format":
                fmt = words[1]
            elif words[0] == "element":
                elements.append([words[1], int(words[2]), 0, False])
            elif words[0] == "property" and elements:
                if words[1] == "list":
                    elements[-1][2] += _PLY_SIZES[words[2]]  # at least the count of each list
                    elements[-1][3] = True
                else:
                    elements[-1][2] += _PLY_SIZES[words[1]]
        except (IndexError, ValueError, KeyError):
            raise MeshError(f"{label}: bad PLY header line {line.strip()[:60]!r}") from None
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise MeshError(f"{label}: unknown PLY format {fmt!r}")
    if any(count < 0 for _, count, _, _ in elements):
        raise MeshError(f"{label}: the PLY header declares a negative element count")
    described = ", ".join(f"{count} {kind}" for kind, count, _, _ in elements)
    if fmt == "ascii":
        with open(path, "rb") as handle:
            handle.seek(body_start)
            lines = sum(1 for line in handle if line.strip())
        needed = sum(count for _, count, _, _ in elements)
        if lines < needed:
            raise MeshError(f"{label}: the header declares {described} ({needed} lines), but "
                            f"the file holds {lines} (truncated?)")
        return
    needed = body_start + sum(count * record for _, count, record, _ in elements)
    if size < needed:
        raise MeshError(f"{label}: the header declares {described}, which need at least "
                        f"{needed:,} bytes, but the file has {size:,} (truncated?)")


#: numpy's names of the PLY scalar types.
_PLY_DTYPES = {"char": "i1", "uchar": "u1", "int8": "i1", "uint8": "u1", "short": "i2",
               "ushort": "u2", "int16": "i2", "uint16": "u2", "int": "i4", "uint": "u4",
               "int32": "i4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
               "float64": "f8"}


def _read_plain_ply(path: Path):
    """(vertices (n, 3) float64, faces (m, 3) int64) of a binary PLY file laid out as
    :func:`write_mesh` (and most programs) write one — a vertex element of scalar properties
    with x, y, z, then a face element of one list of triangles and nothing else — read with
    numpy alone; None for any other layout (trimesh reads that). For the viewer's start: the
    demo's files are read in milliseconds instead of after trimesh's import (0.4 s)."""
    with open(path, "rb") as handle:
        head = handle.read(65536)
        end = head.find(b"end_header")
        if end < 0 or b"\n" not in head[end:]:
            return None
        body = head.index(b"\n", end) + 1
        elements, fmt = [], None
        for line in head[:end].decode("ascii", "replace").splitlines()[1:]:
            words = line.split()
            if not words or words[0] in ("comment", "obj_info"):
                continue
            if words[0] == "format":
                fmt = words[1]
            elif words[0] == "element" and len(words) == 3:
                elements.append((words[1], int(words[2]), []))
            elif words[0] == "property" and elements:
                elements[-1][2].append(words[1:])
            else:
                return None
        order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
        if order is None or [e[0] for e in elements] != ["vertex", "face"]:
            return None
        (_, n_vertices, vertex_props), (_, n_faces, face_props) = elements
        if (any(len(p) != 2 or p[0] not in _PLY_DTYPES for p in vertex_props)
                or len(face_props) != 1 or len(face_props[0]) != 4
                or face_props[0][0] != "list" or face_props[0][1] not in _PLY_DTYPES
                or face_props[0][2] not in _PLY_DTYPES):
            return None
        vertex_type = np.dtype([(name, order + _PLY_DTYPES[kind]) for kind, name in vertex_props])
        if not {"x", "y", "z"} <= set(vertex_type.names) or len(set(vertex_type.names)) < len(
                vertex_type.names):
            return None
        count_type = np.dtype(order + _PLY_DTYPES[face_props[0][1]])
        index_type = np.dtype(order + _PLY_DTYPES[face_props[0][2]])
        if index_type.kind not in "iu":
            return None
        face_type = np.dtype([("count", count_type), ("corners", index_type, (3,))])
        handle.seek(body)
        data = handle.read(vertex_type.itemsize * n_vertices + face_type.itemsize * n_faces + 1)
    if len(data) != vertex_type.itemsize * n_vertices + face_type.itemsize * n_faces:
        return None  # not all triangles (or more after them): trimesh's business
    split = vertex_type.itemsize * n_vertices
    records = np.frombuffer(data, vertex_type, n_vertices)
    faces = np.frombuffer(data, face_type, n_faces, offset=split)
    if n_faces and not np.all(faces["count"] == 3):
        return None
    vertices = np.stack([records[axis].astype(np.float64) for axis in "xyz"], axis=1)
    return vertices, faces["corners"].astype(np.int64)


def _scene_geometry(scene, label: str):
    """Vertices and faces of every triangle mesh of a scene, each moved by its node's
    transform, in the order of the scene graph's nodes; and what was done, for the notes."""
    import trimesh

    parts, notes = [], []
    moved = 0
    for node in scene.graph.nodes_geometry:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry.get(geometry_name)
        if not isinstance(geometry, trimesh.Trimesh):
            continue
        vertices = np.asarray(geometry.vertices, np.float64)
        transform = np.asarray(transform, np.float64)
        if not np.array_equal(transform, np.eye(4)):
            vertices = vertices @ transform[:3, :3].T + transform[:3, 3]
            moved += 1
        parts.append((vertices, np.asarray(geometry.faces)))
    if not parts:
        kinds = sorted({type(g).__name__ for g in scene.geometry.values()})
        what = ", ".join(kinds) if kinds else "nothing"
        raise MeshError(f"{label}: the scene holds no triangle mesh (found {what})")
    if len(parts) > 1:
        notes.append(f"joined the scene's {len(parts)} meshes into one")
    if moved:
        notes.append(f"applied the scene's transforms to {moved} of its meshes")
    offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    vertices = np.concatenate([v for v, _ in parts])
    faces = np.concatenate([f + o for (_, f), o in zip(parts, offsets)])
    return vertices, faces, notes


def _load_with_trimesh(path: Path, label: str, name: str, suffix: str) -> Mesh:
    import trimesh

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(str(path), process=False)
    except MeshError:
        raise
    except Exception as exc:  # trimesh raises anything from IndexError to struct.error
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise MeshError(f"{label}: cannot be read as a mesh ({reason})") from None

    notes = []
    if isinstance(loaded, trimesh.Scene):
        vertices, faces, notes = _scene_geometry(loaded, label)
    elif isinstance(loaded, trimesh.Trimesh):
        vertices, faces = np.asarray(loaded.vertices), np.asarray(loaded.faces)
    elif isinstance(loaded, trimesh.PointCloud):
        raise MeshError(f"{label}: is a point cloud ({len(loaded.vertices)} points, no faces), "
                        "not a surface")
    else:
        raise MeshError(f"{label}: is a {type(loaded).__name__}, not a triangle mesh")

    if suffix in _SOUP_FORMATS and len(faces):
        merged = trimesh.Trimesh(vertices, faces, process=False)
        before = len(merged.vertices)
        merged.merge_vertices()
        vertices, faces = np.asarray(merged.vertices), np.asarray(merged.faces)
        if len(vertices) < before:
            notes.append(f"merged {before - len(vertices)} duplicate STL corners into shared vertices")
    return mesh_from_arrays(vertices, faces, name=name, source=label, notes=tuple(notes))


#: Formats :func:`write_mesh` writes, all re-read by :func:`load_mesh` to
#: the same float64 arrays in the same vertex order.
MESH_FORMATS = (".ply", ".obj", ".off")


def write_mesh(path, mesh: Mesh, *, float32: bool = False,
               comment: str = "written by wksviewer", vertex_colors=None,
               vertex_values: Optional[dict] = None) -> Path:
    """Write a mesh so that it re-loads to exactly the same arrays, in the same vertex order.

    PLY is binary little-endian with double coordinates (trimesh's exporter writes float32,
    which would move every vertex by up to 1e-7 relative); OBJ and OFF are text with 17
    significant digits. The file is written atomically (:func:`~wksviewer.core.files.atomic_write`).

    Parameters
    ----------
    float32 : bool
        PLY only: float coordinates, for vertices that are float32 values already (the demo).
    comment : str
        One line put in the file's header (PLY, OBJ).
    vertex_colors : (n, 3) uint8, optional
        PLY only: ``red green blue`` per vertex (what most viewers show).
    vertex_values : dict of name → (n,) float, optional
        PLY only: one more ``double`` property per vertex for each (e.g. ``distance``).

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        An extension other than those in :data:`MESH_FORMATS`.
    OSError
        The file cannot be written.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_FORMATS:
        raise ValueError(f"{path}: cannot write {suffix or 'files without an extension'}; "
                         f"use one of {', '.join(MESH_FORMATS)}")
    vertices, faces = mesh.vertices, mesh.faces
    values = dict(vertex_values or {})
    if suffix != ".ply" and (vertex_colors is not None or values):
        raise ValueError(f"{path}: vertex colors and values are written to PLY only")
    if suffix == ".ply":
        kind, dtype = ("float", "<f4") if float32 else ("double", "<f8")
        fields = [("xyz", dtype, (3,))]
        properties = f"property {kind} x\nproperty {kind} y\nproperty {kind} z\n"
        if vertex_colors is not None:
            fields.append(("rgb", "u1", (3,)))
            properties += "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        for name in values:
            if not name.isidentifier():
                raise ValueError(f"{path}: {name!r} is not a PLY property name")
            fields.append((name, "<f8"))
            properties += f"property double {name}\n"
        rows = np.empty(len(vertices), dtype=fields)
        rows["xyz"] = vertices
        if vertex_colors is not None:
            colors = np.asarray(vertex_colors)
            if colors.shape != (len(vertices), 3):
                raise ValueError(f"{path}: {colors.shape} colors for {len(vertices)} vertices")
            rows["rgb"] = colors
        for name, column in values.items():
            column = np.asarray(column, np.float64)
            if column.shape != (len(vertices),):
                raise ValueError(f"{path}: {name} has shape {column.shape} for "
                                 f"{len(vertices)} vertices")
            rows[name] = column
        header = (f"ply\nformat binary_little_endian 1.0\ncomment {comment}\n"
                  f"element vertex {len(vertices)}\n{properties}element face {len(faces)}\n"
                  "property list uchar int vertex_indices\nend_header\n")
        records = np.empty(len(faces), dtype=[("count", "u1"), ("corners", "<i4", (3,))])
        records["count"] = 3
        records["corners"] = faces
        with atomic_write(path, "wb") as out:
            out.write(header.encode("ascii"))
            out.write(rows.tobytes())
            out.write(records.tobytes())
        return path
    lines = []
    if suffix == ".off":
        lines.append(f"OFF\n{len(vertices)} {len(faces)} 0\n")
        lines.extend(f"{x!r} {y!r} {z!r}\n" for x, y, z in vertices.tolist())
        lines.extend(f"3 {a} {b} {c}\n" for a, b, c in faces.tolist())
    else:
        lines.append(f"# {comment}\n")
        lines.extend(f"v {x!r} {y!r} {z!r}\n" for x, y, z in vertices.tolist())
        lines.extend(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces.tolist())
    with atomic_write(path, "w", encoding="utf-8", newline="\n") as out:
        out.write("".join(lines))
    return path
