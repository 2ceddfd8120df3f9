"""Reading and writing triangle mesh files.

The one rule that matters here: vertex indices stay those of the file. Correspondences
between poses (vertex i of one file is vertex i of the other) depend on it, so nothing here
merges, drops or reorders vertices (STL, which has no shared vertices, is the exception).
:func:`write_mesh` writes files that :func:`load_mesh` reads back to the same arrays.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from .files import atomic_write
from .mesh import Mesh, MeshError, mesh_from_arrays

__all__ = ["load_mesh", "write_mesh", "MESH_FORMATS", "READ_FORMATS"]

#: The suffixes of the mesh files :func:`load_mesh` is meant for (what folders are searched for).
READ_FORMATS = (".obj", ".ply", ".off", ".stl", ".glb", ".gltf")

# Formats read by our own parser (keeps every vertex, in file order).
_OWN_PARSERS = {".obj"}
# Formats that store no shared vertices: vertex order is meaningless, identical ones are merged.
_SOUP_FORMATS = {".stl"}


def load_mesh(path, name: str | None = None) -> Mesh:
    """Read a triangle mesh from a file, keeping the file's vertex order.

    OBJ is read by our own parser (trimesh's reorders vertices that carry texture
    coordinates and drops unused ones); PLY, OFF, STL, GLB and the rest through trimesh with
    ``process=False``. STL stores each triangle with its own corners, so identical corners are
    merged there (the format has no vertex order to keep).

    Raises
    ------
    MeshError
        Missing, empty or unreadable file; not a surface; bad coordinates or indices.
    """
    path = Path(path)
    label = str(path)
    name = name or path.name
    if not path.exists():
        raise MeshError(f"{label}: no such file")
    if path.is_dir():
        raise MeshError(f"{label}: is a folder, not a mesh file")
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise MeshError(f"{label}: cannot be read ({exc.strerror})") from None
    if size == 0:
        raise MeshError(f"{label}: the file is empty")
    if not os.access(path, os.R_OK):
        raise MeshError(f"{label}: cannot be read (permission denied)")

    suffix = path.suffix.lower()
    if suffix in _OWN_PARSERS:
        vertices, faces = _read_obj(path, label)
        return mesh_from_arrays(vertices, faces, name=name, source=label)
    return _load_with_trimesh(path, label, name, suffix)


def _read_obj(path: Path, label: str):
    vertices = []
    polygons = []
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as handle:
            for number, line in enumerate(handle, 1):
                if line.startswith("v "):
                    parts = line.split()
                    if len(parts) < 4:
                        raise MeshError(f"{label}: line {number}: a vertex needs three coordinates")
                    vertices.append(parts[1:4])
                elif line.startswith("f "):
                    corners = []
                    for token in line.split()[1:]:
                        index = token.split("/", 1)[0]
                        try:
                            k = int(index)
                        except ValueError:
                            raise MeshError(f"{label}: line {number}: {token!r} is not a vertex "
                                            "index") from None
                        # OBJ counts from 1; negative indices count back from the latest vertex.
                        corners.append(k - 1 if k > 0 else len(vertices) + k)
                    polygons.append(corners)
    except OSError as exc:
        raise MeshError(f"{label}: cannot be read ({exc.strerror or exc})") from None
    if not vertices:
        raise MeshError(f"{label}: no vertices found (is this an OBJ file?)")
    try:
        vertices = np.array(vertices, dtype=np.float64)
    except ValueError:
        raise MeshError(f"{label}: some vertex coordinates are not numbers") from None
    if polygons and all(len(p) == 3 for p in polygons):
        faces = np.array(polygons, dtype=np.int64)
    else:
        faces = polygons
    return vertices, faces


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
        geometries = [g for g in loaded.geometry.values() if isinstance(g, trimesh.Trimesh)]
        if not geometries:
            kinds = sorted({type(g).__name__ for g in loaded.geometry.values()})
            what = ", ".join(kinds) if kinds else "nothing"
            raise MeshError(f"{label}: the scene holds no triangle mesh (found {what})")
        if len(geometries) > 1:
            notes.append(f"joined the scene's {len(geometries)} meshes into one")
        vertices = np.concatenate([g.vertices for g in geometries])
        offsets = np.cumsum([0] + [len(g.vertices) for g in geometries[:-1]])
        faces = np.concatenate([g.faces + o for g, o in zip(geometries, offsets)])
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
               comment: str = "written by wksviewer") -> Path:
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
    if suffix == ".ply":
        kind, dtype = ("float", "<f4") if float32 else ("double", "<f8")
        header = (f"ply\nformat binary_little_endian 1.0\ncomment {comment}\n"
                  f"element vertex {len(vertices)}\nproperty {kind} x\nproperty {kind} y\n"
                  f"property {kind} z\nelement face {len(faces)}\n"
                  "property list uchar int vertex_indices\nend_header\n")
        records = np.empty(len(faces), dtype=[("count", "u1"), ("corners", "<i4", (3,))])
        records["count"] = 3
        records["corners"] = faces
        with atomic_write(path, "wb") as out:
            out.write(header.encode("ascii"))
            out.write(np.ascontiguousarray(vertices, dtype=dtype).tobytes())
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
