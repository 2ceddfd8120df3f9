"""The Laplace–Beltrami spectrum of a mesh at unit area (read from and written to :mod:`.cache`).

``compute_spectrum`` builds L and M (:mod:`.laplacian`), scales the mesh to unit total area
(M is divided by the area; the cotangent L is scale-free), solves for the lowest eigenpairs
on the vertices that belong to faces, drops the c near-zero eigenvalues of a mesh with c
connected components (λ ≤ 1e-8·λ_max, relative), and returns ``k`` non-zero eigenpairs.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from .cache import (EVECS_DTYPE, cache_dir, cache_key, prune, read_spectrum,
                    remove_stale_temporaries, size_limit, write_spectrum)
from .laplacian import build_operators
from .mesh import Mesh
from .progress import CancelFn, ProgressFn, check_cancel, sub_progress

__all__ = ["Spectrum", "compute_spectrum", "spectrum_cache_path", "eigenvalue_cluster",
           "log_eigenvalue_ratio", "ClusterWarning", "ZERO_TOLERANCE", "DEGENERATE_RTOL"]

#: Eigenvalues at or below this fraction of the largest computed one count as zero.
ZERO_TOLERANCE = 1e-8
#: Eigenvalues closer than this (relative) are one eigenvalue as far as the solvers can tell
#: (a symmetric shape's, such as the sphere's 2l+1): their eigenvectors are any basis of it.
DEGENERATE_RTOL = 1e-6


class ClusterWarning(UserWarning):
    """The eigenpairs end inside a repeated eigenvalue: if the cut at k splits its eigenspace,
    the eigenvectors kept are an arbitrary part of it, and so are signatures built from them."""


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


def spectrum_cache_path(mesh_hash: str, k: int, laplacian: str = "auto", solver: str = "auto",
                        cache: bool | str | Path = True) -> Path:
    """Where :func:`compute_spectrum` keeps this spectrum (``cache`` as there, not False);
    whether the file exists says whether the spectrum is cached."""
    folder = cache_dir() if cache is True else Path(cache)
    return folder / f"{cache_key(mesh_hash, k, laplacian, solver, ZERO_TOLERANCE)}.npz"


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
        See :func:`wksviewer.core.eigen.solve_lowest`.
    cache : bool or path
        ``True`` uses :func:`~wksviewer.core.cache.cache_dir` (capped at
        :func:`~wksviewer.core.cache.size_limit`, least recently used spectra removed first),
        a path uses that folder (not capped), ``False`` disables it. With a cache the
        eigenvectors are rounded to float32, as stored, also on the run that computes them.
    progress : callable(fraction, message), optional
    cancel : callable() -> bool, optional
        Checked often; a True makes the call raise :class:`~wksviewer.core.progress.Cancelled`.
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, got {k}")
    folder = None
    if cache:
        path = spectrum_cache_path(mesh.hash, k, laplacian, solver, cache)
        folder, key = path.parent, path.stem
        remove_stale_temporaries(folder)
        cached = read_spectrum(path, key, mesh.hash, mesh.n_vertices)
        if cached is not None:
            if progress:
                progress(1.0, "spectrum read from cache")
            following = cached.pop("next_eval")
            spectrum = Spectrum(mesh_hash=mesh.hash, **cached)
            _warn_if_cut_in_a_cluster(spectrum, mesh, k, laplacian, following)
            return spectrum

    check_cancel(cancel)
    report = sub_progress(progress, 0.0, 1.0)
    report(0.0, "building Laplacian")
    operators = build_operators(mesh, laplacian)
    # the solvers (SciPy's sparse linear algebra, numba) load here, not when the module is
    # imported: a program that only reads cached spectra (the viewer's start) never needs them
    from .eigen import solve_lowest

    used = operators.mass > 0
    area = float(operators.mass.sum())
    stiffness = operators.stiffness[used][:, used]
    mass = operators.mass[used] / area
    n_used = int(used.sum())
    c = operators.topology.n_components
    # one pair more than kept: its eigenvalue says whether the last one kept repeats beyond
    want = min(k + c + 1, n_used - 1)
    evals, evecs, solver_used = solve_lowest(stiffness, mass, want, solver=solver,
                                             progress=sub_progress(progress, 0.02, 1.0),
                                             cancel=cancel)
    nonzero = evals > ZERO_TOLERANCE * evals[-1]
    following = float(evals[nonzero][k]) if nonzero.sum() > k else None
    evals, evecs = evals[nonzero][:k], evecs[:, nonzero][:, :k]
    # fix each sign so that the largest-magnitude entry is positive (deterministic pictures)
    peak = evecs[np.abs(evecs).argmax(axis=0), np.arange(evecs.shape[1])]
    evecs = evecs * np.where(peak < 0, -1.0, 1.0)
    full = np.zeros((mesh.n_vertices, evecs.shape[1]))
    full[used] = evecs
    if folder is not None:
        # what the cache keeps (float32 φ), so that this run and the next, read from the
        # cache, give the same numbers
        full = full.astype(EVECS_DTYPE).astype(np.float64)
    full_mass = np.zeros(mesh.n_vertices)
    full_mass[used] = mass
    spectrum = Spectrum(evals, full, full_mass, c, operators.laplacian, operators.reason,
                        solver_used, mesh.hash, area)
    if folder is not None:
        write_spectrum(path, key, spectrum, following)
        if cache is True:  # the user's cache folder is capped; a folder given is the caller's
            prune(folder, size_limit(), keep=[path])
    _warn_if_cut_in_a_cluster(spectrum, mesh, k, laplacian, following)
    return spectrum


def _warn_if_cut_in_a_cluster(spectrum: Spectrum, mesh: Mesh, k: int, laplacian: str,
                              following: Optional[float] = None) -> None:
    """A :class:`ClusterWarning` when the last eigenvalue repeats beyond the k returned:
    when ``following`` (the eigenvalue after the last, if known) equals it, the last one being
    the first of its cluster or not; where it is not known (a spectrum cached before it was
    kept), when the last eigenvalue repeats the one before. Sylvester's inertia of ``L − σM``
    just above it then counts the eigenvalues below σ (one factorization)."""
    evals = spectrum.evals
    if spectrum.k < k or evals.size < 1:
        return  # the mesh gave all it has
    last = float(evals[-1])
    if following is not None:
        if following - last > DEGENERATE_RTOL * following:
            return  # the cluster of the last eigenvalue ends with it
    elif evals.size < 2 or last - evals[-2] > DEGENERATE_RTOL * last:
        return  # the last eigenvalue stands apart from the one before (nothing known beyond)
    from .eigen.fast import CertificationError, count_below, fill_reducing_order
    first, _ = eigenvalue_cluster(evals, evals.size - 1, rtol=DEGENERATE_RTOL)
    operators = build_operators(mesh, spectrum.laplacian if laplacian == "auto" else laplacian)
    used = operators.mass > 0
    stiffness = operators.stiffness[used][:, used]
    mass = operators.mass[used] / float(operators.mass.sum())
    try:
        # in the solver's nested-dissection order: SuperLU's own leaves minutes of fill at 100k+
        below = count_below(stiffness, mass, float(evals[-1]) * (1 + 1e3 * DEGENERATE_RTOL),
                            order=fill_reducing_order(stiffness))
    except CertificationError:
        below = None
    held = spectrum.k + spectrum.n_components
    if below is not None and below <= held:
        return  # the whole cluster is there
    more = f"{below - held} more" if below is not None else "maybe more"
    warnings.warn(ClusterWarning(
        f"{mesh.source or mesh.name}: the {spectrum.k} eigenpairs end inside a repeated "
        f"eigenvalue (λ = {evals[-1]:.6g}: {evals.size - first} of it here, {more} beyond), so "
        "the descriptors depend on an arbitrary basis of its eigenspace; ask for more "
        "eigenpairs, to take the whole cluster, or fewer"), stacklevel=3)


def eigenvalue_cluster(eigenvalues, index: int, rtol: float = 0.01) -> tuple[int, int]:
    """The run of eigenvalues around ``index`` that lie within ``rtol`` of their neighbour:
    (first, stop) indices. On a round sphere λ = l(l+1) repeats 2l+1 times and the run has
    that length; a cluster longer than one means the eigenvectors inside it are only
    defined up to a rotation of their span."""
    values = np.asarray(eigenvalues, np.float64)
    if not 0 <= index < values.shape[0]:
        raise IndexError(f"eigenvalue index {index} outside 0..{values.shape[0] - 1}")
    close = np.abs(np.diff(values)) <= rtol * np.abs(values[1:])
    first = index
    while first > 0 and close[first - 1]:
        first -= 1
    stop = index + 1
    while stop < values.shape[0] and close[stop - 1]:
        stop += 1
    return first, stop


def log_eigenvalue_ratio(evals_a, evals_b) -> np.ndarray:
    """``log(λ_k(B) / λ_k(A))`` for the k both spectra have: (min(k_A, k_B),) float64.

    Paper eq. (8–9): under a near-isometric deformation this scatters around zero with a
    spread that hardly depends on k, which is why the WKS uses filters of one width σ on a
    log-energy axis."""
    a = np.asarray(evals_a, np.float64)
    b = np.asarray(evals_b, np.float64)
    k = min(a.shape[0], b.shape[0])
    return np.log(b[:k] / a[:k])
