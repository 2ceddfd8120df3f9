"""Loading, validating and cleaning triangle meshes.

The one rule that matters here: vertex indices stay those of the file. Correspondences
between poses (vertex i of one file is vertex i of the other) depend on it, so nothing here
merges, drops or reorders vertices. Faces are triangulated and degenerate faces removed;
vertices that no face uses are kept (with zero mass) and reported.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Mesh", "MeshError", "load_mesh", "mesh_from_arrays"]

# Formats read by our own parser (keeps every vertex, in file order).
_OWN_PARSERS = {".obj"}
# Formats that store no shared vertices: vertex order is meaningless, identical ones are merged.
_SOUP_FORMATS = {".stl"}


class MeshError(ValueError):
    """A file that cannot be used as a triangle mesh. The message names the file and the problem."""


@dataclass(frozen=True, eq=False)
class Mesh:
    """An immutable triangle mesh.

    Attributes
    ----------
    vertices : (n, 3) float64
        Vertex positions in the file's units and order.
    faces : (m, 3) int64
        Triangles indexing ``vertices``; degenerate triangles are already removed.
    name : str
        A short display name (the file name for loaded meshes).
    notes : tuple of str
        What loading did to the data (triangulation, removed faces, unused vertices).
    source : str or None
        The path the mesh was read from.
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = "mesh"
    notes: tuple[str, ...] = ()
    source: str | None = None
    _hash: str = field(default="", repr=False)

    def __post_init__(self):
        vertices = np.ascontiguousarray(self.vertices, dtype=np.float64)
        faces = np.ascontiguousarray(self.faces, dtype=np.int64)
        vertices.setflags(write=False)
        faces.setflags(write=False)
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)
        digest = hashlib.sha256()
        digest.update(np.asarray(vertices.shape, np.int64).tobytes())
        digest.update(vertices.tobytes())
        digest.update(np.asarray(faces.shape, np.int64).tobytes())
        digest.update(faces.tobytes())
        object.__setattr__(self, "_hash", digest.hexdigest())

    @property
    def hash(self) -> str:
        """Content hash (sha256 of vertices and faces): the key of the spectrum cache."""
        return self._hash

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def used_vertices(self) -> np.ndarray:
        """(n,) bool: True for vertices that belong to at least one face."""
        used = np.zeros(self.n_vertices, dtype=bool)
        used[self.faces.ravel()] = True
        return used

    def face_areas(self) -> np.ndarray:
        """(m,) float64 triangle areas."""
        return _face_areas(self.vertices, self.faces)

    def area(self) -> float:
        """Total surface area."""
        return float(self.face_areas().sum())

    def with_vertices(self, vertices: np.ndarray, name: str | None = None) -> "Mesh":
        """The same connectivity with new vertex positions."""
        return Mesh(vertices, self.faces, name or self.name, self.notes, self.source)

    def __repr__(self) -> str:
        return f"Mesh({self.name!r}, {self.n_vertices} vertices, {self.n_faces} faces)"


def _face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    v = vertices[faces]
    return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)


def mesh_from_arrays(vertices, faces, name: str = "mesh", source: str | None = None,
                     notes: tuple[str, ...] = ()) -> Mesh:
    """Validate and clean arrays into a :class:`Mesh`.

    Parameters
    ----------
    vertices : (n, 3) array_like of float
    faces : (m, 3) array_like of int, or a list of polygons (sequences of vertex indices)
        Polygons with more than three corners are fan-triangulated.
    name : str
        Used in messages and as the display name.

    Raises
    ------
    MeshError
        With a message that starts with ``name`` and says what is wrong.
    """
    label = source or name
    notes = list(notes)
    try:
        vertices = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MeshError(f"{label}: vertex coordinates are not numbers ({exc})") from None
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise MeshError(f"{label}: expected vertices of shape (n, 3), got {vertices.shape}")
    if vertices.shape[0] == 0:
        raise MeshError(f"{label}: the file has no vertices")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{label}: {int(bad.sum())} vertices have NaN or infinite coordinates "
                        f"(the first is vertex {first})")

    faces, n_polygons = _triangulate(faces, label)
    if n_polygons:
        notes.append(f"triangulated {n_polygons} polygons with more than three corners")
    if faces.shape[0] == 0:
        raise MeshError(f"{label}: the file has {vertices.shape[0]} vertices but no faces "
                        "(a point cloud or a line set is not a surface)")
    if faces.min() < 0 or faces.max() >= vertices.shape[0]:
        worst = int(faces.max()) if faces.max() >= vertices.shape[0] else int(faces.min())
        raise MeshError(f"{label}: a face uses vertex index {worst}, but the file has only "
                        f"{vertices.shape[0]} vertices (valid indices are 0..{vertices.shape[0] - 1})")

    areas = _face_areas(vertices, faces)
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    scale = float(np.median(areas[~repeated])) if (~repeated).any() else 0.0
    degenerate = repeated | (areas <= 1e-12 * scale)
    if degenerate.all():
        raise MeshError(f"{label}: all {faces.shape[0]} faces have zero area")
    if degenerate.any():
        notes.append(f"removed {int(degenerate.sum())} faces of zero area")
        faces = faces[~degenerate]

    used = np.zeros(vertices.shape[0], dtype=bool)
    used[faces.ravel()] = True
    if not used.all():
        notes.append(f"{int((~used).sum())} vertices belong to no face; they keep their index "
                     "but get no mass and no descriptor")
    return Mesh(vertices, faces, name=name, notes=tuple(notes), source=source)


def _triangulate(faces, label: str) -> tuple[np.ndarray, int]:
    """Faces as an (m, 3) int64 array; polygons fan-triangulated. Returns (faces, n_polygons)."""
    if isinstance(faces, np.ndarray) and faces.dtype != object:
        if faces.size == 0:
            return np.zeros((0, 3), np.int64), 0
        if faces.ndim != 2 or faces.shape[1] < 3:
            raise MeshError(f"{label}: expected faces of shape (m, 3), got {faces.shape}")
        if not np.issubdtype(faces.dtype, np.integer):
            if not np.isfinite(faces).all() or (faces != np.round(faces)).any():
                raise MeshError(f"{label}: face indices are not integers")
        faces = faces.astype(np.int64)
        if faces.shape[1] == 3:
            return faces, 0
        polygons = list(faces)
    else:
        polygons = list(faces)
    triangles = []
    n_polygons = 0
    for polygon in polygons:
        polygon = [int(i) for i in polygon]
        if len(polygon) < 3:
            continue
        if len(polygon) > 3:
            n_polygons += 1
        for j in range(1, len(polygon) - 1):
            triangles.append((polygon[0], polygon[j], polygon[j + 1]))
    return np.asarray(triangles, dtype=np.int64).reshape(-1, 3), n_polygons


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
