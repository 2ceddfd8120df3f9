"""A fast, certified solver for the lowest eigenpairs of ``L φ = λ M φ``: the Krylov iteration.

Block shift-invert Krylov with full M-orthogonalization in level-3 BLAS, Rayleigh–Ritz on the
projected operator, and a certificate at the end. Its parts, one module each:

1. :mod:`.ordering` and :mod:`.supernodal`: one sparse factorization of ``L − σ₀M`` in a
   nested-dissection order, applied to whole blocks of vectors. From k = 200 on
   (:func:`krylov_shifts`) σ₀ lies inside the wanted part of the spectrum, near half of λ_k
   (:func:`interior_shift`): the basis is a fifth smaller than with σ₀ below 0
   (:func:`definite_shift`, used for smaller k and where the indefinite factorization is not
   accurate or its basis cannot be certified).
2. Here: the block Krylov basis ``V`` of ``OP = (L − σ₀M)⁻¹M`` grows block by block, each new
   block M-orthonormalized against it (:mod:`.orthogonalization`). This replaces ARPACK's
   level-2 re-orthogonalization of a 2k+1-vector basis by matrix–matrix products. The
   Gram–Schmidt coefficients are ``T = Vᵀ M OP V``; its largest eigenvalues θ give Ritz values
   ``λ = σ₀ + 1/θ``. Their residuals ``‖L x − λ M x‖_{M⁻¹}`` follow exactly (but for
   rounding) from the Krylov relation and one product of ``L − σ₀M`` with the next block
   (:func:`ritz_residuals`), so the iteration stops where the certificate will pass.
3. :mod:`.certificate`: explicit residuals, M-orthonormality and an inertia count prove the
   result; the few pairs far below an interior σ₀ whose residuals the indefinite solves left
   too large are refined first (:mod:`.refinement`). Whatever cannot be certified raises :class:`CertificationError`;
   :func:`wksviewer.core.eigen.solve_lowest` then falls back to SciPy's ``eigsh`` with a
   :class:`CertificationWarning`.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import Optional

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ..progress import CancelFn, ProgressFn, check_cancel, no_progress
from .certificate import (BACKWARD_ERROR, RESIDUAL_LIMIT, TOLERANCE, Certificate,
                          CertificationError, CertificationWarning, certify, count_below,
                          gap_above)
from .ordering import fill_reducing_order
from .orthogonalization import Sweeps, orthonormalize
from .products import BlockProduct
from .refinement import refine
from .supernodal import Factorization, kernels_loaded
from .threads import blas_threads, cancellable

log = logging.getLogger(__name__)

__all__ = ["fast_lowest", "ritz_residuals", "krylov_shifts", "interior_shift", "definite_shift",
           "CertificationError", "CertificationWarning", "Certificate", "KERNELS_MIN",
           "uses_kernels"]

#: From this many unknowns on, the solves and products run in the numba kernels
#: (:mod:`.supernodal`, :mod:`.products`); below, in SciPy's SuperLU solve and sparse product,
#: unless this process has solved with the fast solver before or has the kernels loaded
#: (:func:`uses_kernels`). bench_spectrum, closed bumpy tori at k = 300, the kernels loaded
#: before the timing (quiet, 2026-12-15): 5k vertices 0.7 s in SciPy / 0.7 s in the kernels,
#: 8.4k 1.1 / 0.9, 10k 1.5 / 1.1 (k = 100: 0.4 / 0.3, 0.6 / 0.5, 1.0 / 0.8); with one BLAS
#: thread (a data set's workers) 5k 0.62 / 0.57, 7.2k 0.93 / 0.82-0.91. A process that uses them
#: first loads them, 0.17 s from numba's cache, and on a fresh install (an empty numba cache)
#: compiles them, about 3 s. So a process that solves once below this size (the viewer's solver
#: processes: its demo, 8.3k, never waits for a compile) does without them, and one that solves
#: many (a data set's workers) loads them once and gains on every later solve.
KERNELS_MIN = 9_000

_solved = 0  # fast_lowest calls in this process that chose by themselves (see uses_kernels)


def uses_kernels(n: int) -> bool:
    """Whether :func:`fast_lowest` solves a problem of ``n`` unknowns in the numba kernels
    (asked for neither way): from :data:`KERNELS_MIN` on, and at any size in a process that has
    solved before or has them loaded already."""
    return n >= KERNELS_MIN or _solved > 0 or kernels_loaded()


def _choose_kernels(n: int) -> bool:
    global _solved
    choice = uses_kernels(n)
    _solved += 1
    return choice


def fast_lowest(stiffness: sp.spmatrix, mass: np.ndarray, k: int,
                progress: Optional[ProgressFn] = None, cancel: Optional[CancelFn] = None, *,
                block_size: Optional[int] = None, max_basis: Optional[int] = None,
                tolerance: float = TOLERANCE, seed: int = 0, return_certificate: bool = False,
                kernels: Optional[bool] = None):
    """The ``k`` lowest eigenpairs of ``L φ = λ M φ``, certified (see the module docstring).

    Parameters
    ----------
    stiffness : (n, n) sparse, symmetric positive semi-definite
    mass : (n,) float, positive (the lumped mass matrix's diagonal)
    k : int, 0 < k < n
    progress : callable(fraction, message), optional
        Up to 0.03 while the unknowns are ordered and ``L − σ₀M`` factorized, then the
        larger of the basis's growth towards its usual size and the share of the k
        eigenpairs converged; the message names the step.
    cancel : callable() -> bool, optional
        Checked between groups of at most 64 linear solves and between basis blocks.
    block_size : int, optional
        Vectors added to the Krylov basis per step (default from k).
    max_basis : int, optional
        Largest Krylov basis; reaching it without a certificate raises CertificationError.
    tolerance : float
        Largest certified bound on the relative eigenvalue error ``|λ_i − ρ_i| / ρ_i``
        (Kato–Temple where the eigenvalues are apart, the residual ``η_i / ρ_i`` where not).
    seed : int
        Seed of the random starting block (results are reproducible).
    return_certificate : bool
        Also return the :class:`Certificate` of the result.
    kernels : bool, optional
        Solve and multiply in the numba kernels (True) or in SciPy (False); by default as
        :func:`uses_kernels` says. The results agree to rounding.

    Returns
    -------
    evals : (k,) float64 ascending
    evecs : (n, k) float64, M-orthonormal
    certificate : Certificate, only with ``return_certificate``

    Raises
    ------
    CertificationError
        When the result cannot be certified; nothing uncertified is ever returned.
    wksviewer.core.progress.Cancelled
    """
    progress = progress or no_progress
    stiffness = sp.csc_matrix(stiffness, dtype=np.float64)
    mass = np.asarray(mass, dtype=np.float64)
    n = stiffness.shape[0]
    if stiffness.shape != (n, n) or mass.shape != (n,):
        raise ValueError(f"need an (n, n) stiffness and (n,) mass, got {stiffness.shape} and "
                         f"{mass.shape}")
    if not 0 < k < n:
        raise ValueError(f"need 0 < k < n, got k={k} for n={n}")
    if not (mass > 0).all():
        raise ValueError("the mass must be positive on every unknown")
    rng = np.random.default_rng(seed)
    sweeps = Sweeps()

    # pairs beyond k: the certificate needs a gap above the k-th, and a cluster there
    # widens the band below (measured at 50k, k = 300: guard 12 → basis 960, 30 → 1008)
    guard = max(8, k // 25)
    wanted = min(k + guard, n - 1)
    # Block Krylov converges in fewer vectors with small blocks, BLAS and the solve kernel
    # are faster with big ones; 16 is the measured balance (5k vertices, k = 100: 376, 496
    # and 736 vectors for blocks of 8, 16 and 32).
    b = block_size or int(min(16, max(4, k // 4)))
    b = max(1, min(b, n))
    if max_basis is None:
        # measured need: wanted + (2 … 3)·b·√wanted vectors
        max_basis = int(wanted + 3.5 * b * math.sqrt(wanted)) + 2 * b
    max_basis = max(1, min(int(max_basis), n))
    expected = wanted + 2.5 * b * math.sqrt(wanted)  # the basis usually needed (measured)

    # the steps before the Krylov basis grows are single calls into METIS and SuperLU (about
    # 1 and 2 s at 150k vertices): said before each starts
    check_cancel(cancel)
    progress(0.0, f"ordering {n} unknowns (METIS)")
    order = cancellable(lambda: fill_reducing_order(stiffness, cancel), cancel)
    # limited to one BLAS thread by the caller (e.g. two solves at once), it uses only one
    parallel = blas_threads() > 1
    if kernels is None:
        kernels = _choose_kernels(n)
    # the kernels load with the first factorization: from numba's cache, or compiled there
    # (seconds, on a fresh install), which the step then says
    progress(0.01, "factorizing L - σM (SuperLU)" if not kernels or kernels_loaded() else
             "factorizing L - σM (SuperLU) and loading the solver's kernels (compiled once)")
    # progress never goes back, even when a failed certificate asks for more
    shown = 0.03
    restart = None  # why the interior shift's basis was given up, if it was
    # σ inside the spectrum first; where its Krylov basis cannot be certified even after the
    # refinement of its lowest pairs (at 150k vertices, before the refinement: 3 of 9 meshes,
    # the zero mode at residuals 1.6e-6 to 4e-6 where the estimates said 1e-8), again from the
    # start with σ below the spectrum, the solver's old way
    shifts = krylov_shifts(mass, k)
    for attempt, (interior, shift) in enumerate(shifts):
        final = attempt == len(shifts) - 1  # a basis that cannot be certified is an error
        log.debug("fast_lowest: n = %d, k = %d, block %d, σ = %.6g (%s), usual basis %d",
                  n, k, b, shift, "inside the spectrum" if interior else "below the spectrum",
                  expected)
        try:
            shifted = (stiffness - shift * sp.diags(mass)).tocsc()
            factorization = cancellable(
                lambda: Factorization(shifted, order, parallel, kernels), cancel)
            error = factorization.backward_error(shifted, rng) if interior else 0.0
            if error > BACKWARD_ERROR:
                raise _Restart(f"an unlucky pivot of the indefinite L - σM: backward error "
                               f"{error:.1e}")
            progress(shown, "block Krylov: starting")
            shifted = BlockProduct(shifted, parallel, kernels)  # for the residual estimates

            V = np.empty((n, max_basis), order="F")
            T = np.zeros((max_basis, max_basis))
            start, _, _ = orthonormalize(V, 0, rng.standard_normal((n, b)), mass)
            V[:, :start.shape[1]] = start
            m, last = start.shape[1], start.shape[1]  # basis size, size of the newest block
            solves = 0
            estimate_tolerance = tolerance
            failures = []
            converged = done = 0
            next_check = min(wanted + b, max_basis)
            previous = None  # (m, pairs converged) at the previous Rayleigh–Ritz step
            while True:
                check_cancel(cancel)
                block = V[:, m - last:m]
                # C-ordered: the solve kernel reads a row at a time
                W = factorization.solve(np.multiply(mass[:, None], block, order="C"), cancel)
                solves += last
                Q, C, R = orthonormalize(V, m, W, mass, recent=2 * b, sweeps=sweeps)
                T[:m, m - last:m] = C
                room = max_basis - m
                if Q.shape[1] < b and room > Q.shape[1]:
                    # the Krylov space is (nearly) invariant: continue it with random directions
                    extra = min(b - Q.shape[1], room - Q.shape[1])
                    V[:, m:m + Q.shape[1]] = Q
                    filler, _, _ = orthonormalize(V, m + Q.shape[1], rng.standard_normal((n, extra)),
                                                mass)
                    Q = np.hstack([Q, filler])
                    R = np.vstack([R, np.zeros((filler.shape[1], R.shape[1]))])
                full = m + Q.shape[1] > max_basis or Q.shape[1] == 0
                # until the Ritz values say how many pairs converged, the basis's growth towards its
                # usual size (about wanted + 2.5 b √wanted) is the progress
                shown = max(shown, 0.03 + 0.5 * min(1.0, m / expected))
                progress(shown, f"block Krylov: basis {m} ({done} of {k} eigenpairs converged)")

                # Rayleigh–Ritz on T = Vᵀ M OP V, where the rate at which pairs converge says it is
                # worth its m×m eigenproblem (see next_check below)
                if m >= next_check or full:
                    nw = min(wanted, m)
                    Tm = T[:m, :m]
                    # all of T by divide and conquer on both threads: faster than the subset (MRRR) in
                    # one or two (measured at m = 960: 109 against 159–179 ms)
                    theta, Y = scipy.linalg.eigh(0.5 * (Tm + Tm.T), overwrite_a=True, check_finite=False,
                                                 driver="evd")
                    # the nw lowest λ = σ + 1/θ: the negative θ (λ below σ) and the largest
                    # positive ones; θ = 0 would be an infinite λ
                    with np.errstate(divide="ignore"):
                        lowest = np.argsort(np.where(theta == 0, np.inf, shift + 1.0 / theta),
                                            kind="stable")[:nw]
                    theta, Y = theta[lowest], Y[:, lowest]
                    ritz = shift + 1.0 / theta
                    residual = ritz_residuals(shifted, mass, Q, R, Y[m - last:m], theta)
                    # the certificate's residual limit (with σ inside the spectrum half of
                    # it: rounding, see .refinement) and its eigenvalue tolerance, a hundredth
                    # of both more
                    # after each failure: never later than when every residual is below the
                    # tolerance (the criterion before: clusters, where the error bound is
                    # η itself, still need that)
                    strictness = estimate_tolerance / tolerance
                    margin = ESTIMATE_MARGIN if interior else 1.0
                    good = would_certify(ritz, residual, strictness * margin * RESIDUAL_LIMIT,
                                         estimate_tolerance)
                    converged = int(np.argmin(good)) if not good.all() else nw
                    # (with σ inside the spectrum the pairs near it converge first, not the lowest)
                    done = min(int(good.sum()), k)
                    shown = max(shown, 0.03 + 0.92 * done / k)
                    progress(shown, f"block Krylov: basis {m} ({done} of {k} eigenpairs converged)")
                    edge = gap_above(ritz, k, converged)
                    if edge is None and converged == nw and wanted < n - 1:
                        wanted = min(wanted + guard, n - 1)  # a cluster fills the guard band
                    if edge is not None:
                        count_shift = 0.5 * (ritz[edge - 1] + ritz[edge])

                        def count():
                            return cancellable(lambda: count_below(stiffness, mass, count_shift, rng,
                                                                   order), cancel)

                        def vectors():  # the Ritz vectors V Y of the pairs below the gap
                            X = np.empty((n, edge), order="F")  # see subtract_product
                            for start in range(0, edge, 64):
                                check_cancel(cancel)
                                np.matmul(V[:, :m], Y[:, start:min(edge, start + 64)],
                                          out=X[:, start:start + 64])
                            return X

                        def refine_pairs(X, bad):
                            # with σ inside the spectrum, a failure now restarts: the basis and
                            # its factorization go before the definite one is made
                            nonlocal V, block, factorization, shifted
                            V = block = factorization = shifted = None
                            definite = (stiffness - definite_shift(mass) * sp.diags(mass)).tocsc()
                            below = cancellable(
                                lambda: Factorization(definite, order, parallel, kernels),
                                cancel)
                            return refine(product, mass, X, bad,
                                          lambda rhs: below.solve(rhs, cancel), cancel)

                        product = BlockProduct(stiffness, parallel, kernels)
                        result = certify(product, mass, vectors, k, edge, tolerance, cancel,
                                         solves, m, count_shift, count,
                                         lambda message: progress(shown, message),
                                         refine_pairs if interior else None)
                        if isinstance(result, str):
                            if interior and not final:
                                raise _Restart(f"{result}, basis {m}")
                            failures.append(result)
                            # the estimate was optimistic: ask it for more and keep building
                            estimate_tolerance /= 100.0
                            if len(failures) >= 3:
                                raise CertificationError("; ".join(failures))
                        else:
                            evals, evecs, certificate = result
                            certificate = dataclasses.replace(certificate, shift=shift,
                                                              restart=restart)
                            log.debug("fast_lowest: n = %d, k = %d certified with σ = %.6g: "
                                      "basis %d, %d solves, residual %.1e, %d pairs refined",
                                      n, k, shift, m, solves, certificate.max_relative_residual,
                                      certificate.refined)
                            if certificate.refined:
                                log.info("fast_lowest: n = %d, k = %d: %d eigenpairs far below "
                                         "σ = %.6g refined with σ below the spectrum, then "
                                         "certified", n, k, certificate.refined, shift)
                            progress(1.0, f"{k} eigenpairs certified (basis {m}, {solves} solves)")
                            if return_certificate:
                                return evals, evecs, certificate
                            return evals, evecs
                    # the next Rayleigh–Ritz step where the pairs up to k + 1 (a gap above the k-th)
                    # should have converged, by the rate at which pairs converged since the last one
                    # (at first by the usual basis size), aiming a little short: a step costs about
                    # as much as two blocks, and a block too many about as much as half a step
                    remaining = expected - m
                    if previous is not None and converged > previous[1]:
                        remaining = (k + 1 - converged) * (m - previous[0]) / (converged - previous[1])
                    previous = (m, converged)
                    step = int(np.clip(0.9 * remaining, b, max(b, m // 2)))
                    # (the basis grows by b: the check before it; near the end every block,
                    # a check costs less than a block of solves)
                    step = b if step <= 3 * b else step // b * b
                    next_check = m + step if edge is None else m + b

                if full:
                    reason = (f"no certificate within a Krylov basis of {m} vectors "
                              f"({min(converged, k)} of {k} eigenpairs converged")
                    reason += f"; {failures[-1]})" if failures else ")"
                    if not final:
                        raise _Restart(reason)
                    raise CertificationError(reason)
                last = Q.shape[1]
                V[:, m:m + last] = Q
                T[m:m + last, m - R.shape[1]:m] = R
                m += last

        except _Restart as reason:
            V = T = factorization = shifted = None  # (the next basis must not coexist with it)
            restart = str(reason)
            where = "below" if interior else "inside"
            log.info("fast_lowest: n = %d, k = %d: the Krylov basis of σ = %.6g could not be "
                     "certified (%s); restarting with σ %s the spectrum", n, k, shift, restart,
                     where)
            progress(shown, f"restarting with σ {where} the spectrum ({restart})")
    raise AssertionError("unreachable: the last shift raises or returns")


class _Restart(Exception):
    """The Krylov basis of this shift cannot be certified: start again with the next."""


#: σ of the Krylov operator ``(L − σM)⁻¹M`` as a share of Weyl's estimate of λ_k,
#: ``4πk / area``. Inside the wanted part of the spectrum the k-th eigenvalue's gap to the
#: next one grows by ``(λ_k / (λ_k − σ))²`` in θ = 1/(λ − σ), at the cost of the lowest ones'
#: (in θ they move next to each other); between the two the basis is smallest. Measured on
#: the closed torus of bench_spectrum, basis for a certificate with σ below 0 → share 0.3 /
#: 0.4 / 0.45 / 0.55 / 0.65 / 0.8: 50k, k = 300: 976 → 848 / - / - / 768 / 768 / 1008;
#: 20k, k = 300: 960 → - / - / 768 / 768 / - / -; 20k, k = 500: 1424 → - / 1136 / 1088 /
#: 1232 / 1232 (0.7) / -; 5k, k = 500: 1440 → - / 1136 / 1072 / 1232 / - / -; k = 100: 480
#: → 432 for every share from 0.4 to 0.7. At 0.45 two 50k-vertex meshes (closed k = 300,
#: boundary k = 100) could not be certified (see :func:`fast_lowest`'s restart), at 0.55 none.
INTERIOR_SHARE = 0.55


#: The least k for which σ inside the spectrum pays. At k = 100 it saves at most a block
#: (bench_spectrum, basis 448 → 432 on most meshes) but can cost more: at 150k vertices the
#: boundary torus needed 528 (and 2 s to refine its two lowest pairs, see :mod:`.refinement`),
#: 9.3 → 13.9 s; from k = 300 on it saves a fifth of the basis (960 → 768, 1424 → 1232).
INTERIOR_MIN_K = 200


def krylov_shifts(mass: np.ndarray, k: int) -> tuple:
    """The shifts :func:`fast_lowest` tries in turn, as ``(inside the spectrum, σ)``: σ inside
    from :data:`INTERIOR_MIN_K` eigenpairs on, then below it if that basis cannot be
    certified; below it for fewer, then inside it."""
    below = (False, definite_shift(mass))
    if k < INTERIOR_MIN_K:
        # and inside it where that basis cannot be certified: on a small mesh with large
        # clusters (the 2562-vertex sphere, k = 15, its 7-fold λ at the end) σ below the
        # spectrum converges too slowly for its basis, σ inside it in time
        return (below, (True, interior_shift(mass, k)))
    return ((True, interior_shift(mass, k)), below)


def interior_shift(mass: np.ndarray, k: int) -> float:
    """The Krylov shift σ for the k lowest eigenpairs (see :data:`INTERIOR_SHARE`)."""
    return INTERIOR_SHARE * 4.0 * math.pi * k / float(mass.sum())


def definite_shift(mass: np.ndarray) -> float:
    """A shift below the spectrum, so that ``L − σM`` is positive definite: below 0 by about the
    first non-zero eigenvalue of a sphere of the same area (Weyl: λ_j ≈ 4πj / area). Much
    closer to 0 it would blow the zero modes up by 1/|σ| in every block and leave their
    rounding errors in all the others."""
    return -2.0 * math.pi / float(mass.sum())


#: The share of the certificate's residual limit the estimates must reach before it is tried
#: with σ inside the spectrum (below it: the limit itself; the estimates are exact but for
#: rounding, larger inside). Basis with σ below, k = 100, share 0.1 / 0.5 / 1: 50k vertices
#: 464 / 448 / 448 on each of bench_spectrum's three meshes, 150k 464 / 464 / 448 (explicit
#: residuals then at most 6.9e-7); σ inside, 50k, k = 300: 736 for each share.
ESTIMATE_MARGIN = 0.5


def would_certify(ritz: np.ndarray, residual: np.ndarray, residual_limit: float,
                  tolerance: float) -> np.ndarray:
    """Which Ritz pairs (ascending ``ritz``, absolute residual estimates ``residual``) would
    pass the certificate's two tests: relative residual η/ρ at most ``residual_limit``, and the
    eigenvalue error bound, ``min(η, η²/g)`` with g the gap to the neighbouring Ritz values
    less η (Kato–Temple, as :func:`.certificate.error_bounds`), at most ``tolerance``·ρ. Zero
    modes are measured on 1e-3 of the largest, as in the certificate."""
    scale = np.maximum(np.abs(ritz), 1e-3 * np.abs(ritz).max())
    gaps = np.full(ritz.size, np.inf)
    if ritz.size > 1:
        step = np.diff(ritz)
        gaps[:-1] = step
        gaps[1:] = np.minimum(gaps[1:], step)
    gaps = gaps - residual
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(gaps > residual, np.minimum(residual, residual ** 2 / gaps), residual)
    return (residual <= residual_limit * scale) & (bound <= tolerance * scale)


def ritz_residuals(shifted, mass: np.ndarray, Q: np.ndarray, R: np.ndarray,
                   Y_last: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``‖L x − λ M x‖_{M⁻¹}`` of the Ritz pairs ``(λ = σ₀ + 1/θ, x = V y)`` of a Krylov basis
    with ``OP V = V T + Q R E_lastᵀ`` (``Q`` the next block, ``Y_last`` the rows of the y for
    the newest block), exactly but for rounding, from one product of ``L − σ₀M``
    (``shifted``) with Q: ``OP x = θ x + Q s`` with ``s = R E_lastᵀ y`` gives
    ``L x − λ M x = −(L − σ₀M) Q s / θ``.
    """
    Z = shifted @ Q
    gram = Z.T @ (Z / mass[:, None])
    s = R @ Y_last
    return np.sqrt(np.maximum(np.einsum("ij,ij->j", s, gram @ s), 0.0)) / np.abs(theta)
