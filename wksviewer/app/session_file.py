"""A session saved as a small JSON file (File → Save session…, File → Open session…,
``wksviewer session.json``): where the two meshes came from, the parameters, the pick, the
ground-truth file and the cameras. No Qt here; the window turns a :class:`SavedSession` back
into loads, parameters and a pick.

The file (``"wksviewer_session": 1``)::

    {"wksviewer_session": 1,
     "meshes": [MESH or null, MESH or null],          # A, B
     "correspondence": "gt.txt" or null,              # a ground-truth file opened for B → A
     "correspondence_of": "B",                        # whose vertices its lines are (A after a swap)
     "parameters": {"kind": "wks", "band": [3.1, 6.0] or null, "variance": 7.0, ...},
     "pick": {"mesh": "A", "vertex": 100} or null,
     "cameras": [CAMERA, CAMERA], "linked": true}

    MESH   = {"file": "pose-a.ply", "vertices": 8346, "hash": "…"}
           | {"perturbation": {"of": "A", "kind": "holes", "strength": 3, "seed": 0}, ...}
           | {"file": "copy.ply", "ground_truth": "copy.gt.txt", "of": "A", ...}
    CAMERA = {"position": [x, y, z], "focal_point": [x, y, z], "view_up": [x, y, z],
              "view_angle": 30.0}

File paths are written relative to the session file's folder when they lie below it (so a
folder with its session moves as one) and absolute otherwise; relative paths are read relative
to the session file. A mesh made in code (an example shape) has no file: it is written beside
the session as ``NAME.A.ply`` (or ``.B.ply``) and named by that file. ``vertices`` and ``hash``
say which mesh the pick belongs to: a file that changed since is reported, and a pick that no
longer fits is dropped.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Optional

from ..core.files import check_output, write_atomic
from ..core.perturb import PERTURBATIONS
from .session import SLOT_NAMES, Parameters, Session
from .sources import FROM_FILE, FileSource, PerturbationSource, ShapeSource

__all__ = ["SESSION_VERSION", "SESSION_SUFFIX", "SessionFileError", "SavedMesh", "Camera",
           "SavedSession", "saved_session", "write_session", "read_session", "is_session_file",
           "sources_of", "meshes_to_write"]

SESSION_VERSION = 1
SESSION_SUFFIX = ".json"
_KEY = "wksviewer_session"


class SessionFileError(ValueError):
    """A session file that cannot be read or written; the message names the file."""


@dataclass(frozen=True)
class SavedMesh:
    """Where one slot's mesh comes from.

    Attributes
    ----------
    file : str or None
        The mesh file (absolute once read).
    perturbation : (kind, strength, seed) or None
        A copy of the other slot's mesh made by ``perturb`` (no file).
    ground_truth : str or None
        With ``file``: the copy's ground-truth file (a ``wksviewer perturb`` output).
    n_vertices, hash : int, str or None
        The mesh as it was saved.
    """

    file: Optional[str] = None
    perturbation: Optional[tuple[str, int, int]] = None
    ground_truth: Optional[str] = None
    n_vertices: Optional[int] = None
    hash: Optional[str] = None

    @property
    def of_other(self) -> bool:
        """Made from (or judged against) the other slot's mesh."""
        return self.perturbation is not None or self.ground_truth is not None


@dataclass(frozen=True)
class Camera:
    position: tuple[float, float, float]
    focal_point: tuple[float, float, float]
    view_up: tuple[float, float, float]
    view_angle: float = 30.0


@dataclass(frozen=True)
class SavedSession:
    """What a session file holds (see the module's docstring)."""

    meshes: tuple[Optional[SavedMesh], Optional[SavedMesh]]
    parameters: Parameters
    pick: Optional[tuple[int, int]] = None
    correspondence: Optional[str] = None
    cameras: tuple[Camera, ...] = ()
    linked: bool = True
    #: The slot whose vertices the correspondence file's lines are: B (1), or A (0) after the
    #: meshes were swapped (the file still maps the same mesh to the same mesh).
    correspondence_of: int = 1


# ---------------------------------------------------------------------- from the session


def saved_session(session: Session, cameras=(), linked: bool = True,
                  written: Optional[dict] = None) -> SavedSession:
    """The :class:`SavedSession` of ``session`` as it is now, with the window's ``cameras``.

    ``written`` maps a slot whose mesh has no file (made in code) to the file it is to be
    written to (see :func:`write_session`).

    Raises
    ------
    SessionFileError
        A mesh that cannot be named (made in code, and no file for it in ``written``).
    """
    written = written or {}
    meshes = []
    for slot, current in enumerate(session.slots):
        mesh, source = current.mesh, current.source
        if mesh is None:
            meshes.append(None)
            continue
        known = {"n_vertices": mesh.n_vertices, "hash": mesh.hash}
        if isinstance(source, FileSource):
            meshes.append(SavedMesh(file=str(source.path), **known))
        elif isinstance(source, PerturbationSource) and source.path is not None:
            meshes.append(SavedMesh(file=str(source.path), ground_truth=source.truth_path
                                    or _default_truth(source.path), **known))
        elif isinstance(source, PerturbationSource) and source.kind != FROM_FILE:
            meshes.append(SavedMesh(perturbation=(source.kind, int(source.strength),
                                                  int(source.seed)), **known))
        elif slot in written:
            meshes.append(SavedMesh(file=str(written[slot]), **known))
        else:
            raise SessionFileError(f"{SLOT_NAMES[slot]} ({mesh.name}) has no file to name in "
                                   "a session")
    pick = None if session.pick is None else (session.pick.slot, session.pick.vertex)
    correspondence = session.correspondence_path if session.correspondence is not None \
        else None
    return SavedSession(tuple(meshes), session.parameters, pick, correspondence,
                        tuple(cameras), bool(linked), session.correspondence_slot)


def _default_truth(path: str) -> str:
    from ..core.correspondence import ground_truth_path

    return str(ground_truth_path(path))


def meshes_to_write(session: Session, path) -> dict:
    """Slot → the file beside the session file ``path`` that its mesh (made in code, so with
    no file of its own) is written to."""
    path = Path(path)
    out = {}
    for slot, current in enumerate(session.slots):
        if current.mesh is not None and isinstance(current.source, ShapeSource):
            out[slot] = path.with_name(f"{path.stem}.{SLOT_NAMES[slot]}.ply")
    return out


def write_session(path, session: Session, cameras=(), linked: bool = True) -> list[Path]:
    """Write ``session`` to the JSON file ``path`` (atomically), and each mesh made in code
    beside it as a PLY file. Returns the files written.

    Raises
    ------
    SessionFileError
        The file (or a mesh file beside it) cannot or must not be written (it would replace a
        mesh or ground-truth file the session uses, say).
    """
    from ..core.files import OutputError
    from ..core.meshio import write_mesh

    path = Path(path)
    inputs = [s.path for s in session.slots if s.path is not None]
    inputs += [session.correspondence_path] if session.correspondence_path else []
    extra = meshes_to_write(session, path)
    try:
        for target in [path, *extra.values()]:
            check_output(target, inputs)
    except OutputError as exc:
        raise SessionFileError(str(exc)) from None
    saved = saved_session(session, cameras, linked, extra)
    text = _compact_lists(json.dumps(_to_json(saved, path.parent), indent=1)) + "\n"
    try:
        for slot, target in extra.items():
            write_mesh(target, session.slots[slot].mesh)
        write_atomic(path, lambda out: out.write(text), mode="w", encoding="utf-8")
    except OSError as exc:
        raise SessionFileError(f"{path}: cannot write the session ({exc.strerror or exc})") \
            from None
    return [*extra.values(), path]


def _compact_lists(text: str) -> str:
    """Lists of numbers on one line (a camera is three short lines, not twelve)."""
    return re.sub(r"\[\s+([-0-9.eE+,\s]*?)\s+\]",
                  lambda m: "[" + re.sub(r",\s+", ", ", m.group(1)) + "]", text)


def _relative(path: str, folder: Path) -> str:
    """``path`` relative to ``folder`` when below it, else absolute."""
    absolute = Path(path).absolute()
    try:
        return absolute.relative_to(folder.absolute()).as_posix()
    except ValueError:
        return str(absolute)


def _to_json(saved: SavedSession, folder: Path) -> dict:
    meshes = []
    for slot, mesh in enumerate(saved.meshes):
        if mesh is None:
            meshes.append(None)
            continue
        entry: dict = {}
        if mesh.file is not None:
            entry["file"] = _relative(mesh.file, folder)
        if mesh.ground_truth is not None:
            entry["ground_truth"] = _relative(mesh.ground_truth, folder)
        if mesh.perturbation is not None:
            kind, strength, seed = mesh.perturbation
            entry["perturbation"] = {"kind": kind, "strength": strength, "seed": seed}
        if mesh.of_other:
            entry["of"] = SLOT_NAMES[1 - slot]
        entry["vertices"], entry["hash"] = mesh.n_vertices, mesh.hash
        meshes.append(entry)
    parameters = {f.name: getattr(saved.parameters, f.name) for f in fields(Parameters)}
    if parameters["band"] is not None:
        parameters["band"] = [float(x) for x in parameters["band"]]
    pick = None
    if saved.pick is not None:
        pick = {"mesh": SLOT_NAMES[saved.pick[0]], "vertex": int(saved.pick[1])}
    return {_KEY: SESSION_VERSION, "meshes": meshes,
            "correspondence": None if saved.correspondence is None
            else _relative(saved.correspondence, folder),
            **({} if saved.correspondence is None or saved.correspondence_of == 1
               else {"correspondence_of": SLOT_NAMES[saved.correspondence_of]}),
            "parameters": parameters, "pick": pick,
            "cameras": [{"position": list(c.position), "focal_point": list(c.focal_point),
                         "view_up": list(c.view_up), "view_angle": c.view_angle}
                        for c in saved.cameras],
            "linked": saved.linked}


# ---------------------------------------------------------------------- from the file


def is_session_file(path) -> bool:
    """Whether ``path`` names a session file by its suffix (what ``wksviewer FILE`` checks)."""
    return Path(path).suffix.lower() == SESSION_SUFFIX


def read_session(path) -> SavedSession:
    """Read a session file.

    Raises
    ------
    SessionFileError
        One line naming the file and what is wrong with it (not JSON, not a session, a field
        of the wrong type, a mesh file that does not exist, ...).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SessionFileError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SessionFileError(f"{path}: cannot read it ({exc})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        # (json's own words may end in "at", as "Unterminated string starting at")
        raise SessionFileError(f"{path}: not a session file (not JSON, line {exc.lineno}, "
                               f"column {exc.colno}: {exc.msg})") from None
    if not isinstance(data, dict) or _KEY not in data:
        raise SessionFileError(f"{path}: not a wksviewer session file (no {_KEY!r} key)")
    if data[_KEY] != SESSION_VERSION:
        raise SessionFileError(f"{path}: session format {data[_KEY]!r}; this wksviewer reads "
                               f"format {SESSION_VERSION}")
    try:
        return _from_json(data, path.parent)
    except (KeyError, TypeError, ValueError) as exc:
        raise SessionFileError(f"{path}: {_reason(exc)}") from None


def _reason(exc: Exception) -> str:
    if isinstance(exc, KeyError):
        return f"missing field {exc.args[0]!r}"
    return str(exc)


def _file(value, folder: Path, what: str) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{what}: a file name is expected, got {value!r}")
    found = Path(value) if Path(value).is_absolute() else folder / value
    if not found.is_file():
        raise ValueError(f"{what}: {found}: no such file")
    return str(found)


def _int(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{what}: an integer is expected, got {value!r}")
    return value


def _vector(value, what: str) -> tuple[float, float, float]:
    if (not isinstance(value, list) or len(value) != 3
            or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in value)):
        raise ValueError(f"{what}: three numbers are expected, got {value!r}")
    return tuple(float(x) for x in value)


def _from_json(data: dict, folder: Path) -> SavedSession:
    entries = data["meshes"]
    if not isinstance(entries, list) or len(entries) != 2:
        raise ValueError("'meshes' must list two entries (A and B; null for none)")
    meshes = []
    for slot, entry in enumerate(entries):
        name = f"mesh {SLOT_NAMES[slot]}"
        if entry is None:
            meshes.append(None)
            continue
        if not isinstance(entry, dict):
            raise ValueError(f"{name}: an object is expected, got {entry!r}")
        perturbation = None
        if "perturbation" in entry:
            made = entry["perturbation"]
            if not isinstance(made, dict) or made.get("kind") not in PERTURBATIONS:
                raise ValueError(f"{name}: a perturbation needs a kind of "
                                 f"{tuple(PERTURBATIONS)}, got {made!r}")
            perturbation = (made["kind"], _int(made.get("strength"), f"{name} strength"),
                            _int(made.get("seed", 0), f"{name} seed"))
        file = _file(entry["file"], folder, name) if "file" in entry else None
        truth = (_file(entry["ground_truth"], folder, f"{name}'s ground truth")
                 if "ground_truth" in entry else None)
        if (file is None) == (perturbation is None):
            raise ValueError(f"{name}: give either a 'file' or a 'perturbation'")
        if (perturbation is not None or truth is not None) and entries[1 - slot] is None:
            raise ValueError(f"{name} is made from {SLOT_NAMES[1 - slot]}, which is empty")
        vertices = entry.get("vertices")
        meshes.append(SavedMesh(file, perturbation, truth,
                                None if vertices is None else _int(vertices, f"{name} vertices"),
                                entry.get("hash") if isinstance(entry.get("hash"), str)
                                else None))
    if all(m is not None and m.of_other for m in meshes):
        raise ValueError("A and B cannot both be made from each other")
    raw = data.get("parameters") or {}
    if not isinstance(raw, dict):
        raise ValueError(f"'parameters' must be an object, got {raw!r}")
    known = {f.name for f in fields(Parameters)}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ValueError(f"unknown parameter {unknown[0]!r}; known: {', '.join(sorted(known))}")
    values = dict(raw)
    if values.get("band") is not None:
        band = values["band"]
        if not isinstance(band, list) or len(band) != 2:
            raise ValueError(f"band: two numbers or null are expected, got {band!r}")
        values["band"] = (float(band[0]), float(band[1]))
    defaults = Parameters()
    for name, value in values.items():
        default = getattr(defaults, name)
        if name == "band" or value is None and default is None:
            continue
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ValueError(f"{name}: true or false is expected, got {value!r}")
        elif isinstance(default, int):
            values[name] = _int(value, name)
        elif isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name}: a number is expected, got {value!r}")
            values[name] = float(value)
        elif not isinstance(value, str):
            raise ValueError(f"{name}: a name is expected, got {value!r}")
    parameters = Parameters(**values).validated()
    pick = None
    if data.get("pick") is not None:
        raw_pick = data["pick"]
        if not isinstance(raw_pick, dict) or raw_pick.get("mesh") not in SLOT_NAMES:
            raise ValueError(f"pick: {{'mesh': 'A' or 'B', 'vertex': N}} is expected, got "
                             f"{raw_pick!r}")
        slot = SLOT_NAMES.index(raw_pick["mesh"])
        vertex = _int(raw_pick.get("vertex"), "pick vertex")
        if meshes[slot] is None or vertex < 0:
            raise ValueError(f"pick: {raw_pick['mesh']} vertex {vertex} cannot be picked")
        pick = (slot, vertex)
    correspondence, correspondence_of = None, 1
    if data.get("correspondence") is not None:
        correspondence = _file(data["correspondence"], folder, "correspondence")
        of = data.get("correspondence_of", "B")
        if of not in SLOT_NAMES:
            raise ValueError(f"correspondence_of: 'A' or 'B' is expected, got {of!r}")
        correspondence_of = SLOT_NAMES.index(of)
    cameras = []
    for i, raw_camera in enumerate(data.get("cameras") or []):
        what = f"camera {i + 1}"
        if not isinstance(raw_camera, dict):
            raise ValueError(f"{what}: an object is expected")
        angle = raw_camera.get("view_angle", 30.0)
        if isinstance(angle, bool) or not isinstance(angle, (int, float)) or not 0 < angle < 180:
            raise ValueError(f"{what}: view_angle must be between 0 and 180 degrees")
        cameras.append(Camera(_vector(raw_camera.get("position"), f"{what} position"),
                              _vector(raw_camera.get("focal_point"), f"{what} focal_point"),
                              _vector(raw_camera.get("view_up"), f"{what} view_up"),
                              float(angle)))
    if len(cameras) > 2:
        raise ValueError("at most two cameras (A and B)")
    linked = data.get("linked", True)
    if not isinstance(linked, bool):
        raise ValueError(f"linked: true or false is expected, got {linked!r}")
    return SavedSession(tuple(meshes), parameters, pick, correspondence, tuple(cameras), linked,
                        correspondence_of)


def sources_of(saved: SavedSession, meshes_read) -> list:
    """The :data:`~.sources.MeshSource` of each slot (None for an empty one), given the mesh
    already read for each slot that is not made from the other (``meshes_read[slot]``)."""
    sources = []
    for slot, mesh in enumerate(saved.meshes):
        if mesh is None:
            sources.append(None)
        elif mesh.perturbation is not None:
            kind, strength, seed = mesh.perturbation
            sources.append(PerturbationSource(meshes_read[1 - slot], kind, strength, seed))
        elif mesh.ground_truth is not None:
            sources.append(PerturbationSource(meshes_read[1 - slot], path=mesh.file,
                                              truth_path=mesh.ground_truth))
        else:
            sources.append(FileSource(mesh.file))
    return sources
