"""A folder of meshes or a batch output opened as a list: what the viewer's Data set dock shows."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Optional, Sequence

from .batch import GRID_NAME, MANIFEST_NAME, SetGrid, read_grid, read_manifest
from .dataset import DatasetError, find_meshes, one_line_error
from .meshio import load_mesh
from .spectrum import spectrum_cache_path

__all__ = ["DatasetItem", "Dataset", "open_dataset", "read_items"]


@dataclass(frozen=True)
class DatasetItem:
    """One mesh of an opened data set.

    Attributes
    ----------
    relative : str
        Its name in the set (path below the set's folder).
    path : Path
    vertices : int or None
        None until the file has been read (a plain folder is listed first, read after).
    hash : str
        The mesh's content hash ("" until read).
    status : str
        ``ok``, ``failed`` (``error`` says why) or ``""`` (a plain folder's, not yet read).
    error : str
    """

    relative: str
    path: Path
    vertices: Optional[int] = None
    hash: str = ""
    status: str = ""
    error: str = ""

    def cached(self, k: int, laplacian: str = "auto", solver: str = "auto",
               cache=True) -> bool:
        """Whether the spectrum cache holds this mesh's spectrum with these settings."""
        return bool(self.hash) and spectrum_cache_path(self.hash, k, laplacian, solver,
                                                       cache).exists()


@dataclass(frozen=True)
class Dataset:
    """A folder of meshes, or a batch output (then with its grid)."""

    folder: Path
    items: tuple
    grid: Optional[SetGrid] = None

    @property
    def is_batch(self) -> bool:
        return self.grid is not None

    def members(self) -> frozenset:
        """The content hashes of the meshes the batch's grid was made from."""
        return frozenset(i.hash for i in self.items if i.status == "ok" and i.hash)


def open_dataset(folder) -> Dataset:
    """A batch output (``manifest.csv`` and ``grid.npz``: the meshes named by the manifest,
    found in the folder the grid records) or a plain folder of meshes (listed, not yet read).

    Raises
    ------
    DatasetError
        Not a folder, no meshes, or a batch output whose files cannot be read.
    """
    folder = Path(folder).absolute()
    if not folder.is_dir():
        raise DatasetError(f"{folder}: is not a folder")
    manifest, grid_path = folder / MANIFEST_NAME, folder / GRID_NAME
    if manifest.is_file() and grid_path.is_file():
        grid = read_grid(grid_path)
        root = Path(grid.root) if grid.root else folder
        items = []
        for row in read_manifest(manifest).values():
            path = root / row.file
            if row.status == "failed":
                items.append(DatasetItem(row.file, path, None, "", "failed", row.error))
            elif not path.is_file():
                items.append(DatasetItem(row.file, path, row.vertices, row.hash, "failed",
                                         f"{path}: no such file (moved since the batch?)"))
            else:
                items.append(DatasetItem(row.file, path, row.vertices, row.hash, "ok"))
        return Dataset(folder, tuple(items), grid)
    if manifest.is_file():
        # a batch's manifest is written from the first phase on, its grid only once every
        # spectrum is there: the run stopped before (Ctrl-C), and the grid is what records
        # where the meshes are
        raise DatasetError(f"{folder}: a batch output without its {GRID_NAME} (the batch "
                           f"stopped before it made the set's grid); run the same "
                           f"'wksviewer batch ... -o {folder}' again to finish it (it resumes)")
    return Dataset(folder, tuple(DatasetItem(e.relative, e.path) for e in find_meshes([folder])))


def read_items(items: Sequence[DatasetItem], progress=None, cancel=None) -> tuple:
    """Read every mesh not yet read (vertices and content hash); a file that cannot be read is
    an item with ``failed`` and its one-line error."""
    from .progress import check_cancel

    done = []
    for number, item in enumerate(items):
        check_cancel(cancel)
        if progress:
            progress(number / max(len(items), 1), item.relative)
        if item.status:
            done.append(item)
            continue
        try:
            mesh = load_mesh(item.path)
        except Exception as exc:  # noqa: BLE001 - a bad file is a row, not a stop
            done.append(replace(item, status="failed", error=one_line_error(exc, str(item.path))))
        else:
            done.append(replace(item, vertices=mesh.n_vertices, hash=mesh.hash, status="ok"))
    return tuple(done)
