"""The certificate of the fast solver's result, computed explicitly on the returned vectors.

- residuals ``η_i = ‖L x_i − ρ_i M x_i‖_{M⁻¹}`` with Rayleigh quotients ``ρ_i`` and
  ``‖x_i‖_M = 1``, each at most RESIDUAL_LIMIT·ρ_i; every interval ``[ρ_i − η_i, ρ_i + η_i]``
  holds an eigenvalue;
- ``‖XᵀMX − I‖_∞`` small, so the ``j`` pairs are ``j`` distinct eigenpairs;
- Sylvester's law of inertia: the number of negative pivots of an LDLᵀ factorization of
  ``L − σ_c M``, with σ_c in a clear gap just above the returned eigenvalues, is the number of
  eigenvalues below σ_c; it must equal ``j``. So none is missing or doubled, even when the k-th
  eigenvalue sits inside a degenerate cluster (the gap is then searched above the whole cluster);
- the eigenvalue error: with one eigenvalue per interval, the i-th is the only one between its
  neighbours' intervals, and Kato–Temple bounds ``|λ_i − ρ_i|`` by ``η_i² / g_i`` (g_i the
  distance to them); where intervals overlap (clusters) the bound is η_i. Every bound must be at
  most ``tolerance · ρ_i``.

Whatever cannot be certified raises :class:`CertificationError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.sparse as sp

from ..progress import CancelFn, check_cancel
from .products import BlockProduct
from .refinement import MOST_REFINED, REFINE_ABOVE
from .supernodal import superlu

__all__ = ["Certificate", "CertificationError", "CertificationWarning", "count_below",
           "certify", "residuals", "error_bounds", "gap_above", "TOLERANCE", "RESIDUAL_LIMIT"]


class CertificationError(RuntimeError):
    """The fast solver could not prove its result; ``reason`` says why in a few words."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class CertificationWarning(UserWarning):
    """The fast eigensolver could not certify its result and SciPy's eigsh was used instead."""


@dataclass(frozen=True)
class Certificate:
    """What :func:`~wksviewer.core.eigen.fast.fast_lowest` proved about its result.

    Attributes
    ----------
    count_shift : float
        σ_c of the inertia count.
    count_below : int
        Eigenvalues below σ_c according to the inertia of ``L − σ_c M``.
    returned_below : int
        Computed eigenpairs below σ_c (at least ``k``); equal to ``count_below``.
    max_relative_residual : float
        ``max_i η_i / ρ_i`` (M⁻¹-norm residual over Rayleigh quotient).
    orthogonality : float
        ``‖XᵀMX − I‖_∞`` of the computed eigenvectors.
    basis_size : int
        Krylov basis dimension used.
    solves : int
        Linear solves with the factorization of ``L − σ₀M`` (one per vector).
    max_relative_error : float
        Largest certified bound on ``|λ_i − ρ_i| / ρ_i`` (see :func:`error_bounds`).
    shift : float
        σ₀ of the Krylov operator ``(L − σ₀M)⁻¹M`` whose basis was certified.
    restart : str or None
        Why a first basis, of a shift inside the spectrum, was given up and the solve
        started again below it (None: it was not).
    refined : int
        Pairs refined by :func:`~.refinement.refine` before the certificate was computed again.
    """

    count_shift: float
    count_below: int
    returned_below: int
    max_relative_residual: float
    orthogonality: float
    basis_size: int
    solves: int
    max_relative_error: float = 0.0
    shift: float = float("nan")
    restart: Optional[str] = None
    refined: int = 0


#: Relative M⁻¹-norm residual every returned pair must reach; it bounds the relative
#: eigenvalue error (a rigorous bound, usually pessimistic by many orders of magnitude:
#: measured errors are 1e-13). Rounding puts a floor of about eps·λ_max/λ under it, which
#: reached 1.1e-9 for λ₁ of a 50k-vertex torus, so 1e-9 would refuse good results there.
TOLERANCE = 1e-8
#: Largest relative residual η_i / ρ_i a returned pair may have. The eigenvalue error is
#: certified separately (``tolerance``): by η_i itself or, where the neighbouring eigenvalues
#: are known to keep a gap g_i, by the Kato–Temple bound η_i² / g_i, which is far smaller.
RESIDUAL_LIMIT = 1e-6
#: Relative gap between consecutive eigenvalues that may hold the inertia shift σ_c.
GAP = 1e-5
#: Largest tolerated ‖XᵀMX − I‖_∞.
ORTHOGONALITY = 1e-8
#: Largest tolerated backward error of the inertia factorization.
BACKWARD_ERROR = 1e-10


def count_below(stiffness: sp.spmatrix, mass: np.ndarray, shift: float,
                rng: Optional[np.random.Generator] = None,
                order: Optional[np.ndarray] = None) -> int:
    """Number of eigenvalues of ``L φ = λ M φ`` below ``shift`` (Sylvester's law of inertia).

    Counts the negative pivots of a symmetric (diagonal-pivot) factorization of ``L − σM``.

    Raises
    ------
    CertificationError
        If the factorization had to pivot off the diagonal (then it is no congruence) or its
        backward error on a random system is too large to trust the signs.
    """
    matrix = (stiffness - shift * sp.diags(mass)).tocsc()
    lu = superlu(matrix, order)  # with an order, of a congruent matrix: the same inertia
    if not np.array_equal(lu.perm_r, lu.perm_c):
        raise CertificationError(f"the factorization of L - {shift:.6g} M pivoted off the "
                                 "diagonal, so its inertia is unknown")
    rng = rng or np.random.default_rng(0)
    x = rng.standard_normal(matrix.shape[0])
    b = matrix @ x
    if order is None:
        y = lu.solve(b)
    else:
        y = np.empty_like(b)
        y[order] = lu.solve(b[order])
    scale = abs(matrix).sum(axis=1).max() * np.abs(y).max() + np.abs(b).max()
    error = np.abs(matrix @ y - b).max() / scale
    if not error <= BACKWARD_ERROR:
        raise CertificationError(f"the inertia factorization is unstable (backward error "
                                 f"{error:.1e})")
    return int((lu.U.diagonal() < 0).sum())


def residuals(stiffness, mass, X, chunk=64, cancel: Optional[CancelFn] = None):
    """Rayleigh quotients and residual norms of the columns of X, a chunk at a time.

    Returns
    -------
    rho : (j,) Rayleigh quotients ``xᵀLx / xᵀMx``
    eta : (j,) ``‖Lx − ρMx‖_{M⁻¹} / ‖x‖_M``
    """
    product = stiffness if isinstance(stiffness, BlockProduct) else BlockProduct(stiffness)
    j = X.shape[1]
    rho, eta = np.empty(j), np.empty(j)
    inverse = 1.0 / mass
    for start in range(0, j, chunk):
        check_cancel(cancel)  # (1.3 s in all at 150k vertices, k = 300)
        block = np.ascontiguousarray(X[:, start:start + chunk])
        LX = product @ block
        MX = mass[:, None] * block
        xmx = mass @ (block * block)
        r = np.einsum("ij,ij->j", block, LX) / xmx
        LX -= MX * r  # the residual, in place
        LX *= LX
        sl = slice(start, start + block.shape[1])
        rho[sl] = r
        eta[sl] = np.sqrt((inverse @ LX) / xmx)
    return rho, eta


def error_bounds(rho: np.ndarray, eta: np.ndarray, top: float) -> np.ndarray:
    """Bounds on ``|λ_i − ρ_i|`` for ascending Rayleigh quotients ρ with residuals η.

    The ρ_i are Ritz values (of orthonormal Ritz vectors) and all eigenvalues below ``top``
    are as many as the ρ_i (the inertia count). The ρ are grouped into clusters whose
    intervals ``[ρ_min − η_C, ρ_max + η_C]``, with ``η_C = (Σ_C η_i²)^½`` bounding the norm of
    the cluster's residual block, are disjoint. Each interval then holds exactly as many
    eigenvalues as its cluster has Ritz values (Kahan), and so the cluster is separated from
    the rest of the spectrum by ``g = min(ρ_min − a, b − ρ_max)``, a and b the neighbouring
    intervals' ends (``b = top`` for the last). Kato–Temple for subspaces gives
    ``|λ_i − ρ_i| ≤ η_C² / g`` where ``g > η_C``; the bound is never above η_C.
    """
    j = rho.size
    # start from single pairs and merge neighbours while their intervals overlap
    starts = list(range(j))
    while True:
        bounds = []
        for s, e in zip(starts, starts[1:] + [j]):
            bounds.append(float(np.sqrt((eta[s:e] ** 2).sum())))
        merged = [starts[0]] if j else []
        for c in range(1, len(starts)):
            end_previous = rho[starts[c] - 1] + bounds[c - 1]
            if rho[starts[c]] - bounds[c] <= end_previous:
                continue  # overlaps the cluster before: same cluster
            merged.append(starts[c])
        if merged == starts:
            break
        starts = merged
    result = np.empty(j)
    ends = starts[1:] + [j]
    for c, (s, e) in enumerate(zip(starts, ends)):
        eta_c = bounds[c]
        a = rho[starts[c - 1]:s].max() + bounds[c - 1] if c else -np.inf
        b = rho[e] - bounds[c + 1] if c + 1 < len(starts) else top
        gap = min(rho[s] - a, b - rho[e - 1])
        result[s:e] = min(eta_c, eta_c ** 2 / gap) if gap > eta_c else eta_c
    return result


def gap_above(ritz: np.ndarray, k: int, converged: int) -> Optional[int]:
    """Smallest ``j ≥ k`` with a relative gap between converged Ritz values j and j + 1."""
    for j in range(k, converged):
        low, high = ritz[j - 1], ritz[j]
        if high - low > GAP * max(abs(high), abs(low)):
            return j
    return None


def certify(stiffness, mass, vectors, k, j, tolerance, cancel, solves, basis_size, count_shift,
            count, say=lambda message: None, refine=None):
    """Explicit residuals, orthonormality and the inertia count for ``j`` Ritz pairs
    (``stiffness``: L, sparse or a :class:`~.products.BlockProduct` of it; ``vectors()``: the
    (n, j) Ritz vectors, made once the count is done; ``count()``: the number of eigenvalues
    below ``count_shift``, by Sylvester's law; ``say(message)``: what it is doing, for a
    progress report; ``refine(X, bad)``: optionally, refines the columns ``bad`` of X in place,
    see :mod:`.refinement`, for the few pairs short of the residual limit).

    Returns ``(evals, evecs, Certificate)`` or a string saying what failed.
    """
    check_cancel(cancel)
    say(f"certifying: counting the eigenvalues below {count_shift:.6g} (SuperLU)")
    # the count first: a factorization it needs then never coexists with X (at 150k
    # vertices that peak was 3 GiB)
    below = count()
    if below != j:
        what = "missing" if below > j else "spurious"
        return (f"inertia counts {below} eigenvalues below {count_shift:.6g}, {j} were "
                f"computed ({what})")
    # the products below take seconds at 150k vertices: in column chunks, so that a cancel
    # is honoured within about a tenth of that
    say(f"certifying: residuals of {j} eigenpairs")
    X = vectors()
    check_cancel(cancel)
    rho, eta = residuals(stiffness, mass, X, cancel=cancel)
    check_cancel(cancel)
    # zero modes (one per component) reach only an absolute accuracy of about eps·λ_max;
    # measured against 1e-3 of the top eigenvalue they still sit far below any zero test
    floor = 1e-3 * abs(rho).max()
    relative = eta / np.maximum(np.abs(rho), floor)
    refined = 0
    bad = np.flatnonzero(relative > REFINE_ABOVE * RESIDUAL_LIMIT)
    if refine is not None and not relative.max() <= RESIDUAL_LIMIT \
            and bad.size <= max(1, MOST_REFINED * j):
        say(f"certifying: refining {bad.size} eigenpairs (residual {relative.max():.1e})")
        refine(X, bad)
        rho[bad], eta[bad] = residuals(stiffness, mass, X[:, bad], cancel=cancel)
        relative = eta / np.maximum(np.abs(rho), floor)
        refined = int(bad.size)
    worst = float(relative.max())
    if not worst <= RESIDUAL_LIMIT:
        pair = int(np.argmax(relative))
        after = f", {refined} pairs refined" if refined else ""
        return (f"residual {worst:.1e} above {RESIDUAL_LIMIT:.0e} (pair {pair + 1} of {j}, "
                f"ρ = {rho[pair]:.4g}{after})")
    ascending = np.argsort(rho, kind="stable")
    if not (ascending == np.arange(j)).all():  # (usually they are in order: no copy of X)
        rho, X, eta = rho[ascending], X[:, ascending], eta[ascending]
    orthogonality = 0.0
    for start in range(0, j, 64):
        check_cancel(cancel)
        stop = min(j, start + 64)
        # XᵀMX is symmetric: its columns down to the diagonal block suffice
        gram = X[:, :stop].T @ (mass[:, None] * X[:, start:stop])
        gram[start:stop] -= np.eye(stop - start)
        orthogonality = max(orthogonality, float(np.abs(gram).max()))
    if not orthogonality <= ORTHOGONALITY:
        return f"eigenvectors not M-orthonormal ({orthogonality:.1e})"
    # every eigenvalue matched to a Ritz value lies within this of it (Kahan's theorem)
    spread = float(np.sqrt((eta ** 2).sum()))
    if not count_shift - rho[-1] > spread:
        return "the gap above the computed eigenvalues is too small to count in"
    bound = error_bounds(rho, eta, count_shift) / np.maximum(np.abs(rho), floor)
    error = float(bound.max())
    if not error <= tolerance:
        return f"eigenvalue error bound {error:.1e} above {tolerance:.0e}"
    certificate = Certificate(float(count_shift), below, j, worst, orthogonality, basis_size,
                              solves, error, refined=refined)
    return rho[:k], X[:, :k], certificate
