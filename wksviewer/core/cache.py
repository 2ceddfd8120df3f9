"""The on-disk spectrum cache: where it lives, the key of a spectrum, reading and writing a file.

A spectrum is stored under a key that hashes everything it depends on (the mesh's content hash,
k, the Laplacian and solver asked for, the normalization). Files are ``.npz`` without pickles;
a corrupt or foreign one is ignored and recomputed.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
from pathlib import Path
from typing import Optional

import numpy as np

__all__ = ["cache_dir", "cache_key", "read_spectrum", "write_spectrum", "CACHE_FORMAT"]

log = logging.getLogger(__name__)

#: Bump when the meaning of a cached file changes.
CACHE_FORMAT = 2


def cache_dir() -> Path:
    """Where spectra are cached: ``$WKSVIEWER_CACHE_DIR`` or the user cache directory."""
    env = os.environ.get("WKSVIEWER_CACHE_DIR")
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("wksviewer")) / "spectra"


def cache_key(mesh_hash: str, k: int, laplacian: str, solver: str,
              zero_tolerance: float) -> str:
    """The file name (without ``.npz``) of a spectrum: a hash of everything it depends on."""
    fields = {"format": CACHE_FORMAT, "mesh": mesh_hash, "k": int(k), "laplacian": laplacian,
              "solver": solver, "normalization": "unit-area", "zero_tolerance": zero_tolerance}
    text = json.dumps(fields, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def read_spectrum(path: Path, key: str, mesh_hash: str, n_vertices: int) -> Optional[dict]:
    """The fields of a cached :class:`~wksviewer.core.spectrum.Spectrum` (all but
    ``mesh_hash``), or None when the file is absent or unusable (it is then logged and
    recomputed, never trusted)."""
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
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
    except Exception as exc:  # a corrupt or foreign file is never trusted, only replaced
        log.warning("ignoring unusable spectrum cache %s (%s)", path, exc)
        return None


def write_spectrum(path: Path, key: str, spectrum) -> None:
    """Write a spectrum to ``path`` atomically (a temporary file beside it, then a rename);
    a folder that cannot be written is logged, not raised."""
    meta = json.dumps({"n_components": spectrum.n_components, "laplacian": spectrum.laplacian,
                       "laplacian_reason": spectrum.laplacian_reason, "solver": spectrum.solver,
                       "area": spectrum.area})
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".npz")
        try:
            with os.fdopen(handle, "wb") as out:
                np.savez(out, key=np.str_(key), mesh_hash=np.str_(spectrum.mesh_hash),
                         evals=spectrum.evals, evecs=spectrum.evecs, mass=spectrum.mass,
                         meta=np.str_(meta))
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
    except OSError as exc:  # a read-only or full cache folder must not break the computation
        log.warning("could not write spectrum cache %s (%s)", path, exc)
