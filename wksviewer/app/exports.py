"""Exports of what the viewer shows: the session's arrays as CSV or NPZ, a mesh as a PLY colored
as on screen. No Qt here (File → Export is :mod:`.export_menu`).

What can be exported (:data:`EXPORTS`), each a :class:`Table` built from the session:

``distances``
    The current distance field: the feature distance from the pick to every vertex of A and B.
``descriptors``
    The descriptors of both meshes on their shared grid (the app's float32 values); the NPZ
    has the keys of ``wksviewer descriptors`` (``A``, ``B``, ``evals_A``, ``energies``, …).
``matches``
    The pick's best matches on the other mesh, best first (rank 1 = the best match).
``pairs``
    The Match dock's pairs: vertex of A, vertex of B, feature distance, disagreement and, with a
    ground truth, the geodesic error (NaN where it is not known).

A CSV has one header line of column names after ``#`` comment lines that say what it is
(the pick, the descriptor, the band); numbers are written with enough digits to read back the
same float32/float64 values. Every file is written through :func:`~wksviewer.core.files.atomic_write`
and is refused (:class:`~wksviewer.core.files.OutputError`) when it is one of the session's
inputs: a loaded mesh's file or the ground-truth file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..core.descriptors import descriptor_arrays
from ..core.files import OutputError, atomic_write, check_output
from ..core.meshio import write_mesh
from ..core.progress import CancelFn, ProgressFn, check_cancel
from .session import SLOT_NAMES

__all__ = ["EXPORTS", "EXPORT_FORMATS", "Table", "ExportUnavailable", "session_inputs",
           "check_export_path", "export_table", "write_table", "write_colored_ply",
           "unavailable_reason", "OutputError"]

#: What File → Export offers: key → menu text.
EXPORTS = {
    "distances": "Distance field",
    "descriptors": "Descriptors",
    "matches": "Best matches of the pick",
    "pairs": "Match pairs",
}
#: The table formats, by suffix.
EXPORT_FORMATS = (".csv", ".npz")
#: Values (rows × columns) written between two progress reports (and cancel checks).
_CHUNK = 200_000


class ExportUnavailable(ValueError):
    """The session holds nothing of that kind yet; the message says what is missing."""


@dataclass
class Table:
    """Columns of equal length (CSV rows; NPZ arrays) and notes about them.

    Attributes
    ----------
    name : str
        What it is, for messages (``"distance field"``).
    columns : dict of str → (n,) array
        In order; a (n, M) array is M columns named ``name[j]`` after ``column_names``.
    notes : dict of str → str
        The CSV's ``#`` lines (``key: value``) and the NPZ's scalar fields.
    arrays : dict of str → array, optional
        What the NPZ holds instead of ``columns`` (e.g. one array per mesh), when given.
    column_names : dict of str → list of str
        CSV names of a 2-D column's columns.
    """

    name: str
    columns: dict
    notes: dict = field(default_factory=dict)
    arrays: Optional[dict] = None
    column_names: dict = field(default_factory=dict)

    @property
    def n_rows(self) -> int:
        return int(next(iter(self.columns.values())).shape[0]) if self.columns else 0


def session_inputs(session) -> list[str]:
    """The files the session read: the slots' meshes and the ground truth (never overwritten)."""
    paths = [slot.path for slot in session.slots] + [session.correspondence_path]
    return [p for p in paths if p]


def check_export_path(path, session) -> Path:
    """``path`` as a Path if an export may be written there; else :class:`OutputError` (one
    of :func:`session_inputs`, a folder, in a folder that cannot be written, or a suffix other
    than :data:`EXPORT_FORMATS`)."""
    checked = check_output(path, session_inputs(session))  # (an input: that first)
    _check_format(checked)
    return checked


def _check_format(path: Path) -> None:
    suffix = path.suffix.lower()
    if suffix not in EXPORT_FORMATS:
        raise OutputError(f"{path}: cannot write {suffix or 'a file without an extension'}; "
                          f"use {' or '.join(EXPORT_FORMATS)}")


def unavailable_reason(session, what: str) -> Optional[str]:
    """Why ``what`` cannot be exported now (one line), or None when it can."""
    try:
        export_table(session, what)
    except ExportUnavailable as exc:
        return str(exc)
    return None


def _slot_label(session, slot: int) -> str:
    mesh = session.slots[slot].mesh
    where = session.slots[slot].path or (mesh.name if mesh is not None else "")
    return f"{SLOT_NAMES[slot]} = {where}" if where else SLOT_NAMES[slot]


def _common_notes(session) -> dict:
    p = session.parameters
    notes = {"descriptor": session.kind_name}
    for slot in (0, 1):
        if session.slots[slot].mesh is not None:
            notes[f"mesh_{SLOT_NAMES[slot]}"] = _slot_label(session, slot).split(" = ", 1)[-1]
    if session.descriptors is not None:
        notes["eigenpairs"] = str(p.n_eigenpairs)
        notes["energies" if p.kind == "wks" else "times"] = str(p.n_energies)
        if p.kind == "wks":
            notes["sigma"] = f"{session.descriptors.grid.sigma:.17g}"
        low, high = session.band_columns or (0, session.descriptors.axis.shape[0])
        axis = session.descriptors.axis
        notes["band"] = f"{axis[low]:.17g} {axis[high - 1]:.17g}"
    return notes


def _pick_notes(session) -> dict:
    pick = session.pick
    return {"pick": f"{SLOT_NAMES[pick.slot]} {pick.vertex}",
            "pick_slot": str(pick.slot), "pick_vertex": str(pick.vertex)}


def export_table(session, what: str) -> Table:
    """The :class:`Table` of ``what`` (a key of :data:`EXPORTS`) from the session as it is.

    Raises
    ------
    ExportUnavailable
        The session has none yet (no pick, no descriptors, no Match result).
    """
    if what not in EXPORTS:
        raise ValueError(f"unknown export {what!r}; choose from {tuple(EXPORTS)}")
    return {"distances": _distance_table, "descriptors": _descriptor_table,
            "matches": _match_table, "pairs": _pair_table}[what](session)


def _distance_table(session) -> Table:
    if session.pick is None or all(d is None for d in session.distances):
        raise ExportUnavailable("no distance field: pick a vertex first")
    slots, vertices, distances = [], [], []
    arrays = {}
    for slot, d in enumerate(session.distances):
        if d is None:
            continue
        slots.append(np.full(d.shape[0], slot, np.int64))
        vertices.append(np.arange(d.shape[0], dtype=np.int64))
        distances.append(np.asarray(d))
        arrays[f"distance_{SLOT_NAMES[slot]}"] = np.asarray(d)
    notes = {**_common_notes(session), **_pick_notes(session),
             "metric": "eq. (11)" if session.parameters.kind == "wks" else "L2",
             "mesh": "0 = A, 1 = B"}
    return Table("distance field", {"mesh": np.concatenate(slots),
                                    "vertex": np.concatenate(vertices),
                                    "distance": np.concatenate(distances)}, notes, arrays)


def _descriptor_table(session) -> Table:
    descriptors = session.descriptors
    ready = [slot for slot in (0, 1) if session.slots[slot].values32 is not None]
    if descriptors is None or not ready:
        raise ExportUnavailable(session.descriptors_problem
                                or "no descriptors yet: open a mesh and wait for its spectrum")
    arrays = descriptor_arrays(descriptors, [session.slots[s].spectrum for s in ready])
    if ready == [1]:  # the one mesh there is B: name its arrays so
        arrays["B"], arrays["evals_B"] = arrays.pop("A"), arrays.pop("evals_A")
    values = [session.slots[s].values32 for s in ready]
    label = "e" if descriptors.kind == "wks" else "log_t"
    names = [f"{label}={x:.6g}" for x in descriptors.axis]
    columns = {"mesh": np.concatenate([np.full(v.shape[0], s, np.int64)
                                       for s, v in zip(ready, values)]),
               "vertex": np.concatenate([np.arange(v.shape[0], dtype=np.int64) for v in values]),
               "value": np.concatenate(values)}
    notes = {**_common_notes(session), "mesh": "0 = A, 1 = B",
             "values": "float32, as the app computes them"}
    return Table("descriptors", columns, notes, arrays, {"value": names})


def _match_table(session) -> Table:
    matches = session.matches
    if session.pick is None or matches is None or not matches.indices.size:
        raise ExportUnavailable("no best matches: pick a vertex first (with both meshes ready)")
    target = session.slots[matches.target].mesh
    indices = np.asarray(matches.indices, np.int64)
    columns = {"rank": np.arange(1, indices.size + 1, dtype=np.int64), "vertex": indices,
               "distance": np.asarray(matches.distances, np.float64),
               "x": target.vertices[indices, 0], "y": target.vertices[indices, 1],
               "z": target.vertices[indices, 2]}
    notes = {**_common_notes(session), **_pick_notes(session),
             "matches_on": SLOT_NAMES[matches.target],
             "rank": "1 = the best match (the app's count; the core's rank is this minus 1)"}
    true = session.true_correspondent()
    if true is not None:
        notes["true_vertex"] = str(true)
        notes["true_rank"] = str(session.rank_of(true) + 1)
    return Table("best matches", columns, notes)


def _pair_table(session) -> Table:
    result = session.match
    if result is None:
        raise ExportUnavailable("no Match pairs: run Match in the Match dock first")
    matching = result.matching
    columns = {"vertex_A": np.asarray(matching.source, np.int64),
               "vertex_B": np.asarray(matching.target, np.int64),
               "feature_distance": np.asarray(matching.feature_distance, np.float64),
               "disagreement": np.asarray(matching.disagreement, np.float64)}
    notes = {**_common_notes(session), "descriptor": result.kind,
             "disagreement": "mean geodesic disagreement with the pairs before (÷ √area)"}
    if result.errors is not None:
        columns["geodesic_error"] = np.asarray(result.errors, np.float64)
        notes["geodesic_error"] = ("geodesic distance on B (÷ √area) to the true "
                                   "correspondent; nan: not known")
        notes["judged"] = f"{int(result.judged.sum())} of {len(matching)}"
    if result.hit_rate is not None:
        notes["hit_rate_1pc"] = f"{result.hit_rate:.6g} over {result.n_references} references"
    return Table("Match pairs", columns, notes)


# ---------------------------------------------------------------------- writing


def _format(array: np.ndarray) -> str:
    if np.issubdtype(array.dtype, np.integer):
        return "%d"
    # the shortest digits that read back the same value
    return "%.9g" if array.dtype == np.float32 else "%.17g"


def write_table(path, table: Table, inputs=(), progress: Optional[ProgressFn] = None,
                cancel: Optional[CancelFn] = None) -> Path:
    """Write ``table`` as CSV or NPZ (by the suffix of ``path``), atomically, never over one
    of ``inputs``.

    Raises
    ------
    OutputError
        A suffix other than :data:`EXPORT_FORMATS`, or a path :func:`check_output` refuses.
    """
    path = Path(path)
    _check_format(path)
    check_output(path, inputs)
    if path.suffix.lower() == ".npz":
        arrays = dict(table.arrays if table.arrays is not None else table.columns)
        for key, value in table.notes.items():
            arrays.setdefault(key, np.str_(value))
        with atomic_write(path, "wb", cancel) as out:
            np.savez(out, **arrays)
        if progress:
            progress(1.0, f"wrote {path.name}")
        return path
    names, formats, blocks = [], [], []
    for key, column in table.columns.items():
        column = np.asarray(column)
        if column.ndim == 2:
            names += table.column_names.get(key, [f"{key}[{j}]" for j in range(column.shape[1])])
            formats += [_format(column)] * column.shape[1]
        else:
            names.append(key)
            formats.append(_format(column))
            column = column[:, None]
        blocks.append(column)
    n = table.n_rows
    chunk = max(1, _CHUNK // max(len(names), 1))
    with atomic_write(path, "w", cancel, encoding="utf-8", newline="\n") as out:
        out.write(f"# {table.name}, written by wksviewer\n")
        for key, value in table.notes.items():
            out.write(f"# {key}: {value}\n")
        out.write(",".join(names) + "\n")
        for start in range(0, n, chunk):
            check_cancel(cancel)
            stop = min(start + chunk, n)
            rows = [b[start:stop] for b in blocks]
            _write_rows(out, rows, formats)
            if progress:
                progress(stop / max(n, 1), f"writing {path.name}")
    return path


def _write_rows(out, blocks: list, formats: list) -> None:
    """Rows of mixed integer and float columns, comma separated (np.savetxt takes one array)."""
    line = ",".join(formats) + "\n"
    columns = [c for block in blocks for c in block.T]
    out.write("".join(line % row for row in zip(*(c.tolist() for c in columns))))


def write_colored_ply(path, mesh, colors: np.ndarray, distances: Optional[np.ndarray] = None,
                      inputs=()) -> Path:
    """``mesh`` as a binary PLY with the (n, 3) uint8 ``colors`` per vertex (and the
    ``distance`` of each vertex as a property, when given), atomically, never over ``inputs``."""
    path = Path(path)
    if path.suffix.lower() != ".ply":
        raise OutputError(f"{path}: a colored mesh is written as .ply")
    check_output(path, inputs)
    values = {"distance": distances} if distances is not None else None
    return write_mesh(path, mesh, vertex_colors=colors, vertex_values=values,
                      comment="colored as on screen by wksviewer")
