"""``wksviewer batch``'s files and per-mesh jobs (run as Dask tasks; nothing here imports Dask).

A batch output folder holds, for every mesh ``REL`` (its path relative to the inputs' common
folder), ``REL.npz`` with the arrays ``wksviewer descriptors`` writes for one mesh
(``REL.KIND.npz`` when several kinds are asked for), ``manifest.csv`` (one row per mesh: what
succeeded and failed) and ``grid.npz`` (the set's energy and time grids and the settings).

The set's grid is the pair rule of :func:`~wksviewer.core.signatures.energy_grid` applied to
every spectrum of the set: log E_1 is the largest first eigenvalue, log E_N the smallest last
one, so any two meshes of the set are compared on one grid that lies inside both spectra.
"""

from __future__ import annotations

import csv
import io
import json
import time
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from .descriptors import DESCRIPTOR_KINDS, compute_descriptors, descriptor_arrays
from .files import write_atomic
from .meshio import load_mesh
from .signatures import MARGIN, SIGMA_STEPS, EnergyGrid, TimeGrid, energy_grid, time_grid
from .dataset import DatasetError, file_digest, one_line_error
from .spectrum import compute_spectrum

__all__ = ["ManifestRow", "MANIFEST_COLUMNS", "read_manifest", "write_manifest", "BatchSettings",
           "SetGrid", "set_grids", "read_grid", "write_grid", "output_paths", "outputs_valid",
           "spectrum_job", "descriptor_job", "check_kinds", "MANIFEST_NAME", "GRID_NAME"]

MANIFEST_NAME = "manifest.csv"
GRID_NAME = "grid.npz"


# --- settings, the set's grid, grid.npz ----------------------------------------------------

@dataclass(frozen=True)
class BatchSettings:
    """Everything a batch's outputs depend on besides the meshes."""

    k: int = 300
    kinds: tuple = ("wks",)
    n_energies: int = 100
    sigma_steps: float = SIGMA_STEPS
    margin: float = MARGIN
    laplacian: str = "auto"
    solver: str = "auto"

    def same_spectra(self, other: "BatchSettings") -> bool:
        """Whether spectra made with ``other`` are those these settings make."""
        return (self.k, self.laplacian, self.solver) == (other.k, other.laplacian, other.solver)

    def to_json(self) -> str:
        return json.dumps({**asdict(self), "kinds": list(self.kinds)}, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> "BatchSettings":
        data = json.loads(text)
        names = {f.name for f in fields(cls)}
        data = {k: v for k, v in data.items() if k in names}
        data["kinds"] = tuple(data.get("kinds", ("wks",)))
        return cls(**data)


@dataclass(frozen=True)
class SetGrid:
    """The grids of a whole set, and the settings they were made with.

    Attributes
    ----------
    energy : EnergyGrid
        The WKS grid (eq. 10) shared by every mesh of the set.
    time : TimeGrid
        The HKS times shared by every mesh of the set.
    settings : BatchSettings
    meshes : int
        How many spectra the grid was made from.
    root : str
        The folder the set's meshes are named from (their manifest names are relative to it).
    """

    energy: EnergyGrid
    time: TimeGrid
    settings: BatchSettings
    meshes: int
    root: str = ""

    def for_kind(self, kind: str) -> EnergyGrid | TimeGrid:
        return self.energy if kind == "wks" else self.time

    def same_as(self, other: Optional["SetGrid"]) -> bool:
        """The same settings and exactly the same grid arrays."""
        return (other is not None and self.settings == other.settings
                and np.array_equal(self.energy.energies, other.energy.energies)
                and self.energy.sigma == other.energy.sigma
                and np.array_equal(self.time.times, other.time.times))


@dataclass(frozen=True)
class _Bounds:
    """The first and last non-zero eigenvalue of a spectrum: all that a shared grid needs of
    it (duck-types :class:`~wksviewer.core.spectrum.Spectrum` for the grid functions)."""

    first: float
    last: float

    @property
    def evals(self) -> np.ndarray:
        return np.array([self.first, self.last])


def set_grids(bounds: Sequence[tuple[float, float]], settings: BatchSettings,
              root: str = "") -> SetGrid:
    """The energy and time grids shared by every spectrum of a set.

    Parameters
    ----------
    bounds : sequence of (λ_1, λ_N)
        Each spectrum's first and last non-zero eigenvalue (unit-area scale), as in the
        manifest; the grids equal those :func:`~wksviewer.core.signatures.energy_grid` and
        :func:`~wksviewer.core.signatures.time_grid` make from the whole spectra.
    settings : BatchSettings
        ``n_energies``, ``sigma_steps`` and ``margin`` shape the grids.
    root : str
        The set's folder (recorded, so that a batch output can be opened as a data set).
    """
    spectra = [_Bounds(float(a), float(b)) for a, b in bounds]
    energy = energy_grid(*spectra, n_energies=settings.n_energies,
                         sigma_steps=settings.sigma_steps, margin=settings.margin)
    times = time_grid(*spectra, n_times=settings.n_energies)
    return SetGrid(energy, times, settings, len(spectra), str(root))


def write_grid(path: Path, grid: SetGrid) -> None:
    """Write ``grid.npz``: the energy grid's fields, the times, the settings (JSON)."""
    e = grid.energy
    arrays = dict(energies=e.energies, sigma=np.float64(e.sigma), delta=np.float64(e.delta),
                  log_e1=np.float64(e.log_e1), log_en=np.float64(e.log_en),
                  sigma_steps=np.float64(e.sigma_steps), margin=np.float64(e.margin),
                  times=grid.time.times, meshes=np.int64(grid.meshes),
                  settings=np.str_(grid.settings.to_json()), root=np.str_(grid.root))
    _write_atomically(Path(path), lambda out: np.savez(out, **arrays))


def read_grid(path) -> SetGrid:
    """Read a ``grid.npz`` written by :func:`write_grid`.

    Raises
    ------
    DatasetError
        Missing, unreadable or not a batch grid (the message names the file).
    """
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: no such file")
    try:
        with np.load(path, allow_pickle=False) as data:
            energies = np.array(data["energies"], np.float64)
            energy = EnergyGrid(energies, float(data["sigma"]), float(data["delta"]),
                                float(data["log_e1"]), float(data["log_en"]),
                                float(data["sigma_steps"]), float(data["margin"]))
            times = TimeGrid(np.array(data["times"], np.float64))
            settings = BatchSettings.from_json(str(data["settings"]))
            meshes = int(data["meshes"])
            root = str(data["root"]) if "root" in data.files else ""
    except Exception as exc:  # noqa: BLE001 - any unreadable file is one message
        raise DatasetError(f"{path}: not a batch grid file ({exc})") from None
    if not (energies.ndim == 1 and energies.size and np.isfinite(energies).all()
            and times.times.ndim == 1 and times.times.size and (times.times > 0).all()
            and energy.sigma > 0):
        raise DatasetError(f"{path}: not a batch grid file (bad energies or times)")
    return SetGrid(energy, times, settings, meshes, root)


# --- the manifest ---------------------------------------------------------------------------

#: Column names of ``manifest.csv``, in order.
MANIFEST_COLUMNS = ("file", "hash", "vertices", "components", "lambda_1", "lambda_N", "solver",
                    "seconds", "status", "error", "file_sha256")


@dataclass(frozen=True)
class ManifestRow:
    """One mesh of a batch.

    ``status`` is ``ok`` (its outputs are written), ``failed`` (``error`` says why, in one
    line) or ``pending`` (its spectrum is done, its descriptors are not). ``hash`` is the
    mesh's content hash (the spectrum cache's key), ``file_sha256`` the file's bytes' (how a
    rerun knows the file is unchanged); ``seconds`` is the spectrum job's time.
    """

    file: str
    hash: str = ""
    vertices: int = 0
    components: int = 0
    lambda_1: float = float("nan")
    lambda_N: float = float("nan")
    solver: str = ""
    seconds: float = float("nan")
    status: str = "pending"
    error: str = ""
    file_sha256: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def bounds(self) -> tuple[float, float]:
        return self.lambda_1, self.lambda_N


def write_manifest(path: Path, rows: Sequence[ManifestRow]) -> None:
    """Write ``manifest.csv`` (floats exactly, as Python reprs)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(MANIFEST_COLUMNS)
    for row in rows:
        writer.writerow([repr(v) if isinstance(v, float) else v
                         for v in (getattr(row, c) for c in MANIFEST_COLUMNS)])
    text = buffer.getvalue().encode()
    _write_atomically(Path(path), lambda out: out.write(text))


def read_manifest(path: Path) -> dict[str, ManifestRow]:
    """The rows of a ``manifest.csv`` by file; ``{}`` when it is absent.

    Raises
    ------
    DatasetError
        A file that is not a manifest (wrong columns, bad numbers).
    """
    path = Path(path)
    if not path.is_file():
        return {}
    types = {f.name: f.type for f in fields(ManifestRow)}
    rows = {}
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            if tuple(reader.fieldnames or ()) != MANIFEST_COLUMNS:
                raise ValueError(f"columns {reader.fieldnames}, expected {list(MANIFEST_COLUMNS)}")
            for record in reader:
                values = {}
                for name, text in record.items():
                    kind = types[name]
                    values[name] = int(text) if kind == "int" else \
                        float(text) if kind == "float" else text
                rows[values["file"]] = ManifestRow(**values)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DatasetError(f"{path}: not a batch manifest ({exc})") from None
    return rows


# --- outputs --------------------------------------------------------------------------------

def output_paths(folder: Path, relative: str, kinds: Sequence[str]) -> dict[str, Path]:
    """Where a mesh's descriptors go, per kind: ``REL.npz`` for one kind, ``REL.KIND.npz``
    for several."""
    folder = Path(folder)
    if len(kinds) == 1:
        return {kinds[0]: folder / f"{relative}.npz"}
    return {kind: folder / f"{relative}.{kind}.npz" for kind in kinds}


def outputs_valid(paths: dict[str, Path], grid: SetGrid, vertices: int) -> bool:
    """Whether every descriptors file exists, reads, and holds a vertices × M matrix on
    ``grid``."""
    for kind, path in paths.items():
        try:
            with np.load(path, allow_pickle=False) as data:
                axis = data["energies"] if kind == "wks" else data["times"]
                expected = grid.energy.energies if kind == "wks" else grid.time.times
                if (str(data["kind"]) != kind or data["A"].shape != (vertices, axis.shape[0])
                        or not np.array_equal(axis, expected)):
                    return False
        except Exception:  # noqa: BLE001 - absent, truncated or foreign: not valid
            return False
    return True


def _write_atomically(path: Path, write) -> None:
    """:func:`~wksviewer.core.files.write_atomic`, creating the folder (a mesh in a sub-folder
    of the set has its outputs in the same sub-folder of the output)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, write)


# --- the jobs (run on workers) -------------------------------------------------------------

def spectrum_job(path: str, relative: str, settings: BatchSettings, cache) -> ManifestRow:
    """Phase 1 for one mesh: load it, compute (or read) its spectrum into ``cache``.

    Never raises for a bad mesh: the row says ``failed`` and why, in one line.
    """
    start = time.perf_counter()
    try:
        mesh = load_mesh(path)
        digest = file_digest(Path(path))
        spectrum = compute_spectrum(mesh, settings.k, laplacian=settings.laplacian,
                                    solver=settings.solver, cache=cache)
        # a spectrum with no range of eigenvalues gets no grid, alone or in the set: its row
        # fails here rather than the set's grid later
        energy_grid(spectrum, n_energies=settings.n_energies,
                    sigma_steps=settings.sigma_steps, margin=settings.margin)
    except Exception as exc:  # noqa: BLE001 - a failed mesh is a row, never a crash
        return ManifestRow(relative, seconds=time.perf_counter() - start, status="failed",
                           error=one_line_error(exc, path))
    return ManifestRow(relative, mesh.hash, mesh.n_vertices, spectrum.n_components,
                       float(spectrum.evals[0]), float(spectrum.evals[-1]), spectrum.solver,
                       time.perf_counter() - start, "pending", "", digest)


def descriptor_job(path: str, row: ManifestRow, grid: SetGrid, outputs: dict[str, Path],
                   cache) -> ManifestRow:
    """Phase 3 for one mesh: its descriptors on the set's grid, one file per kind.

    The spectrum comes from ``cache`` (phase 1 put it there). Returns the row, ``ok`` or
    ``failed``.
    """
    settings = grid.settings
    try:
        mesh = load_mesh(path)
        if mesh.hash != row.hash:
            raise DatasetError(f"{row.file}: changed since its spectrum was computed")
        spectrum = compute_spectrum(mesh, settings.k, laplacian=settings.laplacian,
                                    solver=settings.solver, cache=cache)
        for kind, output in outputs.items():
            descriptors = compute_descriptors([spectrum], kind, grid=grid.for_kind(kind))
            arrays = descriptor_arrays(descriptors, [spectrum])
            _write_atomically(Path(output), lambda out: np.savez(out, **arrays))
    except Exception as exc:  # noqa: BLE001 - a failed mesh is a row, never a crash
        return replace(row, status="failed", error=one_line_error(exc, path))
    return replace(row, status="ok", error="")


def check_kinds(text: str) -> tuple[str, ...]:
    """``"wks,hks"`` → ``("wks", "hks")``; a ValueError naming an unknown kind."""
    kinds = tuple(dict.fromkeys(k.strip().lower() for k in text.split(",") if k.strip()))
    bad = [k for k in kinds if k not in DESCRIPTOR_KINDS]
    if bad or not kinds:
        raise ValueError(f"unknown kind {', '.join(bad) or '(none)'}; choose from "
                         f"{', '.join(DESCRIPTOR_KINDS)}")
    return kinds
