"""The on-disk spectrum cache: where it lives, the key of a spectrum, reading and writing a file.

A spectrum is stored under a key that hashes everything it depends on (the mesh's content hash,
k, the Laplacian and solver asked for, the normalization). Files are ``.npz`` without pickles;
a corrupt or foreign one is ignored and recomputed.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
from pathlib import Path
from typing import Optional

import numpy as np

from .files import TEMPORARY_PREFIX, atomic_write

__all__ = ["cache_dir", "cache_key", "read_spectrum", "write_spectrum", "remove_stale_temporaries",
           "CacheWarning", "CACHE_FORMAT", "STALE_AFTER"]

#: Bump when the meaning of a cached file changes.
CACHE_FORMAT = 2
#: A temporary file in the cache older than this (seconds) is the remains of a killed write.
STALE_AFTER = 3600.0

_swept: set = set()


class CacheWarning(UserWarning):
    """The cache could not be used as it is (a file was unusable, or could not be written);
    the spectrum is computed anyway."""


def cache_dir() -> Path:
    """Where spectra are cached: ``$WKSVIEWER_CACHE_DIR`` (relative to the current folder if it
    is relative) or the user cache directory (``$XDG_CACHE_HOME/wksviewer/spectra``, by
    default ``~/.cache/wksviewer/spectra``). A relative ``$XDG_CACHE_HOME`` is ignored, as the
    XDG rules say, with a :class:`CacheWarning` that says so."""
    env = os.environ.get("WKSVIEWER_CACHE_DIR")
    if env:
        return Path(env).absolute()
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg and not os.path.isabs(xdg):
        warnings.warn(CacheWarning(
            f"XDG_CACHE_HOME={xdg} is not an absolute path, so it is ignored (the XDG rule); "
            "spectra are cached under ~/.cache"), stacklevel=2)
    import platformdirs

    return Path(platformdirs.user_cache_dir("wksviewer")) / "spectra"


def remove_stale_temporaries(folder: Path, older_than: float = STALE_AFTER) -> list[Path]:
    """Delete the temporary files a killed write left in ``folder`` (``.tmp-*`` older than
    ``older_than`` seconds; a younger one may belong to a write still running). Once per
    folder and process. Returns the paths removed."""
    folder = Path(folder)
    if folder in _swept:
        return []
    _swept.add(folder)
    removed = []
    now = time.time()
    try:
        candidates = list(folder.glob(TEMPORARY_PREFIX + "*"))
    except OSError:
        return removed
    for path in candidates:
        try:
            if path.is_file() and now - path.stat().st_mtime > older_than:
                path.unlink()
                removed.append(path)
        except OSError:
            continue
    return removed


def cache_key(mesh_hash: str, k: int, laplacian: str, solver: str,
              zero_tolerance: float) -> str:
    """The file name (without ``.npz``) of a spectrum: a hash of everything it depends on."""
    fields = {"format": CACHE_FORMAT, "mesh": mesh_hash, "k": int(k), "laplacian": laplacian,
              "solver": solver, "normalization": "unit-area", "zero_tolerance": zero_tolerance}
    text = json.dumps(fields, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def read_spectrum(path: Path, key: str, mesh_hash: str, n_vertices: int) -> Optional[dict]:
    """The fields of a cached :class:`~wksviewer.core.spectrum.Spectrum` (all but
    ``mesh_hash``), or None when the file is absent or unusable (a :class:`CacheWarning`
    says so; it is recomputed, never trusted)."""
    if not path.exists():
        return None
    try:
        archive = np.load(path, allow_pickle=False)
    except Exception:  # noqa: BLE001 - numpy raises many kinds for a file that is no archive
        _unusable(path, "not an .npz archive")
        return None
    try:
        with archive as data:
            if str(data["key"]) != key or str(data["mesh_hash"]) != mesh_hash:
                raise ValueError("key mismatch")
            evals = np.array(data["evals"], np.float64)
            evecs = np.array(data["evecs"], np.float64)
            mass = np.array(data["mass"], np.float64)
            meta = json.loads(str(data["meta"]))
        n = n_vertices
        if evecs.ndim != 2 or evecs.shape != (n, evals.shape[0]) or mass.shape != (n,):
            raise ValueError("shapes do not fit the mesh")
        if not (np.isfinite(evals).all() and np.isfinite(evecs).all() and np.isfinite(mass).all()):
            raise ValueError("non-finite values")
        if evals.shape[0] == 0 or (np.diff(evals) < 0).any() or evals[0] <= 0:
            raise ValueError("eigenvalues not positive ascending")
        return dict(evals=evals, evecs=evecs, mass=mass, n_components=int(meta["n_components"]),
                    laplacian=str(meta["laplacian"]),
                    laplacian_reason=str(meta["laplacian_reason"]), solver=str(meta["solver"]),
                    area=float(meta["area"]))
    except Exception as exc:  # noqa: BLE001 - a corrupt or foreign file is never trusted
        _unusable(path, str(exc).strip().splitlines()[0] if str(exc).strip()
                  else type(exc).__name__)
        return None


def _unusable(path: Path, reason: str) -> None:
    warnings.warn(CacheWarning(f"ignoring unusable spectrum cache {path} ({reason}); computing "
                               "the spectrum again"), stacklevel=4)


def write_spectrum(path: Path, key: str, spectrum) -> None:
    """Write a spectrum to ``path`` atomically (a temporary file beside it, then a rename);
    a folder that cannot be written gives a :class:`CacheWarning`, not an error."""
    meta = json.dumps({"n_components": spectrum.n_components, "laplacian": spectrum.laplacian,
                       "laplacian_reason": spectrum.laplacian_reason, "solver": spectrum.solver,
                       "area": spectrum.area})
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path, "wb") as out:
            np.savez(out, key=np.str_(key), mesh_hash=np.str_(spectrum.mesh_hash),
                     evals=spectrum.evals, evecs=spectrum.evecs, mass=spectrum.mass,
                     meta=np.str_(meta))
    except OSError as exc:  # a read-only or full cache folder must not break the computation
        warnings.warn(CacheWarning(f"could not write spectrum cache {path} "
                                   f"({exc.strerror or exc})"), stacklevel=3)
