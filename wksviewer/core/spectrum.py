"""The Laplace–Beltrami spectrum of a mesh at unit area, and its on-disk cache.

``compute_spectrum`` builds L and M (:mod:`.laplacian`), scales the mesh to unit total area
(M is divided by the area; the cotangent L is scale-free), solves for the lowest eigenpairs
on the vertices that belong to faces, drops the c near-zero eigenvalues of a mesh with c
connected components (λ ≤ 1e-8·λ_max, relative), and returns ``k`` non-zero eigenpairs.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from .eigensolvers import solve_lowest
from .jobs import CancelFn, ProgressFn, check_cancel, sub_progress
from .laplacian import build_operators
from .mesh import Mesh

__all__ = ["Spectrum", "compute_spectrum", "cache_dir", "ZERO_TOLERANCE"]

log = logging.getLogger(__name__)

#: Eigenvalues at or below this fraction of the largest computed one count as zero.
ZERO_TOLERANCE = 1e-8
#: Bump when the meaning of a cached file changes.
CACHE_FORMAT = 2


@dataclass(frozen=True, eq=False)
class Spectrum:
    """Lowest non-zero eigenpairs of ``L φ = λ M φ`` for a mesh scaled to unit area.

    Attributes
    ----------
    evals : (k,) float64
        Non-zero eigenvalues, ascending (unit-area scale; 1/area units).
    evecs : (n, k) float64
        Eigenvectors, M-orthonormal: ``evecs.T @ (mass[:, None] * evecs) = I``.
        Rows of vertices on no face are zero. The sign of each is fixed so that its
        largest-magnitude entry is positive (the sign is arbitrary otherwise).
    mass : (n,) float64
        Lumped mass of the unit-area mesh; sums to 1.
    n_components : int
        Connected components; as many zero eigenvalues were dropped.
    laplacian : str
        ``"cotan"`` or ``"robust"``.
    laplacian_reason : str
        Why that Laplacian, in words.
    solver : str
        Which eigensolver produced the result.
    mesh_hash : str
    area : float
        Surface area of the mesh before scaling.
    """

    evals: np.ndarray
    evecs: np.ndarray
    mass: np.ndarray
    n_components: int
    laplacian: str
    laplacian_reason: str
    solver: str
    mesh_hash: str
    area: float

    @property
    def k(self) -> int:
        return int(self.evals.shape[0])

    @property
    def n_vertices(self) -> int:
        return int(self.evecs.shape[0])

    def truncated(self, k: int) -> "Spectrum":
        """The lowest ``k`` eigenpairs only."""
        return Spectrum(self.evals[:k], self.evecs[:, :k], self.mass, self.n_components,
                        self.laplacian, self.laplacian_reason, self.solver, self.mesh_hash,
                        self.area)

    def describe(self) -> str:
        """One line for the user: what was computed, and how."""
        parts = [f"{self.k} eigenpairs", f"λ₁ = {self.evals[0]:.4g}", f"λ_max = {self.evals[-1]:.4g}",
                 f"{self.n_components} component{'s' if self.n_components != 1 else ''}",
                 self.laplacian_reason, f"solver {self.solver}"]
        return "; ".join(parts)


def cache_dir() -> Path:
    """Where spectra are cached: ``$WKSVIEWER_CACHE_DIR`` or the user cache directory."""
    env = os.environ.get("WKSVIEWER_CACHE_DIR")
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("wksviewer")) / "spectra"


def _cache_key(mesh: Mesh, k: int, laplacian: str, solver: str) -> str:
    fields = {"format": CACHE_FORMAT, "mesh": mesh.hash, "k": int(k), "laplacian": laplacian,
              "solver": solver, "normalization": "unit-area", "zero_tolerance": ZERO_TOLERANCE}
    text = json.dumps(fields, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def compute_spectrum(mesh: Mesh, k: int = 300, *, laplacian: str = "auto", solver: str = "auto",
                     cache: bool | str | Path = True, progress: Optional[ProgressFn] = None,
                     cancel: Optional[CancelFn] = None) -> Spectrum:
    """The ``k`` lowest non-zero eigenpairs of the unit-area mesh.

    Parameters
    ----------
    mesh : Mesh
    k : int
        Number of non-zero eigenpairs wanted (the paper's N = 300). Fewer come back when the
        mesh has fewer vertices than ``k`` plus its components.
    laplacian : {"auto", "cotan", "robust"}
        See :func:`wksviewer.core.laplacian.build_operators`.
    solver : str
        See :func:`wksviewer.core.eigensolvers.solve_lowest`.
    cache : bool or path
        ``True`` uses :func:`cache_dir`, a path uses that folder, ``False`` disables it.
    progress : callable(fraction, message), optional
    cancel : callable() -> bool, optional
        Checked often; a True makes the call raise :class:`~wksviewer.core.jobs.Cancelled`.
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, got {k}")
    folder = None
    if cache:
        folder = cache_dir() if cache is True else Path(cache)
        key = _cache_key(mesh, k, laplacian, solver)
        path = folder / f"{key}.npz"
        cached = _read_cache(path, key, mesh)
        if cached is not None:
            if progress:
                progress(1.0, "spectrum read from cache")
            return cached

    check_cancel(cancel)
    report = sub_progress(progress, 0.0, 1.0)
    report(0.0, "building Laplacian")
    operators = build_operators(mesh, laplacian)
    used = operators.mass > 0
    area = float(operators.mass.sum())
    stiffness = operators.stiffness[used][:, used]
    mass = operators.mass[used] / area
    n_used = int(used.sum())
    c = operators.topology.n_components
    want = min(k + c, n_used - 1)
    evals, evecs, solver_used = solve_lowest(stiffness, mass, want, solver=solver,
                                             progress=sub_progress(progress, 0.02, 1.0),
                                             cancel=cancel)
    nonzero = evals > ZERO_TOLERANCE * evals[-1]
    evals, evecs = evals[nonzero][:k], evecs[:, nonzero][:, :k]
    # fix each sign so that the largest-magnitude entry is positive (deterministic pictures)
    peak = evecs[np.abs(evecs).argmax(axis=0), np.arange(evecs.shape[1])]
    evecs = evecs * np.where(peak < 0, -1.0, 1.0)
    full = np.zeros((mesh.n_vertices, evecs.shape[1]))
    full[used] = evecs
    full_mass = np.zeros(mesh.n_vertices)
    full_mass[used] = mass
    spectrum = Spectrum(evals, full, full_mass, c, operators.laplacian, operators.reason,
                        solver_used, mesh.hash, area)
    if folder is not None:
        _write_cache(path, key, spectrum)
    return spectrum


def _read_cache(path: Path, key: str, mesh: Mesh) -> Optional[Spectrum]:
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            if str(data["key"]) != key or str(data["mesh_hash"]) != mesh.hash:
                raise ValueError("key mismatch")
            evals = np.array(data["evals"], np.float64)
            evecs = np.array(data["evecs"], np.float64)
            mass = np.array(data["mass"], np.float64)
            meta = json.loads(str(data["meta"]))
        n = mesh.n_vertices
        if evecs.ndim != 2 or evecs.shape != (n, evals.shape[0]) or mass.shape != (n,):
            raise ValueError("shapes do not fit the mesh")
        if not (np.isfinite(evals).all() and np.isfinite(evecs).all() and np.isfinite(mass).all()):
            raise ValueError("non-finite values")
        if evals.shape[0] == 0 or (np.diff(evals) < 0).any() or evals[0] <= 0:
            raise ValueError("eigenvalues not positive ascending")
        return Spectrum(evals, evecs, mass, int(meta["n_components"]), str(meta["laplacian"]),
                        str(meta["laplacian_reason"]), str(meta["solver"]), mesh.hash,
                        float(meta["area"]))
    except Exception as exc:  # a corrupt or foreign file is never trusted, only replaced
        log.warning("ignoring unusable spectrum cache %s (%s)", path, exc)
        return None


def _write_cache(path: Path, key: str, spectrum: Spectrum) -> None:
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
